#pragma once
// Rig backends by name: the rig file's `[rig] backend = "<name>"` selects one of the factories
// registered here (hw/rig/rig_factory.h builds through it). A factory gets the rig file read
// once (model::RigFile: the merged table and its model part, the seed applied) and its
// hardware sections (HardwareConfig), and returns an unconfigured backend; make_rig_backend()
// then configures it (hw/interfaces.h, the lifecycle).
//
// Registration is explicit, from one place: register_builtin_backends() adds this build's
// backends ("sim", "loopback"), and builtin_rig_backends() is the registry holding them. No
// static-initialisation registration, which a static library would drop with its unused object
// files. A program with a backend of its own copies the built-in registry and adds to it:
//
//   hw::RigBackendRegistry backends = hw::builtin_rig_backends();
//   backends.add("bench", [](const hw::RigBackendRequest& r) { return make_bench_rig(r); });
//   auto rig = hw::make_rig_backend("bench.toml", std::nullopt, backends);
//
// An unknown name is a located model::RigFileError listing the registered names:
//   rig.toml:3:11: [rig] backend = "gcs" is not known (expected "sim" or "loopback"; hardware
//   is chosen per part: [axes.<x|y|z>] backend = "gcs")

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "hw/interfaces.h"

// Declared only: a factory includes model/rig_toml.h and hw/rig/hardware_config.h itself, so
// that the users of make_rig_backend() do not compile toml++.
namespace ipamacs::model {
struct RigFile;
struct RigParams;
}  // namespace ipamacs::model

namespace ipamacs::hw {

class SimRig;

struct HardwareConfig;

/// What a backend factory is built from; every reference outlives the call only.
struct RigBackendRequest {
  const model::RigFile& file;      ///< the rig file, read once (table and model part)
  const model::RigParams& params;  ///< file.params with the caller's seed applied
  const HardwareConfig& hardware;  ///< its hardware sections ([axes.<a>] backend, [daq])
  /// Where a factory that builds the plain simulated rig leaves its typed pointer (may be
  /// null): open_rig_backend's OpenedRig::sim, for the experiments' ground truth.
  SimRig** sim_out = nullptr;
};

/// Builds an unconfigured backend; throws std::runtime_error (with the rig file's location
/// where it has one) when the file asks for something this backend cannot be.
using RigBackendFactory = std::function<std::unique_ptr<RigBackend>(const RigBackendRequest&)>;

class RigBackendRegistry {
 public:
  /// Registers `name`. Throws std::invalid_argument for an empty or already registered name.
  void add(std::string name, RigBackendFactory factory);
  bool contains(const std::string& name) const;
  /// The registered names, in registration order.
  std::vector<std::string> names() const;
  /// The backend the rig file's `[rig] backend` names ("sim" when it names none), built by its
  /// factory. Throws model::RigFileError at the key's location for an unknown name (above).
  std::unique_ptr<RigBackend> make(const RigBackendRequest& request) const;

 private:
  std::vector<std::pair<std::string, RigBackendFactory>> factories_;
};

/// Adds this build's backends: "sim" (the simulated rig; with any hardware part configured,
/// the HardwareRig of hw/rig/hardware_rig.h) and "loopback" (hw/loopback_rig.h; refused with
/// hardware parts).
void register_builtin_backends(RigBackendRegistry& registry);
/// The registry of register_builtin_backends(), built on first use (thread-safe).
const RigBackendRegistry& builtin_rig_backends();

}  // namespace ipamacs::hw
