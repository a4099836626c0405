#pragma once
// The 9-column log of docs/file_formats.md#log, streamed to disk. With rows_per_write = 1 (the
// default) every row goes to the kernel with one write(2) as its period ends, so a crash or
// Ctrl-C leaves every completed row on disk. A larger value collects that many rows per
// write(2) (a simulated run, where one system call per row would cost more than the period's
// simulation: the run session uses 64; the writer thread of ThreadedLogWriter flushes after
// each batch it takes); flush() and the destructor write what is collected. Numbers are
// formatted with std::to_chars digits (core/text_out.h), the same text as printf's.
// Columns (TAB-separated): time [s], camera (1/0), X, Y, Z position [mm], lateral and normal
// force [mN], X and Z voltage [V]. An optional '#' header line names them (older tools wrote
// none; readers accept both).
//
// A row that cannot be written whole (disk full, /dev/full, an I/O error) is a fault: the
// file is cut back to the last complete row (where the file can be truncated), no further
// row is written, and failure() names the error, so the control program stops the run. The
// log is then complete up to the row before the failure; it never ends mid-row.
//
//   LogWriter log("run.tsv", /*header=*/true);   // throws std::runtime_error
//   log.write(row);
//   if (log.failure()) ...

#include <string>

#include "controller/control_program.h"

namespace ipamacs::controller {

class LogWriter final : public LogSink {
 public:
  /// Creates or truncates `path`; throws std::runtime_error naming it (cannot open, or the
  /// header cannot be written).
  /// With `header`, `metadata` ("# key: value" lines, docs/file_formats.md#log-metadata) goes
  /// before the column names.
  LogWriter(const std::string& path, bool header, int rows_per_write = 1,
            const std::string& metadata = "");
  ~LogWriter() override;
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  void write(const LogRow& row) noexcept override;
  /// The rows collected so far to the kernel (a failure then shows in failure()).
  void flush() noexcept;
  const char* failure() const noexcept override { return failed_ ? failure_ : nullptr; }
  long rows() const { return rows_; }  ///< rows complete on disk
  bool ok() const { return !failed_; }
  static const char* header_line();

 private:
  static constexpr int kMaxRowsPerWrite = 256;
  static constexpr std::size_t kMaxRowBytes = 320;
  bool write_all(const char* data, std::size_t size) noexcept;
  int fd_ = -1;
  int rows_per_write_ = 1;
  int pending_rows_ = 0;
  std::size_t used_ = 0;
  char buffer_[kMaxRowsPerWrite * kMaxRowBytes + kMaxRowBytes];
  long rows_ = 0;
  long long bytes_ = 0;  // file size after the last complete row
  bool failed_ = false;
  char failure_[160] = {};
};

}  // namespace ipamacs::controller
