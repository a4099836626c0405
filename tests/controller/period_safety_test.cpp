// The safety step of a control-program period alone (controller/period_safety.h): from
// hand-made readings, whether the run stops and with which reason, checked in the order the
// header gives.
#include "controller/period_safety.h"

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <limits>
#include <string>

#include "hw/forwarding_axis.h"
#include "hw/testing/scripted_rig.h"

namespace ipamacs::controller {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// An ideal axis with a settable following error.
class LaggingAxis final : public hw::ForwardingAxis {
 public:
  explicit LaggingAxis(hw::MotionAxis& inner) : ForwardingAxis(inner) {}
  double following_error_mm() const override {
    ++reads;
    return error_mm;
  }
  double error_mm = 0.0;
  mutable int reads = 0;
};

class PeriodSafety : public ::testing::Test {
 protected:
  PeriodSafety() : x_(rig_.axes[0]), y_(rig_.axes[1]), z_(rig_.axes[2]) { axes_ = {&x_, &y_, &z_}; }
  // Forces within limits on both calibrated channels, nothing else wrong.
  static PeriodSafetyInput calm() {
    PeriodSafetyInput in;
    in.force_mn = {0.5, 2.0};
    in.force_required = {true, true};
    return in;
  }
  std::string stop_of(const PeriodSafetyInput& in) const {
    const SafetyVerdict v = check_period_safety(options_, in, axes_);
    return v.stop ? v.stop : "";
  }
  ControlOptions options_;  // force limit 40 mN, following-error limit 0.5 mm
  hw::testing::ScriptedRig rig_;
  LaggingAxis x_, y_, z_;
  std::array<hw::MotionAxis*, 3> axes_{};
};

TEST_F(PeriodSafety, CalmPeriodCarriesOn) {
  const SafetyVerdict v = check_period_safety(options_, calm(), axes_);
  EXPECT_EQ(v.stop, nullptr);
  EXPECT_FALSE(v.log_failed);
  EXPECT_EQ(v.tracking_axis, -1);
  EXPECT_EQ(x_.reads + y_.reads + z_.reads, 3);  // the limit is on: every axis is read
}

TEST_F(PeriodSafety, ForceLimitBreachStopsWithTheChannelsReason) {
  ASSERT_EQ(options_.force_limit_mn, 40.0);
  PeriodSafetyInput in = calm();
  in.force_mn[1] = 40.0;  // at the limit: not above it
  EXPECT_EQ(stop_of(in), "");
  in.force_mn[1] = -40.001;  // |F| counts, either sign
  EXPECT_EQ(stop_of(in), "normal force above the force limit");
  in.force_mn[0] = 41.0;  // the lateral channel is checked first
  EXPECT_EQ(stop_of(in), "lateral force above the force limit");
  // A channel without calibration still stops on a finite force above the limit.
  in = calm();
  in.force_required = {false, false};
  in.force_mn[0] = 50.0;
  EXPECT_EQ(stop_of(in), "lateral force above the force limit");
}

TEST_F(PeriodSafety, ForceThatIsNotANumberStopsOnlyWhereRequired) {
  PeriodSafetyInput in = calm();
  in.force_mn[1] = kNaN;
  EXPECT_EQ(stop_of(in), "force reading is not a number");
  in.force_required[1] = false;  // not read (no channel or no calibration)
  EXPECT_EQ(stop_of(in), "");
}

TEST_F(PeriodSafety, StopRequestAndSaturation) {
  PeriodSafetyInput in = calm();
  in.saturated = true;
  EXPECT_EQ(stop_of(in), "force sensor saturated (ADC at full scale)");
  in.stop_signal = SIGINT;  // replaces the saturation
  EXPECT_EQ(stop_of(in), "interrupted (SIGINT)");
  in.stop_signal = SIGTERM;
  EXPECT_EQ(stop_of(in), "terminated (SIGTERM)");
  in.stop_signal = 1;
  EXPECT_EQ(stop_of(in), "stop requested");
  // Nothing further is judged, nor are the axes read, once a stop stands.
  in.force_mn = {99.0, 99.0};
  x_.reads = y_.reads = z_.reads = 0;
  EXPECT_EQ(stop_of(in), "stop requested");
  EXPECT_EQ(x_.reads + y_.reads + z_.reads, 0);
}

TEST_F(PeriodSafety, FollowingErrorAboveItsLimitOnTheFirstAxis) {
  y_.error_mm = -0.51;
  z_.error_mm = 0.6;
  EXPECT_EQ(stop_of(calm()), "Y axis: following error above its limit");
  EXPECT_EQ(z_.reads, 0);                   // the first axis above the limit ends the check
  options_.following_error_limit_mm = 0.0;  // no limit: not read at all
  y_.reads = 0;
  EXPECT_EQ(stop_of(calm()), "");
  EXPECT_EQ(y_.reads, 0);
}

TEST_F(PeriodSafety, LogFailureAndTrackingError) {
  PeriodSafetyInput in = calm();
  in.log_failure = "log: disk full";
  SafetyVerdict v = check_period_safety(options_, in, axes_);
  EXPECT_STREQ(v.stop, "log: disk full");
  EXPECT_TRUE(v.log_failed);
  // Tracking error: only with a limit, NaN (no reference) never counts.
  in = calm();
  in.tracking_error_mm = {kNaN, 0.02, -0.03};
  EXPECT_EQ(stop_of(in), "");
  options_.max_tracking_error_mm = 0.025;
  v = check_period_safety(options_, in, axes_);
  EXPECT_STREQ(v.stop, "Z axis: tracking error above the limit (--max-tracking-error)");
  EXPECT_EQ(v.tracking_axis, 2);
  EXPECT_EQ(v.tracking_error_mm, -0.03);
}

TEST_F(PeriodSafety, MissedDeadlinesReplaceAnEarlierReason) {
  options_.max_missed_deadlines = 3;
  PeriodSafetyInput in = calm();
  in.missed_streak = 2;
  EXPECT_EQ(stop_of(in), "");
  in.missed_streak = 3;
  in.saturated = true;
  EXPECT_EQ(stop_of(in),
            "too many consecutive missed deadlines (the machine cannot keep the period)");
}

}  // namespace
}  // namespace ipamacs::controller
