#pragma once
// The number formatting shared by the sensor calibration's messages and report
// (identification/sensor_calibration*.cpp): printf-style, independent of the stream state.
// Internal to identification/; not part of the public API.
//
//   fmt("%.4f", 1.23456)  // "1.2346"
//   num(0.000123456789)   // "0.000123457" (%.6g)

#include <cstdio>
#include <string>

namespace ipamacs::identification::calibration_format {

inline std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

inline std::string num(double v) { return fmt("%.6g", v); }

}  // namespace ipamacs::identification::calibration_format
