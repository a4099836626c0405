#include "controller/smoothing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ipamacs::controller {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool all_finite(const double* x, std::size_t m) {
  for (std::size_t i = 0; i < m; ++i) {
    if (!std::isfinite(x[i])) return false;
  }
  return true;
}

double mean_of(const double* x, std::size_t m) {
  double sum = 0;
  for (std::size_t i = 0; i < m; ++i) sum += x[i];
  return sum / static_cast<double>(m);
}

}  // namespace

SmoothingKind parse_smoothing_kind(const std::string& text) {
  if (text == "mean") return SmoothingKind::kMean;
  if (text == "median") return SmoothingKind::kMedian;
  if (text == "lowpass") return SmoothingKind::kLowPass;
  throw std::invalid_argument("unknown smoothing kind '" + text +
                              "' (expected mean, median or lowpass)");
}

double smoothing_delay_s(SmoothingKind kind, double window_samples, double sample_rate_hz,
                         double cutoff_hz) {
  const double window = (std::max(window_samples, 1.0) - 1) / (2 * sample_rate_hz);
  return kind == SmoothingKind::kLowPass ? window + 1 / (2 * M_PI * cutoff_hz) : window;
}

const char* smoothing_kind_name(SmoothingKind kind) {
  switch (kind) {
    case SmoothingKind::kMean:
      return "mean";
    case SmoothingKind::kMedian:
      return "median";
    case SmoothingKind::kLowPass:
      return "lowpass";
  }
  return "?";
}

ForceSmoother::ForceSmoother(SmoothingKind kind, double period_s, double cutoff_hz,
                             std::size_t max_samples, std::size_t use_last_n, bool across_periods)
    : kind_(kind), alpha_(1), max_samples_(max_samples), use_last_n_(use_last_n) {
  if (!(std::isfinite(period_s) && period_s > 0)) {
    throw std::invalid_argument("smoothing period_s must be a finite number > 0, got " +
                                std::to_string(period_s));
  }
  if (kind == SmoothingKind::kLowPass && !(std::isfinite(cutoff_hz) && cutoff_hz > 0)) {
    throw std::invalid_argument("low-pass smoothing cutoff_hz must be a finite number > 0, got " +
                                std::to_string(cutoff_hz));
  }
  if (max_samples == 0) throw std::invalid_argument("smoothing max_samples must be >= 1, got 0");
  if (std::isfinite(cutoff_hz) && cutoff_hz > 0) {
    alpha_ = period_s / (1 / (2 * kPi * cutoff_hz) + period_s);
  }
  if (across_periods) {
    if (use_last_n == 0) {
      throw std::invalid_argument("smoothing across periods needs use_last_n >= 1 (the window)");
    }
    history_.resize(use_last_n);
    scratch_.resize(use_last_n);
    max_samples_ = std::max(max_samples_, use_last_n);
  }
  if (kind == SmoothingKind::kMedian) buffer_.resize(max_samples_);
}

double ForceSmoother::update(const double* samples, std::size_t n) {
  if (n == 0 || samples == nullptr) return value_;
  std::size_t m = std::min(n, max_samples_);
  if (use_last_n_ > 0) m = std::min(m, use_last_n_);
  const double* window = samples + (n - m);
  if (!history_.empty() && m < use_last_n_) {
    // Fewer than the window in this period: the newest use_last_n_ samples across periods, in
    // order, from the ring (the oldest first) into the scratch, then this period's.
    const std::size_t cap = history_.size();
    for (std::size_t i = 0; i < m; ++i) {
      history_[(history_head_ + history_size_) % cap] = window[i];
      if (history_size_ < cap) {
        ++history_size_;
      } else {
        history_head_ = (history_head_ + 1) % cap;
      }
    }
    for (std::size_t i = 0; i < history_size_; ++i) {
      scratch_[i] = history_[(history_head_ + i) % cap];
    }
    window = scratch_.data();
    m = history_size_;
  } else if (!history_.empty()) {
    // A whole window in this period: the ring restarts from its newest samples.
    std::copy(window, window + m, history_.begin());
    history_head_ = 0;
    history_size_ = m;
  }
  if (!all_finite(window, m)) {
    value_ = std::numeric_limits<double>::quiet_NaN();
    has_value_ = true;
    return value_;
  }
  switch (kind_) {
    case SmoothingKind::kMean:
      value_ = mean_of(window, m);
      break;
    case SmoothingKind::kMedian:
      value_ = median_of_window(window, m);
      break;
    case SmoothingKind::kLowPass: {
      const double u = mean_of(window, m);
      value_ = has_value_ ? alpha_ * u + (1 - alpha_) * value_ : u;
      break;
    }
  }
  has_value_ = true;
  return value_;
}

double ForceSmoother::median_of_window(const double* window, std::size_t m) {
  double* b = buffer_.data();
  std::copy(window, window + m, b);
  const std::size_t mid = m / 2;
  std::nth_element(b, b + mid, b + m);
  if (m % 2 == 1) return b[mid];
  // nth_element leaves the lower half ≤ b[mid]: its largest is the other middle value.
  const double lower = *std::max_element(b, b + mid);
  return 0.5 * (lower + b[mid]);
}

void ForceSmoother::reset() {
  value_ = 0;
  has_value_ = false;
  history_head_ = history_size_ = 0;
}

void ForceSmoother::seed(double value) {
  value_ = value;
  has_value_ = true;
}

}  // namespace ipamacs::controller
