#include "model/open_loop.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/encoder.h"
#include "model/servo_filter.h"

namespace ipamacs::model {

void OpenLoopOptions::validate() const {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("open-loop duration must be > 0 s");
  }
  if (!(sample_rate_hz > 0.0) || sample_rate_hz > 1e6) {
    throw std::invalid_argument("open-loop sample rate must be in (0, 1e6] Hz");
  }
}

OpenLoopSummary run_open_loop(const StageParams& params,
                              const std::function<double(double)>& voltage,
                              const OpenLoopOptions& options,
                              const std::function<void(const OpenLoopSample&)>& sink) {
  options.validate();
  params.validate();
  const Encoder encoder(static_cast<std::int32_t>(params.counts_per_rev),
                        params.drive.pitch_rev_per_mm);
  // Start mid-count so that the encoder reads 0 exactly at the start.
  const double start_mm = 0.5 / encoder.counts_per_mm();
  LeadscrewDrive drive(params.drive, params.integrator, start_mm);
  const double cycle = params.units.cycle_s;
  const long sample_count =
      static_cast<long>(std::floor(options.duration_s * options.sample_rate_hz + 1e-9)) + 1;
  auto register_voltage = [&](double t) {
    const double duty = std::clamp(voltage(t) / params.supply_v, -1.0, 1.0);
    return command_to_duty(static_cast<std::int16_t>(std::lround(duty * 32767.0))) *
           params.supply_v;
  };

  OpenLoopSummary summary;
  auto emit = [&](double t) {
    OpenLoopSample s;
    s.time_s = t;
    s.voltage_v = drive.voltage_v();
    s.position_mm = encoder.counts_to_mm(encoder.counts(drive.encoder_angle_rad()));
    s.omega_rad_s = drive.omega_rad_s();
    s.carriage_mm = drive.carriage_position_mm() - start_mm;
    if (summary.samples == 0) summary.min_position_mm = summary.max_position_mm = s.position_mm;
    summary.min_position_mm = std::min(summary.min_position_mm, s.position_mm);
    summary.max_position_mm = std::max(summary.max_position_mm, s.position_mm);
    summary.peak_omega_rad_s = std::max(summary.peak_omega_rad_s, std::fabs(s.omega_rad_s));
    summary.final_position_mm = s.position_mm;
    ++summary.samples;
    sink(s);
  };

  if (options.input == VoltageInput::kContinuous) {
    drive.set_voltage_function(voltage);
    for (long n = 0; n < sample_count; ++n) {
      const double t = static_cast<double>(n) / options.sample_rate_hz;
      drive.advance_to(t, /*sample_only=*/true);
      emit(t);
    }
  } else {
    long n = 0;
    for (long k = 0; n < sample_count; ++k) {
      const double t0 = static_cast<double>(k) * cycle;
      const double t1 = static_cast<double>(k + 1) * cycle;
      drive.set_voltage(register_voltage(t0));
      for (double ts;
           n < sample_count && (ts = static_cast<double>(n) / options.sample_rate_hz) < t1; ++n) {
        drive.advance_to(ts, /*sample_only=*/true);
        emit(ts);
      }
      if (n < sample_count) drive.advance_to(t1);
    }
  }
  summary.solver = drive.solver_stats();
  summary.exact_segments = drive.exact_segments();
  return summary;
}

}  // namespace ipamacs::model
