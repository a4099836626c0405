#pragma once
// The rig description file as one TOML table, for the parts of the rig that are not the
// model: the hardware sections ([axes.<x|y|z>] backend and [axes.<a>.gcs], [daq]) are read
// by hw/ from here, with `[rig] base = …` files merged underneath exactly as
// load_rig_params() merges them (model/rig_file.h). Kept apart from rig_file.h so that only
// the readers of hardware sections include toml++.
//
//   toml::table rig = model::load_rig_toml("data/rig/gcs_emulator.toml");
//   const toml::node* address = rig.at_path("axes.x.gcs.address").node();

#include <toml++/toml.h>

#include <cmath>
#include <string>
#include <utility>

#include "model/rig_file.h"

namespace ipamacs::model {

/// The merged table. Throws RigFileError (unreadable file, syntax with its location).
/// Only syntax and the [rig] base chain are checked here; the tables and values are
/// checked by load_rig_params() (model part) and the hw/ readers (hardware sections).
toml::table load_rig_toml(const std::string& path);
/// "file:line:column: " of `node` (the file it came from, also inside a base file).
std::string rig_file_where(const toml::node& node, const std::string& fallback_source);

/// The physically sensible range of one rig-file value, for its error message:
///   RigRange::positive("a resistance", "Ω").text()  →  "a resistance > 0 Ω"
/// Bounds are inclusive unless *_open; a value outside, NaN or ±inf is refused.
struct RigRange {
  std::string what;  ///< the quantity with its article: "a mass"
  std::string unit;  ///< "kg" (empty: none)
  double lo = -HUGE_VAL;
  double hi = HUGE_VAL;
  bool lo_open = false;
  bool hi_open = false;
  std::string why;  ///< the bound's reason, shown in parentheses (empty: none)

  static RigRange positive(std::string what, std::string unit, std::string why = {});
  /// ≥ 0; `why` says what 0 means ("0: off").
  static RigRange non_negative(std::string what, std::string unit, std::string why = {});
  static RigRange finite(std::string what, std::string unit);
  static RigRange between(std::string what, std::string unit, double lo, double hi,
                          bool lo_open = false, bool hi_open = false, std::string why = {});
  bool contains(double v) const;
  /// "a mass >= 0 kg", "a servo cycle in [0.0001024, 0.00101] s (why)".
  std::string text() const;
};
/// A value as the messages show it ("%.6g": 409.6e-6 → "0.0004096", NaN → "nan").
std::string rig_number_text(double v);
/// The number at `n`, inside `range`; else RigFileError "<prefix>: expected a number" or
/// "<prefix> = <value>: expected <range>", where prefix is "file:line:column: key".
double rig_quantity(const toml::node& n, const std::string& prefix, const RigRange& range);

/// Reads typed values of the merged table with errors that say where: "file:line:column: "
/// + key + what was expected (RigFileError). For the hardware sections read in hw/.
///   const RigTomlReader r(path);  unsigned ch = r.index(*node, "[daq.force.x] channel", 255);
class RigTomlReader {
 public:
  explicit RigTomlReader(std::string file) : file_(std::move(file)) {}

  std::string at(const toml::node& node) const { return rig_file_where(node, file_); }

  const std::string& text(const toml::node& n, const std::string& key) const {
    if (!n.is_string()) throw RigFileError(at(n) + key + ": expected a string");
    return n.as_string()->get();
  }
  double number(const toml::node& n, const std::string& key) const {
    if (!n.is_number()) throw RigFileError(at(n) + key + ": expected a number");
    const double v = *n.value<double>();
    if (!std::isfinite(v)) throw RigFileError(at(n) + key + ": expected a finite number");
    return v;
  }
  /// A number within `range`; else "file:line:column: key = value: expected " + range.text().
  double quantity(const toml::node& n, const std::string& key, const RigRange& range) const {
    return rig_quantity(n, at(n) + key, range);
  }
  double positive(const toml::node& n, const std::string& key) const {
    const double v = number(n, key);
    if (!(v > 0.0)) throw RigFileError(at(n) + key + ": expected a number > 0");
    return v;
  }
  unsigned index(const toml::node& n, const std::string& key, long long max = 1 << 20) const {
    if (!n.is_integer()) throw RigFileError(at(n) + key + ": expected an integer >= 0");
    const long long v = n.as_integer()->get();
    if (v < 0 || v > max) {
      throw RigFileError(at(n) + key + ": expected an integer in 0 … " + std::to_string(max));
    }
    return static_cast<unsigned>(v);
  }
  const toml::table& table(const toml::node& n, const std::string& key) const {
    if (!n.is_table()) throw RigFileError(at(n) + key + ": expected a table");
    return *n.as_table();
  }
  /// An unknown key, or an unknown table "[path.key]" when `n` is a table (`path` is "[a.b]").
  [[noreturn]] void unknown(const toml::node& n, const std::string& key, const std::string& path,
                            const char* expected) const {
    if (n.is_table()) {
      throw RigFileError(at(n) + "unknown table '" + path.substr(0, path.size() - 1) + "." + key +
                         "]' (expected one of: " + expected + ")");
    }
    throw RigFileError(at(n) + "unknown key '" + key + "' in " + path +
                       " (expected one of: " + expected + ")");
  }

 private:
  std::string file_;
};

}  // namespace ipamacs::model
