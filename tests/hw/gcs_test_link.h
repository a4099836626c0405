#pragma once
// Shared by the hw_gcs tests: an emulator and a client connected to it over loopback TCP
// (ephemeral port) or over a pseudo-terminal pair, and a bounded wait in real time.

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "hw/gcs/gcs_client.h"
#include "hw/gcs/gcs_emulator.h"

namespace ipamacs::hw::testing {

enum class Link { kTcp, kPty };

inline const char* link_name(Link l) { return l == Link::kTcp ? "Tcp" : "Pty"; }

/// The client side of `emulator` over `link`.
inline std::shared_ptr<GcsClient> connect(GcsEmulator& emulator, Link link,
                                          double answer_timeout_s = 1.0) {
  GcsClientOptions o;
  o.answer_timeout_s = answer_timeout_s;
  if (link == Link::kTcp) {
    const int port = emulator.listen_tcp("127.0.0.1", 0);
    return GcsClient::open("127.0.0.1:" + std::to_string(port), 115200, o);
  }
  return GcsClient::open(emulator.open_pty(), 115200, o);
}

/// Polls `done` every 5 ms until it holds or `limit_s` of wall time passed; returns whether
/// it held. The limits in the tests are bounds on a real-time process, not speed targets.
template <typename Fn>
bool wait_until(Fn done, double limit_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

inline double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace ipamacs::hw::testing
