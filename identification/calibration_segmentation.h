#pragma once
// Segmentation of the sensor-calibration logs (identification/sensor_calibration.h,
// docs/protocols.md#sensor-calibration, docs/protocols.md#calibration-runs): the holds of a log
// and the window averaged in each.
//
// A *hold* is a maximal run of rows over which Z (and, where said, Y)
// stays within position_tolerance_mm, lasting at least min_hold_s. Inside a hold the
// averaged window starts after a fixed settle time and after the ringing has died out:
// the hold's first half is cut into blocks of kSettleBlockS, and the window starts after
// the last block whose voltage standard deviation exceeds settle_std_factor × that of the
// hold's second half (floor kRingingFloorV); it ends end_margin_s before the hold does.
//  - Weight logs (one known mass each): holds at the upper Z level (above the midpoint
//    of the lowest and highest hold) carry the weight; Y must be constant over them.
//    Holds at the lower level are unloaded. Each loaded window is tared with the
//    unloaded windows just before and after it, interpolated linearly in time to its
//    middle (one side if only one exists), as a lab zeroes against a bracketing reading.
//    The unloaded reading does not depend on Y (moving Y moves the whole transducer, not
//    the load on it), so unloaded holds may span a Y move.
//  - Spring log: holds with Y and Z constant, grouped into series of consecutive holds
//    at one Y. The first hold of a series is d₀ = 0 (the plate just touching the rigid
//    probe); d_j = Z_j − Z₀ from the logged Z positions.
//
// Only time, Y, Z and the channel's raw voltage are read (columns by name with the '#'
// header, else by number: time 1, Y 4, Z 5, voltage X 8 / Z 9).
//
// Bad input: LogError naming the log for a missing column, non-finite values, time not
// increasing, too few rows, no holds, every hold at one height (no pick-up), no unloaded
// hold to tare against, Y moving under a carried weight, a window too short after settling,
// a weight that reads like no weight, two holds of a series at one Z, a step far from the
// series' median, or no series of two or more holds (single holds are skipped with a note).
// The options are expected validated (SensorCalibrationOptions::validate()).
//
//   WeightWindows w = segment_weight_log(load_log_table("w43.tsv"), options);
//   double u = w.windows[w.loaded[0]].volts - w.tare[0];   // the tared loaded voltage

#include <cstddef>
#include <string>
#include <vector>

#include "identification/log_table.h"
#include "identification/sensor_calibration.h"

namespace ipamacs::identification {

/// Rows [begin, end) of each hold: Z (and Y when `y` is non-null) within `tolerance_mm`
/// of each other, lasting ≥ min_hold_s. Greedy, in time order, non-overlapping.
struct Hold {
  std::size_t begin = 0, end = 0;
};
std::vector<Hold> find_holds(const std::vector<double>& t, const std::vector<double>& z,
                             const std::vector<double>* y, double tolerance_mm, double min_hold_s);

/// The windows a weight log contributes, in time order: the loaded ones and the unloaded
/// ones used as tare.
struct WeightWindows {
  std::vector<PlateauWindow> windows;
  std::vector<std::size_t> loaded;  ///< indices into windows
  std::vector<double> tare;         ///< per loaded window
};

/// The loaded windows of a weight log with their tares (see above).
WeightWindows segment_weight_log(const LogTable& log, const SensorCalibrationOptions& o);

/// Spring series (voltage per deflection) from the spring log; lever arms not yet applied
/// (lever_arm_mm, k_v_per_mm and k_fitted_v_per_mm are left 0). The windows of the series
/// are appended to `windows`, single holds skipped with a line in `notes`.
std::vector<SpringSeries> segment_spring_log(const LogTable& log, const SensorCalibrationOptions& o,
                                             std::vector<PlateauWindow>& windows,
                                             std::vector<std::string>& notes);

}  // namespace ipamacs::identification
