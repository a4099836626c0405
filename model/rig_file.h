#pragma once
// The rig description file (TOML, data/rig/reference.toml): one file describes the
// whole rig. This unit reads the stage part: common tables [stage], [motor], [screw],
// [friction], [dead_zone], [backlash], [servo], [integrator], each overridable per
// axis under [axes.<x|y|z>.<table>], plus per-axis keys in [axes.<x|y|z>]
// (carried_mass_kg, vertical). Keys not set keep the built-in defaults (the values
// of SPEC §11). Unknown keys and wrong types in these tables are errors, reported as
// `file:line:column: message`; other top-level tables belong to other parts of the
// rig and are left alone.
//
//   StageParams z = load_stage_params("data/rig/reference.toml", Axis::kZ);
//   Stage stage(z);

#include <stdexcept>
#include <string>

#include "model/stage.h"

namespace ipamacs::model {

enum class Axis { kX = 0, kY = 1, kZ = 2 };

/// 'x', 'y', 'z' (either case) → Axis; throws std::invalid_argument otherwise.
Axis parse_axis(const std::string& name);
char axis_name(Axis axis);

/// An error in a rig file, with its location in what().
class RigFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameters of one axis. Throws RigFileError (syntax, unknown key, wrong type,
/// invalid value with its location) or RigFileError if the file cannot be read.
StageParams load_stage_params(const std::string& path, Axis axis);
/// Same from TOML text; `source_name` is used in messages.
StageParams parse_stage_params(const std::string& toml_text, const std::string& source_name,
                               Axis axis);

}  // namespace ipamacs::model
