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
//   acceleration_mm_s2 = 200        # default profile acceleration (0: the controller's ACC?)
//   answer_timeout_s = 0.5
//   deadman_s = 0.25                # velocity-contouring dead-man horizon (hw/gcs/gcs_axis.h)
//
// Axes of one controller share one connection (same address). Mixing is allowed: axes
// without a hardware backend stay simulated, and so do the force channels and the trigger
// until a DAQ backend is configured; a rig with any hardware runs on the wall clock.
// Errors are `file:line:column: message` (model::RigFileError).
//
//   HardwareConfig hw = load_hardware_config("data/rig/gcs_emulator.toml");

#include <array>
#include <optional>
#include <string>

#include "hw/gcs/gcs_axis.h"

namespace ipamacs::hw {

struct GcsAxisConfig {
  std::string address;  ///< as GcsClient::open() takes it
  int baud = 115200;
  double answer_timeout_s = 0.5;
  std::optional<double> origin_mm;  ///< unset: (TMN + TMX)/2
  GcsAxisOptions axis;              ///< axis_id, stage_name, reference_method, deadman_s, …
  std::string where;                ///< "file:line:column" of the [axes.<a>.gcs] table
};

struct HardwareConfig {
  std::array<std::optional<GcsAxisConfig>, 3> gcs;  ///< X, Y, Z: set where backend = "gcs"
  bool any() const { return gcs[0] || gcs[1] || gcs[2]; }
};

/// Reads [axes.<a>] backend and [axes.<a>.gcs] (with [rig] base merged). The stages' rated
/// speeds come from the model part of the file (`max_velocity_mm_s`, one per axis).
/// Throws model::RigFileError.
HardwareConfig load_hardware_config(const std::string& rig_file,
                                    const std::array<double, 3>& max_velocity_mm_s);

}  // namespace ipamacs::hw
