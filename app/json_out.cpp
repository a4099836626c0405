#include "app/json_out.h"

#include <cmath>

#include "app/commands.h"
#include "app/output_file.h"

namespace ipamacs::app {

nlohmann::json json_document(const std::string& kind) {
  return {{"schema", "ipamacs." + kind},
          {"schema_version", 1},
          {"ipamacs", IPAMACS_VERSION},
          {"command", command_line()}};
}

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

void write_json(const std::string& path, const nlohmann::json& doc) {
  write_text_atomically(path, doc.dump(2) + "\n");
}

}  // namespace ipamacs::app
