#include "hw/rig/rig_factory.h"

#include "hw/rig/hardware_config.h"
#include "model/rig_toml.h"

namespace ipamacs::hw {

std::unique_ptr<RigBackend> make_rig_backend(const std::string& rig_file,
                                             std::optional<std::uint64_t> seed,
                                             const RigBackendRegistry& backends) {
  return open_rig_backend(rig_file, seed, backends).backend;
}

OpenedRig open_rig_backend(const std::string& rig_file, std::optional<std::uint64_t> seed,
                           const RigBackendRegistry& backends) {
  // Read once: the model part is checked first, then each hardware section from the same table.
  const model::RigFile file = model::load_rig_file(rig_file);
  model::RigParams params = file.params;
  if (seed) params.seed = *seed;
  const HardwareConfig hardware = hardware_config_from(file);
  OpenedRig opened;
  opened.backend = backends.make({file, params, hardware, &opened.sim});
  opened.backend->configure();  // opens the devices, moves nothing (hw/interfaces.h)
  return opened;
}

}  // namespace ipamacs::hw
