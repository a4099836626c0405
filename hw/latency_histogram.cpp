#include "hw/latency_histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ipamacs::hw {

std::string LatencyStats::text() const {
  char b[256];
  std::snprintf(b, sizeof b,
                "%ld wake-ups: median %.1f µs, p99 %.1f µs, p99.9 %.1f µs, max %.1f µs; %ld "
                "missed deadline%s (longest run %ld)",
                samples, 1e6 * median_s, 1e6 * p99_s, 1e6 * p999_s, 1e6 * max_s, missed,
                missed == 1 ? "" : "s", longest_streak);
  return b;
}

void LatencyHistogram::record(double late_s) {
  const double late = std::max(0.0, late_s);
  const auto bin = static_cast<std::size_t>(std::min(late / kBinS, static_cast<double>(kBins)));
  ++bins_[bin];
  ++count_;
  sum_s_ += late;
  max_s_ = std::max(max_s_, late);
  streak_ = 0;
}

void LatencyHistogram::record_missed(double late_s) {
  const long streak = streak_ + 1;
  record(late_s);  // (resets the streak)
  ++missed_;
  streak_ = streak;
  longest_streak_ = std::max(longest_streak_, streak_);
}

LatencyStats LatencyHistogram::stats() const {
  LatencyStats s;
  s.samples = count_;
  s.max_s = max_s_;
  s.missed = missed_;
  s.longest_streak = longest_streak_;
  if (count_ == 0) return s;
  s.mean_s = sum_s_ / static_cast<double>(count_);
  auto quantile = [&](double q) {
    const auto rank = static_cast<long>(std::ceil(q * static_cast<double>(count_)));
    long seen = 0;
    for (std::size_t b = 0; b < bins_.size(); ++b) {
      seen += bins_[b];
      if (seen >= rank) {
        return b == kBins ? max_s_ : std::min(max_s_, (static_cast<double>(b) + 0.5) * kBinS);
      }
    }
    return max_s_;
  };
  s.median_s = quantile(0.5);
  s.p99_s = quantile(0.99);
  s.p999_s = quantile(0.999);
  return s;
}

void LatencyHistogram::clear() {
  std::fill(bins_.begin(), bins_.end(), 0u);
  count_ = 0;
  max_s_ = sum_s_ = 0.0;
  missed_ = streak_ = longest_streak_ = 0;
}

}  // namespace ipamacs::hw
