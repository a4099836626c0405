#include "controller/gains_file.h"

#include <toml++/toml.h>

#include <cmath>
#include <stdexcept>

#include "core/input_file.h"

namespace ipamacs::controller {
namespace {

std::string where(const std::string& source, const toml::source_region& r) {
  return source + ":" + std::to_string(r.begin.line) + ":" + std::to_string(r.begin.column) + ": ";
}

double number(const toml::node& node, const std::string& at) {
  if (!(node.is_floating_point() || node.is_integer()))
    throw std::runtime_error(at + "expected a number");
  return *node.value<double>();
}

}  // namespace

GainsFile parse_gains_file(const std::string& text, const std::string& source) {
  if (text.size() > kMaxGainsFileBytes) {
    throw std::runtime_error(source + ": " +
                             core::size_limit_message(text.size(), {kMaxGainsFileBytes, "gains"}));
  }
  toml::table root;
  try {
    root = toml::parse(core::strip_utf8_bom(text), source);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(where(source, e.source()) + std::string(e.description()));
  }
  GainsFile g;
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    const std::string at = where(source, node.source());
    if (k == "form") {
      const auto v = node.value<std::string>();
      if (v && *v == "rate-independent") {
        g.form = PidForm::kRateIndependent;
      } else if (v && *v == "published") {
        g.form = PidForm::kPublished;
      } else {
        throw std::runtime_error(at + "form: expected \"rate-independent\" or \"published\"");
      }
      continue;
    }
    const int axis = k == "x" ? 0 : k == "y" ? 1 : k == "z" ? 2 : -1;
    if (axis < 0 || !node.is_table()) {
      throw std::runtime_error(where(source, key.source()) + "unknown key '" + k +
                               "' (expected form, [x], [y] or [z])");
    }
    for (const auto& [gk, gv] : *node.as_table()) {
      const std::string name(gk.str());
      const std::string gat = where(source, gv.source()) + "[" + k + "] " + name + ": ";
      // Each value is checked where it stands (file:line:column of the value).
      if (name == "g") {
        g.gains[axis].g = number(gv, gat);
        if (!(g.gains[axis].g > 0.0) || !std::isfinite(g.gains[axis].g)) {
          throw std::runtime_error(gat + "expected a finite number > 0");
        }
      } else if (name == "ti") {
        g.gains[axis].ti = number(gv, gat);
        if (!(g.gains[axis].ti > 0.0)) {
          throw std::runtime_error(gat + "expected a number > 0 (inf: no integral action)");
        }
      } else if (name == "td") {
        g.gains[axis].td = number(gv, gat);
        if (!(g.gains[axis].td >= 0.0) || !std::isfinite(g.gains[axis].td)) {
          throw std::runtime_error(gat + "expected a finite number >= 0 [s]");
        }
      } else if (name == "anti_windup") {
        if (!gv.is_boolean()) throw std::runtime_error(gat + "expected true or false");
        g.gains[axis].anti_windup = *gv.value<bool>();
      } else if (name == "schedule_factor") {
        g.gains[axis].schedule_factor = number(gv, gat);
        if (!(g.gains[axis].schedule_factor >= 1.0) ||
            !std::isfinite(g.gains[axis].schedule_factor)) {
          throw std::runtime_error(gat + "expected a finite number >= 1 (1: no schedule)");
        }
      } else if (name == "schedule_band_mn") {
        g.gains[axis].schedule_band_mn = number(gv, gat);
        if (!(g.gains[axis].schedule_band_mn > 0.0) ||
            !std::isfinite(g.gains[axis].schedule_band_mn)) {
          throw std::runtime_error(gat + "expected a finite number > 0 [mN]");
        }
      } else {
        throw std::runtime_error(where(source, gk.source()) + "unknown key '" + name + "' in [" +
                                 k +
                                 "] (expected g, ti, td, anti_windup, schedule_factor, "
                                 "schedule_band_mn)");
      }
    }
    try {
      g.gains[axis].validate();
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(at + "[" + k + "]: " + e.what());
    }
  }
  return g;
}

GainsFile load_gains_file(const std::string& path) {
  // InputFileError is a std::runtime_error with the message "path: …".
  return parse_gains_file(core::read_input_file(path, {kMaxGainsFileBytes, "gains"}), path);
}

}  // namespace ipamacs::controller
