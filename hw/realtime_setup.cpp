#include "hw/realtime_setup.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace ipamacs::hw {

RealtimeSetup::RealtimeSetup(int priority) : priority_(priority) {
  if (priority <= 0) return;
  sched_param old{};
  pthread_getschedparam(pthread_self(), &old_policy_, &old);
  old_priority_ = old.sched_priority;
  sched_param p{};
  p.sched_priority = priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (e == 0) {
    fifo_ = true;
  } else {
    warnings_.push_back(std::string("no real-time priority (SCHED_FIFO ") +
                        std::to_string(priority) + ": " + std::strerror(e) +
                        "); running with normal scheduling — grant CAP_SYS_NICE or an "
                        "rtprio limit (/etc/security/limits.conf) for tighter timing");
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    locked_ = true;
  } else {
    warnings_.push_back(std::string("memory not locked (mlockall: ") + std::strerror(errno) +
                        "); page faults may delay periods — raise the memlock limit "
                        "(ulimit -l) or grant CAP_IPC_LOCK");
  }
}

RealtimeSetup::~RealtimeSetup() {
  if (locked_) munlockall();
  if (fifo_) {
    sched_param p{};
    p.sched_priority = old_priority_;
    pthread_setschedparam(pthread_self(), old_policy_, &p);
  }
}

std::string RealtimeSetup::text() const {
  if (priority_ <= 0) return "normal scheduling (not requested)";
  std::string s = fifo_ ? "SCHED_FIFO " + std::to_string(priority_) : "normal scheduling";
  s += locked_ ? ", memory locked" : ", memory not locked";
  return s;
}

}  // namespace ipamacs::hw
