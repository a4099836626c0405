#pragma once
// A simulated rig paced at wall-clock speed (`ipamacs run --realtime`): the wrapped backend's
// devices, on a WallClock (hw/realtime_clock.h) whose follower is the backend's own clock, so
// each period sleeps to its deadline and the simulation then catches up to it. The run then
// takes as long as the patterns last and is timed like a hardware run (real_time(): the
// threaded log writer, real-time scheduling where allowed, wake-up lateness in the summary),
// which is what rehearsing a protocol in the live view needs. Lifecycle calls go to the
// wrapped backend.
//
//   auto rig = std::make_unique<PacedRig>(hw::make_rig_backend("data/rig/reference.toml"));

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "hw/interfaces.h"
#include "hw/realtime_clock.h"

namespace ipamacs::hw {

class PacedRig final : public RigBackend {
 public:
  explicit PacedRig(std::unique_ptr<RigBackend> inner)
      : inner_(std::move(inner)),
        name_(std::string(inner_->name()) + ", paced at wall-clock speed") {}
  RigHandles handles() override {
    RigHandles h = inner_->handles();
    clock_.set_follower(h.clock);
    h.clock = &clock_;
    return h;
  }
  const char* name() const override { return name_.c_str(); }
  bool real_time() const override { return true; }
  std::vector<std::string> readiness_problems() override { return inner_->readiness_problems(); }
  std::string describe() override { return inner_->describe(); }
  std::vector<std::string> notices() const override { return inner_->notices(); }
  RigBackend& inner() { return *inner_; }

 protected:
  void on_configure() override { inner_->configure(); }
  void on_activate(bool reference, const std::atomic<int>* stop) override {
    inner_->activate(reference, stop);
  }
  void on_deactivate() noexcept override { inner_->deactivate(); }

 private:
  std::unique_ptr<RigBackend> inner_;
  std::string name_;
  WallClock clock_;
};

}  // namespace ipamacs::hw
