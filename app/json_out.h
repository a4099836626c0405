#pragma once
// Machine-readable results (`--json FILE`, docs/file_formats.md#json): one JSON document per
// command, nlohmann::json underneath. Every document starts with
//   {"schema": "ipamacs.<kind>", "schema_version": 1, "ipamacs": "0.1.0", "command": "…", …}
// and then the command's own fields (documented per kind there). A number that is not finite
// is written as null.
#include <nlohmann/json.hpp>
#include <string>

#include "controller/force_pid.h"

namespace ipamacs::app {

/// The common head of a result document of `kind` ("run", "fit_motor", …).
nlohmann::json json_document(const std::string& kind);
/// `v`, or null when it is NaN or infinite.
nlohmann::json json_number(double v);
/// One axis' force-controller gains as every document writes them: g, ti_reference_periods,
/// ti_s, td_s and the options beyond the published law (controller/force_pid.h).
nlohmann::json json_gains(const controller::ForcePidGains& g);
/// Writes `doc` to `path` atomically (app/output_file.h), indented by 2.
void write_json(const std::string& path, const nlohmann::json& doc);

}  // namespace ipamacs::app
