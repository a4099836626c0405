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
toml::table load_rig_toml(const std::string& path);
/// "file:line:column: " of `node` (the file it came from, also inside a base file).
std::string rig_file_where(const toml::node& node, const std::string& fallback_source);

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
  [[noreturn]] void unknown(const toml::node& n, const std::string& key, const std::string& path,
                            const char* expected) const {
    throw RigFileError(at(n) + "unknown key '" + key + "' in " + path +
                       " (expected one of: " + expected + ")");
  }

 private:
  std::string file_;
};

}  // namespace ipamacs::model
