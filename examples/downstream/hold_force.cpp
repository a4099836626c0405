// A downstream program on the installed ipamacs: the control program holds 1 mN on the
// simulated rig's wedge — the same ControlProgram `ipamacs run` drives, on hw::SimRig — and
// prints where the force settled. Built and run against a fresh install by scripts/test.sh.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_file.h"

namespace {

// Keeps the normal force of every row.
class ForceLog final : public ipamacs::controller::LogSink {
 public:
  void write(const ipamacs::controller::LogRow& row) noexcept override {
    force_mn.push_back(row.force_mn[1]);
  }
  std::vector<double> force_mn;
};

}  // namespace

int main() {
  using namespace ipamacs;
  const char* env = std::getenv("IPAMACS_DATA_DIR");
  const std::string data = std::string(env && *env ? env : HOLD_FORCE_DATA_DIR) + "/data/";
  try {
    model::RigParams rig = model::load_rig_params(data + "rig/wedge.toml");
    rig.sensor.noise_enabled = false;
    hw::SimRig sim(rig);
    controller::ControlProgram program(
        controller::parse_pattern_file("dt=6000: fx(t)=0, fy(t)=0, fz(t)=F(-1), videoRate=0;\n",
                                       "hold.txt"),
        controller::load_calibration_file(data + "calibration/reference.calib"),
        controller::ControlOptions{}, sim.handles());
    ForceLog log;
    const controller::RunSummary summary = program.run(log);
    double mean = 0.0;
    const std::size_t last = 50;  // the last second at 50 Hz
    for (std::size_t k = log.force_mn.size() - last; k < log.force_mn.size(); ++k) {
      mean += log.force_mn[k] / last;
    }
    std::printf(
        "hold_force: %ld periods, normal force over the last second %.4f mN (reference "
        "-1 mN)\n",
        summary.periods, mean);
    return summary.aborted ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hold_force: %s\n", e.what());
    return 1;
  }
}
