#include "controller/calibration_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/force_calibration.h"
#include "tests/core/same_calibration.h"
namespace ipamacs::controller {
namespace {

using namespace std::string_literals;

std::string source_dir() {
#ifdef IPAMACS_SOURCE_DIR
  return IPAMACS_SOURCE_DIR;
#else
  // tests/controller/<this file> → the repository root (CMake passes absolute paths).
  return std::filesystem::absolute(__FILE__).parent_path().parent_path().parent_path().string();
#endif
}

// docs/model.md#reference-values, reference calibration of the thesis rig.
ChannelCoefficients spec_x() {
  ChannelCoefficients c;
  c.a2 = 4.3248e-5;
  c.a1 = -0.016406;
  c.a0 = 0.74106;
  c.l_ofs_mm = 9;
  c.crosstalk = 0;
  c.slope_v_per_mn_mm = 0.0027836;
  c.offset_v_per_mn = 0.041505;
  return c;
}

ChannelCoefficients spec_z() {
  ChannelCoefficients c;
  c.a2 = 0.0013044;
  c.a1 = -0.099907;
  c.a0 = 2.5497;
  c.l_ofs_mm = 27;
  c.crosstalk = 0;
  c.slope_v_per_mn_mm = 0.0052878;
  c.offset_v_per_mn = 0.10033;
  return c;
}

// Exact equality: the file's decimal text and the literal above round to the same double.
// The law's values (core::ChannelCalibration) and the file's reserved terms.
void expect_same_values(const ChannelCoefficients& got, const ChannelCoefficients& want) {
  core::expect_same_calibration(got, want);
  EXPECT_EQ(got.j, want.j);
  EXPECT_EQ(got.v_correct, want.v_correct);
  EXPECT_EQ(got.v_max, want.v_max);
}

TEST(CalibrationFile, ReferenceFileHoldsTheSpecValues) {
  const std::string path = source_dir() + "/data/calibration/reference.calib";
  const CalibrationFile cal = load_calibration_file(path);
  ASSERT_TRUE(cal.x.has_value());
  ASSERT_TRUE(cal.z.has_value());
  expect_same_values(*cal.x, spec_x());
  expect_same_values(*cal.z, spec_z());
  // The reserved terms as the published program writes them.
  EXPECT_EQ(cal.x->j, 1.0);
  EXPECT_EQ(cal.x->v_correct, 1.0);
  EXPECT_EQ(cal.x->v_max, 10.0);
  // docs/model.md#reference-values: k_F(9 mm) ≈ 9.0 mN/mm and k_F(27 mm) ≈ 3.3 mN/mm (two
  // significant digits).
  const auto k_f = [](const ChannelCoefficients& c) {
    const double d = std::fabs(c.l_ofs_mm);
    return (c.a2 * d * d + c.a1 * d + c.a0) / (c.slope_v_per_mn_mm * d + c.offset_v_per_mn);
  };
  EXPECT_NEAR(k_f(*cal.x), 9.0, 0.05);
  EXPECT_NEAR(k_f(*cal.z), 3.3, 0.05);
}

// The reference numbers are written in code once (core::reference_calibration_x/z); the
// user's reference file must carry exactly those values.
TEST(CalibrationFile, ReferenceFileAgreesWithTheOneReferenceInCode) {
  const CalibrationFile cal =
      load_calibration_file(source_dir() + "/data/calibration/reference.calib");
  ASSERT_TRUE(cal.x && cal.z);
  core::expect_same_calibration(*cal.x, core::reference_calibration_x());
  core::expect_same_calibration(*cal.z, core::reference_calibration_z());
}

TEST(CalibrationFile, ParsesOneLineEntriesInAnyChannelOrder) {
  const CalibrationFile cal = parse_calibration_file(
      "z-koef: a=0.0013044, b=-0.099907, c=2.5497, j=1, v_correct=1.0, v_max=10, l_ofs=27, "
      "crosstalk=0, slope=0.0052878, offset=0.10033;\n"
      "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, "
      "crosstalk=0, slope=0.0027836, offset=0.041505;\n",
      "cal.txt");
  EXPECT_EQ(cal.source, "cal.txt");
  ASSERT_TRUE(cal.x && cal.z);
  expect_same_values(*cal.x, spec_x());
  expect_same_values(*cal.z, spec_z());
  EXPECT_EQ(cal.z->line, 1);
  EXPECT_EQ(cal.x->line, 2);
  EXPECT_EQ(cal.x->column, 1);
}

TEST(CalibrationFile, AcceptsBlanksAroundEveryTokenWrappingAndComments) {
  const char text[] =
      "## wrapped, spaced and commented\n"
      "   z-koef :\n"
      "# inside the entry\n"
      "  a = 1.5 , b = -2 , c = +3e-1 ,\r\n"
      "\tj = 1 , v_correct = 1.0 , v_max = 10 ,\n"
      "  l_ofs = -27.5 , crosstalk = 0.01 , slope = .5 , offset = 5. ;";
  const CalibrationFile cal = parse_calibration_file(text, "spaced");
  EXPECT_FALSE(cal.x.has_value());
  ASSERT_TRUE(cal.z.has_value());
  EXPECT_EQ(cal.z->a2, 1.5);
  EXPECT_EQ(cal.z->a1, -2.0);
  EXPECT_EQ(cal.z->a0, 0.3);
  EXPECT_EQ(cal.z->l_ofs_mm, -27.5);
  EXPECT_EQ(cal.z->crosstalk, 0.01);
  EXPECT_EQ(cal.z->slope_v_per_mn_mm, 0.5);
  EXPECT_EQ(cal.z->offset_v_per_mn, 5.0);
  EXPECT_EQ(cal.z->line, 2);
  EXPECT_EQ(cal.z->column, 4);
}

TEST(CalibrationFile, KeepsAnyNumberInTheReservedTerms) {
  const CalibrationFile cal = parse_calibration_file(
      "x-koef: a=0, b=0, c=1, j=2, v_correct=0.5, v_max=-1e2, l_ofs=9, crosstalk=0, slope=1, "
      "offset=1;",
      "reserved");
  ASSERT_TRUE(cal.x.has_value());
  EXPECT_EQ(cal.x->j, 2.0);
  EXPECT_EQ(cal.x->v_correct, 0.5);
  EXPECT_EQ(cal.x->v_max, -100.0);
}

TEST(CalibrationFile, FormatsTheReferenceValuesReadably) {
  CalibrationFile cal;
  cal.x = spec_x();
  cal.z = spec_z();
  EXPECT_EQ(format_calibration_file(cal, "fitted 2024-05-01\nrig: reference"),
            "# fitted 2024-05-01\n"
            "# rig: reference\n"
            "x-koef: a=4.3248e-05, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, "
            "l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;\n"
            "z-koef: a=0.0013044, b=-0.099907, c=2.5497, j=1, v_correct=1.0, v_max=10, "
            "l_ofs=27, crosstalk=0, slope=0.0052878, offset=0.10033;\n");
}

TEST(CalibrationFile, RoundTripsExactly) {
  CalibrationFile cal;
  cal.x = spec_x();
  cal.z = spec_z();
  const CalibrationFile back =
      parse_calibration_file(format_calibration_file(cal, "comment\n\nwith a blank line"), "rt");
  ASSERT_TRUE(back.x && back.z);
  expect_same_values(*back.x, *cal.x);
  expect_same_values(*back.z, *cal.z);

  // Random doubles over many magnitudes, signs and awkward digits must come back bit-exact.
  std::mt19937_64 rng(20080607);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  // Up to 2^19 < 1e6 = kMaxCoefficientMagnitude, the largest magnitude the parser accepts.
  std::uniform_int_distribution<int> exponent(-300, 199);
  const auto draw = [&] { return std::ldexp(mantissa(rng), exponent(rng) / 10) * (1 + 1e-15); };
  for (int trial = 0; trial < 200; ++trial) {
    CalibrationFile r;
    ChannelCoefficients c;
    for (double* v : {&c.a2, &c.a1, &c.a0, &c.j, &c.v_correct, &c.v_max, &c.l_ofs_mm, &c.crosstalk,
                      &c.slope_v_per_mn_mm, &c.offset_v_per_mn}) {
      *v = draw();
    }
    if (trial % 3 == 0) c.crosstalk = std::ldexp(1.0, -1070);  // subnormal
    if (trial % 2 == 0) {
      r.z = c;
    } else {
      r.x = c;
    }
    const std::string text = format_calibration_file(r);
    const CalibrationFile parsed = parse_calibration_file(text, "random");
    ASSERT_EQ(parsed.x.has_value(), r.x.has_value()) << text;
    ASSERT_EQ(parsed.z.has_value(), r.z.has_value()) << text;
    expect_same_values(parsed.x ? *parsed.x : *parsed.z, c);
  }
}

TEST(CalibrationFile, FormatRejectsWhatCannotBeReadBack) {
  EXPECT_THROW(format_calibration_file(CalibrationFile{}), std::invalid_argument);
  CalibrationFile cal;
  cal.z = spec_z();
  cal.z->slope_v_per_mn_mm = std::nan("");
  EXPECT_THROW(format_calibration_file(cal), std::invalid_argument);
  cal.z->slope_v_per_mn_mm = INFINITY;
  EXPECT_THROW(format_calibration_file(cal), std::invalid_argument);
}

TEST(CalibrationFile, ReportsUnreadableFiles) {
  const std::string path = testing::TempDir() + "no_such_calibration_file.calib";
  try {
    load_calibration_file(path);
    FAIL() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(std::string(e.what()), path + ": cannot open file (No such file or directory)");
  }
}

std::string load_error(const std::string& path) {
  try {
    load_calibration_file(path);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "no error";
}

std::string parse_error(const std::string& text) {
  try {
    parse_calibration_file(text, "c.calib");
  } catch (const ParseError& e) {
    return e.what();
  }
  return "no error";
}

const std::string kReferenceZ =
    "z-koef: a=0.0013044, b=-0.099907, c=2.5497, j=1, v_correct=1.0, v_max=10, l_ofs=27, "
    "crosstalk=0, slope=0.0052878, offset=0.10033;\n";

// The Z entry with one value replaced: key=value for key=<reference value>.
std::string reference_z_with(const std::string& key, const std::string& value) {
  std::string text = kReferenceZ;
  const std::size_t at = text.find(" " + key + "=") + key.size() + 2;
  const std::size_t end = text.find_first_of(",;", at);
  return text.replace(at, end - at, value);
}

TEST(CalibrationFile, RefusesDevicesDirectoriesAndLargeFiles) {
  // `run --calib /dev/zero` hung reading forever; now it is refused before it is opened.
  EXPECT_EQ(load_error("/dev/zero"),
            "/dev/zero: cannot read a calibration file from a character device (expected a "
            "regular file or a pipe)");
  const std::string dir = testing::TempDir() + "calibration_file_test_dir/";
  std::filesystem::create_directories(dir);
  EXPECT_EQ(load_error(dir), dir +
                                 ": cannot read a calibration file from a directory (expected "
                                 "a regular file or a pipe)");
  // Just above 1 MiB: comment lines before a valid entry.
  const std::string path = dir + "big.calib";
  const std::string comments(kMaxCalibrationFileBytes + 1 - kReferenceZ.size(), '#');
  std::ofstream(path) << comments << kReferenceZ.substr(0, kReferenceZ.size() - 1) << "\n\n";
  EXPECT_EQ(load_error(path), path +
                                  ": is 1048578 bytes, above the limit of 1048576 bytes (1 MiB) "
                                  "for a calibration file");
  std::ofstream(path) << "#\n" << kReferenceZ;
  EXPECT_TRUE(load_calibration_file(path).z.has_value());
}

TEST(CalibrationFile, SkipsAUtf8ByteOrderMark) {
  const CalibrationFile cal = parse_calibration_file("\xEF\xBB\xBF" + kReferenceZ, "bom.calib");
  ASSERT_TRUE(cal.z.has_value());
  expect_same_values(*cal.z, spec_z());
  EXPECT_EQ(cal.z->column, 1);  // counted from after the mark
  EXPECT_EQ(
      parse_error("\xEF\xBB\xBF"
                  "y-koef: a=1;"),
      "c.calib:1:1: expected 'x-koef:' or 'z-koef:' at the start of an entry, found 'y-koef'");
}

TEST(CalibrationFile, RecordsWhereEachValueStands) {
  const CalibrationFile cal = parse_calibration_file("\n  " + kReferenceZ, "c.calib");
  ASSERT_TRUE(cal.z.has_value());
  EXPECT_EQ(cal.z->at(CalibrationKey::kA).line, 2);
  EXPECT_EQ(cal.z->at(CalibrationKey::kA).column, 13);  // "  z-koef: a=" is 12 characters
  EXPECT_EQ(cal.z->at(CalibrationKey::kOffset).column,
            static_cast<int>(kReferenceZ.find("0.10033")) + 3);
}

TEST(CalibrationFile, RejectsCoefficientsNoBeamCanHave) {
  // 1e300 is finite, but no coefficient of a real beam comes near ±1e6 in any unit used.
  const std::string c_column = std::to_string(kReferenceZ.find(" c=") + 4);
  EXPECT_EQ(parse_error(reference_z_with("c", "1e300")),
            "c.calib:1:" + c_column +
                ": c is '1e300', outside ±1e+06, the range of any real calibration "
                "coefficient (a typo or a unit mistake?)");
  EXPECT_NE(parse_error(reference_z_with("slope", "-2e6")).find("slope is '-2e6', outside ±1e+06"),
            std::string::npos);
  EXPECT_NE(parse_error(reference_z_with("v_max", "1e300")).find("v_max is '1e300'"),
            std::string::npos);                                          // reserved terms too
  EXPECT_EQ(parse_error(reference_z_with("l_ofs", "1e6")), "no error");  // the bound itself
}

TEST(CalibrationFile, RejectsASensitivityOrSpringConstantThatIsZeroEverywhere) {
  const std::string zero_gain = reference_z_with("offset", "0");
  const std::string zero_both =
      zero_gain.substr(0, zero_gain.find("slope=")) + "slope=0, offset=0;";
  EXPECT_EQ(parse_error(zero_both),
            "c.calib:1:" + std::to_string(zero_both.find("slope=0") + 7) +
                ": z-koef: slope and offset are both 0: U/F = slope·l + offset is 0 V/mN "
                "at every lever arm (the force U / (U/F) would be infinite)");
  const std::string k_zero =
      "z-koef: a=0, b=0, c=0, j=1, v_correct=1.0, v_max=10, l_ofs=27, "
      "crosstalk=0, slope=0.0052878, offset=0.10033;";
  EXPECT_EQ(parse_error(k_zero),
            "c.calib:1:11: z-koef: a, b and c are all 0: k_U = a·l² + b·l + c is 0 V/mm at every "
            "lever arm (the force feedback's spring constant would be 0)");
  // One of slope and offset zero is fine: U/F is then a constant or proportional to l.
  EXPECT_EQ(parse_error(reference_z_with("slope", "0")), "no error");
  EXPECT_EQ(parse_error(zero_gain), "no error");
}

TEST(CalibrationSense, TheReferenceCalibrationMakesSenseOverTheReferenceTravel) {
  const CalibrationFile cal =
      load_calibration_file(source_dir() + "/data/calibration/reference.calib");
  // Y travels ±12.5 mm on the reference rig (data/rig/reference.toml).
  EXPECT_TRUE(calibration_sense_problems(cal, -12.5, 12.5).empty());
  EXPECT_TRUE(calibration_sense_problems(cal, 0, 0).empty());
  EXPECT_THROW(calibration_sense_problems(cal, 1, -1), std::invalid_argument);
  EXPECT_THROW(calibration_sense_problems(cal, NAN, 1), std::invalid_argument);
}

std::vector<CalibrationProblem> problems_of(const std::string& text, double y_min, double y_max) {
  return calibration_sense_problems(parse_calibration_file(text, "c.calib"), y_min, y_max);
}

TEST(CalibrationSense, ANegativeSensitivityIsLocatedAtTheCoefficient) {
  // Negative gains: U/F < 0 everywhere. The slope's term is the most negative at l = 39.5.
  std::string neg = reference_z_with("slope", "-0.0052878");
  neg = neg.replace(neg.find("offset=0.10033"), 14, "offset=-0.10033");
  const auto p = problems_of(neg, -12.5, 12.5);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].where, "c.calib:1:" + std::to_string(neg.find("-0.0052878") + 1));
  EXPECT_EQ(p[0].message,
            "z-koef: the sensitivity U/F = slope·l + offset is -0.309198 V/mN at l = 39.5 mm "
            "(Y = 12.5 mm), expected finite and > 0 over the whole travel (lever arms l = |l_ofs| "
            "+ Y = 14.5 … 39.5 mm for the Y travel -12.5 … 12.5 mm): the force U / (U/F) would "
            "be infinite or of the wrong sign");
  EXPECT_EQ(p[0].text(), p[0].where + ": " + p[0].message);
}

TEST(CalibrationSense, ASensitivityThatCrossesZeroInsideTheTravelIsFound) {
  // U/F = 0.01·l − 0.2 is > 0 only for l > 20 mm: fine at Y = 12.5 (l = 39.5), not at
  // Y = −12.5 (l = 14.5, U/F = −0.055). Blamed on the offset, the negative term.
  std::string text = reference_z_with("slope", "0.01");
  text = text.replace(text.find("offset=0.10033"), 14, "offset=-0.2");
  const auto p = problems_of(text, -12.5, 12.5);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].where, "c.calib:1:" + std::to_string(text.find("-0.2") + 1));
  EXPECT_NE(p[0].message.find("is -0.055 V/mN at l = 14.5 mm (Y = -12.5 mm)"), std::string::npos)
      << p[0].message;
  // A travel that keeps l above 20 mm is fine.
  EXPECT_TRUE(problems_of(text, 0, 12.5).empty());
}

TEST(CalibrationSense, ASpringConstantNegativeOnlyAtTheParabolasVertexIsFound) {
  // k_U = 0.01·l² − 0.4·l + 3.9: 0.2025 at l = 14.5, 3.7025 at 39.5, but −0.1 at the
  // vertex l = 20 (Y = −7): the ends alone would miss it. b's term (−8) is the most negative.
  const std::string text =
      "z-koef: a=0.01, b=-0.4, c=3.9, j=1, v_correct=1.0, v_max=10, l_ofs=27, crosstalk=0, "
      "slope=0.0052878, offset=0.10033;";
  const auto p = problems_of(text, -12.5, 12.5);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].where, "c.calib:1:" + std::to_string(text.find("-0.4") + 1));
  EXPECT_NE(p[0].message.find("k_U = a·l² + b·l + c is -0.1 V/mm at l = 20 mm (Y = -7 mm)"),
            std::string::npos)
      << p[0].message;
  EXPECT_NE(p[0].message.find("so that k_F = k_U / (U/F) > 0 mN/mm"), std::string::npos);
  EXPECT_TRUE(problems_of(text, 0, 12.5).empty());  // l from 27: past the vertex, all > 0
}

TEST(CalibrationSense, NonFiniteValuesBuiltInCodeAreProblemsWithoutALocation) {
  CalibrationFile cal;
  cal.source = "built";
  cal.x = spec_x();
  cal.x->slope_v_per_mn_mm = std::nan("");
  cal.z = spec_z();
  cal.z->a0 = INFINITY;  // k_U infinite
  const auto p = calibration_sense_problems(cal, -12.5, 12.5);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].where, "built");
  EXPECT_NE(p[0].message.find("x-koef: the sensitivity U/F = slope·l + offset is nan"),
            std::string::npos)
      << p[0].message;
  EXPECT_NE(p[1].message.find("z-koef: the spring constant k_U = a·l² + b·l + c is inf"),
            std::string::npos)
      << p[1].message;
}

struct Malformed {
  const char* name;
  std::string text;
  int line;
  int column;
  std::string message;
};

// Positions worked out from the text by hand (1-based, in characters); a token missing at
// the end of the file is reported just after the last non-blank character.
const Malformed kMalformed[] = {
    {"EmptyFile", ""s, 1, 1,
     "no calibration entry in file (expected 'x-koef: …;' or 'z-koef: …;')"},
    {"OnlyComments", "# nothing\n   # here\n"s, 1, 1,
     "no calibration entry in file (expected 'x-koef: …;' or 'z-koef: …;')"},
    {"UnknownChannel",
     "y-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 1, "expected 'x-koef:' or 'z-koef:' at the start of an entry, found 'y-koef'"},
    {"UppercaseChannel",
     "X-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 1, "expected 'x-koef:' or 'z-koef:' at the start of an entry, found 'X-koef'"},
    {"ChannelWithSuffix",
     "x-koefs: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 1, "expected 'x-koef:' or 'z-koef:' at the start of an entry, found 'x-koefs'"},
    {"MissingColon",
     "x-koef a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 8, "expected ':' after 'x-koef', found 'a'"},
    {"KeyOutOfOrder",
     "x-koef: b=-0.016406, a=4.3248e-5, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 9, "expected 'a=', found 'b='"},
    {"MissingKey",
     "x-koef: a=4.3248e-5, b=-0.016406, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 35, "expected 'c=', found 'j='"},
    {"MissingEquals",
     "x-koef: a=4.3248e-5, b -0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 24, "expected '=' after 'b', found '-0.016406'"},
    {"NotANumber",
     "x-koef: a=4.3248e-5, b=-0.016406, c=x, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 37, "c must be a number, found 'x'"},
    {"NumberWithUnit",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9mm, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 82, "l_ofs must be a number, found '9mm'"},
    {"TwoDecimalPoints",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.741.06, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 37, "c must be a number, found '0.741.06'"},
    {"EmptyValue",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=, offset=0.041505;"s,
     1, 104, "slope must be a number, found ','"},
    {"ReservedNotANumber",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=ten, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 72, "v_max must be a number (reserved term, kept unused), found 'ten'"},
    {"OutOfRange",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=1e999;"s,
     1, 122, "offset is out of range, found '1e999'"},
    {"MissingComma",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0 slope=0.0027836, offset=0.041505;"s,
     1, 97, "expected ',' after the value of crosstalk, found 'slope'"},
    {"SemicolonTooEarly",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1; v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     1, 49, "expected ',' after the value of j, found ';'"},
    {"TrailingCommaBeforeSemicolon",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505,;"s,
     1, 130, "expected ';' after the value of offset, found ','"},
    {"MissingSemicolon",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505"s,
     1, 130, "unterminated entry: expected ';' before end of file"},
    {"EndOfFileInside", "z-koef: a=1, b="s, 1, 16,
     "unterminated entry: expected the value of b before end of file"},
    {"EndOfFileAfterChannel", "z-koef"s, 1, 7,
     "unterminated entry: expected ':' after 'z-koef' before end of file"},
    {"DuplicateChannel",
     "# cal\nx-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;\nx-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505;"s,
     3, 1, "duplicate x-koef entry (the first is on line 2)"},
    {"TrailingComment",
     "x-koef: a=4.3248e-5, b=-0.016406, c=0.74106, j=1, v_correct=1.0, v_max=10, l_ofs=9, crosstalk=0, slope=0.0027836, offset=0.041505; # the X channel"s,
     1, 132,
     "expected 'x-koef:' or 'z-koef:' at the start of an entry, found '#' ('#' starts a comment "
     "only as the first non-blank character of a line)"},
    {"WrappedErrorOnLine3",
     "z-koef: a=1, b=2, c=3,\n  j=1, v_correct=1.0, v_max=10,\n  l_ofs=27, crosstalk=0, slope=0.005 offset=0.1;\n"s,
     3, 38, "expected ',' after the value of slope, found 'offset'"},
    {"PatternEntryInCalibrationFile", "dt=5000: fx(t)=0, fy(t)=0, fz(t)=0, videoRate=0;"s, 1, 1,
     "expected 'x-koef:' or 'z-koef:' at the start of an entry, found 'dt'"},
};

class CalibrationFileMalformed : public testing::TestWithParam<Malformed> {};

TEST_P(CalibrationFileMalformed, ReportsPositionAndMessage) {
  const Malformed& m = GetParam();
  try {
    parse_calibration_file(m.text, "bad.calib");
    FAIL() << "parsed malformed input";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.message(), m.message);
    EXPECT_EQ(e.line(), m.line);
    EXPECT_EQ(e.column(), m.column);
    EXPECT_EQ(std::string(e.what()), "bad.calib:" + std::to_string(m.line) + ":" +
                                         std::to_string(m.column) + ": " + m.message);
  }
}

INSTANTIATE_TEST_SUITE_P(CalibrationFile, CalibrationFileMalformed, testing::ValuesIn(kMalformed),
                         [](const testing::TestParamInfo<Malformed>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace ipamacs::controller
