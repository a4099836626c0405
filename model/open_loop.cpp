#include "model/open_loop.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "pmd/encoder.h"
#include "pmd/servo_filter.h"

namespace ipamacs::model {

void OpenLoopOptions::validate() const {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("open-loop duration must be > 0 s");
  }
  if (!(sample_rate_hz > 0.0) || sample_rate_hz > 1e6) {
    throw std::invalid_argument("open-loop sample rate must be in (0, 1e6] Hz");
  }
  if (!(voltage_noise_v >= 0.0) || !std::isfinite(voltage_noise_v)) {
    throw std::invalid_argument("open-loop voltage noise must be >= 0 V");
  }
  if (voltage_noise_v > 0.0 && input != VoltageInput::kServoRegister) {
    throw std::invalid_argument("open-loop voltage noise needs the register input");
  }
  if (encoder_glitches < 0 || !std::isfinite(glitch_counts)) {
    throw std::invalid_argument("open-loop encoder glitches must be >= 0");
  }
}

OpenLoopSummary run_open_loop(const StageParams& params,
                              const std::function<double(double)>& voltage,
                              const OpenLoopOptions& options,
                              const std::function<void(const OpenLoopSample&)>& sink) {
  options.validate();
  params.validate();
  const pmd::Encoder encoder(static_cast<std::int32_t>(params.counts_per_rev),
                             params.drive.pitch_rev_per_mm);
  // Start mid-count so that the encoder reads 0 exactly at the start.
  const double start_mm = 0.5 / encoder.counts_per_mm();
  LeadscrewDrive drive(params.drive, params.integrator, start_mm);
  const double cycle = params.units.cycle_s;
  const long sample_count =
      static_cast<long>(std::floor(options.duration_s * options.sample_rate_hz + 1e-9)) + 1;
  auto register_voltage = [&](double t) {
    const double duty = std::clamp(voltage(t) / params.supply_v, -1.0, 1.0);
    if (!options.quantise_register) return duty * params.supply_v;
    return pmd::command_to_duty(static_cast<std::int16_t>(std::lround(duty * 32767.0))) *
           params.supply_v;
  };

  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.voltage_noise_v);
  // Glitch samples: distinct indices after the first, each with a random sign.
  std::vector<long> glitch_at;
  if (options.encoder_glitches > 0 && sample_count > 1) {
    std::uniform_int_distribution<long> pick(1, sample_count - 1);
    while (static_cast<long>(glitch_at.size()) <
           std::min<long>(options.encoder_glitches, sample_count - 1)) {
      const long n = pick(rng);
      if (std::find(glitch_at.begin(), glitch_at.end(), n) == glitch_at.end()) {
        glitch_at.push_back(n);
      }
    }
    std::sort(glitch_at.begin(), glitch_at.end());
  }
  std::vector<int> glitch_sign(glitch_at.size());
  for (int& g : glitch_sign) g = (rng() & 1u) ? 1 : -1;
  std::size_t next_glitch = 0;
  double commanded_v = 0.0;

  OpenLoopSummary summary;
  auto emit = [&](double t) {
    OpenLoopSample s;
    s.time_s = t;
    s.voltage_v = options.input == VoltageInput::kContinuous ? drive.voltage_v() : commanded_v;
    s.encoder_exact_mm = drive.encoder_angle_rad() * params.drive.mm_per_rad();
    s.position_mm = encoder.counts_to_mm(encoder.counts(drive.encoder_angle_rad()));
    if (next_glitch < glitch_at.size() && glitch_at[next_glitch] == summary.samples) {
      s.position_mm += glitch_sign[next_glitch++] * options.glitch_counts / encoder.counts_per_mm();
    }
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
      commanded_v = register_voltage(t0);
      drive.set_voltage(options.voltage_noise_v > 0.0 ? commanded_v + noise(rng) : commanded_v);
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
