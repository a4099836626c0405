#include "hw/rig/hardware_config.h"

#include <cmath>
#include <cstddef>
#include <map>
#include <stdexcept>
#include <utility>

namespace ipamacs::hw {
namespace {

using model::RigFileError;

GcsAxisConfig read_gcs(const toml::table& t, const model::RigTomlReader& r, const std::string& path,
                       double max_velocity_mm_s) {
  GcsAxisConfig c;
  c.where = r.at(t);
  c.axis.max_velocity_mm_s = max_velocity_mm_s;
  bool has_address = false;
  for (const auto& [k, node] : t) {
    const std::string key = path + " " + std::string(k.str());
    const std::string name(k.str());
    if (name == "address") {
      c.address = r.text(node, key);
      if (c.address.empty()) throw RigFileError(r.at(node) + key + ": must not be empty");
      has_address = true;
    } else if (name == "baud") {
      if (!node.is_integer() || *node.value<std::int64_t>() <= 0) {
        throw RigFileError(r.at(node) + key + ": expected a positive integer (e.g. 115200)");
      }
      c.baud = static_cast<int>(*node.value<std::int64_t>());
    } else if (name == "axis") {
      c.axis.axis_id =
          node.is_integer() ? std::to_string(*node.value<std::int64_t>()) : r.text(node, key);
    } else if (name == "stage") {
      c.axis.stage_name = r.text(node, key);
    } else if (name == "reference") {
      try {
        c.axis.reference_method = parse_reference_method(r.text(node, key));
      } catch (const std::invalid_argument&) {
        throw RigFileError(r.at(node) + key + ": expected \"frf\", \"fnl\" or \"fpl\"");
      }
    } else if (name == "origin_mm") {
      c.origin_mm = r.quantity(node, key, model::RigRange::finite("a position", "mm"));
    } else if (name == "acceleration_mm_s2") {
      c.axis.acceleration_mm_s2 = r.quantity(
          node, key,
          model::RigRange::non_negative("an acceleration", "mm/s²", "0: the controller's ACC?"));
    } else if (name == "answer_timeout_s") {
      c.answer_timeout_s = r.quantity(node, key, model::RigRange::positive("a timeout", "s"));
    } else if (name == "deadman_s") {
      c.axis.deadman_s = r.quantity(
          node, key,
          model::RigRange::non_negative("a horizon", "s", "0: far target at the travel limit"));
    } else if (name == "reference_timeout_s") {
      c.axis.reference_timeout_s =
          r.quantity(node, key, model::RigRange::positive("a timeout", "s"));
    } else {
      r.unknown(node, name, path,
                "address, baud, axis, stage, reference, origin_mm, acceleration_mm_s2, "
                "answer_timeout_s, deadman_s, reference_timeout_s");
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

AnalogAxisConfig read_analog(const toml::table& t, const model::RigTomlReader& r,
                             const std::string& path) {
  AnalogAxisConfig c;
  c.where = r.at(t);
  bool has_io = false;
  for (const auto& [k, node] : t) {
    const std::string name(k.str());
    const std::string key = path + " " + name;
    if (name == "io") {
      const std::string& io = r.text(node, key);
      if (io != "model" && io != "comedi") {
        throw RigFileError(r.at(node) + key +
                           ": expected \"comedi\" (a comedi board's "
                           "counter and AO) or \"model\" (the model stage in software)");
      }
      c.model_io = io == "model";
      has_io = true;
    } else if (name == "device") {
      c.device = r.text(node, key);
    } else if (name == "counter_subdevice") {
      c.comedi.counter_subdevice = r.index(node, key, 1000);
    } else if (name == "ao_subdevice") {
      c.comedi.ao_subdevice = r.index(node, key, 1000);
    } else if (name == "ao_channel") {
      c.comedi.ao_channel = r.index(node, key, 1000);
    } else if (name == "servo_rate_hz") {
      c.servo_rate_hz = r.quantity(node, key, model::RigRange::positive("a servo rate", "Hz"));
    } else if (name == "full_scale_v") {
      c.full_scale_v = r.quantity(node, key, model::RigRange::positive("a voltage", "V"));
    } else if (name == "output_limit_v") {
      c.output_limit_v = r.quantity(node, key, model::RigRange::positive("a voltage", "V"));
    } else if (name == "ao_range_v") {
      c.comedi.range_v = r.quantity(node, key, model::RigRange::positive("an output range", "V"));
    } else if (name == "following_error_limit_mm") {
      c.following_error_limit_mm =
          r.quantity(node, key, model::RigRange::positive("a following-error limit", "mm"));
    } else {
      r.unknown(node, name, path,
                "io, device, counter_subdevice, ao_subdevice, ao_channel, ao_range_v, "
                "servo_rate_hz, full_scale_v, output_limit_v, following_error_limit_mm");
    }
  }
  if (!has_io) {
    throw RigFileError(c.where + path + ": 'io' is required (\"comedi\" or \"model\")");
  }
  if (c.output_limit_v > c.comedi.range_v && !c.model_io) {
    throw RigFileError(c.where + path + ": output_limit_v " + std::to_string(c.output_limit_v) +
                       " V exceeds the AO range ±" + std::to_string(c.comedi.range_v) +
                       " V (ao_range_v)");
  }
  return c;
}

// Two parts of the rig on one piece of hardware (two program axes on one controller axis, two
// servo loops on one encoder or one DAC, an encoder on the camera's counter) would drive a
// stage whose motion another part measures: refused, naming both places.
void check_unique_hardware(const HardwareConfig& c) {
  std::map<std::string, std::string> used;  // resource → "where (what)"
  auto claim = [&](const std::string& resource, const std::string& where, const std::string& what) {
    const auto [it, fresh] = used.emplace(resource, where + what);
    if (!fresh) {
      throw RigFileError(where + what + " is also " + it->second +
                         ": one piece of hardware "
                         "cannot serve two parts of the rig");
    }
  };
  if (c.daq.backend == DaqBackend::kComedi) {
    const std::string& d = c.daq.force.device;
    for (int i = 0; i < 2; ++i) {
      claim(d + " AI " + std::to_string(c.daq.force.ai_subdevice) + " channel " +
                std::to_string(c.daq.force.channels[i].channel),
            c.daq.where,
            std::string("[daq.force.") + (i == 0 ? "x" : "z") + "] channel " +
                std::to_string(c.daq.force.channels[i].channel));
    }
    claim(d + " counter " + std::to_string(c.daq.camera.counter_subdevice), c.daq.where,
          "[daq.camera] counter_subdevice " + std::to_string(c.daq.camera.counter_subdevice));
  }
  for (int a = 0; a < 3; ++a) {
    const std::string axis(1, "xyz"[a]);
    if (c.gcs[a]) {
      claim("gcs " + c.gcs[a]->address + " axis " + c.gcs[a]->axis.axis_id, c.gcs[a]->where,
            "[axes." + axis + ".gcs] axis \"" + c.gcs[a]->axis.axis_id + "\" of " +
                c.gcs[a]->address);
    }
    if (c.analog[a] && !c.analog[a]->model_io) {
      const AnalogAxisConfig& g = *c.analog[a];
      claim(g.device + " counter " + std::to_string(g.comedi.counter_subdevice), g.where,
            "[axes." + axis + ".analog] counter_subdevice " +
                std::to_string(g.comedi.counter_subdevice) + " of " + g.device);
      claim(g.device + " AO " + std::to_string(g.comedi.ao_subdevice) + " channel " +
                std::to_string(g.comedi.ao_channel),
            g.where,
            "[axes." + axis + ".analog] AO " + std::to_string(g.comedi.ao_subdevice) + " channel " +
                std::to_string(g.comedi.ao_channel) + " of " + g.device);
    }
  }
}

}  // namespace

HardwareConfig load_hardware_config(const std::string& file,
                                    const std::array<double, 3>& max_velocity_mm_s) {
  return hardware_config_from(model::load_rig_toml(file), file, max_velocity_mm_s);
}

HardwareConfig hardware_config_from(const model::RigFile& rig) {
  return hardware_config_from(
      rig.table, rig.path,
      {rig.params.stages[0].max_velocity_mm_s, rig.params.stages[1].max_velocity_mm_s,
       rig.params.stages[2].max_velocity_mm_s});
}

HardwareConfig hardware_config_from(const toml::table& root, const std::string& file,
                                    const std::array<double, 3>& max_velocity_mm_s) {
  const model::RigTomlReader r(file);
  HardwareConfig config;
  for (int a = 0; a < 3; ++a) {
    const std::string name(1, "xyz"[a]);
    const toml::node* axis = root.at_path("axes." + name).node();
    if (!axis || !axis->is_table()) continue;  // the model part reports a non-table
    const toml::node* backend = axis->as_table()->get("backend");
    const toml::node* gcs = axis->as_table()->get("gcs");
    const toml::node* analog = axis->as_table()->get("analog");
    const std::string kind = backend ? r.text(*backend, "[axes." + name + "] backend") : "sim";
    if (kind != "sim" && kind != "gcs" && kind != "analog") {
      throw RigFileError(r.at(*backend) + "[axes." + name + "] backend: \"" + kind +
                         "\" is not known (expected \"sim\", \"gcs\" or \"analog\")");
    }
    for (const auto& [table, node] :
         {std::pair<const char*, const toml::node*>{"gcs", gcs}, {"analog", analog}}) {
      if (node && kind != table) {
        throw RigFileError(r.at(*node) + "[axes." + name + "." + table + "] is given but [axes." +
                           name + "] backend is \"" + kind + "\"; set backend = \"" + table +
                           "\" to use it");
      }
    }
    if (kind == "sim") continue;
    const toml::node* table = kind == "gcs" ? gcs : analog;
    if (!table || !table->is_table()) {
      throw RigFileError(r.at(*backend) + "[axes." + name + "] backend = \"" + kind +
                         "\" needs a table [axes." + name + "." + kind + "] (" +
                         (kind == "gcs" ? "at least address = \"HOST:PORT\"" : "at least io") +
                         ")");
    }
    if (kind == "gcs") {
      config.gcs[a] =
          read_gcs(*table->as_table(), r, "[axes." + name + ".gcs]", max_velocity_mm_s[a]);
    } else {
      config.analog[a] = read_analog(*table->as_table(), r, "[axes." + name + ".analog]");
    }
  }
  config.daq = parse_daq_config(root, file);
  for (int a = 0; a < 3; ++a) {
    if (!config.analog[a] || config.analog[a]->model_io || !config.analog[a]->device.empty()) {
      continue;
    }
    if (config.daq.backend != DaqBackend::kComedi) {
      throw RigFileError(config.analog[a]->where + "[axes." + std::string(1, "xyz"[a]) +
                         ".analog]: io = \"comedi\" needs a device (here or in [daq])");
    }
    config.analog[a]->device = config.daq.force.device;
  }
  check_unique_hardware(config);
  return config;
}

std::array<bool, 3> sent_replica_axes(const HardwareConfig& config) {
  std::array<bool, 3> out{};
  for (std::size_t a = 0; a < 3; ++a) {
    out[a] = config.gcs[a].has_value() && GcsAxis::kProfileIsSentReplica;
  }
  return out;
}

}  // namespace ipamacs::hw
