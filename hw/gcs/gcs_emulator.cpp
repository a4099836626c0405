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

namespace ipamacs::hw {
namespace {

constexpr int kAxes = 3;
constexpr double kMaxAccel_mm_s2 = 1e5;  // keeps the TG's Fixed16 registers far from overflow
constexpr std::size_t kMaxLine = 1024;   // longer input without LF: error 3, discarded

double mono_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string errno_text(int e) { return std::generic_category().message(e); }

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_number(std::string_view text, double& x) {
  if (text.empty() || text.size() > 64) return false;
  char buf[72];
  std::memcpy(buf, text.data(), text.size());
  buf[text.size()] = '\0';
  char* end = nullptr;
  x = std::strtod(buf, &end);
  return end == buf + text.size() && std::isfinite(x);
}

// GCS answers carry six decimals.
std::string number(double x) { return core::format("%.6f", x); }

// GCS answer framing: lines joined with " \n", the final one with "\n".
std::string frame(const std::vector<std::string>& lines) {
  std::string out;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    out += lines[k];
    out += k + 1 < lines.size() ? " \n" : "\n";
  }
  return out;
}

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

struct Connection {
  int fd = -1;
  bool pty = false;
  std::string in;
  std::deque<std::pair<double, std::string>> out;  // (due time, bytes), in order
  bool closed = false;
};

enum class Referencing { kNone, kSwitch, kNegative, kPositive };

}  // namespace

void GcsEmulatorOptions::validate() const {
  for (int a = 0; a < kAxes; ++a) {
    stages[a].validate();
    const double half = 0.5 * stages[a].travel_mm;
    if (!std::isfinite(power_on_position_mm[a]) || std::fabs(power_on_position_mm[a]) > half) {
      throw std::invalid_argument("GCS emulator: power_on_position_mm of axis " +
                                  std::to_string(a + 1) + " is outside the travel");
    }
    if (stage_names[a].empty() || stage_names[a].find_first_of(" \n=") != std::string::npos) {
      throw std::invalid_argument("GCS emulator: stage name of axis " + std::to_string(a + 1) +
                                  " must be non-empty without spaces or '='");
    }
    if (!(reference_velocity_mm_s > 0) || reference_velocity_mm_s > stages[a].max_velocity_mm_s ||
        !(power_on_velocity_mm_s > 0) || power_on_velocity_mm_s > stages[a].max_velocity_mm_s) {
      throw std::invalid_argument(
          "GCS emulator: reference and power-on velocities must be in (0, max_velocity_mm_s]");
    }
  }
  if (realtime_priority < 0 || realtime_priority > 99) {
    throw std::invalid_argument("GCS emulator: realtime_priority must be in 0 … 99 (0: normal)");
  }
  if (!(on_target_window_mm > 0) || !std::isfinite(on_target_window_mm)) {
    throw std::invalid_argument("GCS emulator: on_target_window_mm must be > 0");
  }
  if (idn.empty() || idn.find('\n') != std::string::npos) {
    throw std::invalid_argument("GCS emulator: idn must be one non-empty line");
  }
}

GcsEmulatorOptions emulator_options_for_rig(const model::RigParams& rig) {
  GcsEmulatorOptions o;
  o.stages = rig.stages;
  return o;
}

struct GcsEmulator::Impl {
  struct Axis {
    std::string id;
    std::string stage_name;
    std::unique_ptr<model::Stage> stage;
    double offset_mm = 0;  // true position = counter + offset
    bool servo = false;
    bool referenced = false;
    Referencing referencing = Referencing::kNone;
    double vel = 1, acc = 200, dec = 200;
    double target_mm = 0;       // controller frame
    double move_started_s = 0;  // steady_clock time of the last MOV (GcsAxisSnapshot)
    double tmn = -12.5, tmx = 12.5, vmax = 15;

    double position() const { return stage->actual_position_mm() - offset_mm; }
    double commanded() const { return stage->commanded_position_mm() - offset_mm; }
    bool moving() const { return referencing != Referencing::kNone || !stage->motion_complete(); }
  };

  GcsEmulatorOptions options;
  mutable std::mutex mutex;
  std::array<Axis, kAxes> axes;
  int error = 0;
  double origin_s = mono_s();
  double delay_s = 0;
  int listen_fd = -1;
  int pty_slave_fd = -1;  // kept open so the pty survives clients closing it
  std::vector<Connection> connections;
  int wake_fd = -1;
  std::atomic<bool> stopping{false};
  std::atomic<bool> realtime{false};
  long commands = 0, accepted = 0;
  std::thread thread;

  explicit Impl(GcsEmulatorOptions o) : options(std::move(o)) {
    options.validate();
    for (int a = 0; a < kAxes; ++a) {
      Axis& x = axes[a];
      const model::StageParams& p = options.stages[a];
      x.id = std::to_string(a + 1);
      x.stage_name = options.stage_names[a];
      x.stage = std::make_unique<model::Stage>(p, options.power_on_position_mm[a]);
      x.tmx = 0.5 * p.travel_mm;
      x.tmn = -x.tmx;
      x.vmax = p.max_velocity_mm_s;
      x.acc = x.dec = p.acceleration_mm_s2;
      x.vel = options.power_on_velocity_mm_s;
      if (options.power_on_ready) {
        x.servo = x.referenced = true;
        x.offset_mm = 0;
      } else {
        x.offset_mm = options.power_on_position_mm[a];  // the counter starts at 0
        x.stage->set_motor_command(0);                  // servo off
      }
      x.target_mm = x.commanded();
    }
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
  void advance() {
    const double t = mono_s() - origin_s;
    for (Axis& x : axes) {
      x.stage->run_until(t);
      if (x.referencing != Referencing::kNone && x.stage->motion_complete()) {
        x.referencing = Referencing::kNone;
        x.referenced = true;
        x.offset_mm = 0;  // the counter now reads the true position
        x.target_mm = x.commanded();
      }
    }
  }

  // ---- command interpreter ------------------------------------------------------------
  Axis* find_axis(std::string_view id) {
    for (Axis& x : axes) {
      if (x.id == id) return &x;
    }
    return nullptr;
  }

  // The axes a query or an axis-only command names (all when none); nullopt: refused.
  bool axis_list(const std::vector<std::string_view>& args, std::vector<Axis*>& out) {
    out.clear();
    if (args.size() <= 1) {
      for (Axis& x : axes) out.push_back(&x);
      return true;
    }
    for (std::size_t k = 1; k < args.size(); ++k) {
      Axis* x = find_axis(args[k]);
      if (!x) {
        error = kGcsInvalidAxisIdentifier;
        return false;
      }
      out.push_back(x);
    }
    return true;
  }

  // "CMD ax value ax value …" → pairs; false (error set) on a malformed list or bad axis.
  bool pairs(const std::vector<std::string_view>& args,
             std::vector<std::pair<Axis*, double>>& out) {
    out.clear();
    if (args.size() < 3 || args.size() % 2 == 0) {
      error = kGcsParamSyntax;
      return false;
    }
    for (std::size_t k = 1; k + 1 < args.size(); k += 2) {
      Axis* x = find_axis(args[k]);
      if (!x) {
        error = kGcsInvalidAxisIdentifier;
        return false;
      }
      double v = 0;
      if (!parse_number(args[k + 1], v)) {
        error = kGcsParamSyntax;
        return false;
      }
      out.emplace_back(x, v);
    }
    return true;
  }

  template <typename Fn>
  std::string per_axis(const std::vector<std::string_view>& args, Fn value) {
    std::vector<Axis*> list;
    if (!axis_list(args, list)) return {};
    std::vector<std::string> lines;
    for (Axis* x : list) lines.push_back(x->id + "=" + value(*x));
    return frame(lines);
  }

  void start_move(Axis& x, double target_ctrl_mm) {
    x.stage->move_to(target_ctrl_mm + x.offset_mm, x.vel, x.acc, x.dec);
    x.target_mm = target_ctrl_mm;
    x.move_started_s = origin_s + x.stage->time_s();
  }

  std::string help() const {
    return frame({"ipamacs GCS emulator, commands:", "*IDN? identification",
                  "ERR? error code (reading clears it)", "HLP? this list", "SAI? axis identifiers",
                  "CST? [ax] stage names", "SVO ax 0|1 / SVO? [ax] servo",
                  "FRF|FNL|FPL [ax] referencing / FRF? [ax]",
                  "MOV ax pos / MOV? [ax] absolute move", "VEL|ACC|DEC ax value / VEL?|ACC?|DEC?",
                  "POS? [ax] position", "ONT? [ax] on target", "HLT [ax] smooth stop",
                  "STP stop all axes", "TMN? [ax] / TMX? [ax] travel limits"});
  }

  // Executes one line; returns the answer ("" for commands and refused queries).
  std::string execute(std::string_view line) {
    ++commands;
    const std::vector<std::string_view> args = split(line);
    if (args.empty()) return {};
    const std::string_view cmd = args[0];
    std::vector<Axis*> list;
    std::vector<std::pair<Axis*, double>> values;

    if (cmd == "*IDN?") return options.idn + "\n";
    if (cmd == "ERR?") {
      const int code = error;
      error = 0;
      return std::to_string(code) + "\n";
    }
    if (cmd == "HLP?") return help();
    if (cmd == "SAI?") {
      std::vector<std::string> ids;
      for (const Axis& x : axes) ids.push_back(x.id);
      return frame(ids);
    }
    if (cmd == "CST?") return per_axis(args, [](const Axis& x) { return x.stage_name; });
    if (cmd == "POS?") return per_axis(args, [](const Axis& x) { return number(x.position()); });
    if (cmd == "MOV?") return per_axis(args, [](const Axis& x) { return number(x.target_mm); });
    if (cmd == "VEL?") return per_axis(args, [](const Axis& x) { return number(x.vel); });
    if (cmd == "ACC?") return per_axis(args, [](const Axis& x) { return number(x.acc); });
    if (cmd == "DEC?") return per_axis(args, [](const Axis& x) { return number(x.dec); });
    if (cmd == "TMN?") return per_axis(args, [](const Axis& x) { return number(x.tmn); });
    if (cmd == "TMX?") return per_axis(args, [](const Axis& x) { return number(x.tmx); });
    if (cmd == "SVO?") {
      return per_axis(args, [](const Axis& x) { return std::string(x.servo ? "1" : "0"); });
    }
    if (cmd == "FRF?") {
      return per_axis(args, [](const Axis& x) { return std::string(x.referenced ? "1" : "0"); });
    }
    if (cmd == "ONT?") {
      const double window = options.on_target_window_mm;
      return per_axis(args, [window](const Axis& x) {
        const bool on =
            x.servo && !x.moving() &&
            std::fabs(x.stage->actual_position_mm() - x.stage->commanded_position_mm()) <= window;
        return std::string(on ? "1" : "0");
      });
    }
    if (cmd == "SVO") {
      if (!pairs(args, values)) return {};
      for (const auto& [x, v] : values) {
        if (v != 0.0 && v != 1.0) {
          error = kGcsParamSyntax;
          return {};
        }
      }
      for (const auto& [x, v] : values) {
        const bool on = v == 1.0;
        if (on && !x->servo) {
          x->stage->close_loop();  // the profile restarts at rest at the actual position
          x->target_mm = x->commanded();
        } else if (!on && x->servo) {
          x->stage->set_motor_command(0);
          x->referencing = Referencing::kNone;
        }
        x->servo = on;
      }
      return {};
    }
    if (cmd == "VEL" || cmd == "ACC" || cmd == "DEC") {
      if (!pairs(args, values)) return {};
      for (const auto& [x, v] : values) {
        if (cmd == "VEL" && !(v > 0.0 && v <= x->vmax)) {
          error = kGcsVelOutOfLimits;
          return {};
        }
        if (cmd != "VEL" && !(v > 0.0 && v <= kMaxAccel_mm_s2)) {
          error = kGcsParamOutOfRange;
          return {};
        }
      }
      for (const auto& [x, v] : values)
        (cmd == "VEL" ? x->vel : cmd == "ACC" ? x->acc : x->dec) = v;
      return {};
    }
    if (cmd == "MOV") {
      if (!pairs(args, values)) return {};
      for (const auto& [x, v] : values) {
        if (!x->servo || !x->referenced || x->referencing != Referencing::kNone) {
          error = kGcsMoveWithoutRefOrNoServo;
          return {};
        }
        if (v < x->tmn || v > x->tmx) {
          error = kGcsPosOutOfLimits;
          return {};
        }
      }
      for (const auto& [x, v] : values) start_move(*x, v);
      return {};
    }
    if (cmd == "FRF" || cmd == "FNL" || cmd == "FPL") {
      if (!axis_list(args, list)) return {};
      for (Axis* x : list) {
        if (!x->servo) {
          error = kGcsMoveWithoutRefOrNoServo;
          return {};
        }
      }
      for (Axis* x : list) {
        x->referenced = false;
        double to_true = 0.0;
        if (cmd == "FRF") {
          x->referencing = Referencing::kSwitch;
        } else if (cmd == "FNL") {
          x->referencing = Referencing::kNegative;
          to_true = x->tmn;
        } else {
          x->referencing = Referencing::kPositive;
          to_true = x->tmx;
        }
        x->stage->move_to(to_true, options.reference_velocity_mm_s, x->acc, x->dec);
      }
      return {};
    }
    if (cmd == "HLT") {
      if (!axis_list(args, list)) return {};
      for (Axis* x : list) {
        if (x->servo) x->stage->stop(x->dec);
        x->referencing = Referencing::kNone;
      }
      error = kGcsStop;
      return {};
    }
    if (cmd == "STP") {
      for (Axis& x : axes) {
        if (x.servo) x.stage->abrupt_stop();
        x.referencing = Referencing::kNone;
      }
      error = kGcsStop;
      return {};
    }
    error = kGcsUnknownCommand;
    return {};
  }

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
      queue_answer(c, execute(line), now);
      start = lf + 1;
    }
    c.in.erase(0, start);
    if (c.in.size() > kMaxLine) {
      c.in.clear();
      error = 3;  // PI_CNTR_COMMAND_TOO_LONG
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
  const Impl::Axis& x = impl_->axes[index];
  GcsAxisSnapshot s;
  s.time_s = x.stage->time_s();
  s.position_mm = x.position();
  s.commanded_mm = x.commanded();
  s.profile_velocity_mm_s = x.stage->commanded_velocity_mm_s();
  s.velocity_setting_mm_s = x.vel;
  s.target_mm = x.target_mm;
  s.servo = x.servo;
  s.referenced = x.referenced;
  s.referencing = x.referencing != Referencing::kNone;
  s.moving = x.moving();
  s.move_started_s = x.move_started_s;
  return s;
}

bool GcsEmulator::realtime() const { return impl_->realtime; }

long GcsEmulator::commands_received() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->commands;
}

long GcsEmulator::connections_accepted() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->accepted;
}

}  // namespace ipamacs::hw
