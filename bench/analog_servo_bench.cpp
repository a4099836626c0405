// The analog servo loop's timing on this machine (issue 8): AnalogAxis in its real-time
// thread at the reference servo rate (2441.4 Hz), closed on the model stage (ModelServoIo),
// moving back and forth; prints ticks, overruns, skipped ticks and the wake-up lateness
// (median, p99, p99.9, max), and whether the loop kept its rate (no skipped ticks, p99
// below a quarter period).
//   build/release/bench/analog_servo_bench [DURATION_S]     (default 10)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "hw/analog/analog_axis.h"
#include "hw/sim/model_servo_io.h"
#include "model/stage.h"

int main(int argc, char** argv) {
  using namespace ipamacs;
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 10.0;
  const model::StageParams stage = model::default_stage_params(false);
  hw::ModelServoIo io(hw::ModelServoIoOptions::for_stage(stage));
  hw::AnalogAxis axis(io, hw::AnalogAxisOptions::for_stage(stage, stage.counts_per_mm()));
  axis.start();
  const auto t0 = std::chrono::steady_clock::now();
  int leg = 0;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() <
         duration_s) {
    axis.move_to(leg % 2 == 0 ? 2.0 : 0.0, 5.0, 200.0, 200.0);
    ++leg;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  const hw::ServoLoopSummary s = axis.stop_loop();
  const double period = 1.0 / s.servo_rate_hz;
  std::printf("analog servo loop on the model stage, %.1f s: %s\n", duration_s, s.text().c_str());
  const bool kept = s.skipped_ticks == 0 && s.latency.p99_s < 0.25 * period;
  std::printf("verdict: %s (p99 %.1f µs of a %.1f µs period, %ld skipped ticks, %ld overruns)\n",
              kept ? "the loop kept its rate" : "the loop did NOT keep its rate",
              s.latency.p99_s * 1e6, period * 1e6, s.skipped_ticks, s.overruns);
  return 0;
}
