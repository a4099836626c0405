#pragma once
// Rig parameters from logged runs (`ipamacs fit rig`, docs/protocols.md#rig-fit): chosen
// numeric keys of a rig file ("free keys", dotted paths such as command_path.latency_s) are
// fitted so that the same movement-pattern files, run by the real control program
// (controller::ControlProgram) on the simulated rig (hw::SimRig) built from the candidate
// rig file, reproduce the logged runs (9-column logs of `ipamacs run`,
// docs/file_formats.md#log). Nothing of the rig or the controller is re-implemented here.
//
// Candidate: the START rig's merged table (model/rig_table.h) with the free keys set →
// model::rig_params_from_table → RigParams; its sensor noise seeded per run with
// seed + i (run i), the same for every candidate (common random numbers).
//
// Cost, over the runs r, the log rows n matched by time (|t_model − t_log| < T/2; a row the
// model did not reach, e.g. after a force-limit stop, counts as 10 σ), the channels
// c ∈ {X, Y, Z position, lateral, normal force}:
//
//   e = (y_model − y_log)/σ_rc,   J(θ) = Σ ρ(e²) / N,   ρ = Huber with δ = loss_scale
//
// σ_rc, the noise of channel c in log r, estimated from the log itself: the MAD of its
// fourth differences, σ = 1.4826·MAD/√70 (white noise: var Δ⁴y = 70σ²; the smooth motion's
// fourth difference is below it at 50 Hz), floored at one encoder count (positions) and at a
// tenth of the START rig's raw sensor σ (forces), so that a still channel does not dominate.
//
// A candidate the rig reader refuses (a check across keys, e.g. a static friction below the
// Coulomb friction it is fitting) costs as if the model had logged nothing (counted in
// RigFitResult::refused).
//
// Search: each free key's interval is its physical range as the rig reader checks it
// (model::RigKeyInfo) intersected with [start/4, 4·start] (a start of 0 needs
// KEY=LOW:HIGH); intervals spanning ≥ a decade are searched in log scale. NLopt's DIRECT-L
// (global, `global_evaluations`), then from its best point a local stage within
// `local_evaluations`: where every free key is smooth (not a latency or jitter, which act at
// servo-cycle granularity, nor a friction, dead-zone or backlash key, which switch), Ceres'
// Levenberg–Marquardt on the transformed residuals sign(e)·√ρ(e) (their squares sum to the
// Huber cost) with central differences of ±2 %, inside the unit box; otherwise NLopt's
// derivative-free BOBYQA (RigFitResult::local_method says which). The standard errors come
// from a central-difference
// Jacobian of the weighted residuals at the optimum, steps ±2 % of each interval (wider
// than a servo cycle of latency on the intervals a user gives): cov = s²·(JᵀJ)⁻¹,
// s² = Σe²/(m − p)·(1 + ρ)/(1 − ρ), ρ the residuals' lag-1 autocorrelation from row to row
// (an AR(1) effective sample size: the noise is coloured and the loop closed, so rows are not
// independent). Even so, the noise realisations of log and model differ, and the estimate
// moves by more than its standard error between seeds where a key acts weakly. A key at (within 1 %
// of) its bound, |correlation| > 0.95, a singular JᵀJ (a key the runs do not see) or a run with R²
// < 0.9 on positions or forces makes the result poor(), with a warning naming why.
//
// Errors: RigFitOptions::validate() and fit_rig() throw std::invalid_argument naming the
// key or option (an unknown key lists the known keys of its table; a key that is not a real
// number; a start outside the range; bounds that are empty); the rig file's own errors as
// model::RigFileError; a log that cannot be read as LogError; a pattern the control program
// refuses as std::invalid_argument with its messages (also when only some candidate makes it
// refuse); a log whose rows are not one operation period apart (the --freq it was made with
// differs) as std::invalid_argument.
//
//   RigFitOptions o;  o.free = parse_free_rig_keys("command_path.latency_s=0:0.01");
//   o.calibration = controller::load_calibration_file("data/calibration/reference.txt");
//   RigFitResult r = fit_rig("start.toml", {load_rig_run("step.txt", "step.tsv")}, o);
//   std::fputs(r.report().c_str(), stdout);

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"

namespace ipamacs::identification {

/// One logged run: the pattern file that ran and the log it gave.
struct RigRun {
  std::string name;          ///< the log's name in messages and the report
  std::string pattern_name;  ///< the pattern file's name in messages
  std::string pattern_text;  ///< the movement-pattern file (docs/file_formats.md#patterns)
  std::vector<double> t_s;   ///< log time, column 1
  std::array<std::vector<double>, 3> position_mm;  ///< columns 3–5
  std::array<std::vector<double>, 2> force_mn;     ///< columns 6–7 (lateral, normal)
};

/// Reads the pattern file and the 9-column log (with or without header; columns by number).
/// Throws LogError (log), std::runtime_error (pattern file), std::invalid_argument when the
/// log has fewer than 5 rows or time does not increase.
RigRun load_rig_run(const std::string& pattern_file, const std::string& log_file);
/// A run from in-memory log rows (tests, experiments).
RigRun rig_run_from_rows(std::string name, std::string pattern_text,
                         const std::vector<controller::LogRow>& rows);

/// A free key: KEY, or KEY=LOW:HIGH for an explicit search interval.
struct FreeRigKey {
  std::string key;
  std::optional<double> low, high;
};
/// "a.b,c.d=0:0.01" → keys. Throws std::invalid_argument for an empty key, a bound that is
/// not a number, LOW ≥ HIGH, a key given twice.
std::vector<FreeRigKey> parse_free_rig_keys(const std::string& spec);

/// "a.b=1,c.d=2.5" → keys held at a value (`fit rig --set`), in order. Throws
/// std::invalid_argument for an item without '=', an empty key, a value that is not a number,
/// a key given twice.
std::vector<std::pair<std::string, double>> parse_set_rig_keys(const std::string& spec);

/// A free key's search interval (the header comment's "Search"): its start (the rig's value),
/// [low, high], searched in log scale where it spans a decade; smooth_key(key).
struct FreeKeyInterval {
  std::string key;
  double start = 0.0, low = 0.0, high = 0.0;
  bool log_scale = false;
  bool smooth = true;  ///< not a latency, jitter, friction, dead zone or backlash key
  /// The value at u ∈ [0, 1] (clamped) of the interval, and back.
  double value(double u) const {
    u = std::clamp(u, 0.0, 1.0);
    return log_scale ? low * std::pow(high / low, u) : low + u * (high - low);
  }
  double unit(double v) const {
    const double u =
        log_scale ? std::log(v / low) / std::log(high / low) : (v - low) / (high - low);
    return std::clamp(u, 0.0, 1.0);
  }
};

/// The intervals of `free` on the rig file `rig_file`. A key "setups.<name>.<table>.<key>"
/// (model/rig_table.h) is resolved on the rig as setup <name> sees it (its start: the value
/// there, the plain rig's if the file has no such setup yet). Throws std::invalid_argument
/// naming the key (unknown key with the known keys of its table, not a real number, start
/// 0 without LOW:HIGH, an empty interval, a start outside it unless !start_inside: a fit
/// that evaluates its start as the file stands, e.g. a per-mode acceleration whose 0 means
/// "the default"), model::RigFileError for the file's own errors.
std::vector<FreeKeyInterval> resolve_free_rig_keys(const std::string& rig_file,
                                                   const std::vector<FreeRigKey>& free,
                                                   bool start_inside = true);

struct RigFitProgress {
  long evaluations = 0;
  const char* stage = "";  ///< "start", "global", "local", "jacobian"
  double cost = 0.0;       ///< this candidate's
  double best_cost = 0.0;
  std::vector<double> best;  ///< best values so far, in the free keys' order
};

struct RigFitOptions {
  std::vector<FreeRigKey> free;
  /// Control options as `ipamacs run` resolves them (gains file read, validated).
  controller::ControlOptions control;
  std::optional<controller::CalibrationFile> calibration;
  /// Noise seed of the model's runs (run i: seed + i). Unset: the START rig's seed + 1000,
  /// never the seed a log simulated with the START rig file itself would have used.
  std::optional<std::uint64_t> seed;
  /// The model's sensor noise (its seeds as above) in the candidates' runs, as the rig file
  /// says. Off: noise-free candidates (the mismatch of two noisy traces has the model's noise
  /// variance in it, which a key that shapes it, an amplifier cutoff, can lower); but under
  /// force control the noise dithers the axes, and a noise-free model sticks where the
  /// logged rig slid (a drive's friction is then found 20 % off).
  bool model_noise = true;
  /// Noise realisations per run and candidate (run i, replicate j: seed + i + 1000·j); the model
  /// trace compared with the log is their mean. Under force feedback the measured noise goes
  /// round the loop, so one noisy model trace differs from the log by two independent
  /// noise-driven parts whose variance depends on the keys that shape the loop (an amplifier
  /// cutoff): the squared mismatch is then lowest for the key that makes the model's own
  /// noise-driven part smallest, not for the truth. The mean of K realisations keeps the
  /// noise's effect on the mean response (dither) and divides that variance by K
  /// (docs/protocols.md#rig-fit). 1: a single realisation. Costs K times the runs.
  int replicates = 4;
  int global_evaluations = 60;
  int local_evaluations = 100;
  double loss_scale = 3.0;  ///< Huber δ [σ]
  double xtol_rel = 1e-4;   ///< of the local stage, on the unit interval of each key
  int threads = 0;          ///< runs of one candidate in parallel (0: one per core)
  std::function<void(const RigFitProgress&)> progress;  ///< after each evaluation
  /// Throws std::invalid_argument naming the option (no free key, budgets < 1, ...).
  void validate() const;
};

struct FittedRigKey {
  std::string key;
  double start = 0.0, value = 0.0;
  double low = 0.0, high = 0.0;  ///< the search interval
  double std_error = 0.0;        ///< NaN where not defined (singular Jacobian)
  bool at_bound = false;
};

struct RigRunFit {
  std::string name;
  /// Pooled over the channels with a signal (standard deviation ≥ 3 σ of their noise), each
  /// about its own mean; NaN when no channel has one (no force without contact).
  double r2_position = 0.0;       ///< X, Y, Z positions
  double r2_force = 0.0;          ///< lateral, normal force
  std::array<double, 5> sigma{};  ///< the noise used: X, Y, Z [mm], lateral, normal [mN]
  bool completed = true;          ///< the model run of the fitted rig ran to its end
};

struct RigFitResult {
  std::vector<FittedRigKey> keys;
  std::vector<double> correlation;  ///< p×p row-major; NaN where not defined
  std::vector<RigRunFit> runs;
  double start_cost = 0.0, cost = 0.0;
  /// Lag-1 autocorrelation ρ of the residuals (same channel, consecutive rows), ≥ 0.
  double residual_correlation = 0.0;
  long evaluations = 0;
  /// The local stage: "NLopt BOBYQA" (a key that is not smooth) or Ceres' (every key smooth).
  std::string local_method = "NLopt BOBYQA";
  long refused = 0;  ///< candidates the rig reader refused (cost: as if nothing was logged)
  double wall_s = 0.0;
  std::uint64_t seed = 0;
  std::vector<std::string> warnings;  ///< why the result is poor (empty: it is not)
  bool poor() const { return !warnings.empty(); }
  /// A paragraph: keys with start, fitted value, standard error, interval; correlations;
  /// per-run R²; cost, evaluations, wall time; the warnings.
  std::string report() const;
  /// The rig overlay: `[rig] base = "<base_rig>"` and the fitted keys in their tables
  /// (identification/rig_overlay.h), the logs named in its header comment.
  std::string rig_file(const std::string& base_rig, const std::vector<std::string>& sources) const;
};

/// The fit (see the header comment). Throws as described there.
RigFitResult fit_rig(const std::string& start_rig_file, const std::vector<RigRun>& runs,
                     const RigFitOptions& options);

/// The model's log rows of `run` on the rig `rig_file` with `values` for the free keys
/// (none: the file as it is), with the noise seed `seed` — what the fit compares (plots): with
/// the model's noise on, the mean of options.replicates runs at seeds seed + 1000·j.
std::vector<controller::LogRow> simulate_rig_run(const std::string& rig_file,
                                                 const std::vector<FittedRigKey>& values,
                                                 const RigRun& run, const RigFitOptions& options,
                                                 std::uint64_t seed);

}  // namespace ipamacs::identification
