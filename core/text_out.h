#pragma once
// Fast text output for logs and tables (issue 19: writing a 1 kHz log must cost less than
// simulating it): numbers formatted with std::to_chars — the digits printf gives for "%.Nf"
// and "%.Ng" (both correctly rounded, "nan"/"inf" alike), so files stay byte-identical — and
// rows collected in a buffer that goes to the kernel with few write(2) calls.
//
//   char* p = put_fixed(row, row + sizeof row, 1.5, 6);   // "1.500000"; nullptr: no room
//
//   TextFile out("log.tsv");             // throws std::runtime_error naming the file
//   out.general(t, 9).tab().general(x, 9).newline();
//   out.close();                         // throws on a failed write (disk full, …)
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

namespace ipamacs::core {

/// `v` as "%.{decimals}f" at p (nothing written past end); the end of it, or nullptr.
/// Fast path (about 4× std::to_chars): for decimals ≤ 9 and |v·10^decimals| < 10^12 the
/// scaled value s = v·10^decimals is one correctly rounded product, so its error is below
/// ulp(10^12)/2 ≈ 6·10⁻⁵; unless s lies within 10⁻³ of a rounding tie, nearbyint(s) is then the
/// correctly rounded decimal printf prints (the sign from v, so −10⁻⁹ is "-0.000000" as there).
/// Everything else (near ties, large values, NaN, inf) goes through std::to_chars.
inline char* put_fixed(char* p, char* end, double v, int decimals) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  if (decimals >= 0 && decimals <= 9 && end - p >= 32) {
    const double scaled = v * kPow10[decimals];
    const double r = std::nearbyint(scaled);
    if (std::fabs(scaled) < 1e12 && std::fabs(std::fabs(scaled - r) - 0.5) > 1e-3) {
      unsigned long long digits = static_cast<unsigned long long>(std::fabs(r));
      char tmp[24];
      int n = 0;
      do {
        tmp[n++] = static_cast<char>('0' + digits % 10);
        digits /= 10;
      } while (digits > 0 || n <= decimals);  // at least one digit before the point
      if (std::signbit(v)) *p++ = '-';
      for (int k = n - 1; k >= 0; --k) {
        *p++ = tmp[k];
        if (k == decimals && decimals > 0) *p++ = '.';
      }
      return p;
    }
  }
  const std::to_chars_result r = std::to_chars(p, end, v, std::chars_format::fixed, decimals);
  return r.ec == std::errc() ? r.ptr : nullptr;
}

/// `v` as "%.{digits}g" at p; the end of it, or nullptr.
inline char* put_general(char* p, char* end, double v, int digits) {
  const std::to_chars_result r = std::to_chars(p, end, v, std::chars_format::general, digits);
  return r.ec == std::errc() ? r.ptr : nullptr;
}

/// An integer at p; the end of it, or nullptr.
inline char* put_integer(char* p, char* end, long long v) {
  const std::to_chars_result r = std::to_chars(p, end, v);
  return r.ec == std::errc() ? r.ptr : nullptr;
}

/// A text file written through a 64 KiB buffer. Errors are std::runtime_error naming the file
/// and the system's reason; after one, nothing more is written.
class TextFile {
 public:
  explicit TextFile(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) fail("cannot open for writing");
  }
  ~TextFile() {
    if (fd_ < 0) return;
    try {
      flush();
    } catch (const std::exception&) {  // close() reports; a destructor must not throw
    }
    ::close(fd_);
  }
  TextFile(const TextFile&) = delete;
  TextFile& operator=(const TextFile&) = delete;

  TextFile& fixed(double v, int decimals) {
    room();
    used_ = static_cast<std::size_t>(put_fixed(at(), limit(), v, decimals) - buf_);
    return *this;
  }
  TextFile& general(double v, int digits) {
    room();
    used_ = static_cast<std::size_t>(put_general(at(), limit(), v, digits) - buf_);
    return *this;
  }
  /// An integer as integer(), a floating-point value as general(v, digits) (what an ostream of
  /// that precision writes).
  template <class T>
  TextFile& value(T v, int digits = 9) {
    if constexpr (std::is_integral_v<T>) {
      return integer(static_cast<long long>(v));
    } else {
      return general(static_cast<double>(v), digits);
    }
  }
  TextFile& integer(long long v) {
    room();
    used_ = static_cast<std::size_t>(put_integer(at(), limit(), v) - buf_);
    return *this;
  }
  TextFile& text(std::string_view s) {
    if (s.size() > kSize - used_) flush();
    if (s.size() > kSize) {
      write_out(s.data(), s.size());
    } else {
      std::memcpy(buf_ + used_, s.data(), s.size());
      used_ += s.size();
    }
    return *this;
  }
  TextFile& tab() { return put('\t'); }
  TextFile& newline() { return put('\n'); }
  TextFile& put(char c) {
    if (used_ == kSize) flush();
    buf_[used_++] = c;
    return *this;
  }
  /// Everything so far to the kernel.
  void flush() {
    if (used_ > 0) write_out(buf_, used_);
    used_ = 0;
  }
  /// Flushes and closes; throws if any write failed.
  void close() {
    flush();
    if (::close(fd_) != 0) {
      fd_ = -1;
      fail("cannot close");
    }
    fd_ = -1;
  }

 private:
  static constexpr std::size_t kSize = std::size_t{1} << 16;
  static constexpr std::size_t kNumber = 400;  // the longest number put() writes ("%.Nf" of 1e308)

  char* at() { return buf_ + used_; }
  char* limit() { return buf_ + kSize; }
  void room() {
    if (kSize - used_ < kNumber) flush();
  }
  void write_out(const char* data, std::size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd_, data, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) fail("write failed");
      data += w;
      n -= static_cast<std::size_t>(w);
    }
  }
  [[noreturn]] void fail(const char* what) {
    const int e = errno;
    used_ = 0;
    throw std::runtime_error(path_ + ": " + what + " (" + std::strerror(e ? e : ENOSPC) + ")");
  }

  std::string path_;
  int fd_ = -1;
  std::size_t used_ = 0;
  char buf_[kSize];
};

}  // namespace ipamacs::core
