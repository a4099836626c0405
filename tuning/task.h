#pragma once
// The experiment as the tuner's objective (`ipamacs tune --task`, docs/protocols.md#tuning): a
// task is one or more movement-pattern runs of the real control program on the simulated rig
// (hw/sim/SimRig), scored on the true normal force the model knows (model::Rig::
// true_force_z_mn, sampled at every period's start, when the control program reads), not
// on the noisy measurement. Nothing of the controller is re-implemented.
//
// Tasks:
//   slide       the wedge protocol (docs/protocols.md#wedge) per reference force F and
//               sliding velocity v:
//                 dt = hold_s:   fz(t) = F(−F)                 approach and hold
//                 dt = slide_s:  fx(t) = v*t,  fz(t) = F(−F)   slide up the wedge
//                 dt = slide_s:  fx(t) = −v*t, fz(t) = F(−F)   slide down
//                 dt = final_s:  fz(t) = F(−F)                 hold
//               (experiments/wedge_grid.h runs the same pattern; here the score is on the
//               true force). The rig must have a surface to press on: `tune` runs it on the
//               wedge protocol's overlay of --rig (model::protocol_overlay_text).
//   wedge-grid  slide over every force × velocity of the grid.
//   pattern     the user's pattern file; every pattern whose Z mode is F(g(t)) is scored
//               against g, its other axes run as written.
//
// Metrics per run, on y = −F_true (pressing, mN) against the reference r (a pattern's g(t)),
// as % of |r| where relative:
//   reach_s         the first period of the first force pattern with y ≥ (1 − 2 %)·r, from
//                   the run's start (NaN: never; costs as the pattern's duration)
//   overshoot_pct   max(0, max y − r)/r over the first force pattern after the reach
//   hold_error_pct  mean(y − r)/r over the last 1 s of the first force pattern
//   offset_pct      the larger |mean(y − r)/r| of the sliding patterns (slide: up, down),
//                   each after its first transient_s (slide/grid: as experiment wedge-grid)
//   rms_pct         RMS of (y − r)/r over every scored period after the reach (all phases;
//                   over all of them if the reference is never reached)
//   tripped         the run stopped (force limit, a fault): the worst cost
// Cost of a run:
//   J = w_rms·rms + w_offset·offset + w_hold·|hold error| + w_reach·reach_s [%, s·%/s]
//   × (1 + 0.1·max(0, overshoot − max_overshoot_pct))  if max_overshoot_pct > 0
//   × (1 + 10·max(0, reach_s − max_reach_s)/max_reach_s) if max_reach_s > 0
// (the step task's --max-overshoot has the same meaning: 10 % more cost per % beyond it);
// a tripped run costs 1000. The task's cost is the mean over its runs.
//
// Errors: TuneTask::validate() throws std::invalid_argument naming the option; a pattern file
// the control program refuses throws std::invalid_argument with check_program()'s messages
// (before any run); a pattern without an F() mode on Z: std::invalid_argument.
//
//   TuneTask t;  t.kind = TaskKind::kSlide;  t.forces_mn = {1.0};
//   TaskResult r = run_task(rig, calibration, control, t, gains, /*seed*/ 1);
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/force_pid.h"
#include "controller/pattern_file.h"
#include "model/rig.h"

namespace ipamacs::tuning {

enum class TaskKind { kStep, kSlide, kWedgeGrid, kPattern };

struct TaskWeights {
  double rms = 1.0;     ///< per % RMS error
  double offset = 1.0;  ///< per % sliding offset
  double hold = 1.0;    ///< per % hold error
  double reach = 10.0;  ///< per s to reach
};

struct TuneTask {
  TaskKind kind = TaskKind::kStep;
  std::vector<double> forces_mn{1.0};        ///< slide, wedge-grid [mN, pressing]
  std::vector<double> velocities_mm_s{5.0};  ///< slide: the one velocity; wedge-grid: all
  double hold_s = 7.0, slide_s = 2.0, final_s = 1.0, transient_s = 0.5;
  std::string pattern_text, pattern_name;  ///< pattern
  TaskWeights weights;
  double max_overshoot_pct = 0.0;  ///< 0: no penalty
  double max_reach_s = 0.0;        ///< 0: no penalty
  /// Throws std::invalid_argument naming the option.
  void validate() const;
  /// "slide 1 mN at 5 mm/s", "wedge-grid 5×5", "pattern FILE", "step".
  std::string label() const;
};

/// "step", "slide", "wedge-grid", else a pattern file name (kPattern).
TaskKind parse_task_kind(const std::string& spec);

struct TaskRunMetrics {
  std::string label;  ///< "1 mN, 5 mm/s" or the pattern's name
  double reference_mn = 0.0;
  double reach_s = 0.0, overshoot_pct = 0.0, hold_error_pct = 0.0, offset_pct = 0.0;
  double offset_up_pct = 0.0, offset_down_pct = 0.0, rms_pct = 0.0;
  bool tripped = false;
  double cost = 0.0;
  double pattern_s = 0.0;  ///< the first force pattern's duration (an unreached reach's cost)
};

/// The metrics of one run from its rows: `t` the log times, `y` the pressing force at each
/// (NaN where unknown), scored against the F() references of `patterns` (operation period T).
/// Used by run_task on the true force and by `ipamacs validate` on the logged force. Throws
/// std::invalid_argument for patterns without a force on Z.
TaskRunMetrics score_force_run(const controller::PatternFile& patterns, double T,
                               const std::vector<double>& t, const std::vector<double>& y,
                               bool tripped, double transient_s, const std::string& label);

struct TaskResult {
  std::vector<TaskRunMetrics> runs;
  double cost = 0.0;  ///< mean of the runs'
  bool tripped = false;
};

/// The task's independent cells, one task per run in task_patterns' order (slide, wedge-grid:
/// a slide at one force and velocity each; a pattern or the step: the task itself).
std::vector<TuneTask> task_cells(const TuneTask& task);

/// The task's pattern texts, one per run (slide: one per force × velocity).
std::vector<std::pair<std::string, std::string>> task_patterns(const TuneTask& task);

/// Runs every pattern of the task on a SimRig of `rig` (noise seeded with `seed`) with the Z
/// gains `gains` and scores them, the axes flagged in `sent_replica` seen as GCS axes
/// (ForceStepProblem::sent_replica). Never throws for valid inputs: a run that trips is scored.
TaskResult run_task(const model::RigParams& rig, const controller::CalibrationFile& calibration,
                    const controller::ControlOptions& control, const TuneTask& task,
                    const controller::ForcePidGains& gains, std::uint64_t seed,
                    std::array<bool, 3> sent_replica = {});

/// One run of `pattern_text` on a SimRig of `rig` (noise seed `seed`) with `control` as given
/// (its gains), scored by score_force_run on the logged normal force — what a hardware run's
/// log has, so a prediction compares with a measurement (`ipamacs validate`).
/// `sent_replica[a]`: the host sees axis a as behind a GCS controller, its velocity and
/// profile position the replica of the commands sent (hw/gcs/sent_replica_axis.h) — set where
/// the measured rig's axis is such a replica, so the twin's host knows what that host knows.
TaskRunMetrics predict_logged_run(const model::RigParams& rig,
                                  const controller::CalibrationFile& calibration,
                                  const controller::ControlOptions& control,
                                  const std::string& pattern_text, const std::string& name,
                                  std::uint64_t seed, double transient_s = 0.5,
                                  std::array<bool, 3> sent_replica = {});

/// The cost rule of the header for one run's metrics.
double task_run_cost(const TaskRunMetrics& m, const TuneTask& task, double pattern_s);

}  // namespace ipamacs::tuning
