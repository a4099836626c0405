#pragma once
// A minimal scripted rig behind the hardware boundary, for tests and benchmarks of the
// control program without the physics: ideal axes that integrate the commanded
// velocity (instant velocity changes, exact stop at a move's target), a force channel
// that returns a settable constant voltage at 1 kHz, a trigger that records nothing,
// and a clock that counts. Running the same ControlProgram on it and on hw/sim proves
// that the controller knows only the interfaces.
//
//   hw::testing::ScriptedRig rig;
//   controller::ControlProgram program(patterns, calibration, options, rig.handles());

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "hw/interfaces.h"

namespace ipamacs::hw::testing {

class ScriptedRig final : public RigBackend {
 public:
  struct Axis final : MotionAxis {
    double x = 0, v = 0, target = 0;
    bool moving_to = false;
    void move_to(double t, double vel, double, double) override {
      target = t;
      v = t > x ? vel : -vel;
      moving_to = true;
    }
    void set_velocity(double vel, double, double) override {
      v = vel;
      moving_to = false;
    }
    void stop(double) override { v = 0; }
    double position_mm() const override { return x; }
    double velocity_mm_s() const override { return v; }
    TravelLimits travel_limits() const override { return {}; }
    double max_velocity_mm_s() const override { return 15; }
    double acceleration_mm_s2() const override { return 1e9; }  // ideal: instant velocity
    void advance(double dt) {
      x += v * dt;
      if (moving_to && (v > 0 ? x >= target : x <= target)) {
        x = target;
        v = 0;
      }
    }
  };
  struct Force final : ForceChannels {
    double t = 0;
    std::size_t read(VoltageSample* out, std::size_t max) override {
      if (max == 0 || pending == 0) return 0;
      const std::size_t n = std::min(max, pending);
      for (std::size_t k = 0; k < n; ++k) out[k] = {t, {volts_x, volts_z}, {false, false}};
      pending -= n;
      return n;
    }
    double sample_rate_hz() const override { return 1000; }
    bool has_channel(int axis) const override { return axis != 1; }
    std::size_t pending = 0;
    double volts_x = 0.0, volts_z = -0.2431006;  ///< what every sample reads
  };
  struct Camera final : CameraTrigger {
    void start(double, double) override {}
    void stop() override {}
    std::size_t read_edges(double*, std::size_t) override { return 0; }
  };
  struct Clock final : hw::Clock {
    ScriptedRig* rig = nullptr;
    double t = 0;
    double now_s() override { return t; }
    void wait_until(double t_s) override {
      if (t_s > t) {
        for (Axis& a : rig->axes) a.advance(t_s - t);
        rig->force.pending += static_cast<std::size_t>(std::lround((t_s - t) * 1000));
        t = t_s;
      }
    }
  };
  ScriptedRig() { clock.rig = this; }
  ScriptedRig(const ScriptedRig&) = delete;  // the clock points at its rig
  ScriptedRig& operator=(const ScriptedRig&) = delete;
  const char* name() const override { return "scripted rig"; }
  /// The lifecycle steps taken, in order: "configure", "activate" / "activate reference",
  /// "deactivate" (the lifecycle tests read it).
  std::vector<std::string> lifecycle;
  /// Set: the next activate() throws std::runtime_error with this text (and clears it).
  std::string activate_error;
  RigHandles handles() override {
    RigHandles h;
    for (int a = 0; a < 3; ++a) h.axes[a] = &axes[a];
    h.force = &force;
    h.camera = &camera;
    h.clock = &clock;
    return h;
  }

 protected:
  void on_configure() override { lifecycle.push_back("configure"); }
  void on_activate(bool reference, const std::atomic<int>*) override {
    if (!activate_error.empty()) {
      const std::string e = activate_error;
      activate_error.clear();
      throw std::runtime_error(e);
    }
    lifecycle.push_back(reference ? "activate reference" : "activate");
  }
  void on_deactivate() noexcept override { lifecycle.push_back("deactivate"); }

 public:
  std::array<Axis, 3> axes;
  Force force;
  Camera camera;
  Clock clock;
};

}  // namespace ipamacs::hw::testing
