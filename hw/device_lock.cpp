#include "hw/device_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

namespace ipamacs::hw {
namespace {

std::string errno_text(int e) { return std::generic_category().message(e); }

bool writable_dir(const std::string& d) {
  struct stat st {};
  return ::stat(d.c_str(), &st) == 0 && S_ISDIR(st.st_mode) && ::access(d.c_str(), W_OK) == 0;
}

// This process' command line, arguments joined by spaces ("" if /proc is not there).
std::string own_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!raw.empty() && raw.back() == '\0') raw.pop_back();
  for (char& c : raw) {
    if (c == '\0' || c == '\n') c = ' ';
  }
  if (raw.size() > 200) raw = raw.substr(0, 197) + "...";
  return raw;
}

// What the holder wrote: "<pid>\n<command line>\n".
void read_holder(int fd, pid_t& pid, std::string& command) {
  char buf[512];
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  pid = 0;
  command.clear();
  if (n <= 0) return;
  std::istringstream in(std::string(buf, static_cast<std::size_t>(n)));
  long p = 0;
  if (in >> p) pid = static_cast<pid_t>(p);
  in.ignore(1);
  std::getline(in, command);
}

}  // namespace

std::string lock_directory() {
  if (const char* env = std::getenv("IPAMACS_LOCK_DIR"); env && *env) {
    const std::string d = env;
    if (::mkdir(d.c_str(), 0777) != 0 && errno != EEXIST) {
      throw std::runtime_error("IPAMACS_LOCK_DIR " + d + ": cannot create: " + errno_text(errno));
    }
    return d;
  }
  if (writable_dir("/run/lock")) return "/run/lock";
  return "/tmp";
}

std::string device_lock_name(const std::string& kind, const std::string& address) {
  const std::string raw = kind + "-" + address;
  std::string out;
  for (char c : raw) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_';
    if (keep) {
      out += c;
    } else if (out.empty() || out.back() != '-') {
      out += '-';
    }
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out;
}

DeviceLock::DeviceLock(const std::string& name, const std::string& device, const std::string& noun,
                       const std::string& directory) {
  const std::string dir = directory.empty() ? lock_directory() : directory;
  path_ = dir + "/ipamacs-" + name + ".lock";
  for (int attempt = 0;; ++attempt) {
    int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0 && errno == EACCES) fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      throw std::runtime_error(device + ": lock file " + path_ + ": " + errno_text(errno));
    }
    ::fchmod(fd, 0666);  // umask aside: every user's ipamacs must be able to lock it
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      if (e == EINTR) {
        ::close(fd);
        continue;
      }
      if (e != EWOULDBLOCK) {
        ::close(fd);
        throw std::runtime_error(device + ": lock file " + path_ + ": flock: " + errno_text(e));
      }
      pid_t pid = 0;
      std::string command;
      // The holder writes its name right after locking; give it a moment if it is not there.
      for (int k = 0; k < 20 && pid == 0; ++k) {
        read_holder(fd, pid, command);
        if (pid == 0) ::usleep(5000);
      }
      ::close(fd);
      std::string who = pid > 0 ? "pid " + std::to_string(pid) : std::string("pid unknown");
      if (!command.empty()) who += ": " + command;
      throw DeviceInUseError(
          device + ": the " + noun + " is in use by another ipamacs (" + who + ")", pid, command);
    }
    // Locked; but a holder that released it may have removed the file meanwhile, and a lock
    // on a removed inode keeps nobody out. Then lock the path's current file instead.
    struct stat by_fd {
    }, by_path{};
    if (::fstat(fd, &by_fd) != 0 || ::stat(path_.c_str(), &by_path) != 0 ||
        by_fd.st_ino != by_path.st_ino || by_fd.st_dev != by_path.st_dev) {
      ::close(fd);
      if (attempt < 100) continue;
      throw std::runtime_error(device + ": lock file " + path_ + " keeps disappearing");
    }
    fd_ = fd;
    break;
  }
  const std::string holder = std::to_string(::getpid()) + "\n" + own_command_line() + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t w = ::pwrite(fd_, holder.data(), holder.size(), 0);
  }
}

DeviceLock::~DeviceLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still locked: nobody can have locked this inode since
  ::close(fd_);             // releases the lock
}

}  // namespace ipamacs::hw
