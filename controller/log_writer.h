#pragma once
// The 9-column log of SPEC §7.3, streamed to disk: every row is written and flushed
// to the kernel as its period ends, so a crash or Ctrl-C leaves every completed row on
// disk. Columns (TAB-separated): time [s], camera (1/0), X, Y, Z position [mm],
// lateral and normal force [mN], X and Z voltage [V]. An optional '#' header line
// names them (older tools wrote none; readers accept both).
//
//   LogWriter log("run.tsv", /*header=*/true);   // throws std::runtime_error
//   log.write(row);

#include <cstdio>
#include <string>

#include "controller/control_program.h"

namespace ipamacs::controller {

class LogWriter final : public LogSink {
 public:
  LogWriter(const std::string& path, bool header);
  ~LogWriter() override;
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  void write(const LogRow& row) noexcept override;
  long rows() const { return rows_; }
  /// False once a write failed (disk full…); the run's summary reports it.
  bool ok() const { return ok_; }
  static const char* header_line();

 private:
  std::FILE* file_ = nullptr;
  long rows_ = 0;
  bool ok_ = true;
};

}  // namespace ipamacs::controller
