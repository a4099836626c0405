#include "hw/rig/rig_factory.h"

#include <stdexcept>

#include "hw/loopback_rig.h"
#include "hw/rig/hardware_config.h"
#include "hw/rig/hardware_rig.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_file.h"

namespace ipamacs::hw {

std::unique_ptr<RigBackend> make_rig_backend(const std::string& rig_file,
                                             std::optional<std::uint64_t> seed) {
  return open_rig_backend(rig_file, seed).backend;
}

OpenedRig open_rig_backend(const std::string& rig_file, std::optional<std::uint64_t> seed) {
  model::RigParams params = model::load_rig_params(rig_file);  // validates the whole file
  if (seed) params.seed = *seed;
  const std::array<double, 3> speeds{params.stages[0].max_velocity_mm_s,
                                     params.stages[1].max_velocity_mm_s,
                                     params.stages[2].max_velocity_mm_s};
  const HardwareConfig hardware = load_hardware_config(rig_file, speeds);
  if (params.backend == "loopback") {
    if (hardware.any()) {
      throw std::runtime_error(rig_file + ": [rig] backend = \"loopback\" has no devices; "
                               "remove the [axes.<a>] backend = \"gcs\" entries or the loopback");
    }
    return {std::make_unique<LoopbackRig>(), nullptr};
  }
  if (params.backend != "sim") {
    throw std::runtime_error(rig_file + ": [rig] backend = \"" + params.backend +
                             "\" is not known (expected \"sim\" or \"loopback\"; hardware is "
                             "chosen per part: [axes.<x|y|z>] backend = \"gcs\")");
  }
  if (hardware.any()) return {std::make_unique<HardwareRig>(params, hardware), nullptr};
  auto sim = std::make_unique<SimRig>(params);
  SimRig* typed = sim.get();
  return {std::move(sim), typed};
}

}  // namespace ipamacs::hw
