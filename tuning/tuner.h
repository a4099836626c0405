#pragma once
// Gains G, Ti, Td of the force PID (docs/control_laws.md#force-pid) from simulated step responses
// (docs/protocols.md#tuning), with NLopt. Each evaluation runs the force step of force_step.h — the
// real control program on the simulated rig — for every noise seed 1…N (common random numbers: all
// candidates see the same noise, so the landscape the optimiser sees is smooth) and
// averages the objective over the seeds; the seeds' runs go in parallel on the cores.
//
// Search space: x = (log₁₀ G, log₁₀ Ti, Td) inside bounds (G, Ti > 0 span decades),
// with `schedule` also (log₁₀ s, log₁₀ e_s) of the gain schedule (force_pid.h), with
// `feedforward` the surface feedforward's gain ∈ [0, 1.5], with `two_dof` the set-point weight
// b ∈ [0, 1] (derivative on the measurement), with `integral_band` log₁₀ β of the integral
// separation (force_pid.h) in [integral_band_min, integral_band_max], with `braking_curve` the
// curve's margin m and band β_b (force_pid.h);
// `anti_windup` switches conditional integration on for every candidate;
// a global stage (DIRECT-L by default; CRS2, MLSL or ISRES selectable) with an
// evaluation budget, then a local derivative-free polish (BOBYQA or Sbplx) from the
// best point, with its own budget and tolerances.
// Multi-start instead (`starts` = M ≥ 1): M independent local searches, each with the local
// budget, from start 0 = the published gains (clamped into the bounds) and start i ≥ 1 = the
// i-th point of the Halton sequence (bases 2, 3, 5, 7, 11, 13) scaled to the box; the best
// over the starts wins (the lower index on a tie). The starts are independent, so
// `shard` K/N runs only starts i with i mod N = K − 1 (tuning/shard.h merges the shards).
//
// Objectives (per seed, on the response after the step, see step_metrics.h):
//   mse   the published one: mean square error against the ideal step [mN²]
//   itae  Σ t·|e|·Δt [mN·s²]
//   spec  settling time (2 %) + rise time (10–90 %) [s], plus 0.1 s per % of overshoot
//         above max_overshoot_pct (default 10 % for spec) and 10 s per unit of
//         |steady error|/step above 2 %
// With max_overshoot_pct > 0, mse and itae are multiplied by 1 + 0.1·(excess in %).
// A run that trips the force limit (an unstable loop) costs as if the force had
// stayed at the preload over the whole step, ×10.
//
//   TuneOptions o;  o.seeds = 4;
//   TuneResult r = tune(problem, o);
//   std::puts(r.report().c_str());

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "controller/force_pid.h"
#include "tuning/force_step.h"
#include "tuning/step_metrics.h"
#include "tuning/task.h"

namespace ipamacs::tuning {

enum class Objective { kMse, kItae, kSpec };
Objective parse_objective(const std::string& name);  ///< mse, itae, spec
const char* objective_name(Objective o);

struct GainBounds {
  double g_min = 0.02, g_max = 3.0;
  double ti_min = 2.0, ti_max = 5000.0;        ///< reference periods
  double td_min = 0.0, td_max = 0.1;           ///< s
  double factor_min = 1.0, factor_max = 10.0;  ///< gain schedule factor s
  double band_min_mn = 0.05, band_max_mn = 20.0;
  double integral_band_min = 0.02, integral_band_max = 1.0;   ///< β, a fraction of |F_ref|
  double braking_margin_min = 0.0, braking_margin_max = 0.3;  ///< the braking curve's m
  double braking_band_min = 0.05, braking_band_max = 1.0;     ///< and its β_b
  void validate() const;
};

struct TuneProgress {
  long evaluations = 0;
  double best_cost = 0.0;
  controller::ForcePidGains best;
  const char* stage = "";  ///< "global" or "local"
};

/// A plant the gains must work on: the problem's rig with some keys changed
/// (tuning/variants.h draws them from a fit's covariance or from ranges).
struct PlantVariant {
  std::string name;   ///< "nominal", "v3", ...
  std::string about;  ///< the changed keys and values, for the report
  model::RigParams rig;
};

/// How the variants' costs combine (each variant's cost is the mean over the seeds):
///   mean   their mean;  worst  their maximum;
///   cvar   the mean of the worst ⌈α·N⌉ (conditional value at risk; α = 1 is the mean).
enum class RobustRule { kMean, kWorst, kCvar };
struct Robust {
  RobustRule rule = RobustRule::kMean;
  double alpha = 0.25;
  std::string text() const;  ///< "mean", "worst", "cvar:0.25"
};
/// "mean", "worst", "cvar:ALPHA" (0 < α ≤ 1). Throws std::invalid_argument.
Robust parse_robust(const std::string& spec);
/// The rule applied to the variants' costs (0 for none).
double combine_costs(std::vector<double> costs, const Robust& rule);

/// One of N processes sharing a sweep (tuning/shard.h): it owns units u with u mod n = k − 1.
struct Shard {
  int k = 1, n = 1;
  bool owns(std::size_t unit) const {
    return static_cast<int>(unit % static_cast<std::size_t>(n)) == k - 1;
  }
  bool whole() const { return n == 1; }
  std::string text() const { return std::to_string(k) + "/" + std::to_string(n); }
};

struct TuneOptions {
  /// What each candidate runs: the force step (the problem's; `objective` scores it) or an
  /// experiment (tuning/task.h; its own score, `objective` unused).
  TuneTask task;
  /// The plants every candidate runs on (empty: the problem's rig alone), combined by
  /// `robust`; every variant runs every seed (variants × seeds in parallel).
  std::vector<PlantVariant> variants;
  Robust robust;
  Objective objective = Objective::kMse;
  double max_overshoot_pct = 0.0;  ///< 0: none (spec: 10 %)
  int seeds = 4;
  std::string algorithm = "direct-l";  ///< direct-l, crs2, mlsl, isres
  std::string local = "bobyqa";        ///< bobyqa, sbplx, none
  int global_evaluations = 100;
  int local_evaluations = 50;
  double xtol_rel = 1e-3;
  double ftol_rel = 1e-5;
  GainBounds bounds;
  bool anti_windup = false;  ///< conditional integration for every candidate
  bool schedule = false;     ///< also search the gain schedule (5 dimensions)
  /// Surface feedforward on for every candidate, its gain searched in [0, 1.5]
  /// (controller/surface_feedforward.h), with this forgetting time.
  bool feedforward = false;
  double feedforward_window_s = 0.5;
  /// The 2-DOF form for every candidate: derivative on the measurement, the set-point
  /// weight b searched in [0, 1] (controller/force_pid.h).
  bool two_dof = false;
  /// Integral separation for every candidate, its band β searched in [integral_band_min,
  /// integral_band_max] on a log scale (controller/force_pid.h).
  bool integral_band = false;
  /// The approach's braking curve for every candidate, its margin and band searched
  /// (controller/force_pid.h).
  bool braking_curve = false;
  int threads = 0;  ///< 0: one per core
  /// Multi-start global stage (see the header; 0: the global algorithm, then the polish).
  int starts = 0;
  /// The share of the independent units this process runs (starts; evaluate_sweep's cells).
  Shard shard;
  std::function<void(const TuneProgress&)> progress;
  /// Throws std::invalid_argument naming the option.
  void validate() const;
};

struct Evaluation {
  controller::ForcePidGains gains;
  double cost = 0.0;
  StepMetrics
      metrics;  ///< averaged over the seeds (NaN-free: unreached values count as the window)
  int unstable_runs = 0;
  /// Per variant (the problem's rig alone when there are none): its cost over the seeds,
  /// and whether any of its runs tripped a limit (force limit, fault).
  std::vector<double> variant_costs;
  std::vector<char> variant_tripped;
  /// A task's metrics per run, averaged over the seeds, on the first variant.
  std::vector<TaskRunMetrics> task_runs;
};

/// The i-th start point of the multi-start stage for `options` (i = 0: the published gains).
controller::ForcePidGains start_gains(int i, const TuneOptions& options);

/// One run of an evaluation: `gains` on `rig` with noise seed `seed`, the problem's step (scored
/// by the objective) or `task`.
struct RunOutcome {
  double cost = 0.0;
  bool tripped = false;
  StepMetrics step;  ///< the step's (NaN-free)
  TaskResult task;   ///< a task's
};
RunOutcome evaluate_run(const ForceStepProblem& problem, const model::RigParams& rig,
                        const TuneTask& task, const controller::ForcePidGains& gains,
                        const TuneOptions& options, std::uint64_t seed);

/// sum += w·m, field by field (averages over seeds; samples add up, a trip is kept).
void add_weighted(StepMetrics& sum, const StepMetrics& m, double w);
void add_weighted(TaskRunMetrics& sum, const TaskRunMetrics& m, double w);

/// Calls job(0 … jobs − 1) on `threads` threads (0: one per core), each index once.
void run_jobs(int jobs, int threads, const std::function<void(int)>& job);

/// The objective of `gains` averaged over seeds 1…seeds (runs in parallel).
Evaluation evaluate_gains(const ForceStepProblem& problem, const controller::ForcePidGains& gains,
                          const TuneOptions& options);

/// One start of the multi-start stage: where it began, its best, its evaluations.
struct StartResult {
  int index = 0;
  controller::ForcePidGains start;
  Evaluation best;
  long evaluations = 0;
};

/// One unit of an evaluation sweep (tuning/shard.h): a variant × task cell over all seeds.
struct UnitEvaluation {
  double cost = 0.0;  ///< mean over the seeds
  bool tripped = false;
  int unstable_runs = 0;
  StepMetrics step;    ///< the step task's, mean over the seeds
  TaskRunMetrics run;  ///< a task cell's, mean over the seeds
};
struct SweepUnit {
  std::size_t index = 0, variant = 0, cell = 0;
  UnitEvaluation gains, published;
};

struct TuneResult {
  Evaluation best;
  Evaluation published;  ///< G = 0.3555, Ti = 107, Td = 0.01983, same objective and seeds
  long evaluations = 0;  ///< candidates (each run for every seed)
  long global_evaluations = 0;
  double wall_s = 0.0;
  std::string algorithm;
  Objective objective = Objective::kMse;
  int seeds = 0;
  std::string task = "step";  ///< TuneTask::label()
  std::string robust;         ///< Robust::text(), when there are variants
  std::vector<std::string> variant_names, variant_about;
  /// Multi-start: every start this process ran (all of them after a merge), in index order.
  std::vector<StartResult> starts;
  int starts_total = 0;
  Shard shard;                   ///< which share this result is (1/1: complete)
  bool evaluated = false;        ///< evaluate_sweep: `best` holds the given gains, no search
  std::size_t units = 0;         ///< the sweep's units (evaluate_sweep)
  std::vector<SweepUnit> sweep;  ///< the units this result holds, in index order
  std::string report() const;
};

TuneResult tune(const ForceStepProblem& problem, const TuneOptions& options);

/// The gains file `ipamacs run --gains` reads (controller/gains_file.h): the Z axis
/// with `gains`, the PID form of the problem, and the tuning context as comments.
std::string gains_file_text(const TuneResult& result, const ForceStepProblem& problem);

}  // namespace ipamacs::tuning
