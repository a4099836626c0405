#include "controller/pattern_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "controller/expression.h"

namespace ipamacs::controller {
namespace {

using namespace std::string_literals;

const char kSpecExample[] =
    "# Comment\n"
    "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;\n";

// The docs/file_formats.md#patterns example spread over five lines, with blanks around every token.
const char kSpecExampleSpread[] =
    "dt = 5000 :\n"
    "  fx ( t ) = 0.5 * sin ( 5 * t ) ,\n"
    "\tfy ( t ) = 0 ,\n"
    "  fz ( t ) = F ( -1 ) ,\n"
    "  videoRate = 10 ;\n";

AxisMode only_x(const std::string& mode) {
  const std::string text = "dt=1000: fx(t)=" + mode + ", fy(t)=0, fz(t)=0, videoRate=0;";
  return parse_pattern_file(text, "test").patterns.at(0).axes[0];
}

// The expression's value at t, through the same muparser wrapper the controller uses.
double value_at(const std::string& expression, double t) { return Expression(expression)(t); }

void expect_spec_example(const Pattern& p) {
  EXPECT_EQ(p.duration_ms, 5000);
  EXPECT_EQ(p.video_rate_hz, 10);
  EXPECT_EQ(p.axes[0].kind, ModeKind::kFormula);
  EXPECT_EQ(p.axes[1].kind, ModeKind::kFormula);
  EXPECT_EQ(p.axes[2].kind, ModeKind::kForce);
  // Exact: the same arithmetic as the file's formula.
  EXPECT_DOUBLE_EQ(value_at(p.axes[0].expression, 0.3), 0.5 * std::sin(1.5));
  EXPECT_DOUBLE_EQ(value_at(p.axes[1].expression, 0.3), 0.0);
  EXPECT_DOUBLE_EQ(value_at(p.axes[2].expression, 0.3), -1.0);
}

TEST(PatternFile, ParsesTheSpecExample) {
  const PatternFile f = parse_pattern_file(kSpecExample, "spec.txt");
  EXPECT_EQ(f.source, "spec.txt");
  ASSERT_EQ(f.patterns.size(), 1u);
  const Pattern& p = f.patterns[0];
  expect_spec_example(p);
  EXPECT_EQ(p.axes[0].expression, "0.5*sin(5*t)");
  EXPECT_EQ(p.axes[1].expression, "0");
  EXPECT_EQ(p.axes[2].expression, "-1");
  EXPECT_EQ(p.line, 2);
  EXPECT_EQ(p.column, 1);
  EXPECT_EQ(p.axes[0].line, 2);
  EXPECT_EQ(p.axes[0].column, 16);  // "0.5…"
  EXPECT_EQ(p.axes[1].column, 36);
  EXPECT_EQ(p.axes[2].column, 45);  // the 'F'
}

TEST(PatternFile, ParsesTheSpecExampleSpreadOverFiveLines) {
  const PatternFile f = parse_pattern_file(kSpecExampleSpread, "spread.txt");
  ASSERT_EQ(f.patterns.size(), 1u);
  const Pattern& p = f.patterns[0];
  expect_spec_example(p);
  EXPECT_EQ(p.axes[0].expression, "0.5 * sin( 5 * t )");
  EXPECT_EQ(p.axes[2].expression, "-1");
  EXPECT_EQ(p.line, 1);
  EXPECT_EQ(p.axes[0].line, 2);
  EXPECT_EQ(p.axes[0].column, 14);
  EXPECT_EQ(p.axes[1].line, 3);
  EXPECT_EQ(p.axes[1].column, 13);  // the tab is one column
  EXPECT_EQ(p.axes[2].line, 4);
  EXPECT_EQ(p.axes[2].column, 14);
}

TEST(PatternFile, ExpressionsMayWrapAndHoldCommentLines) {
  const char text[] =
      "  ## indented double-hash comment\n"
      "dt=2000:\n"
      "  fx(t)=0.5*\n"
      "# a comment inside the entry and inside the formula\n"
      "        sin(5*t)\n"
      "        + 0.1,\n"
      "  fy(t)=0, fz(t)=0,\n"
      "  videoRate=0;";  // no newline at the end
  const Pattern p = parse_pattern_file(text, "wrapped.txt").patterns.at(0);
  EXPECT_EQ(p.duration_ms, 2000);
  EXPECT_EQ(p.axes[0].expression, "0.5* sin(5*t) + 0.1");
  EXPECT_DOUBLE_EQ(value_at(p.axes[0].expression, 0.7), 0.5 * std::sin(3.5) + 0.1);
  EXPECT_EQ(p.axes[0].line, 3);
  EXPECT_EQ(p.axes[0].column, 9);
}

TEST(PatternFile, AcceptsCrLfLineEndingsAndTabs) {
  const PatternFile f = parse_pattern_file(
      "# windows file\r\ndt=100:\tfx(t)=t,\r\n\tfy(t)=0,\tfz(t)=0,\r\nvideoRate=5;\r\n", "crlf");
  ASSERT_EQ(f.patterns.size(), 1u);
  EXPECT_EQ(f.patterns[0].axes[0].expression, "t");
  EXPECT_EQ(f.patterns[0].video_rate_hz, 5);
}

TEST(PatternFile, EntriesRunInFileOrder) {
  const char text[] =
      "# three patterns\n"
      "dt=1000: fx(t)=abs(1), fy(t)=0, fz(t)=0, videoRate=0;\n"
      "dt=0: fx(t)=0, fy(t)=abs(-3.5), fz(t)=0, videoRate=0;  dt=250: fx(t)=0, fy(t)=0,\n"
      "fz(t)=F(-0.5*t), videoRate=100;\n";
  const PatternFile f = parse_pattern_file(text, "three.txt");
  ASSERT_EQ(f.patterns.size(), 3u);
  EXPECT_EQ(f.patterns[0].duration_ms, 1000);
  EXPECT_EQ(f.patterns[1].duration_ms, 0);  // NONNEGATIVE: zero is allowed
  EXPECT_EQ(f.patterns[2].duration_ms, 250);
  EXPECT_EQ(f.patterns[2].video_rate_hz, 100);
  EXPECT_EQ(f.patterns[1].axes[1].kind, ModeKind::kAbsolute);
  EXPECT_EQ(f.patterns[1].axes[1].absolute_mm, -3.5);
  EXPECT_EQ(f.patterns[2].axes[2].kind, ModeKind::kForce);
  EXPECT_EQ(f.patterns[2].axes[2].expression, "-0.5*t");
  EXPECT_EQ(f.patterns[1].line, 3);
  EXPECT_EQ(f.patterns[2].line, 3);
  EXPECT_EQ(f.patterns[2].column, 56);
}

TEST(PatternFile, AbsWithABareNumberIsAbsolutePositioning) {
  const AxisMode half = only_x("abs(0.5)");
  EXPECT_EQ(half.kind, ModeKind::kAbsolute);
  EXPECT_EQ(half.absolute_mm, 0.5);
  EXPECT_TRUE(half.expression.empty());
  EXPECT_EQ(only_x("abs(-2)").absolute_mm, -2.0);
  EXPECT_EQ(only_x("abs( +1.5e-1 )").absolute_mm, 0.15);
  EXPECT_EQ(only_x("abs (\n 3 )").absolute_mm, 3.0);  // blanks around '(' too
  EXPECT_EQ(only_x("abs(- 2)").absolute_mm, -2.0);    // a signed number with a blank
  EXPECT_EQ(only_x("abs(.25)").absolute_mm, 0.25);
  EXPECT_EQ(only_x("abs(7.)").absolute_mm, 7.0);
  EXPECT_EQ(only_x("abs(0)").absolute_mm, 0.0);
  EXPECT_EQ(only_x("abs(12.5)").column, 16);
}

TEST(PatternFile, AbsOfAnExpressionIsAFormula) {
  for (const char* mode : {"abs(t-1)", "abs(sin(t))", "abs(pi)", "abs(-(2))", "abs(0.5)+t",
                           "abs(2)*abs(t)", "abs(1e-3*t)"}) {
    const AxisMode m = only_x(mode);
    EXPECT_EQ(m.kind, ModeKind::kFormula) << mode;
    EXPECT_EQ(m.expression, mode);
  }
  EXPECT_DOUBLE_EQ(value_at(only_x("abs(t-1)").expression, 0.25), 0.75);
}

TEST(PatternFile, CommasInsideParenthesesBelongToTheExpression) {
  const AxisMode m = only_x("pow(t,2)");
  EXPECT_EQ(m.kind, ModeKind::kFormula);
  EXPECT_EQ(m.expression, "pow(t,2)");
  EXPECT_DOUBLE_EQ(value_at(m.expression, 3.0), 9.0);
  EXPECT_DOUBLE_EQ(value_at(only_x("fmod(t, 0.5) + atan2(t, 1)").expression, 1.2),
                   std::fmod(1.2, 0.5) + std::atan2(1.2, 1.0));
  EXPECT_DOUBLE_EQ(value_at(only_x("min(t, max(0.1, 0.2))").expression, 1.0), 0.2);
  const AxisMode force = only_x("F(pow(t, 2) - 1)");
  EXPECT_EQ(force.kind, ModeKind::kForce);
  EXPECT_EQ(force.expression, "pow(t, 2) - 1");
}

TEST(PatternFile, FormulaeUseOperatorsComparisonsAndTernaries) {
  EXPECT_DOUBLE_EQ(value_at(only_x("t < 0.5 ? 0 : 2^2").expression, 0.75), 4.0);
  EXPECT_DOUBLE_EQ(value_at(only_x("(t >= 0.5) + (t == 1) + (t != 1) + (t <= 2)").expression, 1.0),
                   3.0);
  EXPECT_DOUBLE_EQ(value_at(only_x("-1.5e-3 * t + 2*_pi").expression, 2.0), -3e-3 + 2 * M_PI);
}

TEST(PatternFile, ForceFeedbackMayStandOnAnyAxis) {
  // Whether an axis has a force channel is the rig's business (ipamacs check), not syntax.
  const Pattern p =
      parse_pattern_file("dt=10: fx(t)=F(1), fy(t)=F (\n2 ), fz(t)=F(-1+0*t), videoRate=0;", "f")
          .patterns.at(0);
  for (const AxisMode& m : p.axes) EXPECT_EQ(m.kind, ModeKind::kForce);
  EXPECT_EQ(p.axes[1].expression, "2");
}

TEST(PatternFile, KeepsNumbersExactly) {
  const Pattern p =
      parse_pattern_file("dt=2147483647: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=2147483647;", "max")
          .patterns.at(0);
  EXPECT_EQ(p.duration_ms, 2147483647);
  EXPECT_EQ(p.video_rate_hz, 2147483647);
  EXPECT_EQ(only_x("abs(-12.345678901234567)").absolute_mm, -12.345678901234567);
}

TEST(PatternFile, LoadsFromDiskAndReportsUnreadableFiles) {
  const std::string path = testing::TempDir() + "pattern_file_test.txt";
  {
    std::ofstream out(path);
    out << kSpecExample;
  }
  const PatternFile f = load_pattern_file(path);
  EXPECT_EQ(f.source, path);
  ASSERT_EQ(f.patterns.size(), 1u);
  expect_spec_example(f.patterns[0]);
  std::remove(path.c_str());

  try {
    load_pattern_file(path);
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(std::string(e.what()), path + ": cannot open file (No such file or directory)");
  }
  EXPECT_THROW(load_pattern_file(testing::TempDir()), ParseError);  // a directory
}

std::string load_error(const std::string& path, const PatternFileLimits& limits = {}) {
  try {
    load_pattern_file(path, limits);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "no error";
}

// A fresh directory per test, so parallel runs never share files.
std::string temp_dir() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = testing::TempDir() + "pattern_file_test_" + info->name() + "/";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(PatternFile, RefusesDevicesAndDirectoriesWithoutReadingThem) {
  // /dev/zero ended in std::bad_alloc; now it is refused before it is opened.
  EXPECT_EQ(load_error("/dev/zero"),
            "/dev/zero: cannot read a pattern file from a character device (expected a regular "
            "file or a pipe)");
  const std::string dir = temp_dir();
  EXPECT_EQ(load_error(dir), dir +
                                 ": cannot read a pattern file from a directory (expected a "
                                 "regular file or a pipe)");
}

TEST(PatternFile, RefusesFilesAboveTheSizeLimit) {
  const std::string path = temp_dir() + "p.txt";
  const std::string entry = "dt=1: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n";  // 46 bytes
  ASSERT_EQ(entry.size(), 46u);
  std::ofstream(path) << entry << entry;
  PatternFileLimits limits;
  limits.max_bytes = 92;
  EXPECT_EQ(load_pattern_file(path, limits).patterns.size(), 2u);  // at the limit
  limits.max_bytes = 91;
  EXPECT_EQ(load_error(path, limits),
            path + ": is 92 bytes, above the limit of 91 bytes for a pattern file");
  try {
    parse_pattern_file(entry + entry, "text", limits);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "text: is 92 bytes, above the limit of 91 bytes for a pattern file");
  }
  EXPECT_EQ(PatternFileLimits{}.max_bytes, 16u << 20);  // the documented default
}

TEST(PatternFile, RefusesMoreEntriesThanTheLimit) {
  const std::string entry = "dt=1: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;\n";
  PatternFileLimits limits;
  limits.max_entries = 2;
  EXPECT_EQ(parse_pattern_file(entry + entry, "p.txt", limits).patterns.size(), 2u);
  try {
    parse_pattern_file(entry + entry + "  " + entry, "p.txt", limits);
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), 3);
    EXPECT_EQ(e.message(),
              "more than 2 entries in a pattern file (the limit: the control program compiles "
              "every expression of every entry before the run)");
  }
  EXPECT_EQ(PatternFileLimits{}.max_entries, 100000u);
}

TEST(PatternFile, SkipsAUtf8ByteOrderMark) {
  const PatternFile f = parse_pattern_file("\xEF\xBB\xBF"s + kSpecExample, "bom.txt");
  ASSERT_EQ(f.patterns.size(), 1u);
  expect_spec_example(f.patterns[0]);
  // Columns count from after the mark: the bad key is at 1:1, and shown without it.
  try {
    parse_pattern_file(
        "\xEF\xBB\xBF"
        "dx=1: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;",
        "bom.txt");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "bom.txt:1:1: expected 'dt=' at the start of an entry, found 'dx='");
  }
  // A mark elsewhere is not skipped: it is a character the format does not allow.
  EXPECT_THROW(parse_pattern_file("dt=1\xEF\xBB\xBF: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;", "b"),
               ParseError);
}

TEST(PatternFile, RepeatedExpressionsAreCheckedForEachDuration) {
  // The parser compiles a repeated text once; the check over 0 … dt must still run for
  // every new dt: 1/(t-1) is finite up to 0.5 s but not at 1 s.
  const std::string ok = "dt=500: fx(t)=1/(t-1), fy(t)=0, fz(t)=0, videoRate=0;\n";
  const std::string bad = "dt=1000: fx(t)=1/(t-1), fy(t)=0, fz(t)=0, videoRate=0;\n";
  EXPECT_EQ(parse_pattern_file(ok + ok + ok, "p").patterns.size(), 3u);
  try {
    parse_pattern_file(ok + ok + bad, "p");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()),
              "p:3:16: fx(t) expression is not finite at t = 1 s (value inf)");
  }
  // Many distinct texts (more than the parser's cache holds) all come back right.
  std::string many;
  for (int k = 0; k < 600; ++k) {
    many += "dt=1: fx(t)=" + std::to_string(k) + "*t, fy(t)=0, fz(t)=0, videoRate=0;\n";
  }
  const PatternFile f = parse_pattern_file(many, "many");
  ASSERT_EQ(f.patterns.size(), 600u);
  EXPECT_EQ(f.patterns[599].axes[0].expression, "599*t");
  EXPECT_DOUBLE_EQ(value_at(f.patterns[599].axes[0].expression, 2.0), 1198.0);
}

TEST(PatternFile, ErrorMessageHasSourceLineAndColumn) {
  try {
    parse_pattern_file("dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0 fz(t)=F(-1), videoRate=10;",
                       "patterns.txt");
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_STREQ(e.what(), "patterns.txt:1:38: expected ',' after fy(t) mode, found 'fz'");
    EXPECT_EQ(e.source(), "patterns.txt");
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.column(), 38);
    EXPECT_EQ(e.message(), "expected ',' after fy(t) mode, found 'fz'");
  }
}

// Inputs of the kind the fuzzer (fuzz/pattern_file_fuzz.cpp) generates: each must end in a
// result or a ParseError, never in a crash or another exception.
TEST(PatternFile, SurvivesHostileInputs) {
  const std::string tail = ", fy(t)=0, fz(t)=0, videoRate=0;";
  // muparser refuses expressions longer than its limit (5000 characters in 2.3).
  std::string sum = "t";
  for (int i = 0; i < 10000; ++i) sum += "+t";
  try {
    parse_pattern_file("dt=10: fx(t)=" + sum + tail, "long");
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), "invalid fx(t) expression: expression too long");
    EXPECT_EQ(e.column(), 14);
  }
  // Deep nesting within the limit is fine.
  const std::string deep = std::string(2000, '(') + "t" + std::string(2000, ')');
  EXPECT_EQ(parse_pattern_file("dt=10: fx(t)=" + deep + tail, "deep").patterns.size(), 1u);
  // Bytes that are not UTF-8 are shown escaped; long tokens are shortened.
  try {
    parse_pattern_file("\xff\xfe", "binary");
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), "expected 'dt=' at the start of an entry, found '\\xff'");
  }
  try {
    parse_pattern_file("dt=" + std::string(100, '9') + "x:", "long token");
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), "dt must be a non-negative integer (milliseconds), found '" +
                               std::string(40, '9') + "...'");
  }
  // Many entries on one line: positions stay exact.
  std::string many;
  for (int i = 0; i < 2000; ++i) many += "dt=1: fx(t)=t, fy(t)=0, fz(t)=0, videoRate=0; ";
  const PatternFile f = parse_pattern_file(many, "many");
  ASSERT_EQ(f.patterns.size(), 2000u);
  EXPECT_EQ(f.patterns.back().column, 1999 * 46 + 1);
}

struct Malformed {
  const char* name;
  std::string text;
  int line;
  int column;
  std::string message;
};

// Each line, column and message was worked out from the text by hand: the column is that
// of the offending character (1-based, in characters); a token missing at the end of the
// file is reported just after the last non-blank character.
const Malformed kMalformed[] = {
    {"EmptyFile", ""s, 1, 1,
     "no pattern in file (expected at least one entry 'dt=<ms>: fx(t)=<mode>, fy(t)=<mode>, "
     "fz(t)=<mode>, videoRate=<Hz>;')"},
    {"OnlyComments", "# a comment\n  ## another\n\n"s, 1, 1,
     "no pattern in file (expected at least one entry 'dt=<ms>: fx(t)=<mode>, fy(t)=<mode>, "
     "fz(t)=<mode>, videoRate=<Hz>;')"},
    {"MissingSemicolonAtEnd", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10"s, 1,
     64, "unterminated entry: expected ';' before end of file"},
    {"MissingSemicolonThenComment",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10\n# trailing comment\n"s, 1,
     64, "unterminated entry: expected ';' before end of file"},
    {"NegativeDt", "dt=-5: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 4,
     "dt must be a non-negative integer (milliseconds), found '-5'"},
    {"FractionalDt", "dt=2.5: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 4,
     "dt must be a non-negative integer (milliseconds), found '2.5'"},
    {"DtWithUnit", "dt=5000ms: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 4,
     "dt must be a non-negative integer (milliseconds), found '5000ms'"},
    {"MissingDtValue", "dt=: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 4,
     "dt must be a non-negative integer (milliseconds), found ':'"},
    {"DtTooLarge", "dt=99999999999: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 4,
     "dt is too large (at most 2147483647 ms), found '99999999999'"},
    {"DtWithoutEquals", "dt 5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 4,
     "expected '=' after 'dt', found '5000'"},
    {"UppercaseDt", "DT=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 1,
     "expected 'dt=' at the start of an entry, found 'DT='"},
    {"EntryWithoutDt", "fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 1,
     "expected 'dt=' at the start of an entry, found 'fx(t)='"},
    {"MissingColon", "dt=5000 fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 9,
     "expected ':' after dt value, found 'fx'"},
    {"AxesOutOfOrder", "dt=5000: fy(t)=0, fx(t)=0.5*sin(5*t), fz(t)=F(-1), videoRate=10;"s, 1, 10,
     "expected 'fx(t)=', found 'fy(t)='"},
    {"AxisRepeated", "dt=5000: fx(t)=0.5*sin(5*t), fx(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 30,
     "expected 'fy(t)=', found 'fx(t)='"},
    {"MissingCommaAfterFy", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0 fz(t)=F(-1), videoRate=10;"s, 1,
     38, "expected ',' after fy(t) mode, found 'fz'"},
    {"MissingCommaAfterFz", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1) videoRate=10;"s, 1,
     51, "expected ',' after fz(t) mode, found 'videoRate'"},
    {"VideoRateMissing", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1);"s, 1, 50,
     "expected ',' after fz(t) mode, found ';'"},
    {"SquareBracketHeader", "dt=5000: fx[t]=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1,
     12, "expected '(' after 'fx', found '['"},
    {"WrongVariableInHeader", "dt=5000: fx(s)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s,
     1, 13, "expected 't' in 'fx(t)=', found 's'"},
    {"UnclosedHeader", "dt=5000: fx(t)=0.5*sin(5*t), fy(t=0, fz(t)=F(-1), videoRate=10;"s, 1, 34,
     "expected ')' in 'fy(t)=', found '='"},
    {"HeaderWithoutEquals", "dt=5000: fx(t)=0.5*sin(5*t), fy(t) 0, fz(t)=F(-1), videoRate=10;"s, 1,
     36, "expected '=' after 'fy(t)', found '0'"},
    {"EmptyMode", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=, fz(t)=F(-1), videoRate=10;"s, 1, 36,
     "expected a mode for fy(t) (abs(<number>), F(<expression>) or an expression in t), found ','"},
    {"UnknownVariable", "dt=5000: fx(t)=0.5*sin(5*x), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 26,
     "invalid fx(t) expression: unknown name 'x' (only the variable t, the constants pi and e, and "
     "the <math.h> functions are defined)"},
    {"UnknownFunction", "dt=5000: fx(t)=0.5*sinn(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 20,
     "invalid fx(t) expression: unknown name 'sinn' (only the variable t, the constants pi and e, "
     "and the <math.h> functions are defined)"},
    {"UnclosedParenthesis", "dt=5000: fx(t)=0.5*sin(5*t, fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1,
     23, "unbalanced parentheses: '(' is not closed before 'fy'"},
    {"ExtraClosingParenthesis",
     "dt=5000: fx(t)=0.5*sin(5*t)), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 28,
     "unbalanced parentheses: ')' without a matching '('"},
    {"UnclosedAtEndOfFile", "dt=5000: fx(t)=sin(t"s, 1, 19,
     "unbalanced parentheses: '(' is not closed before end of file"},
    {"AbsWithoutNumber", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=abs( ), fz(t)=F(-1), videoRate=10;"s,
     1, 41, "abs() needs a number (absolute position in mm) or an expression in t, found ')'"},
    {"AbsOverflow", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=abs(1e999), fz(t)=F(-1), videoRate=10;"s, 1,
     40, "abs() position must be a finite number, found '1e999'"},
    {"EmptyForce", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(), videoRate=10;"s, 1, 47,
     "empty force reference in F(): expected an expression in t (mN), found ')'"},
    {"ForceWithTwoValues", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1, 2), videoRate=10;"s,
     1, 49, "unexpected ',' in fz(t) force reference (one expression only)"},
    {"ForceNotWholeMode", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1)*2, videoRate=10;"s, 1,
     50, "F(...) must be the whole mode (force feedback), found '*' after it"},
    {"UnknownNameInForce", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-y), videoRate=10;"s, 1,
     48,
     "invalid fz(t) force reference: unknown name 'y' (only the variable t, the constants pi and "
     "e, and the <math.h> functions are defined)"},
    {"AssignmentInExpression",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=t=5, fz(t)=F(-1), videoRate=10;"s, 1, 37,
     "unexpected '=' in fy(t) expression (comparisons are ==, !=, <=, >=)"},
    {"UnicodeMinus", "dt=5000: fx(t)=0.5−sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1, 19,
     "unexpected character '−' in fx(t) expression"},
    {"BraceInExpression", "dt=5000: fx(t)=0.5*sin{5*t}, fy(t)=0, fz(t)=F(-1), videoRate=10;"s, 1,
     23, "unexpected character '{' in fx(t) expression"},
    {"StringLiteralInExpression",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=\"t\", fz(t)=F(-1), videoRate=10;"s, 1, 36,
     "unexpected character '\"' in fy(t) expression"},
    {"NulByteInExpression",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0\x00"
     ", fz(t)=F(-1), videoRate=10;"s,
     1, 37, "unexpected character '\\x00' in fy(t) expression"},
    {"HashInsideExpression",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0 # zero, fz(t)=F(-1), videoRate=10;"s, 1, 38,
     "unexpected character '#' in fy(t) expression"},
    {"NotFiniteAtStart", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=log(t), fz(t)=F(-1), videoRate=10;"s,
     1, 36, "fy(t) expression is not finite at t = 0 s (value -inf)"},
    {"NotFiniteLater", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=sqrt(1-t), fz(t)=F(-1), videoRate=10;"s,
     1, 36, "fy(t) expression is not finite at t = 1.5 s (value nan)"},
    {"DanglingOperator", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0.5*, fz(t)=F(-1), videoRate=10;"s, 1,
     40, "invalid fy(t) expression: unexpected end of expression"},
    {"TwoValues", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=1 2, fz(t)=F(-1), videoRate=10;"s, 1, 38,
     "invalid fy(t) expression: unexpected value \"2\""},
    {"FractionalVideoRate", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=2.5;"s, 1,
     62, "videoRate must be a non-negative integer, found '2.5'"},
    {"NegativeVideoRate", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=-1;"s, 1,
     62, "videoRate must be a non-negative integer, found '-1'"},
    {"VideoRateTooLarge",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=3000000000;"s, 1, 62,
     "videoRate is too large (at most 2147483647 Hz), found '3000000000'"},
    {"VideoRateLowercase", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videorate=10;"s, 1,
     52, "expected 'videoRate=', found 'videorate='"},
    {"ColonInsteadOfSemicolon", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10:"s,
     1, 64, "expected ';' after videoRate value, found ':'"},
    {"TrailingGarbage", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10; extra"s,
     1, 66, "expected 'dt=' at the start of an entry, found 'extra'"},
    {"TrailingComment",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10; # comment"s, 1, 66,
     "expected 'dt=' at the start of an entry, found '#' ('#' starts a comment only as the first "
     "non-blank character of a line)"},
    {"ControlCharacter",
     "\x01"
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;"s,
     1, 1, "expected 'dt=' at the start of an entry, found '\\x01'"},
    {"EndOfFileAfterHeader", "dt=5000: fx(t)=0, fy(t)="s, 1, 25,
     "unterminated entry: expected a mode for fy(t) (abs(<number>), F(<expression>) or an "
     "expression in t) before end of file"},
    {"EndOfFileAfterDt", "dt=5000"s, 1, 8,
     "unterminated entry: expected ':' after dt value before end of file"},
    {"WrappedEntryErrorOnLine4",
     "# header\ndt=1000:\n  fx(t)=0,\n  fy(t)=2*q,\n  fz(t)=0,\n  videoRate=0;\n"s, 4, 11,
     "invalid fy(t) expression: unknown name 'q' (only the variable t, the constants pi and e, and "
     "the <math.h> functions are defined)"},
    {"SecondEntryBad",
     "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=10;\ndt=5000: fx(t)=0.5*sin(5*t), fy(t)=0, fz(t)=F(-1), videoRate=1e1;"s,
     2, 62, "videoRate must be a non-negative integer, found '1e1'"},
    {"TooFewArguments", "dt=5000: fx(t)=0.5*sin(5*t), fy(t)=pow(t), fz(t)=F(-1), videoRate=10;"s, 1,
     41, "invalid fy(t) expression: too few parameters for function \"pow\""},
};

class PatternFileMalformed : public testing::TestWithParam<Malformed> {};

TEST_P(PatternFileMalformed, ReportsPositionAndMessage) {
  const Malformed& m = GetParam();
  try {
    const PatternFile f = parse_pattern_file(m.text, "bad.txt");
    FAIL() << "parsed " << f.patterns.size() << " patterns from malformed input";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), m.message);
    EXPECT_EQ(e.line(), m.line);
    EXPECT_EQ(e.column(), m.column);
    EXPECT_EQ(std::string(e.what()), "bad.txt:" + std::to_string(m.line) + ":" +
                                         std::to_string(m.column) + ": " + m.message);
  }
}

INSTANTIATE_TEST_SUITE_P(PatternFile, PatternFileMalformed, testing::ValuesIn(kMalformed),
                         [](const testing::TestParamInfo<Malformed>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace ipamacs::controller
