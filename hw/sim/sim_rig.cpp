#include "hw/sim/sim_rig.h"

#include <algorithm>

namespace ipamacs::hw {
namespace {
model::Axis axis_of(int index) { return static_cast<model::Axis>(index); }
}  // namespace

class SimRig::Axis final : public MotionAxis {
 public:
  Axis(model::Rig& rig, int index) : rig_(rig), index_(index) {}
  void move_to(double target_mm, double v, double a, double d) override {
    rig_.move_to(axis_of(index_), target_mm, v, a, d);
  }
  void set_velocity(double v, double a, double d) override {
    rig_.set_velocity(axis_of(index_), v, a, d);
  }
  void stop(double d) override { rig_.stop(axis_of(index_), d); }
  double position_mm() const override { return stage().actual_position_mm(); }
  double velocity_mm_s() const override { return stage().commanded_velocity_mm_s(); }
  TravelLimits travel_limits() const override {
    const double half = 0.5 * stage().params().travel_mm;
    return {-half, half};
  }
  double max_velocity_mm_s() const override { return stage().params().max_velocity_mm_s; }
  double acceleration_mm_s2() const override { return stage().params().acceleration_mm_s2; }
  double mode_acceleration_mm_s2(MotionMode mode) const override {
    const model::StageParams& p = stage().params();
    switch (mode) {
      case MotionMode::kFormula:
        return p.formula_acceleration();
      case MotionMode::kForce:
        return p.force_acceleration();
      default:
        return p.acceleration_mm_s2;
    }
  }
  double following_error_mm() const override {
    return static_cast<double>(stage().following_error_counts()) / stage().params().counts_per_mm();
  }
  /// The PMD trajectory generator's commanded position (exact: the replica is the chip's).
  double profile_position_mm() const override { return stage().commanded_position_mm(); }
  double encoder_resolution_mm() const override { return 1.0 / stage().params().counts_per_mm(); }

 private:
  const model::Stage& stage() const { return rig_.stage(axis_of(index_)); }
  model::Rig& rig_;
  int index_;
};

class SimRig::Force final : public ForceChannels {
 public:
  explicit Force(model::Rig& rig) : rig_(rig), buffer_(4096) {}
  std::size_t read(VoltageSample* out, std::size_t max) override {
    std::size_t total = 0;
    while (total < max) {
      const std::size_t want = std::min(max - total, buffer_.size());
      const std::size_t n = rig_.read_samples(buffer_.data(), want);
      for (std::size_t k = 0; k < n; ++k) {
        const model::ForceSample& s = buffer_[k];
        VoltageSample& v = out[total + k];
        v.time_s = s.time_s;
        v.volts = {s.volts_x, s.volts_z};
        v.saturated = {s.saturated_x, s.saturated_z};
      }
      total += n;
      if (n < want) break;
    }
    return total;
  }
  double sample_rate_hz() const override { return rig_.params().sensor.sample_rate_hz; }
  bool has_channel(int axis) const override { return axis == 0 || axis == 2; }

 private:
  model::Rig& rig_;
  std::vector<model::ForceSample> buffer_;
};

class SimRig::Camera final : public CameraTrigger {
 public:
  explicit Camera(model::Rig& rig) : rig_(rig) {}
  void start(double rate_hz, double duration_s) override {
    rig_.start_trigger(rate_hz, duration_s);
  }
  void stop() override { rig_.stop_trigger(); }
  std::size_t read_edges(double* out, std::size_t max) override {
    return rig_.read_trigger_edges(out, max);
  }

 private:
  model::Rig& rig_;
};

class SimRig::SimClock final : public Clock {
 public:
  explicit SimClock(model::Rig& rig) : rig_(rig) {}
  double now_s() override { return rig_.time_s(); }
  void wait_until(double t_s) override { rig_.advance_to(t_s); }

 private:
  model::Rig& rig_;
};

SimRig::SimRig(const model::RigParams& params) : rig_(std::make_unique<model::Rig>(params)) {
  for (int a = 0; a < 3; ++a) axes_[a] = std::make_unique<Axis>(*rig_, a);
  force_ = std::make_unique<Force>(*rig_);
  camera_ = std::make_unique<Camera>(*rig_);
  clock_ = std::make_unique<SimClock>(*rig_);
}

SimRig::~SimRig() = default;

RigHandles SimRig::handles() {
  RigHandles h;
  for (int a = 0; a < 3; ++a) h.axes[a] = axes_[a].get();
  h.force = force_.get();
  h.camera = camera_.get();
  h.clock = clock_.get();
  return h;
}

}  // namespace ipamacs::hw
