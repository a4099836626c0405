#include "hw/sim/rig_factory.h"

#include <stdexcept>

#include "hw/loopback_rig.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_file.h"

namespace ipamacs::hw {

std::unique_ptr<RigBackend> make_rig_backend(const std::string& rig_file,
                                             std::optional<std::uint64_t> seed) {
  model::RigParams params = model::load_rig_params(rig_file);  // validates the whole file
  if (seed) params.seed = *seed;
  if (params.backend == "sim") return std::make_unique<SimRig>(params);
  if (params.backend == "loopback") return std::make_unique<LoopbackRig>();
  throw std::runtime_error(rig_file + ": [rig] backend = \"" + params.backend +
                           "\" is not available in this build (known: \"sim\", \"loopback\")");
}

}  // namespace ipamacs::hw
