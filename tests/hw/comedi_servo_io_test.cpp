// The analog servo axis' I/O on the software PCI-6035E: encoder counts continuous across the
// 24-bit register's wrap-around, command volts to 12-bit AO codes (hand-computed), clipping,
// configuration errors.
#include "hw/comedi/comedi_servo_io.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "hw/comedi/testing/eseries_double.h"

namespace ipamacs::hw {
namespace {

ComediServoIoConfig with(unsigned counter, unsigned ao_channel, double range_v = 10.0) {
  ComediServoIoConfig c;
  c.counter_subdevice = counter;
  c.ao_channel = ao_channel;
  c.range_v = range_v;
  return c;
}

void set_register(ESeriesDouble& card, std::uint32_t value) {
  card.data_write(ESeriesDouble::kGpct1, 0, 0, Aref::kGround, value);  // load the count
}

TEST(ComediServoIo, SetsUpTheCounterAndStartsAtZeroVolts) {
  ESeriesDouble card;
  ComediServoIo io(card, {});
  EXPECT_TRUE(card.counter(ESeriesDouble::kGpct1).quadrature);
  EXPECT_TRUE(card.counter(ESeriesDouble::kGpct1).armed);
  // 0 V on ±10 V, 12 bit: (0 + 10)·4095/20 = 2047.5 → 2048 (half up).
  EXPECT_EQ(card.ao_raw(0), 2048u);
  EXPECT_EQ(io.read_encoder_counts(), 0);
  EXPECT_DOUBLE_EQ(io.command_limit_v(), 10.0);
}

TEST(ComediServoIo, CountsAreContinuousAcrossTheRegistersWrapAround) {
  ESeriesDouble card;
  ComediServoIo io(card, {});
  set_register(card, 0xFFFFFF);  // one count backwards
  EXPECT_EQ(io.read_encoder_counts(), -1);
  set_register(card, 5);
  EXPECT_EQ(io.read_encoder_counts(), 5);
  set_register(card, 0xFFFFF0);
  EXPECT_EQ(io.read_encoder_counts(), -16);
  set_register(card, 0x000010);  // forwards through the wrap: +32
  EXPECT_EQ(io.read_encoder_counts(), 16);
  // Far forward in steps below half the register: 3 × 4,000,000 counts.
  std::uint32_t reg = 0x10;
  for (int k = 0; k < 3; ++k) {
    reg = (reg + 4000000u) & 0xFFFFFFu;
    set_register(card, reg);
    EXPECT_EQ(io.read_encoder_counts(), 16 + 4000000LL * (k + 1));
  }
}

TEST(ComediServoIo, VoltsBecomeAoCodesAndAreClipped) {
  ESeriesDouble card;
  ComediServoIo io(card, with(12, 1));
  io.write_command_v(5.0);  // 15·204.75 = 3071.25 → 3071
  EXPECT_EQ(card.ao_raw(1), 3071u);
  io.write_command_v(-2.5);  // 7.5·204.75 = 1535.625 → 1536
  EXPECT_EQ(card.ao_raw(1), 1536u);
  io.write_command_v(12.0);  // clipped at +10 V
  EXPECT_EQ(card.ao_raw(1), 4095u);
  io.write_command_v(-99.0);
  EXPECT_EQ(card.ao_raw(1), 0u);
  io.safe_off();
  EXPECT_EQ(card.ao_raw(1), 2048u);
  EXPECT_EQ(card.ao_raw(0), 0u);  // the other channel untouched
}

TEST(ComediServoIo, SafeOffNeverThrowsAndTheDestructorWritesZero) {
  ESeriesDouble card;
  {
    ComediServoIo io(card, {});
    io.write_command_v(3.0);
    card.fail("data_write", "Input/output error");
    EXPECT_THROW(io.write_command_v(1.0), ComediError);
    EXPECT_NO_THROW(io.safe_off());
    card.clear_failures();
  }
  EXPECT_EQ(card.ao_raw(0), 2048u);
  EXPECT_FALSE(card.counter(ESeriesDouble::kGpct1).armed);
}

TEST(ComediServoIo, ConfigurationErrorsNameWhatIsWrong) {
  ESeriesDouble card;
  try {
    const ComediServoIo io(card, with(0, 0));
    FAIL() << "subdevice 0 is the analog input";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("subdevice 0 is not a counter"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ComediServoIo(card, with(12, 2)), std::invalid_argument);
  EXPECT_THROW(ComediServoIo(card, with(12, 0, 5.0)), std::invalid_argument);  // AO: ±10 V only
}

}  // namespace
}  // namespace ipamacs::hw
