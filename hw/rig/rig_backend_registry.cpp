#include "hw/rig/rig_backend_registry.h"

#include <algorithm>
#include <stdexcept>

#include "hw/loopback_rig.h"
#include "hw/rig/hardware_config.h"
#include "hw/rig/hardware_rig.h"
#include "hw/sim/sim_rig.h"
#include "model/rig_toml.h"

namespace ipamacs::hw {

void RigBackendRegistry::add(std::string name, RigBackendFactory factory) {
  if (name.empty()) throw std::invalid_argument("a rig backend needs a name");
  if (contains(name)) {
    throw std::invalid_argument("rig backend \"" + name + "\" is already registered");
  }
  factories_.emplace_back(std::move(name), std::move(factory));
}

bool RigBackendRegistry::contains(const std::string& name) const {
  return std::any_of(factories_.begin(), factories_.end(),
                     [&](const auto& f) { return f.first == name; });
}

std::vector<std::string> RigBackendRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& f : factories_) out.push_back(f.first);
  return out;
}

std::unique_ptr<RigBackend> RigBackendRegistry::make(const RigBackendRequest& request) const {
  const std::string& name = request.params.backend;
  for (const auto& [n, factory] : factories_) {
    if (n == name) return factory(request);
  }
  std::string expected;  // "sim" or "loopback"; "a", "b" or "c"
  for (std::size_t k = 0; k < factories_.size(); ++k) {
    if (k > 0) expected += k + 1 == factories_.size() ? " or " : ", ";
    expected += "\"" + factories_[k].first + "\"";
  }
  const toml::node* key = request.file.table.at_path("rig.backend").node();
  const std::string at =
      key ? model::rig_file_where(*key, request.file.path) : request.file.path + ": ";
  throw model::RigFileError(at + "[rig] backend = \"" + name + "\" is not known (expected " +
                            expected +
                            "; hardware is chosen per part: [axes.<x|y|z>] backend = \"gcs\")");
}

void register_builtin_backends(RigBackendRegistry& registry) {
  registry.add("sim", [](const RigBackendRequest& r) -> std::unique_ptr<RigBackend> {
    if (r.hardware.any()) return std::make_unique<HardwareRig>(r.params, r.hardware);
    auto sim = std::make_unique<SimRig>(r.params);
    if (r.sim_out) *r.sim_out = sim.get();
    return sim;
  });
  registry.add("loopback", [](const RigBackendRequest& r) -> std::unique_ptr<RigBackend> {
    if (r.hardware.any()) {
      throw std::runtime_error(r.file.path +
                               ": [rig] backend = \"loopback\" has no devices; "
                               "remove the [axes.<a>] backend = \"gcs\" entries or the loopback");
    }
    return std::make_unique<LoopbackRig>();
  });
}

const RigBackendRegistry& builtin_rig_backends() {
  static const RigBackendRegistry registry = [] {
    RigBackendRegistry r;
    register_builtin_backends(r);
    return r;
  }();
  return registry;
}

}  // namespace ipamacs::hw
