#include "controller/log_writer.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace ipamacs::controller {

const char* LogWriter::header_line() {
  return "# time_s\tcamera\tx_mm\ty_mm\tz_mm\tforce_x_mn\tforce_z_mn\tvoltage_x_v\tvoltage_z_v\n";
}

LogWriter::LogWriter(const std::string& path, bool header) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) {
    throw std::runtime_error(path + ": cannot open log file for writing (" + std::strerror(errno) +
                             ")");
  }
  if (header) ok_ = std::fputs(header_line(), file_) >= 0 && std::fflush(file_) == 0;
}

LogWriter::~LogWriter() {
  if (file_) std::fclose(file_);
}

void LogWriter::write(const LogRow& r) noexcept {
  char line[320];
  const int n =
      std::snprintf(line, sizeof line, "%.6f\t%d\t%.7f\t%.7f\t%.7f\t%.6f\t%.6f\t%.7f\t%.7f\n",
                    r.time_s, r.camera, r.position_mm[0], r.position_mm[1], r.position_mm[2],
                    r.force_mn[0], r.force_mn[1], r.volts[0], r.volts[1]);
  if (n <= 0 ||
      std::fwrite(line, 1, static_cast<std::size_t>(n), file_) != static_cast<std::size_t>(n) ||
      std::fflush(file_) != 0) {
    ok_ = false;
  }
  ++rows_;
}

}  // namespace ipamacs::controller
