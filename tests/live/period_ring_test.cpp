#include "live/period_ring.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace ipamacs::live {
namespace {

TEST(PeriodRing, ReadsWhatWasWrittenAndNothingAhead) {
  PeriodRing<3> ring(5);
  EXPECT_EQ(ring.capacity(), 8u);  // rounded up to a power of two
  PeriodRing<3>::Record r{};
  EXPECT_EQ(ring.read(0, r), ReadResult::kNotYet);
  ring.push({1, 2, 3});
  ring.push({4, 5, 6});
  EXPECT_EQ(ring.written(), 2u);
  ASSERT_EQ(ring.read(1, r), ReadResult::kOk);
  EXPECT_EQ(r, (PeriodRing<3>::Record{4, 5, 6}));
  ASSERT_EQ(ring.read(0, r), ReadResult::kOk);
  EXPECT_EQ(r[0], 1);
  EXPECT_EQ(ring.read(2, r), ReadResult::kNotYet);
}

TEST(PeriodRing, AReaderThatFellBehindIsToldWhatItLost) {
  PeriodRing<1> ring(4);
  for (int i = 0; i < 10; ++i) ring.push({static_cast<double>(i)});
  EXPECT_EQ(ring.oldest(), 6u);
  PeriodRing<1>::Record r{};
  EXPECT_EQ(ring.read(5, r), ReadResult::kOverwritten);  // slot 1 now holds record 9
  ASSERT_EQ(ring.read(6, r), ReadResult::kOk);
  EXPECT_EQ(r[0], 6);
  ASSERT_EQ(ring.read(9, r), ReadResult::kOk);
  EXPECT_EQ(r[0], 9);
}

// A writer that never waits and readers racing it: every record a reader accepts is whole
// (each field is the record's number), and records come in order. Run under TSan too.
TEST(PeriodRing, ConcurrentReadersNeverSeeATornRecord) {
  constexpr std::size_t kN = 16;
  constexpr std::uint64_t kRecords = 200000;
  PeriodRing<kN> ring(64);  // small, so the writer laps the readers often
  std::atomic<bool> done{false};
  std::atomic<long> torn{0}, got{0}, lost{0};
  auto reader = [&] {
    std::uint64_t next = 0;
    PeriodRing<kN>::Record r{};
    while (!done.load() || next < ring.written()) {
      const ReadResult res = ring.read(next, r);
      if (res == ReadResult::kNotYet) {
        if (done.load()) break;
        std::this_thread::yield();
        continue;
      }
      if (res == ReadResult::kOverwritten) {
        ++lost;
        next = std::max(next + 1, ring.oldest());
        continue;
      }
      for (std::size_t k = 0; k < kN; ++k) {
        if (r[k] != static_cast<double>(next)) ++torn;
      }
      ++got;
      ++next;
    }
  };
  std::thread a(reader), b(reader);
  for (std::uint64_t i = 0; i < kRecords; ++i) {
    PeriodRing<kN>::Record r;
    r.fill(static_cast<double>(i));
    ring.push(r);
  }
  done.store(true);
  a.join();
  b.join();
  EXPECT_EQ(torn.load(), 0);
  EXPECT_GT(got.load(), 0);
}

}  // namespace
}  // namespace ipamacs::live
