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

nlohmann::json json_gains(const controller::ForcePidGains& g) {
  return {{"g", g.g},
          {"ti_reference_periods", json_number(g.ti)},
          {"ti_s", json_number(0.02 * g.ti)},
          {"td_s", g.td},
          {"anti_windup", g.anti_windup},
          {"schedule_factor", g.schedule_factor},
          {"schedule_band_mn", g.schedule_band_mn},
          {"setpoint_weight", g.setpoint_weight},
          {"derivative_on_measurement", g.derivative_on_measurement},
          {"surface_feedforward", g.surface_feedforward},
          {"feedforward_gain", g.feedforward_gain},
          {"feedforward_window_s", g.feedforward_window_s},
          {"integral_band", g.integral_band},
          {"braking_curve", g.braking_curve},
          {"braking_margin", g.braking_margin},
          {"braking_band", g.braking_band}};
}

void write_json(const std::string& path, const nlohmann::json& doc) {
  write_text_atomically(path, doc.dump(2) + "\n");
}

}  // namespace ipamacs::app
