#include "hw/gcs/gcs_emulator.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include "core/number_format.h"
#include "hw/gcs/gcs_client.h"
#include "hw/gcs/gcs_interpreter.h"

namespace ipamacs::hw {
namespace {

constexpr int kAxes = GcsInterpreter::kAxes;
constexpr std::size_t kMaxLine = 1024;  // longer input without LF: error 3, discarded

double mono_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string errno_text(int e) { return std::generic_category().message(e); }

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

struct Connection {
  int fd = -1;
  bool pty = false;
  std::string in;
  std::deque<std::pair<double, std::string>> out;  // (due time, bytes), in order
  bool closed = false;
};

}  // namespace

struct GcsEmulator::Impl {
  GcsEmulatorOptions options;
  mutable std::mutex mutex;
  double origin_s = mono_s();
  GcsInterpreter interpreter{options, origin_s};  // validates the options
  double delay_s = 0;
  int listen_fd = -1;
  int pty_slave_fd = -1;  // kept open so the pty survives clients closing it
  std::vector<Connection> connections;
  int wake_fd = -1;
  std::atomic<bool> stopping{false};
  std::atomic<bool> realtime{false};
  long accepted = 0;
  std::thread thread;

  explicit Impl(GcsEmulatorOptions o) : options(std::move(o)) {
    wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd < 0) throw std::runtime_error("GCS emulator: eventfd: " + errno_text(errno));
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    stopping = true;
    wake();
    if (thread.joinable()) thread.join();
    for (Connection& c : connections) ::close(c.fd);
    if (listen_fd >= 0) ::close(listen_fd);
    if (pty_slave_fd >= 0) ::close(pty_slave_fd);
    ::close(wake_fd);
  }

  void wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t w = ::write(wake_fd, &one, sizeof one);
  }

  // ---- model time ---------------------------------------------------------------------
  void advance() { interpreter.advance_to(mono_s() - origin_s); }

  // ---- I/O ----------------------------------------------------------------------------
  void queue_answer(Connection& c, std::string answer, double now) {
    if (answer.empty() || std::isinf(delay_s)) return;
    double due = now + delay_s;
    if (!c.out.empty()) due = std::max(due, c.out.back().first);  // answers keep their order
    c.out.emplace_back(due, std::move(answer));
  }

  void read_from(Connection& c, double now) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(c.fd, buf, sizeof buf);
      if (n > 0) {
        c.in.append(buf, static_cast<std::size_t>(n));
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
      if (!c.pty) c.closed = true;  // EOF or error: the client went away
      break;
    }
    std::size_t start = 0;
    for (;;) {
      const std::size_t lf = c.in.find('\n', start);
      if (lf == std::string::npos) break;
      std::string_view line(c.in.data() + start, lf - start);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      queue_answer(c, interpreter.execute(line), now);
      start = lf + 1;
    }
    c.in.erase(0, start);
    if (c.in.size() > kMaxLine) {
      c.in.clear();
      interpreter.set_error(3);  // PI_CNTR_COMMAND_TOO_LONG
    }
  }

  void write_to(Connection& c, double now) {
    while (!c.out.empty() && c.out.front().first <= now) {
      std::string& bytes = c.out.front().second;
      const ssize_t w = c.pty ? ::write(c.fd, bytes.data(), bytes.size())
                              : ::send(c.fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (w > 0) {
        bytes.erase(0, static_cast<std::size_t>(w));
        if (bytes.empty()) c.out.pop_front();
        continue;
      }
      if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
      if (!c.pty) c.closed = true;
      return;
    }
  }

  void accept_clients() {
    for (;;) {
      const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      Connection c;
      c.fd = fd;
      connections.push_back(std::move(c));
      ++accepted;
    }
  }

  void run() {
    if (options.realtime_priority > 0) {  // where permitted; otherwise normal scheduling
      sched_param p{};
      p.sched_priority = options.realtime_priority;
      realtime = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p) == 0;
    }
    std::vector<pollfd> fds;
    while (!stopping) {
      double timeout_s = 0.002;  // the model keeps pace with the clock between commands
      {
        std::lock_guard<std::mutex> lock(mutex);
        fds.clear();
        fds.push_back({wake_fd, POLLIN, 0});
        if (listen_fd >= 0) fds.push_back({listen_fd, POLLIN, 0});
        const double now = mono_s();
        for (const Connection& c : connections) {
          short ev = POLLIN;
          if (!c.out.empty()) {
            // Due: wait for room to write (a timeout of 0 would spin while the client does
            // not read, on SCHED_FIFO at that); not yet: wake up when it is.
            if (c.out.front().first <= now) {
              ev |= POLLOUT;
            } else {
              timeout_s = std::min(timeout_s, c.out.front().first - now);
            }
          }
          fds.push_back({c.fd, ev, 0});
        }
      }
      const long ns = static_cast<long>(timeout_s * 1e9);
      timespec ts{ns / 1000000000L, ns % 1000000000L};
      ::ppoll(fds.data(), fds.size(), &ts, nullptr);
      std::lock_guard<std::mutex> lock(mutex);
      std::uint64_t drained;
      while (::read(wake_fd, &drained, sizeof drained) > 0) {
      }
      advance();
      const double now = mono_s();
      if (listen_fd >= 0) accept_clients();
      for (Connection& c : connections) {
        read_from(c, now);
        write_to(c, now);
      }
      for (Connection& c : connections) {
        if (c.closed) ::close(c.fd);
      }
      connections.erase(std::remove_if(connections.begin(), connections.end(),
                                       [](const Connection& c) { return c.closed; }),
                        connections.end());
    }
  }

  void close_all_clients() {
    for (Connection& c : connections) ::close(c.fd);
    connections.clear();
    if (pty_slave_fd >= 0) {
      ::close(pty_slave_fd);
      pty_slave_fd = -1;
    }
  }
};

GcsEmulator::GcsEmulator(GcsEmulatorOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}

GcsEmulator::GcsEmulator() : GcsEmulator(emulator_options_for_rig(model::default_rig_params())) {}

GcsEmulator::~GcsEmulator() = default;

int GcsEmulator::listen_tcp(const std::string& address, int port) {
  const std::string where = "GCS emulator: listen on " + address + ":" + std::to_string(port);
  if (port < 0 || port > 65535) throw std::invalid_argument(where + ": bad port");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const int g = ::getaddrinfo(address.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (g != 0) throw std::runtime_error(where + ": " + ::gai_strerror(g));
  const int fd = ::socket(found->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    ::freeaddrinfo(found);
    throw std::runtime_error(where + ": socket: " + errno_text(errno));
  }
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, found->ai_addr, found->ai_addrlen) != 0 || ::listen(fd, 8) != 0) {
    const int e = errno;
    ::freeaddrinfo(found);
    ::close(fd);
    throw std::runtime_error(where + ": " + errno_text(e));
  }
  ::freeaddrinfo(found);
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  const int bound_port = bound.ss_family == AF_INET6
                             ? ntohs(reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port)
                             : ntohs(reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (impl_->listen_fd >= 0) {
    ::close(fd);
    throw std::runtime_error(where + ": the emulator is already listening");
  }
  impl_->listen_fd = fd;
  impl_->wake();
  return bound_port;
}

std::string GcsEmulator::open_pty() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) throw std::runtime_error("GCS emulator: posix_openpt: " + errno_text(errno));
  char name[128];
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0 ||
      ::ptsname_r(master, name, sizeof name) != 0) {
    const int e = errno;
    ::close(master);
    throw std::runtime_error("GCS emulator: pty setup: " + errno_text(e));
  }
  // Raw mode on the slave side from the start, so nothing is echoed back to us before the
  // client configures it; keeping it open means a client closing it does not hang up.
  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave < 0) {
    const int e = errno;
    ::close(master);
    throw std::runtime_error(std::string("GCS emulator: ") + name + ": " + errno_text(e));
  }
  termios t{};
  ::tcgetattr(slave, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(slave, TCSANOW, &t);
  set_nonblocking(master);
  ::fcntl(master, F_SETFD, FD_CLOEXEC);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  for (const Connection& c : impl_->connections) {
    if (c.pty) {
      ::close(master);
      ::close(slave);
      throw std::runtime_error("GCS emulator: a pty is already open");
    }
  }
  Connection c;
  c.fd = master;
  c.pty = true;
  impl_->connections.push_back(std::move(c));
  impl_->pty_slave_fd = slave;
  impl_->wake();
  return name;
}

void GcsEmulator::set_answer_delay(double seconds) {
  if (!(seconds >= 0)) throw std::invalid_argument("GCS emulator: answer delay must be >= 0");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->delay_s = seconds;
  impl_->wake();
}

void GcsEmulator::drop_connections() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->close_all_clients();
  impl_->wake();
}
GcsAxisSnapshot GcsEmulator::axis(int index) const {
  if (index < 0 || index >= kAxes) throw std::out_of_range("GCS emulator: axis index 0…2");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->advance();
  return impl_->interpreter.axis(index);
}

bool GcsEmulator::realtime() const { return impl_->realtime; }

long GcsEmulator::commands_received() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->interpreter.commands();
}

long GcsEmulator::connections_accepted() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->accepted;
}

}  // namespace ipamacs::hw
