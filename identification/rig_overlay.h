#pragma once
// The rig overlay file the fits write (`ipamacs fit motor --out`, `ipamacs fit rig --out`): a
// rig file (model/rig_file.h's format) that inherits a base rig and overrides some of its
// values, so `--rig` accepts the fit everywhere.
//
// Written: the header comment lines (each prefixed "# "), `[rig] base = "<base_rig>"` (the
// path as given, so a caller writes it relative to where the file will be), then each table
// of `tables` in order with its values, numbers with 8 significant digits, tables separated
// by a blank line. A value whose dotted key names a table ("axes.z.friction.coulomb_nm")
// goes to the table before its last dot. Nothing is checked or thrown.
//
//   std::string toml = rig_overlay_text({"Written by ..."}, "reference.toml",
//                                       group_rig_values({{"command_path.latency_s", 2e-3}}));

#include <string>
#include <utility>
#include <vector>

#include "model/rig_table.h"

namespace ipamacs::identification {

/// One table of the overlay: its dotted name ("axes.x.friction") and its keys, in order.
struct RigOverlayTable {
  std::string name;
  std::vector<std::pair<std::string, double>> values;
};

/// Dotted keys with their values → tables, in the order each table first appears.
std::vector<RigOverlayTable> group_rig_values(
    const std::vector<std::pair<std::string, double>>& dotted);

/// The `[rig] base` path for an overlay written to `out_file` that inherits `base_rig`, as the
/// overlay's directory sees it: relative, so a rig directory can be moved as a whole, unless
/// that climbs more than one level up; then absolute.
///   overlay_base_path("data/rig/reference.toml", "data/rig/fitted.toml")  →  "reference.toml"
std::string overlay_base_path(const std::string& base_rig, const std::string& out_file);

/// The overlay's text (see above); with `fit` (non-empty keys), then a commented [fit] table of
/// the fit's uncertainty (model/rig_table.h's RigFitUncertainty, docs/file_formats.md#fit-table).
std::string rig_overlay_text(const std::vector<std::string>& comment, const std::string& base_rig,
                             const std::vector<RigOverlayTable>& tables,
                             const model::RigFitUncertainty* fit = nullptr);

}  // namespace ipamacs::identification
