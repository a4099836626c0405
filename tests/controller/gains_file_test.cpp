// The gains file `ipamacs run --gains` reads and `ipamacs tune --out` writes.
#include "controller/gains_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace ipamacs::controller {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_gains_file(text, "g.toml");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(GainsFile, ReadsFormAndAxes) {
  const GainsFile g =
      parse_gains_file("form = \"published\"\n[z]\ng = 0.5\nti = 50\ntd = 0\n", "g.toml");
  EXPECT_EQ(g.form, PidForm::kPublished);
  EXPECT_EQ(g.gains[2].g, 0.5);
  EXPECT_EQ(g.gains[2].ti, 50);
  EXPECT_EQ(g.gains[2].td, 0.0);
  EXPECT_EQ(g.gains[0].g, ForcePidGains{}.g);
  const GainsFile d = parse_gains_file("", "empty.toml");
  EXPECT_EQ(d.form, PidForm::kRateIndependent);
}

TEST(GainsFile, ReadsTheOptionalExtensions) {
  const GainsFile g = parse_gains_file(
      "[z]\nanti_windup = true\nschedule_factor = 2.5\nschedule_band_mn = 0.4\n", "g.toml");
  EXPECT_TRUE(g.gains[2].anti_windup);
  EXPECT_EQ(g.gains[2].schedule_factor, 2.5);
  EXPECT_EQ(g.gains[2].schedule_band_mn, 0.4);
  EXPECT_FALSE(g.gains[0].anti_windup);
  EXPECT_EQ(g.gains[0].schedule_factor, 1.0);
  EXPECT_NE(error_of("[z]\nanti_windup = 1\n").find("g.toml:2:15: [z] anti_windup: expected true"),
            std::string::npos)
      << error_of("[z]\nanti_windup = 1\n");
  EXPECT_NE(error_of("[z]\nschedule_factor = 0.5\n").find("g.toml:2:"), std::string::npos);
}

TEST(GainsFile, VersionTwoHoldsTheOptionsBeyondThePublishedLaw) {
  const GainsFile g = parse_gains_file(
      "version = 2\n[z]\nsetpoint_weight = 0.4\nderivative_on_measurement = true\n"
      "surface_feedforward = true\nfeedforward_gain = 0.9\nfeedforward_window_s = 0.3\n"
      "integral_band = 0.6\n",
      "g.toml");
  EXPECT_EQ(g.version, 2);
  EXPECT_EQ(g.gains[2].setpoint_weight, 0.4);
  EXPECT_TRUE(g.gains[2].derivative_on_measurement);
  EXPECT_TRUE(g.gains[2].surface_feedforward);
  EXPECT_EQ(g.gains[2].feedforward_gain, 0.9);
  EXPECT_EQ(g.gains[2].feedforward_window_s, 0.3);
  EXPECT_EQ(g.gains[2].integral_band, 0.6);
  EXPECT_EQ(error_of("[z]\nintegral_band = 0.5\n"),
            "g.toml:2:1: [z] integral_band: an option beyond the published law; the file "
            "needs version = 2 at its top");
  EXPECT_NE(error_of("version = 2\n[z]\nintegral_band = -1\n").find("g.toml:3:17:"),
            std::string::npos)
      << error_of("version = 2\n[z]\nintegral_band = -1\n");
  EXPECT_EQ(parse_gains_file("[z]\ng = 1\n", "g.toml").version, 1);
  EXPECT_EQ(error_of("[z]\nsurface_feedforward = true\n"),
            "g.toml:2:1: [z] surface_feedforward: an option beyond the published law; the file "
            "needs version = 2 at its top");
  EXPECT_NE(error_of("version = 3\n").find("g.toml:1:11: version: expected 1 or 2"),
            std::string::npos)
      << error_of("version = 3\n");
  EXPECT_NE(error_of("version = 2\n[x]\nsurface_feedforward = true\n")
                .find("the surface feedforward is for the Z (normal force) axis only"),
            std::string::npos);
  EXPECT_NE(error_of("version = 2\n[z]\nsetpoint_weight = 2\n").find("g.toml:3:19:"),
            std::string::npos)
      << error_of("version = 2\n[z]\nsetpoint_weight = 2\n");
}

TEST(GainsFile, BadFilesGetLocatedErrors) {
  EXPECT_NE(error_of("form = \"fast\"\n").find("g.toml:1:"), std::string::npos);
  EXPECT_NE(error_of("[z]\ng = -1\n").find("g.toml:2:"), std::string::npos)
      << error_of("[z]\ng = -1\n");
  EXPECT_NE(error_of("[z]\ngain = 1\n").find("gain"), std::string::npos);
  EXPECT_NE(error_of("[w]\ng = 1\n").find("w"), std::string::npos);
  EXPECT_NE(error_of("[z]\ng = \"big\"\n").find("g.toml:2:"), std::string::npos);
  EXPECT_NE(error_of("[z\n").find("g.toml:1:"), std::string::npos);
  EXPECT_THROW(load_gains_file("/nonexistent/gains.toml"), std::runtime_error);
}

std::string load_error(const std::string& path) {
  try {
    load_gains_file(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(GainsFile, RefusesDevicesDirectoriesAndLargeFiles) {
  EXPECT_EQ(load_error("/dev/zero"),
            "/dev/zero: cannot read a gains file from a character device (expected a regular "
            "file or a pipe)");
  const std::string dir = testing::TempDir() + "gains_file_test_dir/";
  std::filesystem::create_directories(dir);
  EXPECT_EQ(
      load_error(dir),
      dir + ": cannot read a gains file from a directory (expected a regular file or a pipe)");
  const std::string path = dir + "big.toml";
  std::ofstream(path) << "[z]\ng = 0.5\n#" << std::string(kMaxGainsFileBytes - 14, 'x') << "\n";
  EXPECT_EQ(load_gains_file(path).gains[2].g, 0.5);  // exactly at the limit
  std::ofstream(path) << "[z]\ng = 0.5\n#" << std::string(kMaxGainsFileBytes - 13, 'x') << "\n";
  EXPECT_EQ(load_error(path),
            path + ": is 1048577 bytes, above the limit of 1048576 bytes (1 MiB) for a gains file");
}

TEST(GainsFile, SkipsAUtf8ByteOrderMark) {
  const GainsFile g = parse_gains_file("\xEF\xBB\xBF[z]\ng = 0.5\n", "bom.toml");
  EXPECT_EQ(g.gains[2].g, 0.5);
  // Columns count from after the mark.
  EXPECT_EQ(error_of("\xEF\xBB\xBF"
                     "gain = 1\n"),
            "g.toml:1:1: unknown key 'gain' (expected form, [x], [y] or [z])");
}

TEST(GainsFile, RejectsNonFiniteGainsWhereTheyStand) {
  EXPECT_EQ(error_of("[z]\ng = nan\n"), "g.toml:2:5: [z] g: expected a finite number > 0");
  EXPECT_EQ(error_of("[z]\ng = inf\n"), "g.toml:2:5: [z] g: expected a finite number > 0");
  EXPECT_EQ(error_of("[x]\nti = nan\n"),
            "g.toml:2:6: [x] ti: expected a number > 0 (inf: no integral action)");
  EXPECT_EQ(error_of("[y]\ntd = -inf\n"), "g.toml:2:6: [y] td: expected a finite number >= 0 [s]");
}

}  // namespace
}  // namespace ipamacs::controller
