// The analog axis' servo tick on the software PCI-6035E allocates nothing and leaves nothing
// behind (STYLE: the loop's step allocates nothing): AnalogAxis::step() through ComediServoIo
// and the LockedComediDevice the hardware rig wraps the board in. Allocations are counted for
// the test's thread only (thread_counting_allocator.cpp).
#include <gtest/gtest.h>

#include <memory>

#include "hw/analog/analog_axis.h"
#include "hw/comedi/comedi_servo_io.h"
#include "hw/comedi/locked_device.h"
#include "hw/comedi/testing/eseries_double.h"

long thread_allocation_count();

namespace ipamacs::hw {
namespace {

TEST(AnalogAxisOnTheSoftwareBoard, TheServoTickAllocatesNothing) {
  auto owned = std::make_unique<ESeriesDouble>();
  ESeriesDouble& card = *owned;
  LockedComediDevice board(std::move(owned));
  ComediServoIo io(board, ComediServoIoConfig{});
  AnalogAxis axis(io, AnalogAxisOptions{});  // the reference stage's card settings
  axis.step();                               // first tick outside the count
  const std::size_t log_entries = card.log().size();
  const std::size_t writes = card.data_writes(), reads = card.data_reads();
  const long probe = thread_allocation_count();
  ::operator delete(::operator new(16));  // the counter does see this thread's allocations
  ASSERT_EQ(thread_allocation_count() - probe, 1);
  constexpr int kTicks = 5000;  // about 2 s at the default 2441 Hz
  const long before = thread_allocation_count();
  for (int n = 0; n < kTicks; ++n) {
    // The encoder dithers by a count, as a stage at rest does: the tick has work to do.
    card.data_write(ESeriesDouble::kGpct1, 0, 0, Aref::kGround, n % 2 == 0 ? 1u : 0u);
    axis.step();
  }
  const long allocations = thread_allocation_count() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_FALSE(axis.faulted()) << axis.fault_message();
  // Every tick read the counter and wrote the AO; the board's record did not grow.
  EXPECT_EQ(card.data_reads() - reads, static_cast<std::size_t>(kTicks));
  EXPECT_EQ(card.data_writes() - writes, static_cast<std::size_t>(2 * kTicks));
  EXPECT_EQ(card.log().size(), log_entries);
}

}  // namespace
}  // namespace ipamacs::hw
