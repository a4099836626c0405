#include "identification/rig_fit.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iterator>
#include <limits>
#include <map>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "controller/pattern_file.h"
#include "core/data_dir.h"
#include "core/input_file.h"
#include "core/number_format.h"
#include "core/r_squared.h"
#include "hw/sim/sim_rig.h"
#include "identification/log_table.h"
#include "identification/rig_overlay.h"
#include "model/rig_toml.h"

namespace ipamacs::identification {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kChannels = 5;            // X, Y, Z position, lateral, normal force
constexpr double kMissingSigma = 10.0;  // a row the model did not reach counts as 10 σ
constexpr std::uint64_t kSeedOffset = 1000;
constexpr double kJacobianStep = 0.02;  // of the unit interval
constexpr double kAtBound = 0.01;       // of the unit interval
constexpr double kMaxCorrelation = 0.95;
constexpr double kMinR2 = 0.9;

double channel(const RigRun& r, int c, std::size_t n) {
  return c < 3 ? r.position_mm[c][n] : r.force_mn[c - 3][n];
}
double channel(const controller::LogRow& row, int c) {
  return c < 3 ? row.position_mm[c] : row.force_mn[c - 3];
}

// The mean of replicate runs' rows, positions and forces (times, flags and volts: the first's),
// over the rows they all reached (a replicate that stopped early ends the mean there).
template <typename It>
std::vector<controller::LogRow> mean_rows(It first, It last) {
  std::vector<controller::LogRow> rows = *first;
  std::size_t common = rows.size(), k = 1;
  for (It it = std::next(first); it != last; ++it, ++k) {
    const std::vector<controller::LogRow>& other = *it;
    common = std::min(common, other.size());
    for (std::size_t n = 0; n < common; ++n) {
      for (int c = 0; c < 3; ++c) rows[n].position_mm[c] += other[n].position_mm[c];
      for (int c = 0; c < 2; ++c) rows[n].force_mn[c] += other[n].force_mn[c];
    }
  }
  rows.resize(common);
  if (k == 1) return rows;
  const double inv = 1.0 / static_cast<double>(k);
  for (controller::LogRow& row : rows) {
    for (double& x : row.position_mm) x *= inv;
    for (double& f : row.force_mn) f *= inv;
  }
  return rows;
}

// σ of white noise on a smooth signal: the MAD of its fourth differences, /√70.
double noise_sigma(const std::vector<double>& y) {
  if (y.size() < 5) return 0.0;
  std::vector<double> d;
  d.reserve(y.size() - 4);
  for (std::size_t n = 2; n + 2 < y.size(); ++n) {
    d.push_back(std::fabs(y[n - 2] - 4 * y[n - 1] + 6 * y[n] - 4 * y[n + 1] + y[n + 2]));
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return 1.4826 * d[d.size() / 2] / std::sqrt(70.0);
}

// "OPTION KEY: 's' is not a number" unless s is a finite number, whole.
double parse_number(const std::string& s, const std::string& what) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size() || !std::isfinite(v)) {
    throw std::invalid_argument(what + ": '" + s + "' is not a number");
  }
  return v;
}

using model::split_rig_key;
// Sets `key` (dotted) in `root` to v, creating the tables on the way.
void set_value(toml::table& root, const std::string& key, double v) {
  try {
    model::set_rig_number(root, key, v);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--free ") + e.what());
  }
}

const char* kind_text(model::RigKeyInfo::Kind k) {
  switch (k) {
    case model::RigKeyInfo::Kind::kNumber:
      return "a number";
    case model::RigKeyInfo::Kind::kWhole:
      return "a whole number";
    case model::RigKeyInfo::Kind::kInteger:
      return "an integer";
    case model::RigKeyInfo::Kind::kBoolean:
      return "true or false";
    case model::RigKeyInfo::Kind::kText:
      return "a string";
  }
  return "";
}

// One free key, resolved against the START rig.
// Keys whose effect on the runs is not smooth: a latency acts at servo-cycle (or DAQ-sample)
// granularity, friction switches between sticking and sliding, a dead zone and a backlash
// switch on the sign of their input. The cost steps or kinks in them, so derivatives are not
// defined; any other numeric key (a stiffness, a damping, a cutoff, a mass) is smooth.
bool smooth_key(const std::string& key) {
  for (const char* rough : {"latency_s", "jitter_s", "friction", "dead_zone", "backlash"}) {
    if (key.find(rough) != std::string::npos) return false;
  }
  return true;
}

using Dimension = FreeKeyInterval;

FreeKeyInterval resolve_key(const FreeRigKey& f, const std::string& key, const toml::table& table,
                            const std::string& rig_file,
                            const std::vector<model::RigKeyInfo>& catalogue, bool start_inside) {
  const model::RigKeyInfo* info = nullptr;
  for (const model::RigKeyInfo& k : catalogue) {
    if (k.key == key) info = &k;
  }
  if (!info) {
    const std::size_t dot = key.rfind('.');
    const std::string table = dot == std::string::npos ? "" : key.substr(0, dot);
    std::string near;
    for (const model::RigKeyInfo& k : catalogue) {
      const bool numeric = k.kind == model::RigKeyInfo::Kind::kNumber;
      if (numeric && !table.empty() && k.key.rfind(table + ".", 0) == 0 &&
          k.key.find('.', table.size() + 1) == std::string::npos) {
        near += (near.empty() ? "" : ", ") + k.key;
      }
    }
    if (near.empty()) {
      for (const model::RigKeyInfo& k : catalogue) {
        if (k.kind == model::RigKeyInfo::Kind::kNumber && k.key.find('.') == k.key.rfind('.')) {
          near += (near.empty() ? "" : ", ") + k.key;
        }
      }
    }
    throw std::invalid_argument("--free " + f.key + ": not a key of the rig file (numeric keys " +
                                (table.empty() ? "" : "of [" + table + "]") + ": " + near +
                                "; per-axis keys as axes.<x|y|z>.<table>.<key>)");
  }
  if (info->kind != model::RigKeyInfo::Kind::kNumber || !info->range) {
    throw std::invalid_argument("--free " + f.key + ": the rig file expects " +
                                kind_text(info->kind) +
                                " there; only real-valued keys can be fitted");
  }
  const model::RigRange& range = *info->range;
  FreeKeyInterval d;
  d.key = f.key;
  d.smooth = smooth_key(f.key);
  const toml::node* given = table.at_path(key).node();
  if (given) {
    d.start = given->value<double>().value_or(kNaN);
  } else {
    // Not in the file: the value the reader used (a per-axis key inherits the common
    // table's; else the default).
    d.start = info->value;
  }
  if (!std::isfinite(d.start)) {
    throw std::invalid_argument("--free " + f.key + ": no start value in " + rig_file +
                                " (write it there)");
  }
  // The open ends of the range, moved inside by a relative hair.
  const double eps = 1e-9;
  double lo = range.lo, hi = range.hi;
  if (range.lo_open) lo = lo == 0.0 ? std::numeric_limits<double>::min() : lo + eps * std::fabs(lo);
  if (range.hi_open) hi = hi - eps * std::fabs(hi);
  if (f.low) {
    d.low = *f.low;
    d.high = *f.high;
  } else {
    if (d.start == 0.0) {
      throw std::invalid_argument("--free " + f.key +
                                  ": the start value is 0, so there is no interval around it; "
                                  "give one as " +
                                  f.key + "=LOW:HIGH");
    }
    d.low = d.start > 0 ? d.start / 4 : 4 * d.start;
    d.high = d.start > 0 ? 4 * d.start : d.start / 4;
  }
  d.low = std::max(d.low, lo);
  d.high = std::min(d.high, hi);
  if (!(d.low < d.high)) {
    throw std::invalid_argument("--free " + f.key + ": the interval [" + core::format("%g", d.low) +
                                ", " + core::format("%g", d.high) +
                                "] is empty inside the key's range (" + range.text() + ")");
  }
  if (start_inside && !(d.start >= d.low && d.start <= d.high)) {
    throw std::invalid_argument("--free " + f.key + ": the start value " +
                                core::format("%g", d.start) + " is outside the interval [" +
                                core::format("%g", d.low) + ", " + core::format("%g", d.high) +
                                "]");
  }
  d.log_scale = d.low > 0 && d.high / d.low >= 10.0;
  return d;
}

// Every free key's table exists in the table the catalogue is read from, so the catalogue
// lists it (an empty table is what an absent one means to the reader); a table the reader
// does not know is the key's error.
std::vector<FreeKeyInterval> resolve_in(const toml::table& table, const std::string& rig_file,
                                        const std::vector<std::pair<FreeRigKey, std::string>>& keys,
                                        bool start_inside) {
  toml::table probe = table;
  for (const auto& [f, key] : keys) {
    const std::vector<std::string> parts = split_rig_key(key);
    toml::table* t = &probe;
    for (std::size_t i = 0; i + 1 < parts.size() && t; ++i) {
      toml::node* n = t->get(parts[i]);
      if (!n) n = &t->insert_or_assign(parts[i], toml::table{}).first->second;
      t = n->as_table();
    }
    try {
      model::rig_params_from_table(probe, rig_file);
    } catch (const model::RigFileError& e) {
      // The new table has no location: drop the reader's "file:line:column: ".
      std::string m = e.what();
      const std::string unlocated = rig_file + ":0:0: ";
      if (m.rfind(unlocated, 0) == 0) m = m.substr(unlocated.size());
      throw std::invalid_argument("--free " + f.key + ": " + m);
    }
  }
  std::vector<model::RigKeyInfo> catalogue;
  model::rig_params_from_table(probe, rig_file, &catalogue);
  std::vector<FreeKeyInterval> out;
  for (const auto& [f, key] : keys) {
    out.push_back(resolve_key(f, key, table, rig_file, catalogue, start_inside));
    out.back().key = f.key;
  }
  return out;
}

}  // namespace

std::vector<FreeKeyInterval> resolve_free_rig_keys(const std::string& rig_file,
                                                   const std::vector<FreeRigKey>& free,
                                                   bool start_inside) {
  // Plain keys against the rig as it is; "setups.<name>.<key>" against the rig as that
  // setup sees it (the setup need not exist yet: then the plain rig's value is the start).
  std::map<std::string, std::vector<std::pair<FreeRigKey, std::string>>> by_setup;
  for (const FreeRigKey& f : free) {
    std::string setup, key = f.key;
    if (f.key.rfind("setups.", 0) == 0) {
      const std::size_t dot = f.key.find('.', 7);
      if (dot == std::string::npos || dot == 7 || dot + 1 == f.key.size()) {
        throw std::invalid_argument("--free " + f.key + ": expected setups.<name>.<table>.<key>");
      }
      setup = f.key.substr(7, dot - 7);
      key = f.key.substr(dot + 1);
    }
    by_setup[setup].push_back({f, key});
  }
  std::map<std::string, FreeKeyInterval> resolved;
  const std::vector<std::string> known = model::rig_setup_names(rig_file);
  for (const auto& [setup, keys] : by_setup) {
    const std::string found = core::find_input(rig_file);
    toml::table root = model::parse_rig_toml(model::read_rig_text(found), found);
    if (!setup.empty() && std::find(known.begin(), known.end(), setup) != known.end()) {
      toml::node* rig = root.get("rig");
      if (!rig) rig = &root.insert_or_assign("rig", toml::table{}).first->second;
      if (toml::table* t = rig->as_table()) t->insert_or_assign("setup", setup);
    }
    const toml::table table = model::resolve_rig_base(std::move(root), found);
    for (FreeKeyInterval& d : resolve_in(table, rig_file, keys, start_inside)) {
      resolved[d.key] = d;
    }
  }
  std::vector<FreeKeyInterval> out;
  for (const FreeRigKey& f : free) out.push_back(resolved.at(f.key));
  return out;
}

namespace {

// The START rig and the runs, ready to evaluate candidates.
class Problem {
 public:
  Problem(const std::string& rig_file, const std::vector<RigRun>& runs, const RigFitOptions& o)
      : rig_file_(rig_file), runs_(runs), options_(o), table_(model::load_rig_toml(rig_file)) {
    start_ = model::rig_params_from_table(table_, rig_file);  // START's own errors, located
    for (const FreeRigKey& f : o.free) {
      if (f.key.rfind("setups.", 0) == 0) {
        throw std::invalid_argument("--free " + f.key +
                                    ": a setup's key is fitted to published results "
                                    "(--targets), not to logs; fit the rig the logs were made on");
      }
    }
    dims_ = resolve_free_rig_keys(rig_file, o.free);
    seed_ = o.seed ? *o.seed : start_.seed + kSeedOffset;
    for (const RigRun& r : runs_) {
      if (r.t_s.size() < 5) throw std::invalid_argument(r.name + ": fewer than 5 log rows");
      // Rows are matched by time: the log must have been made at this operation period.
      const double T = 1.0 / o.control.frequency_hz;
      const double step = (r.t_s.back() - r.t_s.front()) / static_cast<double>(r.t_s.size() - 1);
      if (std::fabs(step - T) > 1e-3 * T) {
        throw std::invalid_argument(r.name + ": its rows are " + core::format("%.6g", step) +
                                    " s apart, the operation period is " + core::format("%.6g", T) +
                                    " s: give the --freq the log was made with");
      }
      std::array<double, kChannels> s{};
      for (int c = 0; c < kChannels; ++c) {
        const std::vector<double>& y = c < 3 ? r.position_mm[c] : r.force_mn[c - 3];
        const double floor =
            c < 3
                ? 1.0 / start_.stages[c].counts_per_mm()
                : 0.1 * std::max((c == 3 ? start_.sensor.x : start_.sensor.z).noise.sigma_mn, 1e-3);
        s[c] = std::max(noise_sigma(y), floor);
      }
      sigma_.push_back(s);
      // Parsed once here for its errors; each evaluation parses its own (muparser objects
      // are not shared between threads).
      controller::parse_pattern_file(r.pattern_text, r.pattern_name);
    }
    threads_ = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  }

  const std::vector<Dimension>& dims() const { return dims_; }
  std::uint64_t seed() const { return seed_; }
  const std::array<double, kChannels>& sigma(std::size_t r) const { return sigma_[r]; }
  double period_s() const { return 1.0 / options_.control.frequency_hz; }

  model::RigParams params(const std::vector<double>& values) const {
    toml::table t = table_;
    for (std::size_t i = 0; i < dims_.size(); ++i) set_value(t, dims_[i].key, values[i]);
    return model::rig_params_from_table(t, rig_file_);
  }

  // The model's rows of every run, in parallel threads: the mean of the replicates' rows
  // (noise-free model: one realisation is all there is).
  std::vector<std::vector<controller::LogRow>> simulate(const std::vector<double>& values) const {
    const model::RigParams rig = params(values);
    const std::size_t k_rep =
        options_.model_noise ? static_cast<std::size_t>(options_.replicates) : 1;
    const std::size_t jobs = runs_.size() * k_rep;
    std::vector<std::vector<controller::LogRow>> all(jobs);
    std::vector<std::string> errors(jobs);
    std::atomic<std::size_t> next{0};
    auto work = [&]() {
      for (std::size_t j = next++; j < jobs; j = next++) {
        const std::size_t i = j / k_rep, rep = j % k_rep;
        try {
          all[j] = run_model(rig, runs_[i], options_, seed_ + i + kSeedOffset * rep);
        } catch (const std::exception& e) {
          errors[j] = e.what();
        }
      }
    };
    const std::size_t n = std::min<std::size_t>(threads_, jobs);
    std::vector<std::thread> pool;
    for (std::size_t k = 1; k < n; ++k) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (const std::string& e : errors) {
      if (!e.empty()) throw std::invalid_argument(e);
    }
    std::vector<std::vector<controller::LogRow>> rows(runs_.size());
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      rows[i] = mean_rows(std::make_move_iterator(all.begin() + i * k_rep),
                          std::make_move_iterator(all.begin() + (i + 1) * k_rep));
    }
    return rows;
  }

  static std::vector<controller::LogRow> run_model(model::RigParams rig, const RigRun& run,
                                                   const RigFitOptions& o, std::uint64_t seed) {
    rig.seed = seed;
    rig.sensor.noise_enabled = rig.sensor.noise_enabled && o.model_noise;
    controller::PatternFile patterns =
        controller::parse_pattern_file(run.pattern_text, run.pattern_name);
    const double total_s = patterns.duration_s();
    hw::SimRig sim(rig);
    controller::ControlProgram program(std::move(patterns), o.calibration, o.control,
                                       sim.handles());
    std::vector<controller::LogRow> rows;
    Sink sink(rows, static_cast<std::size_t>(total_s * o.control.frequency_hz) + 4);
    program.run(sink);
    return rows;
  }

  // Weighted residuals e (row-major: run, row, channel), rows the model did not reach at
  // kMissingSigma.
  std::vector<double> residuals(const std::vector<std::vector<controller::LogRow>>& model) const {
    std::vector<double> e;
    const double T = period_s();
    for (std::size_t r = 0; r < runs_.size(); ++r) {
      const RigRun& log = runs_[r];
      const std::vector<controller::LogRow>& m = model[r];
      for (std::size_t n = 0; n < log.t_s.size(); ++n) {
        const controller::LogRow* row = match(m, log.t_s[n], T);
        for (int c = 0; c < kChannels; ++c) {
          e.push_back(row ? (channel(*row, c) - channel(log, c, n)) / sigma_[r][c] : kMissingSigma);
        }
      }
    }
    return e;
  }

  std::size_t residual_count() const {
    std::size_t m = 0;
    for (const RigRun& r : runs_) m += r.t_s.size() * kChannels;
    return m;
  }

  double cost(const std::vector<double>& e) const {
    const double d = options_.loss_scale;
    double sum = 0.0;
    for (const double x : e) {
      const double a = std::fabs(x);
      sum += a <= d ? x * x : 2.0 * d * a - d * d;  // Huber ρ(e²)
    }
    return e.empty() ? 0.0 : sum / static_cast<double>(e.size());
  }

  // The cost of a run with no row: every residual at kMissingSigma.
  double refused_cost() const { return cost(std::vector<double>(1, kMissingSigma)); }

  // The model row at time t (rows are n·T from 0, so by index; checked by time).
  static const controller::LogRow* match(const std::vector<controller::LogRow>& m, double t,
                                         double T) {
    const long k = std::lround(t / T);
    if (k < 0 || k >= static_cast<long>(m.size())) return nullptr;
    const controller::LogRow& row = m[static_cast<std::size_t>(k)];
    return std::fabs(row.time_s - t) < 0.5 * T ? &row : nullptr;
  }

 private:
  class Sink final : public controller::LogSink {
   public:
    Sink(std::vector<controller::LogRow>& rows, std::size_t capacity) : rows_(rows) {
      rows_.reserve(capacity);
    }
    void write(const controller::LogRow& row) noexcept override {
      if (rows_.size() < rows_.capacity()) rows_.push_back(row);
    }

   private:
    std::vector<controller::LogRow>& rows_;
  };

  std::string rig_file_;
  const std::vector<RigRun>& runs_;
  const RigFitOptions& options_;
  toml::table table_;
  model::RigParams start_;
  std::vector<Dimension> dims_;
  std::vector<std::array<double, kChannels>> sigma_;
  std::uint64_t seed_ = 0;
  unsigned threads_ = 1;
};

// R² of the pooled channels [from, to) of one run.
// Channels whose standard deviation is below 3 σ of their noise (an axis that does not
// move, a force channel without contact) carry no signal to explain and are left out; NaN
// when none is left.
double pooled_r2(const RigRun& log, const std::vector<controller::LogRow>& m, double T, int from,
                 int to, const std::array<double, kChannels>& sigma) {
  std::vector<double> y, yh;
  for (int c = from; c < to; ++c) {
    const std::vector<double>& col = c < 3 ? log.position_mm[c] : log.force_mn[c - 3];
    // Pooled channels: each about its own mean, so one channel's offset is not variance.
    double mean = 0.0, var = 0.0;
    for (const double v : col) mean += v;
    mean /= static_cast<double>(col.size());
    for (const double v : col) var += (v - mean) * (v - mean);
    if (std::sqrt(var / static_cast<double>(col.size())) < 3.0 * sigma[c]) continue;
    for (std::size_t n = 0; n < log.t_s.size(); ++n) {
      const controller::LogRow* row = Problem::match(m, log.t_s[n], T);
      y.push_back(col[n] - mean);
      yh.push_back(row ? channel(*row, c) - mean : kNaN);
    }
  }
  return y.empty() ? kNaN : core::r_squared(y, yh);
}

}  // namespace

RigRun load_rig_run(const std::string& pattern_file, const std::string& log_file) {
  RigRun r;
  r.name = log_file;
  r.pattern_name = pattern_file;
  r.pattern_text = core::read_input_file(pattern_file, {16u << 20, "pattern"});
  const LogTable t = load_log_table(log_file);
  if (t.columns.size() < 7) {
    throw LogError(log_file +
                   ": expected the 9 columns of an `ipamacs run` log "
                   "(docs/file_formats.md#log), found " +
                   std::to_string(t.columns.size()));
  }
  t.require_increasing(0);
  if (t.rows() < 5) throw std::invalid_argument(log_file + ": fewer than 5 log rows");
  r.t_s = t.column(0);
  for (int a = 0; a < 3; ++a) r.position_mm[a] = t.column(2 + a);
  for (int c = 0; c < 2; ++c) r.force_mn[c] = t.column(5 + c);
  return r;
}

RigRun rig_run_from_rows(std::string name, std::string pattern_text,
                         const std::vector<controller::LogRow>& rows) {
  RigRun r;
  r.pattern_name = name + " (pattern)";
  r.name = std::move(name);
  r.pattern_text = std::move(pattern_text);
  for (const controller::LogRow& row : rows) {
    r.t_s.push_back(row.time_s);
    for (int a = 0; a < 3; ++a) r.position_mm[a].push_back(row.position_mm[a]);
    for (int c = 0; c < 2; ++c) r.force_mn[c].push_back(row.force_mn[c]);
  }
  return r;
}

namespace {

// The comma-separated items of an option's value, empty ones included ("a," → "a", "").
std::vector<std::string> comma_items(const std::string& spec) {
  std::vector<std::string> items;
  std::size_t from = 0;
  for (;;) {
    const std::size_t comma = spec.find(',', from);
    items.push_back(spec.substr(from, comma - from));
    if (comma == std::string::npos) return items;
    from = comma + 1;
  }
}

}  // namespace

std::vector<FreeRigKey> parse_free_rig_keys(const std::string& spec) {
  std::vector<FreeRigKey> keys;
  for (const std::string& item : comma_items(spec)) {
    FreeRigKey k;
    const std::size_t eq = item.find('=');
    k.key = item.substr(0, eq);
    if (k.key.empty()) throw std::invalid_argument("--free: an empty key in '" + spec + "'");
    if (eq != std::string::npos) {
      const std::string bounds = item.substr(eq + 1);
      const std::size_t colon = bounds.find(':');
      if (colon == std::string::npos) {
        throw std::invalid_argument("--free " + k.key + ": expected " + k.key +
                                    "=LOW:HIGH, found '" + item + "'");
      }
      k.low = parse_number(bounds.substr(0, colon), "--free " + k.key);
      k.high = parse_number(bounds.substr(colon + 1), "--free " + k.key);
      if (!(*k.low < *k.high)) {
        throw std::invalid_argument("--free " + k.key + ": LOW must be below HIGH in '" + item +
                                    "'");
      }
    }
    for (const FreeRigKey& other : keys) {
      if (other.key == k.key) throw std::invalid_argument("--free " + k.key + ": given twice");
    }
    keys.push_back(k);
  }
  return keys;
}

std::vector<std::pair<std::string, double>> parse_set_rig_keys(const std::string& spec) {
  std::vector<std::pair<std::string, double>> keys;
  for (const std::string& item : comma_items(spec)) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw std::invalid_argument("--set: expected KEY=VALUE, found '" + item + "'");
    }
    const std::string key = item.substr(0, eq);
    if (key.empty()) throw std::invalid_argument("--set: an empty key in '" + spec + "'");
    for (const auto& other : keys) {
      if (other.first == key) throw std::invalid_argument("--set " + key + ": given twice");
    }
    keys.emplace_back(key, parse_number(item.substr(eq + 1), "--set " + key));
  }
  return keys;
}

void RigFitOptions::validate() const {
  if (free.empty()) throw std::invalid_argument("fit rig: no free key (--free)");
  if (global_evaluations < 1) throw std::invalid_argument("fit rig: global evaluations < 1");
  if (local_evaluations < 0) throw std::invalid_argument("fit rig: local evaluations < 0");
  if (!(loss_scale > 0.0)) throw std::invalid_argument("fit rig: loss scale must be > 0");
  if (!(xtol_rel > 0.0)) throw std::invalid_argument("fit rig: xtol must be > 0");
  if (threads < 0) throw std::invalid_argument("fit rig: threads must be >= 0");
  if (replicates < 1 || replicates > 64) {
    throw std::invalid_argument("fit rig: replicates must be in [1, 64]");
  }
  control.validate();
}

RigFitResult fit_rig(const std::string& start_rig_file, const std::vector<RigRun>& runs,
                     const RigFitOptions& o) {
  o.validate();
  if (runs.empty()) throw std::invalid_argument("fit rig: no run (--run PATTERN=LOG)");
  const auto t0 = std::chrono::steady_clock::now();
  const Problem problem(start_rig_file, runs, o);
  const std::vector<Dimension>& dims = problem.dims();
  const std::size_t p = dims.size();
  RigFitResult result;
  result.seed = problem.seed();

  RigFitProgress progress;
  auto values_of = [&](const std::vector<double>& u) {
    std::vector<double> v(p);
    for (std::size_t i = 0; i < p; ++i) v[i] = dims[i].value(u[i]);
    return v;
  };
  std::vector<double> best_u(p);
  double best = HUGE_VAL;
  // One candidate: its weighted residuals into *e (if given) and its cost.
  auto evaluate_into = [&](const std::vector<double>& u, const char* stage,
                           std::vector<double>* e) {
    double c = 0.0;
    try {
      std::vector<double> r = problem.residuals(problem.simulate(values_of(u)));
      c = problem.cost(r);
      if (e) *e = std::move(r);
    } catch (const model::RigFileError&) {
      // A candidate the rig reader refuses (a check across keys, e.g. static below Coulomb
      // friction): as if the model had logged nothing.
      c = problem.refused_cost();
      if (e) e->assign(problem.residual_count(), kMissingSigma);
      ++result.refused;
    }
    ++progress.evaluations;
    if (c < best) {
      best = c;
      best_u = u;
    }
    progress.stage = stage;
    progress.cost = c;
    progress.best_cost = best;
    progress.best = values_of(best_u);
    if (o.progress) o.progress(progress);
    return c;
  };
  auto evaluate = [&](const std::vector<double>& u, const char* stage) {
    return evaluate_into(u, stage, nullptr);
  };

  std::vector<double> u(p);
  for (std::size_t i = 0; i < p; ++i) u[i] = dims[i].unit(dims[i].start);
  result.start_cost = evaluate(u, "start");
  const std::vector<double> lb(p, 0.0), ub(p, 1.0);
  struct Data {
    std::function<double(const std::vector<double>&)> f;
    std::exception_ptr error;  // an evaluation's, kept: NLopt would replace its message
  };
  auto run_stage = [&](nlopt::algorithm algorithm, int budget, const char* stage,
                       std::vector<double>& x) {
    if (budget <= 0) return;
    nlopt::opt opt(algorithm, static_cast<unsigned>(p));
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_maxeval(budget);
    opt.set_xtol_rel(o.xtol_rel);
    Data data{[&](const std::vector<double>& x) { return evaluate(x, stage); }, nullptr};
    opt.set_min_objective(
        [](const std::vector<double>& x, std::vector<double>&, void* d) {
          Data& data = *static_cast<Data*>(d);
          try {
            return data.f(x);
          } catch (...) {
            data.error = std::current_exception();
            throw nlopt::forced_stop();
          }
        },
        &data);
    if (algorithm == nlopt::LN_BOBYQA) opt.set_initial_step(std::vector<double>(p, 0.05));
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
    } catch (const nlopt::forced_stop&) {
    }
    if (data.error) std::rethrow_exception(data.error);
    x = best_u;
  };
  std::vector<double> x = u;
  run_stage(nlopt::GN_DIRECT_L, o.global_evaluations, "global", x);
  bool all_smooth = true;
  for (const Dimension& d : dims) all_smooth = all_smooth && d.smooth;
  if (all_smooth && o.local_evaluations > 0) {
    // Smooth keys: Ceres' Levenberg–Marquardt from the global stage's best point, on the
    // transformed residuals sign(e)·√ρ(e) (Σ of their squares is the Huber cost), with
    // central differences of ±2 % of each interval (the same step as the Jacobian below),
    // inside the unit box. Each residual evaluation is one candidate.
    x = best_u;
    struct Residuals {
      std::function<double(const std::vector<double>&, std::vector<double>*)> f;
      std::size_t p;
      double delta;
      bool operator()(double const* const* params, double* out) const {
        std::vector<double> e;
        f(std::vector<double>(params[0], params[0] + p), &e);
        for (std::size_t k = 0; k < e.size(); ++k) {
          const double a = std::fabs(e[k]);
          const double rho = a <= delta ? e[k] * e[k] : 2.0 * delta * a - delta * delta;
          out[k] = std::copysign(std::sqrt(rho), e[k]);
        }
        return true;
      }
    };
    const std::size_t m = problem.residual_count();
    ceres::NumericDiffOptions diff;
    diff.relative_step_size = kJacobianStep;  // of |u| (u in [0, 1]; at u = 0 the step itself)
    auto* cost = new ceres::DynamicNumericDiffCostFunction<Residuals, ceres::CENTRAL>(
        new Residuals{[&](const std::vector<double>& uu, std::vector<double>* e) {
                        return evaluate_into(uu, "local", e);
                      },
                      p, o.loss_scale},
        ceres::TAKE_OWNERSHIP, diff);
    cost->AddParameterBlock(static_cast<int>(p));
    cost->SetNumResiduals(static_cast<int>(m));
    ceres::Problem lm;
    std::vector<double> xc = x;
    lm.AddResidualBlock(cost, nullptr, xc.data());
    for (std::size_t i = 0; i < p; ++i) {
      lm.SetParameterLowerBound(xc.data(), static_cast<int>(i), 0.0);
      lm.SetParameterUpperBound(xc.data(), static_cast<int>(i), 1.0);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    // One iteration costs 2p + 1 candidates (central differences and the step).
    so.max_num_iterations = std::max(1, o.local_evaluations / static_cast<int>(2 * p + 1));
    so.function_tolerance = 1e-6;
    so.parameter_tolerance = o.xtol_rel;
    so.num_threads = 1;  // the candidates' runs are parallel already
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &lm, &summary);
    result.local_method = "Ceres Levenberg–Marquardt (" +
                          std::to_string(summary.iterations.size()) +
                          " iterations: " + summary.message + ")";
  } else {
    run_stage(nlopt::LN_BOBYQA, o.local_evaluations, "local", x);
  }
  x = best_u;
  result.cost = best;

  // The Jacobian of the weighted residuals at the optimum, central differences on the unit
  // interval (one-sided at a bound), scaled to each key's units.
  const std::vector<double> v_best = values_of(x);
  const std::vector<std::vector<controller::LogRow>> fitted_rows = problem.simulate(v_best);
  const std::vector<double> e0 = problem.residuals(fitted_rows);
  const std::size_t m = e0.size();
  Eigen::MatrixXd J(m, p);
  for (std::size_t i = 0; i < p; ++i) {
    std::vector<double> up = x, down = x;
    up[i] = std::min(1.0, x[i] + kJacobianStep);
    down[i] = std::max(0.0, x[i] - kJacobianStep);
    const double h = dims[i].value(up[i]) - dims[i].value(down[i]);
    const std::vector<double> eu = problem.residuals(problem.simulate(values_of(up)));
    const std::vector<double> ed = problem.residuals(problem.simulate(values_of(down)));
    progress.evaluations += 2;
    progress.stage = "jacobian";
    if (o.progress) o.progress(progress);
    for (std::size_t k = 0; k < m; ++k) J(k, i) = (eu[k] - ed[k]) / h;
  }
  double ss = 0.0;
  for (const double e : e0) ss += e * e;
  // Residuals of one channel are correlated from row to row (coloured noise, the closed
  // loop): with their pooled lag-1 autocorrelation ρ the variance of a mean grows by
  // (1 + ρ)/(1 − ρ) (AR(1) effective sample size), and so does the covariance.
  double lag = 0.0;
  for (std::size_t k = kChannels; k < m; ++k) lag += e0[k] * e0[k - kChannels];
  const double rho = ss > 0.0 ? std::clamp(lag / ss, 0.0, 0.99) : 0.0;
  result.residual_correlation = rho;
  const double s2 = m > p ? ss / static_cast<double>(m - p) * (1.0 + rho) / (1.0 - rho) : kNaN;
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(JtJ);
  const Eigen::VectorXd& sv = svd.singularValues();
  const bool singular = p > 0 && (!(sv(p - 1) > 0.0) || sv(0) / sv(p - 1) > 1e12);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Constant(p, p, kNaN);
  if (!singular) cov = s2 * JtJ.inverse();
  result.correlation.assign(p * p, kNaN);
  for (std::size_t i = 0; i < p; ++i) {
    FittedRigKey k;
    k.key = dims[i].key;
    k.start = dims[i].start;
    k.value = v_best[i];
    k.low = dims[i].low;
    k.high = dims[i].high;
    k.std_error = singular ? kNaN : std::sqrt(cov(i, i));
    k.at_bound = x[i] < kAtBound || x[i] > 1.0 - kAtBound;
    result.keys.push_back(k);
    for (std::size_t j = 0; j < p; ++j) {
      if (!singular) {
        result.correlation[i * p + j] = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
      }
    }
  }
  for (std::size_t r = 0; r < runs.size(); ++r) {
    RigRunFit f;
    f.name = runs[r].name;
    f.r2_position = pooled_r2(runs[r], fitted_rows[r], problem.period_s(), 0, 3, problem.sigma(r));
    f.r2_force = pooled_r2(runs[r], fitted_rows[r], problem.period_s(), 3, 5, problem.sigma(r));
    f.sigma = problem.sigma(r);
    f.completed = Problem::match(fitted_rows[r], runs[r].t_s.back(), problem.period_s());
    result.runs.push_back(f);
  }
  result.evaluations = progress.evaluations;

  // Why the result is poor.
  for (const FittedRigKey& k : result.keys) {
    if (k.at_bound) {
      result.warnings.push_back(k.key + " = " + core::format("%.6g", k.value) +
                                " sits at the bound of its interval [" +
                                core::format("%.6g", k.low) + ", " + core::format("%.6g", k.high) +
                                "]: widen it (" + k.key + "=LOW:HIGH) or check the start rig");
    }
  }
  if (singular) {
    result.warnings.push_back(
        "the Jacobian is singular: some free key does not change what the runs log (or two "
        "act alike); free fewer keys or add a run that excites them");
  }
  for (std::size_t i = 0; i < p; ++i) {
    for (std::size_t j = i + 1; j < p; ++j) {
      const double c = result.correlation[i * p + j];
      if (std::fabs(c) > kMaxCorrelation) {
        result.warnings.push_back(dims[i].key + " and " + dims[j].key +
                                  " cannot be told apart by these runs (correlation " +
                                  core::format("%+.3f", c) + ")");
      }
    }
  }
  for (const RigRunFit& f : result.runs) {
    if (!f.completed) result.warnings.push_back(f.name + ": the fitted rig's run stopped early");
    if (!(f.r2_position >= kMinR2) && !std::isnan(f.r2_position)) {
      result.warnings.push_back(f.name + ": R² of the positions " +
                                core::format("%.4f", f.r2_position) + " < 0.9");
    }
    if (!(f.r2_force >= kMinR2) && !std::isnan(f.r2_force)) {
      result.warnings.push_back(f.name + ": R² of the forces " + core::format("%.4f", f.r2_force) +
                                " < 0.9");
    }
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::string RigFitResult::report() const {
  std::ostringstream o;
  const std::size_t p = keys.size();
  o << core::format("rig fit: %zu key%s, %zu run%s, %ld evaluations, %.1f s, noise seed %llu\n", p,
                    p == 1 ? "" : "s", runs.size(), runs.size() == 1 ? "" : "s", evaluations,
                    wall_s, static_cast<unsigned long long>(seed));
  o << core::format(
      "  cost (mean Huber loss of the weighted residuals): start %.4g, fitted %.4g; residual "
      "lag-1 correlation %.2f\n",
      start_cost, cost, residual_correlation);
  o << "  search: NLopt DIRECT-L, then " << local_method << "\n";
  if (refused > 0) {
    o << core::format("  %ld candidate%s refused by the rig reader (cross-key checks)\n", refused,
                      refused == 1 ? "" : "s");
  }
  for (const FittedRigKey& k : keys) {
    o << core::format("  %-40s %.6g ± %.2g  (start %.6g, interval [%.6g, %.6g])%s\n", k.key.c_str(),
                      k.value, k.std_error, k.start, k.low, k.high, k.at_bound ? "  AT BOUND" : "");
  }
  for (std::size_t i = 0; i < p; ++i) {
    for (std::size_t j = i + 1; j < p; ++j) {
      o << core::format("  correlation %s ~ %s: %+.3f\n", keys[i].key.c_str(), keys[j].key.c_str(),
                        correlation[i * p + j]);
    }
  }
  for (const RigRunFit& r : runs) {
    o << core::format(
        "  %s: R² positions %.5f, forces %.5f (σ: X %.2g, Y %.2g, Z %.2g mm; Fx %.2g, Fz %.2g "
        "mN)\n",
        r.name.c_str(), r.r2_position, r.r2_force, r.sigma[0], r.sigma[1], r.sigma[2], r.sigma[3],
        r.sigma[4]);
  }
  for (const std::string& w : warnings) o << "  WARNING: " << w << "\n";
  return o.str();
}

std::string RigFitResult::rig_file(const std::string& base_rig,
                                   const std::vector<std::string>& sources) const {
  std::vector<std::string> comment{"Written by `ipamacs fit rig`: rig keys fitted from"};
  for (const std::string& s : sources) comment.push_back("  " + s);
  comment.push_back("on top of the base rig below. Use it wherever --rig is accepted.");
  std::vector<std::pair<std::string, double>> values;
  for (const FittedRigKey& k : keys) values.emplace_back(k.key, k.value);
  // The uncertainty, where the fit has one for every key (a singular Jacobian has none).
  model::RigFitUncertainty u;
  bool defined = correlation.size() == keys.size() * keys.size();
  for (const FittedRigKey& k : keys) {
    u.keys.push_back(k.key);
    u.values.push_back(k.value);
    u.std_errors.push_back(k.std_error);
    defined = defined && std::isfinite(k.std_error);
  }
  for (const double r : correlation) defined = defined && std::isfinite(r);
  u.correlation = correlation;
  return rig_overlay_text(comment, base_rig, group_rig_values(values), defined ? &u : nullptr);
}

std::vector<controller::LogRow> simulate_rig_run(const std::string& rig_file,
                                                 const std::vector<FittedRigKey>& values,
                                                 const RigRun& run, const RigFitOptions& options,
                                                 std::uint64_t seed) {
  toml::table t = model::load_rig_toml(rig_file);
  for (const FittedRigKey& k : values) set_value(t, k.key, k.value);
  const model::RigParams rig = model::rig_params_from_table(t, rig_file);
  const int k_rep = options.model_noise ? options.replicates : 1;
  std::vector<std::vector<controller::LogRow>> reps;
  for (int rep = 0; rep < k_rep; ++rep) {
    reps.push_back(Problem::run_model(rig, run, options, seed + kSeedOffset * rep));
  }
  return mean_rows(reps.begin(), reps.end());
}

}  // namespace ipamacs::identification
