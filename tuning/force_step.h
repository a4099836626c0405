#pragma once
// The closed-loop force step that the tuner evaluates (docs/protocols.md#tuning): the real control
// program (controller/ControlProgram) on the simulated rig (hw/sim/SimRig), nothing
// re-implemented. The sensor starts `gap_mm` above the environment's surface (a
// plane, or the 5° wedge of docs/protocols.md#wedge); the movement pattern is
//
//   dt = approach_s: fz(t) = F(−preload)     approach and press with the preload
//   dt = step_s:     fz(t) = F(−reference)   the step
//
// run at the control options' operation frequency, smoothing and PID form, with the
// rig's sensor noise (seeded per run: the same seed gives the same noise for every
// candidate — common random numbers). The response is the force the controller used
// (the logged normal force, smoothed as configured), as a pressing magnitude
// y = −F_normal, so the step goes from `preload_mn` to `reference_mn` at t₀ = approach_s.
//
//   ForceStepProblem p = make_force_step_problem("data/rig/wedge.toml", calibration);
//   ForceStepResponse r = run_force_step(p, controller::ForcePidGains{}, 1);

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/force_pid.h"
#include "hw/interfaces.h"
#include "model/rig.h"

namespace ipamacs::tuning {

enum class StepEnvironment { kPlane, kWedge };

struct ForceStepProblem {
  model::RigParams rig;  ///< stages, sensor and noise; the environment is set from below
  controller::CalibrationFile calibration;
  controller::ControlOptions control;  ///< frequency, smoothing, PID form (gains: per run)
  StepEnvironment environment = StepEnvironment::kWedge;
  double preload_mn = 0.2;
  double reference_mn = 1.0;  ///< pressing force after the step (published grid: 0.2…10)
  double approach_s = 3.0;
  double step_s = 10.0;
  double gap_mm = 0.05;  ///< tip above the surface at the start
  bool noise = true;
  /// The axes the host sees as GCS axes, through the replica of the commands it sent
  /// (hw/gcs/sent_replica_axis.h): a twin of a rig whose stages are on GCS controllers gives
  /// its host the view the hardware host has. `ipamacs tune` sets it from the rig file's
  /// hardware sections (hw::sent_replica_axes); none by default.
  std::array<bool, 3> sent_replica{};
  /// Throws std::invalid_argument naming the field (forces > 0, preload < reference,
  /// durations > 0, gap ≥ 0; the Z channel needs a calibration entry).
  void validate() const;
  /// The movement-pattern text run_force_step() runs.
  std::string pattern_text() const;
};

/// The rig of `rig_file` with the calibration; control options at their defaults.
ForceStepProblem make_force_step_problem(const std::string& rig_file,
                                         const controller::CalibrationFile& calibration);

struct ForceStepResponse {
  std::vector<double> t_s;
  std::vector<double> force_mn;  ///< pressing magnitude the controller saw
  std::vector<double> z_mm;      ///< Z-stage position
  double step_time_s = 0.0;
  controller::RunSummary summary;
  bool completed() const { return !summary.aborted; }
};

/// Puts an instrument between the control program and the rig's Z axis (e.g. a
/// delaying wrapper, experiments/filter_study); it must forward to the axis it gets.
using AxisWrapper = std::function<std::unique_ptr<hw::MotionAxis>(hw::MotionAxis& z)>;

/// One closed-loop run with the Z-axis gains `gains` and noise seed `seed`, the Z axis
/// seen through `wrap_z` if given. Never throws for gains that pass
/// ForcePidGains::validate(): an unstable loop that trips the force limit comes back
/// with summary.aborted and the samples up to the trip.
ForceStepResponse run_force_step(const ForceStepProblem& problem,
                                 const controller::ForcePidGains& gains, std::uint64_t seed,
                                 const AxisWrapper& wrap_z = {});

}  // namespace ipamacs::tuning
