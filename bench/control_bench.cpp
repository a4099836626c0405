// The control program's own cost and the whole simulated run (issue targets):
//  - step cost: µs per period for three axes with force feedback on Z, on the
//    scripted test double (no physics), target <= 5 µs; the same with the live view's feed
//    attached (live/live_feed.h: what `run --serve` adds to each period);
//  - position tracking's preview plan (the target out-accelerates the profile), µs per call,
//    target <= 100 (a tenth of a 1 kHz period);
//  - the wedge force-feedback test on the simulated rig at 50 Hz and at 1 kHz,
//    target at 1 kHz >= 200x real time.
// Run: build/release/bench/control_bench
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "bench/verdict_reporter.h"
#include "controller/calibration_file.h"
#include "controller/control_program.h"
#include "controller/pattern_file.h"
#include "controller/position_tracking.h"
#include "hw/rig/rig_factory.h"
#include "hw/testing/scripted_rig.h"
#include "live/live_feed.h"

namespace {

using namespace ipamacs;

const std::string kData = IPAMACS_SOURCE_DIR "/data";

struct NullLog final : controller::LogSink {
  double sum = 0;
  void write(const controller::LogRow& r) noexcept override { sum += r.force_mn[1]; }
};

// 20 s at 1 kHz: X formula, Y absolute, Z force feedback; with `live` the live view's feed
// sees every period.
void control_step(benchmark::State& state, bool live) {
  const controller::PatternFile p = controller::parse_pattern_file(
      "dt=20000: fx(t)=0.1*sin(3*t), fy(t)=abs(0.5), fz(t)=F(-1 + 0.1*sin(t)), videoRate=0;",
      "bench");
  const controller::CalibrationFile cal =
      controller::load_calibration_file(kData + "/calibration/reference.calib");
  controller::ControlOptions o;
  o.frequency_hz = 1000;
  o.tare_s = 0;
  long periods = 0;
  for (auto _ : state) {
    hw::testing::ScriptedRig rig;
    controller::ControlProgram program(p, cal, o, rig.handles());
    NullLog log;
    live::LiveFeed feed(o.frequency_hz);
    periods += program.run(log, {}, live ? &feed : nullptr).periods;
    benchmark::DoNotOptimize(log.sum);
  }
  // time / (periods·1e-6) = µs per period (includes the run's setup, amortised).
  state.counters["us_per_period"] =
      benchmark::Counter(1e-6 * static_cast<double>(periods),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Position tracking's case 3 (controller/position_tracking.h): the plan over the preview of a
// target the profile cannot follow (sine3 on a 60 mm/s² profile), µs per call, target <= 100
// (a tenth of a 1 kHz period).
void BM_TrackPositionPreview(benchmark::State& state) {
  const controller::TrackingLimits l{60, 0.001, 15};
  controller::TrackingPreview q;
  q.times_s = controller::preview_times(l.period_s);
  double t = 0;
  long calls = 0;
  for (auto _ : state) {
    for (int k = 0; k < controller::kPreviewBlocks; ++k) {
      q.target_mm[static_cast<std::size_t>(k)] =
          0.1 * std::sin(30 * (t + q.times_s[static_cast<std::size_t>(k)]));
    }
    const controller::TrackingCommand c = controller::track_position(
        {0.08 * std::sin(30 * t), 2.4 * std::cos(30 * t), 0.1 * std::sin(30 * (t + 0.001)), 0, 0},
        l, &q);
    benchmark::DoNotOptimize(c.v_new_mm_s);
    t += 0.001;
    ++calls;
  }
  state.counters["us_per_call"] = benchmark::Counter(
      1e-6 * static_cast<double>(calls), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_TrackPositionPreview);

void BM_ControlStep(benchmark::State& state) { control_step(state, false); }
void BM_ControlStepLiveFeed(benchmark::State& state) { control_step(state, true); }

void wedge_run(benchmark::State& state, double freq) {
  const controller::PatternFile p =
      controller::load_pattern_file(kData + "/patterns/wedge_force_feedback.txt");
  const controller::CalibrationFile cal =
      controller::load_calibration_file(kData + "/calibration/reference.calib");
  controller::ControlOptions o;
  o.frequency_hz = freq;
  double simulated = 0;
  for (auto _ : state) {
    auto rig = hw::make_rig_backend(kData + "/rig/wedge.toml", 1);
    controller::ControlProgram program(p, cal, o, rig->handles());
    NullLog log;
    simulated += program.run(log).duration_s + o.tare_s;
    benchmark::DoNotOptimize(log.sum);
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
void BM_WedgeRun50Hz(benchmark::State& state) { wedge_run(state, 50); }
void BM_WedgeRun1kHz(benchmark::State& state) { wedge_run(state, 1000); }

BENCHMARK(BM_ControlStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ControlStepLiveFeed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WedgeRun50Hz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WedgeRun1kHz)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return bench::run_with_verdicts(
      argc, argv,
      {{"BM_ControlStep", "control step, 3 axes, force feedback on Z", 5.0, "us_per_period", true},
       {"BM_ControlStepLiveFeed", "the same with the live view's feed attached", 5.0,
        "us_per_period", true},
       {"BM_TrackPositionPreview", "position tracking's preview plan (case 3), per call", 100.0,
        "us_per_call", true},
       {"BM_WedgeRun50Hz", "wedge test on the simulated rig, 50 Hz", 0},
       {"BM_WedgeRun1kHz", "wedge test on the simulated rig, 1 kHz", 200}});
}
