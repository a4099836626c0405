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

class SimRig;

/// Throws std::runtime_error (with the file location) for a bad file or an unknown or
/// unavailable backend. `seed` overrides the file's [rig] seed when given.
std::unique_ptr<RigBackend> make_rig_backend(const std::string& rig_file,
                                             std::optional<std::uint64_t> seed = std::nullopt);

/// What make_rig_backend builds, with the simulated rig's type kept where the file asks for
/// it: for the experiments, which read the simulation's ground truth (the trajectory
/// generator's commanded position, the noise-free force) that no other backend has.
///   OpenedRig rig = open_rig_backend("data/rig/wedge.toml", 1);
///   if (rig.sim) f_mn = rig.sim->rig().true_force_z_mn();   // hw/sim/sim_rig.h
struct OpenedRig {
  std::unique_ptr<RigBackend> backend;
  SimRig* sim = nullptr;  ///< backend itself when it is the simulated rig, else null
};
/// As make_rig_backend (same checks, same errors).
OpenedRig open_rig_backend(const std::string& rig_file,
                           std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace ipamacs::hw
