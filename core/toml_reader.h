#pragma once
// The one TOML reading layer of ipamacs (toml++ underneath): parsing with located syntax
// errors, "file:line:column: " positions, typed values, physical ranges and unknown-key /
// unknown-table errors. The rig file (model/rig_file.cpp, model/rig_toml.h), its hardware
// sections (hw/rig/hardware_config.cpp, hw/comedi/daq_config.cpp) and the gains file
// (controller/gains_file.cpp) all read through it; each names the exception it throws
// (model::RigFileError, std::runtime_error) by the `Raise` it passes, so a caller keeps
// its own error type while the messages are built here once.
//
// Message shapes (`key` is how the caller names the value, e.g. "[daq.force.x] channel"):
//   syntax:        "rig.toml:3:7: <toml++'s description>"
//   wrong type:    "rig.toml:3:7: [daq] device: expected a string"
//   out of range:  "rig.toml:3:7: [screw] mass_kg = -0.1: expected a mass >= 0 kg"
//   unknown key:   "rig.toml:3:1: unknown key 'rat_hz' in [daq] (expected one of: …)"
//   unknown table: "rig.toml:5:1: unknown table '[daq.forse]' (expected one of: …)"
// A value outside its range includes NaN and ±inf (TOML has nan and inf literals).
//
//   const core::TomlReader r("rig.toml", [](const std::string& m) { throw MyError(m); });
//   const toml::table root = r.parse(text);
//   double lag = r.quantity(*root.at_path("camera.motion_lag_s").node(), "[camera] motion_lag_s",
//                           core::TomlRange::non_negative("a lag", "s"));

#include <toml++/toml.h>

#include <cmath>
#include <string>
#include <utility>

namespace ipamacs::core {

/// Throws the caller's error type with `message`; must not return.
using TomlRaise = void (*)(const std::string& message);

/// "file:line:column: " of `region` (its own path, so a value that a base file gave names
/// that file; `fallback` where the region has none).
std::string toml_where(const toml::source_region& region, const std::string& fallback);

/// Parses `text` (source name `source`, used in positions). A syntax error raises
/// "file:line:column: <description>".
toml::table parse_toml(const std::string& text, const std::string& source, TomlRaise raise);

/// The physically sensible range of one value, for its error message:
///   TomlRange::positive("a resistance", "Ω").text()  →  "a resistance > 0 Ω"
/// Bounds are inclusive unless *_open; a value outside, NaN or ±inf is refused.
struct TomlRange {
  std::string what;  ///< the quantity with its article: "a mass"
  std::string unit;  ///< "kg" (empty: none)
  double lo = -HUGE_VAL;
  double hi = HUGE_VAL;
  bool lo_open = false;
  bool hi_open = false;
  std::string why;  ///< the bound's reason, shown in parentheses (empty: none)

  static TomlRange positive(std::string what, std::string unit, std::string why = {});
  /// ≥ 0; `why` says what 0 means ("0: off").
  static TomlRange non_negative(std::string what, std::string unit, std::string why = {});
  static TomlRange finite(std::string what, std::string unit);
  static TomlRange between(std::string what, std::string unit, double lo, double hi,
                           bool lo_open = false, bool hi_open = false, std::string why = {});
  bool contains(double v) const;
  /// "a mass >= 0 kg", "a servo cycle in [0.0001024, 0.00101] s (why)".
  std::string text() const;
};

/// A value as the messages show it: whole numbers with all digits, else "%.6g"
/// (409.6e-6 → "0.0004096"), NaN → "nan", ±inf → "inf"/"-inf".
std::string toml_number_text(double v);

/// The number at `n` within `range`; else raises "<prefix>: expected a number" or
/// "<prefix> = <value>: expected <range>" (prefix: "file:line:column: key").
double toml_quantity(const toml::node& n, const std::string& prefix, const TomlRange& range,
                     TomlRaise raise);

/// Typed values of one parsed file with errors that say where: "file:line:column: " + key +
/// what was expected, raised through the caller's `raise`.
class TomlReader {
 public:
  TomlReader(std::string file, TomlRaise raise) : file_(std::move(file)), raise_(raise) {}

  const std::string& file() const { return file_; }
  /// Parses text of this file (parse_toml above).
  toml::table parse(const std::string& text) const { return parse_toml(text, file_, raise_); }
  /// "file:line:column: " of `node`.
  std::string at(const toml::node& node) const { return toml_where(node.source(), file_); }
  std::string at(const toml::source_region& region) const { return toml_where(region, file_); }
  /// Raises `message` (already located by the caller).
  [[noreturn]] void fail(const std::string& message) const;

  const std::string& text(const toml::node& n, const std::string& key) const;
  /// Any number, ±inf and NaN included ("expected a number").
  double real(const toml::node& n, const std::string& key) const;
  /// A finite number ("expected a number", "expected a finite number").
  double number(const toml::node& n, const std::string& key) const;
  /// A number within `range`: "file:line:column: key = value: expected " + range.text().
  double quantity(const toml::node& n, const std::string& key, const TomlRange& range) const {
    return toml_quantity(n, at(n) + key, range, raise_);
  }
  /// A finite number > 0 ("expected a number > 0").
  double positive(const toml::node& n, const std::string& key) const;
  /// true or false ("expected true or false").
  bool boolean(const toml::node& n, const std::string& key) const;
  /// An integer in 0 … max ("expected an integer >= 0", "expected an integer in 0 … max").
  unsigned index(const toml::node& n, const std::string& key, long long max = 1 << 20) const;
  const toml::table& table(const toml::node& n, const std::string& key) const;
  /// An unknown key at `n`, or an unknown table "[path.key]" when `n` is a table (`path` is
  /// "[a.b]"): "unknown key 'key' in [a.b] (expected one of: …)" or
  /// "unknown table '[a.b.key]' (expected one of: …)", located at `n`.
  [[noreturn]] void unknown(const toml::node& n, const std::string& key, const std::string& path,
                            const char* expected) const;

 private:
  std::string file_;
  TomlRaise raise_;
};

}  // namespace ipamacs::core
