#include "core/input_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace ipamacs::core {
namespace {

std::string error_of(const std::string& path, InputLimits limits) {
  try {
    read_input_file(path, limits);
  } catch (const InputFileError& e) {
    return e.what();
  }
  return "no error";
}

// A fresh directory per test, so parallel runs never share files.
std::string temp_dir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = testing::TempDir() + "input_file_test_" + info->name() + "/";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

void write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(InputFile, RefusesDevicesAndDirectoriesBeforeReading) {
  EXPECT_EQ(error_of("/dev/zero", {100, "pattern"}),
            "/dev/zero: cannot read a pattern file from a character device (expected a regular "
            "file or a pipe)");
  EXPECT_EQ(error_of("/dev/null", {100, "log"}),
            "/dev/null: cannot read a log file from a character device (expected a regular file "
            "or a pipe)");
  const std::string dir = temp_dir();
  EXPECT_EQ(error_of(dir, {100, "calibration"}),
            dir +
                ": cannot read a calibration file from a directory (expected a regular file or "
                "a pipe)");
  EXPECT_EQ(error_of(dir + "missing.txt", {100, "gains"}),
            dir + "missing.txt: cannot open file (No such file or directory)");
}

TEST(InputFile, RefusesARegularFileAboveTheLimitBeforeReadingIt) {
  const std::string path = temp_dir() + "f.txt";
  write(path, std::string(100, 'x'));
  EXPECT_EQ(read_input_file(path, {100, "pattern"}), std::string(100, 'x'));  // at the limit
  EXPECT_EQ(error_of(path, {99, "pattern"}),
            path + ": is 100 bytes, above the limit of 99 bytes for a pattern file");
  write(path, std::string(3 << 20, 'x'));
  EXPECT_EQ(error_of(path, {2 << 20, "log"}),
            path + ": is 3145728 bytes, above the limit of 2097152 bytes (2 MiB) for a log file");
  EXPECT_EQ(describe_bytes(1 << 10), "1024 bytes (1 KiB)");
  EXPECT_EQ(describe_bytes(1000), "1000 bytes");
}

TEST(InputFile, ReadsAPipeUpToTheLimit) {
  const std::string dir = temp_dir();
  const std::string fifo = dir + "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::signal(SIGPIPE, SIG_IGN);
  for (const std::size_t size : {std::size_t{50}, std::size_t{300000}}) {
    // The writer blocks until the reader opens the FIFO; when the reader gives up at the
    // limit, the rest of the write fails with EPIPE (SIGPIPE ignored above).
    std::thread writer([&] {
      std::FILE* f = std::fopen(fifo.c_str(), "wb");
      if (!f) return;
      const std::string bytes(size, 'y');
      std::fwrite(bytes.data(), 1, bytes.size(), f);
      std::fclose(f);
    });
    if (size == 50) {
      EXPECT_EQ(read_input_file(fifo, {100, "pattern"}), std::string(50, 'y'));
    } else {
      EXPECT_EQ(error_of(fifo, {100000, "pattern"}),
                fifo + ": is more than 100000 bytes, the limit for a pattern file");
    }
    writer.join();
  }
}

TEST(InputFile, ByteOrderMark) {
  EXPECT_TRUE(
      has_utf8_bom("\xEF\xBB\xBF"
                   "dt=1"));
  EXPECT_FALSE(has_utf8_bom("dt=1"));
  EXPECT_FALSE(has_utf8_bom("\xEF\xBB"));
  EXPECT_EQ(strip_utf8_bom("\xEF\xBB\xBF"
                           "dt=1"),
            "dt=1");
  EXPECT_EQ(strip_utf8_bom("dt=1\xEF\xBB\xBF"), "dt=1\xEF\xBB\xBF");  // only at the start
}

}  // namespace
}  // namespace ipamacs::core
