#pragma once
// A rig with nothing behind it, on the real-time clock: ideal axes that integrate the
// commanded velocity and a force channel that reads a constant voltage at 1 kHz (the
// scripted rig of hw/testing), advanced to wall time at every period. The control
// program's loop runs on it exactly as on hardware, minus the devices — what
// `ipamacs rt-check` measures.
//
//   LoopbackRig rig;
//   controller::ControlProgram program(patterns, std::nullopt, options, rig.handles());

#include "hw/interfaces.h"
#include "hw/realtime_clock.h"
#include "hw/testing/scripted_rig.h"

namespace ipamacs::hw {

class LoopbackRig final : public RigBackend {
 public:
  LoopbackRig() { clock_.set_follower(&scripted_.clock); }  // ideal devices follow wall time
  RigHandles handles() override {
    RigHandles h = scripted_.handles();
    h.clock = &clock_;
    return h;
  }
  const char* name() const override { return "loopback rig (no devices, real-time clock)"; }
  bool real_time() const override { return true; }

 private:
  testing::ScriptedRig scripted_;
  WallClock clock_;
};

}  // namespace ipamacs::hw
