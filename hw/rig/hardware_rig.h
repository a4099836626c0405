#pragma once
// A rig with real devices behind some of its parts, on the wall clock: the axes whose rig
// file section says backend = "gcs" are PI GCS controller axes (hw/gcs), those with backend =
// "analog" run our servo loop on the host in a real-time thread (hw/analog) through a comedi
// board's encoder counter and AO (or the model stage, io = "model"); with [daq] backend =
// "comedi" the force channels and the camera trigger are a comedi board's (hw/comedi).
// Everything else is the simulated rig (hw/sim) advanced to wall time at every period, so a
// user can put one part on hardware and keep the rest simulated. The control program sees
// RigHandles only.
//
// The software board (device = "double:ni-6035e") gets its analog inputs from the simulated
// rig's force sensor, sample by sample, and its time from the wall clock: the DAQ code path
// (buffered command, 16-bit conversion, saturation, pulse train) with the model's forces.
// Where the model's sensor is used (simulated force channels or the software board), the
// hardware axes are ShadowedAxis: their commands also drive the model's stages, at the instant
// they reach the hardware and corrected onto its measured position, so the model's contact
// environment sees the stage where the hardware is.
// The force acquisition starts at the first read (the controller's tare at the start of the
// run), after the amplifier-reset pulse where one is wired, so a long referencing does not
// overflow the card's buffer.
//
// Frames: the control program's axis frame has 0 at the stage's origin (the rig file's
// origin_mm in the controller's frame; by default the middle of TMN…TMX), and its travel
// is the controller's TMN…TMX intersected with the rig file's soft limits ±travel_mm/2
// around the origin. Out-of-range patterns are therefore refused by check_program() before
// anything moves, against the tighter of the two.
//
// Lifecycle (hw/interfaces.h): nothing is opened on construction. configure() connects,
// checks every axis and stage (SAI?, CST?) and board, and reads travel and state, moving
// nothing. readiness_problems() lists servo-off or unreferenced axes and stopped or faulted
// servo loops; activate(true) starts the host servo loops, switches servos on and references
// (Z first, then Y, then X, so the tip is lifted before the stage under it moves), which
// `ipamacs run --reference` asks for; activate(false) does the same without referencing (the
// CLI calls it only on a ready rig, where it changes nothing). deactivate() stops the host
// servo loops (output safe off); the GCS controllers keep their servo on, holding position.
//
//   const model::RigFile file = model::load_rig_file(path);
//   HardwareRig rig(file.params, hardware_config_from(file));
//   rig.configure();
//   for (auto& p : rig.readiness_problems()) std::puts(p.c_str());

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hw/analog/analog_axis.h"
#include "hw/comedi/comedi_camera_trigger.h"
#include "hw/comedi/comedi_force_channels.h"
#include "hw/comedi/locked_device.h"
#include "hw/comedi/testing/eseries_double.h"
#include "hw/forwarding_axis.h"
#include "hw/gcs/gcs_axis.h"
#include "hw/interfaces.h"
#include "hw/realtime_clock.h"
#include "hw/rig/hardware_config.h"
#include "hw/sim/sim_rig.h"
#include "model/rig.h"

namespace ipamacs::hw {

/// A MotionAxis in the control program's frame: positions shifted by `origin_mm`, travel
/// limited to `limits` (already in the program's frame).
class FramedAxis final : public ForwardingAxis {
 public:
  FramedAxis(MotionAxis& inner, double origin_mm, TravelLimits limits)
      : ForwardingAxis(inner), origin_mm_(origin_mm), limits_(limits) {}
  void move_to(double target_mm, double v, double a, double d) override {
    ForwardingAxis::move_to(target_mm + origin_mm_, v, a, d);
  }
  double position_mm() const override { return ForwardingAxis::position_mm() - origin_mm_; }
  TravelLimits travel_limits() const override { return limits_; }
  double origin_mm() const { return origin_mm_; }

 private:
  double origin_mm_;
  TravelLimits limits_;
};

/// A hardware axis whose motion commands also go to the simulated rig's stage of the same
/// axis (its shadow), so the simulated parts — the model's force sensor and its contact
/// environment — see the stage where the hardware is: with the force channels simulated or on
/// the software board, a force-feedback pattern meets the model's wedge at the shadow's
/// position. Readings come from the hardware; the shadow's own limits or errors are ignored
/// (it must never stop a hardware run).
///
/// Timing: a command acts on the hardware when it is sent (plus its transmission), i.e. at
/// the wall time of the call: the period's deadline plus the loop's wake-up lateness L plus
/// the work before it. The model stands at the deadline (the clock advances it there in its
/// wait), so before each command it is advanced to `wall`'s now and the shadow gets the
/// command at the same instant as the hardware. (Commanded at the deadline, it would act L
/// early, and every change of speed Δv would leave it Δv·L off the hardware for good: 10 mm/s
/// of force-feedback approach stopped at the surface with L = 5 ms, 0.05 mm.)
///
/// What remains is the hardware's own delay in taking a command up (transmission, a real
/// controller's command cycle, the emulator's thread when the host is busy), which again
/// leaves Δv·delay behind at each change of speed. So the shadow is also servoed onto the
/// measured position: position_mm() records e = shadow − hardware at the instant of the
/// reading (the model advanced to it), and each set_velocity(v) gives the shadow
/// v − e/kShadowTau_s (within its velocity limit): an offset decays with kShadowTau_s, many
/// periods, so the correction stays a small, smooth part of the shadow's motion. move_to()
/// needs none: both end at the same target.
class ShadowedAxis final : public ForwardingAxis {
 public:
  static constexpr double kShadowTau_s = 0.1;
  /// `model` is the simulated rig's clock (wait_until advances the model), `wall` the run's
  /// real-time clock, in the same time base; both must outlive this object.
  ShadowedAxis(MotionAxis& hardware, MotionAxis& shadow, Clock& model, Clock& wall)
      : ForwardingAxis(hardware), shadow_(shadow), model_(model), wall_(wall) {}
  void move_to(double target_mm, double v, double a, double d) override;
  void set_velocity(double v, double a, double d) override;
  void stop(double d) override;
  /// The hardware's position; also measures the shadow's offset from it (see above).
  double position_mm() const override;
  /// Shadow − hardware at the last position_mm() [mm] (0 before the first).
  double shadow_offset_mm() const { return offset_mm_; }

 private:
  MotionAxis& shadow_;
  Clock& model_;
  Clock& wall_;
  mutable double offset_mm_ = 0.0;
};

class HardwareRig final : public RigBackend {
 public:
  /// Keeps the configuration; opens nothing (configure() does).
  HardwareRig(const model::RigParams& params, const HardwareConfig& config);
  ~HardwareRig() override;
  RigHandles handles() override;
  const char* name() const override { return name_.c_str(); }
  bool real_time() const override { return true; }
  std::vector<std::string> readiness_problems() override;
  std::string describe() override;
  std::vector<std::string> notices() const override { return notices_; }

  /// The GCS axis of program axis `a` (0 X … 2 Z), or null when that axis is simulated.
  GcsAxis* gcs_axis(int a) { return gcs_[a].get(); }
  SimRig& simulated() { return sim_; }

 private:
  /// Connects to every configured controller and board. Throws std::runtime_error naming the
  /// rig file's section for anything that does not answer or does not match; DeviceInUseError
  /// (hw/device_lock.h, a std::runtime_error) with the section when another ipamacs holds a
  /// controller or board, before anything was sent to it.
  void on_configure() override;
  void on_activate(bool reference, const std::atomic<int>* stop) override;
  void on_deactivate() noexcept override;

  // Starts the comedi force acquisition at its first read (see the header comment).
  struct LazyForce final : ForceChannels {
    ComediForceChannels* force = nullptr;
    HardwareRig* rig = nullptr;
    bool started = false;
    std::size_t read(VoltageSample* out, std::size_t max) override;
    double sample_rate_hz() const override { return force->sample_rate_hz(); }
    bool has_channel(int axis) const override { return force->has_channel(axis); }
  };
  void after_wait();
  void advance_board_to(double t_s);
  /// The simulated parts and the software board to wall time now (outside a wait).
  void catch_up();
  void sync_shadows(bool wait);
  double feed_volts(int channel, double t_s) const;
  /// Opens (once) and returns the board `name`; throws std::runtime_error naming it.
  ComediDevice& comedi_device(const std::string& name);
  std::string axis_label(int a) const;

  SimRig sim_;
  HardwareConfig config_;
  model::RigParams params_;
  std::map<std::string, std::shared_ptr<GcsClient>> controllers_;  // by address
  std::array<std::unique_ptr<GcsAxis>, 3> gcs_;
  std::array<std::unique_ptr<FramedAxis>, 3> framed_;
  // comedi boards by device name, shared by the DAQ and the analog axes (thread-safe).
  std::map<std::string, std::unique_ptr<LockedComediDevice>> boards_;
  ESeriesDouble* double_ = nullptr;  // the software board, if one is used
  bool feeding_ = false;             // the force channels are on it: fed from sim_'s sensor
  LockedComediDevice* double_locked_ = nullptr;
  std::unique_ptr<ComediForceChannels> force_;
  std::string force_start_;  // the start-up report of the check at construction
  LazyForce lazy_force_;
  std::unique_ptr<ComediCameraTrigger> camera_;
  std::array<VoltageSample, 4096> feed_{};  // the simulated sensor's latest samples (ring)
  std::size_t feed_count_ = 0;
  std::array<std::unique_ptr<ServoIo>, 3> analog_io_;
  std::array<std::unique_ptr<AnalogAxis>, 3> analog_;
  std::array<std::unique_ptr<ShadowedAxis>, 3> shadowed_;  // where the sensor is the model's
  std::array<TravelLimits, 3> soft_limits_{};
  WallClock clock_;
  std::string name_;
  std::vector<std::string> notices_;  // found and corrected on connecting
};

}  // namespace ipamacs::hw
