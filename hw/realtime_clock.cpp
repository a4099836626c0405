#include "hw/realtime_clock.h"

#include <cerrno>
#include <cmath>
#include <ctime>

namespace ipamacs::hw {
namespace {
double monotonic_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

RealTimeClock::RealTimeClock() : origin_s_(monotonic_s()) {}

double RealTimeClock::now_s() { return monotonic_s() - origin_s_; }

void RealTimeClock::wait_until(double t_s) {
  const double deadline = origin_s_ + t_s;
  const double now = monotonic_s();
  if (now >= deadline) {
    ++overruns_;
    histogram_.record_missed(now - deadline);
    return;
  }
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(std::floor(deadline));
  ts.tv_nsec = static_cast<long>((deadline - std::floor(deadline)) * 1e9);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  histogram_.record(monotonic_s() - deadline);
}

}  // namespace ipamacs::hw
