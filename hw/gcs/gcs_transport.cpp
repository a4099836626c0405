#include "hw/gcs/gcs_transport.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <system_error>

namespace ipamacs::hw {
namespace {

using Clock = std::chrono::steady_clock;

std::string errno_text(int e) { return std::generic_category().message(e); }

Clock::time_point deadline_after(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(std::max(seconds, 0.0)));
}

// Waits for `events` on fd until `deadline`; returns revents (0: timed out). EINTR restarts
// with the time left, so a signal neither shortens nor lengthens the wait.
short wait_for(int fd, short events, Clock::time_point deadline, const std::string& name) {
  for (;;) {
    const auto left = deadline - Clock::now();
    const auto ns =
        std::max<long long>(0, std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
    timespec ts{static_cast<time_t>(ns / 1000000000LL), static_cast<long>(ns % 1000000000LL)};
    pollfd p{fd, events, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return p.revents;
    if (r == 0) return 0;
    if (errno != EINTR) throw TransportError(name + ": poll: " + errno_text(errno));
  }
}

void check_open(int fd, const std::string& name) {
  if (fd < 0) throw TransportError(name + ": link is closed");
}

template <typename WriteFn>
void write_all_fd(int fd, const char* data, std::size_t n, double timeout_s,
                  const std::string& name, WriteFn write_fn) {
  check_open(fd, name);
  const Clock::time_point deadline = deadline_after(timeout_s);
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = write_fn(fd, data + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      const short ev = wait_for(fd, POLLOUT, deadline, name);
      if (ev == 0) {
        throw TransportError(name + ": write timed out (" + std::to_string(done) + " of " +
                                 std::to_string(n) + " bytes sent)",
                             true);
      }
      if (ev & (POLLERR | POLLHUP | POLLNVAL)) {
        if (!(ev & POLLOUT)) throw TransportError(name + ": link closed by the controller");
      }
      continue;
    }
    const int e = w < 0 ? errno : EIO;
    if (e == EPIPE || e == ECONNRESET || e == EIO) {
      throw TransportError(name + ": link closed by the controller (" + errno_text(e) + ")");
    }
    throw TransportError(name + ": write: " + errno_text(e));
  }
}

template <typename ReadFn>
std::size_t read_some_fd(int fd, char* out, std::size_t max, double timeout_s,
                         const std::string& name, ReadFn read_fn) {
  check_open(fd, name);
  const Clock::time_point deadline = deadline_after(timeout_s);
  for (;;) {
    const short ev = wait_for(fd, POLLIN, deadline, name);
    if (ev == 0) return 0;
    if (ev & POLLNVAL) throw TransportError(name + ": link is not open");
    const ssize_t r = read_fn(fd, out, max);
    if (r > 0) return static_cast<std::size_t>(r);
    // Readable but nothing to read: a socket's EOF, or a terminal whose other side hung up.
    if (r == 0) throw TransportError(name + ": link closed by the controller");
    if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) {
      if (Clock::now() >= deadline) return 0;
      continue;
    }
    if (errno == EIO || errno == ECONNRESET) {
      throw TransportError(name + ": link closed by the controller (" + errno_text(errno) + ")");
    }
    throw TransportError(name + ": read: " + errno_text(errno));
  }
}

void close_fd(int& fd) {
  if (fd >= 0) {
    ::close(fd);
    fd = -1;
  }
}

speed_t speed_of(int baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      return B0;
  }
}

int parse_port(const std::string& text, const std::string& address, bool listening) {
  if (text.empty() || text.size() > 5 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    throw std::invalid_argument("GCS address '" + address + "': bad port '" + text + "'");
  }
  const int port = std::stoi(text);
  if (port < (listening ? 0 : 1) || port > 65535) {
    throw std::invalid_argument("GCS address '" + address + "': port " + text + " is outside " +
                                (listening ? "0" : "1") + "…65535");
  }
  return port;
}

}  // namespace

// ---- TCP ------------------------------------------------------------------------------------

TcpTransport::TcpTransport(const std::string& host, int port, double connect_timeout_s)
    : name_("tcp " + (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" +
            std::to_string(port)) {
  if (!(connect_timeout_s > 0))
    throw std::invalid_argument(name_ + ": connect timeout must be > 0");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int g = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (g != 0) throw TransportError(name_ + ": cannot resolve host: " + ::gai_strerror(g));
  const Clock::time_point deadline = deadline_after(connect_timeout_s);
  std::string last_error = "no address";
  for (addrinfo* a = found; a != nullptr && fd_ < 0; a = a->ai_next) {
    // The lock first: a controller another ipamacs drives gets no connection from us.
    char numeric[NI_MAXHOST] = "";
    if (::getnameinfo(a->ai_addr, a->ai_addrlen, numeric, sizeof numeric, nullptr, 0,
                      NI_NUMERICHOST) != 0) {
      std::snprintf(numeric, sizeof numeric, "%s", host.c_str());
    }
    const std::string numeric_host = numeric;
    const std::string shown =
        (numeric_host.find(':') != std::string::npos ? "[" + numeric_host + "]" : numeric_host) +
        ":" + std::to_string(port);
    try {
      lock_ = std::make_unique<DeviceLock>(
          device_lock_name("gcs-tcp", numeric_host + "-" + std::to_string(port)), shown,
          "controller");
    } catch (...) {
      ::freeaddrinfo(found);
      throw;
    }
    int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_error = "socket: " + errno_text(errno);
      lock_.reset();
      continue;
    }
    int r = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (r < 0 && errno == EINPROGRESS) {
      const short ev = wait_for(fd, POLLOUT, deadline, name_);
      if (ev == 0) {
        ::close(fd);
        lock_.reset();
        ::freeaddrinfo(found);
        throw TransportError(
            name_ + ": connect timed out after " + std::to_string(connect_timeout_s) + " s", true);
      }
      int so_error = 0;
      socklen_t len = sizeof so_error;
      ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &so_error, &len);
      r = so_error == 0 ? 0 : -1;
      errno = so_error;
    }
    if (r < 0) {
      last_error = "connect: " + errno_text(errno);
      ::close(fd);
      lock_.reset();
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    fd_ = fd;
  }
  ::freeaddrinfo(found);
  if (fd_ < 0) throw TransportError(name_ + ": " + last_error);
}

TcpTransport::~TcpTransport() { close_fd(fd_); }

void TcpTransport::write_all(const char* data, std::size_t n, double timeout_s) {
  write_all_fd(fd_, data, n, timeout_s, name_, [](int fd, const char* p, std::size_t k) {
    return ::send(fd, p, k, MSG_NOSIGNAL);  // a closed peer is an error, not SIGPIPE
  });
}

std::size_t TcpTransport::read_some(char* out, std::size_t max, double timeout_s) {
  return read_some_fd(fd_, out, max, timeout_s, name_,
                      [](int fd, char* p, std::size_t k) { return ::recv(fd, p, k, 0); });
}

void TcpTransport::close() { close_fd(fd_); }

// ---- serial ---------------------------------------------------------------------------------

void SerialOptions::validate() const {
  if (speed_of(baud) == B0) {
    throw std::invalid_argument("serial baud rate " + std::to_string(baud) +
                                " is not a standard rate (1200, 2400, 4800, 9600, 19200, 38400, "
                                "57600, 115200, 230400, 460800, 921600)");
  }
}

SerialTransport::SerialTransport(const std::string& device, const SerialOptions& options)
    : name_("serial " + device) {
  options.validate();
  {
    char real[PATH_MAX];
    const std::string path = ::realpath(device.c_str(), real) ? std::string(real) : device;
    lock_ =
        std::make_unique<DeviceLock>(device_lock_name("gcs-serial", path), device, "controller");
  }
  fd_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw TransportError(name_ + ": cannot open: " + errno_text(errno));
  termios t{};
  if (::tcgetattr(fd_, &t) != 0) {
    const int e = errno;
    close_fd(fd_);
    throw TransportError(name_ + ": not a serial device (tcgetattr: " + errno_text(e) + ")");
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  if (options.rtscts) t.c_cflag |= CRTSCTS;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;  // reads never block: poll() does the waiting
  t.c_cc[VTIME] = 0;
  const speed_t speed = speed_of(options.baud);
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(fd_, TCSANOW, &t) != 0) {
    const int e = errno;
    close_fd(fd_);
    throw TransportError(name_ + ": cannot configure (tcsetattr: " + errno_text(e) + ")");
  }
  ::tcflush(fd_, TCIOFLUSH);  // bytes from before we opened belong to nobody
  name_ += " @" + std::to_string(options.baud);
}

SerialTransport::~SerialTransport() { close_fd(fd_); }

void SerialTransport::write_all(const char* data, std::size_t n, double timeout_s) {
  write_all_fd(fd_, data, n, timeout_s, name_,
               [](int fd, const char* p, std::size_t k) { return ::write(fd, p, k); });
}

std::size_t SerialTransport::read_some(char* out, std::size_t max, double timeout_s) {
  return read_some_fd(fd_, out, max, timeout_s, name_,
                      [](int fd, char* p, std::size_t k) { return ::read(fd, p, k); });
}

void SerialTransport::close() { close_fd(fd_); }

// ---- addresses ------------------------------------------------------------------------------

GcsAddress parse_gcs_address(const std::string& address, bool listening) {
  if (address.empty()) throw std::invalid_argument("GCS address is empty");
  GcsAddress a;
  if (address[0] == '/') {
    a.serial = true;
    a.device_or_host = address;
    return a;
  }
  if (address[0] == '[') {
    const std::size_t close = address.find(']');
    if (close == std::string::npos) {
      throw std::invalid_argument("GCS address '" + address + "': missing ']'");
    }
    a.device_or_host = address.substr(1, close - 1);
    if (close + 1 < address.size()) {
      if (address[close + 1] != ':') {
        throw std::invalid_argument("GCS address '" + address + "': expected ':' after ']'");
      }
      a.port = parse_port(address.substr(close + 2), address, listening);
    }
  } else {
    const std::size_t colon = address.find(':');
    if (colon != std::string::npos && address.find(':', colon + 1) == std::string::npos) {
      a.device_or_host = address.substr(0, colon);
      a.port = parse_port(address.substr(colon + 1), address, listening);
    } else {
      a.device_or_host = address;  // a bare host name, or a bare IPv6 address
    }
  }
  if (a.device_or_host.empty()) {
    throw std::invalid_argument("GCS address '" + address + "': no host");
  }
  return a;
}

std::unique_ptr<Transport> open_transport(const std::string& address, int baud,
                                          double connect_timeout_s) {
  const GcsAddress a = parse_gcs_address(address);
  if (a.serial) {
    SerialOptions o;
    o.baud = baud;
    return std::make_unique<SerialTransport>(a.device_or_host, o);
  }
  return std::make_unique<TcpTransport>(a.device_or_host, a.port, connect_timeout_s);
}

}  // namespace ipamacs::hw
