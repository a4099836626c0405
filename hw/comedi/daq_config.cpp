#include "hw/comedi/daq_config.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "hw/comedi/comedilib_device.h"
#include "hw/comedi/testing/eseries_double.h"
#include "model/rig_table.h"

namespace ipamacs::hw {
namespace {

using model::RigFileError;

Aref parse_aref(const model::RigTomlReader& r, const toml::node& n, const std::string& key) {
  const std::string& s = r.text(n, key);
  if (s == "ground") return Aref::kGround;
  if (s == "common") return Aref::kCommon;
  if (s == "diff") return Aref::kDiff;
  if (s == "other") return Aref::kOther;
  throw RigFileError(r.at(n) + key + ": \"" + s +
                     "\" is not known (expected \"ground\", \"common\", \"diff\" or \"other\")");
}

void read_channel(const model::RigTomlReader& r, const toml::table& t, const std::string& path,
                  ComediForceChannel* c) {
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    const std::string name = path + " " + key;
    if (key == "channel") {
      c->channel = r.index(v, name, 255);
    } else if (key == "range_v") {
      c->range_v = r.quantity(v, name, model::RigRange::positive("an input range", "V"));
    } else if (key == "aref") {
      c->aref = parse_aref(r, v, name);
    } else {
      r.unknown(v, key, path, "channel, range_v, aref");
    }
  }
}

}  // namespace

DaqConfig parse_daq_config(const toml::table& rig, const std::string& file) {
  DaqConfig cfg;
  const toml::node* node = rig.get("daq");
  if (!node) return cfg;
  const model::RigTomlReader r(file);
  const toml::table& daq = r.table(*node, "[daq]");
  cfg.where = r.at(daq);
  bool device_given = false;
  for (auto&& [k, v] : daq) {
    const std::string key(k.str());
    const std::string name = "[daq] " + key;
    if (key == "backend") {
      const std::string& b = r.text(v, name);
      if (b == "sim") {
        cfg.backend = DaqBackend::kSim;
      } else if (b == "comedi") {
        cfg.backend = DaqBackend::kComedi;
      } else {
        throw RigFileError(r.at(v) + name + ": \"" + b +
                           "\" is not known (expected \"sim\" or \"comedi\")");
      }
    } else if (key == "device") {
      cfg.force.device = r.text(v, name);
      if (cfg.force.device.empty()) {
        throw RigFileError(r.at(v) + name +
                           ": expected a device node such as \"/dev/comedi0\" "
                           "or \"" +
                           std::string(kESeriesDoubleName) + "\"");
      }
      device_given = true;
    } else if (key == "ai_subdevice") {
      cfg.force.ai_subdevice = r.index(v, name, 255);
    } else if (key == "rate_hz") {
      cfg.force.rate_hz = r.quantity(
          v, name,
          model::RigRange::between("a sample rate", "Hz", 0.0, 1e5, true, false, "per channel"));
    } else if (key == "tare_samples") {
      cfg.force.tare_samples = r.index(v, name, 10000000);
      if (cfg.force.tare_samples == 0) {
        throw RigFileError(r.at(v) + name + ": expected an integer >= 1");
      }
    } else if (key == "force") {
      const toml::table& force = r.table(v, "[daq.force]");
      for (auto&& [fk, fv] : force) {
        const std::string axis(fk.str());
        if (axis == "x") {
          read_channel(r, r.table(fv, "[daq.force.x]"), "[daq.force.x]", &cfg.force.channels[0]);
        } else if (axis == "z") {
          read_channel(r, r.table(fv, "[daq.force.z]"), "[daq.force.z]", &cfg.force.channels[1]);
        } else {
          r.unknown(fv, axis, "[daq.force]", "[daq.force.x], [daq.force.z]");
        }
      }
    } else if (key == "camera") {
      for (auto&& [ck, cv] : r.table(v, "[daq.camera]")) {
        const std::string ckey(ck.str());
        const std::string cname = "[daq.camera] " + ckey;
        if (ckey == "counter_subdevice") {
          cfg.camera.counter_subdevice = r.index(cv, cname, 255);
        } else if (ckey == "duty") {
          cfg.camera.duty = r.quantity(
              cv, cname, model::RigRange::between("a duty cycle", "", 0.0, 1.0, true, true));
        } else {
          r.unknown(cv, ckey, "[daq.camera]", "counter_subdevice, duty");
        }
      }
    } else if (key == "amp_reset") {
      AmplifierResetConfig a;
      bool has_line = false;
      const toml::table& t = r.table(v, "[daq.amp_reset]");
      for (auto&& [ak, av] : t) {
        const std::string akey(ak.str());
        const std::string aname = "[daq.amp_reset] " + akey;
        if (akey == "dio_subdevice") {
          a.dio_subdevice = r.index(av, aname, 255);
        } else if (akey == "line") {
          a.line = r.index(av, aname, 255);
          has_line = true;
        } else if (akey == "pulse_ms") {
          a.pulse_ms = r.quantity(
              av, aname, model::RigRange::between("a pulse length", "ms", 0.0, 10000.0, true));
        } else {
          r.unknown(av, akey, "[daq.amp_reset]", "dio_subdevice, line, pulse_ms");
        }
      }
      if (!has_line) {
        throw RigFileError(r.at(t) +
                           "[daq.amp_reset]: 'line' is required (the DIO line wired to "
                           "the amplifiers' reset input)");
      }
      cfg.force.amp_reset = a;
    } else {
      r.unknown(v, key, "[daq]",
                "backend, device, ai_subdevice, rate_hz, tare_samples; tables [daq.force], "
                "[daq.camera], [daq.amp_reset]");
    }
  }
  if (cfg.backend == DaqBackend::kSim) {
    // Settings for a card that would not be used: the forces would come from the model while
    // the user believes the card's channels (and the force limit on them) are live.
    for (auto&& [k, v] : daq) {
      if (k.str() == "backend") continue;
      throw RigFileError(r.at(v) + "[daq] " + std::string(k.str()) +
                         " is given but [daq] backend is \"sim\" (the default); set backend = "
                         "\"comedi\" to use the card, or remove the [daq] settings");
    }
  }
  if (cfg.backend == DaqBackend::kComedi && !device_given) {
    throw RigFileError(cfg.where +
                       "[daq] backend = \"comedi\" needs a device (e.g. device = "
                       "\"/dev/comedi0\")");
  }
  return cfg;
}

DaqConfig load_daq_config(const std::string& rig_file) {
  return parse_daq_config(model::load_rig_toml(rig_file), rig_file);
}

std::unique_ptr<ComediDevice> open_daq_device(const std::string& name) {
  if (name == kESeriesDoubleName) return std::make_unique<ESeriesDouble>(name);
  if (name.rfind("double:", 0) == 0) {
    throw ComediError(name, "open",
                      std::string("unknown double (expected \"") + kESeriesDoubleName + "\")");
  }
  return open_comedi_device(name);
}

std::string describe_device(ComediDevice& device) {
  std::ostringstream s;
  s << device.device_name() << ": " << device.board_name() << " (driver " << device.driver_name()
    << "), " << device.n_subdevices() << " subdevices\n";
  for (unsigned i = 0; i < device.n_subdevices(); ++i) {
    const SubdeviceType type = device.subdevice_type(i);
    s << "  " << std::setw(2) << i << "  " << subdevice_type_name(type);
    if (type == SubdeviceType::kUnused) {
      s << "\n";
      continue;
    }
    const std::uint32_t flags = device.subdevice_flags(i);
    const unsigned n = device.n_channels(i);
    s << ": " << n << " channel" << (n == 1 ? "" : "s");
    if (n > 0) {
      const std::uint32_t md = device.maxdata(i, 0);
      s << ", maxdata " << md;
      const unsigned nr = device.n_ranges(i, 0);
      if (type == SubdeviceType::kAnalogInput || type == SubdeviceType::kAnalogOutput) {
        s << ", ranges";
        for (unsigned r = 0; r < nr; ++r) {
          s << (r ? ", " : " ") << "[" << r << "] " << describe_range(device.range(i, 0, r));
        }
      }
    }
    std::string f;
    auto flag = [&](std::uint32_t bit, const char* name) {
      if (flags & bit) f += std::string(f.empty() ? "" : " ") + name;
    };
    flag(kSdfReadable, "readable");
    flag(kSdfWritable, "writable");
    flag(kSdfCmdRead, "cmd-read");
    flag(kSdfCmdWrite, "cmd-write");
    flag(kSdfSoftCalibrated, "soft-calibrated");
    flag(kSdfGround, "aref-ground");
    flag(kSdfCommon, "aref-common");
    flag(kSdfDiff, "aref-diff");
    flag(kSdfOther, "aref-other");
    flag(kSdfLsampl, "32-bit-samples");
    flag(kSdfBusy, "busy");
    if (!f.empty()) s << "; " << f;
    const std::size_t buffer = device.buffer_size_bytes(i);
    if (buffer > 0) s << "; buffer " << buffer / 1024 << " KiB";
    s << "\n";
  }
  return s.str();
}

}  // namespace ipamacs::hw
