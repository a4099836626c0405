#include "controller/control_program.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "controller/in_flight_commands.h"
#include "controller/period_safety.h"
#include "controller/position_tracking.h"
#include "controller/surface_feedforward.h"
#include "controller/velocity_correction.h"

namespace ipamacs::controller {
namespace {

hw::MotionMode motion_mode(ModeKind kind) {
  switch (kind) {
    case ModeKind::kFormula:
      return hw::MotionMode::kFormula;
    case ModeKind::kForce:
      return hw::MotionMode::kForce;
    default:
      return hw::MotionMode::kAbsolute;
  }
}

}  // namespace

namespace {

constexpr const char* kAxisName = "xyz";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Axis → force channel (0 lateral X, 1 normal Z); Y has none.
constexpr int kChannelOfAxis[3] = {0, -1, 1};

const std::optional<ChannelCoefficients>& coefficients(const std::optional<CalibrationFile>& c,
                                                       int channel) {
  static const std::optional<ChannelCoefficients> kNone;
  if (!c) return kNone;
  return channel == 0 ? c->x : c->z;
}

std::string at(const PatternFile& f, int line, int column) {
  return f.source + ":" + std::to_string(line) + ":" + std::to_string(column);
}

// Periods a pattern of `duration_ms` runs at period T (what run() does).
long periods_of(int duration_ms, double T) { return std::lround(duration_ms * 1e-3 / T); }

// Times at which a pattern's expressions are checked: every period start k·T the run
// evaluates (and t_exc), and a grid of at most 1 ms between them (at most kMaxDense points
// per pattern and axis), so that what lies between the periods is seen too.
template <typename Visit>
bool scan_times(double t_exc, double T, const Visit& visit) {
  constexpr double kMaxDense = 2e6;
  const double h = std::max(std::min(T, 1e-3), t_exc / kMaxDense);
  const long dense = static_cast<long>(std::ceil(t_exc / h));
  for (long k = 0; k <= dense; ++k) {
    if (!visit(std::min(k * h, t_exc))) return false;
  }
  const long periods = std::lround(t_exc / T);
  for (long k = 0; k <= periods; ++k) {
    if (!visit(k * T)) return false;
  }
  return true;
}

}  // namespace

void ControlOptions::validate() const {
  if (!(frequency_hz > 0.0) || frequency_hz > 10000.0) {
    throw std::invalid_argument("operation frequency must be in (0, 10000] Hz");
  }
  if (!(cutoff_hz > 0.0)) throw std::invalid_argument("low-pass cut-off must be > 0 Hz");
  if (!(force_velocity_limit_mm_s > 0.0)) {
    throw std::invalid_argument("force-feedback velocity limit must be > 0");
  }
  if (!(force_limit_mn > 0.0)) throw std::invalid_argument("force limit must be > 0 mN");
  if (!(tare_s >= 0.0)) throw std::invalid_argument("tare time must be >= 0");
  if (!(following_error_limit_mm >= 0.0)) {
    throw std::invalid_argument("following-error limit must be >= 0 mm (0: no limit)");
  }
  if (!(max_tracking_error_mm >= 0.0) || !std::isfinite(max_tracking_error_mm)) {
    throw std::invalid_argument("max tracking error must be >= 0 mm (0: no limit)");
  }
  if (!(command_latency_s >= 0.0) || command_latency_s > 1.0) {
    throw std::invalid_argument("command latency must be in [0, 1] s");
  }
  if (!(sensor_lag_s >= 0.0) || sensor_lag_s > 1.0) {
    throw std::invalid_argument("sensor lag must be in [0, 1] s");
  }
  if (max_missed_deadlines < 0) {
    throw std::invalid_argument("max missed deadlines must be >= 0 (0: never stop)");
  }
  for (const ForcePidGains& g : gains) g.validate();
}

double reading_lag_s(const ControlOptions& options, double sample_rate_hz) {
  const double period_samples = sample_rate_hz / options.frequency_hz;
  const double n = static_cast<double>(options.samples);
  const double window = options.samples == 0               ? period_samples
                        : options.smoothing_across_periods ? n
                                                           : std::min(n, period_samples);
  return smoothing_delay_s(options.smoothing, window, sample_rate_hz, options.cutoff_hz) +
         1.0 / sample_rate_hz + options.sensor_lag_s;
}

std::size_t camera_buffer_samples(double rate_hz) {
  if (rate_hz <= 100.0) return 1000;
  if (rate_hz <= 10e3) return 10000;
  if (rate_hz <= 1e6) return 100000;
  return 1000000;
}

std::vector<CheckIssue> check_program(const PatternFile& f,
                                      const std::optional<CalibrationFile>& calibration,
                                      const ControlOptions& options, const hw::RigHandles& rig,
                                      bool start_positions_known) {
  std::vector<CheckIssue> issues;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    issues.push_back({"options", e.what()});
  }
  if (f.patterns.empty()) issues.push_back({f.source + ":1:1", "no pattern in file"});
  const double period = 1.0 / options.frequency_hz;
  // Forces are logged whenever the rig has force channels: calibration needed.
  for (int ch = 0; ch < 2; ++ch) {
    const int axis = ch == 0 ? 0 : 2;
    if (rig.force && rig.force->has_channel(axis) && !coefficients(calibration, ch)) {
      issues.push_back({calibration ? calibration->source : std::string("--calib"),
                        std::string("no ") + (ch == 0 ? "x-koef" : "z-koef") +
                            " entry: the rig's " + (ch == 0 ? "lateral" : "normal") +
                            " force channel needs a calibration"});
    }
  }
  // The calibration's physical sense over every lever arm the Y travel allows (the force is
  // U / (U/F), the force PID divides by k_F): only where the rig's force channels use it.
  if (calibration && rig.force) {
    double y_min = 0.0, y_max = 0.0;
    if (rig.axes[1]) {
      const hw::TravelLimits y = rig.axes[1]->travel_limits();
      y_min = y.min_mm;
      y_max = y.max_mm;
    }
    for (const CalibrationProblem& p : calibration_sense_problems(*calibration, y_min, y_max)) {
      issues.push_back({p.where, p.message});
    }
  }
  // Positions in the axes' frame; abs() targets are relative to the zero position.
  std::array<double, 3> zero{0, 0, 0}, intended{};
  // Where an axis will stand is unknown until it is referenced (hardware prepared later),
  // a zero position is given or an abs() move puts it somewhere: relative formulas are not
  // range-checked before that.
  std::array<bool, 3> known{};
  known.fill(start_positions_known || options.zero_mm.has_value());
  if (options.zero_mm) zero = *options.zero_mm;
  for (int a = 0; a < 3; ++a) {
    intended[a] = options.zero_mm ? zero[a] : (rig.axes[a] ? rig.axes[a]->position_mm() : 0.0);
    if (options.zero_mm && rig.axes[a]) {
      const hw::TravelLimits lim = rig.axes[a]->travel_limits();
      if (zero[a] < lim.min_mm || zero[a] > lim.max_mm) {
        issues.push_back(
            {"--zero", std::string("zero position of ") + kAxisName[a] + " is outside the travel"});
      }
    }
  }
  // One compiled copy of each distinct expression text (long generated files repeat them).
  std::unordered_map<std::string, std::unique_ptr<Expression>> cache;
  auto compiled = [&cache](const std::string& text) -> const Expression& {
    std::unique_ptr<Expression>& e = cache[text];
    if (!e) e = std::make_unique<Expression>(text);  // throws: not cached
    return *e;
  };
  for (const Pattern& p : f.patterns) {
    const double t_exc = p.duration_ms * 1e-3;
    const long periods = periods_of(p.duration_ms, period);
    if (periods == 0) {
      std::ostringstream m;
      m << "dt=" << p.duration_ms << " ms is shorter than half a control period (" << period * 1e3
        << " ms at " << options.frequency_hz
        << " Hz): the pattern would run no period at all; make dt at least "
        << std::ceil(period * 500.0) << " ms or raise --freq";
      issues.push_back({at(f, p.line, p.column), m.str()});
      continue;
    }
    // Camera buffer (docs/control_laws.md#camera-trigger).
    if (p.video_rate_hz > 0) {
      const double frames = p.video_rate_hz * t_exc;
      const std::size_t buffer = camera_buffer_samples(p.video_rate_hz);
      if (frames > static_cast<double>(buffer)) {
        std::ostringstream m;
        m << "videoRate=" << p.video_rate_hz << " for " << p.duration_ms << " ms needs " << frames
          << " frames but the trigger buffer at this rate holds " << buffer;
        issues.push_back({at(f, p.line, p.column), m.str()});
      }
    }
    for (int a = 0; a < 3; ++a) {
      const AxisMode& m = p.axes[a];
      const std::string where = at(f, m.line, m.column);
      const hw::MotionAxis* axis = rig.axes[a];
      if (!axis) continue;
      const hw::TravelLimits lim = axis->travel_limits();
      const double vmax = axis->max_velocity_mm_s();
      const std::string name = std::string("f") + kAxisName[a] + "(t)";
      if (m.kind == ModeKind::kForce) {
        if (!rig.force || !rig.force->has_channel(a)) {
          issues.push_back({where, "F() on " + name + ": this rig has no force channel along " +
                                       std::string(1, kAxisName[a])});
        }
        // The reference over the whole pattern: finite, and inside the force limit (a
        // reference the run may never reach, since reaching it stops the run).
        try {
          const Expression& e = compiled(m.expression);
          double bad_t = 0.0, bad_v = 0.0;
          const bool ok = scan_times(periods * period, period, [&](double t) {
            const double v = e(t);
            if (std::isfinite(v) && std::fabs(v) < options.force_limit_mn) return true;
            bad_t = t;
            bad_v = v;
            return false;
          });
          if (!ok) {
            std::ostringstream s;
            if (!std::isfinite(bad_v)) {
              s << name << " force reference F(" << m.expression
                << ") is not finite at t = " << bad_t << " s (value " << bad_v << ")";
            } else {
              s << name << " force reference F(" << m.expression << ") is " << bad_v
                << " mN at t = " << bad_t << " s, not inside the force limit ±"
                << options.force_limit_mn
                << " mN (--force-limit): the run would stop on reaching it";
            }
            issues.push_back({where, s.str()});
          }
        } catch (const ExpressionError& e) {
          issues.push_back({at(f, m.line, m.column + e.column() - 1), e.what()});
        }
        known[a] = false;  // positions under force feedback are not known in advance
        continue;
      }
      if (m.kind == ModeKind::kAbsolute) {
        const double target = zero[a] + m.absolute_mm;
        const bool from_known = known[a];
        known[a] = true;
        if (target < lim.min_mm || target > lim.max_mm) {
          std::ostringstream s;
          s << name << " abs(" << m.absolute_mm << ") is outside the travel "
            << lim.min_mm - zero[a] << " … " << lim.max_mm - zero[a]
            << " mm around the zero position";
          issues.push_back({where, s.str()});
        }
        if (from_known && t_exc > 0 && std::fabs(target - intended[a]) / t_exc > vmax) {
          std::ostringstream s;
          s << name << " abs(" << m.absolute_mm << ") in " << p.duration_ms << " ms needs "
            << std::fabs(target - intended[a]) / t_exc << " mm/s, above the axis limit " << vmax
            << " mm/s";
          issues.push_back({where, s.str()});
        }
        intended[a] = target;
        continue;
      }
      // Position formula: relative to where the pattern starts.
      try {
        const Expression& e = compiled(m.expression);
        const double f0 = e(0.0);
        const long steps = periods;
        double worst_v = 0.0, lo = intended[a], hi = intended[a], prev = f0;
        double bad_t = 0.0, bad_v = 0.0;
        const bool finite = scan_times(steps * period, period, [&](double t) {
          const double v = e(t);
          if (std::isfinite(v)) return true;
          bad_t = t;
          bad_v = v;
          return false;
        });
        if (!finite) {
          std::ostringstream s;
          s << name << " is not finite at t = " << bad_t << " s (value " << bad_v << ")";
          issues.push_back({where, s.str()});
          known[a] = false;
          continue;
        }
        for (long k = 1; k <= steps; ++k) {
          const double v = e(k * period);
          worst_v = std::max(worst_v, std::fabs(v - prev) / period);
          lo = std::min(lo, intended[a] + v - f0);
          hi = std::max(hi, intended[a] + v - f0);
          prev = v;
        }
        if (known[a] && (lo < lim.min_mm || hi > lim.max_mm)) {
          std::ostringstream s;
          s << name << " would move the axis to " << (lo < lim.min_mm ? lo : hi)
            << " mm, outside the travel " << lim.min_mm << " … " << lim.max_mm << " mm";
          issues.push_back({where, s.str()});
        }
        if (worst_v > vmax) {
          std::ostringstream s;
          s << name << " needs " << worst_v << " mm/s, above the axis limit " << vmax << " mm/s";
          issues.push_back({where, s.str()});
        }
        intended[a] += prev - f0;
      } catch (const ExpressionError& e) {
        issues.push_back({at(f, m.line, m.column + e.column() - 1), e.what()});
      }
    }
  }
  return issues;
}

struct ControlProgram::Impl {
  PatternFile patterns;
  std::optional<CalibrationFile> calibration;
  ControlOptions options;
  hw::RigHandles rig;
  double period = 0.02;
  // Compiled expressions per pattern and axis (null for abs()); one compiled copy of each
  // distinct text (a muparser parser is tens of kB: long generated files repeat theirs).
  std::vector<std::unique_ptr<Expression>> compiled;
  std::vector<std::array<const Expression*, 3>> expressions;
  std::vector<hw::VoltageSample> samples;
  std::array<std::vector<double>, 2> channel;
  std::vector<double> edges;
  std::vector<ForceSmoother> smoothers;
  std::vector<ForcePid> pids;
  double reading_lag_s = 0.0;  // the smoothed force's lag behind the reading (braking curve)
  // Position tracking's preview block ends after a command acts (the period's: fixed per run).
  std::array<double, kPreviewBlocks> preview_times{};
  // Z's surface feedforward, when its gains ask for it (controller/surface_feedforward.h).
  std::optional<SurfaceFeedforward> feedforward;
  std::array<double, 2> tare{0, 0};

  // ---- Ideal trajectories (position tracking and tracking error) ----
  // Per axis, of the running pattern: kind, formula x₀ and f(0), abs() ramp start/target.
  struct Reference {
    ModeKind kind = ModeKind::kForce;
    double x0 = 0.0, f0 = 0.0;         // formula
    double start = 0.0, target = 0.0;  // abs()
  };
  std::array<Reference, 3> ref{};
  // Ideal end of the previous pattern per axis (NaN after force feedback: unknown).
  std::array<double, 3> chain{};
  std::vector<TrackingError> tracking;  // sized in the constructor: patterns × 3
  std::vector<int> tracking_index;      // pattern·3 + axis → index in `tracking` (−1: none)
  // Late periods: per axis the |deviation| before the event, and the window's end.
  std::array<double, 3> last_dev{};
  std::array<double, 3> dev_before{};
  double late_until = -1.0;
  long overruns_seen = 0;
  // The last velocity commanded per axis (NaN: none, or a move since).
  std::array<double, 3> last_velocity{NAN, NAN, NAN};
  std::array<InFlightCommands, 3> in_flight;  // commands not yet acting (command latency)

  double profile_position(int a, double encoder) const {
    const double p = rig.axes[a]->profile_position_mm();
    return std::isfinite(p) ? p : encoder;
  }
  // The ideal of pattern pi on axis a at local time tau ∈ [0, t_exc] (its reference set).
  double ideal(int pi, int a, double tau, double t_exc) const {
    const Reference& r = ref[a];
    if (r.kind == ModeKind::kFormula) {
      return r.x0 + (*expressions[static_cast<std::size_t>(pi)][a])(tau)-r.f0;
    }
    return r.start + (r.target - r.start) * std::clamp(tau / t_exc, 0.0, 1.0);
  }
  // The target for a formula axis at local time tau, also beyond the pattern's end: the next
  // pattern continues it from this one's ideal end (a formula or abs() ramp), otherwise the
  // target stands at the end.
  double target_at(int pi, int a, double tau, double t_exc,
                   const std::array<double, 3>& zero) const {
    if (tau <= t_exc) return ideal(pi, a, tau, t_exc);
    const double end = ideal(pi, a, t_exc, t_exc);
    const std::size_t next = static_cast<std::size_t>(pi) + 1;
    if (next >= patterns.patterns.size()) return end;
    const Pattern& q = patterns.patterns[next];
    const double dt = tau - t_exc;
    const double q_exc = periods_of(q.duration_ms, period) * period;  // ≥ 1 period: checked
    if (q.axes[a].kind == ModeKind::kFormula) {
      const Expression& e = *expressions[next][a];
      const double v = e(std::min(dt, q_exc)) - e(0.0);
      return std::isfinite(v) ? end + v : end;
    }
    if (q.axes[a].kind == ModeKind::kAbsolute) {
      const double target = zero[a] + q.axes[a].absolute_mm;
      return end + (target - end) * std::min(dt / q_exc, 1.0);
    }
    return end;
  }

  double now_s = 0.0;             // run time of the current period, for event reports
  double t_start = 0.0;           // clock time of the first logged period
  RunMonitor* monitor = nullptr;  // run()'s, for this run (null: none)
  // The latest clip, for the monitor (written from the const clipping helpers).
  mutable int last_limit_axis = -1;
  mutable LimitKind last_limit_kind = LimitKind::kNone;
  void note_limit(int a, LimitKind kind, RunSummary& s) const {
    last_limit_axis = a;
    last_limit_kind = kind;
    if (s.limit_events++ == 0) {
      s.first_limit_s = now_s;
      s.first_limit_axis = a;
      s.first_limit_what = limit_kind_text(kind);  // once per run, outside the steady state
    }
  }

  // `acc`: the profile acceleration (and deceleration) the command is sent with.
  // Where the profile will be, relative to now, and how fast it will move when a command
  // issued now (clock time `now`) acts: command_latency_s (the host's estimate) later, after
  // the commands still in flight on the axis have acted in turn (controller/in_flight_commands.h;
  // none after a move: the profile keeps its velocity). Without a latency: now.
  // profile_ahead_mm: how far the profile the axis reports is already ahead of the stage (a
  // sent replica's: L at its velocity; the generator's own state: 0, its following error aside).
  struct Acting {
    double distance_mm = 0.0, velocity_mm_s = 0.0, profile_ahead_mm = 0.0;
  };
  Acting acting(int a, double v_act, double acc, double now) {
    const double L = options.command_latency_s;
    if (!(L > 0)) return {0.0, v_act, 0.0};
    // A replica that lets every command act when sent is already the state L from now.
    if (rig.axes[a]->profile_is_sent_replica()) return {0.0, v_act, v_act * L};
    const InFlightCommands::Prediction p = in_flight[a].predict(now, v_act, acc, L);
    return {p.distance_mm, p.velocity_mm_s, 0.0};
  }
  // A velocity command issued at `now` on axis a (what acting() replays).
  void sent(int a, double v, double now) {
    last_velocity[a] = v;
    if (options.command_latency_s > 0) in_flight[a].record(now + options.command_latency_s, v);
  }

  double clip_to_limits(int a, double v, double position, double acc, RunSummary& s) const {
    const hw::MotionAxis& axis = *rig.axes[a];
    const double vmax = axis.max_velocity_mm_s();
    if (std::fabs(v) > vmax) {
      v = std::copysign(vmax, v);
      note_limit(a, LimitKind::kVelocity, s);
    }
    // Never cross a soft travel limit. From the current profile velocity u toward the
    // limit, ramping to v during this period (type-II distance) and then braking at the
    // profile deceleration a must stop inside the room left:
    //   v·T + (u − v)²/(2a) + v²/(2a) ≤ room   (v ≤ u)
    // the largest such v is the positive root of (1/a)·v² + (T − u/a)·v + u²/(2a) − room.
    // A small margin covers the servo's following error.
    const hw::TravelLimits lim = axis.travel_limits();
    const double v_act = axis.velocity_mm_s();
    constexpr double kMarginMm = 0.005;
    auto allowed = [&](double room, double u) {
      u = std::max(u, 0.0);
      const double qa = 1.0 / acc, qb = period - u / acc, qc = u * u / (2.0 * acc) - room;
      if (qc >= 0.0) return 0.0;  // already braking as hard as the profile allows
      return (-qb + std::sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
    };
    if (v > 0.0) {
      const double v_ok = allowed(lim.max_mm - kMarginMm - position, v_act);
      if (v > v_ok) {
        v = v_ok;
        note_limit(a, LimitKind::kTravel, s);
      }
    } else if (v < 0.0) {
      const double v_ok = allowed(position - lim.min_mm - kMarginMm, -v_act);
      if (-v > v_ok) {
        v = -v_ok;
        note_limit(a, LimitKind::kTravel, s);
      }
    }
    return v;
  }

  // Reads the edges issued so far and flags the row of the period each falls in,
  // [t_start + k·T, t_start + (k+1)·T): before period n's start the pending row (n − 1), in
  // period n row n (carried), later ones are held for the call of their period. Later edges
  // are readable when period n runs more than T late (the loop catches up with periods whose
  // deadline has passed; a hardware trigger's edges up to now are there): counted into row n
  // they would merge two frames into one flagged row and leave the next row without its own.
  long carry_edges = 0;
  bool pending_flag = false;
  std::vector<double> held_edges;  // edges of periods after n, in time order
  std::size_t held_count = 0;
  void attribute_edges(double t_start, double T, long n, RunSummary& s) {
    const std::size_t count = rig.camera->read_edges(edges.data(), edges.size());
    s.trigger_edges += static_cast<long>(count);
    const double row_start = t_start + n * T - 1e-9;
    const double row_end = t_start + (n + 1) * T - 1e-9;
    std::size_t kept = 0;  // compacts held_edges in place (kept ≤ the index read)
    const auto attribute = [&](double t) {
      if (t < row_start) {
        pending_flag = true;
      } else if (t < row_end || kept == held_edges.size()) {  // full: the nearest row
        ++carry_edges;
      } else {
        held_edges[kept++] = t;
      }
    };
    for (std::size_t k = 0; k < held_count; ++k) attribute(held_edges[k]);
    for (std::size_t k = 0; k < count; ++k) attribute(edges[k]);
    held_count = kept;
  }

  /// The external stop request's value (0: none, or no request source).
  int stop_requested() const {
    return options.stop_request ? options.stop_request->load(std::memory_order_relaxed) : 0;
  }

  // Stops every axis; a device error on one does not keep the others moving. What could
  // not be stopped is recorded (the stage may still move) rather than thrown.
  void stop_all(RunSummary& s) noexcept {
    for (int a = 0; a < 3; ++a) {
      if (!rig.axes[a]) continue;
      try {
        rig.axes[a]->stop(rig.axes[a]->acceleration_mm_s2());
      } catch (const std::exception& e) {
        s.stop_failures +=
            std::string(s.stop_failures.empty() ? "" : "; ") + "XYZ"[a] + " axis: " + e.what();
      }
    }
  }
  void stop_camera(RunSummary& s) noexcept {
    try {
      rig.camera->stop();
    } catch (const std::exception& e) {
      s.stop_failures +=
          std::string(s.stop_failures.empty() ? "" : "; ") + "camera trigger: " + e.what();
    }
  }
  // The steps of one period (run_loop: read → safety → command → log). Period says where in
  // the run it stands, Reading what the read step measured; the safety step is
  // check_period_safety() (controller/period_safety.h).
  struct Period {
    int pi;                             // pattern index
    const Pattern& p;                   // that pattern
    long k;                             // period within the pattern
    long n;                             // period within the run (its log row)
    double t_local;                     // k·T
    double t_exc;                       // the pattern's execution time
    double t_start;                     // clock time of the run's first period
    double t_pattern;                   // clock time of the pattern's first period
    const std::array<double, 3>& zero;  // the zero position
  };
  struct Reading {
    double read_time = 0.0;  // when the encoders were read, s after t_start
    std::array<double, 3> pos{};
    double now_local = 0.0;                       // clock time after the reading, s after t_pattern
    bool late = false;                            // the period started a whole period late
    std::array<double, 3> dev{kNaN, kNaN, kNaN};  // tracking error (NaN: no reference)
    std::array<double, 2> volts{kNaN, kNaN}, force{kNaN, kNaN};
    bool saturated = false;  // a force sample at the ADC's full scale
  };
  Reading read_period(const Period& when, RunSummary& s);
  void command_period(const Period& when, const Reading& reading, RunSummary& s);
  void log_period(const Period& when, const Reading& reading, LogSink& log, LogRow& pending,
                  bool& has_pending, bool& first_row, RunSummary& s);
  void publish(const Period& when, const Reading& r, const LogRow& row, const RunSummary& s) const;
  void run_loop(LogSink& log, const ProgressFn& progress, RunSummary& s, LogRow& pending,
                bool& has_pending, long& n);
  void finish_tracking(RunSummary& s) const;
  int tracking_stop_axis = -1;
  double tracking_stop_dev = 0.0;
};

ControlProgram::ControlProgram(PatternFile patterns, std::optional<CalibrationFile> calibration,
                               ControlOptions options, hw::RigHandles rig)
    : impl_(std::make_unique<Impl>()) {
  for (int a = 0; a < 3; ++a) {
    if (!rig.axes[a]) throw std::invalid_argument(std::string("rig has no axis ") + kAxisName[a]);
  }
  if (!rig.clock || !rig.camera) throw std::invalid_argument("rig lacks a clock or a trigger");
  const std::vector<CheckIssue> issues = check_program(patterns, calibration, options, rig);
  if (!issues.empty()) {
    std::string text;
    for (const CheckIssue& i : issues) text += (text.empty() ? "" : "\n") + i.text();
    throw std::invalid_argument(text);
  }
  Impl& m = *impl_;
  m.patterns = std::move(patterns);
  m.calibration = std::move(calibration);
  m.options = options;
  m.rig = rig;
  m.period = 1.0 / options.frequency_hz;
  std::unordered_map<std::string, const Expression*> by_text;
  m.expressions.reserve(m.patterns.patterns.size());
  for (const Pattern& p : m.patterns.patterns) {
    std::array<const Expression*, 3> e{};
    for (int a = 0; a < 3; ++a) {
      if (p.axes[a].kind == ModeKind::kAbsolute) continue;
      const Expression*& slot = by_text[p.axes[a].expression];
      if (!slot) {
        m.compiled.push_back(std::make_unique<Expression>(p.axes[a].expression));
        slot = m.compiled.back().get();
      }
      e[a] = slot;
    }
    m.expressions.push_back(e);
  }
  // Room for a whole period of samples at the DAQ rate, with margin.
  const double rate = rig.force ? rig.force->sample_rate_hz() : 1000.0;
  const std::size_t per_period = static_cast<std::size_t>(rate * m.period * 4) + 64;
  m.samples.resize(per_period);
  for (auto& c : m.channel) c.reserve(per_period);
  m.edges.resize(static_cast<std::size_t>(1e6 * m.period) + 64);
  m.held_edges.resize(m.edges.size());
  for (int c = 0; c < 2; ++c) {
    m.smoothers.emplace_back(options.smoothing, m.period, options.cutoff_hz,
                             std::max<std::size_t>(per_period, 16), options.samples,
                             options.smoothing_across_periods && options.samples > 0);
  }
  for (int a = 0; a < 3; ++a) m.pids.emplace_back(options.gains[a], options.pid_form, m.period);
  // Commands in flight: at most L/T of them, one per period (and a late period's).
  const auto in_flight = static_cast<std::size_t>(std::ceil(options.command_latency_s / m.period));
  for (InFlightCommands& f : m.in_flight) f.reserve(in_flight + 4);
  // The braking curve's plant (force_pid.h): the force mode's acceleration and the period a
  // command holds; its lead each period (command_period) needs the smoothed force's age.
  m.reading_lag_s = reading_lag_s(options, rate);
  m.preview_times = preview_times(m.period);
  for (int a = 0; a < 3; ++a) {
    if (!options.gains[a].braking_curve) continue;
    m.pids[a].set_braking(rig.axes[a]->mode_acceleration_mm_s2(hw::MotionMode::kForce), m.period);
  }
  if (options.gains[2].surface_feedforward) {
    m.feedforward.emplace(options.gains[2].feedforward_window_s, m.period,
                          options.gains[2].feedforward_gain);
  }
  m.tracking_index.assign(m.patterns.patterns.size() * 3, -1);
  for (std::size_t pi = 0; pi < m.patterns.patterns.size(); ++pi) {
    for (int a = 0; a < 3; ++a) {
      if (m.patterns.patterns[pi].axes[a].kind == ModeKind::kForce) continue;
      m.tracking_index[pi * 3 + static_cast<std::size_t>(a)] = static_cast<int>(m.tracking.size());
      TrackingError t;
      t.pattern = static_cast<int>(pi);
      t.axis = a;
      m.tracking.push_back(t);
    }
  }
}

ControlProgram::~ControlProgram() = default;

RunSummary ControlProgram::run(LogSink& log, const ProgressFn& progress, RunMonitor* monitor) {
  Impl& m = *impl_;
  m.monitor = monitor;
  RunSummary s;
  LogRow pending;
  bool has_pending = false;
  long n = 0;
  try {
    m.run_loop(log, progress, s, pending, has_pending, n);
  } catch (const std::exception& e) {
    // A device call failed (link lost, controller refused, DAQ overflow, …): stop the rest.
    s.aborted = true;
    s.stop_reason = std::string("device error: ") + e.what();
    m.stop_all(s);
  }
  if (has_pending) {  // the last period's edges, then its row
    try {
      m.attribute_edges(m.t_start, m.period, n, s);
    } catch (const std::exception& e) {
      if (!s.aborted) {
        s.aborted = true;
        s.stop_reason = std::string("device error: ") + e.what();
      }
    }
    pending.camera = pending.camera || m.pending_flag || m.carry_edges > 0 || m.held_count > 0;
    log.write(pending);
    if (const char* lost = log.failure(); lost && !s.aborted) {
      s.aborted = true;
      s.log_failed = true;
      s.stop_reason = lost;
    }
  }
  m.stop_camera(s);
  m.finish_tracking(s);
  s.duration_s = n * m.period;
  s.overruns = m.rig.clock->overruns();
  s.latency = m.rig.clock->latency();
  if (monitor) monitor->ended(s);
  m.monitor = nullptr;
  return s;
}

// The monitor's view of period `when`: its row (held back for the camera flag, so the flag is
// the one known so far), the ideal trajectories at the reading, the force references.
void ControlProgram::Impl::publish(const Period& when, const Reading& r, const LogRow& row,
                                   const RunSummary& s) const {
  PeriodView v;
  v.time_s = row.time_s;
  v.pattern = when.pi;
  v.pattern_count = static_cast<int>(patterns.patterns.size());
  v.pattern_time_s = when.t_local;
  v.pattern_length_s = when.t_exc;
  for (int a = 0; a < 3; ++a) {
    v.modes[a] = when.p.axes[a].kind;
    v.ideal_mm[a] = std::isfinite(r.dev[a]) ? row.position_mm[a] - r.dev[a] : kNaN;
  }
  v.position_mm = row.position_mm;
  v.force_mn = row.force_mn;
  v.volts = row.volts;
  v.force_ref_mn = {kNaN, kNaN};
  for (int a = 0; a < 3; ++a) {
    if (v.modes[a] != ModeKind::kForce || kChannelOfAxis[a] < 0) continue;
    v.force_ref_mn[kChannelOfAxis[a]] =
        (*expressions[static_cast<std::size_t>(when.pi)][a])(when.t_local);
  }
  v.camera = row.camera;
  v.limit_events = s.limit_events;
  v.uncorrectable = s.uncorrectable;
  v.camera_frames = s.trigger_edges;
  v.overruns = rig.clock->overruns();
  v.missed_streak = rig.clock->missed_streak();
  v.last_limit_axis = last_limit_axis;
  v.last_limit_kind = last_limit_kind;
  monitor->period(v);
}

void ControlProgram::Impl::finish_tracking(RunSummary& s) const {
  s.formula_law = options.published_formula ? "published increments" : "absolute trajectory";
  for (const TrackingError& t : tracking) {
    if (t.rows == 0) continue;
    TrackingError r = t;
    r.rms_mm = std::sqrt(t.sum_sq_mm2 / static_cast<double>(t.rows));
    if (s.worst_tracking < 0 ||
        r.max_mm > s.tracking[static_cast<std::size_t>(s.worst_tracking)].max_mm) {
      s.worst_tracking = static_cast<int>(s.tracking.size());
    }
    s.tracking.push_back(r);
  }
  if (tracking_stop_axis >= 0 && s.aborted) {
    std::ostringstream m;
    m << "XYZ"[tracking_stop_axis] << " axis: tracking error " << tracking_stop_dev * 1e3
      << " µm, above the limit " << options.max_tracking_error_mm * 1e3
      << " µm (--max-tracking-error)";
    if (s.stop_reason.find("tracking error") != std::string::npos) s.stop_reason = m.str();
  }
  if (s.late_cost_axis >= 0) {
    const double res = rig.axes[s.late_cost_axis]->encoder_resolution_mm();
    s.late_cost_counts = res > 0 ? s.late_cost_mm / res : kNaN;
    const double threshold = res > 0 ? 2 * res : 1e-3;
    if (s.late_cost_mm > threshold) {
      std::ostringstream m;
      m << "late or missed control periods cost " << s.late_cost_mm * 1e3 << " µm of tracking on "
        << "XYZ"[s.late_cost_axis] << " (more than " << (res > 0 ? "2 encoder counts" : "1 µm")
        << "); the machine did not keep the period";
      s.tracking_warning = m.str();
    }
  }
}

// 1.–2. The read step: encoders (and, in a pattern's first period, its ideal trajectories),
// lateness and tracking error, then the period's force samples smoothed into forces.
ControlProgram::Impl::Reading ControlProgram::Impl::read_period(const Period& when, RunSummary& s) {
  Impl& m = *this;
  hw::Clock& clock = *m.rig.clock;
  const double T = m.period;
  const int pi = when.pi;
  const Pattern& p = when.p;
  const long k = when.k;
  const double t_local = when.t_local, t_exc = when.t_exc, t_start = when.t_start;
  const double t_pattern = when.t_pattern;
  const std::array<double, 3>& zero = when.zero;
  Reading out;
  // 1. Encoder positions, and when they were read (the latch they belong to, LogRow).
  const double read_time = clock.now_s() - t_start;
  std::array<double, 3>& pos = out.pos;
  for (int a = 0; a < 3; ++a) pos[a] = m.rig.axes[a]->position_mm();
  if (k == 0) {  // the pattern's ideal trajectories (no extra encoder reading)
    for (int a = 0; a < 3; ++a) {
      Reference& r = m.ref[a];
      const AxisMode& mode = p.axes[a];
      r.kind = mode.kind;
      // After force feedback the ideal end is unknown: start from where the axis is.
      const double from = std::isfinite(m.chain[a]) ? m.chain[a] : m.profile_position(a, pos[a]);
      if (mode.kind == ModeKind::kFormula) {
        r.x0 = from;
        r.f0 = (*m.expressions[static_cast<std::size_t>(pi)][a])(0.0);
      } else if (mode.kind == ModeKind::kAbsolute) {
        r.start = from;
        r.target = zero[a] + mode.absolute_mm;
      }
    }
  }
  // A period that starts a whole period late (a stall of the host) aims at the target of
  // the time it really runs at, and its reading is compared with the ideal of that time.
  const double now_local = clock.now_s() - t_pattern;
  const bool late = now_local >= t_local + T;
  const double t_read = late ? std::min(now_local, t_exc) : t_local;
  const long overruns_now = clock.overruns();
  const bool late_event = late || overruns_now > m.overruns_seen;
  m.overruns_seen = overruns_now;
  if (late_event) {
    if (m.late_until < m.now_s) m.dev_before = m.last_dev;
    m.late_until = m.now_s + 0.5;
  }
  std::array<double, 3>& dev = out.dev;  // NaN: no reference
  for (int a = 0; a < 3; ++a) {
    const int idx =
        m.tracking_index[static_cast<std::size_t>(pi) * 3 + static_cast<std::size_t>(a)];
    if (idx < 0) continue;
    dev[a] = pos[a] - m.ideal(pi, a, t_read, t_exc);
    const double d = std::fabs(dev[a]);
    TrackingError& te = m.tracking[static_cast<std::size_t>(idx)];
    ++te.rows;
    te.sum_sq_mm2 += dev[a] * dev[a];
    if (d > te.max_mm || te.rows == 1) {
      te.max_mm = d;
      te.max_at_s = m.now_s;
    }
    if (m.now_s <= m.late_until && d - m.dev_before[a] > s.late_cost_mm) {
      s.late_cost_mm = d - m.dev_before[a];
      s.late_cost_axis = a;
    }
    m.last_dev[a] = d;
  }
  // 2. Force voltages of this period → smoothed → forces.
  std::array<double, 2>& volts = out.volts;
  std::array<double, 2>& force = out.force;
  bool& saturated = out.saturated;
  if (m.rig.force) {
    m.channel[0].clear();
    m.channel[1].clear();
    std::size_t got;
    while ((got = m.rig.force->read(m.samples.data(), m.samples.size())) > 0) {
      for (std::size_t j = 0; j < got; ++j) {
        for (int c = 0; c < 2; ++c) {
          if (m.channel[c].size() < m.channel[c].capacity()) {
            m.channel[c].push_back(m.samples[j].volts[c]);
          }
          saturated = saturated || m.samples[j].saturated[c];
        }
      }
    }
    for (int c = 0; c < 2; ++c) {
      volts[c] = m.smoothers[c].update(m.channel[c].data(), m.channel[c].size());
      const auto& coef = coefficients(m.calibration, c);
      if (coef) force[c] = coef->force_mn(volts[c] - m.tare[c], coef->lever_arm_mm(pos[1]));
    }
  }
  out.read_time = read_time;
  out.now_local = now_local;
  out.late = late;
  return out;
}

// 4. The command step: each axis' command from its mode, corrected and clipped to the limits.
void ControlProgram::Impl::command_period(const Period& when, const Reading& reading,
                                          RunSummary& s) {
  Impl& m = *this;
  const double T = m.period;
  const int pi = when.pi;
  const Pattern& p = when.p;
  const long k = when.k;
  const double t_local = when.t_local, t_exc = when.t_exc;
  const std::array<double, 3>& zero = when.zero;
  const std::array<double, 3>& pos = reading.pos;
  const std::array<double, 2>& force = reading.force;
  const double now_local = reading.now_local;
  // The clock time the period's commands are issued at (what the in-flight record counts in).
  const double now_abs = when.t_pattern + std::max(now_local, t_local);
  for (int a = 0; a < 3; ++a) {
    hw::MotionAxis& axis = *m.rig.axes[a];
    const AxisMode& mode = p.axes[a];
    // The profile acceleration the host sets for this mode (rig keys [stage]
    // formula_acceleration_mm_s2 / force_acceleration_mm_s2, hw/interfaces.h).
    const double acc = axis.mode_acceleration_mm_s2(motion_mode(mode.kind));
    const double v_act = axis.velocity_mm_s();
    if (mode.kind == ModeKind::kAbsolute) {
      if (k != 0) continue;
      const double target = zero[a] + mode.absolute_mm;
      if (std::fabs(target - pos[a]) < 1e-9 || t_exc <= 0) continue;
      const double v_ref = (target - pos[a]) / t_exc;
      double v = v_ref;
      if (m.options.velocity_correction) {
        const CorrectionResult r = correct_type1(v_ref, v_act, acc, t_exc);
        v = r.v_new_mm_s;
        if (!r.exact) ++s.uncorrectable;
      }
      double speed = std::fabs(v);
      if (speed > axis.max_velocity_mm_s()) {
        speed = axis.max_velocity_mm_s();
        m.note_limit(a, LimitKind::kVelocity, s);
      }
      if (speed > 0) axis.move_to(target, speed, acc, acc);
      m.last_velocity[a] = std::nan("");  // a move: its profile is the card's, not a velocity
      m.in_flight[a].clear();
      continue;
    }
    const Expression& e = *m.expressions[static_cast<std::size_t>(pi)][a];
    // Where the profile will be when this period's command acts (every law below plans from it).
    const Acting at = m.acting(a, v_act, acc, now_abs);
    double v_ref;
    if (mode.kind == ModeKind::kFormula && !m.options.published_formula) {
      // Position tracking: from the profile's state to the target of the period's end.
      // From the instant the command really acts (now_local: on the simulated rig the servo
      // cycle at or after n·T, up to 409.6 µs later; on hardware the wake-up lateness) and one
      // period on: the stage then lands where the ideal is when the next command acts, to first
      // order whatever the lateness (aiming at x*(n·T + T) from a command that acts δ late
      // lands v·δ off, which at 1 kHz left the exact root in only 10 % of the periods).
      // With a command latency L (the host's estimate), the command acts at τ + L: the
      // profile gets there by ramping from its velocity now towards the last command sent on
      // this axis (or keeping its velocity after a move), and the period planned is the one
      // that starts then.
      const double L = m.options.command_latency_s;
      const double tau = std::max(now_local, t_local) + L;
      const double x1 = m.target_at(pi, a, tau + T, t_exc, zero);
      const double x2 = m.target_at(pi, a, tau + 2 * T, t_exc, zero);
      const double x0 = m.target_at(pi, a, tau, t_exc, zero);
      const double p_now = m.profile_position(a, pos[a]) + at.distance_mm;
      const double u = at.velocity_mm_s;
      // Without correction the law still plans under the acceleration limit; only the
      // type-II distance correction of the exact root is off (position_tracking.h).
      TrackingLimits lim{acc, T, axis.max_velocity_mm_s()};
      lim.distance_correction = m.options.velocity_correction;
      // The target over the next 0.3 s, for a target the profile cannot follow (case 3).
      TrackingPreview preview;
      preview.times_s = m.preview_times;
      for (int k = 0; k < kPreviewBlocks; ++k) {
        preview.target_mm[static_cast<std::size_t>(k)] =
            m.target_at(pi, a, tau + preview.times_s[static_cast<std::size_t>(k)], t_exc, zero);
      }
      const TrackingCommand c = track_position(
          {p_now, u, x1, (x2 - x1) / T, (x2 - 2 * x1 + x0) / (T * T)}, lim, &preview);
      double v = c.v_new_mm_s;
      if (m.options.velocity_correction && !c.exact) ++s.uncorrectable;
      v = m.clip_to_limits(a, v, pos[a], acc, s);
      axis.set_velocity(v, acc, acc);
      m.sent(a, v, now_abs);
      continue;
    }
    if (mode.kind == ModeKind::kFormula) {
      v_ref = (e(t_local + T) - e(t_local)) / T;
    } else {
      const int c = kChannelOfAxis[a];
      const ChannelCoefficients& coef = *coefficients(m.calibration, c);
      const double lim = m.options.force_velocity_limit_mm_s;
      const double k_f = coef.stiffness_mn_per_mm(coef.lever_arm_mm(pos[1]));
      // The braking curve's lead: how far the stage moves towards the reference between the
      // reading and this command acting (the velocity's sign towards it is the reference's).
      double lead = 0.0;
      BrakingUnseen unseen;
      if (m.options.gains[a].braking_curve) {
        const double towards = e(t_local) >= 0 ? 1.0 : -1.0;
        // The command acts once the commands in flight have (replayed, or already in a sent
        // replica's head start); the smoothed force is reading_lag old, and the stage has
        // moved at v_act since. Not from the encoder: on the wall clock its reading's own
        // delay jitters.
        lead = towards * (at.profile_ahead_mm + at.distance_mm);
        unseen = {towards * v_act, m.reading_lag_s};
      }
      v_ref = m.pids[a].update(e(t_local), force[c], k_f, lim, lead, unseen);
      if (a == 2 && m.feedforward) {
        // The lateral axes' commands of this period come first (axes in order X, Y, Z).
        m.feedforward->observe(pos[0], pos[1], pos[2], force[c], k_f);
        const auto lateral = [&](int l) {
          return std::isfinite(m.last_velocity[l]) ? m.last_velocity[l]
                                                   : m.rig.axes[l]->velocity_mm_s();
        };
        v_ref += m.feedforward->velocity(lateral(0), lateral(1));
      }
      v_ref = std::clamp(v_ref, -lim, lim);
    }
    double v = v_ref;
    if (m.options.velocity_correction) {
      // Type II from the velocity the stage will have when this command acts (with a command
      // latency L the commands still in flight act first; at 1 kHz with the twin's 16 ms, 16
      // of them: correcting against today's velocity would add each one's make-up again).
      const CorrectionResult r = correct_type2(v_ref, at.velocity_mm_s, acc, T);
      // The published program commanded v_ref where the correction had no root. So does the
      // braking curve: it plans the profile itself, and the reachable extreme v_act ± a·T would
      // cap each period's change at a·T, which the card's ramp, stepping only on its servo
      // cycles, reaches early and then holds: at 1 kHz it braked at 90 % of a (54 of 60 mm/s²
      // on the twin), past the curve's stop.
      const bool published = mode.kind == ModeKind::kFormula ||
                             (mode.kind == ModeKind::kForce && m.options.gains[a].braking_curve);
      v = r.exact || !published ? r.v_new_mm_s : v_ref;
      if (!r.exact) ++s.uncorrectable;
    }
    v = m.clip_to_limits(a, v, pos[a], acc, s);
    axis.set_velocity(v, acc, acc);
    m.sent(a, v, now_abs);
  }
  if (k == 0 && m.options.trigger_with_motion) m.rig.camera->start(p.video_rate_hz, t_exc);
}

// 5. The log step: the previous period's row, now that its trigger edges are known, and
// this period's row held back; the force range of the run.
void ControlProgram::Impl::log_period(const Period& when, const Reading& reading, LogSink& log,
                                      LogRow& pending, bool& has_pending, bool& first_row,
                                      RunSummary& s) {
  Impl& m = *this;
  const double T = m.period;
  const long n = when.n;
  const double t_start = when.t_start;
  const std::array<double, 3>& zero = when.zero;
  const double read_time = reading.read_time;
  const std::array<double, 3>& pos = reading.pos;
  const std::array<double, 2>& volts = reading.volts;
  const std::array<double, 2>& force = reading.force;
  // 5. The log row. Its camera flag covers the trigger edges whose time falls in
  // this period, [n·T, (n+1)·T), so the row is written one period later, when
  // they are all known (or at the stop).
  m.attribute_edges(t_start, T, n, s);
  if (has_pending) {
    pending.camera = pending.camera || m.pending_flag;
    log.write(pending);
    if (const char* lost = log.failure(); lost && !s.aborted) {
      // Data would be lost from here on: a fault like any other.
      m.stop_all(s);
      s.aborted = true;
      s.log_failed = true;
      s.stop_reason = lost;
    }
  }
  m.pending_flag = false;
  pending.time_s = n * T;
  pending.read_time_s = read_time;
  pending.camera = m.carry_edges > 0 ? 1 : 0;
  m.carry_edges = 0;
  for (int a = 0; a < 3; ++a) pending.position_mm[a] = pos[a] - zero[a];
  pending.force_mn = force;
  pending.volts = volts;
  has_pending = true;
  for (int c = 0; c < 2; ++c) {
    if (!std::isfinite(force[c])) continue;
    if (first_row || force[c] < s.force_min_mn[c]) s.force_min_mn[c] = force[c];
    if (first_row || force[c] > s.force_max_mn[c]) s.force_max_mn[c] = force[c];
  }
  first_row = false;
}

void ControlProgram::Impl::run_loop(LogSink& log, const ProgressFn& progress, RunSummary& s,
                                    LogRow& pending, bool& has_pending, long& n) {
  Impl& m = *this;
  hw::Clock& clock = *m.rig.clock;
  const double T = m.period;

  // A stop asked for before the run began: nothing is moved.
  if (const int sig = m.stop_requested()) {
    s.aborted = true;
    s.stop_signal = sig;
    s.stop_reason = "stop requested before the run began";
    m.stop_all(s);
    return;
  }
  // Initialisation: move to the zero position if one is given.
  std::array<double, 3> zero{0, 0, 0};
  if (m.options.zero_mm) {
    zero = *m.options.zero_mm;
    for (int a = 0; a < 3; ++a) {
      hw::MotionAxis& axis = *m.rig.axes[a];
      if (std::fabs(axis.position_mm() - zero[a]) > 1e-9) {
        axis.move_to(zero[a], std::min(2.0, axis.max_velocity_mm_s()), axis.acceleration_mm_s2(),
                     axis.acceleration_mm_s2());
      }
    }
    const double t0 = clock.now_s();
    for (double t = t0 + T;; t += T) {
      clock.wait_until(t);
      bool there = true;
      for (int a = 0; a < 3; ++a) {
        there = there && std::fabs(m.rig.axes[a]->position_mm() - zero[a]) <= 0.5e-3 &&
                m.rig.axes[a]->velocity_mm_s() == 0.0;
      }
      if (there) break;
      if (const int sig = m.stop_requested()) {
        s.aborted = true;
        s.stop_signal = sig;
        s.stop_reason = "stop requested while moving to the zero position";
        m.stop_all(s);
        return;
      }
      if (t - t0 > 60.0) {
        s.aborted = true;
        s.stop_reason = "the axes did not reach the zero position within 60 s";
        m.stop_all(s);
        return;
      }
    }
  }
  // Tare: the force zero is the mean voltage over the first tare_s with nothing moving.
  // Samples from before (the move to the zero position) are dropped first; the first read
  // is also what starts a hardware acquisition that waits for its reader.
  {
    if (m.rig.force) {
      while (m.rig.force->read(m.samples.data(), m.samples.size()) > 0) {
      }
    }
    const double t0 = clock.now_s();
    clock.wait_until(t0 + m.options.tare_s);
    double sum[2] = {0, 0};
    std::size_t count = 0, n = 0;
    if (m.rig.force) {
      while ((n = m.rig.force->read(m.samples.data(), m.samples.size())) > 0) {
        for (std::size_t k = 0; k < n; ++k) {
          sum[0] += m.samples[k].volts[0];
          sum[1] += m.samples[k].volts[1];
        }
        count += n;
      }
    }
    if (count > 0) {
      m.tare = {sum[0] / count, sum[1] / count};
      // A first period without samples (a hardware acquisition's samples all went into the
      // tare) then reads the at-rest voltage, not 0 V.
      for (int c = 0; c < 2; ++c) m.smoothers[c].seed(m.tare[c]);
    }
  }
  // Drop edges from before the run (the constructor requires a trigger).
  m.held_count = 0;
  while (m.rig.camera->read_edges(m.edges.data(), m.edges.size()) > 0) {
  }

  const double t_start = clock.now_s();
  m.t_start = t_start;
  // The first pattern's trajectories start where the axes stand (the profile's position
  // where the axis knows it, else the encoder).
  // (NaN: unknown; the first encoder reading is used then).
  for (int a = 0; a < 3; ++a) m.chain[a] = m.rig.axes[a]->profile_position_mm();
  m.overruns_seen = clock.overruns();
  bool first_row = true;
  const int pattern_count = static_cast<int>(m.patterns.patterns.size());
  for (int pi = 0; pi < pattern_count && !s.aborted; ++pi) {
    const Pattern& p = m.patterns.patterns[static_cast<std::size_t>(pi)];
    const long periods = periods_of(p.duration_ms, T);
    const double t_exc = periods * T;
    for (ForcePid& pid : m.pids) pid.reset();
    const double t_pattern = t_start + n * T;  // clock time of the pattern's first period
    if (!m.options.trigger_with_motion) m.rig.camera->start(p.video_rate_hz, t_exc);
    for (long k = 0; k < periods; ++k) {
      const double t_local = k * T;
      m.now_s = n * T;
      const Period when{pi, p, k, n, t_local, t_exc, t_start, t_pattern, zero};
      const Reading r = m.read_period(when, s);
      // 3. Safety on the readings.
      PeriodSafetyInput safety;
      safety.saturated = r.saturated;
      safety.stop_signal = m.stop_requested();
      if (safety.stop_signal) s.stop_signal = safety.stop_signal;
      safety.log_failure = log.failure();
      safety.tracking_error_mm = r.dev;
      if (m.options.max_missed_deadlines > 0) safety.missed_streak = clock.missed_streak();
      safety.force_mn = r.force;
      for (int ch = 0; ch < 2; ++ch) {
        safety.force_required[ch] = m.rig.force && coefficients(m.calibration, ch);
      }
      const SafetyVerdict verdict = check_period_safety(m.options, safety, m.rig.axes);
      if (verdict.log_failed) s.log_failed = true;
      if (verdict.tracking_axis >= 0) {
        m.tracking_stop_axis = verdict.tracking_axis;
        m.tracking_stop_dev = verdict.tracking_error_mm;
      }
      if (verdict.stop) {
        m.stop_all(s);
        s.aborted = true;
        s.stop_reason = verdict.stop;
      } else {
        m.command_period(when, r, s);
      }
      m.log_period(when, r, log, pending, has_pending, first_row, s);
      if (m.monitor) m.publish(when, r, pending, s);
      ++n;
      ++s.periods;
      if (s.aborted) break;
      if (progress) progress(pi, pattern_count, n * T);
      clock.wait_until(t_start + n * T);
    }
    if (!s.aborted) ++s.patterns_run;
    for (int a = 0; a < 3; ++a) {  // the next pattern starts from this one's ideal end
      m.chain[a] = m.ref[a].kind == ModeKind::kForce ? kNaN : m.ideal(pi, a, t_exc, t_exc);
    }
  }
  if (!s.aborted) m.stop_all(s);
}

}  // namespace ipamacs::controller
