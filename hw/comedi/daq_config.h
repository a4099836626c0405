#pragma once
// The [daq] section of the rig description file: which DAQ card drives the force channels
// and the camera trigger, and how. Without [daq] (or with backend = "sim") both stay
// simulated.
//
//   [daq]
//   backend = "comedi"          # "sim" (default) | "comedi"
//   device = "/dev/comedi0"     # a comedi node, or "double:ni-6035e" (the software PCI-6035E)
//   ai_subdevice = 0
//   rate_hz = 1000              # force samples per second and channel
//   tare_samples = 100
//   [daq.force.x]               # lateral channel
//   channel = 0
//   range_v = 10                # a bipolar range the board offers: ±range_v
//   aref = "diff"               # "ground" | "common" | "diff" | "other"
//   [daq.force.z]               # normal channel (default channel 1)
//   channel = 1
//   [daq.camera]
//   counter_subdevice = 11      # GPCT0
//   duty = 0.5
//   [daq.amp_reset]             # optional: the amplifiers' reset line
//   dio_subdevice = 2
//   line = 0
//   pulse_ms = 10
//
// Errors (unknown key, wrong type, bad value) throw model::RigFileError whose what() starts
// with the value's "file:line:column: " and says what was expected.
//
//   const model::RigFile rig = model::load_rig_file(path);  // the file, read once
//   DaqConfig daq = parse_daq_config(rig.table, rig.path);
//   std::unique_ptr<ComediDevice> card = open_daq_device(daq.force.device);

#include <toml++/toml.h>

#include <memory>
#include <string>

#include "hw/comedi/comedi_camera_trigger.h"
#include "hw/comedi/comedi_device.h"
#include "hw/comedi/comedi_force_channels.h"

namespace ipamacs::hw {

enum class DaqBackend { kSim, kComedi };

struct DaqConfig {
  DaqBackend backend = DaqBackend::kSim;
  ComediForceConfig force;    ///< device, ai_subdevice, rate, tare, channels, amp_reset
  ComediCameraConfig camera;  ///< counter_subdevice, duty
  std::string where;          ///< "file:line:column: " of [daq] (empty without it)
};

/// Reads [daq] of the merged rig table (model::RigFile::table, model::load_rig_toml); `file`
/// names it where the table's nodes carry no source. Throws model::RigFileError.
DaqConfig parse_daq_config(const toml::table& rig, const std::string& file);
/// load_rig_toml(path) then parse_daq_config: reads the file itself, for tools and tests that
/// need only [daq] (the rig factory hands over the table it already read instead).
DaqConfig load_daq_config(const std::string& rig_file);

/// The name under which the software PCI-6035E opens.
inline constexpr const char* kESeriesDoubleName = "double:ni-6035e";
/// "double:ni-6035e" → an ESeriesDouble; anything else → open_comedi_device(name).
std::unique_ptr<ComediDevice> open_daq_device(const std::string& name);

/// The board and its subdevices (index, type, channels, maxdata, ranges, flags such as
/// cmd-read), for `ipamacs hw-info`.
std::string describe_device(ComediDevice& device);

}  // namespace ipamacs::hw
