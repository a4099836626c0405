#pragma once
// The number formatting shared by the sensor calibration's messages and report
// (identification/sensor_calibration*.cpp): core::format with the precisions they use.
// Internal to identification/; not part of the public API.
//
//   fmt("%.4f", 1.23456)  // "1.2346"
//   num(0.000123456789)   // "0.000123457" (%.6g)

#include <string>

#include "core/number_format.h"

namespace ipamacs::identification::calibration_format {

inline std::string fmt(const char* format, double v) { return core::format(format, v); }

inline std::string num(double v) { return fmt("%.6g", v); }

}  // namespace ipamacs::identification::calibration_format
