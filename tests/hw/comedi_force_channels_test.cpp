// ComediForceChannels on the software PCI-6035E: buffered reads with the card's sample times,
// conversion, saturation, split scans, overrun, command_test outcomes, the single-read
// fallback, tare and the amplifier reset.
#include "hw/comedi/comedi_force_channels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hw/comedi/testing/eseries_double.h"

namespace ipamacs::hw {
namespace {

// Hand-computed codes: ±10 V, 16 bit: raw = round((u + 10)·65535/20);
// ±0.5 V: raw = round((u + 0.5)·65535).
constexpr double kCode10 = 20.0 / 65535.0;  // V per code, ±10 V
constexpr double kCode05 = 1.0 / 65535.0;   // V per code, ±0.5 V

ComediForceConfig two_ranges() {
  ComediForceConfig c;
  c.device = "double:ni-6035e";
  c.channels[0] = {0, 10.0, Aref::kDiff};  // lateral X on ±10 V
  c.channels[1] = {1, 0.5, Aref::kDiff};   // normal Z on ±0.5 V
  c.rate_hz = 1000.0;
  return c;
}

TEST(ComediForceChannels, StartsABufferedCommandAtTheRate) {
  ESeriesDouble card;
  ComediForceChannels force(card, two_ranges(), &card.clock());
  const ComediForceStartReport r = force.start();
  EXPECT_TRUE(r.buffered);
  EXPECT_EQ(r.range_index[0], 0u);
  EXPECT_EQ(r.range_index[1], 2u);
  EXPECT_EQ(r.calibration[0], CalibrationResult::kNoCalibrationFile);
  EXPECT_EQ(r.scan_period_ns, 1000000u);
  EXPECT_DOUBLE_EQ(r.actual_rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(force.sample_rate_hz(), 1000.0);
  ASSERT_EQ(card.commands().size(), 1u);
  const ComediCommand& c = card.commands()[0];
  EXPECT_EQ(c.n_channels, 2u);
  EXPECT_EQ(c.channels[0].channel, 0u);
  EXPECT_EQ(c.channels[1].range, 2u);
  EXPECT_EQ(c.channels[1].aref, Aref::kDiff);
  EXPECT_TRUE(c.continuous);
  EXPECT_EQ(c.convert_period_ns, ESeriesDouble::kMinConvertNs);  // stage-3 adjusted, no note
  EXPECT_NE(r.text().find("no calibration file"), std::string::npos) << r.text();
  EXPECT_TRUE(force.has_channel(0));
  EXPECT_FALSE(force.has_channel(1));
  EXPECT_TRUE(force.has_channel(2));
}

TEST(ComediForceChannels, CalibrationAppliedWhenTheFileExists) {
  ESeriesDouble card;
  card.set_calibration_file(true);
  ComediForceChannels force(card, two_ranges(), &card.clock());
  const ComediForceStartReport r = force.start();
  EXPECT_EQ(r.calibration[0], CalibrationResult::kApplied);
  EXPECT_EQ(r.calibration[1], CalibrationResult::kApplied);
  EXPECT_EQ(r.converter[1], ConverterSource::kHardwareCalibrated);
  EXPECT_TRUE(r.notes.empty());
}

TEST(ComediForceChannels, BufferedReadsSpanPeriodsWithExactTimes) {
  ESeriesDouble card;
  card.set_signal(0, [](double) { return 1.0; });  // 36044.25 → code 36044
  card.set_signal(1, [](double) { return 0.1; });  // 39321.0 → code 39321
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  std::vector<VoltageSample> out(100);
  EXPECT_EQ(force.read(out.data(), out.size()), 0u);  // nothing before time passes
  card.advance(0.0105);                               // scans at 0, 1, …, 10 ms
  ASSERT_EQ(force.read(out.data(), out.size()), 11u);
  for (std::size_t k = 0; k < 11; ++k) {
    EXPECT_DOUBLE_EQ(out[k].time_s, k * 1e-3);
    EXPECT_DOUBLE_EQ(out[k].volts[0], -10.0 + 36044 * kCode10);  // 0.9999237 V
    EXPECT_NEAR(out[k].volts[1], 0.1, 1e-15);
    EXPECT_FALSE(out[k].saturated[0]);
    EXPECT_FALSE(out[k].saturated[1]);
  }
  EXPECT_NEAR(out[0].volts[0], 1.0 - 0.25 * kCode10, 1e-12);
  // The next control periods: 20 more scans, read 7 at a time, times go on without a gap.
  card.advance(0.020);
  std::size_t total = 0;
  for (;;) {
    const std::size_t n = force.read(out.data() + total, 7);
    if (n == 0) break;
    EXPECT_LE(n, 7u);
    total += n;
  }
  ASSERT_EQ(total, 20u);
  for (std::size_t k = 0; k < 20; ++k) EXPECT_NEAR(out[k].time_s, (11 + k) * 1e-3, 1e-15);
}

TEST(ComediForceChannels, SignalIsSampledAtTheCardsInstants) {
  ESeriesDouble card;
  card.set_signal(0, [](double t) { return 100.0 * (t - 0.5); });  // 0.1 V per ms from 0.5 s
  ComediForceChannels force(card, two_ranges(), &card.clock());
  card.advance(0.5);  // the command starts at t₀ = 0.5 s on the card's clock
  force.start();
  card.advance(0.0305);
  std::vector<VoltageSample> out(64);
  ASSERT_EQ(force.read(out.data(), out.size()), 31u);
  for (std::size_t k = 0; k < 31; ++k) {
    const double t = 0.5 + k * 1e-3;
    EXPECT_NEAR(out[k].time_s, t, 1e-12);
    EXPECT_NEAR(out[k].volts[0], 100.0 * (t - 0.5), 0.5 * kCode10 + 1e-12) << k;  // quantisation
  }
}

TEST(ComediForceChannels, ScanSplitAcrossReadsIsReassembled) {
  ESeriesDouble card;
  card.set_signal(0, [](double t) { return t < 0.0015 ? 1.0 : 2.0; });
  card.set_signal(1, [](double t) { return t < 0.0015 ? 0.1 : 0.2; });
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  // 2 ms + 2 µs: scans 0 and 1 whole, scan 2's channel 0 (2 ms) converted, channel 1
  // (2 ms + 5 µs) not yet.
  card.advance(0.002002);
  EXPECT_EQ(card.buffered_samples(), 5u);
  VoltageSample out[8];
  ASSERT_EQ(force.read(out, 8), 2u);
  card.advance(0.00001);
  ASSERT_EQ(force.read(out, 8), 1u);
  EXPECT_DOUBLE_EQ(out[0].time_s, 0.002);
  EXPECT_NEAR(out[0].volts[0], 2.0, 0.5 * kCode10);
  EXPECT_NEAR(out[0].volts[1], 0.2, 0.5 * kCode05);
}

TEST(ComediForceChannels, DriverHandingOverOddPiecesStillGivesWholeScans) {
  ESeriesDouble card;
  card.set_signal(0, [](double t) { return 1000.0 * t; });        // 1 V per ms
  card.set_signal(1, [](double t) { return -0.4 + 100.0 * t; });  // 0.1 V per ms
  card.limit_reads(3);  // every read_buffer() call splits a scan
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  card.advance(0.0045);
  VoltageSample out[16];
  std::size_t total = 0;
  for (int call = 0; call < 10; ++call) total += force.read(out + total, 16 - total);
  ASSERT_EQ(total, 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    const double t = k * 1e-3;
    EXPECT_DOUBLE_EQ(out[k].time_s, t);
    EXPECT_NEAR(out[k].volts[0], 1000.0 * t, 0.5 * kCode10 + 1e-12) << k;
    // channel 1 is converted 5 µs after channel 0
    EXPECT_NEAR(out[k].volts[1], -0.4 + 100.0 * (t + 5e-6), 0.5 * kCode05 + 1e-12) << k;
  }
}

TEST(ComediForceChannels, EndCodesAreFlaggedSaturated) {
  ESeriesDouble card;
  card.set_signal(0, [](double t) { return t < 0.0015 ? 12.0 : -3.0; });
  card.set_signal(1, [](double t) { return t < 0.0015 ? -0.7 : 0.49999; });
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  card.advance(0.0025);
  VoltageSample out[4];
  ASSERT_EQ(force.read(out, 4), 3u);
  EXPECT_TRUE(out[0].saturated[0]);
  EXPECT_DOUBLE_EQ(out[0].volts[0], 10.0);  // the clipped value, flagged
  EXPECT_TRUE(out[0].saturated[1]);
  EXPECT_DOUBLE_EQ(out[0].volts[1], -0.5);
  EXPECT_FALSE(out[2].saturated[0]);
  EXPECT_NEAR(out[2].volts[0], -3.0, 0.5 * kCode10);
  // 0.49999 V: (0.99999)·65535 = 65534.34 → 65534, one code below the end: not saturated
  EXPECT_FALSE(out[2].saturated[1]);
  EXPECT_DOUBLE_EQ(out[2].volts[1], -0.5 + 65534 * kCode05);
}

TEST(ComediForceChannels, OverrunThrowsAfterTheGoodSamples) {
  ESeriesDouble card;
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  std::vector<VoltageSample> out(40000);
  // To 16 s: scans 0 … 15999 and channel 0 of scan 16000 (its channel 1 comes 5 µs later),
  // 32001 of 32768 samples: fits.
  card.advance(16.0);
  EXPECT_EQ(force.read(out.data(), out.size()), 16000u);
  card.advance(16.5);  // not read for 16.5 s > 16.384 s of buffer
  // The buffer's 32768 samples: channel 1 of scan 16000, then 16383 scans and a half.
  EXPECT_EQ(force.read(out.data(), out.size()), 16384u);
  EXPECT_DOUBLE_EQ(out[0].time_s, 16.0);
  EXPECT_NEAR(out[16383].time_s, 32.383, 1e-9);
  try {
    force.read(out.data(), out.size());
    FAIL() << "no overflow reported";
  } catch (const ComediOverflowError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("double:ni-6035e: AI subdevice 0: samples lost at 1000 Hz", 0), 0u) << m;
    EXPECT_NE(m.find("16.384 s"), std::string::npos) << m;
    EXPECT_NE(m.find("call read() more often"), std::string::npos) << m;
  }
  EXPECT_FALSE(force.running());
  EXPECT_FALSE(card.command_running());
}

TEST(ComediForceChannels, RejectedCommandNamesTheStage) {
  ESeriesDouble card;
  card.reject_commands(kCommandBadChannelList);
  ComediForceChannels force(card, two_ranges(), &card.clock());
  try {
    force.start();
    FAIL() << "started";
  } catch (const ComediError& e) {
    EXPECT_STREQ(e.what(),
                 "double:ni-6035e: comedi_command_test(subdevice 0): the card rejects the "
                 "acquisition of 2 channels at 1000.000000 Hz: the channel list is not allowed "
                 "(stage 5)");
  }
  card.reject_commands(kCommandBadSources);
  EXPECT_THROW(
      {
        try {
          force.start();
        } catch (const ComediError& e) {
          EXPECT_NE(std::string(e.what()).find("a trigger source is not supported (stage 1)"),
                    std::string::npos);
          throw;
        }
      },
      ComediError);
  EXPECT_TRUE(card.commands().empty());
}

TEST(ComediForceChannels, RoundedScanPeriodIsReportedAndUsed) {
  ESeriesDouble card;
  ComediForceConfig c = two_ranges();
  c.rate_hz = 3000.0;  // 333333 ns → the card's 50 ns steps: 333350 ns
  ComediForceChannels force(card, c, &card.clock());
  const ComediForceStartReport r = force.start();
  EXPECT_EQ(r.scan_period_ns, 333350u);
  EXPECT_DOUBLE_EQ(r.actual_rate_hz, 1e9 / 333350.0);
  EXPECT_DOUBLE_EQ(force.sample_rate_hz(), 1e9 / 333350.0);
  ASSERT_EQ(r.notes.size(), 2u);  // no calibration file, and the rounding
  EXPECT_NE(r.notes[1].find("stage 4"), std::string::npos) << r.notes[1];
  EXPECT_NE(r.notes[1].find("333333 ns → 333350 ns"), std::string::npos) << r.notes[1];
  EXPECT_NE(r.text().find("requested 3000 Hz"), std::string::npos) << r.text();
  card.advance(0.001);
  VoltageSample out[8];
  ASSERT_EQ(force.read(out, 8), 3u);  // 0, 333.35, 666.70 µs
  EXPECT_NEAR(out[2].time_s, 2 * 333350e-9, 1e-15);
}

TEST(ComediForceChannels, NoCommandSupportFallsBackToSingleReads) {
  ESeriesDouble card;
  card.set_command_support(false);
  card.set_signal(0, [](double t) { return 1000.0 * t; });
  card.set_signal(1, [](double) { return 0.1; });
  ComediForceChannels force(card, two_ranges(), &card.clock());
  const ComediForceStartReport r = force.start();
  EXPECT_FALSE(r.buffered);
  EXPECT_TRUE(card.commands().empty());
  VoltageSample out[4];
  card.advance(0.002);
  ASSERT_EQ(force.read(out, 4), 1u);  // one conversion per channel per call
  EXPECT_DOUBLE_EQ(out[0].time_s, 0.002);
  EXPECT_NEAR(out[0].volts[0], 2.0, 0.5 * kCode10);
  EXPECT_NEAR(out[0].volts[1], 0.1, 1e-15);
  EXPECT_EQ(card.data_reads(), 2u);
  card.advance(0.003);
  ASSERT_EQ(force.read(out, 4), 1u);
  EXPECT_DOUBLE_EQ(out[0].time_s, 0.005);
  EXPECT_NEAR(out[0].volts[0], 5.0, 0.5 * kCode10);
  EXPECT_EQ(force.read(out, 0), 0u);
}

TEST(ComediForceChannels, BadConfigurationIsRefusedBeforeAnythingRuns) {
  ESeriesDouble card;
  ComediForceConfig c = two_ranges();
  c.channels[1].range_v = 2.0;
  ComediForceChannels force(card, c, &card.clock());
  try {
    force.start();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "double:ni-6035e: AI subdevice 0, normal Z channel 1: no range ±2 V (offered: "
                 "±10 V, ±5 V, ±0.5 V, ±0.05 V)");
  }
  c = two_ranges();
  c.channels[0].channel = 16;
  ComediForceChannels f2(card, c, &card.clock());
  EXPECT_THROW(f2.start(), std::invalid_argument);
  c = two_ranges();
  c.ai_subdevice = 1;  // AO
  ComediForceChannels f3(card, c, &card.clock());
  EXPECT_THROW(f3.start(), std::invalid_argument);
  c = two_ranges();
  c.rate_hz = 0.0;
  EXPECT_THROW(ComediForceChannels(card, c, &card.clock()), std::invalid_argument);
  EXPECT_TRUE(card.commands().empty());
}

TEST(ComediForceChannels, TareMeasuresTheOffsetsAndCanRemoveThem) {
  ESeriesDouble card;
  double step_v = 0.0;
  card.set_signal(0, [&](double) { return 0.25 + step_v; });         // 33586.6875 → 33587
  card.set_signal(1, [&](double) { return -0.02 + 0.1 * step_v; });  // 31456.98 → 31457
  ComediForceConfig c = two_ranges();
  c.subtract_tare = true;
  ComediForceChannels force(card, c, &card.clock());
  force.start();
  const TareResult t = force.tare(50);
  EXPECT_EQ(t.samples, 50u);
  EXPECT_DOUBLE_EQ(t.offset_v[0], -10.0 + 33587 * kCode10);   // 0.2500954 V
  EXPECT_NEAR(t.offset_v[1], -0.5 + 31457 * kCode05, 1e-15);  // −0.0199969 V
  EXPECT_NEAR(card.time_s(), 0.050, 0.0015);                  // 50 scans at 1 kHz
  VoltageSample out[64];
  card.advance(0.005);
  std::size_t n = force.read(out, 64);
  ASSERT_GT(n, 0u);
  EXPECT_NEAR(out[0].volts[0], 0.0, 1e-14);  // the same codes: the offset removed
  EXPECT_NEAR(out[0].volts[1], 0.0, 1e-15);
  step_v = 1.0;  // a known change after the tare
  card.advance(0.005);
  n = force.read(out, 64);
  ASSERT_GT(n, 0u);
  EXPECT_NEAR(out[n - 1].volts[0], 1.0, kCode10);
  EXPECT_NEAR(out[n - 1].volts[1], 0.1, kCode05);
}

TEST(ComediForceChannels, TareWithoutSubtractingReportsOnly) {
  ESeriesDouble card;
  card.set_signal(0, [](double) { return 0.25; });
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  const TareResult t = force.tare();  // config: 100 samples
  EXPECT_EQ(t.samples, 100u);
  EXPECT_DOUBLE_EQ(t.offset_v[0], -10.0 + 33587 * kCode10);
  card.advance(0.002);
  VoltageSample out[8];
  ASSERT_GT(force.read(out, 8), 0u);
  EXPECT_DOUBLE_EQ(out[0].volts[0], t.offset_v[0]);  // the controller tares (tare_s)
  EXPECT_TRUE(card.dio_writes().empty());            // no reset line configured
}

TEST(ComediForceChannels, AmplifierResetPulsesTheLineBeforeTheTare) {
  ESeriesDouble card;
  // The amplifier output is off while it is being reset (until 10 ms): those samples must
  // not enter the offset.
  card.set_signal(0, [](double t) { return t <= 0.0100001 ? 5.0 : 0.25; });
  ComediForceConfig c = two_ranges();
  c.amp_reset = AmplifierResetConfig{2, 3, 10.0};
  ComediForceChannels force(card, c, &card.clock());
  force.start();
  const TareResult t = force.tare(20);
  ASSERT_EQ(card.dio_writes().size(), 2u);
  EXPECT_EQ(card.dio_writes()[0].subdevice, 2u);
  EXPECT_EQ(card.dio_writes()[0].line, 3u);
  EXPECT_TRUE(card.dio_writes()[0].high);
  EXPECT_DOUBLE_EQ(card.dio_writes()[0].time_s, 0.0);
  EXPECT_FALSE(card.dio_writes()[1].high);
  EXPECT_NEAR(card.dio_writes()[1].time_s, 0.010, 1e-12);
  EXPECT_TRUE(card.dio_is_output(2, 3));
  EXPECT_DOUBLE_EQ(t.offset_v[0], -10.0 + 33587 * kCode10);
  EXPECT_FALSE(t.saturated[0]);
}

TEST(ComediForceChannels, TareInTheFallbackToo) {
  ESeriesDouble card;
  card.set_command_support(false);
  card.set_signal(1, [](double) { return 0.3; });  // 52428.0 → 52428
  ComediForceChannels force(card, two_ranges(), &card.clock());
  force.start();
  const TareResult t = force.tare(10);
  EXPECT_EQ(t.samples, 10u);
  EXPECT_NEAR(t.offset_v[1], -0.5 + 52428 * kCode05, 1e-15);
}

TEST(ComediForceChannels, DeviceFailureIsAComediError) {
  ESeriesDouble card;
  card.fail("command", "Device or resource busy");
  ComediForceChannels force(card, two_ranges(), &card.clock());
  try {
    force.start();
    FAIL();
  } catch (const ComediError& e) {
    EXPECT_STREQ(e.what(), "double:ni-6035e: command: Device or resource busy");
  }
  EXPECT_FALSE(force.running());
}

TEST(ComediForceChannels, StopCancelsTheCommand) {
  ESeriesDouble card;
  {
    ComediForceChannels force(card, two_ranges(), &card.clock());
    force.start();
    EXPECT_TRUE(card.command_running());
  }
  EXPECT_FALSE(card.command_running());
}

}  // namespace
}  // namespace ipamacs::hw
