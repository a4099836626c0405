#pragma once
// The smoothing study of docs/control_laws.md#smoothing (issue 6, part 3): does low-pass smoothing
// of the measured force (f_c = 10 Hz) make the force loop oscillate where the published 10-sample
// mean does not, with the same gains? Two views of the same loop:
//
// 1. Simulation, nothing re-implemented: per case (gains set × smoothing) the force step the
//    tuner evaluates (tuning/force_step.h: the control program on the simulated rig, 5° wedge,
//    preload → reference), once without sensor noise and for noise seeds 1…N. Reported:
//    tuning::step_metrics of the response after the step (rise 10–90 %, settling 2 %,
//    overshoot, steady error, MSE); the noise-free response's passages between reference
//    ± 2 % of the step after the step (a ringing loop crosses that band repeatedly, a
//    well-damped one once or never) and the peak-to-peak of its error over the last half of the
//    step (a sustained oscillation or limit cycle stays there); and the RMS of the noisy error over
//    that half.
//
// 2. The linearised sampled loop, for the why (tuning/loop_analysis.h: margins, closed-loop
//    poles, least-damped pair). The same difference equations are run as a step response
//    (|w| clipped at k times the force-feedback velocity limit) and compared with the
//    noise-free simulation (RMS difference): what the linear model leaves out (stage servo
//    lag, TG acceleration ramps, friction, the beam) is what that difference measures.
//
// The plant of both views is the rig's (docs/control_laws.md#loop-plant): the command delay is
// the rig's [command_path] latency_s — the simulated rig delays the commands itself
// (model/rig.h), the study puts nothing between controller and stage — and the linear model
// gets D = latency_s + jitter_s/2 (the mean delay; the jitter itself is not linear).
// command_delay_periods, when set, replaces latency_s (in the rig the runs use and in the
// linear model) by that many periods T = 1/frequency_hz, fractions allowed; jitter_s stays.
// The Z channel's bridge amplifier ([sensor.z] amplifier_cutoff_hz, amplifier_order; the
// simulated sensor filters its signal) enters the linear model exactly discretised with the
// plant; amplifier_cutoff_hz/amplifier_order, when set, replace the rig's. The sample age is
// the rig's [sensor] host_latency_s rounded up to the DAQ spacing (the newest sample readable
// at t_n).
//
// 3. The margin grid: per case, the linear loop's phase margin (and closed-loop damping) at
//    the command delays margin_grid_delays_periods × amplifier off / on, where "on" is the
//    study's amplifier, or margin_grid_amplifier when the study has none (the published finding
//    needs one: docs/control_laws.md#loop-plant). Linear only, no runs.
//
// Errors: FilterStudyOptions::validate() throws std::invalid_argument naming the option;
// files that cannot be read throw std::runtime_error with their location.
//
//   FilterStudyOptions o = …;   FilterStudySummary s = run_filter_study(o);
//   std::cout << s.table_markdown() << s.report();

#include <optional>
#include <string>
#include <vector>

#include "controller/smoothing.h"
#include "experiments/wedge_grid.h"
#include "tuning/loop_analysis.h"
#include "tuning/step_metrics.h"

namespace ipamacs::experiments {

using tuning::LinearLoop;
using tuning::SmoothingCase;

/// "mean", "median", "lowpass" (f_c = default_cutoff_hz) or "lowpass:F" (f_c = F Hz); the
/// sample count is `samples`. Throws std::invalid_argument naming the text otherwise.
SmoothingCase parse_smoothing_case(const std::string& text, std::size_t samples,
                                   double default_cutoff_hz);

struct FilterStudyOptions {
  std::string rig_file;          ///< stages, sensor and noise (the environment is the wedge)
  std::string calibration_file;  ///< calibration coefficients (Z entry needed)
  std::vector<WedgeGainsSet> gains_sets = {published_gains_set()};
  std::vector<SmoothingCase> cases = {{controller::SmoothingKind::kMean, 10, 10.0},
                                      {controller::SmoothingKind::kLowPass, 10, 10.0}};
  double frequency_hz = 50.0;
  double preload_mn = 0.2;
  double reference_mn = 1.0;
  double approach_s = 3.0;
  double step_s = 10.0;
  int seeds = 4;  ///< noisy runs per case (seeds 1…N), besides the noise-free one
  /// Override of the rig's command latency ([command_path] latency_s), in periods of the
  /// control program (fractions allowed, 0 … 8): the rig the runs use gets latency_s = this·T,
  /// and the linear model the same (plus jitter_s/2). Unset: the rig's latency_s.
  std::optional<double> command_delay_periods;
  /// Overrides of the rig's [sensor.z] amplifier_cutoff_hz (≥ 0, 0: none) and amplifier_order
  /// (1 … 8), in the runs' rig and the linear model. Unset: the rig's.
  std::optional<double> amplifier_cutoff_hz;
  std::optional<int> amplifier_order;
  /// The margin grid's command delays [periods] and its amplifier when the study has none.
  std::vector<double> margin_grid_delays_periods = {0.0, 1.0, 1.5, 2.0};
  double margin_grid_amplifier_cutoff_hz = 5.0;
  int margin_grid_amplifier_order = 2;
  bool velocity_correction = true;  ///< type-II correction of the commands
                                    ///< (docs/control_laws.md#velocity-correction)
  int threads = 0;
  /// Throws std::invalid_argument naming the option.
  void validate() const;
};

struct FilterCaseResult {
  std::size_t gains_index = 0;
  SmoothingCase smoothing;
  tuning::StepMetrics clean;       ///< noise-free run
  tuning::StepMetrics noisy;       ///< mean over the seeds
  int clean_crossings = 0;         ///< crossings of the reference after the step (noise-free)
  double clean_late_p2p_mn = 0.0;  ///< peak-to-peak of the error, last half of the step
  double noisy_late_rms_mn = 0.0;  ///< RMS of the error, last half of the step (mean of seeds)
  int aborted_runs = 0;
  LinearLoop linear;
  /// The margin grid: [amplifier off, on] × margin_grid_delays_periods, row-major.
  std::vector<LinearLoop> margin_grid;
  double linear_vs_sim_rms_mn = 0.0;  ///< linear step response vs the noise-free simulation
  std::vector<double> t_s;            ///< log times (all runs of a case share them)
  std::vector<double> clean_mn;       ///< noise-free response (pressing force)
  std::vector<double> noisy_mn;       ///< seed 1
  std::vector<double> linear_mn;      ///< linear model, from the step on (NaN before)
};

struct FilterStudySummary {
  FilterStudyOptions options;
  std::vector<FilterCaseResult> results;  ///< gains set × smoothing case
  tuning::LoopPlant plant;                ///< of the runs' rig, as the linear model sees it
  tuning::LoopPlant grid_amplifier;       ///< the margin grid's "amplifier on"
  double step_time_s = 0.0;
  double wall_s = 0.0;
  std::string table_markdown() const;
  std::string table_csv() const;
  /// The margin grid: per case the phase margin [deg] (ζ of the least-damped pair; "unstable"
  /// for a closed-loop pole outside the unit circle) at each delay, amplifier off and on.
  std::string margin_grid_markdown() const;
  std::string report() const;
  /// DIR/filter_study.md (the table, then the margin grid), .csv and DIR/filter_study_traces.tsv
  /// (time, then per case the noise-free, seed-1 and linear responses). Creates DIR.
  /// `metadata`: the "# key: value" header (docs/file_formats.md#log-metadata) each file
  /// starts with (inside an HTML comment in the Markdown); empty: none.
  void write_files(const std::string& dir, const std::string& metadata = "") const;
  std::string traces_path(const std::string& dir) const;
  /// Column (1-based) of case k's noise-free (0), noisy (1) or linear (2) trace there.
  int trace_column(std::size_t k, int which) const { return 2 + 3 * static_cast<int>(k) + which; }
  std::string case_label(std::size_t k) const;
};

FilterStudySummary run_filter_study(const FilterStudyOptions& options);

}  // namespace ipamacs::experiments
