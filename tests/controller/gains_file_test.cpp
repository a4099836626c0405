// The gains file `ipamacs run --gains` reads and `ipamacs tune --out` writes.
#include "controller/gains_file.h"

#include <gtest/gtest.h>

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
  const GainsFile g = parse_gains_file("form = \"published\"\n[z]\ng = 0.5\nti = 50\ntd = 0\n",
                                       "g.toml");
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

TEST(GainsFile, BadFilesGetLocatedErrors) {
  EXPECT_NE(error_of("form = \"fast\"\n").find("g.toml:1:"), std::string::npos);
  EXPECT_NE(error_of("[z]\ng = -1\n").find("g.toml:2:"), std::string::npos) << error_of("[z]\ng = -1\n");
  EXPECT_NE(error_of("[z]\ngain = 1\n").find("gain"), std::string::npos);
  EXPECT_NE(error_of("[w]\ng = 1\n").find("w"), std::string::npos);
  EXPECT_NE(error_of("[z]\ng = \"big\"\n").find("g.toml:2:"), std::string::npos);
  EXPECT_NE(error_of("[z\n").find("g.toml:1:"), std::string::npos);
  EXPECT_THROW(load_gains_file("/nonexistent/gains.toml"), std::runtime_error);
}

}  // namespace
}  // namespace ipamacs::controller
