#pragma once
// Force-transducer calibration from logged runs (docs/protocols.md#sensor-calibration,
// docs/protocols.md#calibration-runs), for one channel of the 2-D sensor (normal Z by default, or
// lateral X).
//
// Inputs are 9-column logs (docs/file_formats.md#log; with the '#' header of `ipamacs run
// --log-header` the columns are found by name, without it by number: time 1, Y 4, Z 5, voltage X 8
// / Z 9). Only time, the Y and Z stage positions and the channel's raw voltage are used.
//
// Segmentation (identification/calibration_segmentation.h) finds the holds of each log and
// the window averaged in each: weight logs give loaded windows, each tared with the unloaded
// windows around it; the spring log gives series of deflection holds at one Y.
//
// Part 1 (voltage per force): with F_j = m_j·g and the tared voltage U_ij of weight j at
// lever arm y_i = |l_ofs| + Y_i (docs/model.md#force-sensor), least squares (QR) over all weights
// and arms:
//
//   U_ij / F_j = slope·y_i + offset,     L_offset = −offset/slope  (U/F = 0 there)
//
// Only |l_ofs| + Y enters the sensor law, so l_ofs is not identifiable from the logs: a
// shift of l_ofs is absorbed exactly by re-expressing both polynomials. It is therefore
// given (a geometric value, e.g. the base calibration's), or, with l_ofs_mm unset, taken
// from part 1 as docs/protocols.md#sensor-calibration's support offset: l_ofs = −Y where U/F = 0,
// so offset = 0. Both give the same k_F and U/F at every Y; the result reports both readings.
//
// Part 2 (spring constant): per series i, k_i = mean over steps of
// (U_ij − U_ij−1)/(d_j − d_j−1) [V/mm]. A probe of finite stiffness K (option) takes up
// part of each step; with it, k_F,i = k_i·K/(K·U/F(y_i) − k_i) and k_i ← k_F,i·U/F(y_i).
// Then a least-squares polynomial of order s (default 2) in y through (y_i, k_i), on a
// centred and scaled abscissa (QR), converted to k_U(y) = a₂y² + a₁y + a₀ [V/mm].
//
// Evaluation (part 1 read back): per weight, the force read at each lever arm,
// (U_ij − U_tare)/(slope·y_i + offset), its mean, the true m·g, relative error and SD.
//
// Errors: LogError naming the log for a missing column, non-finite values, time not
// increasing, no holds, every hold at one height (no pick-up), no unloaded hold to tare
// against, Y moving under a carried weight, a window too short after settling, a weight
// that reads like no weight, no spring series of two or more holds (single holds are
// skipped with a note), two holds of a series at one Z, a step far from the series'
// median (first hold not in contact?), too few lever arms for the order, or a fitted
// calibration that is not usable (ChannelCalibration::validate). std::invalid_argument for
// bad options or a mass that is not positive.
//
//   SensorCalibrationResult r = calibrate_sensor({{43.0, load_log_table("w43.tsv")}, …},
//                                                load_log_table("spring.tsv"), {});
//   std::puts(r.report().c_str());   // r.calibration holds a2, a1, a0, l_ofs, slope, offset

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "identification/log_table.h"
#include "identification/polynomial_fit.h"
#include "model/force_calibration.h"

namespace ipamacs::identification {

enum class ForceChannel { kX, kZ };
const char* force_channel_name(ForceChannel channel);  ///< "x" or "z"

/// Block length of the settling detection [s] and the floor of its threshold [V]
/// (a third of one 16-bit step over ±10 V, so noise-free logs count as settled).
constexpr double kSettleBlockS = 0.5;
constexpr double kRingingFloorV = 1e-4;

struct SensorCalibrationOptions {
  ForceChannel channel = ForceChannel::kZ;
  int order = 2;  ///< of the spring-constant polynomial (docs/protocols.md#sensor-calibration: 2;
                  ///< higher orders oscillate)
  /// Support offset [mm] of y = |l_ofs| + Y (default: the reference Z channel's,
  /// docs/model.md#reference-values; 9 mm for X); unset: from part 1 (U/F = 0 at y = 0).
  std::optional<double> l_ofs_mm = 27.0;
  double gravity_m_s2 = 9.81;
  double position_tolerance_mm = 0.002;    ///< a hold: Z (and Y) within this
  double min_hold_s = 1.0;                 ///< shorter still periods are not holds
  double settle_s = 3.0;                   ///< skipped after a weight is picked up
                                           ///< (docs/protocols.md#calibration-runs's wait)
  double tare_settle_s = 0.5;              ///< skipped at the start of an unloaded hold
  double deflection_settle_s = 1.0;        ///< skipped at the start of a deflection hold
  double end_margin_s = 0.1;               ///< dropped before the end of every hold
  double min_window_s = 1.0;               ///< shortest averaged window
  double settle_std_factor = 2.0;          ///< ringing: block SD above this × the settled SD
  double lever_arm_tolerance_mm = 0.01;    ///< holds at the same Y belong to one lever arm
  double probe_stiffness_mn_per_mm = 0.0;  ///< 0: the probe is rigid (no correction)
  double max_step_spread = 0.25;  ///< a step's k may differ from the median by this fraction
  /// Throws std::invalid_argument naming the option.
  void validate() const;
};

/// One logged run with a known weight on the wire.
struct WeightRun {
  double mass_mg = 0.0;
  LogTable log;
};

enum class WindowRole { kLoaded, kUnloaded, kDeflection };

/// A hold found in a log and the window averaged in it.
struct PlateauWindow {
  std::string log;  ///< LogTable::source
  WindowRole role = WindowRole::kLoaded;
  double hold_start_s = 0, hold_end_s = 0;  ///< the hold (first and last row)
  double start_s = 0, end_s = 0;            ///< the averaged window
  double ringing_until_s = 0;               ///< end of the last ringing block (hold start if none)
  double y_mm = 0, z_mm = 0;                ///< mean stage positions over the window
  double volts = 0, volts_sd = 0;
  std::size_t rows = 0;
};

/// One weight at one lever arm (part 1).
struct ForcePoint {
  std::size_t weight = 0;  ///< index into the weight runs
  double y_stage_mm = 0, lever_arm_mm = 0;
  double volts = 0;       ///< loaded voltage minus tare [V]
  double tare_volts = 0;  ///< the interpolated unloaded reading [V]
  double force_mn = 0;    ///< m·g
  double volts_per_mn = 0;
  std::size_t window = 0;  ///< index into windows
};

struct SpringSeries {
  double y_stage_mm = 0, lever_arm_mm = 0;
  std::vector<double> d_mm;           ///< deflections d_j = Z_j − Z₀ (d₀ = 0)
  std::vector<double> volts;          ///< U_j
  std::vector<double> step_v_per_mm;  ///< (U_j − U_j−1)/(d_j − d_j−1)
  double k_measured_v_per_mm = 0;     ///< mean step quotient
  double k_se_v_per_mm = 0;           ///< SD of the quotients / √steps (0 for one step)
  double k_v_per_mm = 0;              ///< after the probe-compliance correction
  double k_fitted_v_per_mm = 0;       ///< the polynomial at y_i
};

struct WeightEvaluation {
  double mass_mg = 0, force_true_mn = 0;
  std::vector<double> y_stage_mm, force_mn;  ///< the reading at each lever arm
  double mean_mn = 0, relative_error = 0, sd_mn = 0;
};

struct SensorCalibrationResult {
  ForceChannel channel = ForceChannel::kZ;
  model::ChannelCalibration calibration;  ///< crosstalk 0 (not measured here)
  double gravity_m_s2 = 9.81;
  int order = 2;

  // Part 1
  std::vector<ForcePoint> points;
  PolynomialFit voltage_per_force;  ///< in y (coefficients offset, slope)
  bool l_ofs_from_fit = false;      ///< l_ofs taken from part 1 (else given)
  double l_offset_mm = 0;           ///< −offset/slope in y: where U/F would vanish
  double l_ofs_fit_mm = 0;          ///< −Y at U/F = 0: docs/protocols.md#sensor-calibration's
                                    ///< support offset

  // Part 2
  std::vector<SpringSeries> spring;
  PolynomialFit spring_constant;  ///< k_U in y (a₀, a₁, a₂ …)
  double probe_stiffness_mn_per_mm = 0;

  std::vector<WeightEvaluation> evaluation;
  std::vector<PlateauWindow> windows;
  std::vector<std::string> weight_logs;  ///< sources, in input order
  std::string spring_log;
  std::vector<std::string> notes;  ///< things skipped or worth a look (also in report())

  double max_relative_error() const;
  /// Markdown: summary paragraph, coefficients, part 1, part 2, evaluation, windows.
  std::string report() const;
};

/// The whole calibration. Throws LogError or std::invalid_argument (see above).
SensorCalibrationResult calibrate_sensor(const std::vector<WeightRun>& weights,
                                         const LogTable& spring,
                                         const SensorCalibrationOptions& options);

}  // namespace ipamacs::identification
