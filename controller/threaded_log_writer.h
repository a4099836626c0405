#pragma once
// The 9-column log for real-time runs: write() only copies the row into a
// preallocated single-producer/single-consumer ring (no allocation, no lock, no
// system call), and a writer thread drains the ring to disk through LogWriter every
// millisecond. If the disk cannot keep up and the ring fills, rows are counted as
// dropped (never blocking the loop); finish() (or the destructor) drains the rest and
// joins the thread. Rows reach the disk within ~1 ms of their period. A dropped row or a
// failed write (LogWriter) is reported through failure() to the control loop, which then
// stops the run: the log is complete up to the rows before the fault.
//
//   ThreadedLogWriter log("run.tsv", /*header=*/true);   // throws std::runtime_error
//   program.run(log);
//   log.finish();

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "controller/log_writer.h"

namespace ipamacs::controller {

class ThreadedLogWriter final : public LogSink {
 public:
  ThreadedLogWriter(const std::string& path, bool header, std::size_t capacity = 1 << 16,
                    const std::string& metadata = "");
  ~ThreadedLogWriter() override;
  ThreadedLogWriter(const ThreadedLogWriter&) = delete;
  ThreadedLogWriter& operator=(const ThreadedLogWriter&) = delete;

  void write(const LogRow& row) noexcept override;
  /// Drains the ring, stops the writer thread. Idempotent.
  void finish();
  long rows() const { return file_.rows(); }  ///< rows on disk (after finish(): all)
  long dropped() const { return dropped_.load(); }
  bool ok() const { return failure() == nullptr; }
  /// Safe from the producer's thread while the writer thread runs.
  const char* failure() const noexcept override;

 private:
  void drain();
  LogWriter file_;
  std::vector<LogRow> ring_;
  std::atomic<std::size_t> head_{0}, tail_{0};  // producer writes head_, consumer tail_
  std::atomic<long> dropped_{0};
  std::atomic<bool> write_failed_{false};  // set by the writer thread after file_ failed
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace ipamacs::controller
