#pragma once
// A lock-free ring of fixed-size records with one writer and any number of readers that never
// hold the writer up: the control loop publishes each period's record, the live view's server
// threads read what they have not seen yet. A reader that falls behind by more than the
// capacity loses the overwritten records (and is told so); the writer never waits.
//
// Each slot is a seqlock: the writer marks it odd (being written), stores the fields, then
// marks it with the record's completed sequence number; a reader copies the fields and keeps
// the copy only if the slot's mark was that number before and after. Every field is a
// std::atomic<double>, stored with release and loaded with acquire: a reader that sees any
// field of a newer write then sees that write's odd mark on its second look, so a torn read is
// detected, never a data race; no fences (which ThreadSanitizer does not model), and on x86
// these are plain moves.
//
//   PeriodRing<4> ring(1024);
//   ring.push({t, x, y, z});                       // the loop
//   std::uint64_t next = 0; std::array<double, 4> r;
//   while (ring.read(next, r) == ReadResult::kOk) ++next;   // a reader

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace ipamacs::live {

enum class ReadResult {
  kOk,           ///< the record was copied
  kNotYet,       ///< not written yet
  kOverwritten,  ///< the writer has gone round since: this record is lost to this reader
};

template <std::size_t N>
class PeriodRing {
 public:
  using Record = std::array<double, N>;

  /// `capacity` is rounded up to a power of two (at least 2).
  explicit PeriodRing(std::size_t capacity) {
    std::size_t c = 2;
    while (c < capacity) c <<= 1;
    mask_ = c - 1;
    slots_ = std::make_unique<Slot[]>(c);
  }

  std::size_t capacity() const { return mask_ + 1; }
  /// Records published so far (the next record's index).
  std::uint64_t written() const { return written_.load(std::memory_order_acquire); }

  /// The writer (one thread only). Wait-free; does not allocate.
  void push(const Record& r) noexcept {
    const std::uint64_t i = written_.load(std::memory_order_relaxed);
    Slot& s = slots_[i & mask_];
    s.seq.store(2 * i + 1, std::memory_order_relaxed);
    for (std::size_t k = 0; k < N; ++k) s.v[k].store(r[k], std::memory_order_release);
    s.seq.store(2 * i + 2, std::memory_order_release);
    written_.store(i + 1, std::memory_order_release);
  }

  /// Record number `i` (0-based) into `out`, if it is still there.
  ReadResult read(std::uint64_t i, Record& out) const noexcept {
    if (i >= written()) return ReadResult::kNotYet;
    const Slot& s = slots_[i & mask_];
    const std::uint64_t before = s.seq.load(std::memory_order_acquire);
    if (before != 2 * i + 2)
      return before < 2 * i + 2 ? ReadResult::kNotYet : ReadResult::kOverwritten;
    for (std::size_t k = 0; k < N; ++k) out[k] = s.v[k].load(std::memory_order_acquire);
    const std::uint64_t after = s.seq.load(std::memory_order_relaxed);
    return after == before ? ReadResult::kOk : ReadResult::kOverwritten;
  }

  /// The oldest record a reader can still get.
  std::uint64_t oldest() const {
    const std::uint64_t w = written();
    return w > capacity() ? w - capacity() : 0;
  }

 private:
  struct Slot {
    std::atomic<std::uint64_t> seq{0};
    std::array<std::atomic<double>, N> v{};
  };
  std::unique_ptr<Slot[]> slots_;
  std::size_t mask_ = 1;
  std::atomic<std::uint64_t> written_{0};
};

}  // namespace ipamacs::live
