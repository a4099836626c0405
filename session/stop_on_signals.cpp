#include "session/stop_on_signals.h"

#include <signal.h>
#include <unistd.h>

#include <stdexcept>

namespace ipamacs::session {
namespace {

std::atomic<int> g_stop_request{0};
std::atomic<bool> g_installed{false};

// C linkage for sigaction, and static: an extern "C" name is global even inside an unnamed
// namespace.
extern "C" {
static void on_stop_signal(int sig) {
  int expected = 0;
  if (!g_stop_request.compare_exchange_strong(expected, sig)) {
    static const char kMsg[] = "\nipamacs: stopping all axes and finishing the log...\n";
    const ssize_t ignored = write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
    (void)ignored;
  }
}
}

}  // namespace

struct StopOnSignals::Saved {
  struct sigaction old_int {};
  struct sigaction old_term {};
};

StopOnSignals::StopOnSignals() {
  if (g_installed.exchange(true)) {
    throw std::logic_error("StopOnSignals: the stop signals are already caught by another one");
  }
  saved_ = std::make_unique<Saved>();
  g_stop_request.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, &saved_->old_int);
  sigaction(SIGTERM, &sa, &saved_->old_term);
}

StopOnSignals::~StopOnSignals() {
  sigaction(SIGINT, &saved_->old_int, nullptr);
  sigaction(SIGTERM, &saved_->old_term, nullptr);
  g_installed.store(false);
}

const std::atomic<int>* StopOnSignals::flag() const { return &g_stop_request; }

void StopOnSignals::request(int signal) noexcept {
  if (g_installed.load()) on_stop_signal(signal);
}

}  // namespace ipamacs::session
