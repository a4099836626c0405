#include "tuning/task.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include "controller/expression.h"
#include "controller/pattern_file.h"
#include "core/number_format.h"
#include "hw/gcs/sent_replica_axis.h"
#include "hw/sim/sim_rig.h"

namespace ipamacs::tuning {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTrippedCost = 1000.0;
constexpr double kReachBand = 0.02;

std::string num(double v) { return core::format("%.10g", v); }

// The log rows' times and the true pressing force at each, sampled when the control program
// writes the previous row (the log step runs after the next period's reading, so the rig
// is then at that next period's start).
class TrueForceSink final : public controller::LogSink {
 public:
  TrueForceSink(const hw::SimRig& sim, std::size_t rows) : sim_(sim) {
    t_.reserve(rows);
    y_.reserve(rows + 1);
    y_.push_back(kNaN);  // row 0: no sample before it
  }
  void write(const controller::LogRow& row) noexcept override {
    t_.push_back(row.time_s);
    y_.push_back(-sim_.rig().true_force_z_mn());  // row n + 1's
  }
  const std::vector<double>& t() const { return t_; }
  double y(std::size_t n) const { return y_[n]; }

 private:
  const hw::SimRig& sim_;
  std::vector<double> t_, y_;
};

// X or Y moves in pattern p (an abs() move, or a formula that is not constant).
bool moves_laterally(const controller::Pattern& p) {
  for (int a = 0; a < 2; ++a) {
    const controller::AxisMode& m = p.axes[a];
    if (m.kind == controller::ModeKind::kAbsolute) return true;
    if (m.kind != controller::ModeKind::kFormula) continue;
    const controller::Expression e(m.expression);
    const double dt = p.duration_ms * 1e-3;
    for (int k = 1; k <= 8; ++k) {
      if (std::fabs(e(dt * k / 8.0) - e(0.0)) > 1e-9) return true;
    }
  }
  return false;
}

}  // namespace

void TuneTask::validate() const {
  const auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("tune --task: ") + what + " must be > 0");
    }
  };
  if (kind == TaskKind::kSlide || kind == TaskKind::kWedgeGrid) {
    if (forces_mn.empty()) throw std::invalid_argument("tune --forces: at least one force");
    for (double f : forces_mn) positive(f, "--forces");
    if (velocities_mm_s.empty()) throw std::invalid_argument("tune: no sliding velocity");
    for (double v : velocities_mm_s) positive(v, "--slide-velocity");
    positive(hold_s, "the hold");
    positive(slide_s, "the slide");
    positive(final_s, "the final hold");
    if (!(transient_s >= 0.0) || transient_s >= slide_s) {
      throw std::invalid_argument("tune: the skipped transient must be in [0, slide)");
    }
  }
  if (kind == TaskKind::kPattern && pattern_text.empty()) {
    throw std::invalid_argument("tune --task: the pattern file is empty");
  }
  for (double w : {weights.rms, weights.offset, weights.hold, weights.reach}) {
    if (!(w >= 0.0) || !std::isfinite(w)) throw std::invalid_argument("tune --weights: ≥ 0");
  }
  if (!(max_overshoot_pct >= 0.0)) throw std::invalid_argument("tune --max-overshoot: ≥ 0");
  if (!(max_reach_s >= 0.0)) throw std::invalid_argument("tune --max-reach: ≥ 0");
}

std::string TuneTask::label() const {
  switch (kind) {
    case TaskKind::kStep:
      return "step";
    case TaskKind::kSlide: {
      std::string f;
      for (double x : forces_mn) f += (f.empty() ? "" : ", ") + core::format("%g", x);
      return "slide " + f + " mN at " + core::format("%g", velocities_mm_s.front()) + " mm/s";
    }
    case TaskKind::kWedgeGrid:
      return "wedge-grid " + std::to_string(forces_mn.size()) + "×" +
             std::to_string(velocities_mm_s.size());
    case TaskKind::kPattern:
      return "pattern " + pattern_name;
  }
  return "?";
}

TaskKind parse_task_kind(const std::string& spec) {
  if (spec == "step") return TaskKind::kStep;
  if (spec == "slide") return TaskKind::kSlide;
  if (spec == "wedge-grid") return TaskKind::kWedgeGrid;
  return TaskKind::kPattern;
}

std::vector<TuneTask> task_cells(const TuneTask& t) {
  if (t.kind == TaskKind::kStep || t.kind == TaskKind::kPattern) return {t};
  const std::vector<double> velocities = t.kind == TaskKind::kSlide
                                             ? std::vector<double>{t.velocities_mm_s.front()}
                                             : t.velocities_mm_s;
  std::vector<TuneTask> out;
  for (double f : t.forces_mn) {
    for (double v : velocities) {
      TuneTask cell = t;
      cell.kind = TaskKind::kSlide;
      cell.forces_mn = {f};
      cell.velocities_mm_s = {v};
      out.push_back(std::move(cell));
    }
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> task_patterns(const TuneTask& t) {
  std::vector<std::pair<std::string, std::string>> out;
  if (t.kind == TaskKind::kPattern) {
    out.push_back({t.pattern_name, t.pattern_text});
    return out;
  }
  if (t.kind == TaskKind::kStep) return out;
  const auto ms = [](double s) { return std::to_string(std::lround(s * 1e3)); };
  for (const TuneTask& cell : task_cells(t)) {
    const double f = cell.forces_mn.front(), v = cell.velocities_mm_s.front();
    const std::string force = "fz(t)=F(" + num(-f) + ")";
    std::string text = "dt=" + ms(t.hold_s) + ": fx(t)=0, fy(t)=0, " + force + ", videoRate=0;\n" +
                       "dt=" + ms(t.slide_s) + ": fx(t)=" + num(v) + "*t, fy(t)=0, " + force +
                       ", videoRate=0;\n" + "dt=" + ms(t.slide_s) + ": fx(t)=" + num(-v) +
                       "*t, fy(t)=0, " + force + ", videoRate=0;\n" + "dt=" + ms(t.final_s) +
                       ": fx(t)=0, fy(t)=0, " + force + ", videoRate=0;\n";
    out.push_back({core::format("%g mN, %g mm/s", f, v), std::move(text)});
  }
  return out;
}

double task_run_cost(const TaskRunMetrics& m, const TuneTask& t, double pattern_s) {
  if (m.tripped) return kTrippedCost;
  const double reach = std::isfinite(m.reach_s) ? m.reach_s : pattern_s;
  double j = t.weights.rms * m.rms_pct + t.weights.offset * m.offset_pct +
             t.weights.hold * std::fabs(m.hold_error_pct) + t.weights.reach * reach;
  if (!std::isfinite(j)) return kTrippedCost;
  if (t.max_overshoot_pct > 0.0) {
    j *= 1.0 + 0.1 * std::max(0.0, m.overshoot_pct - t.max_overshoot_pct);
  }
  if (t.max_reach_s > 0.0) j *= 1.0 + 10.0 * std::max(0.0, reach - t.max_reach_s) / t.max_reach_s;
  return j;
}

TaskRunMetrics score_force_run(const controller::PatternFile& patterns, double T,
                               const std::vector<double>& t, const std::vector<double>& y,
                               bool tripped, double transient_s, const std::string& label) {
  // Each pattern's reference and whether it slides.
  struct Span {
    long first = 0, periods = 0;
    bool force = false, slides = false;
    std::unique_ptr<controller::Expression> g;
  };
  std::vector<Span> spans;
  long first = 0;
  for (const controller::Pattern& p : patterns.patterns) {
    Span s;
    s.first = first;
    s.periods = std::lround(p.duration_ms * 1e-3 / T);
    s.force = p.axes[2].kind == controller::ModeKind::kForce;
    if (s.force) s.g = std::make_unique<controller::Expression>(p.axes[2].expression);
    s.slides = s.force && moves_laterally(p);
    first += s.periods;
    spans.push_back(std::move(s));
  }
  const auto first_force =
      std::find_if(spans.begin(), spans.end(), [](const Span& s) { return s.force; });
  if (first_force == spans.end()) {
    throw std::invalid_argument(label +
                                ": no pattern holds a force on Z (fz(t)=F(...)): "
                                "nothing for the force controller to score");
  }
  TaskRunMetrics m;
  m.label = label;
  m.tripped = tripped;
  const std::size_t rows = std::min(t.size(), y.size());
  const auto reference = [&](const Span& s, long n) { return -(*s.g)((n - s.first) * T); };
  const Span& f0 = *first_force;
  m.reference_mn = reference(f0, f0.first);
  // Reach and overshoot: the first force pattern.
  m.reach_s = kNaN;
  long reach_n = -1;
  double peak = -HUGE_VAL, sum_hold = 0;
  long n_hold = 0;
  for (long n = f0.first; n < f0.first + f0.periods; ++n) {
    if (static_cast<std::size_t>(n) >= rows) break;
    const double r = reference(f0, n), yn = y[static_cast<std::size_t>(n)];
    if (!std::isfinite(yn)) continue;
    if (reach_n < 0 && yn >= (1.0 - kReachBand) * r) {
      reach_n = n;
      m.reach_s = t[static_cast<std::size_t>(n)];
    }
    if (reach_n >= 0) peak = std::max(peak, (yn - r) / std::fabs(r));
    if (n >= f0.first + f0.periods - std::lround(1.0 / T)) {
      sum_hold += (yn - r) / std::fabs(r);
      ++n_hold;
    }
  }
  m.overshoot_pct = reach_n >= 0 ? 100.0 * std::max(0.0, peak) : 0.0;
  m.hold_error_pct = n_hold > 0 ? 100.0 * sum_hold / static_cast<double>(n_hold) : kNaN;
  // Offsets while sliding, RMS over everything after the reach.
  double sum_sq = 0;
  long n_sq = 0;
  std::vector<double> offsets;
  for (const Span& s : spans) {
    if (!s.force) continue;
    double sum = 0;
    long count = 0;
    const long skip = std::lround(transient_s / T);
    for (long n = s.first; n < s.first + s.periods; ++n) {
      if (static_cast<std::size_t>(n) >= rows || !std::isfinite(y[static_cast<std::size_t>(n)])) {
        continue;
      }
      const double r = reference(s, n), e = (y[static_cast<std::size_t>(n)] - r) / std::fabs(r);
      // After the reach; a run that never reaches counts all of it, so the cost still
      // grades how far off it stayed (not a flat penalty the search cannot descend).
      if (reach_n < 0 || n >= reach_n) sum_sq += e * e, ++n_sq;
      if (s.slides && n >= s.first + skip) sum += e, ++count;
    }
    if (s.slides) offsets.push_back(count > 0 ? 100.0 * sum / static_cast<double>(count) : kNaN);
  }
  m.rms_pct = n_sq > 0 ? 100.0 * std::sqrt(sum_sq / static_cast<double>(n_sq)) : kNaN;
  m.offset_pct = 0.0;
  for (double o : offsets) m.offset_pct = std::max(m.offset_pct, std::fabs(o));
  if (!offsets.empty()) m.offset_up_pct = offsets.front();
  if (offsets.size() > 1) m.offset_down_pct = offsets[1];
  if (std::any_of(offsets.begin(), offsets.end(), [](double o) { return !std::isfinite(o); })) {
    m.offset_pct = kNaN;
  }
  m.pattern_s = static_cast<double>(f0.periods) * T;
  return m;
}

TaskRunMetrics predict_logged_run(const model::RigParams& rig_params,
                                  const controller::CalibrationFile& calibration,
                                  const controller::ControlOptions& control,
                                  const std::string& pattern_text, const std::string& name,
                                  std::uint64_t seed, double transient_s,
                                  std::array<bool, 3> sent_replica) {
  struct Rows final : controller::LogSink {
    std::vector<double> t, y;
    void write(const controller::LogRow& row) noexcept override {
      t.push_back(row.time_s);
      y.push_back(-row.force_mn[1]);
    }
  };
  controller::PatternFile patterns = controller::parse_pattern_file(pattern_text, name);
  const controller::PatternFile scored = patterns;
  model::RigParams rig = rig_params;
  rig.seed = seed;
  hw::SimRig sim(rig);
  const hw::SentReplicaView view(sim.handles(), sent_replica);
  controller::ControlProgram program(std::move(patterns), calibration, control, view.handles());
  Rows rows;
  const controller::RunSummary summary = program.run(rows);
  return score_force_run(scored, 1.0 / control.frequency_hz, rows.t, rows.y, summary.aborted,
                         transient_s, name);
}

TaskResult run_task(const model::RigParams& rig_params,
                    const controller::CalibrationFile& calibration,
                    const controller::ControlOptions& control, const TuneTask& task,
                    const controller::ForcePidGains& gains, std::uint64_t seed,
                    std::array<bool, 3> sent_replica) {
  task.validate();
  TaskResult result;
  const double T = 1.0 / control.frequency_hz;
  for (const auto& [label, text] : task_patterns(task)) {
    controller::PatternFile patterns = controller::parse_pattern_file(text, label);
    const controller::PatternFile scored = patterns;  // the program takes its own copy
    long periods = 0;
    for (const controller::Pattern& p : patterns.patterns) {
      periods += std::lround(p.duration_ms * 1e-3 / T);
    }
    model::RigParams rig = rig_params;
    rig.seed = seed;
    hw::SimRig sim(rig);
    const hw::SentReplicaView view(sim.handles(), sent_replica);
    controller::ControlOptions c = control;
    c.gains[2] = gains;
    controller::ControlProgram program(std::move(patterns), calibration, c, view.handles());
    TrueForceSink sink(sim, static_cast<std::size_t>(periods) + 2);
    const controller::RunSummary summary = program.run(sink);
    std::vector<double> y(sink.t().size());
    for (std::size_t n = 0; n < y.size(); ++n) y[n] = sink.y(n);
    TaskRunMetrics m =
        score_force_run(scored, T, sink.t(), y, summary.aborted, task.transient_s, label);
    m.cost = task_run_cost(m, task, m.pattern_s);
    result.tripped = result.tripped || m.tripped;
    result.cost += m.cost;
    result.runs.push_back(std::move(m));
  }
  if (!result.runs.empty()) result.cost /= static_cast<double>(result.runs.size());
  return result;
}

}  // namespace ipamacs::tuning
