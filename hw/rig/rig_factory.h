#pragma once
// Builds the rig backend the rig description file asks for. The file is read once
// (model::load_rig_file) and each part takes its section of it; `[rig] backend = "<name>"`
// selects a backend registered by name (hw/rig/rig_backend_registry.h): "sim" (the default)
// is the simulated rig; "loopback" is a rig without devices on the real-time clock
// (hw/loopback_rig.h: the hardware run's loop, log thread and scheduling with nothing behind
// them). Hardware is chosen per part: an axis with `[axes.<x|y|z>] backend = "gcs"` or
// "analog", or `[daq] backend = "comedi"`, makes the "sim" backend a HardwareRig
// (hw/rig/hardware_rig.h: the configured devices, the rest simulated, on the wall clock). The
// control program only sees RigHandles.
//
//   std::unique_ptr<hw::RigBackend> rig = hw::make_rig_backend("data/rig/reference.toml", 1);

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "hw/interfaces.h"
#include "hw/rig/rig_backend_registry.h"

namespace ipamacs::hw {

class SimRig;

/// The backend, configured (hw/interfaces.h: its devices open, nothing moved, no servo
/// switched on); the caller activates it before a run and deactivates it after.
/// Throws std::runtime_error (model::RigFileError with the file location for a bad file or
/// an unknown backend name; the backend's configure() errors for an unavailable device). `seed`
/// overrides the file's [rig] seed when given; `backends` is where the name is looked up.
std::unique_ptr<RigBackend> make_rig_backend(
    const std::string& rig_file, std::optional<std::uint64_t> seed = std::nullopt,
    const RigBackendRegistry& backends = builtin_rig_backends());

/// What make_rig_backend builds, with the simulated rig's type kept where the file asks for
/// it: for the experiments, which read the simulation's ground truth (the trajectory
/// generator's commanded position, the noise-free force) that no other backend has.
///   OpenedRig rig = open_rig_backend("data/rig/wedge.toml", 1);
///   if (rig.sim) f_mn = rig.sim->rig().true_force_z_mn();   // hw/sim/sim_rig.h
struct OpenedRig {
  std::unique_ptr<RigBackend> backend;
  SimRig* sim = nullptr;  ///< backend itself when it is the simulated rig, else null
};
/// As make_rig_backend (same checks, same errors, configured).
OpenedRig open_rig_backend(const std::string& rig_file,
                           std::optional<std::uint64_t> seed = std::nullopt,
                           const RigBackendRegistry& backends = builtin_rig_backends());

}  // namespace ipamacs::hw
