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

#include "model/rig_file.h"

namespace ipamacs::model {

/// The merged table. Throws RigFileError (unreadable file, syntax with its location).
toml::table load_rig_toml(const std::string& path);
/// "file:line:column: " of `node` (the file it came from, also inside a base file).
std::string rig_file_where(const toml::node& node, const std::string& fallback_source);

}  // namespace ipamacs::model
