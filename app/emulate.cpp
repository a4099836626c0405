// ipamacs emulate gcs: a PI GCS stage controller in software (hw/gcs/gcs_emulator.h) with the
// rig file's stages behind it, over TCP or a pseudo-terminal, until SIGINT/SIGTERM.
#include <signal.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/commands.h"
#include "hw/gcs/gcs_emulator.h"
#include "hw/gcs/gcs_transport.h"
#include "model/rig_file.h"

namespace ipamacs::app {
namespace {

struct EmulateOptions {
  std::string listen = "127.0.0.1:50000";
  bool pty = false;
  std::string rig = default_rig_file();
  bool ready = false;
  double duration_s = 0.0;
};

// Restores the signal mask on the way out (also when the emulator throws).
class BlockedSignals {
 public:
  BlockedSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
  }
  ~BlockedSignals() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  const sigset_t& set() const { return set_; }

 private:
  sigset_t set_{}, old_{};
};

void run_emulate_gcs(const EmulateOptions& o) {
  const model::RigParams rig = model::load_rig_params(o.rig);  // validates the whole file
  hw::GcsEmulatorOptions eo = hw::emulator_options_for_rig(rig);
  eo.power_on_ready = o.ready;
  // Blocked before the emulator's thread starts, so the thread inherits the mask and the
  // signals reach only the sigwait below: a clean stop, never a half-written answer.
  BlockedSignals signals;
  hw::GcsEmulator emulator(eo);
  std::string where;
  if (o.pty) {
    where = "pty " + emulator.open_pty() + " (open it as the serial device)";
  } else {
    const hw::GcsAddress a = hw::parse_gcs_address(o.listen, /*listening=*/true);
    if (a.serial) throw std::invalid_argument("--listen '" + o.listen + "': expected HOST:PORT");
    const int port = emulator.listen_tcp(a.device_or_host, a.port);
    where = "tcp " + a.device_or_host + ":" + std::to_string(port);
  }
  std::printf("ipamacs GCS emulator: listening on %s\n", where.c_str());
  std::printf("  axes 1 2 3 = X Y Z of %s (travel ±%.4g, ±%.4g, ±%.4g mm)\n", o.rig.c_str(),
              0.5 * rig.stages[0].travel_mm, 0.5 * rig.stages[1].travel_mm,
              0.5 * rig.stages[2].travel_mm);
  if (eo.command_path.latency_s > 0 || eo.command_path.jitter_s > 0) {
    std::printf(
        "  command path: MOV and HLT act %.4g ms late (+ up to %.4g ms jitter), as the "
        "rig's [command_path]\n",
        1e3 * eo.command_path.latency_s, 1e3 * eo.command_path.jitter_s);
  }
  std::printf("  power-on state: %s\n",
              o.ready ? "servo on, referenced" : "servo off, not referenced (send SVO, FRF)");
  std::printf("  stop with Ctrl-C (SIGINT) or SIGTERM\n");
  std::fflush(stdout);
  int sig = 0;
  if (o.duration_s > 0) {
    const double whole = std::floor(o.duration_s);
    const timespec ts{static_cast<time_t>(whole), static_cast<long>((o.duration_s - whole) * 1e9)};
    sig = sigtimedwait(&signals.set(), nullptr, &ts);
    if (sig < 0 && errno != EAGAIN) throw std::runtime_error("sigtimedwait failed");
  } else {
    sigwait(&signals.set(), &sig);
  }
  const char* why = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "duration elapsed";
  std::printf("ipamacs GCS emulator: stopped (%s) after %ld commands, %ld TCP connections\n", why,
              emulator.commands_received(), emulator.connections_accepted());
  for (int a = 0; a < 3; ++a) {
    const hw::GcsAxisSnapshot x = emulator.axis(a);
    std::printf("  axis %d (%c): %s, position %.6f mm, servo %s, %s\n", a + 1, "XYZ"[a],
                x.moving ? "MOVING" : "halted", x.position_mm, x.servo ? "on" : "off",
                x.referenced ? "referenced" : "not referenced");
  }
}

}  // namespace

void add_emulate(CLI::App& app) {
  auto* emulate = app.add_subcommand(
      "emulate", "Hardware in software, with the model behind it (try the hardware path)");
  emulate->require_subcommand(1);
  auto o = std::make_shared<EmulateOptions>();
  auto* gcs = emulate->add_subcommand(
      "gcs",
      "A PI GCS stage controller (C-863/C-884 class) with the rig's three stages as axes 1 2 3,\n"
      "advanced in real time; speaks GCS over TCP or a pseudo-terminal until SIGINT/SIGTERM");
  auto* listen =
      gcs->add_option("--listen", o->listen, "TCP HOST:PORT to listen on (port 0: any free port)")
          ->capture_default_str();
  auto* pty =
      gcs->add_flag("--pty", o->pty, "Serve on a pseudo-terminal instead of TCP (prints its path)");
  listen->excludes(pty);
  gcs->add_option("--rig", o->rig, "Rig description file (TOML): the stages behind the axes")
      ->capture_default_str();
  gcs->add_flag("--ready", o->ready, "Start with servo on and every axis referenced");
  gcs->add_option("--duration", o->duration_s,
                  "Stop after this many seconds (default 0: run until a signal)")
      ->check(in_range(0.0, 1e9));
  gcs->callback([o]() { run_emulate_gcs(*o); });
}

}  // namespace ipamacs::app
