#include "controller/log_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "core/text_out.h"

namespace ipamacs::controller {

const char* LogWriter::header_line() {
  return "# time_s\tcamera\tx_mm\ty_mm\tz_mm\tforce_x_mn\tforce_z_mn\tvoltage_x_v\tvoltage_z_v\n";
}

LogWriter::LogWriter(const std::string& path, bool header, int rows_per_write,
                     const std::string& metadata)
    : rows_per_write_(std::clamp(rows_per_write, 1, kMaxRowsPerWrite)) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(path + ": cannot open log file for writing (" + std::strerror(errno) +
                             ")");
  }
  if (header && ((!metadata.empty() && !write_all(metadata.data(), metadata.size())) ||
                 !write_all(header_line(), std::strlen(header_line())))) {
    const std::string why = failure_;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(path + ": cannot write the log header (" + why + ")");
  }
}

LogWriter::~LogWriter() {
  flush();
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

void LogWriter::flush() noexcept {
  if (failed_ || pending_rows_ == 0) return;
  if (write_all(buffer_, used_)) rows_ += pending_rows_;
  pending_rows_ = 0;
  used_ = 0;
}

void LogWriter::write(const LogRow& r) noexcept {
  if (failed_) return;
  // std::to_chars digits (core/text_out.h): the same text as "%.6f\t%d\t%.7f…", faster.
  char* p = buffer_ + used_;
  char* const end = buffer_ + sizeof buffer_;
  p = core::put_fixed(p, end, r.time_s, 6);
  const auto tab = [&p, end]() {
    if (p && p < end) *p++ = '\t';
  };
  tab();
  if (p) p = core::put_integer(p, end, r.camera);
  for (double v : r.position_mm) {
    tab();
    if (p) p = core::put_fixed(p, end, v, 7);
  }
  for (double v : r.force_mn) {
    tab();
    if (p) p = core::put_fixed(p, end, v, 6);
  }
  for (double v : r.volts) {
    tab();
    if (p) p = core::put_fixed(p, end, v, 7);
  }
  if (!p || p >= end || static_cast<std::size_t>(p - (buffer_ + used_)) > kMaxRowBytes) {
    std::snprintf(failure_, sizeof failure_, "log row could not be formatted");
    failed_ = true;
    return;
  }
  *p++ = '\n';
  used_ = static_cast<std::size_t>(p - buffer_);
  if (++pending_rows_ >= rows_per_write_) flush();
}

}  // namespace ipamacs::controller
