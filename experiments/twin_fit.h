#pragma once
// A rig fitted to published results (`ipamacs fit rig --targets`, docs/protocols.md#twin):
// chosen numeric keys of a rig file ("free keys", as `fit rig` takes them, plus a setup's keys
// setups.<name>.<table>.<key>, model/rig_table.h) are set so that `experiment reproduce`'s
// metrics (experiments/reproduce.h) on the candidate rig come as close as they can to the
// published values of a targets file (experiments/reproduce.h's format, e.g.
// data/published/thesis_2008.toml). Every evaluation is `run_reproduce` on the candidate: the
// same protocols through the control program, nothing re-implemented.
//
// Candidate: an overlay rig file `[rig] base = "<START, absolute>"` with the held keys (`fixed`,
// `fit rig --set`: a value the fit does not search, e.g. sensor.z.amplifier_order = 1) and the
// free keys in their tables (identification/rig_overlay.h), written to work_dir. The start is
// START with the held keys set (so a held key the rig reader refuses is refused before any
// search, std::invalid_argument naming --set), and the fitted file carries them too. Where a free
// key is a wedge setup's sensor key (setups.wedge.sensor.<x|z>.<key>), the wedge protocol's
// calibration is the base wedge calibration with each channel's beam coefficients (a2, a1, a0,
// l_ofs, slope, offset, crosstalk) replaced by those of the candidate's wedge-setup sensor: the
// calibration that setup's own calibration run would give (the twin's
// data/calibration/published_needle.calib is that file for the fitted values).
//
// Cost: over the metrics m of the targets file (those of the registry, less `exclude`), the
// simulated mean s_m over the noise seeds 1…N (the same seeds for every candidate: common
// random numbers) against the published [low, high]:
//
//   J = Σ_m d_m²,  d_m = target_distance(tolerance_m, published_m, s_m)
//
//   R²:        u = 1 − R² against [1 − high, 1 − low], in factors of 2:
//              d = max(0, log₂(u/(1 − low)), log₂((1 − high)/u))   (u floored at 1e-9)
//   relative:  d = max(0, low − s, s − high) / (0.25·|bound|), bound the nearer end
//   exact, binary: d = |s − p| / max(|p|, 1)
//   a metric the candidate cannot compute (NaN: never reached): d = 10.
//
// So d = 1 is the edge of the reproduce verdict's tolerance band, and J = 0 is "every metric
// within its range".
//
// Search on the unit box of the free keys' intervals (identification::resolve_free_rig_keys,
// start values need not lie inside: the start is evaluated as the file stands): NLopt's
// DIRECT-L (global, global_evaluations), then its derivative-free BOBYQA from the best point
// (local_evaluations; a latency acts at servo-cycle granularity and a seed's R² jumps with
// it, so the cost has no useful derivatives). No standard errors: the targets are ranges, not
// measurements with a noise model.
//
// Errors: TwinFitOptions::validate() throws std::invalid_argument naming the option; a
// targets file with no metric left to fit, an unknown id, a free key the rig does not know:
// std::invalid_argument / std::runtime_error with the file's location as reproduce and fit
// rig give them.
//
//   TwinFitOptions o;  o.base_rig = "data/rig/reference.toml";  o.targets_file = "…";
//   o.free = identification::parse_free_rig_keys("command_path.latency_s=0:0.03");
//   TwinFitResult r = fit_twin(o);  write r.rig_file(...) to data/rig/published.toml.
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "controller/calibration_file.h"
#include "experiments/reproduce.h"
#include "identification/rig_fit.h"

namespace ipamacs::experiments {

/// The normalised distance of a simulated value to a published range (header comment).
double target_distance(Tolerance tolerance, const PublishedValue& published, double simulated);

struct TwinFitProgress {
  long evaluations = 0;
  const char* stage = "";  ///< "start", "global", "local"
  double cost = 0.0, best_cost = 0.0;
  std::vector<double> values, best;  ///< this candidate's and the best so far, free-key order
};

struct TwinFitOptions {
  std::string base_rig;      ///< START (the overlay's base)
  std::string targets_file;  ///< published values (experiments/reproduce.h's format)
  std::vector<identification::FreeRigKey> free;
  /// Keys held at a value in every candidate and written to the fitted file (not searched).
  std::vector<std::pair<std::string, double>> fixed;
  std::string calibration_file;      ///< force channels of the plate protocols
  std::string wedge_calibration;     ///< the wedge setup's (empty: calibration_file)
  std::string data_dir;              ///< for the calibration metrics (reproduce's data_dir)
  std::vector<std::string> exclude;  ///< metric id prefixes left out of the cost
  int seeds = 5;
  int global_evaluations = 80;
  int local_evaluations = 60;
  int threads = 2;
  std::string work_dir = "twin_fit";  ///< candidate rig files and reports
  std::function<void(const TwinFitProgress&)> progress;
  /// Throws std::invalid_argument naming the option (no free key, a key both held and free,
  /// budgets < 0 or both 0, seeds outside 1…100, threads < 1).
  void validate() const;
};

struct TwinFitResult {
  std::vector<identification::FittedRigKey> keys;     ///< std_error NaN (see the header)
  std::vector<std::pair<std::string, double>> fixed;  ///< the held keys (TwinFitOptions::fixed)
  std::vector<std::string> fitted, excluded;          ///< metric ids in / left out of the cost
  double start_cost = 0.0, cost = 0.0;
  long evaluations = 0;
  double wall_s = 0.0;
  ReproduceReport start_report, report;  ///< START's and the fitted rig's metrics (all ids of
                                         ///< the targets file, the excluded ones too)
  /// The fitted wedge calibration (where a wedge setup's sensor key is free).
  std::optional<controller::CalibrationFile> wedge_calibration;
  /// Keys (start → fitted, interval), cost, evaluations, wall time, per metric start vs fitted
  /// vs published with d.
  std::string report_text() const;
  /// The rig overlay: header comment (the command, the held and fitted values, the achieved
  /// metrics with their verdicts), `[rig] base = "<base_rig>"`, the held and fitted keys in
  /// their tables.
  std::string rig_file(const std::string& base_rig, const std::string& command) const;
};

TwinFitResult fit_twin(const TwinFitOptions& options);

/// `base` with each present channel's beam coefficients taken from the wedge setup's sensor
/// of the rig file `rig_file` (as `[rig] setup = "wedge"` sees it, if it has that setup).
controller::CalibrationFile setup_calibration(const controller::CalibrationFile& base,
                                              const std::string& rig_file,
                                              const std::string& setup);

}  // namespace ipamacs::experiments
