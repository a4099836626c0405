#include "controller/log_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace ipamacs::controller {

const char* LogWriter::header_line() {
  return "# time_s\tcamera\tx_mm\ty_mm\tz_mm\tforce_x_mn\tforce_z_mn\tvoltage_x_v\tvoltage_z_v\n";
}

LogWriter::LogWriter(const std::string& path, bool header) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(path + ": cannot open log file for writing (" + std::strerror(errno) +
                             ")");
  }
  if (header && !write_all(header_line(), std::strlen(header_line()))) {
    const std::string why = failure_;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(path + ": cannot write the log header (" + why + ")");
  }
}

LogWriter::~LogWriter() {
  if (fd_ >= 0) ::close(fd_);
}

bool LogWriter::write_all(const char* data, std::size_t size) noexcept {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, data + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    const int err = n < 0 ? errno : ENOSPC;
    std::snprintf(failure_, sizeof failure_, "log write failed: %s", std::strerror(err));
    // Cut a partial row off again, so the file ends with a complete row.
    if (done > 0 && ::ftruncate(fd_, static_cast<off_t>(bytes_)) == 0) {
      (void)::lseek(fd_, static_cast<off_t>(bytes_), SEEK_SET);
    }
    failed_ = true;
    return false;
  }
  bytes_ += static_cast<long long>(size);
  return true;
}

void LogWriter::write(const LogRow& r) noexcept {
  if (failed_) return;
  char line[320];
  const int n =
      std::snprintf(line, sizeof line, "%.6f\t%d\t%.7f\t%.7f\t%.7f\t%.6f\t%.6f\t%.7f\t%.7f\n",
                    r.time_s, r.camera, r.position_mm[0], r.position_mm[1], r.position_mm[2],
                    r.force_mn[0], r.force_mn[1], r.volts[0], r.volts[1]);
  if (n <= 0 || n >= static_cast<int>(sizeof line)) {
    std::snprintf(failure_, sizeof failure_, "log row could not be formatted");
    failed_ = true;
    return;
  }
  if (write_all(line, static_cast<std::size_t>(n))) ++rows_;
}

}  // namespace ipamacs::controller
