#include "experiments/filter_study.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "controller/calibration_file.h"
#include "controller/force_pid.h"
#include "core/number_format.h"
#include "core/text_file.h"
#include "tuning/force_step.h"

namespace ipamacs::experiments {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// An infinite margin reads "inf" (no crossover), a missing figure "n/a".
std::string fixed(const char* fmt, double v) {
  return std::isinf(v) ? "inf" : core::format_finite(fmt, v);
}

// Crossings between r + h and r − h after the step (hysteresis h), starting below.
int band_crossings(const std::vector<double>& t, const std::vector<double>& y, double t0, double r,
                   double h, double direction) {
  int crossings = 0, side = -1;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < t0) continue;
    const double e = direction * (y[k] - r);
    if (e >= h && side < 0) {
      ++crossings;
      side = 1;
    } else if (e <= -h && side > 0) {
      ++crossings;
      side = -1;
    }
  }
  return crossings;
}

}  // namespace

SmoothingCase parse_smoothing_case(const std::string& text, std::size_t samples,
                                   double default_cutoff_hz) {
  SmoothingCase c;
  c.samples = samples;
  c.cutoff_hz = default_cutoff_hz;
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  try {
    c.kind = controller::parse_smoothing_kind(kind);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("filter '" + text +
                                "': expected mean, median, lowpass or lowpass:<cut-off Hz>");
  }
  if (colon != std::string::npos) {
    const std::string value = text.substr(colon + 1);
    char* end = nullptr;
    c.cutoff_hz = std::strtod(value.c_str(), &end);
    if (c.kind != controller::SmoothingKind::kLowPass || value.empty() || *end != '\0' ||
        !(c.cutoff_hz > 0.0) || !std::isfinite(c.cutoff_hz)) {
      throw std::invalid_argument("filter '" + text +
                                  "': only lowpass takes a cut-off, as lowpass:<Hz> with Hz > 0");
    }
  }
  if (c.kind == controller::SmoothingKind::kLowPass && !(c.cutoff_hz > 0.0)) {
    throw std::invalid_argument("filter '" + text + "': cut-off must be > 0 Hz");
  }
  return c;
}

void FilterStudyOptions::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("filter-study: " + what); };
  if (gains_sets.empty()) fail("no gains set");
  for (const WedgeGainsSet& g : gains_sets) {
    for (const controller::ForcePidGains& a : g.gains.gains) a.validate();
  }
  if (cases.empty()) fail("no smoothing case");
  for (const SmoothingCase& c : cases) {
    if (c.kind == controller::SmoothingKind::kLowPass && !(c.cutoff_hz > 0.0)) {
      fail("low-pass cut-off must be > 0 Hz");
    }
  }
  if (!(frequency_hz > 0.0) || frequency_hz > 10000.0) fail("--freq must be in (0, 10000] Hz");
  if (!(preload_mn > 0.0) || !(reference_mn > 0.0) || preload_mn == reference_mn) {
    fail("preload and reference must be > 0 mN and differ");
  }
  if (!(approach_s > 0.0) || !(step_s > 0.0)) fail("approach and step times must be > 0 s");
  if (seeds < 0 || seeds > 1000) fail("--seeds must be in [0, 1000]");
  if (threads < 0) fail("--threads must be >= 0");
  if (command_delay_periods &&
      (!(*command_delay_periods >= 0.0) || !(*command_delay_periods <= 8.0))) {
    fail("--command-delay must be 0 … 8 periods");
  }
  if (amplifier_cutoff_hz &&
      (!(*amplifier_cutoff_hz >= 0.0) || !std::isfinite(*amplifier_cutoff_hz))) {
    fail("--amplifier-cutoff must be a finite number >= 0 Hz (0: none)");
  }
  if (amplifier_order && (*amplifier_order < 1 || *amplifier_order > 8)) {
    fail("--amplifier-order must be 1 … 8");
  }
  for (double d : margin_grid_delays_periods) {
    if (!(d >= 0.0) || !(d <= 8.0)) fail("margin grid delays must be 0 … 8 periods");
  }
  if (!(margin_grid_amplifier_cutoff_hz > 0.0) || !std::isfinite(margin_grid_amplifier_cutoff_hz) ||
      margin_grid_amplifier_order < 1 || margin_grid_amplifier_order > 8) {
    fail("the margin grid's amplifier needs a cutoff > 0 Hz and an order 1 … 8");
  }
}

std::string FilterStudySummary::case_label(std::size_t k) const {
  const FilterCaseResult& r = results.at(k);
  return options.gains_sets[r.gains_index].label + ", " + r.smoothing.text();
}

FilterStudySummary run_filter_study(const FilterStudyOptions& o) {
  o.validate();
  const auto start = std::chrono::steady_clock::now();
  const controller::CalibrationFile calibration =
      controller::load_calibration_file(o.calibration_file);
  tuning::ForceStepProblem base = tuning::make_force_step_problem(o.rig_file, calibration);
  base.environment = tuning::StepEnvironment::kWedge;
  base.preload_mn = o.preload_mn;
  base.reference_mn = o.reference_mn;
  base.approach_s = o.approach_s;
  base.step_s = o.step_s;
  base.control.frequency_hz = o.frequency_hz;
  base.control.velocity_correction = o.velocity_correction;
  const double T = 1.0 / o.frequency_hz, T0 = 0.02;
  // The rig's command path and amplifier, with the overrides (see the header); the runs see
  // them through the rig itself.
  model::RigParams& rig = base.rig;
  if (o.command_delay_periods) rig.command_path.latency_s = *o.command_delay_periods * T;
  if (o.amplifier_cutoff_hz) rig.sensor.z.amplifier_cutoff_hz = *o.amplifier_cutoff_hz;
  if (o.amplifier_order) rig.sensor.z.amplifier_order = *o.amplifier_order;
  rig.validate();
  base.validate();
  const double spacing = 1.0 / rig.sensor.sample_rate_hz;

  FilterStudySummary s;
  s.options = o;
  s.plant.command_delay_s = rig.command_path.latency_s + 0.5 * rig.command_path.jitter_s;
  s.plant.amplifier_cutoff_hz = rig.sensor.z.amplifier_cutoff_hz;
  s.plant.amplifier_order = rig.sensor.z.amplifier_order;
  // The newest sample readable at t_n: taken at the last DAQ instant ≤ t_n − host latency.
  s.plant.sample_age_s = rig.sensor.host_latency_s > 0.0
                             ? spacing * std::ceil(rig.sensor.host_latency_s / spacing - 1e-9)
                             : 0.0;
  s.plant.validate();
  s.grid_amplifier = s.plant;
  if (!(s.plant.amplifier_cutoff_hz > 0.0)) {
    s.grid_amplifier.amplifier_cutoff_hz = o.margin_grid_amplifier_cutoff_hz;
    s.grid_amplifier.amplifier_order = o.margin_grid_amplifier_order;
  }
  s.step_time_s = o.approach_s;
  for (std::size_t g = 0; g < o.gains_sets.size(); ++g) {
    for (const SmoothingCase& c : o.cases) {
      FilterCaseResult r;
      r.gains_index = g;
      r.smoothing = c;
      s.results.push_back(r);
    }
  }
  // Jobs: every case once without noise (seed 0 below) and for seeds 1…N.
  const int runs_per_case = 1 + o.seeds;
  const std::size_t jobs = s.results.size() * static_cast<std::size_t>(runs_per_case);
  std::vector<tuning::ForceStepResponse> responses(jobs);
  std::vector<std::exception_ptr> errors(jobs);
  std::atomic<std::size_t> next{0};
  auto work = [&]() {
    for (;;) {
      const std::size_t j = next++;
      if (j >= jobs) break;
      try {
        const FilterCaseResult& r = s.results[j / static_cast<std::size_t>(runs_per_case)];
        const int seed = static_cast<int>(j % static_cast<std::size_t>(runs_per_case));
        tuning::ForceStepProblem p = base;
        p.noise = seed > 0;
        p.control.smoothing = r.smoothing.kind;
        p.control.samples = r.smoothing.samples;
        p.control.cutoff_hz = r.smoothing.cutoff_hz;
        const controller::GainsFile& gains = o.gains_sets[r.gains_index].gains;
        p.control.pid_form = gains.form;
        responses[j] = tuning::run_force_step(p, gains.gains[2], seed > 0 ? seed : 1);
      } catch (...) {
        errors[j] = std::current_exception();
      }
    }
  };
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int threads = std::clamp(o.threads > 0 ? o.threads : cores, 1, static_cast<int>(jobs));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }

  const double t0 = o.approach_s, late = t0 + 0.5 * o.step_s;
  const double h = o.reference_mn - o.preload_mn, dir = h > 0 ? 1.0 : -1.0;
  const controller::ChannelCoefficients& z = *calibration.z;
  // The force-feedback velocity limit bounds the force rate the linear model may ask for.
  const double max_rate_mn_s =
      z.stiffness_mn_per_mm(z.lever_arm_mm(0.0)) * base.control.force_velocity_limit_mm_s;
  for (std::size_t ci = 0; ci < s.results.size(); ++ci) {
    FilterCaseResult& r = s.results[ci];
    const controller::GainsFile& gains = o.gains_sets[r.gains_index].gains;
    const bool published_form = gains.form == controller::PidForm::kPublished;
    const double T0_case = published_form ? T : T0;
    r.linear =
        tuning::analyse_linear_loop(gains.gains[2], r.smoothing, T, T0_case, spacing, s.plant);
    for (int amp = 0; amp < 2; ++amp) {
      for (double d : o.margin_grid_delays_periods) {
        tuning::LoopPlant p = amp ? s.grid_amplifier : s.plant;
        if (!amp) p.amplifier_cutoff_hz = 0.0;
        p.command_delay_s = d * T;
        r.margin_grid.push_back(
            tuning::analyse_linear_loop(gains.gains[2], r.smoothing, T, T0_case, spacing, p));
      }
    }
    tuning::StepMetrics sum;
    int used = 0;
    double rms_sum = 0.0;
    for (int seed = 0; seed < runs_per_case; ++seed) {
      const tuning::ForceStepResponse& resp =
          responses[ci * static_cast<std::size_t>(runs_per_case) + static_cast<std::size_t>(seed)];
      if (!resp.completed()) ++r.aborted_runs;
      tuning::StepMetrics m;
      try {
        m = tuning::step_metrics(resp.t_s, resp.force_mn, t0, o.preload_mn, o.reference_mn);
      } catch (const std::invalid_argument&) {
        m.rise_time_s = m.settling_time_s = m.time_to_reach_s = m.mse = kNaN;
        m.overshoot_pct = m.steady_state_error = m.itae = kNaN;
      }
      double sq = 0.0, lo = 1e300, hi = -1e300;
      long n = 0;
      for (std::size_t i = 0; i < resp.t_s.size(); ++i) {
        if (resp.t_s[i] < late) continue;
        const double e = resp.force_mn[i] - o.reference_mn;
        sq += e * e;
        lo = std::min(lo, e);
        hi = std::max(hi, e);
        ++n;
      }
      if (seed == 0) {
        r.clean = m;
        r.t_s = resp.t_s;
        r.clean_mn = resp.force_mn;
        r.clean_crossings =
            band_crossings(resp.t_s, resp.force_mn, t0, o.reference_mn, 0.02 * std::fabs(h), dir);
        r.clean_late_p2p_mn = n > 0 ? hi - lo : kNaN;
      } else {
        if (seed == 1) r.noisy_mn = resp.force_mn;
        sum.rise_time_s += m.rise_time_s;
        sum.settling_time_s += m.settling_time_s;
        sum.overshoot_pct += m.overshoot_pct;
        sum.steady_state_error += m.steady_state_error;
        sum.time_to_reach_s += m.time_to_reach_s;
        sum.mse += m.mse;
        sum.itae += m.itae;
        sum.samples = m.samples;
        rms_sum += n > 0 ? std::sqrt(sq / static_cast<double>(n)) : kNaN;
        ++used;
      }
    }
    if (used > 0) {
      const double w = 1.0 / used;
      for (double* f : {&sum.rise_time_s, &sum.settling_time_s, &sum.overshoot_pct,
                        &sum.steady_state_error, &sum.time_to_reach_s, &sum.mse, &sum.itae}) {
        *f *= w;
      }
      r.noisy = sum;
      r.noisy_late_rms_mn = rms_sum * w;
    } else {
      r.noisy.rise_time_s = r.noisy.settling_time_s = r.noisy.overshoot_pct = kNaN;
      r.noisy.steady_state_error = r.noisy.time_to_reach_s = r.noisy.mse = r.noisy.itae = kNaN;
      r.noisy_late_rms_mn = kNaN;
    }
    // The linear model from the step on, against the noise-free simulation.
    std::size_t first = 0;
    while (first < r.t_s.size() && r.t_s[first] < t0 - 1e-9) ++first;
    const std::vector<double> lin = tuning::linear_step_response(
        gains.gains[2], r.smoothing, T, T0_case, spacing, o.preload_mn, o.reference_mn,
        static_cast<long>(r.t_s.size() - first), max_rate_mn_s, s.plant);
    r.linear_mn.assign(r.t_s.size(), kNaN);
    double sq = 0.0;
    for (std::size_t i = 0; i < lin.size(); ++i) {
      r.linear_mn[first + i] = lin[i];
      sq += (lin[i] - r.clean_mn[first + i]) * (lin[i] - r.clean_mn[first + i]);
    }
    r.linear_vs_sim_rms_mn = lin.empty() ? kNaN : std::sqrt(sq / static_cast<double>(lin.size()));
  }
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

std::string FilterStudySummary::table_markdown() const {
  std::ostringstream t;
  t << "| gains | smoothing | overshoot [%] | rise [s] | settling [s] | band crossings | late p2p "
       "[mN] | noisy overshoot [%] | noisy settling [s] | noisy late RMS [mN] | PM [deg] | "
       "crossover [Hz] | GM | critical G | max \\|z\\| | least-damped pair: zeta | at [Hz] | "
       "linear vs sim RMS [mN] |\n";
  t << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
       "\n";
  for (const FilterCaseResult& r : results) {
    t << "| " << options.gains_sets[r.gains_index].label << " | " << r.smoothing.text() << " | "
      << fixed("%.1f", r.clean.overshoot_pct) << " | " << fixed("%.3f", r.clean.rise_time_s)
      << " | " << fixed("%.3f", r.clean.settling_time_s) << " | " << r.clean_crossings << " | "
      << fixed("%.4f", r.clean_late_p2p_mn) << " | " << fixed("%.1f", r.noisy.overshoot_pct)
      << " | " << fixed("%.3f", r.noisy.settling_time_s) << " | "
      << fixed("%.4f", r.noisy_late_rms_mn) << " | " << fixed("%.1f", r.linear.phase_margin_deg)
      << " | " << fixed("%.2f", r.linear.crossover_hz) << " | "
      << fixed("%.2f", r.linear.gain_margin) << " | " << fixed("%.3f", r.linear.critical_g) << " | "
      << fixed("%.4f", r.linear.largest_pole) << " | " << fixed("%.3f", r.linear.pair_damping)
      << " | " << fixed("%.2f", r.linear.pair_frequency_hz) << " | "
      << fixed("%.4f", r.linear_vs_sim_rms_mn) << (r.aborted_runs ? " (aborted runs)" : "")
      << " |\n";
  }
  return t.str();
}

std::string FilterStudySummary::table_csv() const {
  std::ostringstream t;
  t << "gains,g,ti,td,smoothing,samples,cutoff_hz,clean_overshoot_pct,clean_rise_s,"
       "clean_settling_s,clean_steady_error_mn,clean_mse,band_crossings,clean_late_p2p_mn,"
       "noisy_overshoot_pct,noisy_rise_s,noisy_settling_s,noisy_mse,noisy_late_rms_mn,"
       "phase_margin_deg,crossover_hz,gain_margin,phase_crossover_hz,critical_g,pair_damping,"
       "pair_frequency_hz,largest_pole,linear_vs_sim_rms_mn,aborted_runs\n";
  char buf[768];
  for (const FilterCaseResult& r : results) {
    const WedgeGainsSet& g = options.gains_sets[r.gains_index];
    const controller::ForcePidGains& z = g.gains.gains[2];
    std::snprintf(
        buf, sizeof buf,
        "%s,%.10g,%.10g,%.10g,%s,%zu,%.10g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.6g,"
        "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.8g,%.6g,%d\n",
        g.label.c_str(), z.g, z.ti, z.td, controller::smoothing_kind_name(r.smoothing.kind),
        r.smoothing.samples, r.smoothing.cutoff_hz, r.clean.overshoot_pct, r.clean.rise_time_s,
        r.clean.settling_time_s, r.clean.steady_state_error, r.clean.mse, r.clean_crossings,
        r.clean_late_p2p_mn, r.noisy.overshoot_pct, r.noisy.rise_time_s, r.noisy.settling_time_s,
        r.noisy.mse, r.noisy_late_rms_mn, r.linear.phase_margin_deg, r.linear.crossover_hz,
        r.linear.gain_margin, r.linear.phase_crossover_hz, r.linear.critical_g,
        r.linear.pair_damping, r.linear.pair_frequency_hz, r.linear.largest_pole,
        r.linear_vs_sim_rms_mn, r.aborted_runs);
    t << buf;
  }
  return t.str();
}

std::string FilterStudySummary::margin_grid_markdown() const {
  const std::vector<double>& delays = options.margin_grid_delays_periods;
  const double T = 1.0 / options.frequency_hz;
  std::ostringstream t;
  t << "Linearised loop: phase margin [deg] (zeta of the least-damped closed-loop pair) per "
       "command delay [periods of "
    << core::format("%g", T * 1e3) << " ms], amplifier off and on (Butterworth order "
    << grid_amplifier.amplifier_order << " at "
    << core::format("%g", grid_amplifier.amplifier_cutoff_hz) << " Hz"
    << (plant.amplifier_cutoff_hz > 0.0 ? ", the study's" : ", the grid's default")
    << "); docs/control_laws.md#loop-plant\n\n| gains | smoothing |";
  for (int amp = 0; amp < 2; ++amp) {
    for (double d : delays) {
      t << " " << core::format("%g", d) << (amp ? ", amp on" : ", amp off") << " |";
    }
  }
  t << "\n|---|---|";
  for (std::size_t k = 0; k < 2 * delays.size(); ++k) t << "---:|";
  t << "\n";
  for (const FilterCaseResult& r : results) {
    t << "| " << options.gains_sets[r.gains_index].label << " | " << r.smoothing.text() << " |";
    for (const LinearLoop& l : r.margin_grid) {
      t << " " << fixed("%.1f", l.phase_margin_deg) << " (" << fixed("%.2f", l.pair_damping) << ")"
        << (l.largest_pole >= 1.0 ? " unstable" : "") << " |";
    }
    t << "\n";
  }
  return t.str();
}

std::string FilterStudySummary::report() const {
  const FilterStudyOptions& o = options;
  std::ostringstream p;
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "Filter study (docs/control_laws.md#smoothing): force step %g -> %g mN at t = %g s "
                "on the 5 degree "
                "wedge (the tuner's step, tuning/force_step.h), control program at %g Hz; per "
                "case one noise-free run and %d noisy seeds; %zu runs in %.2f s wall. Band "
                "crossings: passages between reference +2 %% and -2 %% of the step after the "
                "step (noise-free); late: the last %g s.",
                o.preload_mn, o.reference_mn, o.approach_s, o.frequency_hz, o.seeds,
                results.size() * static_cast<std::size_t>(1 + o.seeds), wall_s, 0.5 * o.step_s);
  p << buf;
  const bool plant_on =
      plant.command_delay_s > 0.0 || plant.amplifier_cutoff_hz > 0.0 || plant.sample_age_s > 0.0;
  if (plant_on || o.command_delay_periods || o.amplifier_cutoff_hz || o.amplifier_order) {
    std::snprintf(buf, sizeof buf,
                  " Plant (docs/control_laws.md#loop-plant): %s (%s = %s periods; amplifier %s), "
                  "in the simulated rig and in the linear model.",
                  plant.text().c_str(),
                  o.command_delay_periods ? "--command-delay" : "the rig's latency + jitter/2",
                  core::format("%g", plant.command_delay_s * o.frequency_hz).c_str(),
                  o.amplifier_cutoff_hz || o.amplifier_order ? "from the overrides" : "the rig's");
    p << buf;
  }
  for (const FilterCaseResult& r : results) {
    const bool oscillates =
        r.clean_crossings >= 3 || r.linear.pair_damping < 0.15 || r.linear.largest_pole >= 1.0;
    std::snprintf(
        buf, sizeof buf,
        "\n  %s: noise-free overshoot %s %%, settling %s s, %d band crossing(s); linearised "
        "loop: phase margin %s deg at %s Hz, gain margin %s (oscillates from G = %s), "
        "least-damped closed-loop pair zeta = %s at %s Hz; linear model vs simulation %s mN "
        "RMS -> %s.",
        case_label(static_cast<std::size_t>(&r - results.data())).c_str(),
        fixed("%.1f", r.clean.overshoot_pct).c_str(),
        fixed("%.3f", r.clean.settling_time_s).c_str(), r.clean_crossings,
        fixed("%.1f", r.linear.phase_margin_deg).c_str(),
        fixed("%.2f", r.linear.crossover_hz).c_str(), fixed("%.2f", r.linear.gain_margin).c_str(),
        fixed("%.3f", r.linear.critical_g).c_str(), fixed("%.3f", r.linear.pair_damping).c_str(),
        fixed("%.2f", r.linear.pair_frequency_hz).c_str(),
        fixed("%.4f", r.linear_vs_sim_rms_mn).c_str(),
        oscillates ? "OSCILLATES (lightly damped or unstable)" : "well damped, no oscillation");
    p << buf;
  }
  return p.str();
}

std::string FilterStudySummary::traces_path(const std::string& dir) const {
  return (std::filesystem::path(dir) / "filter_study_traces.tsv").string();
}

void FilterStudySummary::write_files(const std::string& dir, const std::string& metadata) const {
  const std::filesystem::path root(dir);
  std::filesystem::create_directories(root);
  core::write_text_file(
      root / "filter_study.md",
      core::markdown_metadata(metadata) + table_markdown() + "\n" + margin_grid_markdown());
  core::write_text_file(root / "filter_study.csv", metadata + table_csv());
  std::ostringstream t;
  t << metadata << "# time_s";
  for (std::size_t k = 0; k < results.size(); ++k) {
    t << "\tclean_" << k << "\tnoisy_seed1_" << k << "\tlinear_" << k;
  }
  t << "\treference_mn\n";
  std::size_t rows = 0;
  for (const FilterCaseResult& r : results) rows = std::max(rows, r.t_s.size());
  const double T = 1.0 / options.frequency_hz;
  char b[40];
  auto cell = [&](const std::vector<double>& v, std::size_t i) {
    if (i < v.size() && std::isfinite(v[i])) {
      std::snprintf(b, sizeof b, "\t%.6f", v[i]);
      t << b;
    } else {
      t << "\tNaN";
    }
  };
  for (std::size_t i = 0; i < rows; ++i) {
    std::snprintf(b, sizeof b, "%.6f", static_cast<double>(i) * T);
    t << b;
    for (const FilterCaseResult& r : results) {
      cell(r.clean_mn, i);
      cell(r.noisy_mn, i);
      cell(r.linear_mn, i);
    }
    t << '\t'
      << (static_cast<double>(i) * T < step_time_s - 1e-9 ? options.preload_mn
                                                          : options.reference_mn)
      << '\n';
  }
  core::write_text_file(traces_path(dir), t.str());
}

}  // namespace ipamacs::experiments
