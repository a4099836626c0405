// The per-period path of GcsAxis allocates nothing (STYLE: the loop's step allocates
// nothing): position_mm() (POS?), velocity_mm_s() (the replica) and a changed set_velocity()
// (one deferred write), over loopback TCP to the emulator. Allocations are counted for the
// test's thread only (thread_counting_allocator.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hw/gcs/gcs_axis.h"
#include "hw/gcs/gcs_emulator.h"

long thread_allocation_count();

namespace ipamacs::hw {
namespace {

TEST(GcsAxisPeriod, AllocatesNothing) {
  GcsEmulatorOptions o = emulator_options_for_rig(model::default_rig_params());
  o.power_on_ready = true;
  GcsEmulator emulator(o);
  auto gcs = GcsClient::open("127.0.0.1:" + std::to_string(emulator.listen_tcp("127.0.0.1", 0)));
  GcsAxis axis(gcs, GcsAxisOptions{});
  axis.set_velocity(0.25, 200.0, 200.0);  // first ACC/DEC go out here, outside the count
  const long probe = thread_allocation_count();
  ::operator delete(::operator new(16));  // the counter does see this thread's allocations
  ASSERT_EQ(thread_allocation_count() - probe, 1);
  double sum = 0.0;
  const long before = thread_allocation_count();
  for (int n = 0; n < 200; ++n) {
    sum += axis.position_mm() + axis.velocity_mm_s();
    axis.set_velocity(n % 2 == 0 ? -0.25 : 0.25, 200.0, 200.0);  // changes every period
  }
  sum += axis.position_mm();  // collects the last deferred ERR?
  const long allocations = thread_allocation_count() - before;
  axis.stop(200.0);
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace ipamacs::hw
