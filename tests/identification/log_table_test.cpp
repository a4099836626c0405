#include "identification/log_table.h"

#include <gtest/gtest.h>

namespace ipamacs::identification {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_log_table(text, "log.tsv");
  } catch (const LogError& e) {
    return e.what();
  }
  return "no error";
}

TEST(LogTable, ReadsWithAndWithoutHeaderByNameOrNumber) {
  const LogTable h = parse_log_table("# time_s\tvoltage_v\n0\t1.5\n0.1\t-2\n", "a.tsv");
  EXPECT_EQ(h.rows(), 2u);
  EXPECT_EQ(h.find("voltage_v"), 1u);
  EXPECT_EQ(h.find("2"), 1u);
  EXPECT_DOUBLE_EQ(h.column(1)[1], -2.0);
  const LogTable n = parse_log_table("0 1 2\n1 2 3\n", "b.tsv");  // older tools: no header
  EXPECT_TRUE(n.names.empty());
  EXPECT_EQ(n.find("3"), 2u);
}

TEST(LogTable, ClearErrors) {
  EXPECT_EQ(error_of("# t u\n0 1\n1 2 3\n"), "log.tsv:3: expected 2 fields, found 3");
  EXPECT_EQ(error_of("0 1\n1 nan\n"), "log.tsv:2: field 2 is not a finite number: 'nan'");
  EXPECT_EQ(error_of("0 1\n1 abc\n"), "log.tsv:2: field 2 is not a finite number: 'abc'");
  EXPECT_EQ(error_of("# only a header\n"), "log.tsv: no data rows");
  const LogTable t = parse_log_table("# t y\n0 1\n0.2 1\n0.1 1\n", "log.tsv");
  EXPECT_THROW(t.require_increasing(0), LogError);
  try {
    t.find("voltage");
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("names: t, y"), std::string::npos);
  }
  EXPECT_THROW(load_log_table("/nonexistent.tsv"), LogError);
}

}  // namespace
}  // namespace ipamacs::identification
