#include "controller/threaded_log_writer.h"

#include <chrono>
#include <stdexcept>

namespace ipamacs::controller {

ThreadedLogWriter::ThreadedLogWriter(const std::string& path, bool header, std::size_t capacity,
                                     const std::string& metadata)
    : file_(path, header, 256, metadata), ring_(capacity + 1) {
  if (capacity == 0) throw std::invalid_argument("log ring capacity must be > 0");
  thread_ = std::thread([this]() {
    while (!stop_.load(std::memory_order_acquire)) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    drain();
  });
}

ThreadedLogWriter::~ThreadedLogWriter() { finish(); }

void ThreadedLogWriter::write(const LogRow& row) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t next = (head + 1) % ring_.size();
  if (next == tail_.load(std::memory_order_acquire)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  ring_[head] = row;
  head_.store(next, std::memory_order_release);
}

void ThreadedLogWriter::drain() {
  std::size_t tail = tail_.load(std::memory_order_relaxed);
  const std::size_t head = head_.load(std::memory_order_acquire);
  while (tail != head) {
    file_.write(ring_[tail]);
    tail = (tail + 1) % ring_.size();
    tail_.store(tail, std::memory_order_release);
  }
  file_.flush();  // what this wake-up took goes to the kernel now, in one write(2)
  if (!file_.ok()) write_failed_.store(true, std::memory_order_release);
}

const char* ThreadedLogWriter::failure() const noexcept {
  if (write_failed_.load(std::memory_order_acquire)) return file_.failure();
  if (dropped_.load(std::memory_order_relaxed) > 0) {
    return "log rows dropped: the log writer thread did not keep up with the control loop";
  }
  return nullptr;
}

void ThreadedLogWriter::finish() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_release);
  thread_.join();
}

}  // namespace ipamacs::controller
