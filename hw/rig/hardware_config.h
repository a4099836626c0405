#pragma once
// The hardware sections of the rig description file: which device drives each axis.
//
//   [axes.x]
//   backend = "gcs"                 # "sim" (default): the simulated stage
//   [axes.x.gcs]
//   address = "192.168.0.5:50000"   # HOST:PORT, HOST (port 50000) or a serial device path
//   baud = 115200                   # serial only
//   axis = "1"                      # the controller's axis identifier (SAI?)
//   stage = "M-111.1DG"             # CST? must say this (empty: not checked)
//   reference = "frf"               # frf | fnl | fpl: how `ipamacs run --reference` references
//   origin_mm = 12.5                # controller position of the program's 0 (default: the
//                                   # middle of TMN…TMX)
//   acceleration_mm_s2 = 200        # default profile acceleration (0: the controller's ACC?);
//                                   # position formulas and force feedback use the rig's
//                                   # [stage] formula_/force_acceleration_mm_s2 where set
//   answer_timeout_s = 0.5
//   deadman_s = 0.25                # velocity-contouring dead-man horizon (hw/gcs/gcs_axis.h)
//
//   [axes.y]
//   backend = "analog"              # our servo loop on the host, an analog amplifier
//   [axes.y.analog]
//   io = "comedi"                   # "comedi": encoder counter + AO of a comedi board;
//                                   # "model": the model's amplifier and stage in software
//   device = "/dev/comedi0"         # default: [daq] device
//   counter_subdevice = 12          # the encoder's counter (E-series GPCT1)
//   ao_subdevice = 1
//   ao_channel = 0
//   ao_range_v = 10                 # the AO range used (a bipolar range the board has)
//   servo_rate_hz = 2441.40625      # default: 1/servo_cycle_s of the stage ([axes.y.units])
//   full_scale_v = 10               # command volts of a ±100 % servo-filter output
//   output_limit_v = 10
//   following_error_limit_mm = 0.5
// The servo-filter gains and encoder resolution are the stage's ([axes.y.servo], [.encoder]):
// put the gains identified with `ipamacs fit servo` there.
//
//   [daq]                           # hw/comedi/daq_config.h: force channels, camera trigger
//   backend = "comedi"
//   device = "/dev/comedi0"         # or "double:ni-6035e": the software board, fed with the
//                                   # model's force sensor (the DAQ path without a card)
//
// Axes of one controller share one connection (same address). Mixing is allowed: axes
// without a hardware backend stay simulated, and so do the force channels and the trigger
// until a DAQ backend is configured; a rig with any hardware runs on the wall clock.
// Errors are `file:line:column: message` (model::RigFileError).
//
//   const model::RigFile rig = model::load_rig_file("data/rig/gcs_emulator.toml");
//   HardwareConfig hw = hardware_config_from(rig);

#include <array>
#include <optional>
#include <string>

#include "hw/comedi/comedi_servo_io.h"
#include "hw/comedi/daq_config.h"
#include "hw/gcs/gcs_axis.h"
#include "model/rig_toml.h"

namespace ipamacs::hw {

struct GcsAxisConfig {
  std::string address;  ///< as GcsClient::open() takes it
  int baud = 115200;
  double answer_timeout_s = 0.5;
  std::optional<double> origin_mm;  ///< unset: (TMN + TMX)/2
  GcsAxisOptions axis;              ///< axis_id, stage_name, reference_method, deadman_s, …
  std::string where;                ///< "file:line:column" of the [axes.<a>.gcs] table
};

struct AnalogAxisConfig {
  bool model_io = false;  ///< io = "model": ModelServoIo instead of a comedi board
  std::string device;     ///< comedi device (empty: the [daq] device)
  ComediServoIoConfig comedi;
  double servo_rate_hz = 0.0;  ///< 0: the stage's servo cycle
  double full_scale_v = 10.0;
  double output_limit_v = 10.0;
  double following_error_limit_mm = 0.5;
  std::string where;  ///< "file:line:column: " of the [axes.<a>.analog] table
};

struct HardwareConfig {
  std::array<std::optional<GcsAxisConfig>, 3> gcs;        ///< X, Y, Z: where backend = "gcs"
  std::array<std::optional<AnalogAxisConfig>, 3> analog;  ///< where backend = "analog"
  DaqConfig daq;                                          ///< [daq] (backend sim without it)
  bool any() const {
    for (int a = 0; a < 3; ++a) {
      if (gcs[a] || analog[a]) return true;
    }
    return daq.backend == DaqBackend::kComedi;
  }
};

/// Reads [axes.<a>] backend, [axes.<a>.gcs], [axes.<a>.analog] and [daq] of the rig file
/// already read once (model::load_rig_file: the merged table, `rig.path` in positions the
/// table lacks); the stages' rated speeds come from its model part. Throws model::RigFileError.
HardwareConfig hardware_config_from(const model::RigFile& rig);
/// The same from a merged table (model::load_rig_toml) with the speeds given
/// (`max_velocity_mm_s`, one per axis). Throws model::RigFileError.
HardwareConfig hardware_config_from(const toml::table& rig, const std::string& file,
                                    const std::array<double, 3>& max_velocity_mm_s);
/// Reads only the hardware sections of `rig_file` (load_rig_toml, then the above): for
/// tools and tests that do not need the model part.
HardwareConfig load_hardware_config(const std::string& rig_file,
                                    const std::array<double, 3>& max_velocity_mm_s);

/// X, Y, Z: true where the host of this rig reads an axis' profile as the replica of the
/// commands it sent (GcsAxis::profile_is_sent_replica(): the GCS axes). A twin of the rig
/// gives its host the same view (hw/gcs/sent_replica_axis.h, tuning's
/// ForceStepProblem::sent_replica), without connecting to anything.
std::array<bool, 3> sent_replica_axes(const HardwareConfig& config);

}  // namespace ipamacs::hw
