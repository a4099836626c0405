// DeviceLock: one holder per device name, across open file descriptions of one process and
// across processes (fork); released on destruction and by the kernel when the holder dies.
#include "hw/device_lock.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace ipamacs::hw {
namespace {

std::string lock_dir() {
  const std::string d = ::testing::TempDir() + "/locks_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Returns the error of a second lock on `name` (empty: it was granted).
std::string second_lock_error(const std::string& name, const std::string& dir,
                              pid_t* pid = nullptr) {
  try {
    DeviceLock again(name, "127.0.0.1:50000", "controller", dir);
  } catch (const DeviceInUseError& e) {
    if (pid) *pid = e.holder_pid();
    return e.what();
  }
  return "";
}

TEST(DeviceLock, NamesAreTheNormalisedAddress) {
  EXPECT_EQ(device_lock_name("gcs-tcp", "127.0.0.1-50000"), "gcs-tcp-127.0.0.1-50000");
  EXPECT_EQ(device_lock_name("gcs-serial", "/dev/ttyUSB0"), "gcs-serial-dev-ttyUSB0");
  EXPECT_EQ(device_lock_name("comedi", "/dev/comedi0"), "comedi-dev-comedi0");
  EXPECT_EQ(device_lock_name("gcs-tcp", "::1-4000"), "gcs-tcp-1-4000");
}

TEST(DeviceLock, ASecondLockInTheSameProcessFailsNamingThisProcess) {
  const std::string dir = lock_dir();
  DeviceLock first("gcs-tcp-127.0.0.1-50000", "127.0.0.1:50000", "controller", dir);
  pid_t pid = 0;
  const std::string e = second_lock_error("gcs-tcp-127.0.0.1-50000", dir, &pid);
  EXPECT_EQ(pid, ::getpid());
  EXPECT_EQ(e.rfind("127.0.0.1:50000: the controller is in use by another ipamacs (pid " +
                        std::to_string(::getpid()) + ": ",
                    0),
            0u)
      << e;
  EXPECT_NE(e.find("hw_tests"), std::string::npos) << e;  // the holder's command line
  // Another device is not affected.
  EXPECT_NO_THROW(DeviceLock("gcs-tcp-127.0.0.1-50001", "127.0.0.1:50001", "controller", dir));
}

TEST(DeviceLock, IsReleasedOnDestruction) {
  const std::string dir = lock_dir();
  std::string path;
  {
    DeviceLock first("comedi-dev-comedi0", "/dev/comedi0", "board", dir);
    path = first.path();
    EXPECT_TRUE(std::filesystem::exists(path));
  }
  EXPECT_FALSE(std::filesystem::exists(path));  // no litter
  EXPECT_EQ(second_lock_error("comedi-dev-comedi0", dir), "");
}

TEST(DeviceLock, AnotherProcessHoldingItIsNamed) {
  const std::string dir = lock_dir();
  int to_child[2], to_parent[2];
  ASSERT_EQ(::pipe(to_child), 0);
  ASSERT_EQ(::pipe(to_parent), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    char c = 0;
    {
      DeviceLock held("gcs-serial-dev-ttyUSB0", "/dev/ttyUSB0", "controller", dir);
      [[maybe_unused]] ssize_t w = ::write(to_parent[1], "L", 1);
      [[maybe_unused]] ssize_t r = ::read(to_child[0], &c, 1);  // until the parent has tried
    }
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(to_parent[0], &c, 1), 1);
  pid_t pid = 0;
  const std::string e = second_lock_error("gcs-serial-dev-ttyUSB0", dir, &pid);
  EXPECT_EQ(pid, child) << e;
  EXPECT_NE(e.find("pid " + std::to_string(child)), std::string::npos) << e;
  ASSERT_EQ(::write(to_child[1], "go", 1), 1);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(second_lock_error("gcs-serial-dev-ttyUSB0", dir), "");  // released by the child
}

TEST(DeviceLock, ALockFileLeftByADeadProcessDoesNotBlock) {
  const std::string dir = lock_dir();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Dies holding the lock: no destructor runs, the file stays with the child's pid in it.
    new DeviceLock("gcs-tcp-10.0.0.5-50000", "10.0.0.5:50000", "controller", dir);
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  const std::string path = dir + "/ipamacs-gcs-tcp-10.0.0.5-50000.lock";
  ASSERT_TRUE(std::filesystem::exists(path));
  long written = 0;
  std::ifstream(path) >> written;
  EXPECT_EQ(written, child);  // the stale holder
  DeviceLock mine("gcs-tcp-10.0.0.5-50000", "10.0.0.5:50000", "controller", dir);
  std::ifstream in(path);
  in >> written;
  EXPECT_EQ(written, ::getpid());  // and now ours
}

}  // namespace
}  // namespace ipamacs::hw
