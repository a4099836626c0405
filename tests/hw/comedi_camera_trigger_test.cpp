// The camera trigger's pulse train on the 20 MHz timebase (hand-computed ticks), its edges on
// the card's clock, and stopping after the duration, against the software PCI-6035E.
#include "hw/comedi/comedi_camera_trigger.h"

#include <gtest/gtest.h>

#include <string>

#include "hw/comedi/testing/eseries_double.h"

namespace ipamacs::hw {
namespace {

TEST(CameraPulseTrain, TicksForSeveralRates) {
  const ComediCameraConfig c;  // 20 MHz, 50 %
  struct Case {
    double rate_hz;
    std::uint32_t high, low;
  };
  // period = round(20e6/rate); high = round(period·duty); low = period − high
  for (const Case k : {Case{50.0, 200000, 200000},   // 400000 ticks = 20 ms
                       Case{30.0, 333334, 333333},   // 666666.67 → 666667
                       Case{1000.0, 10000, 10000},   // 20000
                       Case{250.0, 40000, 40000},    // 80000
                       Case{7.0, 1428572, 1428571},  // 2857142.86 → 2857143
                       Case{1e6, 10, 10}}) {         // 20
    const PulseTrain t = camera_pulse_train(c, k.rate_hz);
    EXPECT_EQ(t.high_ticks, k.high) << k.rate_hz;
    EXPECT_EQ(t.low_ticks, k.low) << k.rate_hz;
    EXPECT_DOUBLE_EQ(t.timebase_ns, 50.0);
    EXPECT_EQ(t.initial_ticks, 2u);
  }
  ComediCameraConfig quarter;
  quarter.duty = 0.25;
  const PulseTrain q = camera_pulse_train(quarter, 1000.0);
  EXPECT_EQ(q.high_ticks, 5000u);
  EXPECT_EQ(q.low_ticks, 15000u);
}

TEST(CameraPulseTrain, RatesOutsideTheRegistersAreRefused) {
  const ComediCameraConfig c;
  // Each half ≤ 2²⁴ − 1 ticks: period ≤ 33554430 ticks → rate ≥ 20e6/33554430 = 0.596046 Hz.
  EXPECT_NO_THROW(camera_pulse_train(c, 0.6));  // 33333333 ticks
  try {
    camera_pulse_train(c, 0.5);  // 40e6 ticks
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("camera trigger rate 0.5 Hz is too low"), std::string::npos) << m;
    EXPECT_NE(m.find("24-bit"), std::string::npos) << m;
    EXPECT_NE(m.find("lowest rate 0.596046 Hz"), std::string::npos) << m;
  }
  EXPECT_THROW(camera_pulse_train(c, 15e6), std::invalid_argument);  // 1 tick
  EXPECT_THROW(camera_pulse_train(c, -1.0), std::invalid_argument);
  ComediCameraConfig bad;
  bad.duty = 1.0;
  EXPECT_THROW(camera_pulse_train(bad, 50.0), std::invalid_argument);
}

TEST(ComediCameraTrigger, ProgramsArmsAndStopsAfterTheDuration) {
  ESeriesDouble card;
  ComediCameraTrigger trigger(card, {}, &card.clock());
  card.advance(1.0);
  trigger.start(50.0, 0.1);
  const ESeriesDouble::CounterState& gpct0 = card.counter(11);
  ASSERT_TRUE(gpct0.pulse_train.has_value());
  EXPECT_EQ(gpct0.pulse_train->high_ticks, 200000u);
  EXPECT_EQ(gpct0.pulse_train->low_ticks, 200000u);
  EXPECT_TRUE(gpct0.armed);
  EXPECT_DOUBLE_EQ(trigger.period_s(), 0.02);
  double edges[16];
  card.advance(0.05);
  ASSERT_EQ(trigger.read_edges(edges, 16), 3u);  // 1.00, 1.02, 1.04
  EXPECT_DOUBLE_EQ(edges[0], 1.0);
  EXPECT_DOUBLE_EQ(edges[1], 1.02);
  EXPECT_DOUBLE_EQ(edges[2], 1.04);
  EXPECT_TRUE(gpct0.armed);
  card.advance(0.06);                            // past 1.1 s
  ASSERT_EQ(trigger.read_edges(edges, 16), 2u);  // 1.06, 1.08; 1.10 is the end, not an edge
  EXPECT_DOUBLE_EQ(edges[1], 1.08);
  EXPECT_FALSE(gpct0.armed);
  EXPECT_FALSE(trigger.running());
  EXPECT_EQ(trigger.read_edges(edges, 16), 0u);
  // The calls, in order.
  const std::vector<std::string>& log = card.log();
  ASSERT_GE(log.size(), 4u);
  EXPECT_EQ(log[log.size() - 4], "configure_pulse_train(11, initial 2, high 200000, low 200000)");
  EXPECT_EQ(log[log.size() - 3], "arm(11)");
  EXPECT_EQ(log[log.size() - 2], "disarm(11)");
  EXPECT_EQ(log[log.size() - 1], "reset_counter(11)");
  EXPECT_NO_THROW(trigger.stop());
}

TEST(ComediCameraTrigger, EdgesFollowTheRoundedPeriod) {
  ESeriesDouble card;
  ComediCameraTrigger trigger(card, {}, &card.clock());
  trigger.start(30.0, 1.0);
  EXPECT_DOUBLE_EQ(trigger.period_s(), 666667 * 50e-9);  // 33.33335 ms, not 1/30 s
  card.advance(1.0);
  double edges[64];
  ASSERT_EQ(trigger.read_edges(edges, 64), 30u);
  EXPECT_NEAR(edges[29], 29 * 0.03333335, 1e-12);
  ASSERT_EQ(trigger.read_edges(edges, 64), 0u);
}

TEST(ComediCameraTrigger, ReadsAtMostMaxAndKeepsTheRest) {
  ESeriesDouble card;
  ComediCameraTrigger trigger(card, {}, &card.clock());
  trigger.start(1000.0, 0.01);
  card.advance(0.02);
  double edges[4];
  EXPECT_EQ(trigger.read_edges(edges, 4), 4u);
  EXPECT_EQ(trigger.read_edges(edges, 4), 4u);
  EXPECT_DOUBLE_EQ(edges[0], 0.004);
  EXPECT_EQ(trigger.read_edges(edges, 4), 2u);
  EXPECT_DOUBLE_EQ(edges[1], 0.009);
}

TEST(ComediCameraTrigger, StopDisarmsEarlyAndRateZeroStartsNothing) {
  ESeriesDouble card;
  ComediCameraTrigger trigger(card, {}, &card.clock());
  trigger.start(0.0, 5.0);
  EXPECT_FALSE(card.counter(11).pulse_train.has_value());
  EXPECT_FALSE(trigger.running());
  trigger.start(100.0, 5.0);
  card.advance(0.5);
  trigger.stop();
  EXPECT_FALSE(card.counter(11).armed);
  EXPECT_DOUBLE_EQ(card.counter(11).disarmed_at_s, 0.5);
  double edges[8];
  EXPECT_EQ(trigger.read_edges(edges, 8), 0u);  // stop() drops what was not read
}

TEST(ComediCameraTrigger, FrameLimitIsCheckedUpFront) {
  ESeriesDouble card;
  ComediCameraConfig c;
  // docs/control_laws.md#camera-trigger as controller::camera_buffer_samples gives it (0–100 Hz: 1
  // kS).
  c.frame_limit = [](double rate_hz) -> std::size_t { return rate_hz <= 100 ? 1000 : 10000; };
  ComediCameraTrigger trigger(card, c, &card.clock());
  try {
    trigger.start(50.0, 25.0);  // 1250 frames
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "camera trigger: 50 Hz for 25 s needs 1250 frames but the buffer at this rate "
                 "holds 1000 (docs/control_laws.md#camera-trigger)");
  }
  EXPECT_FALSE(card.counter(11).pulse_train.has_value());
  EXPECT_NO_THROW(trigger.start(50.0, 20.0));  // 1000 frames fit
}

TEST(ComediCameraTrigger, FailureToStopIsReportedByStop) {
  ESeriesDouble card;
  ComediCameraTrigger trigger(card, {}, &card.clock());
  trigger.start(10.0, 0.2);
  card.fail("disarm", "Input/output error");
  card.advance(0.3);
  double edges[8];
  EXPECT_EQ(trigger.read_edges(edges, 8), 2u);  // never throws
  try {
    trigger.stop();
    FAIL();
  } catch (const ComediError& e) {
    EXPECT_STREQ(e.what(),
                 "double:ni-6035e: stopping the camera trigger: double:ni-6035e: disarm: "
                 "Input/output error");
  }
}

TEST(ComediCameraTrigger, NeedsACounter) {
  ESeriesDouble card;
  ComediCameraConfig c;
  c.counter_subdevice = 2;
  EXPECT_THROW(ComediCameraTrigger(card, c, &card.clock()), std::invalid_argument);
  c.counter_subdevice = 12;  // GPCT1 is fine
  ComediCameraTrigger t(card, c, &card.clock());
  t.start(25.0, 1.0);
  EXPECT_EQ(card.counter(12).pulse_train->high_ticks, 400000u);
}

}  // namespace
}  // namespace ipamacs::hw
