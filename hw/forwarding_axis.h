#pragma once
// A MotionAxis that passes every call to another one: the base of instruments and
// test wrappers that watch or alter a few calls (override those) and leave the rest.
//
//   class Tap final : public hw::ForwardingAxis {
//     using ForwardingAxis::ForwardingAxis;
//     void set_velocity(double v, double a, double d) override { ...; inner().set_velocity(v, a,
//     d); }
//   };

#include "hw/interfaces.h"

namespace ipamacs::hw {

class ForwardingAxis : public MotionAxis {
 public:
  explicit ForwardingAxis(MotionAxis& inner) : inner_(inner) {}
  void move_to(double target_mm, double v, double a, double d) override {
    inner_.move_to(target_mm, v, a, d);
  }
  void set_velocity(double v, double a, double d) override { inner_.set_velocity(v, a, d); }
  void stop(double d) override { inner_.stop(d); }
  double position_mm() const override { return inner_.position_mm(); }
  double velocity_mm_s() const override { return inner_.velocity_mm_s(); }
  TravelLimits travel_limits() const override { return inner_.travel_limits(); }
  double max_velocity_mm_s() const override { return inner_.max_velocity_mm_s(); }
  double acceleration_mm_s2() const override { return inner_.acceleration_mm_s2(); }
  double mode_acceleration_mm_s2(MotionMode mode) const override {
    return inner_.mode_acceleration_mm_s2(mode);
  }
  double following_error_mm() const override { return inner_.following_error_mm(); }
  double profile_position_mm() const override { return inner_.profile_position_mm(); }
  bool profile_is_sent_replica() const override { return inner_.profile_is_sent_replica(); }
  double encoder_resolution_mm() const override { return inner_.encoder_resolution_mm(); }

 protected:
  MotionAxis& inner() { return inner_; }
  const MotionAxis& inner() const { return inner_; }

 private:
  MotionAxis& inner_;
};

}  // namespace ipamacs::hw
