#pragma once
// Exclusive use of a device between ipamacs processes: an advisory lock (flock(2), LOCK_EX)
// on a lock file named after the device, taken before anything is sent to the device and
// held for as long as the DeviceLock lives. A second process (or a second open of the same
// device in one process: flock locks belong to the open file description) gets a
// DeviceInUseError naming the holder, e.g.
//
//   127.0.0.1:50000: the controller is in use by another ipamacs (pid 1234: ipamacs run saw.txt)
//
// The holder's pid and command line are written into the lock file for that message. The
// kernel drops the lock when its holder exits, however it exits (crash, SIGKILL), so a lock
// file left behind by a dead process does not block: it is simply locked again. The lock is
// advisory: it keeps ipamacs processes apart, not other programs (PIMikroMove, comedi_test).
//
// Lock files live in lock_directory(): $IPAMACS_LOCK_DIR if set, else /run/lock (the FHS
// place, world-writable on Debian), else /tmp; files "ipamacs-<name>.lock" with mode 0666 so
// that every user's ipamacs sees the same lock. The file is removed when the lock is released
// (and re-checked after locking, so a file removed under a waiting process is never trusted).
// Names: device_lock_name("gcs-tcp", "127.0.0.1:50000") → "gcs-tcp-127.0.0.1-50000"; every
// character other than [A-Za-z0-9._] becomes '-', runs of '-' collapse.
//
// Errors: DeviceInUseError (another holder); std::runtime_error when the lock file cannot be
// created or locked at all (directory missing and not creatable, flock failing), naming the
// path and the errno text.
//
//   DeviceLock lock(device_lock_name("comedi", "/dev/comedi0"), "/dev/comedi0", "board");
//   // ... use the board; the destructor releases it

#include <sys/types.h>

#include <stdexcept>
#include <string>

namespace ipamacs::hw {

class DeviceInUseError : public std::runtime_error {
 public:
  DeviceInUseError(const std::string& what, pid_t holder_pid, std::string holder_command)
      : std::runtime_error(what), pid_(holder_pid), command_(std::move(holder_command)) {}
  /// The holder's pid as it wrote it into the lock file (0: not written yet / unreadable).
  pid_t holder_pid() const { return pid_; }
  /// The holder's command line ("" when unknown).
  const std::string& holder_command() const { return command_; }

 private:
  pid_t pid_;
  std::string command_;
};

/// The directory of the lock files (see above); created if missing.
std::string lock_directory();

/// "<kind>-<address>" with every character outside [A-Za-z0-9._] replaced by '-' (collapsed).
std::string device_lock_name(const std::string& kind, const std::string& address);

class DeviceLock {
 public:
  /// Locks `name` (device_lock_name()) in `directory` (default: lock_directory()). `device`
  /// and `noun` make the message: "<device>: the <noun> is in use by another ipamacs (…)".
  /// Throws DeviceInUseError or std::runtime_error as described above.
  DeviceLock(const std::string& name, const std::string& device, const std::string& noun,
             const std::string& directory = "");
  ~DeviceLock();
  DeviceLock(const DeviceLock&) = delete;
  DeviceLock& operator=(const DeviceLock&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace ipamacs::hw
