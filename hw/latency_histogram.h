#pragma once
// Wake-up lateness of a periodic loop (actual wake-up − deadline), recorded without
// allocating: 1 µs bins up to 100 ms (the last bin collects everything beyond), plus
// the exact maximum. Percentiles are read from the bins (to ±1 µs); a deadline that
// had already passed when the loop went to sleep counts as missed.
//
//   LatencyHistogram h;            // allocates its bins once, here
//   h.record(late_s);              // in the loop: no allocation, no locking
//   LatencyStats s = h.stats(0.001);

#include <cstdint>
#include <string>
#include <vector>

namespace ipamacs::hw {

struct LatencyStats {
  long samples = 0;
  double median_s = 0.0, p99_s = 0.0, p999_s = 0.0, max_s = 0.0, mean_s = 0.0;
  long missed = 0;           ///< deadlines already passed when the loop asked to sleep
  long longest_streak = 0;   ///< most consecutive missed deadlines
  std::string text() const;  ///< "median 52 µs, p99 …, max …; 0 missed"
};

class LatencyHistogram {
 public:
  static constexpr double kBinS = 1e-6;
  static constexpr std::size_t kBins = 100000;  // 100 ms

  LatencyHistogram() : bins_(kBins + 1, 0) {}
  /// One wake-up `late_s` after its deadline (negative values count as 0).
  void record(double late_s);
  /// A deadline that had passed before the loop could sleep.
  void record_missed(double late_s);
  LatencyStats stats() const;
  /// Consecutive missed deadlines up to the latest wake-up.
  long current_streak() const { return streak_; }
  void clear();

 private:
  std::vector<std::uint32_t> bins_;
  long count_ = 0;
  double max_s_ = 0.0, sum_s_ = 0.0;
  long missed_ = 0, streak_ = 0, longest_streak_ = 0;
};

}  // namespace ipamacs::hw
