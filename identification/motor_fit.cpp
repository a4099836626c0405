#include "identification/motor_fit.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/number_format.h"
#include "core/r_squared.h"
#include "identification/log_table.h"
#include "identification/motor_rig_file.h"
#include "identification/periodogram.h"
#include "model/open_loop.h"
#include "pmd/encoder.h"

namespace ipamacs::identification {

namespace {

using model::StageParams;

struct ParameterInfo {
  MotorParameter id;
  const char* name;
  const char* unit;
  double nominal;  // scale when the start value is 0
};

constexpr ParameterInfo kParameters[] = {
    {MotorParameter::kViscous, "viscous", "N·m·s/rad", 1e-6},
    {MotorParameter::kCoulomb, "coulomb", "N·m", 1e-3},
    {MotorParameter::kStatic, "static", "N·m", 1e-3},
    {MotorParameter::kUpper, "upper", "V", 0.3},
    {MotorParameter::kLower, "lower", "V", 0.3},
    {MotorParameter::kBacklash, "backlash", "rad/s", 1.0},
    {MotorParameter::kResistance, "resistance", "Ω", 4.0},
    {MotorParameter::kInductance, "inductance", "H", 4e-4},
    {MotorParameter::kBackEmf, "ke", "V·s/rad", 0.04},
    {MotorParameter::kInertia, "inertia", "kg·m²", 4e-6},
};

const ParameterInfo& info(MotorParameter p) {
  for (const ParameterInfo& i : kParameters) {
    if (i.id == p) return i;
  }
  throw std::logic_error("unknown motor parameter");
}

double get(const StageParams& s, MotorParameter p) {
  const model::DriveParams& d = s.drive;
  switch (p) {
    case MotorParameter::kViscous:
      return d.friction.viscous_nm_s_per_rad;
    case MotorParameter::kCoulomb:
      return d.friction.coulomb_nm;
    case MotorParameter::kStatic:
      return d.friction.static_nm;
    case MotorParameter::kUpper:
      return d.dead_zone.upper_v;
    case MotorParameter::kLower:
      return d.dead_zone.lower_v;
    case MotorParameter::kBacklash:
      return d.velocity_backlash_rad_s;
    case MotorParameter::kResistance:
      return d.resistance_ohm;
    case MotorParameter::kInductance:
      return d.inductance_h;
    case MotorParameter::kBackEmf:
      return d.back_emf_v_s_per_rad;
    case MotorParameter::kInertia:
      return d.rotor_inertia_kg_m2;
  }
  return 0.0;
}

void set(StageParams& s, MotorParameter p, double v) {
  model::DriveParams& d = s.drive;
  switch (p) {
    case MotorParameter::kViscous:
      d.friction.viscous_nm_s_per_rad = v;
      break;
    case MotorParameter::kCoulomb:
      d.friction.coulomb_nm = v;
      break;
    case MotorParameter::kStatic:
      d.friction.static_nm = v;
      break;
    case MotorParameter::kUpper:
      d.dead_zone.upper_v = v;
      break;
    case MotorParameter::kLower:
      d.dead_zone.lower_v = v;
      break;
    case MotorParameter::kBacklash:
      d.velocity_backlash_rad_s = v;
      break;
    case MotorParameter::kResistance:
      d.resistance_ohm = v;
      break;
    case MotorParameter::kInductance:
      d.inductance_h = v;
      break;
    case MotorParameter::kBackEmf:
      d.back_emf_v_s_per_rad = v;
      d.torque_constant_nm_per_a = v;  // Km = Ke in SI units
      break;
    case MotorParameter::kInertia:
      d.rotor_inertia_kg_m2 = v;
      break;
  }
}

// Physical bounds [lo, hi] in parameter units, from the start (datasheet) value.
void bounds(MotorParameter p, double start, double* lo, double* hi) {
  const double a = std::fabs(start);
  switch (p) {
    case MotorParameter::kViscous:
    case MotorParameter::kCoulomb:
    case MotorParameter::kStatic:
      *lo = 0.0;
      *hi = 20.0 * std::max(a, info(p).nominal);
      return;
    case MotorParameter::kUpper:
      *lo = 0.0;
      *hi = 5.0;
      return;
    case MotorParameter::kLower:
      *lo = -5.0;
      *hi = 0.0;
      return;
    case MotorParameter::kBacklash:
      *lo = 0.0;
      *hi = 100.0;
      return;
    default:  // datasheet quantities: within a factor of 3 of the datasheet
      *lo = a / 3.0;
      *hi = 3.0 * a;
      return;
  }
}

double scale_of(MotorParameter p, double start) {
  const double a = std::fabs(start);
  return a > 0.0 ? a : info(p).nominal;
}

// The free parameters as a point x (in units of their scales) ↔ StageParams.
class Parametrisation {
 public:
  Parametrisation(const StageParams& start, const std::vector<MotorParameter>& free)
      : start_(start), free_(free) {
    static_ratio_ = start.drive.friction.coulomb_nm > 0.0
                        ? start.drive.friction.static_nm / start.drive.friction.coulomb_nm
                        : 1.0;
    tie_static_ = std::find(free.begin(), free.end(), MotorParameter::kCoulomb) != free.end() &&
                  std::find(free.begin(), free.end(), MotorParameter::kStatic) == free.end();
    for (MotorParameter p : free_) {
      const double s = get(start, p);
      scale_.push_back(scale_of(p, s));
      double lo = 0, hi = 0;
      bounds(p, s, &lo, &hi);
      lo_.push_back(lo);
      hi_.push_back(hi);
    }
  }
  std::size_t size() const { return free_.size(); }
  std::vector<double> start_point() const {
    std::vector<double> x;
    for (std::size_t k = 0; k < free_.size(); ++k) x.push_back(get(start_, free_[k]) / scale_[k]);
    return x;
  }
  double lower(std::size_t k) const { return lo_[k] / scale_[k]; }
  double upper(std::size_t k) const { return hi_[k] / scale_[k]; }
  double scale(std::size_t k) const { return scale_[k]; }
  MotorParameter parameter(std::size_t k) const { return free_[k]; }

  /// Parameters at x, clamped into the bounds (numeric differences may step past one).
  StageParams apply(const double* x) const {
    StageParams s = start_;
    for (std::size_t k = 0; k < free_.size(); ++k) {
      set(s, free_[k], std::clamp(x[k] * scale_[k], lo_[k], hi_[k]));
    }
    if (tie_static_) s.drive.friction.static_nm = static_ratio_ * s.drive.friction.coulomb_nm;
    // Stiction below Coulomb friction is not a physical state; hold Ms ≥ Mc.
    s.drive.friction.static_nm = std::max(s.drive.friction.static_nm, s.drive.friction.coulomb_nm);
    return s;
  }
  bool tied_static() const { return tie_static_; }

 private:
  StageParams start_;
  std::vector<MotorParameter> free_;
  std::vector<double> scale_, lo_, hi_;
  double static_ratio_ = 1.0;
  bool tie_static_ = false;
};

// The logged voltage as knots (k·T, U): a sample at t reports the value written at
// the start of the servo cycle containing t.
struct VoltageKnots {
  std::vector<double> t, u;
  VoltageKnots(const SineLog& log, double cycle_s) {
    for (std::size_t n = 0; n < log.time_s.size(); ++n) {
      const double tk = std::floor(log.time_s[n] / cycle_s + 1e-9) * cycle_s;
      if (!t.empty() && tk <= t.back()) {
        u.back() = log.voltage_v[n];  // two samples in one cycle: the same value
        continue;
      }
      t.push_back(tk);
      u.push_back(log.voltage_v[n]);
    }
  }
};

// Cubic (four-point Lagrange) interpolation of the knots, for non-decreasing query
// times. Its error is O(h⁴·U⁗): for a 20 Hz, 6 V sine logged at 1 kHz below 1e-4 V,
// where linear interpolation is off by up to 1e-2 V — enough to bias the weakly
// determined viscous friction (see the header).
class KnotInterpolator {
 public:
  explicit KnotInterpolator(const VoltageKnots& k) : k_(k) {}
  double operator()(double t) {
    const std::vector<double>& kt = k_.t;
    const std::size_t n = kt.size();
    if (t <= kt.front()) return k_.u.front();
    if (t >= kt.back()) return k_.u.back();
    while (i_ + 1 < n && kt[i_ + 1] <= t) ++i_;
    while (i_ > 0 && kt[i_] > t) --i_;
    if (n < 4) {
      const double w = (t - kt[i_]) / (kt[i_ + 1] - kt[i_]);
      return k_.u[i_] + w * (k_.u[i_ + 1] - k_.u[i_]);
    }
    // Knots i−1 … i+2 around [t_i, t_{i+1}), shifted inside at the ends.
    const std::size_t first = std::min(i_ > 0 ? i_ - 1 : 0, n - 4);
    double u = 0.0;
    for (std::size_t a = first; a < first + 4; ++a) {
      double w = 1.0;
      for (std::size_t b = first; b < first + 4; ++b) {
        if (b != a) w *= (t - kt[b]) / (kt[a] - kt[b]);
      }
      u += w * k_.u[a];
    }
    return u;
  }

 private:
  const VoltageKnots& k_;
  std::size_t i_ = 0;
};

// Model run for one log; false if the model rejects the parameters.
bool simulate_into(const StageParams& params, const SineLog& log, const VoltageKnots& knots,
                   std::vector<double>* out) {
  model::OpenLoopOptions o;
  o.input = model::VoltageInput::kServoRegister;
  o.quantise_register = false;  // logged values are register values; the rest estimates
  const double t0 = log.time_s.front();
  const double dt = (log.time_s.back() - t0) / static_cast<double>(log.time_s.size() - 1);
  o.sample_rate_hz = 1.0 / dt;
  o.duration_s = log.time_s.back() - t0;
  const pmd::Encoder enc(static_cast<std::int32_t>(params.counts_per_rev),
                         params.drive.pitch_rev_per_mm);
  const double half_count = 0.5 / enc.counts_per_mm();
  KnotInterpolator u(knots);
  out->assign(log.time_s.size(), 0.0);
  std::size_t n = 0;
  try {
    model::run_open_loop(
        params, [&](double t) { return u(t + t0); }, o,
        [&](const model::OpenLoopSample& s) {
          if (n < out->size()) (*out)[n++] = s.encoder_exact_mm - half_count;
        });
  } catch (const std::exception&) {
    return false;
  }
  // The uniform grid of the model run against the log's times: for logs with a
  // constant rate (every logger here) they coincide; fill a short tail if rounding
  // left one sample out.
  for (; n < out->size(); ++n) (*out)[n] = n > 0 ? (*out)[n - 1] : 0.0;
  return true;
}

void require_uniform(const SineLog& log) {
  const std::size_t n = log.time_s.size();
  // The median interval, not the mean: one missing line shifts the mean, and every interval
  // would then look wrong from the first on; the median still points at the gap.
  std::vector<double> intervals(n - 1);
  for (std::size_t k = 1; k < n; ++k) intervals[k - 1] = log.time_s[k] - log.time_s[k - 1];
  std::nth_element(intervals.begin(), intervals.begin() + (n - 1) / 2, intervals.end());
  const double dt = intervals[(n - 1) / 2];
  for (std::size_t k = 1; k < n; ++k) {
    if (std::fabs(log.time_s[k] - log.time_s[k - 1] - dt) > 1e-3 * dt) {
      throw std::invalid_argument(
          log.where(k) + ": the motor fit needs a constant sample rate (interval " +
          std::to_string(log.time_s[k] - log.time_s[k - 1]) + " s, expected " + std::to_string(dt) +
          " s): a line missing or a pause in the logging?");
    }
  }
}

// Window of the velocity residual in samples (≥ 1), or 0 for position residuals.
std::size_t residual_window(const SineLog& log, const MotorFitOptions& o) {
  if (o.match == ResidualKind::kPosition) return 0;
  const double dt =
      (log.time_s.back() - log.time_s.front()) / static_cast<double>(log.time_s.size() - 1);
  const auto w = static_cast<std::size_t>(std::lround(o.window_s / dt));
  return std::clamp<std::size_t>(w, 1, log.time_s.size() / 4);
}

void residuals_of(const std::vector<double>& sim, const std::vector<double>& logged,
                  std::size_t window, double counts_per_mm, double* r) {
  if (window == 0) {
    for (std::size_t n = 0; n < sim.size(); ++n) r[n] = (sim[n] - logged[n]) * counts_per_mm;
    return;
  }
  for (std::size_t n = window; n < sim.size(); ++n) {
    r[n - window] = ((sim[n] - sim[n - window]) - (logged[n] - logged[n - window])) * counts_per_mm;
  }
}

enum class Loss { kHuber, kCauchy };

// The robust loss applied per sample, as a residual: r̃ = sign(r)·√ρ(r²), so that
// Σ r̃² = Σ ρ(r²). (A Ceres LossFunction acts on a residual block's whole squared
// norm, and a block here is a whole log: one model run yields all its residuals.)
// Both transforms are C¹ with r̃ ≈ r for |r| ≪ a, so the Gauss-Newton model of r̃
// downweights outliers by dr̃/dr (Huber: a/r̃; Cauchy: ∝ 1/r).
double robust(double r, Loss loss, double a) {
  const double m = std::fabs(r);
  double t = m;
  if (loss == Loss::kHuber) {
    if (m > a) t = std::sqrt(2.0 * a * m - a * a);
  } else {
    t = a * std::sqrt(std::log1p((r / a) * (r / a)));
  }
  return r < 0.0 ? -t : t;
}

struct LogResidual {
  const Parametrisation* param;
  const SineLog* log;
  const VoltageKnots* knots;
  double counts_per_mm;
  std::size_t window;
  Loss loss;
  double loss_scale;
  std::atomic<long>* simulations;
  bool operator()(double const* const* x, double* residuals) const {
    std::vector<double> sim;
    if (!simulate_into(param->apply(x[0]), *log, *knots, &sim)) return false;
    simulations->fetch_add(1, std::memory_order_relaxed);
    residuals_of(sim, log->position_mm, window, counts_per_mm, residuals);
    const std::size_t n = sim.size() - window;
    for (std::size_t k = 0; k < n; ++k) residuals[k] = robust(residuals[k], loss, loss_scale);
    return true;
  }
};

double r_squared_of(const std::vector<double>& y, const std::vector<double>& y_hat,
                    const std::vector<char>& use) {
  return core::r_squared_where(y, y_hat, [&use](std::size_t k) { return use[k] != 0; });
}

std::vector<double> central_velocity(const std::vector<double>& x, const std::vector<double>& t,
                                     std::size_t half) {
  std::vector<double> v(x.size(), 0.0);
  for (std::size_t k = half; k + half < x.size(); ++k) {
    v[k] = (x[k + half] - x[k - half]) / (t[k + half] - t[k - half]);
  }
  return v;
}

LogFitQuality quality(const SineLog& log, const std::vector<double>& sim,
                      const std::vector<double>& sim_start, double counts_per_mm) {
  LogFitQuality q;
  q.name = log.name;
  q.frequency_hz = log.frequency_hz();
  q.samples = static_cast<long>(sim.size());
  std::vector<double> r(sim.size());
  for (std::size_t n = 0; n < sim.size(); ++n) {
    r[n] = (sim[n] - log.position_mm[n]) * counts_per_mm;
  }
  std::vector<double> a(r.size());
  for (std::size_t n = 0; n < r.size(); ++n) a[n] = std::fabs(r[n]);
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  const double mad = a[a.size() / 2];
  const double limit = std::max(20.0, 8.0 * mad);
  std::vector<char> use(r.size(), 1);
  double sq = 0;
  for (std::size_t n = 0; n < r.size(); ++n) {
    if (std::fabs(r[n]) > limit) {
      use[n] = 0;
      ++q.outliers;
    } else {
      sq += r[n] * r[n];
    }
  }
  q.rms_counts = std::sqrt(sq / static_cast<double>(r.size() - q.outliers));
  q.r2_position = r_squared_of(log.position_mm, sim, use);
  q.r2_start = r_squared_of(log.position_mm, sim_start, use);
  // Velocity over ±5 ms (at least ±1 sample); outliers spoil the windows around them.
  const double dt = (log.time_s.back() - log.time_s.front()) / static_cast<double>(sim.size() - 1);
  const std::size_t half =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(5e-3 / dt)));
  const std::vector<double> v_log = central_velocity(log.position_mm, log.time_s, half);
  const std::vector<double> v_sim = central_velocity(sim, log.time_s, half);
  std::vector<char> use_v(r.size(), 0);
  for (std::size_t k = half; k + half < r.size(); ++k) use_v[k] = use[k - half] && use[k + half];
  q.r2_velocity = r_squared_of(v_log, v_sim, use_v);
  return q;
}

// The residuals are not independent (amplifier noise drives velocity errors that last
// a mechanical time constant; each reading enters two windows), so (JᵀJ)⁻¹·σ̂² would
// understate the uncertainty. Scalar long-run-variance correction (Bartlett weights,
// as Newey–West): σ̂² is multiplied by τ = 1 + 2·Σₖ (1 − k/(L+1))·ρₖ over lags ≤ L.
double correlation_factor(ceres::Problem* problem, long count) {
  std::vector<double> r;
  double cost = 0.0;
  if (!problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, &r, nullptr, nullptr) ||
      static_cast<long>(r.size()) != count || count < 10) {
    return 1.0;
  }
  const std::size_t n = r.size();
  const std::size_t lags = std::min<std::size_t>(200, n / 10);
  double c0 = 0.0;
  for (double v : r) c0 += v * v;
  if (!(c0 > 0.0)) return 1.0;
  double tau = 1.0;
  for (std::size_t k = 1; k <= lags; ++k) {
    double ck = 0.0;
    for (std::size_t t = k; t < n; ++t) ck += r[t] * r[t - k];
    tau += 2.0 * (1.0 - static_cast<double>(k) / static_cast<double>(lags + 1)) * ck / c0;
  }
  return std::max(1.0, tau);
}

}  // namespace

std::string SineLog::where(std::size_t k) const {
  const std::string who = name.empty() ? std::string("log") : name;
  if (lines.size() == time_s.size() && k < lines.size()) {
    return who + ":" + std::to_string(lines[k]);
  }
  return who + ": sample " + std::to_string(k + 1);
}

void SineLog::validate() const {
  const std::string who = name.empty() ? std::string("log") : name;
  if (time_s.size() < 20) throw std::invalid_argument(who + ": too few samples (need 20)");
  if (voltage_v.size() != time_s.size() || position_mm.size() != time_s.size()) {
    throw std::invalid_argument(who + ": columns of unequal length");
  }
  for (std::size_t k = 0; k < time_s.size(); ++k) {
    if (!std::isfinite(time_s[k]) || !std::isfinite(voltage_v[k]) ||
        !std::isfinite(position_mm[k])) {
      throw std::invalid_argument(where(k) + ": not finite");
    }
    if (k > 0 && !(time_s[k] > time_s[k - 1])) {
      throw std::invalid_argument(where(k) + ": time does not increase");
    }
  }
}

double SineLog::frequency_hz() const { return dominant_frequency_hz(time_s, voltage_v); }

SineLog load_sine_log(const std::string& path, const std::string& time_column,
                      const std::string& voltage_column, const std::string& position_column) {
  const LogTable t = load_log_table(path);
  SineLog log;
  log.name = path;
  const std::size_t ti = t.find(time_column);
  t.require_increasing(ti);
  log.time_s = t.column(ti);
  log.voltage_v = t.column(t.find(voltage_column));
  log.position_mm = t.column(t.find(position_column));
  log.lines = t.lines;
  log.axis = t.meta("axis");
  // Positions relative to the first sample: the model starts at rest at 0.
  const double p0 = log.position_mm.empty() ? 0.0 : log.position_mm.front();
  log.first_position_mm = p0;
  for (double& p : log.position_mm) p -= p0;
  if (log.time_s.size() < 20) throw LogError(path + ": too few samples for a motor fit (need 20)");
  return log;
}

const char* parameter_name(MotorParameter p) { return info(p).name; }
const char* parameter_unit(MotorParameter p) { return info(p).unit; }

std::vector<MotorParameter> parse_free_parameters(const std::string& text) {
  std::vector<MotorParameter> out;
  auto add = [&](MotorParameter p) {
    if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
  };
  std::stringstream ss(text);
  std::string word;
  while (std::getline(ss, word, ',')) {
    word.erase(0, word.find_first_not_of(" \t"));
    word.erase(word.find_last_not_of(" \t") + 1);
    if (word.empty()) continue;
    if (word == "deadzone" || word == "dead_zone") {
      add(MotorParameter::kUpper);
      add(MotorParameter::kLower);
      continue;
    }
    bool found = false;
    for (const ParameterInfo& i : kParameters) {
      if (word == i.name) {
        add(i.id);
        found = true;
      }
    }
    if (!found) {
      std::string known = "deadzone";
      for (const ParameterInfo& i : kParameters) known += std::string(", ") + i.name;
      throw std::invalid_argument("unknown motor parameter '" + word + "' (known: " + known + ")");
    }
  }
  if (out.empty()) throw std::invalid_argument("no free motor parameter given");
  return out;
}

void MotorFitOptions::validate() const {
  if (free.empty()) throw std::invalid_argument("motor fit: no free parameter");
  for (std::size_t i = 0; i < free.size(); ++i) {
    for (std::size_t j = i + 1; j < free.size(); ++j) {
      if (free[i] == free[j]) {
        throw std::invalid_argument(std::string("motor fit: parameter '") +
                                    parameter_name(free[i]) + "' given twice");
      }
    }
  }
  if (!(loss_scale_counts > 0.0)) throw std::invalid_argument("motor fit: loss scale must be > 0");
  if (max_iterations < 1) throw std::invalid_argument("motor fit: max iterations must be >= 1");
  if (!(function_tolerance > 0.0) || !(parameter_tolerance > 0.0)) {
    throw std::invalid_argument("motor fit: tolerances must be > 0");
  }
  if (threads < 0) throw std::invalid_argument("motor fit: threads must be >= 0");
}

std::vector<double> simulate_log(const model::StageParams& params, const SineLog& log) {
  log.validate();
  require_uniform(log);
  const VoltageKnots knots(log, params.units.cycle_s);
  std::vector<double> out;
  if (!simulate_into(params, log, knots, &out)) {
    throw std::invalid_argument(log.name + ": the drive model rejects these parameters");
  }
  return out;
}

MotorFitResult fit_motor(const std::vector<SineLog>& logs, const model::StageParams& start,
                         const MotorFitOptions& options) {
  // Ceres logs through glog to stderr ("Covariance matrix is near rank deficient", …); the fit
  // reports what matters itself (covariance_ok, termination), so glog stays silent but for
  // fatal errors.
  static std::once_flag quiet;
  std::call_once(quiet, [] { FLAGS_minloglevel = google::GLOG_FATAL; });
  options.validate();
  start.validate();
  if (logs.empty()) throw std::invalid_argument("motor fit: no log");
  for (const SineLog& log : logs) {
    log.validate();
    require_uniform(log);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const Parametrisation param(start, options.free);
  const pmd::Encoder enc(static_cast<std::int32_t>(start.counts_per_rev),
                         start.drive.pitch_rev_per_mm);
  std::vector<VoltageKnots> knots;
  knots.reserve(logs.size());
  for (const SineLog& log : logs) knots.emplace_back(log, start.units.cycle_s);

  std::vector<double> x = param.start_point();
  std::atomic<long> simulations{0};
  long total_residuals = 0;
  auto make_problem = [&](Loss loss) {
    auto problem = std::make_unique<ceres::Problem>();
    total_residuals = 0;
    for (std::size_t i = 0; i < logs.size(); ++i) {
      ceres::NumericDiffOptions nd;
      nd.relative_step_size = 1e-3;
      const std::size_t window = residual_window(logs[i], options);
      const auto count = static_cast<int>(logs[i].time_s.size() - window);
      auto* cost = new ceres::DynamicNumericDiffCostFunction<LogResidual, ceres::CENTRAL>(
          new LogResidual{&param, &logs[i], &knots[i], enc.counts_per_mm(), window, loss,
                          options.loss_scale_counts, &simulations},
          ceres::TAKE_OWNERSHIP, nd);
      cost->AddParameterBlock(static_cast<int>(param.size()));
      cost->SetNumResiduals(count);
      total_residuals += count;
      problem->AddResidualBlock(cost, nullptr, x.data());
    }
    for (std::size_t k = 0; k < param.size(); ++k) {
      problem->SetParameterLowerBound(x.data(), static_cast<int>(k), param.lower(k));
      problem->SetParameterUpperBound(x.data(), static_cast<int>(k), param.upper(k));
    }
    return problem;
  };

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.num_threads = options.threads > 0
                       ? options.threads
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // With bounds, Ceres follows each trust-region step by a projected line search whose
  // every trial costs a Jacobian (2k+1 model runs per log); projecting the step onto
  // the bounds alone is enough here and halves the wall time.
  so.max_num_line_search_step_size_iterations = 0;
  so.minimizer_progress_to_stdout = options.progress;
  so.logging_type = options.progress ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  // Stage 1, Huber: convex in the residual, so it converges from far off while
  // bounding what a glitch can pull. Stage 2, Cauchy from there: a glitch's pull
  // vanishes (ψ(r) ∝ 1/r) instead of staying at the Huber scale, which matters for
  // the weakly determined parameters.
  ceres::Solver::Summary huber;
  std::unique_ptr<ceres::Problem> problem = make_problem(Loss::kHuber);
  ceres::Solve(so, problem.get(), &huber);
  if (!huber.IsSolutionUsable()) throw std::runtime_error("motor fit failed: " + huber.message);
  ceres::Solver::Summary summary;
  problem = make_problem(Loss::kCauchy);
  ceres::Solve(so, problem.get(), &summary);

  MotorFitResult r;
  r.start = start;
  r.fitted = param.apply(x.data());
  r.iterations = static_cast<int>(huber.iterations.size() + summary.iterations.size()) - 2;
  r.residual_evaluations = huber.num_residual_evaluations + summary.num_residual_evaluations;
  r.jacobian_evaluations = huber.num_jacobian_evaluations + summary.num_jacobian_evaluations;
  r.initial_cost = huber.initial_cost;
  r.huber_cost = huber.final_cost;
  r.final_cost = summary.final_cost;
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  r.termination = summary.message;
  char matched[96];
  if (options.match == ResidualKind::kPosition) {
    std::snprintf(matched, sizeof matched, "encoder position");
  } else {
    std::snprintf(matched, sizeof matched, "encoder travel over %.3g ms (velocity)",
                  1e3 * options.window_s);
  }
  r.matched = matched;
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("motor fit failed: " + summary.message);
  }

  // Covariance of x, scaled to parameter units and by the residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = 0;  // a direction the data do not determine: no covariance
  co.num_threads = so.num_threads;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  std::vector<double> cov(param.size() * param.size(), 0.0);
  r.covariance_ok = covariance.Compute(blocks, problem.get()) &&
                    covariance.GetCovarianceBlock(x.data(), x.data(), cov.data());
  const double dof = static_cast<double>(total_residuals - static_cast<long>(param.size()));
  r.correlation_factor = correlation_factor(problem.get(), total_residuals);
  const double sigma2 = dof > 0 ? 2.0 * summary.final_cost / dof * r.correlation_factor : 0.0;
  for (std::size_t k = 0; k < param.size(); ++k) {
    FittedValue v;
    v.parameter = param.parameter(k);
    v.start = get(start, v.parameter);
    v.value = get(r.fitted, v.parameter);
    const double var = cov[k * param.size() + k];
    v.standard_error = r.covariance_ok && var > 0 ? std::sqrt(var * sigma2) * param.scale(k) : 0.0;
    const double tol = 1e-6 * (param.upper(k) - param.lower(k));
    v.at_bound = x[k] <= param.lower(k) + tol || x[k] >= param.upper(k) - tol;
    const double se_scaled = r.covariance_ok && var > 0 ? std::sqrt(var * sigma2) : 0.0;
    v.near_bound = !v.at_bound && se_scaled > 0.0 &&
                   std::min(x[k] - param.lower(k), param.upper(k) - x[k]) < se_scaled;
    r.values.push_back(v);
  }
  if (r.covariance_ok) {
    const std::size_t p = param.size();
    r.correlation.assign(p * p, 0.0);
    for (std::size_t i = 0; i < p; ++i) {
      for (std::size_t j = 0; j < p; ++j) {
        const double d = std::sqrt(cov[i * p + i] * cov[j * p + j]);
        r.correlation[i * p + j] = i == j ? 1.0 : d > 0 ? cov[i * p + j] / d : 0.0;
      }
    }
  }
  for (std::size_t i = 0; i < logs.size(); ++i) {
    std::vector<double> sim, sim0;
    simulate_into(r.fitted, logs[i], knots[i], &sim);
    simulate_into(start, logs[i], knots[i], &sim0);
    r.logs.push_back(quality(logs[i], sim, sim0, enc.counts_per_mm()));
  }
  r.simulations = simulations.load();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

std::string MotorFitResult::report() const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "motor fit: %zu free parameters, %zu log(s), %d iterations (%d residual, %d "
                "Jacobian evaluations), %ld model runs, %.2f s; %s\n",
                values.size(), logs.size(), iterations, residual_evaluations, jacobian_evaluations,
                simulations, wall_s, converged ? "converged" : "NOT converged");
  out += line;
  std::snprintf(line, sizeof line,
                "  matched: %s; cost ½·Σρ(r²), r in counts: Huber %.6g -> %.6g, then Cauchy "
                "-> %.6g\n",
                matched.c_str(), initial_cost, huber_cost, final_cost);
  out += line;
  out += "  termination: " + termination + "\n";
  std::snprintf(line, sizeof line, "  %-11s %14s %14s %14s %8s  %s\n", "parameter", "start",
                "fitted", "std. error", "rel.", "unit");
  out += line;
  for (const FittedValue& v : values) {
    // Without a covariance there is no standard error: "n/a", not a made-up 0.
    const std::string se =
        covariance_ok ? core::format("%14.3g", v.standard_error) : core::format("%14s", "n/a");
    const std::string rel =
        !covariance_ok   ? core::format("%8s", "n/a")
        : v.value != 0.0 ? core::format("%7.2f%%", 100.0 * v.standard_error / std::fabs(v.value))
                         : core::format("%8s", "n/a");
    std::snprintf(line, sizeof line, "  %-11s %14.6g %14.6g %s %s  %s%s\n",
                  parameter_name(v.parameter), v.start, v.value, se.c_str(), rel.c_str(),
                  parameter_unit(v.parameter), v.at_bound ? "  (at its bound)" : "");
    out += line;
  }
  if (!covariance_ok) {
    out += "  (covariance not available: the Jacobian is rank deficient)\n";
  } else {
    std::snprintf(line, sizeof line,
                  "  std. errors: Ceres covariance × σ̂², σ̂² inflated ×%.1f for the residuals' "
                  "correlation\n",
                  correlation_factor);
    out += line;
  }
  out +=
      "  fit per log (R² of docs/protocols.md#r2: simulated encoder position, and its 10 ms "
      "velocity):\n";
  std::snprintf(line, sizeof line, "  %-34s %8s %10s %10s %10s %10s %8s\n", "log", "f [Hz]",
                "R² start", "R² pos", "R² vel", "RMS [cnt]", "outliers");
  out += line;
  for (const LogFitQuality& q : logs) {
    std::string name = q.name;
    if (name.size() > 34) name = "…" + name.substr(name.size() - 33);
    std::snprintf(line, sizeof line, "  %-34s %8.3g %10.5f %10.5f %10.5f %10.2f %8ld\n",
                  name.c_str(), q.frequency_hz, q.r2_start, q.r2_position, q.r2_velocity,
                  q.rms_counts, q.outliers);
    out += line;
  }
  return out;
}

std::string MotorFitResult::rig_file(const std::string& base_rig, model::Axis axis,
                                     const std::vector<std::string>& sources) const {
  return motor_rig_file(*this, base_rig, axis, sources);
}

}  // namespace ipamacs::identification
