#include "tuning/shard.h"

#include <toml++/toml.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "core/input_file.h"
#include "core/number_format.h"
#include "core/toml_reader.h"

namespace ipamacs::tuning {
namespace {

using controller::ForcePidGains;

constexpr std::int64_t kFormat = 1;

[[noreturn]] void raise_runtime(const std::string& message) { throw std::runtime_error(message); }

// The fields of each record, once for writing and reading (names are the file's keys).
template <class T>
struct Fields {
  std::vector<std::pair<const char*, double T::*>> reals;
  std::vector<std::pair<const char*, bool T::*>> flags;
};

const Fields<ForcePidGains>& gains_fields() {
  static const Fields<ForcePidGains> f{
      {{"g", &ForcePidGains::g},
       {"ti", &ForcePidGains::ti},
       {"td", &ForcePidGains::td},
       {"schedule_factor", &ForcePidGains::schedule_factor},
       {"schedule_band_mn", &ForcePidGains::schedule_band_mn},
       {"setpoint_weight", &ForcePidGains::setpoint_weight},
       {"feedforward_gain", &ForcePidGains::feedforward_gain},
       {"feedforward_window_s", &ForcePidGains::feedforward_window_s},
       {"integral_band", &ForcePidGains::integral_band},
       {"braking_margin", &ForcePidGains::braking_margin},
       {"braking_band", &ForcePidGains::braking_band}},
      {{"anti_windup", &ForcePidGains::anti_windup},
       {"derivative_on_measurement", &ForcePidGains::derivative_on_measurement},
       {"surface_feedforward", &ForcePidGains::surface_feedforward},
       {"braking_curve", &ForcePidGains::braking_curve}}};
  return f;
}

const Fields<StepMetrics>& step_fields() {
  static const Fields<StepMetrics> f{{{"rise_time_s", &StepMetrics::rise_time_s},
                                      {"settling_time_s", &StepMetrics::settling_time_s},
                                      {"overshoot_pct", &StepMetrics::overshoot_pct},
                                      {"steady_state_error", &StepMetrics::steady_state_error},
                                      {"time_to_reach_s", &StepMetrics::time_to_reach_s},
                                      {"mse", &StepMetrics::mse},
                                      {"itae", &StepMetrics::itae}},
                                     {}};
  return f;
}

const Fields<TaskRunMetrics>& run_fields() {
  static const Fields<TaskRunMetrics> f{{{"reference_mn", &TaskRunMetrics::reference_mn},
                                         {"reach_s", &TaskRunMetrics::reach_s},
                                         {"overshoot_pct", &TaskRunMetrics::overshoot_pct},
                                         {"hold_error_pct", &TaskRunMetrics::hold_error_pct},
                                         {"offset_pct", &TaskRunMetrics::offset_pct},
                                         {"offset_up_pct", &TaskRunMetrics::offset_up_pct},
                                         {"offset_down_pct", &TaskRunMetrics::offset_down_pct},
                                         {"rms_pct", &TaskRunMetrics::rms_pct},
                                         {"cost", &TaskRunMetrics::cost},
                                         {"pattern_s", &TaskRunMetrics::pattern_s}},
                                        {{"tripped", &TaskRunMetrics::tripped}}};
  return f;
}

template <class T>
toml::table write_fields(const T& x, const Fields<T>& f) {
  toml::table t;
  for (const auto& [name, member] : f.reals) t.insert(name, x.*member);
  for (const auto& [name, member] : f.flags) t.insert(name, x.*member);
  return t;
}

// ---- reading, with file:line:column for whatever is missing or of the wrong type

class Reader {
 public:
  explicit Reader(const std::string& source) : r_(source, raise_runtime) {}
  const core::TomlReader& toml() const { return r_; }

  const toml::node& at(const toml::table& t, const char* key, const std::string& where) const {
    const toml::node* n = t.get(key);
    if (!n) r_.fail(r_.at(t.source()) + where + ": missing key '" + key + "'");
    return *n;
  }
  const toml::table& table(const toml::table& t, const char* key, const std::string& w) const {
    return r_.table(at(t, key, w), w + "." + key);
  }
  double real(const toml::table& t, const char* key, const std::string& w) const {
    return r_.real(at(t, key, w), w + " " + key);
  }
  bool flag(const toml::table& t, const char* key, const std::string& w) const {
    return r_.boolean(at(t, key, w), w + " " + key);
  }
  long long integer(const toml::table& t, const char* key, const std::string& w) const {
    return r_.index(at(t, key, w), w + " " + key, 1LL << 30);
  }
  std::string text(const toml::table& t, const char* key, const std::string& w) const {
    return r_.text(at(t, key, w), w + " " + key);
  }
  const toml::array& array(const toml::table& t, const char* key, const std::string& w) const {
    const toml::node& n = at(t, key, w);
    if (!n.as_array()) r_.fail(r_.at(n) + w + " " + key + ": expected an array");
    return *n.as_array();
  }
  template <class T>
  T fields(const toml::table& t, const Fields<T>& f, const std::string& w) const {
    T x;
    for (const auto& [name, member] : f.reals) x.*member = real(t, name, w);
    for (const auto& [name, member] : f.flags) x.*member = flag(t, name, w);
    return x;
  }

 private:
  core::TomlReader r_;
};

toml::table evaluation_table(const Evaluation& e) {
  toml::table t;
  t.insert("gains", write_fields(e.gains, gains_fields()));
  t.insert("cost", e.cost);
  t.insert("unstable_runs", e.unstable_runs);
  toml::table m = write_fields(e.metrics, step_fields());
  m.insert("samples", static_cast<std::int64_t>(e.metrics.samples));
  t.insert("metrics", std::move(m));
  toml::array costs, tripped, runs;
  for (double c : e.variant_costs) costs.push_back(c);
  for (char c : e.variant_tripped) tripped.push_back(c != 0);
  for (const TaskRunMetrics& r : e.task_runs) {
    toml::table rt = write_fields(r, run_fields());
    rt.insert("label", r.label);
    runs.push_back(std::move(rt));
  }
  t.insert("variant_costs", std::move(costs));
  t.insert("variant_tripped", std::move(tripped));
  t.insert("task_runs", std::move(runs));
  return t;
}

TaskRunMetrics read_run(const Reader& r, const toml::table& t, const std::string& w) {
  TaskRunMetrics m = r.fields(t, run_fields(), w);
  m.label = r.text(t, "label", w);
  return m;
}

Evaluation read_evaluation(const Reader& r, const toml::table& t, const std::string& w) {
  Evaluation e;
  e.gains = r.fields(r.table(t, "gains", w), gains_fields(), w + ".gains");
  e.cost = r.real(t, "cost", w);
  e.unstable_runs = static_cast<int>(r.integer(t, "unstable_runs", w));
  const toml::table& m = r.table(t, "metrics", w);
  e.metrics = r.fields(m, step_fields(), w + ".metrics");
  e.metrics.samples = static_cast<long>(r.integer(m, "samples", w + ".metrics"));
  for (const toml::node& n : r.array(t, "variant_costs", w)) {
    e.variant_costs.push_back(r.toml().real(n, w + " variant_costs"));
  }
  for (const toml::node& n : r.array(t, "variant_tripped", w)) {
    e.variant_tripped.push_back(r.toml().boolean(n, w + " variant_tripped") ? 1 : 0);
  }
  for (const toml::node& n : r.array(t, "task_runs", w)) {
    e.task_runs.push_back(read_run(r, r.toml().table(n, w + " task_runs"), w + ".task_runs"));
  }
  return e;
}

toml::table unit_evaluation_table(const UnitEvaluation& u) {
  toml::table t;
  t.insert("cost", u.cost);
  t.insert("tripped", u.tripped);
  t.insert("unstable_runs", u.unstable_runs);
  t.insert("step", write_fields(u.step, step_fields()));
  toml::table run = write_fields(u.run, run_fields());
  run.insert("label", u.run.label);
  t.insert("run", std::move(run));
  return t;
}

UnitEvaluation read_unit_evaluation(const Reader& r, const toml::table& t, const std::string& w) {
  UnitEvaluation u;
  u.cost = r.real(t, "cost", w);
  u.tripped = r.flag(t, "tripped", w);
  u.unstable_runs = static_cast<int>(r.integer(t, "unstable_runs", w));
  u.step = r.fields(r.table(t, "step", w), step_fields(), w + ".step");
  u.run = read_run(r, r.table(t, "run", w), w + ".run");
  return u;
}

// The whole sweep's evaluations from its units (all present, in index order): a variant's
// cost is the mean over its cells, the variants combine by the result's robust rule.
void combine_sweep(TuneResult& r) {
  const Robust rule = r.robust.empty() ? Robust{} : parse_robust(r.robust);
  const std::size_t nv = std::max<std::size_t>(1, r.variant_names.size());
  const std::size_t nc = r.units / nv;
  const bool step = r.task == "step";
  for (int which = 0; which < 2; ++which) {
    Evaluation& e = which == 0 ? r.best : r.published;
    e.variant_costs.assign(nv, 0.0);
    e.variant_tripped.assign(nv, 0);
    e.unstable_runs = 0;
    e.task_runs.clear();
    e.metrics = StepMetrics{};
    for (const SweepUnit& u : r.sweep) {
      const UnitEvaluation& x = which == 0 ? u.gains : u.published;
      e.variant_costs[u.variant] += x.cost / static_cast<double>(nc);
      e.variant_tripped[u.variant] = e.variant_tripped[u.variant] || x.tripped;
      e.unstable_runs += x.unstable_runs;
      if (u.variant != 0) continue;
      if (step) {
        e.metrics = x.step;
      } else {
        e.task_runs.push_back(x.run);
      }
    }
    e.cost = combine_costs(e.variant_costs, rule);
  }
}

// One shard's file, read.
struct Partial {
  std::string source, what, fingerprint;
  Shard shard;
  std::size_t units = 0;
  TuneResult result;
  ForceStepProblem problem;
};

Partial read_partial(const std::string& text, const std::string& source) {
  const Reader r(source);
  const toml::table root = r.toml().parse(text);
  Partial p;
  p.source = source;
  const toml::node* head = root.get("partial");
  if (!head || !head->as_table()) {
    throw std::runtime_error(source +
                             ": not a partial result of `ipamacs tune --shard` (no [partial] "
                             "table)");
  }
  const toml::table& h = *head->as_table();
  const long long format = r.integer(h, "format", "[partial]");
  if (format != kFormat) {
    r.toml().fail(r.toml().at(*h.get("format")) + "[partial] format = " + std::to_string(format) +
                  ": this ipamacs reads format " + std::to_string(kFormat));
  }
  p.what = r.text(h, "what", "[partial]");
  if (p.what != "starts" && p.what != "sweep") {
    r.toml().fail(r.toml().at(*h.get("what")) + "[partial] what = \"" + p.what +
                  "\": expected \"starts\" or \"sweep\"");
  }
  try {
    p.shard = parse_shard(r.text(h, "shard", "[partial]"));
  } catch (const std::invalid_argument& e) {
    r.toml().fail(r.toml().at(*h.get("shard")) + "[partial] " + e.what());
  }
  p.units = static_cast<std::size_t>(r.integer(h, "units", "[partial]"));
  p.fingerprint = r.text(h, "fingerprint", "[partial]");

  const toml::table& c = r.table(root, "context", "");
  TuneResult& t = p.result;
  t.task = r.text(c, "task", "[context]");
  t.algorithm = r.text(c, "algorithm", "[context]");
  t.objective = parse_objective(r.text(c, "objective", "[context]"));
  t.seeds = static_cast<int>(r.integer(c, "seeds", "[context]"));
  t.robust = r.text(c, "robust", "[context]");
  for (const toml::node& n : r.array(c, "variant_names", "[context]")) {
    t.variant_names.push_back(r.toml().text(n, "[context] variant_names"));
  }
  for (const toml::node& n : r.array(c, "variant_about", "[context]")) {
    t.variant_about.push_back(r.toml().text(n, "[context] variant_about"));
  }
  t.starts_total = static_cast<int>(r.integer(c, "starts", "[context]"));
  t.evaluations = static_cast<long>(r.integer(c, "evaluations", "[context]"));
  t.wall_s = r.real(c, "wall_s", "[context]");
  t.units = p.units;
  t.shard = p.shard;
  t.evaluated = p.what == "sweep";
  p.problem.preload_mn = r.real(c, "preload_mn", "[context]");
  p.problem.reference_mn = r.real(c, "reference_mn", "[context]");
  p.problem.control.frequency_hz = r.real(c, "frequency_hz", "[context]");
  const std::string form = r.text(c, "pid_form", "[context]");
  p.problem.control.pid_form =
      form == "published" ? controller::PidForm::kPublished : controller::PidForm::kRateIndependent;
  t.best.gains = r.fields(r.table(c, "gains", "[context]"), gains_fields(), "[context.gains]");

  if (p.what == "starts")
    t.published = read_evaluation(r, r.table(root, "published", ""), "[published]");
  const toml::node* units = root.get("unit");
  if (units && !units->as_array()) r.toml().fail(r.toml().at(*units) + "unit: expected [[unit]]");
  if (units) {
    for (const toml::node& n : *units->as_array()) {
      const toml::table& u = r.toml().table(n, "[[unit]]");
      const std::size_t index = static_cast<std::size_t>(r.integer(u, "index", "[[unit]]"));
      const std::string w = "[[unit]] " + std::to_string(index);
      if (index >= p.units || !p.shard.owns(index)) {
        r.toml().fail(r.toml().at(u.source()) + w + ": not a unit of shard " + p.shard.text() +
                      " of " + std::to_string(p.units));
      }
      if (p.what == "starts") {
        StartResult s;
        s.index = static_cast<int>(index);
        s.evaluations = static_cast<long>(r.integer(u, "evaluations", w));
        s.start = r.fields(r.table(u, "start", w), gains_fields(), w + ".start");
        s.best = read_evaluation(r, r.table(u, "best", w), w + ".best");
        t.starts.push_back(std::move(s));
      } else {
        SweepUnit s;
        s.index = index;
        s.variant = static_cast<std::size_t>(r.integer(u, "variant", w));
        s.cell = static_cast<std::size_t>(r.integer(u, "cell", w));
        s.gains = read_unit_evaluation(r, r.table(u, "gains", w), w + ".gains");
        s.published = read_unit_evaluation(r, r.table(u, "published", w), w + ".published");
        t.sweep.push_back(std::move(s));
      }
    }
  }
  return p;
}

}  // namespace

Shard parse_shard(const std::string& spec) {
  const std::size_t slash = spec.find('/');
  Shard s;
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < spec.size();
  if (ok) {
    try {
      std::size_t a = 0, b = 0;
      s.k = std::stoi(spec.substr(0, slash), &a);
      s.n = std::stoi(spec.substr(slash + 1), &b);
      ok = a == slash && b == spec.size() - slash - 1;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok || s.n < 1 || s.n > 100000 || s.k < 1 || s.k > s.n) {
    throw std::invalid_argument("--shard " + spec +
                                ": expected K/N with 1 ≤ K ≤ N ≤ 100000 (this process runs "
                                "share K of N), e.g. 2/8");
  }
  return s;
}

std::size_t sweep_units(const TuneOptions& options) {
  return std::max<std::size_t>(1, options.variants.size()) * task_cells(options.task).size();
}

TuneResult evaluate_sweep(const ForceStepProblem& problem, const ForcePidGains& gains,
                          const TuneOptions& options) {
  problem.validate();
  options.validate();
  gains.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<PlantVariant> nominal{{"nominal", "", problem.rig}};
  const std::vector<PlantVariant>& variants = options.variants.empty() ? nominal : options.variants;
  const std::vector<TuneTask> cells = task_cells(options.task);
  const std::size_t nc = cells.size(), units = variants.size() * nc;
  if (static_cast<std::size_t>(options.shard.n) > units) {
    throw std::invalid_argument("--shard " + options.shard.text() + ": the evaluation has only " +
                                std::to_string(units) + " independent units (" +
                                std::to_string(variants.size()) + " variants × " +
                                std::to_string(nc) + " cells)");
  }
  std::vector<std::size_t> owned;
  for (std::size_t u = 0; u < units; ++u) {
    if (options.shard.owns(u)) owned.push_back(u);
  }
  const int n = options.seeds;
  const int jobs = static_cast<int>(owned.size()) * 2 * n;
  const ForcePidGains published;
  std::vector<RunOutcome> out(static_cast<std::size_t>(jobs));
  run_jobs(jobs, options.threads, [&](int j) {
    const std::size_t u = owned[static_cast<std::size_t>(j / (2 * n))];
    const bool mine = (j / n) % 2 == 0;
    out[static_cast<std::size_t>(j)] =
        evaluate_run(problem, variants[u / nc].rig, cells[u % nc], mine ? gains : published,
                     options, static_cast<std::uint64_t>(j % n) + 1);
  });

  TuneResult r;
  r.evaluated = true;
  r.best.gains = gains;
  r.published.gains = published;
  r.algorithm = "evaluation";
  r.objective = options.objective;
  r.seeds = n;
  r.task = options.task.label();
  r.units = units;
  r.shard = options.shard;
  if (!options.variants.empty()) {
    r.robust = options.robust.text();
    for (const PlantVariant& v : options.variants) {
      r.variant_names.push_back(v.name);
      r.variant_about.push_back(v.about);
    }
  }
  for (std::size_t i = 0; i < owned.size(); ++i) {
    SweepUnit s;
    s.index = owned[i];
    s.variant = owned[i] / nc;
    s.cell = owned[i] % nc;
    for (int which = 0; which < 2; ++which) {
      UnitEvaluation& e = which == 0 ? s.gains : s.published;
      for (int k = 0; k < n; ++k) {
        const RunOutcome& o =
            out[(i * 2 + static_cast<std::size_t>(which)) * static_cast<std::size_t>(n) +
                static_cast<std::size_t>(k)];
        e.cost += o.cost / n;
        e.tripped = e.tripped || o.tripped;
        e.unstable_runs += o.tripped ? 1 : 0;
        add_weighted(e.step, o.step, 1.0 / n);
        if (!o.task.runs.empty()) {
          if (k == 0) {
            e.run.label = o.task.runs[0].label;
            e.run.reference_mn = o.task.runs[0].reference_mn;
            e.run.pattern_s = o.task.runs[0].pattern_s;
          }
          add_weighted(e.run, o.task.runs[0], 1.0 / n);
        }
      }
    }
    r.sweep.push_back(std::move(s));
  }
  if (options.shard.whole()) combine_sweep(r);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string partial_result_text(const TuneResult& r, const ForceStepProblem& p,
                                const std::string& fingerprint, const std::string& command) {
  const bool sweep = r.evaluated;
  toml::table root;
  root.insert(
      "partial",
      toml::table{{"format", kFormat},
                  {"what", sweep ? "sweep" : "starts"},
                  {"shard", r.shard.text()},
                  {"units", static_cast<std::int64_t>(
                                sweep ? r.units : static_cast<std::size_t>(r.starts_total))},
                  {"fingerprint", fingerprint}});
  toml::array names, about;
  for (const std::string& s : r.variant_names) names.push_back(s);
  for (const std::string& s : r.variant_about) about.push_back(s);
  toml::table c{
      {"task", r.task},
      {"algorithm", r.algorithm},
      {"objective", objective_name(r.objective)},
      {"seeds", r.seeds},
      {"robust", r.robust},
      {"starts", r.starts_total},
      {"evaluations", static_cast<std::int64_t>(r.evaluations)},
      {"wall_s", r.wall_s},
      {"preload_mn", p.preload_mn},
      {"reference_mn", p.reference_mn},
      {"frequency_hz", p.control.frequency_hz},
      {"pid_form",
       p.control.pid_form == controller::PidForm::kPublished ? "published" : "rate-independent"}};
  c.insert("variant_names", std::move(names));
  c.insert("variant_about", std::move(about));
  c.insert("gains", write_fields(r.best.gains, gains_fields()));
  root.insert("context", std::move(c));
  if (!sweep) root.insert("published", evaluation_table(r.published));
  toml::array units;
  if (sweep) {
    for (const SweepUnit& u : r.sweep) {
      units.push_back(toml::table{{"index", static_cast<std::int64_t>(u.index)},
                                  {"variant", static_cast<std::int64_t>(u.variant)},
                                  {"cell", static_cast<std::int64_t>(u.cell)},
                                  {"gains", unit_evaluation_table(u.gains)},
                                  {"published", unit_evaluation_table(u.published)}});
    }
  } else {
    for (const StartResult& s : r.starts) {
      units.push_back(toml::table{{"index", s.index},
                                  {"evaluations", static_cast<std::int64_t>(s.evaluations)},
                                  {"start", write_fields(s.start, gains_fields())},
                                  {"best", evaluation_table(s.best)}});
    }
  }
  root.insert("unit", std::move(units));
  std::ostringstream text;
  text << "# Partial result of `ipamacs tune`, shard " << r.shard.text()
       << " (docs/protocols.md#shards):\n# " << command
       << "\n# Combine every shard's file with `ipamacs tune --merge FILES... --out gains.toml`.\n"
       << root << "\n";
  return text.str();
}

MergedResult merge_partial_texts(const std::vector<std::string>& texts,
                                 const std::vector<std::string>& sources) {
  if (texts.empty()) throw std::invalid_argument("tune --merge: no partial result files");
  std::vector<Partial> parts;
  for (std::size_t i = 0; i < texts.size(); ++i)
    parts.push_back(read_partial(texts[i], sources[i]));
  const Partial& first = parts.front();
  std::map<int, const Partial*> by_k;
  for (const Partial& p : parts) {
    const auto differ = [&](const char* what, const std::string& a, const std::string& b) {
      if (a == b) return;
      throw std::runtime_error(p.source + ": a shard of another sweep than " + first.source + " (" +
                               what + " " + b + " vs " + a +
                               "); the shards of one sweep are the same command with another "
                               "--shard K/N");
    };
    differ("kind", first.what, p.what);
    differ("shards", std::to_string(first.shard.n), std::to_string(p.shard.n));
    differ("units", std::to_string(first.units), std::to_string(p.units));
    differ("options", first.fingerprint, p.fingerprint);
    const auto [it, fresh] = by_k.emplace(p.shard.k, &p);
    if (!fresh) {
      throw std::runtime_error(p.source + ": shard " + p.shard.text() + " given twice (also " +
                               it->second->source + ")");
    }
  }
  std::string missing;
  for (int k = 1; k <= first.shard.n; ++k) {
    if (!by_k.count(k)) {
      missing +=
          (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(first.shard.n);
    }
  }
  if (!missing.empty()) {
    throw std::runtime_error("tune --merge: shard" +
                             std::string(missing.find(',') == std::string::npos ? " " : "s ") +
                             missing + " missing (" + std::to_string(parts.size()) + " of " +
                             std::to_string(first.shard.n) + " files given)");
  }

  MergedResult m;
  m.problem = first.problem;
  m.fingerprint = first.fingerprint;
  TuneResult& r = m.result;
  r = first.result;
  r.shard = Shard{};
  r.starts.clear();
  r.sweep.clear();
  r.evaluations = 0;
  r.wall_s = 0.0;
  for (const Partial& p : parts) {
    r.evaluations += p.result.evaluations;
    r.wall_s += p.result.wall_s;
    r.starts.insert(r.starts.end(), p.result.starts.begin(), p.result.starts.end());
    r.sweep.insert(r.sweep.end(), p.result.sweep.begin(), p.result.sweep.end());
    if (first.what == "starts" && p.result.published.cost != first.result.published.cost) {
      throw std::runtime_error(p.source + ": the published gains cost " +
                               core::format("%.17g", p.result.published.cost) + " there and " +
                               core::format("%.17g", first.result.published.cost) + " in " +
                               first.source + ": the shards ran different problems");
    }
  }
  std::sort(r.starts.begin(), r.starts.end(),
            [](const StartResult& a, const StartResult& b) { return a.index < b.index; });
  std::sort(r.sweep.begin(), r.sweep.end(),
            [](const SweepUnit& a, const SweepUnit& b) { return a.index < b.index; });
  const std::size_t have = first.what == "starts" ? r.starts.size() : r.sweep.size();
  if (have != first.units) {
    throw std::runtime_error("tune --merge: the shards hold " + std::to_string(have) + " of " +
                             std::to_string(first.units) + " units (a shard file was cut short?)");
  }
  if (first.what == "starts") {
    // The lowest cost, the lower start on a tie: what one process finds.
    const StartResult* best = &r.starts.front();
    for (const StartResult& s : r.starts) {
      if (s.best.cost < best->best.cost) best = &s;
    }
    r.best = best->best;
  } else {
    combine_sweep(r);
  }
  return m;
}

MergedResult merge_partial_results(const std::vector<std::string>& paths) {
  std::vector<std::string> texts;
  for (const std::string& p : paths) {
    texts.push_back(core::read_input_file(p, {std::uint64_t{1} << 26, "partial result file"}));
  }
  return merge_partial_texts(texts, paths);
}

}  // namespace ipamacs::tuning
