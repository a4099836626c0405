#pragma once
// The three stage axes of the rig, X (bottom) · Y · Z (top, vertical).

#include <stdexcept>
#include <string>

namespace ipamacs::model {

enum class Axis { kX = 0, kY = 1, kZ = 2 };

/// 'x', 'y', 'z' (either case) → Axis; throws std::invalid_argument otherwise.
inline Axis parse_axis(const std::string& name) {
  if (name == "x" || name == "X") return Axis::kX;
  if (name == "y" || name == "Y") return Axis::kY;
  if (name == "z" || name == "Z") return Axis::kZ;
  throw std::invalid_argument("unknown axis '" + name + "' (expected x, y or z)");
}

inline char axis_name(Axis axis) { return "xyz"[static_cast<int>(axis)]; }

}  // namespace ipamacs::model
