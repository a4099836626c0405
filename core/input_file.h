#pragma once
// Reading an input file with bounded resources: the one rule every reader of ipamacs follows
// (pattern, calibration and gains files in controller/, logs in identification/, issue 13).
//
//  - Only a regular file or a pipe (FIFO, `<(cmd)`, /dev/stdin when it is a pipe) is read; a
//    named FIFO is read like `cat` reads it, waiting for its writer.
//    A directory, a character or block device (/dev/zero, /dev/ttyS0), a socket is refused
//    before it is opened, so nothing blocks or streams without end.
//  - A regular file above the size limit is refused before a byte is read:
//      "big.txt: is 17000000 bytes, above the limit of 16777216 bytes (16 MiB) for a pattern file"
//    A pipe (its size is unknown) is read up to the limit; one byte more and it is refused:
//      "fifo: is more than 16777216 bytes (16 MiB), the limit for a pattern file"
//    A regular file that grows while being read is treated like a pipe.
//  - A UTF-8 byte-order mark (EF BB BF) at the start is skipped by strip_utf8_bom(): editors on
//    Windows write one, it carries no meaning, and columns then count from after it.
//
// Errors are InputFileError: what() is "path: message", message() the part after "path: ".
// Readers turn it into their own error type (ParseError, LogError) with the same text.
//
//   std::string text = core::read_input_file(path, {16u << 20, "pattern"});
//   core::InputStream in(path, {2ull << 30, "log"});   // then in.read(buf, n) until 0

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/data_dir.h"

namespace ipamacs::core {

/// The limits of one kind of input file.
struct InputLimits {
  std::uint64_t max_bytes = 0;  ///< the largest accepted file [bytes]
  const char* kind = "input";   ///< "pattern", "calibration", "gains", "log": for messages
};

class InputFileError : public std::runtime_error {
 public:
  InputFileError(const std::string& path, std::string message)
      : std::runtime_error(path + ": " + message), message_(std::move(message)) {}
  /// The message without the "path: " prefix.
  const std::string& message() const { return message_; }

 private:
  std::string message_;
};

/// "16777216 bytes (16 MiB)": the limit as a user reads it.
inline std::string describe_bytes(std::uint64_t n) {
  std::string s = std::to_string(n) + " bytes";
  if (n >= (1u << 20) && n % (1u << 20) == 0) {
    s += " (" + std::to_string(n >> 20) + " MiB)";
  } else if (n >= (1u << 10) && n % (1u << 10) == 0) {
    s += " (" + std::to_string(n >> 10) + " KiB)";
  }
  return s;
}

/// "is N bytes, above the limit of M bytes (… MiB) for a <kind> file": the message for a file
/// or a text given to a parser directly that is too large.
inline std::string size_limit_message(std::uint64_t size, const InputLimits& limits) {
  return "is " + std::to_string(size) + " bytes, above the limit of " +
         describe_bytes(limits.max_bytes) + " for a " + limits.kind + " file";
}

/// An open input file, read in chunks; the checks above are made by the constructor.
class InputStream {
 public:
  /// `path` as given, or in the ipamacs data where it is not found as given (core/data_dir.h).
  InputStream(const std::string& path, InputLimits limits) : path_(path), limits_(limits) {
    const std::string found = find_input(path);
    struct stat st {};
    if (::stat(found.c_str(), &st) != 0) fail_errno("cannot open file");
    check_type(st.st_mode);
    // A FIFO is opened like `cat` does: waiting for its writer (process substitution has
    // one already). Anything else is opened without blocking.
    const bool fifo = S_ISFIFO(st.st_mode);
    fd_ = ::open(found.c_str(), O_RDONLY | O_CLOEXEC | (fifo ? 0 : O_NONBLOCK));
    if (fd_ < 0) fail_errno("cannot open file for reading");
    try {
      if (::fstat(fd_, &st) != 0) fail_errno("cannot read file");
      check_type(st.st_mode);  // the same file as stat() saw, or refused
      if (S_ISFIFO(st.st_mode)) {
        const int flags = ::fcntl(fd_, F_GETFL);
        if (flags >= 0) ::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK);
      } else if (static_cast<std::uint64_t>(st.st_size) > limits_.max_bytes) {
        throw InputFileError(path_,
                             size_limit_message(static_cast<std::uint64_t>(st.st_size), limits_));
      }
    } catch (...) {
      ::close(fd_);  // the destructor does not run for a throwing constructor
      throw;
    }
  }
  ~InputStream() {
    if (fd_ >= 0) ::close(fd_);
  }
  InputStream(const InputStream&) = delete;
  InputStream& operator=(const InputStream&) = delete;

  const std::string& path() const { return path_; }

  /// Reads up to n bytes into buf; 0 at the end of the file. Throws InputFileError on a read
  /// error or once more than max_bytes have been read.
  std::size_t read(char* buf, std::size_t n) {
    for (;;) {
      const ssize_t got = ::read(fd_, buf, n);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) fail_errno("cannot read file");
      total_ += static_cast<std::uint64_t>(got);
      if (total_ > limits_.max_bytes) {
        throw InputFileError(path_, std::string("is more than ") +
                                        describe_bytes(limits_.max_bytes) + ", the limit for a " +
                                        limits_.kind + " file");
      }
      return static_cast<std::size_t>(got);
    }
  }

 private:
  void check_type(mode_t mode) const {
    if (S_ISREG(mode) || S_ISFIFO(mode)) return;
    const char* what = S_ISDIR(mode)    ? "a directory"
                       : S_ISCHR(mode)  ? "a character device"
                       : S_ISBLK(mode)  ? "a block device"
                       : S_ISSOCK(mode) ? "a socket"
                                        : "not a regular file";
    throw InputFileError(path_, std::string("cannot read a ") + limits_.kind + " file from " +
                                    what + " (expected a regular file or a pipe)");
  }
  [[noreturn]] void fail_errno(const char* what) const {
    throw InputFileError(path_, std::string(what) + " (" + std::strerror(errno) + ")");
  }

  std::string path_;
  InputLimits limits_;
  int fd_ = -1;
  std::uint64_t total_ = 0;
};

/// The whole file at `path`, checked as above. Throws InputFileError.
inline std::string read_input_file(const std::string& path, InputLimits limits) {
  InputStream in(path, limits);
  std::string text;
  char buf[1 << 16];
  for (std::size_t n; (n = in.read(buf, sizeof buf)) > 0;) text.append(buf, n);
  return text;
}

/// Whether `text` starts with a UTF-8 byte-order mark.
inline bool has_utf8_bom(const std::string& text) { return text.rfind("\xEF\xBB\xBF", 0) == 0; }

/// `text` without a leading UTF-8 byte-order mark (unchanged if it has none).
inline std::string strip_utf8_bom(std::string text) {
  if (has_utf8_bom(text)) text.erase(0, 3);
  return text;
}

}  // namespace ipamacs::core
