#include "controller/gains_file.h"

#include <cmath>
#include <cstdint>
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
  // The format version first: the keys beyond the published law need version 2.
  int version = 1;
  if (const toml::node* v = root.get("version")) {
    const auto n = v->value<std::int64_t>();
    if (!v->is_integer() || !n || (*n != 1 && *n != 2)) {
      r.fail(r.at(*v) + "version: expected 1 or 2 (2: the options beyond the published law)");
    }
    version = static_cast<int>(*n);
  }
  g.version = version;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    const std::string at = r.at(node);
    if (k == "version") continue;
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
      } else if (name == "setpoint_weight" || name == "derivative_on_measurement" ||
                 name == "surface_feedforward" || name == "feedforward_gain" ||
                 name == "feedforward_window_s" || name == "integral_band" ||
                 name == "braking_curve" || name == "braking_margin" || name == "braking_band") {
        if (version < 2) {
          r.fail(r.at(gk.source()) + label +
                 ": an option beyond the published law; the file needs version = 2 at its top");
        }
        if (name == "setpoint_weight") {
          gains.setpoint_weight = r.real(gv, label);
          if (!(gains.setpoint_weight >= 0.0 && gains.setpoint_weight <= 1.0)) {
            r.fail(gat + "expected a number in [0, 1] (1: the published law)");
          }
        } else if (name == "derivative_on_measurement") {
          gains.derivative_on_measurement = r.boolean(gv, label);
        } else if (name == "surface_feedforward") {
          gains.surface_feedforward = r.boolean(gv, label);
          if (gains.surface_feedforward && axis != 2) {
            r.fail(gat + "the surface feedforward is for the Z (normal force) axis only");
          }
        } else if (name == "braking_curve") {
          gains.braking_curve = r.boolean(gv, label);
        } else if (name == "braking_margin") {
          gains.braking_margin = r.real(gv, label);
          if (!(gains.braking_margin >= 0.0) || !std::isfinite(gains.braking_margin)) {
            r.fail(gat + "expected a finite number >= 0 (a fraction of |F_ref|)");
          }
        } else if (name == "braking_band") {
          gains.braking_band = r.real(gv, label);
          if (!(gains.braking_band > 0.0 && gains.braking_band <= 1.0)) {
            r.fail(gat + "expected a number in (0, 1] (a fraction of |F_ref|)");
          }
        } else if (name == "integral_band") {
          gains.integral_band = r.real(gv, label);
          if (!(gains.integral_band >= 0.0) || !std::isfinite(gains.integral_band)) {
            r.fail(gat + "expected a finite number >= 0 (a fraction of |F_ref|; 0: off)");
          }
        } else if (name == "feedforward_gain") {
          gains.feedforward_gain = r.real(gv, label);
          if (!(gains.feedforward_gain >= 0.0 && gains.feedforward_gain <= 2.0)) {
            r.fail(gat + "expected a number in [0, 2]");
          }
        } else {
          gains.feedforward_window_s = r.real(gv, label);
          if (!(gains.feedforward_window_s > 0.0) || !std::isfinite(gains.feedforward_window_s)) {
            r.fail(gat + "expected a finite number > 0 [s]");
          }
        }
      } else {
        r.fail(
            r.at(gk.source()) + "unknown key '" + name + "' in [" + k +
            "] (expected g, ti, td, anti_windup, schedule_factor, schedule_band_mn; version "
            "2 also setpoint_weight, derivative_on_measurement, surface_feedforward, "
            "feedforward_gain, feedforward_window_s, integral_band, braking_curve, braking_margin, "
            "braking_band)");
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
