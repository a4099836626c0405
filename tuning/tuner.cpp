#include "tuning/tuner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <mutex>
#include <nlopt.hpp>
#include <stdexcept>
#include <thread>

#include "core/number_format.h"

namespace ipamacs::tuning {

namespace {

using controller::ForcePidGains;

int thread_count(int requested, int work) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, std::min(requested > 0 ? requested : cores, work));
}

// Metrics with NaN (never reached) replaced by the window, so averages stay finite.
StepMetrics finite(StepMetrics m, double window_s) {
  if (!std::isfinite(m.rise_time_s)) m.rise_time_s = window_s;
  if (!std::isfinite(m.time_to_reach_s)) m.time_to_reach_s = window_s;
  return m;
}

double seed_cost(const ForceStepProblem& p, const ForceStepResponse& r, const TuneOptions& o,
                 StepMetrics* metrics, bool* unstable) {
  const double h = p.reference_mn - p.preload_mn;
  const double preload_cost_mse = h * h;
  const double preload_cost_itae = std::fabs(h) * 0.5 * p.step_s * p.step_s;
  *unstable = !r.completed();
  StepMetrics m;
  bool usable = true;
  try {
    m = step_metrics(r.t_s, r.force_mn, r.step_time_s, p.preload_mn, p.reference_mn);
  } catch (const std::invalid_argument&) {
    usable = false;  // tripped before or right after the step
  }
  if (*unstable || !usable) {
    StepMetrics bad;
    bad.rise_time_s = bad.settling_time_s = bad.time_to_reach_s = p.step_s;
    bad.overshoot_pct = usable ? m.overshoot_pct : 0.0;
    bad.mse = 10.0 * preload_cost_mse;
    bad.itae = 10.0 * preload_cost_itae;
    bad.steady_state_error = h;
    *metrics = bad;
    switch (o.objective) {
      case Objective::kMse:
        return bad.mse;
      case Objective::kItae:
        return bad.itae;
      case Objective::kSpec:
        return 10.0 * 2.0 * p.step_s;
    }
  }
  m = finite(m, p.step_s);
  *metrics = m;
  const double max_os = o.max_overshoot_pct > 0.0 ? o.max_overshoot_pct
                                                  : (o.objective == Objective::kSpec ? 10.0 : 0.0);
  const double excess = max_os > 0.0 ? std::max(0.0, m.overshoot_pct - max_os) : 0.0;
  switch (o.objective) {
    case Objective::kMse:
      return m.mse * (1.0 + 0.1 * excess);
    case Objective::kItae:
      return m.itae * (1.0 + 0.1 * excess);
    case Objective::kSpec: {
      const double ss = std::fabs(m.steady_state_error) / std::fabs(h);
      return m.settling_time_s + m.rise_time_s + 0.1 * excess + 10.0 * std::max(0.0, ss - 0.02);
    }
  }
  return 0.0;
}

nlopt::algorithm global_algorithm(const std::string& name) {
  if (name == "direct-l") return nlopt::GN_DIRECT_L;
  if (name == "crs2") return nlopt::GN_CRS2_LM;
  if (name == "mlsl") return nlopt::G_MLSL_LDS;
  if (name == "isres") return nlopt::GN_ISRES;
  throw std::invalid_argument("unknown global algorithm '" + name +
                              "' (direct-l, crs2, mlsl, isres)");
}

nlopt::algorithm local_algorithm(const std::string& name) {
  if (name == "bobyqa") return nlopt::LN_BOBYQA;
  if (name == "sbplx") return nlopt::LN_SBPLX;
  throw std::invalid_argument("unknown local algorithm '" + name + "' (bobyqa, sbplx, none)");
}

// The search vector: log₁₀ G, log₁₀ Ti, Td; with `schedule` log₁₀ s, log₁₀ e_s; with
// `feedforward` its gain; with `two_dof` the set-point weight b; with `integral_band` log₁₀ β.
ForcePidGains gains_at(const std::vector<double>& x, const TuneOptions& o) {
  ForcePidGains g;
  g.g = std::pow(10.0, x[0]);
  g.ti = std::pow(10.0, x[1]);
  g.td = std::max(0.0, x[2]);
  g.anti_windup = o.anti_windup;
  std::size_t i = 3;
  if (o.schedule) {
    g.schedule_factor = std::max(1.0, std::pow(10.0, x[i++]));
    g.schedule_band_mn = std::pow(10.0, x[i++]);
  }
  if (o.feedforward) {
    g.surface_feedforward = true;
    g.feedforward_window_s = o.feedforward_window_s;
    g.feedforward_gain = std::clamp(x[i++], 0.0, 2.0);
  }
  if (o.two_dof) {
    g.derivative_on_measurement = true;
    g.setpoint_weight = std::clamp(x[i++], 0.0, 1.0);
  }
  if (o.integral_band) g.integral_band = std::pow(10.0, x[i++]);
  if (o.braking_curve) {
    g.braking_curve = true;
    g.braking_margin = std::max(0.0, x[i++]);
    g.braking_band = std::clamp(x[i++], 1e-3, 1.0);
  }
  return g;
}

std::vector<double> point_of(const ForcePidGains& g, const TuneOptions& o) {
  std::vector<double> x = {std::log10(g.g), std::log10(g.ti), g.td};
  if (o.schedule) {
    x.push_back(std::log10(g.schedule_factor));
    x.push_back(std::log10(g.schedule_band_mn));
  }
  if (o.feedforward) x.push_back(g.surface_feedforward ? g.feedforward_gain : 1.0);
  if (o.two_dof) x.push_back(g.setpoint_weight);
  if (o.integral_band) x.push_back(std::log10(g.integral_band > 0 ? g.integral_band : 1.0));
  if (o.braking_curve) {
    x.push_back(g.braking_margin);
    x.push_back(g.braking_band);
  }
  return x;
}

// The NLopt objective: every call is one candidate, every candidate runs all seeds.
struct Search {
  const ForceStepProblem* problem;
  const TuneOptions* options;
  std::atomic<long> evaluations{0};
  std::mutex mutex;
  Evaluation best;
  bool have_best = false;
  const char* stage = "global";

  double operator()(const std::vector<double>& x) {
    const Evaluation e = evaluate_gains(*problem, gains_at(x, *options), *options);
    const long n = ++evaluations;
    std::lock_guard<std::mutex> lock(mutex);
    if (!have_best || e.cost < best.cost) {
      best = e;
      have_best = true;
    }
    if (options->progress) options->progress({n, best.cost, best.gains, stage});
    return e.cost;
  }
  static double call(const std::vector<double>& x, std::vector<double>& /*grad*/, void* self) {
    return (*static_cast<Search*>(self))(x);
  }
};

void run_nlopt(nlopt::opt& opt, std::vector<double>& x) {
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // Converged as far as the (noisy) objective allows; the best point is kept.
  } catch (const nlopt::forced_stop&) {
  }
}

// The search box of `options` (lo, hi per dimension, see point_of()).
void search_box(const TuneOptions& options, std::vector<double>& lo, std::vector<double>& hi) {
  const GainBounds& b = options.bounds;
  lo = {std::log10(b.g_min), std::log10(b.ti_min), b.td_min};
  hi = {std::log10(b.g_max), std::log10(b.ti_max), b.td_max};
  if (options.schedule) {
    lo.insert(lo.end(), {std::log10(b.factor_min), std::log10(b.band_min_mn)});
    hi.insert(hi.end(), {std::log10(b.factor_max), std::log10(b.band_max_mn)});
  }
  if (options.feedforward) lo.push_back(0.0), hi.push_back(1.5);
  if (options.two_dof) lo.push_back(0.0), hi.push_back(1.0);
  if (options.integral_band) {
    lo.push_back(std::log10(b.integral_band_min)), hi.push_back(std::log10(b.integral_band_max));
  }
  if (options.braking_curve) {
    lo.insert(lo.end(), {b.braking_margin_min, b.braking_band_min});
    hi.insert(hi.end(), {b.braking_margin_max, b.braking_band_max});
  }
}

// The radical inverse of i in `base`: the i-th Halton coordinate in [0, 1).
double radical_inverse(unsigned i, unsigned base) {
  double f = 1.0, r = 0.0;
  while (i > 0) {
    f /= base;
    r += f * static_cast<double>(i % base);
    i /= base;
  }
  return r;
}

// The i-th start point: i = 0 the published gains clamped into the box, else Halton point i.
std::vector<double> start_point(int i, const TuneOptions& options) {
  std::vector<double> lo, hi;
  search_box(options, lo, hi);
  std::vector<double> x = point_of(ForcePidGains{}, options);
  static const unsigned kBases[] = {2, 3, 5, 7, 11, 13};
  for (std::size_t k = 0; k < x.size(); ++k) {
    x[k] = i == 0 ? std::clamp(x[k], lo[k], hi[k])
                  : lo[k] + (hi[k] - lo[k]) * radical_inverse(static_cast<unsigned>(i), kBases[k]);
  }
  return x;
}

}  // namespace

Objective parse_objective(const std::string& name) {
  if (name == "mse") return Objective::kMse;
  if (name == "itae") return Objective::kItae;
  if (name == "spec") return Objective::kSpec;
  throw std::invalid_argument("unknown objective '" + name + "' (mse, itae, spec)");
}

const char* objective_name(Objective o) {
  switch (o) {
    case Objective::kMse:
      return "mse";
    case Objective::kItae:
      return "itae";
    case Objective::kSpec:
      return "spec";
  }
  return "?";
}

void GainBounds::validate() const {
  if (!(g_min > 0.0 && g_max > g_min)) throw std::invalid_argument("tune: G bounds: 0 < min < max");
  if (!(ti_min > 0.0 && ti_max > ti_min)) {
    throw std::invalid_argument("tune: Ti bounds: 0 < min < max");
  }
  if (!(td_min >= 0.0 && td_max >= td_min)) {
    throw std::invalid_argument("tune: Td bounds: 0 <= min <= max");
  }
  if (!(factor_min >= 1.0 && factor_max >= factor_min)) {
    throw std::invalid_argument("tune: schedule factor bounds: 1 <= min <= max");
  }
  if (!(braking_margin_min >= 0.0 && braking_margin_max >= braking_margin_min)) {
    throw std::invalid_argument("tune: braking margin bounds: 0 <= min <= max");
  }
  if (!(braking_band_min > 0.0 && braking_band_max <= 1.0 &&
        braking_band_max >= braking_band_min)) {
    throw std::invalid_argument("tune: braking band bounds: 0 < min <= max <= 1");
  }
  if (!(integral_band_min > 0.0 && integral_band_max >= integral_band_min)) {
    throw std::invalid_argument("tune: integral band bounds: 0 < min <= max");
  }
  if (!(band_min_mn > 0.0 && band_max_mn >= band_min_mn)) {
    throw std::invalid_argument("tune: schedule band bounds: 0 < min <= max");
  }
}

void TuneOptions::validate() const {
  if (seeds < 1 || seeds > 64) throw std::invalid_argument("tune: seeds must be 1…64");
  if (global_evaluations < 0 || local_evaluations < 0 ||
      global_evaluations + local_evaluations < 1) {
    throw std::invalid_argument("tune: the evaluation budget must be at least 1");
  }
  if (!(max_overshoot_pct >= 0.0)) throw std::invalid_argument("tune: max overshoot must be >= 0");
  if (!(xtol_rel > 0.0) || !(ftol_rel > 0.0)) {
    throw std::invalid_argument("tune: tolerances must be > 0");
  }
  global_algorithm(algorithm);
  if (local != "none") local_algorithm(local);
  bounds.validate();
  task.validate();
  if (robust.rule == RobustRule::kCvar && !(robust.alpha > 0.0 && robust.alpha <= 1.0)) {
    throw std::invalid_argument("tune: cvar alpha must be in (0, 1]");
  }
  if (starts < 0 || starts > 100000) throw std::invalid_argument("tune --starts: 0…100000");
  if (starts > 0 && (local == "none" || local_evaluations < 1)) {
    throw std::invalid_argument(
        "tune --starts: every start is a local search; it needs --local bobyqa or sbplx and "
        "--local-evals ≥ 1");
  }
  if (shard.n < 1 || shard.k < 1 || shard.k > shard.n) {
    throw std::invalid_argument("tune --shard: expected K/N with 1 ≤ K ≤ N");
  }
}

Robust parse_robust(const std::string& spec) {
  Robust r;
  if (spec == "mean") return r;
  if (spec == "worst") {
    r.rule = RobustRule::kWorst;
    return r;
  }
  if (spec.rfind("cvar:", 0) == 0) {
    r.rule = RobustRule::kCvar;
    std::size_t used = 0;
    try {
      r.alpha = std::stod(spec.substr(5), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != spec.size() - 5 || !(r.alpha > 0.0 && r.alpha <= 1.0)) {
      throw std::invalid_argument("--robust " + spec + ": expected cvar:ALPHA with 0 < ALPHA ≤ 1");
    }
    return r;
  }
  throw std::invalid_argument("--robust " + spec + ": expected mean, worst or cvar:ALPHA");
}

std::string Robust::text() const {
  switch (rule) {
    case RobustRule::kMean:
      return "mean";
    case RobustRule::kWorst:
      return "worst";
    case RobustRule::kCvar: {
      char b[32];
      std::snprintf(b, sizeof b, "cvar:%g", alpha);
      return b;
    }
  }
  return "?";
}

double combine_costs(std::vector<double> costs, const Robust& r) {
  if (costs.empty()) return 0.0;
  if (r.rule == RobustRule::kWorst) return *std::max_element(costs.begin(), costs.end());
  std::size_t k = costs.size();
  if (r.rule == RobustRule::kCvar) {
    k = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(r.alpha * static_cast<double>(costs.size()) - 1e-9)));
    std::sort(costs.begin(), costs.end(), std::greater<>());
  }
  double sum = 0;
  for (std::size_t i = 0; i < k; ++i) sum += costs[i];
  return sum / static_cast<double>(k);
}

ForcePidGains start_gains(int i, const TuneOptions& options) {
  return gains_at(start_point(i, options), options);
}

void add_weighted(StepMetrics& sum, const StepMetrics& m, double w) {
  sum.rise_time_s += w * m.rise_time_s;
  sum.settling_time_s += w * m.settling_time_s;
  sum.overshoot_pct += w * m.overshoot_pct;
  sum.steady_state_error += w * m.steady_state_error;
  sum.time_to_reach_s += w * m.time_to_reach_s;
  sum.mse += w * m.mse;
  sum.itae += w * m.itae;
  sum.samples += m.samples;
}

void add_weighted(TaskRunMetrics& sum, const TaskRunMetrics& x, double w) {
  sum.reach_s += w * x.reach_s;
  sum.overshoot_pct += w * x.overshoot_pct;
  sum.hold_error_pct += w * x.hold_error_pct;
  sum.offset_pct += w * x.offset_pct;
  sum.offset_up_pct += w * x.offset_up_pct;
  sum.offset_down_pct += w * x.offset_down_pct;
  sum.rms_pct += w * x.rms_pct;
  sum.cost += w * x.cost;
  sum.tripped = sum.tripped || x.tripped;
}

RunOutcome evaluate_run(const ForceStepProblem& problem, const model::RigParams& rig,
                        const TuneTask& task, const ForcePidGains& gains,
                        const TuneOptions& options, std::uint64_t seed) {
  RunOutcome out;
  if (task.kind == TaskKind::kStep) {
    ForceStepProblem p = problem;
    p.rig = rig;
    const ForceStepResponse r = run_force_step(p, gains, seed);
    out.cost = seed_cost(p, r, options, &out.step, &out.tripped);
  } else {
    out.task = run_task(rig, problem.calibration, problem.control, task, gains, seed,
                        problem.sent_replica);
    out.cost = out.task.cost;
    out.tripped = out.task.tripped;
  }
  return out;
}

void run_jobs(int jobs, int threads, const std::function<void(int)>& job) {
  const int n = thread_count(threads, jobs);
  if (n <= 1) {
    for (int j = 0; j < jobs; ++j) job(j);
    return;
  }
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < n; ++t) {
    pool.emplace_back([&]() {
      for (int j; (j = next++) < jobs;) job(j);
    });
  }
  for (std::thread& t : pool) t.join();
}

Evaluation evaluate_gains(const ForceStepProblem& problem, const ForcePidGains& gains,
                          const TuneOptions& options) {
  gains.validate();
  const int n = options.seeds;
  const std::vector<PlantVariant> nominal{{"nominal", "", problem.rig}};
  const std::vector<PlantVariant>& variants = options.variants.empty() ? nominal : options.variants;
  const int nv = static_cast<int>(variants.size());
  const int jobs = n * nv;
  std::vector<double> costs(static_cast<std::size_t>(jobs));
  std::vector<StepMetrics> metrics(static_cast<std::size_t>(jobs));
  std::vector<char> unstable(static_cast<std::size_t>(jobs));
  std::vector<TaskResult> tasks(static_cast<std::size_t>(jobs));
  const bool step = options.task.kind == TaskKind::kStep;
  run_jobs(jobs, options.threads, [&](int j) {
    const std::size_t i = static_cast<std::size_t>(j);
    RunOutcome r =
        evaluate_run(problem, variants[static_cast<std::size_t>(j / n)].rig, options.task, gains,
                     options, static_cast<std::uint64_t>(j % n) + 1);
    costs[i] = r.cost;
    unstable[i] = r.tripped;
    metrics[i] = r.step;
    tasks[i] = std::move(r.task);
  });
  Evaluation e;
  e.gains = gains;
  e.variant_costs.assign(static_cast<std::size_t>(nv), 0.0);
  e.variant_tripped.assign(static_cast<std::size_t>(nv), 0);
  for (int j = 0; j < jobs; ++j) {
    const std::size_t i = static_cast<std::size_t>(j), v = static_cast<std::size_t>(j / n);
    e.variant_costs[v] += costs[i] / n;
    e.variant_tripped[v] = e.variant_tripped[v] || unstable[i];
    e.unstable_runs += unstable[i];
    if (v == 0) add_weighted(e.metrics, metrics[i], 1.0 / n);
  }
  e.cost = combine_costs(e.variant_costs, options.robust);
  if (!step) {
    // The first variant's task metrics, averaged over its seeds.
    e.task_runs = tasks[0].runs;
    for (TaskRunMetrics& m : e.task_runs) {
      m.reach_s = m.overshoot_pct = m.hold_error_pct = m.offset_pct = 0;
      m.offset_up_pct = m.offset_down_pct = m.rms_pct = m.cost = 0;
      m.tripped = false;
    }
    for (int k = 0; k < n; ++k) {
      const TaskResult& t = tasks[static_cast<std::size_t>(k)];
      for (std::size_t r = 0; r < t.runs.size() && r < e.task_runs.size(); ++r) {
        add_weighted(e.task_runs[r], t.runs[r], 1.0 / n);
      }
    }
  }
  return e;
}

namespace {

// A local search from x with the options' local algorithm and budget; `search` keeps its best.
void polish(Search& search, std::vector<double> x, const std::vector<double>& lo,
            const std::vector<double>& hi, const TuneOptions& options) {
  const auto dims = static_cast<unsigned>(lo.size());
  nlopt::opt local(local_algorithm(options.local), dims);
  local.set_lower_bounds(lo);
  local.set_upper_bounds(hi);
  local.set_min_objective(&Search::call, &search);
  local.set_maxeval(options.local_evaluations);
  local.set_xtol_rel(options.xtol_rel);
  local.set_ftol_rel(options.ftol_rel);
  // A first step of a tenth of the box: enough to leave the noise floor of the cost.
  std::vector<double> step(dims);
  for (unsigned k = 0; k < dims; ++k) {
    step[k] = hi[k] > lo[k] ? 0.1 * (hi[k] - lo[k]) : 1.0;  // fixed variables: unused
  }
  local.set_initial_step(step);
  for (unsigned k = 0; k < dims; ++k) x[k] = std::clamp(x[k], lo[k], hi[k]);
  run_nlopt(local, x);
}

}  // namespace

TuneResult tune(const ForceStepProblem& problem, const TuneOptions& options) {
  problem.validate();
  options.validate();
  if (options.starts == 0 && !options.shard.whole()) {
    throw std::invalid_argument(
        "tune --shard: the global search (" + options.algorithm +
        ") is sequential and cannot be split; shard a multi-start search (--starts M) or an "
        "evaluation (--evaluate GAINS)");
  }
  if (options.starts > 0 && options.starts < options.shard.n) {
    throw std::invalid_argument("tune --shard " + options.shard.text() + ": only " +
                                std::to_string(options.starts) + " starts to split");
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> lo, hi;
  search_box(options, lo, hi);
  const auto dims = static_cast<unsigned>(lo.size());
  Search search;
  search.problem = &problem;
  search.options = &options;
  std::vector<StartResult> starts;
  long global_count = 0;

  if (options.starts > 0) {
    // Independent local searches; the overall best is the lowest cost, the lower start on a tie
    // (the order a merge of shards sees them in).
    search.stage = "start";
    for (int i = 0; i < options.starts; ++i) {
      if (!options.shard.owns(static_cast<std::size_t>(i))) continue;
      Search one;
      one.problem = &problem;
      one.options = &options;
      one.stage = "start";
      polish(one, start_point(i, options), lo, hi, options);
      StartResult s;
      s.index = i;
      s.start = start_gains(i, options);
      s.best = one.best;
      s.evaluations = one.evaluations.load();
      search.evaluations += s.evaluations;
      if (!search.have_best || s.best.cost < search.best.cost) {
        search.best = s.best;
        search.have_best = true;
      }
      if (options.progress) {
        options.progress(
            {search.evaluations.load(), search.best.cost, search.best.gains, "starts"});
      }
      starts.push_back(std::move(s));
    }
  } else {
    // Start (and the local stage's fallback): the published gains, clamped into the bounds.
    std::vector<double> x = start_point(0, options);
    if (options.global_evaluations > 0) {
      nlopt::opt global(global_algorithm(options.algorithm), dims);
      global.set_lower_bounds(lo);
      global.set_upper_bounds(hi);
      global.set_min_objective(&Search::call, &search);
      global.set_maxeval(options.global_evaluations);
      global.set_xtol_rel(options.xtol_rel);
      if (options.algorithm == "mlsl") {
        nlopt::opt inner(nlopt::LN_BOBYQA, dims);
        inner.set_xtol_rel(1e-2);
        inner.set_maxeval(20);
        global.set_local_optimizer(inner);
      }
      if (options.algorithm == "crs2" || options.algorithm == "isres") {
        global.set_population(static_cast<unsigned>(std::max(10, options.global_evaluations / 5)));
      }
      run_nlopt(global, x);
    }
    global_count = search.evaluations.load();
    if (search.have_best) x = point_of(search.best.gains, options);
    if (options.local != "none" && options.local_evaluations > 0) {
      search.stage = "local";
      polish(search, x, lo, hi, options);
    }
  }

  TuneResult r;
  r.best = search.best;
  r.evaluations = search.evaluations.load();
  r.global_evaluations = global_count;
  r.published = evaluate_gains(problem, ForcePidGains{}, options);
  r.algorithm = options.algorithm + (options.local == "none" ? "" : " + " + options.local);
  r.objective = options.objective;
  r.seeds = options.seeds;
  r.task = options.task.label();
  if (!options.variants.empty()) {
    r.robust = options.robust.text();
    for (const PlantVariant& v : options.variants) {
      r.variant_names.push_back(v.name);
      r.variant_about.push_back(v.about);
    }
  }
  r.starts = std::move(starts);
  r.starts_total = options.starts;
  r.shard = options.shard;
  if (options.starts > 0)
    r.algorithm = std::to_string(options.starts) + " starts × " + options.local;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string TuneResult::report() const {
  std::string out;
  char line[512];
  std::snprintf(
      line, sizeof line,
      "tune: %s %s over %d seed%s%s, %s: %ld evaluations (%ld global), %.2f s "
      "(%.1f ms per evaluation of %zu runs)\n",
      task == "step" ? "objective" : "task",
      task == "step" ? objective_name(objective) : task.c_str(), seeds, seeds == 1 ? "" : "s",
      variant_names.empty() ? ""
                            : (" × " + std::to_string(variant_names.size()) + " variants").c_str(),
      algorithm.c_str(), evaluations, global_evaluations, wall_s,
      evaluations > 0 ? 1e3 * wall_s / static_cast<double>(evaluations + 1) : 0.0,
      static_cast<std::size_t>(seeds) * std::max<std::size_t>(1, variant_names.size()));
  if (evaluated) {
    out = core::format(
        "evaluate: the given and the published gains on the %s %s over %d seed%s%s, "
        "%zu units, %.2f s\n",
        task == "step" ? "objective" : "task",
        task == "step" ? objective_name(objective) : task.c_str(), seeds, seeds == 1 ? "" : "s",
        variant_names.empty()
            ? ""
            : (" × " + std::to_string(variant_names.size()) + " variants").c_str(),
        units, wall_s);
  } else {
    out += line;
  }
  out += "  (Ti in reference periods of 20 ms, Td in s; G dimensionless)\n";
  const char* mine = evaluated ? "given" : "tuned";
  for (const StartResult& st : starts) {
    out += core::format(
        "  start %-3d from G %-8.4g Ti %-8.4g Td %-8.4g -> G %-9.5g Ti %-9.5g Td %-9.5g cost "
        "%-11.5g (%ld evaluations)\n",
        st.index, st.start.g, st.start.ti, st.start.td, st.best.gains.g, st.best.gains.ti,
        st.best.gains.td, st.best.cost, st.evaluations);
  }
  auto row = [&](const char* name, const Evaluation& e) {
    std::snprintf(line, sizeof line, "  %-9s G %-9.5g Ti %-9.5g Td %-9.5g cost %-11.5g", name,
                  e.gains.g, e.gains.ti, e.gains.td, e.cost);
    out += line;
    if (e.gains.schedule_factor > 1.0 || e.gains.anti_windup) {
      std::snprintf(line, sizeof line, " [schedule ×%.3g within %.3g mN%s]",
                    e.gains.schedule_factor, e.gains.schedule_band_mn,
                    e.gains.anti_windup ? ", anti-windup" : "");
      out += line;
    }
    std::snprintf(line, sizeof line,
                  " rise %.3f s, settle %.3f s, overshoot %.1f %%, steady %+.4f mN, MSE %.4g%s\n",
                  e.metrics.rise_time_s, e.metrics.settling_time_s, e.metrics.overshoot_pct,
                  e.metrics.steady_state_error, e.metrics.mse,
                  e.unstable_runs ? "  (UNSTABLE runs)" : "");
    out += line;
  };
  const bool step = task == "step";
  auto task_rows = [&](const char* name, const Evaluation& e) {
    for (const TaskRunMetrics& m : e.task_runs) {
      std::snprintf(line, sizeof line,
                    "    %-9s %-16s reach %.3f s, overshoot %.1f %%, hold %+.2f %%, offset %.2f "
                    "%% (up %+.2f, down %+.2f), RMS %.2f %%, cost %.4g%s\n",
                    name, m.label.c_str(), m.reach_s, m.overshoot_pct, m.hold_error_pct,
                    m.offset_pct, m.offset_up_pct, m.offset_down_pct, m.rms_pct, m.cost,
                    m.tripped ? "  (TRIPPED)" : "");
      out += line;
    }
  };
  if (step) {
    row(mine, best);
    row("published", published);
  } else {
    auto gains_row = [&](const char* name, const Evaluation& e) {
      std::snprintf(line, sizeof line, "  %-9s G %-9.5g Ti %-9.5g Td %-9.5g cost %-11.5g", name,
                    e.gains.g, e.gains.ti, e.gains.td, e.cost);
      out += line;
      if (e.gains.surface_feedforward) {
        out += core::format(" [feedforward ×%.3g over %.3g s]", e.gains.feedforward_gain,
                            e.gains.feedforward_window_s);
      }
      if (e.gains.setpoint_weight != 1.0 || e.gains.derivative_on_measurement) {
        out += core::format(" [2-DOF b = %.3g%s]", e.gains.setpoint_weight,
                            e.gains.derivative_on_measurement ? ", D on the measurement" : "");
      }
      if (e.gains.integral_band > 0.0) {
        out += core::format(" [integral within %.3g x |F_ref|]", e.gains.integral_band);
      }
      if (e.gains.braking_curve) {
        out += core::format(" [braking curve to %.3g x |F_ref| beyond %.3g x |F_ref|]",
                            1 + e.gains.braking_margin, e.gains.braking_band);
      }
      out += e.unstable_runs ? "  (runs TRIPPED a limit)\n" : "\n";
    };
    out += "  task: " + task + " (metrics on the true force, mean over the seeds)\n";
    gains_row(mine, best);
    task_rows(mine, best);
    gains_row("published", published);
    task_rows("published", published);
  }
  if (!variant_names.empty()) {
    std::snprintf(line, sizeof line, "  %zu plant variants, combined by %s:\n",
                  variant_names.size(), robust.c_str());
    out += line;
    for (std::size_t v = 0; v < variant_names.size(); ++v) {
      const double tc = v < best.variant_costs.size() ? best.variant_costs[v] : NAN;
      const double pc = v < published.variant_costs.size() ? published.variant_costs[v] : NAN;
      const bool tt = v < best.variant_tripped.size() && best.variant_tripped[v];
      const bool pt = v < published.variant_tripped.size() && published.variant_tripped[v];
      std::snprintf(line, sizeof line, "    %-8s %s %-10.4g%s published %-10.4g%s %s\n",
                    variant_names[v].c_str(), mine, tc, tt ? " TRIPS" : "      ", pc,
                    pt ? " TRIPS" : "      ", variant_about[v].c_str());
      out += line;
    }
  }
  if (published.cost > 0.0) {
    std::snprintf(line, sizeof line, "  %s cost is %.1f %% of the published gains' cost\n", mine,
                  100.0 * best.cost / published.cost);
    out += line;
  }
  return out;
}

std::string gains_file_text(const TuneResult& r, const ForceStepProblem& p) {
  const ForcePidGains& g = r.best.gains;
  const std::string what =
      r.task == "step" ? core::format("step %.4g -> %.4g mN", p.preload_mn, p.reference_mn)
                       : "task " + r.task +
                             (r.robust.empty() ? std::string()
                                               : ", " + std::to_string(r.variant_names.size()) +
                                                     " variants (" + r.robust + ")");
  std::string out = core::format(
      "# Force-controller gains from `ipamacs tune` (objective %s, %d seed(s), %s):\n"
      "# %s at %g Hz; cost %.6g (published gains: %.6g).\n"
      "# Read by `ipamacs run --gains FILE` (controller/gains_file.h).\n",
      r.task == "step" ? objective_name(r.objective) : "the task's", r.seeds, r.algorithm.c_str(),
      what.c_str(), p.control.frequency_hz, r.best.cost, r.published.cost);
  if (g.beyond_published()) out += "version = 2\n";
  // key = value, its unit as a comment in one column.
  const auto key = [](const std::string& kv, const std::string& comment) {
    return kv + std::string(kv.size() < 30 ? 30 - kv.size() : 1, ' ') + "# " + comment + "\n";
  };
  out += core::format(
      "form = \"%s\"\n\n[z]\n",
      p.control.pid_form == controller::PidForm::kPublished ? "published" : "rate-independent");
  out += key(core::format("g = %.10g", g.g), "loop gain G (dimensionless)");
  out += key(core::format("ti = %.10g", g.ti),
             core::format("integral time Ti in reference periods of 20 ms (%.4g s)", 0.02 * g.ti));
  out += key(core::format("td = %.10g", g.td), "derivative time Td [s]");
  out += core::format("anti_windup = %s\n", g.anti_windup ? "true" : "false");
  out += key(core::format("schedule_factor = %.10g", g.schedule_factor),
             "gain x this far from the reference (1: off)");
  out += key(core::format("schedule_band_mn = %.10g", g.schedule_band_mn),
             "|error| of the full factor [mN]");
  if (g.beyond_published()) {
    out += core::format(
        "setpoint_weight = %.10g\nderivative_on_measurement = %s\nsurface_feedforward = %s\n"
        "feedforward_gain = %.10g\nfeedforward_window_s = %.10g\n",
        g.setpoint_weight, g.derivative_on_measurement ? "true" : "false",
        g.surface_feedforward ? "true" : "false", g.feedforward_gain, g.feedforward_window_s);
    out += key(core::format("integral_band = %.10g", g.integral_band),
               "integrate only while |error| <= this x |F_ref| (0: always)");
    out += core::format("braking_curve = %s\n", g.braking_curve ? "true" : "false");
    out += key(core::format("braking_margin = %.10g", g.braking_margin),
               "the braking curve aims at (1 + this) x |F_ref|");
    out += key(core::format("braking_band = %.10g", g.braking_band),
               "it drives while |F_ref| - F > this x |F_ref|");
  }
  return out;
}

}  // namespace ipamacs::tuning
