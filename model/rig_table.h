#pragma once
// The rig description file as one TOML table, without the model (target ipamacs::rig_table:
// toml++ and core/toml_reader.h only), for the parts of the rig that are not the model: the
// hardware sections ([axes.<x|y|z>] backend and [axes.<a>.gcs], [daq]) are read by hw/ from
// here, with `[rig] base = …` files merged underneath exactly as load_rig_params() merges
// them (model/rig_file.h). `[rig] base = "other.toml"` is relative to the file naming it; the
// child's tables override the base's key by key; at most 8 levels; a base must be a regular
// file of at most 1 MiB.
//
// Setups: one rig can be mounted in several ways (the force-feedback test's needle on the
// sensor instead of the glass plate, the wedge a given gap below it). `[setups.<name>.<table>]`
// tables describe what a setup changes; `[rig] setup = "<name>"` (usually in an overlay file
// that inherits the rig) selects one, and its tables are merged over the whole merged chain
// key by key, last of all. The `setups` tables are removed from the result either way, so
// the readers see one plain rig; a selected name the chain does not define is an error that
// lists the names it does. `ipamacs experiment reproduce` selects the setup named like each
// protocol's environment ("wedge", "probe", "weight", "free") where the rig has one.
//
// Every error is a RigFileError with "file:line:column: " where the
// value has a location.
//
//   toml::table rig = model::load_rig_toml("data/rig/gcs_emulator.toml");
//   const toml::node* address = rig.at_path("axes.x.gcs.address").node();

#include <toml++/toml.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/toml_reader.h"
#include "model/rig_file_error.h"

namespace ipamacs::model {

/// The text of a rig file (a regular file of at most 1 MiB). Throws RigFileError.
std::string read_rig_text(const std::string& path);
/// TOML text → table; syntax errors as RigFileError with their location in `source`.
toml::table parse_rig_toml(const std::string& text, const std::string& source);
/// `root` with its `[rig] base` chain merged underneath (files relative to `source`) and its
/// selected setup merged over it (see above).
toml::table resolve_rig_base(toml::table root, const std::string& source);
/// "a.b.c" → {"a", "b", "c"}.
std::vector<std::string> split_rig_key(const std::string& dotted);
/// Sets the number at the dotted key in `root`, creating the tables on the way. Throws
/// std::invalid_argument "<key>: '<part>' is not a table" where a part is a value.
void set_rig_number(toml::table& root, const std::string& dotted, double value);
/// A fit's own uncertainty, as `fit motor --out` and `fit rig --out` write it into the fitted
/// rig file (docs/file_formats.md#fit-table):
///   [fit]
///   keys = ["command_path.latency_s", "contact_layer.stiffness_mn_per_mm"]
///   values = [0.00309, 9.91]
///   std_errors = [0.00012, 0.21]
///   correlation = [[1, -0.31], [-0.31, 1]]
/// covariance = diag(std_errors)·correlation·diag(std_errors). The model ignores it.
struct RigFitUncertainty {
  std::vector<std::string> keys;
  std::vector<double> values, std_errors;
  std::vector<double> correlation;  ///< p×p, row-major
  std::string where;                ///< "file:line:column: " of the [fit] table
};
/// The [fit] table of a merged rig table, checked: keys a list of dotted names, values and
/// std_errors lists of finite numbers (std_errors ≥ 0) as long, correlation a p×p list of lists
/// with 1 on the diagonal, symmetric, entries in [−1, 1]. Empty optional without one. Throws
/// RigFileError at the offending value.
std::optional<RigFitUncertainty> rig_fit_uncertainty(const toml::table& root,
                                                     const std::string& source);
/// The names of the setups the file at `path` (with its base chain) defines, sorted.
std::vector<std::string> rig_setup_names(const std::string& path);
/// The merged table. Throws RigFileError (unreadable file, syntax with its location).
/// Only syntax and the [rig] base chain are checked here; the tables and values are
/// checked by load_rig_params() (model part) and the hw/ readers (hardware sections).
toml::table load_rig_toml(const std::string& path);
/// "file:line:column: " of `node` (the file it came from, also inside a base file).
std::string rig_file_where(const toml::node& node, const std::string& fallback_source);

/// The physical range of a rig-file value (core/toml_reader.h):
///   RigRange::positive("a resistance", "Ω").text()  →  "a resistance > 0 Ω"
using RigRange = core::TomlRange;
/// Throws RigFileError(message): the rig file's raise for core::TomlReader.
[[noreturn]] void raise_rig_file_error(const std::string& message);
/// A value as the messages show it (core::toml_number_text: 409.6e-6 → "0.0004096").
inline std::string rig_number_text(double v) { return core::toml_number_text(v); }
/// The number at `n`, inside `range`; else RigFileError "<prefix>: expected a number" or
/// "<prefix> = <value>: expected <range>", where prefix is "file:line:column: key".
inline double rig_quantity(const toml::node& n, const std::string& prefix, const RigRange& range) {
  return core::toml_quantity(n, prefix, range, raise_rig_file_error);
}

/// core::TomlReader raising RigFileError: typed values of the merged table with errors that
/// say where ("file:line:column: " + key + what was expected). For the hardware sections.
///   const RigTomlReader r(path);  unsigned ch = r.index(*node, "[daq.force.x] channel", 255);
class RigTomlReader : public core::TomlReader {
 public:
  explicit RigTomlReader(std::string file)
      : core::TomlReader(std::move(file), raise_rig_file_error) {}
};

}  // namespace ipamacs::model
