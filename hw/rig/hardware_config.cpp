#include "hw/rig/hardware_config.h"

#include <cmath>
#include <stdexcept>

#include "model/rig_toml.h"

namespace ipamacs::hw {
namespace {

using model::RigFileError;

std::string at(const toml::node& node, const std::string& file) {
  return model::rig_file_where(node, file);
}

const std::string& text(const toml::node& node, const std::string& file, const std::string& key) {
  if (!node.is_string()) throw RigFileError(at(node, file) + key + ": expected a string");
  return node.as_string()->get();
}

double number(const toml::node& node, const std::string& file, const std::string& key) {
  if (!node.is_number()) throw RigFileError(at(node, file) + key + ": expected a number");
  const double v = *node.value<double>();
  if (!std::isfinite(v)) throw RigFileError(at(node, file) + key + ": expected a finite number");
  return v;
}

GcsAxisConfig read_gcs(const toml::table& t, const std::string& file, const std::string& path,
                       double max_velocity_mm_s) {
  GcsAxisConfig c;
  c.where = at(t, file);
  c.axis.max_velocity_mm_s = max_velocity_mm_s;
  bool has_address = false;
  for (const auto& [k, node] : t) {
    const std::string key = path + " " + std::string(k.str());
    const std::string name(k.str());
    if (name == "address") {
      c.address = text(node, file, key);
      if (c.address.empty()) throw RigFileError(at(node, file) + key + ": must not be empty");
      has_address = true;
    } else if (name == "baud") {
      if (!node.is_integer() || *node.value<std::int64_t>() <= 0) {
        throw RigFileError(at(node, file) + key + ": expected a positive integer (e.g. 115200)");
      }
      c.baud = static_cast<int>(*node.value<std::int64_t>());
    } else if (name == "axis") {
      c.axis.axis_id = node.is_integer() ? std::to_string(*node.value<std::int64_t>())
                                         : text(node, file, key);
    } else if (name == "stage") {
      c.axis.stage_name = text(node, file, key);
    } else if (name == "reference") {
      try {
        c.axis.reference_method = parse_reference_method(text(node, file, key));
      } catch (const std::invalid_argument&) {
        throw RigFileError(at(node, file) + key + ": expected \"frf\", \"fnl\" or \"fpl\"");
      }
    } else if (name == "origin_mm") {
      c.origin_mm = number(node, file, key);
    } else if (name == "acceleration_mm_s2") {
      c.axis.acceleration_mm_s2 = number(node, file, key);
    } else if (name == "answer_timeout_s") {
      c.answer_timeout_s = number(node, file, key);
      if (!(c.answer_timeout_s > 0)) throw RigFileError(at(node, file) + key + ": must be > 0");
    } else if (name == "deadman_s") {
      c.axis.deadman_s = number(node, file, key);
    } else if (name == "reference_timeout_s") {
      c.axis.reference_timeout_s = number(node, file, key);
    } else {
      throw RigFileError(at(node, file) + "unknown key '" + name + "' in " + path +
                         " (expected one of: address, baud, axis, stage, reference, origin_mm, "
                         "acceleration_mm_s2, answer_timeout_s, deadman_s, reference_timeout_s)");
    }
  }
  if (!has_address) {
    throw RigFileError(c.where + path + ": 'address' is required (HOST:PORT or a serial device)");
  }
  try {
    c.axis.validate();
  } catch (const std::invalid_argument& e) {
    throw RigFileError(c.where + path + ": " + e.what());
  }
  return c;
}

}  // namespace

HardwareConfig load_hardware_config(const std::string& file,
                                    const std::array<double, 3>& max_velocity_mm_s) {
  const toml::table root = model::load_rig_toml(file);
  HardwareConfig config;
  for (int a = 0; a < 3; ++a) {
    const std::string name(1, "xyz"[a]);
    const toml::node* axis = root.at_path("axes." + name).node();
    if (!axis || !axis->is_table()) continue;  // the model part reports a non-table
    const toml::node* backend = axis->as_table()->get("backend");
    const toml::node* gcs = axis->as_table()->get("gcs");
    const std::string kind = backend ? text(*backend, file, "[axes." + name + "] backend") : "sim";
    if (kind == "sim") {
      if (gcs) {
        throw RigFileError(at(*gcs, file) + "[axes." + name +
                           ".gcs] is given but [axes." + name + "] backend is \"sim\"; set "
                           "backend = \"gcs\" to use it");
      }
      continue;
    }
    if (kind != "gcs") {
      throw RigFileError(at(*backend, file) + "[axes." + name + "] backend: \"" + kind +
                         "\" is not known (expected \"sim\" or \"gcs\")");
    }
    if (!gcs || !gcs->is_table()) {
      throw RigFileError(at(*backend, file) + "[axes." + name + "] backend = \"gcs\" needs a "
                         "table [axes." + name + ".gcs] with at least address = \"HOST:PORT\"");
    }
    config.gcs[a] = read_gcs(*gcs->as_table(), file, "[axes." + name + ".gcs]",
                             max_velocity_mm_s[a]);
  }
  return config;
}

}  // namespace ipamacs::hw
