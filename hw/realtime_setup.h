#pragma once
// Real-time scheduling for hardware runs, where the system permits it: SCHED_FIFO at
// `priority` for the calling thread and all memory locked (mlockall), so the loop is
// neither preempted by ordinary processes nor stalled by page faults. Without the
// permission (no CAP_SYS_NICE / RLIMIT_RTPRIO, RLIMIT_MEMLOCK too small) the run goes
// on with normal scheduling, and warnings() says so plainly. The destructor restores
// the previous policy and unlocks memory.
//
//   RealtimeSetup rt(80);
//   for (const std::string& w : rt.warnings()) std::fprintf(stderr, "warning: %s\n", w.c_str());

#include <string>
#include <vector>

namespace ipamacs::hw {

class RealtimeSetup {
 public:
  /// priority 0 asks for nothing (normal scheduling, no warnings).
  explicit RealtimeSetup(int priority = 80);
  ~RealtimeSetup();
  RealtimeSetup(const RealtimeSetup&) = delete;
  RealtimeSetup& operator=(const RealtimeSetup&) = delete;

  bool fifo() const { return fifo_; }
  bool memory_locked() const { return locked_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  std::string text() const;  ///< "SCHED_FIFO 80, memory locked" or what fell back

 private:
  bool fifo_ = false, locked_ = false;
  int priority_ = 0, old_policy_ = 0, old_priority_ = 0;
  std::vector<std::string> warnings_;
};

}  // namespace ipamacs::hw
