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

#include <string>
#include <utility>

#include "core/toml_reader.h"
#include "model/rig_file.h"

namespace ipamacs::model {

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

/// The rig file read once: the merged table (for the hardware sections, hw/) and the model
/// part checked and converted (load_rig_params). Every reader of the file takes its part of
/// `table` instead of reading the file again.
///   const RigFile rig = load_rig_file("data/rig/gcs_emulator.toml");
///   hw::HardwareConfig hw = hw::hardware_config_from(rig, speeds);
struct RigFile {
  RigFile() = default;
  RigFile(RigFile&&) = default;
  RigFile& operator=(RigFile&&) = default;
  /// Not copyable: a copied toml++ node forgets its source position, which every message needs.
  RigFile(const RigFile&) = delete;
  RigFile& operator=(const RigFile&) = delete;

  std::string path;
  toml::table table;  ///< with [rig] base files merged underneath (load_rig_toml)
  RigParams params;   ///< load_rig_params of the same table
};
/// Throws RigFileError exactly as load_rig_params(path) does.
RigFile load_rig_file(const std::string& path);
/// The model part of an already merged table (what load_rig_params does after reading).
RigParams rig_params_from_table(const toml::table& root, const std::string& source);

}  // namespace ipamacs::model
