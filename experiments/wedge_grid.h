#pragma once
// The force-feedback robustness grid of docs/protocols.md#wedge on the simulated 5° wedge: for
// every gains set, reference force F_ref and sliding velocity v, one movement-pattern file
//
//   dt = hold_s:   fx(t) = 0,     fy(t) = 0, fz(t) = F(−F_ref), videoRate = 0;   approach, hold
//   dt = slide_s:  fx(t) = v*t,   fy(t) = 0, fz(t) = F(−F_ref), videoRate = 50;  slide up
//   dt = slide_s:  fx(t) = −v*t,  fy(t) = 0, fz(t) = F(−F_ref), videoRate = 50;  slide down
//   dt = final_s:  fx(t) = 0,     fy(t) = 0, fz(t) = F(−F_ref), videoRate = 0;   hold
//
// (for 1 mN and 0.25 mm/s exactly data/patterns/wedge_force_feedback.txt) is run by the
// control program (controller/ControlProgram) on the backend hw::make_rig_backend builds
// from the rig file — the code path of `ipamacs run PATTERN --rig RIG --calib CALIB --gains
// GAINS`, nothing re-implemented, so the written pattern re-runs to the same log. The tip
// starts at the zero position, 7 mm above the wedge surface at x = 0 (data/rig/wedge.toml);
// Z lowers under force feedback until it presses with F_ref and holds it, then X slides up
// the wedge (+X raises the surface by tan 5° per mm) and back down. Runs are independent and
// go in parallel (each builds its own rig and parses its own pattern).
//
// Metrics, on y(t) = −F_normal, the pressing force as the controller used it (the logged,
// smoothed normal force), t the log time from the start of the first pattern:
//   time to reach   first logged t < hold_s with y ≥ (1 − reach_band)·F_ref (2 %: the first
//                   period within 2 % of the reference), from the start of the pattern,
//                   i.e. the approach from 7 mm above plus the force build-up; NaN if never
//   overshoot       max(0, max_{t < hold_s} y − F_ref) / F_ref · 100 %: the peak of the first
//                   reach (the hold's largest excursion above the reference)
//   hold offset     mean(y − F_ref)/F_ref · 100 % over [hold_s − 1 s, hold_s): where the
//                   hold stands just before sliding; hold noise: the std of y there, in %
//   offset up       mean(y − F_ref)/F_ref · 100 % over [hold_s + transient_s, hold_s + slide_s)
//   offset down     the same over [hold_s + slide_s + transient_s, hold_s + 2·slide_s)
// (the first transient_s = 0.5 s of each sliding phase is skipped: the proportional part of
// the loop settles in ~T₀/G ≈ 0.06 s, the start of each phase carries the ~32 ms camera
// motion lag and the reversal; what is averaged is the rest, the integral's slow pull-in).
// Positive offsets press harder than the reference. time to reach and overshoot come from
// tuning::step_metrics (step 0 → F_ref at t₀ = 0, band reach_band).
//
// Travel: X moves from 0 to v·slide_s and back (10 mm at 5 mm/s for 2 s, inside ±12.5 mm);
// check_program() rejects, before anything runs, a grid whose X motion leaves the travel
// or exceeds the axis velocity. Clips at the axis velocity or travel limits during a run are
// counted (RunSummary::limit_events); the force-feedback velocity limit (10 mm/s), which
// the approach of large references runs into, is counted separately from the Z commands.
//
// Errors: WedgeGridOptions::validate() throws std::invalid_argument naming the option; a
// rig, calibration or gains file that cannot be read throws std::runtime_error with its
// location; a pattern the control program refuses throws std::invalid_argument with
// check_program()'s messages. A run that trips the force limit is reported (aborted), not
// thrown.
//
//   WedgeGridOptions o;  o.rig_file = "data/rig/wedge.toml";  o.calibration_file = "…";
//   WedgeGridSummary s = run_wedge_grid(o);   std::cout << s.table_markdown();

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "controller/control_program.h"
#include "controller/gains_file.h"

namespace ipamacs::experiments {

/// One column of the grid: a set of force-controller gains.
struct WedgeGainsSet {
  std::string label;  ///< "published", or the gains file's name; used as a directory name
  std::string file;   ///< the gains file (empty: the published gains)
  controller::GainsFile gains;
  /// "G = 0.3555, Ti = 107, Td = 0.01983" (Z axis) and the PID form if not rate-independent.
  std::string text() const;
};

/// The published gains (docs/control_laws.md#force-pid), label "published".
WedgeGainsSet published_gains_set();
/// `FILE` or `LABEL=FILE`: the gains file read by controller::load_gains_file (throws its
/// located std::runtime_error); the label defaults to the file's stem.
WedgeGainsSet load_gains_set(const std::string& spec);

struct WedgeGridOptions {
  std::string rig_file;  ///< the wedge rig (data/rig/wedge.toml)
  /// Metadata lines (docs/file_formats.md#log-metadata) at the top of every log written.
  std::string log_metadata;
  std::string calibration_file;  ///< calibration coefficients (docs/file_formats.md#calibration), Z
                                 ///< entry needed
  /// Operation frequency, smoothing, velocity correction, limits; the gains and PID form are
  /// replaced by each gains set's.
  controller::ControlOptions control;
  std::vector<WedgeGainsSet> gains_sets = {published_gains_set()};
  std::vector<double> forces_mn = {10, 5, 1, 0.5, 0.2};            ///< pressing references
  std::vector<double> velocities_mm_s = {0.01, 0.05, 0.25, 1, 5};  ///< sliding velocities
  double hold_s = 7.0;                ///< approach and hold before sliding (published: 7 s)
  double slide_s = 2.0;               ///< each sliding direction (published: 2 s)
  double final_s = 1.0;               ///< hold after sliding down
  int video_rate_hz = 50;             ///< camera while sliding
  double transient_s = 0.5;           ///< skipped at the start of each sliding phase
  double reach_band = 0.02;           ///< "reached" = within this fraction of F_ref
  std::optional<std::uint64_t> seed;  ///< noise seed of every run (unset: the rig file's)
  int threads = 0;                    ///< 0: one per core
  /// Throws std::invalid_argument naming the option: no gains set, force or velocity;
  /// forces ≤ 0 or above the force limit, velocities ≤ 0, durations that are not whole
  /// operation periods or leave no averaging window, duplicate labels, bad control options.
  void validate() const;
};

/// The metrics of one run (see the header comment); percentages of F_ref.
struct WedgeMetrics {
  double time_to_reach_s = 0.0;  ///< NaN if never reached in the hold
  double overshoot_pct = 0.0;
  double settling_time_s = 0.0;  ///< 2 % band on a 0.2 s moving mean (tuning::step_metrics)
  double hold_offset_pct = 0.0;
  double hold_noise_pct = 0.0;
  double offset_up_pct = 0.0;
  double offset_down_pct = 0.0;
  /// All of the above are finite (a run that was aborted early or never reached is not).
  bool finite() const;
};

/// The metrics of a trace y(t) (pressing force [mN] at the log times [s]) for F_ref.
/// Windows with no sample give NaN. Throws std::invalid_argument if the sizes differ or
/// fewer than 3 samples lie in the hold.
WedgeMetrics wedge_metrics(const std::vector<double>& t_s, const std::vector<double>& y_mn,
                           double force_mn, const WedgeGridOptions& options);

struct WedgeRun {
  std::size_t gains_index = 0;
  double force_mn = 0.0;
  double velocity_mm_s = 0.0;
  std::string name;     ///< file base, e.g. "wedge_1mN_0.25mm_s"
  std::string pattern;  ///< the pattern-file text that ran
  controller::RunSummary summary;
  std::vector<controller::LogRow> log;  ///< the 9-column log rows
  WedgeMetrics metrics;
  long z_at_velocity_limit = 0;     ///< Z commands at the force-feedback velocity limit
  double z_max_speed_mm_s = 0.0;    ///< largest |Z velocity command|
  double true_overshoot_pct = 0.0;  ///< the same overshoot on the noise-free force (sim only)
  double wall_s = 0.0;
  /// Pressing force y = −F_normal per log row.
  std::vector<double> pressing_mn() const;
  std::vector<double> times_s() const;
  /// Writes the log as `ipamacs run --log-header` would (controller::LogWriter).
  void write_log(const std::string& path, const std::string& metadata = "") const;
};

struct WedgeGridSummary {
  WedgeGridOptions options;
  std::vector<WedgeRun> runs;  ///< gains set × force × velocity, in the options' order
  double wall_s = 0.0;
  int threads = 1;
  const WedgeRun& run(std::size_t gains_index, std::size_t force_index,
                      std::size_t velocity_index) const;
  /// One row per (force, velocity), per gains set: reach [s], overshoot, up, down [%].
  std::string table_markdown() const;
  /// Long format: one line per run with every metric and event count.
  std::string table_csv() const;
  /// A paragraph per gains set: definitions, per-force results, events.
  std::string report() const;
  /// Writes, creating the directories: DIR/<run>.txt (each pattern), DIR/<label>/<run>.tsv
  /// (each log, as `ipamacs run --log-header` writes it), DIR/<label>/trace_<F>mN.tsv (time,
  /// the pressing force of every velocity, the reference: the figure's data; NaN after an
  /// aborted run's end), DIR/wedge_grid.md and DIR/wedge_grid.csv. Throws
  /// std::runtime_error if a file cannot be written.
  void write_files(const std::string& dir) const;
  /// DIR/<label>/trace_<F>mN.tsv of write_files().
  std::string trace_path(const std::string& dir, std::size_t gains_index,
                         std::size_t force_index) const;
};

/// "wedge_<F>mN_<v>mm_s".
std::string wedge_run_name(double force_mn, double velocity_mm_s);
/// The pattern-file text (docs/file_formats.md#patterns) of one run (with comment lines naming the
/// rig).
std::string wedge_pattern(const WedgeGridOptions& options, double force_mn, double velocity_mm_s);

/// One run on a fresh rig.
WedgeRun run_wedge_case(const WedgeGridOptions& options, std::size_t gains_index, double force_mn,
                        double velocity_mm_s);

/// Called after each run (from a worker thread, serialised): the run, runs done, total.
using WedgeProgressFn = std::function<void(const WedgeRun&, int, int)>;

/// The whole grid, `threads` runs at a time. Every pattern is checked first.
WedgeGridSummary run_wedge_grid(const WedgeGridOptions& options,
                                const WedgeProgressFn& progress = {});

}  // namespace ipamacs::experiments
