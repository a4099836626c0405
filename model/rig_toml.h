#pragma once
// The rig description file read once: the merged TOML table (model/rig_table.h, which the
// hardware sections' readers use without the model) together with the model part checked
// and converted (model/rig_file.h). Kept apart from rig_file.h so that only the readers of
// the table include toml++.
//
//   toml::table rig = model::load_rig_toml("data/rig/gcs_emulator.toml");
//   const toml::node* address = rig.at_path("axes.x.gcs.address").node();

#include <toml++/toml.h>

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "model/rig_file.h"
#include "model/rig_table.h"

namespace ipamacs::model {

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

/// One key the model reader knows, as it checks it: for tools that set values in the table
/// and read it again (`ipamacs fit rig`, docs/protocols.md#rig-fit), so that the ranges are
/// the reader's own and written down once.
struct RigKeyInfo {
  enum class Kind { kNumber, kWhole, kInteger, kBoolean, kText };
  std::string key;  ///< dotted path in the merged table: "axes.z.friction.coulomb_nm"
  Kind kind = Kind::kNumber;
  std::optional<RigRange> range;  ///< kNumber and kWhole: the physical range checked
  /// kNumber and kWhole: the value used when the file does not give the key (the default,
  /// or for [axes.<a>.<table>] the common table's value for the first axis read); else NaN.
  double value = std::numeric_limits<double>::quiet_NaN();
};
/// rig_params_from_table that also lists in `keys` every key of every table the reader
/// read: the common stage tables always, [axes.<a>.<table>] for the axes the file has,
/// the other tables ([sensor.z], [command_path], …) when the file has them. Throws as the
/// two-argument form (`keys` then holds what was listed up to the error).
///   std::vector<RigKeyInfo> keys;  rig_params_from_table(table, path, &keys);
RigParams rig_params_from_table(const toml::table& root, const std::string& source,
                                std::vector<RigKeyInfo>* keys);

}  // namespace ipamacs::model
