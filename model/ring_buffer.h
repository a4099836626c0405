#pragma once
// Fixed-capacity FIFO for hardware-like read-outs (DAQ samples, trigger edges): the
// storage is allocated once; when full, the oldest entry is dropped and counted, as
// a card's FIFO overruns.
//
//   RingBuffer<double> edges(1024);
//   edges.push(0.02);
//   std::size_t n = edges.read(out, 16);

#include <algorithm>
#include <cstddef>
#include <vector>

namespace ipamacs::model {

template <typename T>
class RingBuffer {
 public:
  explicit RingBuffer(std::size_t capacity) : data_(std::max<std::size_t>(capacity, 1)) {}

  void push(const T& value) {
    if (count_ == data_.size()) {  // full: drop the oldest
      head_ = (head_ + 1) % data_.size();
      --count_;
      ++dropped_;
    }
    data_[(head_ + count_++) % data_.size()] = value;
  }
  /// Moves up to `max` entries, oldest first, into `out`; returns how many.
  std::size_t read(T* out, std::size_t max) {
    const std::size_t n = std::min(max, count_);
    for (std::size_t k = 0; k < n; ++k) out[k] = data_[(head_ + k) % data_.size()];
    head_ = (head_ + n) % data_.size();
    count_ -= n;
    return n;
  }
  /// The k-th oldest entry, k < size() (not removed).
  const T& peek(std::size_t k) const { return data_[(head_ + k) % data_.size()]; }
  std::size_t size() const { return count_; }
  std::size_t dropped() const { return dropped_; }

 private:
  std::vector<T> data_;
  std::size_t head_ = 0, count_ = 0, dropped_ = 0;
};

}  // namespace ipamacs::model
