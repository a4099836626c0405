// The ComediDevice vocabulary (conversions, ranges, command stages), the software PCI-6035E
// as a board, and the real wrapper's message for a missing device node.
#include "hw/comedi/comedi_device.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "hw/comedi/comedilib_device.h"
#include "hw/comedi/daq_config.h"
#include "hw/comedi/testing/eseries_double.h"

namespace ipamacs::hw {
namespace {

// 16 bit over ±10 V: one code is 20/65535 V = 305.180 µV.
TEST(ComediConversion, SixteenBitTenVoltRangeByHand) {
  const ComediRange r{-10.0, 10.0, RangeUnit::kVolt};
  const ComediPolynomial to = linear_to_physical(r, 65535);
  EXPECT_DOUBLE_EQ(to.to_physical(0), -10.0);
  EXPECT_DOUBLE_EQ(to.to_physical(65535), 10.0);
  // 32768·20/65535 − 10 = 10/65535 = 1.52590219e-4 V (half a code above 0)
  EXPECT_NEAR(to.to_physical(32768), 10.0 / 65535.0, 1e-15);
  EXPECT_NEAR(to.to_physical(32767), -10.0 / 65535.0, 1e-15);
  const ComediPolynomial from = linear_from_physical(r, 65535);
  EXPECT_EQ(from.from_physical(0.0, 65535), 32768u);  // 32767.5 rounds half up
  EXPECT_EQ(from.from_physical(1.0, 65535), 36044u);  // 11·65535/20 = 36044.25
  EXPECT_EQ(from.from_physical(-10.0, 65535), 0u);
  EXPECT_EQ(from.from_physical(10.0, 65535), 65535u);
  EXPECT_EQ(from.from_physical(12.0, 65535), 65535u);  // clipped
  EXPECT_EQ(from.from_physical(-12.0, 65535), 0u);
}

// ±0.5 V: one code is 1/65535 V = 15.259 µV.
TEST(ComediConversion, SixteenBitHalfVoltRangeByHand) {
  const ComediRange r{-0.5, 0.5, RangeUnit::kVolt};
  const ComediPolynomial to = linear_to_physical(r, 65535);
  const ComediPolynomial from = linear_from_physical(r, 65535);
  EXPECT_NEAR(to.to_physical(40000), -0.5 + 40000.0 / 65535.0, 1e-15);  // 0.110360876 V
  EXPECT_NEAR(to.to_physical(40000), 0.11036087586785687, 1e-12);
  // 0.1 V → (0.6)·65535 = 39321.0 exactly
  EXPECT_EQ(from.from_physical(0.1, 65535), 39321u);
  // 0.1 V + 0.4 code → still 39321; + 0.6 code → 39322
  EXPECT_EQ(from.from_physical(0.1 + 0.4 / 65535.0, 65535), 39321u);
  EXPECT_EQ(from.from_physical(0.1 + 0.6 / 65535.0, 65535), 39322u);
  // The quantisation error of a round trip is at most half a code.
  for (double v = -0.49; v < 0.49; v += 0.0123) {
    EXPECT_LE(std::fabs(to.to_physical(from.from_physical(v, 65535)) - v), 0.5 / 65535.0 + 1e-15);
  }
}

TEST(ComediConversion, PolynomialOfHigherOrder) {
  ComediPolynomial p;
  p.order = 2;
  p.expansion_origin = 100.0;
  p.coefficients = {1.0, 0.5, 0.25, 0.0};
  // x − x0 = 4: 1 + 2 + 4 = 7
  EXPECT_DOUBLE_EQ(p.to_physical(104), 7.0);
}

TEST(ComediDevice, TextsForRangesArefsAndStages) {
  EXPECT_EQ(describe_range({-10, 10, RangeUnit::kVolt}), "±10 V");
  EXPECT_EQ(describe_range({0, 5, RangeUnit::kVolt}), "0 … 5 V");
  EXPECT_STREQ(aref_name(Aref::kDiff), "diff");
  EXPECT_EQ(aref_flag(Aref::kCommon), kSdfCommon);
  EXPECT_EQ(command_test_text(kCommandBadSources), "a trigger source is not supported (stage 1)");
  EXPECT_EQ(command_test_text(7), "rejected (stage 7)");
  ComediCommand c;
  for (unsigned i = 0; i < ComediCommand::kMaxChannels; ++i) c.add({i, 0, Aref::kGround});
  EXPECT_THROW(c.add({0, 0, Aref::kGround}), std::length_error);
}

TEST(ESeriesDouble, LooksLikeAPci6035e) {
  ESeriesDouble card;
  EXPECT_GE(card.n_subdevices(), 14u);
  EXPECT_EQ(card.subdevice_type(0), SubdeviceType::kAnalogInput);
  EXPECT_EQ(card.n_channels(0), 16u);
  EXPECT_EQ(card.maxdata(0, 0), 65535u);
  EXPECT_EQ(card.n_ranges(0, 0), 4u);
  EXPECT_TRUE(card.subdevice_flags(0) & kSdfCmdRead);
  EXPECT_EQ(card.sample_bytes(0), 2u);
  EXPECT_EQ(card.buffer_size_bytes(0), 65536u);
  EXPECT_EQ(card.subdevice_type(1), SubdeviceType::kAnalogOutput);
  EXPECT_EQ(card.maxdata(1, 0), 4095u);
  EXPECT_EQ(card.subdevice_type(2), SubdeviceType::kDigitalIo);
  EXPECT_EQ(card.n_channels(2), 8u);
  EXPECT_EQ(card.subdevice_type(5), SubdeviceType::kCalibration);
  for (unsigned s : {11u, 12u}) {
    EXPECT_EQ(card.subdevice_type(s), SubdeviceType::kCounter);
    EXPECT_EQ(card.maxdata(s, 0), 0xFFFFFFu);
  }
  unsigned index = 9;
  ASSERT_TRUE(find_bipolar_range(card, 0, 0, 0.5, &index));
  EXPECT_EQ(index, 2u);
  ASSERT_TRUE(find_bipolar_range(card, 0, 3, 0.05, &index));
  EXPECT_EQ(index, 3u);
  EXPECT_FALSE(find_bipolar_range(card, 0, 0, 1.0, &index));
  EXPECT_THROW(card.n_channels(14), ComediError);
}

TEST(ESeriesDouble, SingleReadsQuantiseAndClip) {
  ESeriesDouble card;
  card.set_signal(0, [](double) { return 1.0; });
  card.set_signal(1, [](double) { return 10.5; });
  card.set_signal(2, [](double) { return -0.6; });
  EXPECT_EQ(card.data_read(0, 0, 0, Aref::kDiff), 36044u);  // 11·65535/20 = 36044.25
  EXPECT_EQ(card.data_read(0, 1, 0, Aref::kDiff), 65535u);
  EXPECT_EQ(card.data_read(0, 2, 2, Aref::kDiff), 0u);  // below −0.5 V
  EXPECT_EQ(card.data_reads(), 3u);
}

TEST(ESeriesDouble, CalibrationNeedsTheFile) {
  ESeriesDouble card;
  EXPECT_EQ(card.apply_calibration(0, 0, 0, Aref::kDiff), CalibrationResult::kNoCalibrationFile);
  EXPECT_EQ(card.caldac_writes(), 0);
  card.set_calibration_file(true);
  EXPECT_EQ(card.apply_calibration(0, 0, 0, Aref::kDiff), CalibrationResult::kApplied);
  EXPECT_GT(card.caldac_writes(), 0);
  EXPECT_EQ(card.converter(0, 0, 0, ConversionDirection::kToPhysical).source,
            ConverterSource::kHardwareCalibrated);
}

TEST(ESeriesDouble, FailsOnRequest) {
  ESeriesDouble card;
  card.fail("dio_write", "Input/output error");
  try {
    card.dio_write(2, 0, true);
    FAIL() << "no error";
  } catch (const ComediError& e) {
    EXPECT_STREQ(e.what(), "double:ni-6035e: dio_write: Input/output error");
  }
  card.clear_failures();
  EXPECT_NO_THROW(card.dio_write(2, 0, true));
}

TEST(DescribeDevice, ListsTheSubdevices) {
  const std::unique_ptr<ComediDevice> card = open_daq_device("double:ni-6035e");
  const std::string text = describe_device(*card);
  EXPECT_NE(text.find("double:ni-6035e: pci-6035e (driver ni_pcimio), 14 subdevices"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(" 0  analog input: 16 channels, maxdata 65535, ranges [0] ±10 V, [1] ±5 V, "
                      "[2] ±0.5 V, [3] ±0.05 V; readable cmd-read aref-ground aref-common "
                      "aref-diff aref-other; buffer 64 KiB"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("11  counter: 3 channels, maxdata 16777215"), std::string::npos) << text;
  EXPECT_THROW(open_daq_device("double:ni-6221"), ComediError);
}

#if IPAMACS_WITH_COMEDI
TEST(ComedilibDevice, MissingNodeSaysWhatIsExpected) {
  try {
    open_comedi_device("/dev/comedi_nonexistent");
    FAIL() << "opened a missing node";
  } catch (const ComediError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("/dev/comedi_nonexistent: open: no such device node: ", 0), 0u) << m;
    EXPECT_NE(m.find("modprobe ni_pcimio"), std::string::npos) << m;
    EXPECT_NE(m.find("comedi_config"), std::string::npos) << m;
    EXPECT_NE(m.find("check with `ipamacs hw-info --rig FILE`"), std::string::npos) << m;
  }
  // Through the [daq] dispatcher as well.
  EXPECT_THROW(open_daq_device("/dev/comedi_nonexistent"), ComediError);
}

TEST(ComedilibDevice, NotACharacterDevice) {
  try {
    open_comedi_device("/dev/null/x");
    FAIL();
  } catch (const ComediError& e) {
    EXPECT_NE(std::string(e.what()).find("no such device node"), std::string::npos) << e.what();
  }
  try {
    open_comedi_device("/tmp");
    FAIL();
  } catch (const ComediError& e) {
    EXPECT_NE(std::string(e.what()).find("not a character device"), std::string::npos) << e.what();
  }
}
#else
// Built with -DIPAMACS_WITH_COMEDI=OFF: a real board is refused, saying why; the software board
// is still there.
TEST(ComedilibDevice, WithoutComedilibARealBoardIsRefusedSayingSo) {
  try {
    open_daq_device("/dev/comedi0");
    FAIL() << "opened a board without comedilib";
  } catch (const ComediError& e) {
    EXPECT_NE(std::string(e.what()).find("built without comedilib (-DIPAMACS_WITH_COMEDI=OFF)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(open_daq_device("double:ni-6035e"));
}
#endif

}  // namespace
}  // namespace ipamacs::hw
