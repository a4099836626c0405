#pragma once
// The simulated rig behind the hardware boundary: model::Rig (three stages, force
// sensor, environment, DAQ, camera) exposed as MotionAxis / ForceChannels /
// CameraTrigger / Clock. The clock is simulated: wait_until(t) advances the model to
// t, so a run is deterministic and as fast as the model allows.
//
//   SimRig sim(model::load_rig_params("data/rig/reference.toml"));
//   hw::RigHandles h = sim.handles();

#include <array>
#include <memory>

#include "hw/interfaces.h"
#include "model/rig.h"

namespace ipamacs::hw {

class SimRig final : public RigBackend {
 public:
  explicit SimRig(const model::RigParams& params);
  ~SimRig() override;
  RigHandles handles() override;
  const char* name() const override { return "simulated rig"; }
  /// The model, for ground truth in tests and plots.
  const model::Rig& rig() const { return *rig_; }
  model::Rig& rig() { return *rig_; }

 private:
  class Axis;
  class Force;
  class Camera;
  class SimClock;
  std::unique_ptr<model::Rig> rig_;
  std::array<std::unique_ptr<Axis>, 3> axes_;
  std::unique_ptr<Force> force_;
  std::unique_ptr<Camera> camera_;
  std::unique_ptr<SimClock> clock_;
};

}  // namespace ipamacs::hw
