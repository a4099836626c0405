#pragma once
// Every published result the toolkit can simulate, side by side with the published values
// (issue 17, docs/protocols.md#reproduce): `ipamacs experiment reproduce`.
//
// A registry of metrics, each with a stable id (e.g. "tracking.sine1.c.r2"), a definition,
// the protocol that computes it and its tolerance rule. Each protocol runs through the
// control program by the existing studies (run_tracking_case, run_wedge_case,
// run_filter_study, run_tg_study), the weight protocol's pattern files calibrated by
// identification::calibrate_sensor, or, for the camera lag and the noise, a pattern of its
// own run by controller::ControlProgram on the simulated rig; nothing is re-implemented. Every
// protocol runs on an overlay rig file written to DIR/rigs/: `[rig] base = "<BASE, absolute>"`,
// `seed = k` and the protocol's environment (free; the 5° wedge, weight or probe of
// data/rig/wedge.toml, weight.toml, probe.toml),
// for the noise seeds k = 1…N (the published five runs); a metric's value over the seeds
// gives its mean and [min, max]. Noise-free protocols (the filter study's step) run once.
//
// Verdict against a published value [low, high] (a number p is [p, p]):
//   "within"            the simulated [min, max] overlaps [low, high];
//   "within tolerance"  else it overlaps the tolerance band:
//                         R²:      the unexplained variance 1 − R² within a factor 2 of the
//                                  published range's, [(1 − high)/2, 2·(1 − low)];
//                         relative (times, offsets, noise): [0.75·low, 1.25·high];
//                         exact (counts, 0/1): no band;
//   "not"               otherwise; binary metrics are "equal" or "not".
// Metrics absent from the published file have no verdict (simulated only).
//
// A protocol that fails on the rig (one of its runs throws: a calibration log the weight
// protocol cannot segment, say) does not end the report: its metrics are unreached (NaN,
// verdict "not") and ReproduceReport::warnings says which protocol failed and why; only when
// every run fails is the first error thrown.
//
// Errors: a published file with an unknown id, a value that is not a number or a two-number
// range, or low > high throws std::runtime_error "file:line:column: …" (the unknown-id
// message lists the known ids); an unreadable rig or calibration file throws the studies'
// errors; ReproduceOptions::validate() throws std::invalid_argument naming the option.
//
//   ReproduceOptions o;  o.rig_file = "data/rig/reference.toml";  o.calibration_file = "…";
//   o.published_file = "data/published/thesis_2008.toml";  ReproduceReport r = run_reproduce(o);
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ipamacs::experiments {

enum class Tolerance {
  kUnexplainedVariance,  ///< R²: 1 − R² within a factor 2
  kRelative,             ///< ±25 %
  kExact,                ///< counts: only the range itself
  kBinary,               ///< 0/1: equal or not
};

struct MetricDef {
  std::string id;        ///< stable id, e.g. "wedge.1mN.v5.offset_pct"
  std::string protocol;  ///< "tracking", "wedge", "filter", "camera", "noise", "tg", "calibration"
  std::string definition;  ///< one sentence for the report and the docs
  Tolerance tolerance = Tolerance::kRelative;
};

/// All metrics, in report order.
const std::vector<MetricDef>& metric_registry();

/// A published value: low == high for a single number.
struct PublishedValue {
  double low = 0.0;
  double high = 0.0;
};

/// Parses a published-values file (top-level keys = metric ids, values a number or
/// [low, high]); `source` names it in the messages. Throws std::runtime_error (see above).
std::map<std::string, PublishedValue> parse_published(const std::string& text,
                                                      const std::string& source);
std::map<std::string, PublishedValue> load_published(const std::string& path);

/// The verdict rule of the header comment for a simulated range [sim_min, sim_max].
std::string verdict(Tolerance tolerance, const PublishedValue& published, double sim_min,
                    double sim_max);

/// Local extrema of y after its first crossing of y_final (from the side of y[0]) that deviate
/// from y_final by more than `fraction`·|y_final − y_initial|; "oscillates" is ≥ 3 of them.
/// Plateaus count once. Returns 0 if y never crosses y_final.
int ringing_extrema(const std::vector<double>& y, double y_initial, double y_final,
                    double fraction = 0.05);

struct MetricResult {
  MetricDef def;
  std::vector<double> values;  ///< one per seed (NaN: not reached / failed)
  double mean = 0.0, min = 0.0, max = 0.0;
  std::optional<PublishedValue> published;
  std::string verdict;  ///< empty when not published
};

struct ReproduceOptions {
  std::string rig_file;           ///< BASE: each protocol overlays its environment on it
  std::string calibration_file;   ///< force channels (docs/file_formats.md#calibration)
  std::string wedge_calibration;  ///< the wedge setup's calibration (empty: calibration_file)
  std::string published_file;     ///< empty: simulated only
  /// The data directory (its patterns/ holds calibration_weight.txt, calibration_spring.txt),
  /// needed by the calibration metrics only.
  std::string data_dir;
  std::string out_dir = "reproduce";
  /// Metadata lines (docs/file_formats.md#log-metadata) at the top of every log written.
  std::string log_metadata;
  int seeds = 5;                  ///< noise seeds 1…N
  std::vector<std::string> only;  ///< id prefixes ("tracking", "wedge.1mN"); empty: all
  int threads = 2;                ///< protocol runs in parallel
  /// The host's command-latency estimate (ControlOptions::command_latency_s) in every protocol
  /// the default position law runs in (the wedge's slide, the camera, noise and calibration
  /// patterns; the tracking metrics run the published law). 0: none, as the published
  /// program; on a twin, its identified [command_path] latency_s.
  double command_latency_s = 0.0;
  std::function<void(const std::string&)> progress;  ///< one line per finished run
  /// Throws std::invalid_argument naming the option: seeds outside 1…100, threads < 1, a
  /// prefix that selects no metric.
  void validate() const;
  bool selected(const std::string& id) const;
};

struct ReproduceReport {
  std::vector<MetricResult> results;  ///< the selected metrics, registry order
  std::string rig_file;
  std::string published_file;
  int seeds = 0;
  double wall_s = 0.0;
  /// E.g. a wedge calibration whose normal k_F at the wedge setup's lever arm differs from the
  /// setup's sensor by more than 1 % (a twin run without its needle calibration).
  std::vector<std::string> warnings;
  /// Markdown table: metric, published, simulated mean [min, max], verdict.
  std::string markdown() const;
  /// metric,published_low,published_high,simulated,verdict,mean,min,max,seeds
  std::string csv() const;
  /// DIR/report.md, DIR/report.csv, DIR/wedge.tsv (force, published and simulated reach and
  /// offset, for the figure). Throws std::runtime_error if a file cannot be written.
  /// `metadata`: the "# key: value" header (docs/file_formats.md#log-metadata) each file
  /// starts with (inside an HTML comment in the Markdown); empty: none.
  void write_files(const std::string& dir, const std::string& metadata = "") const;
  const MetricResult* find(const std::string& id) const;
};

/// Writes the overlay rig files to options.out_dir/rigs, runs the selected protocols and
/// returns the report (files not written: ReproduceReport::write_files).
ReproduceReport run_reproduce(const ReproduceOptions& options);

}  // namespace ipamacs::experiments
