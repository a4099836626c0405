#include "tuning/force_step.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "controller/pattern_file.h"
#include "core/number_format.h"
#include "hw/gcs/sent_replica_axis.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_file.h"

namespace ipamacs::tuning {

namespace {

// Keeps what the objective needs from each log row.
class ResponseSink final : public controller::LogSink {
 public:
  explicit ResponseSink(ForceStepResponse& r, std::size_t rows) : r_(r) {
    r_.t_s.reserve(rows);
    r_.force_mn.reserve(rows);
    r_.z_mm.reserve(rows);
  }
  void write(const controller::LogRow& row) noexcept override {
    r_.t_s.push_back(row.time_s);
    r_.force_mn.push_back(-row.force_mn[1]);
    r_.z_mm.push_back(row.position_mm[2]);
  }

 private:
  ForceStepResponse& r_;
};

std::string number(double v) { return core::format("%.10g", v); }

}  // namespace

void ForceStepProblem::validate() const {
  auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("force step: ") + what + " must be > 0");
    }
  };
  positive(preload_mn, "preload");
  positive(reference_mn, "reference force");
  positive(approach_s, "approach time");
  positive(step_s, "step time");
  if (!(reference_mn != preload_mn)) {
    throw std::invalid_argument("force step: the reference must differ from the preload");
  }
  if (!(gap_mm >= 0.0) || !std::isfinite(gap_mm)) {
    throw std::invalid_argument("force step: gap must be >= 0 mm");
  }
  if (!calibration.z) {
    throw std::invalid_argument("force step: the calibration has no z-koef entry (normal force)");
  }
  control.validate();
}

std::string ForceStepProblem::pattern_text() const {
  const long approach_ms = std::lround(approach_s * 1e3), step_ms = std::lround(step_s * 1e3);
  return "dt=" + std::to_string(approach_ms) + ": fx(t)=0, fy(t)=0, fz(t)=F(" +
         number(-preload_mn) + "), videoRate=0;\n" + "dt=" + std::to_string(step_ms) +
         ": fx(t)=0, fy(t)=0, fz(t)=F(" + number(-reference_mn) + "), videoRate=0;\n";
}

ForceStepProblem make_force_step_problem(const std::string& rig_file,
                                         const controller::CalibrationFile& calibration) {
  ForceStepProblem p;
  p.rig = model::load_rig_params(rig_file);
  p.calibration = calibration;
  return p;
}

ForceStepResponse run_force_step(const ForceStepProblem& problem,
                                 const controller::ForcePidGains& gains, std::uint64_t seed,
                                 const AxisWrapper& wrap_z) {
  problem.validate();
  model::RigParams rig = problem.rig;
  rig.seed = seed;
  rig.sensor.noise_enabled = problem.noise;
  model::EnvironmentParams& env = rig.environment;
  env.kind = model::EnvironmentKind::kPlane;
  env.wedge_angle_deg = problem.environment == StepEnvironment::kWedge ? 5.0 : 0.0;
  env.surface_z0_mm = -problem.gap_mm;
  controller::ControlOptions control = problem.control;
  control.gains[2] = gains;
  // Parsed per run: the pattern's expressions are evaluated by this run only, so runs
  // may go in parallel.
  controller::PatternFile patterns =
      controller::parse_pattern_file(problem.pattern_text(), "force step");
  hw::SimRig sim(rig);
  const hw::SentReplicaView view(sim.handles(), problem.sent_replica);
  hw::RigHandles handles = view.handles();
  std::unique_ptr<hw::MotionAxis> z = wrap_z ? wrap_z(*handles.axes[2]) : nullptr;
  if (z) handles.axes[2] = z.get();
  controller::ControlProgram program(std::move(patterns), problem.calibration, control, handles);
  ForceStepResponse r;
  r.step_time_s = problem.approach_s;
  const auto rows =
      static_cast<std::size_t>((problem.approach_s + problem.step_s) * control.frequency_hz + 2.0);
  ResponseSink sink(r, rows);
  r.summary = program.run(sink);
  return r;
}

}  // namespace ipamacs::tuning
