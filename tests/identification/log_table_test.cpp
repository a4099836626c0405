#include "identification/log_table.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace ipamacs::identification {
namespace {

std::string error_of(const std::string& text, const LogLimits& limits = {}) {
  try {
    parse_log_table(text, "log.tsv", limits);
  } catch (const LogError& e) {
    return e.what();
  }
  return "no error";
}

std::string load_error(const std::string& path, const LogLimits& limits = {}) {
  try {
    load_log_table(path, limits);
  } catch (const LogError& e) {
    return e.what();
  }
  return "no error";
}

// A fresh directory per test, so parallel runs never share files.
std::string temp_dir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = testing::TempDir() + "log_table_test_" + info->name() + "/";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A 9-column log like docs/file_formats.md#log's, without a header: row k on line k + 1.
std::string nine_columns(int rows) {
  std::string text;
  for (int k = 0; k < rows; ++k) {
    text += std::to_string(k * 0.001);
    for (int c = 1; c < 9; ++c) text += "\t" + std::to_string(c * 0.5);
    text += "\n";
  }
  return text;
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

TEST(LogTable, KeepsTheFileLineOfEveryRow) {
  const LogTable t = parse_log_table("# t u\n\n0 1\n# note\n1 2\r\n   \n2 3", "log.tsv");
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.lines, (std::vector<int>{3, 5, 7}));
  EXPECT_EQ(t.where(1), "log.tsv:5");
  LogTable built;
  built.source = "built";
  EXPECT_EQ(built.where(3), "built: data row 4");
  EXPECT_EQ(t.column_label(1), "column 2 (u)");
}

TEST(LogTable, EachErrorNamesItsFileLine) {
  // A missing column on line 17 (the 16th data row of a header-less 9-column log).
  std::string text = nine_columns(20);
  std::size_t at = 0;
  for (int k = 0; k < 16; ++k) at = text.find('\n', at) + 1;
  const std::size_t eol = text.find('\n', at);
  const std::size_t last_tab = text.rfind('\t', eol);
  text.erase(last_tab, eol - last_tab);  // drop the last field of line 17
  EXPECT_EQ(error_of(text), "log.tsv:17: expected 9 columns (as on line 1), found 8");
  EXPECT_EQ(error_of("# t u\n0 1\n1 2 3\n"),
            "log.tsv:3: expected 2 columns (as on line 2), found 3");
  EXPECT_EQ(error_of("# t u\n0 1\n\n1 abc\n"), "log.tsv:4: column 2 (u) is not a number: 'abc'");
  EXPECT_EQ(error_of("0 1\n1 nan\n"), "log.tsv:2: column 2 is not finite: 'nan'");
  EXPECT_EQ(error_of("0 1\n1 -inf\n"), "log.tsv:2: column 2 is not finite: '-inf'");
  EXPECT_EQ(error_of("0 1\n1 1e999\n"), "log.tsv:2: column 2 is not finite: '1e999'");
  EXPECT_EQ(error_of("0 1\n1 " + std::string(100, '7') + "x\n"),
            "log.tsv:2: column 2 is not a number: '" + std::string(40, '7') + "...'");
  EXPECT_EQ(error_of("# only a header\n"), "log.tsv: no data rows");
  EXPECT_EQ(error_of(""), "log.tsv: no data rows");

  const LogTable t = parse_log_table("# t y\n0 1\n0.2 1\n\n0.1 1\n", "log.tsv");
  try {
    t.require_increasing(0);
    FAIL();
  } catch (const LogError& e) {
    EXPECT_EQ(std::string(e.what()),
              "log.tsv:5: column 1 (t) does not increase: 0.1 after 0.2 on line 3");
  }
  const LogTable same = parse_log_table("0 1\n0 1\n", "log.tsv");
  EXPECT_THROW(same.require_increasing(0), LogError);  // equal is not increasing
  try {
    t.find("voltage");
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("names: t, y"), std::string::npos);
  }
}

TEST(LogTable, AcceptsWhatItAcceptedBefore) {
  // strtod syntax: signs, exponents, a leading '.', hexadecimal; CR LF; tabs and blanks mixed.
  const LogTable t = parse_log_table("+1 -.5e1\t0x10\r\n2 3 4\n", "log.tsv");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.column(1)[0], -5.0);
  EXPECT_EQ(t.column(2)[0], 16.0);
  // A '#' line that does not match the columns is a comment, not a header.
  EXPECT_TRUE(parse_log_table("# a b c\n0 1\n", "log.tsv").names.empty());
}

TEST(LogTable, SkipsAUtf8ByteOrderMark) {
  const LogTable t = parse_log_table("\xEF\xBB\xBF# time_s u\n0 1\n", "log.tsv");
  EXPECT_EQ(t.find("time_s"), 0u);
  EXPECT_EQ(error_of("\xEF\xBB\xBFx 1\n"), "log.tsv:1: column 1 is not a number: 'x'");
}

TEST(LogTable, BoundsLinesAndValues) {
  LogLimits limits;
  limits.max_line_bytes = 10;
  EXPECT_EQ(error_of("0 1\n1 23456789\n", limits), "no error");  // 10 bytes: at the limit
  EXPECT_EQ(error_of("0 1\n1 234567890\n", limits),
            "log.tsv:2: line is longer than 10 bytes, the limit for a log line");
  limits = {};
  limits.max_values = 4;
  EXPECT_EQ(error_of("0 1\n1 2\n", limits), "no error");
  EXPECT_EQ(error_of("0 1\n1 2\n\n2 3\n", limits),
            "log.tsv:4: more than 4 values (rows × columns), the limit for a log");
  limits = {};
  limits.max_bytes = 7;
  EXPECT_EQ(error_of("0 1\n1 2\n", limits),
            "log.tsv: is 8 bytes, above the limit of 7 bytes for a log file");
  // The documented defaults.
  EXPECT_EQ(LogLimits{}.max_bytes, std::uint64_t{2} << 30);
  EXPECT_EQ(LogLimits{}.max_line_bytes, 1u << 20);
  EXPECT_EQ(LogLimits{}.max_values, std::uint64_t{1} << 28);
}

TEST(LogTable, LoadsInChunksLikeItParses) {
  const std::string dir = temp_dir();
  const std::string path = dir + "big.tsv";
  const std::string text = "# t a b c d e f g h\n" + nine_columns(3000);  // > 64 KiB: chunks
  ASSERT_GT(text.size(), std::size_t{1} << 16);
  std::ofstream(path, std::ios::binary) << text;
  const LogTable loaded = load_log_table(path);
  const LogTable parsed = parse_log_table(text, path);
  EXPECT_EQ(loaded.columns, parsed.columns);
  EXPECT_EQ(loaded.lines, parsed.lines);
  EXPECT_EQ(loaded.names, parsed.names);
  EXPECT_EQ(loaded.lines.back(), 3001);

  // A line across the chunk boundary that is too long is found while reading.
  LogLimits limits;
  limits.max_line_bytes = 1000;
  std::ofstream(path, std::ios::binary) << "0 1\n" << std::string(100000, '1') << " 2\n";
  EXPECT_EQ(load_error(path, limits),
            path + ":2: line is longer than 1000 bytes, the limit for a log line");
  limits = {};
  limits.max_bytes = 1000;
  EXPECT_EQ(load_error(path, limits),
            path + ": is 100007 bytes, above the limit of 1000 bytes for a log file");
  // Without a final newline, and a missing column, with its line.
  std::ofstream(path, std::ios::binary) << "0 1\n1 2\n3";
  EXPECT_EQ(load_error(path), path + ":3: expected 2 columns (as on line 1), found 1");
}

TEST(LogTable, RefusesDevicesAndDirectories) {
  EXPECT_EQ(load_error("/dev/zero"),
            "/dev/zero: cannot read a log file from a character device (expected a regular file "
            "or a pipe)");
  const std::string dir = temp_dir();
  EXPECT_EQ(load_error(dir),
            dir + ": cannot read a log file from a directory (expected a regular file or a pipe)");
  EXPECT_EQ(load_error("/nonexistent.tsv"),
            "/nonexistent.tsv: cannot open file (No such file or directory)");
}

}  // namespace
}  // namespace ipamacs::identification

namespace ipamacs::identification {
namespace {

// What other tools write: CSV, a header without '#' (pandas' default, with its index column),
// quoted names; an empty CSV field is an error at its line.
TEST(LogTable, ReadsCsvAndBareHeaders) {
  const LogTable csv =
      parse_log_table("time_s,x_mm,force_z_mn\n0,1.5,-1\n0.02, 1.25 ,-0.5\n", "log.csv");
  ASSERT_EQ(csv.names, (std::vector<std::string>{"time_s", "x_mm", "force_z_mn"}));
  EXPECT_EQ(csv.rows(), 2u);
  EXPECT_EQ(csv.column(csv.find("x_mm"))[1], 1.25);
  EXPECT_EQ(csv.lines, (std::vector<int>{2, 3}));
  // pandas.DataFrame.to_csv(): an unnamed index column first.
  const LogTable pandas =
      parse_log_table(",\"time_s\",\"z_mm\"\n0,0.0,-1.9\n1,0.02,-1.91\n", "pandas.csv");
  ASSERT_EQ(pandas.names, (std::vector<std::string>{"", "time_s", "z_mm"}));
  EXPECT_EQ(pandas.column(pandas.find("z_mm"))[1], -1.91);
  // A tab-separated bare header, as pandas' to_csv(sep="\t") writes it.
  const LogTable tsv = parse_log_table("time_s\tu\n0\t1\n", "log.tsv");
  EXPECT_EQ(tsv.names, (std::vector<std::string>{"time_s", "u"}));
  // A first row with a bad field is a data row, reported as such; not a header.
  EXPECT_EQ(error_of("0 abc\n1 2\n"), "log.tsv:1: column 2 is not a number: 'abc'");
  EXPECT_EQ(error_of("# t u v\n0,1,2\n1,,3\n"), "log.tsv:3: column 2 (u) is empty");
  EXPECT_EQ(error_of("t,u\n0,1\n1,2,3\n"), "log.tsv:3: expected 2 columns (as on line 2), found 3");
}

}  // namespace
}  // namespace ipamacs::identification
