#include "controller/gains_file.h"

#include <cmath>
#include <stdexcept>

#include "core/input_file.h"
#include "core/toml_reader.h"

namespace ipamacs::controller {
namespace {

[[noreturn]] void raise_gains_error(const std::string& message) {
  throw std::runtime_error(message);
}

}  // namespace

GainsFile parse_gains_file(const std::string& text, const std::string& source) {
  if (text.size() > kMaxGainsFileBytes) {
    throw std::runtime_error(source + ": " +
                             core::size_limit_message(text.size(), {kMaxGainsFileBytes, "gains"}));
  }
  const core::TomlReader r(source, raise_gains_error);
  const toml::table root = r.parse(core::strip_utf8_bom(text));
  GainsFile g;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    const std::string at = r.at(node);
    if (k == "form") {
      const auto v = node.value<std::string>();
      if (v && *v == "rate-independent") {
        g.form = PidForm::kRateIndependent;
      } else if (v && *v == "published") {
        g.form = PidForm::kPublished;
      } else {
        r.fail(at + "form: expected \"rate-independent\" or \"published\"");
      }
      continue;
    }
    const int axis = k == "x" ? 0 : k == "y" ? 1 : k == "z" ? 2 : -1;
    if (axis < 0 || !node.is_table()) {
      r.fail(r.at(key.source()) + "unknown key '" + k + "' (expected form, [x], [y] or [z])");
    }
    ForcePidGains& gains = g.gains[axis];
    for (const auto& [gk, gv] : *node.as_table()) {
      const std::string name(gk.str());
      const std::string label = "[" + k + "] " + name;
      const std::string gat = r.at(gv) + label + ": ";
      // Each value is checked where it stands (file:line:column of the value).
      if (name == "g") {
        gains.g = r.real(gv, label);
        if (!(gains.g > 0.0) || !std::isfinite(gains.g))
          r.fail(gat + "expected a finite number > 0");
      } else if (name == "ti") {
        gains.ti = r.real(gv, label);  // inf: no integral action
        if (!(gains.ti > 0.0)) r.fail(gat + "expected a number > 0 (inf: no integral action)");
      } else if (name == "td") {
        gains.td = r.real(gv, label);
        if (!(gains.td >= 0.0) || !std::isfinite(gains.td)) {
          r.fail(gat + "expected a finite number >= 0 [s]");
        }
      } else if (name == "anti_windup") {
        gains.anti_windup = r.boolean(gv, label);
      } else if (name == "schedule_factor") {
        gains.schedule_factor = r.real(gv, label);
        if (!(gains.schedule_factor >= 1.0) || !std::isfinite(gains.schedule_factor)) {
          r.fail(gat + "expected a finite number >= 1 (1: no schedule)");
        }
      } else if (name == "schedule_band_mn") {
        gains.schedule_band_mn = r.real(gv, label);
        if (!(gains.schedule_band_mn > 0.0) || !std::isfinite(gains.schedule_band_mn)) {
          r.fail(gat + "expected a finite number > 0 [mN]");
        }
      } else {
        r.fail(r.at(gk.source()) + "unknown key '" + name + "' in [" + k +
               "] (expected g, ti, td, anti_windup, schedule_factor, schedule_band_mn)");
      }
    }
    try {
      gains.validate();
    } catch (const std::invalid_argument& e) {
      r.fail(at + "[" + k + "]: " + e.what());
    }
  }
  return g;
}

GainsFile load_gains_file(const std::string& path) {
  // InputFileError is a std::runtime_error with the message "path: …".
  return parse_gains_file(core::read_input_file(path, {kMaxGainsFileBytes, "gains"}), path);
}

}  // namespace ipamacs::controller
