#pragma once
// Builds the rig backend the rig description file asks for: `[rig] backend = "sim"`
// (the default) is the simulated rig; "loopback" is a rig without devices on the
// real-time clock (hw/loopback_rig.h: the hardware run's loop, log thread and
// scheduling with nothing behind them). Hardware is chosen per part: an axis with
// `[axes.<x|y|z>] backend = "gcs"` is a PI GCS controller axis, and then the rig is a
// HardwareRig (hw/rig/hardware_rig.h: the configured devices, the rest simulated, on the
// wall clock). The control program only sees RigHandles.
//
//   std::unique_ptr<hw::RigBackend> rig = hw::make_rig_backend("data/rig/reference.toml", 1);

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "hw/interfaces.h"

namespace ipamacs::hw {

/// Throws std::runtime_error (with the file location) for a bad file or an unknown or
/// unavailable backend. `seed` overrides the file's [rig] seed when given.
std::unique_ptr<RigBackend> make_rig_backend(const std::string& rig_file,
                                             std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace ipamacs::hw
