// Fast text output (core/text_out.h) against printf, the reference it must equal digit for
// digit: random values over many magnitudes, values on and next to rounding ties, signed
// zeros, NaN and infinities; the buffered file's errors.
#include "core/text_out.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

namespace ipamacs::core {
namespace {

std::string fixed(double v, int decimals) {
  char buf[512];
  char* end = put_fixed(buf, buf + sizeof buf, v, decimals);
  return end ? std::string(buf, end) : "(no room)";
}

std::string printf_fixed(double v, int decimals) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

TEST(TextOut, FixedEqualsPrintfOnRandomValues) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-12, 14), decimals(0, 9);
  for (int k = 0; k < 300000; ++k) {
    const double v = mantissa(rng) * std::pow(10.0, exponent(rng));
    const int d = decimals(rng);
    ASSERT_EQ(fixed(v, d), printf_fixed(v, d)) << v << " with " << d << " decimals";
  }
}

TEST(TextOut, FixedEqualsPrintfAtRoundingTies) {
  // x.5 at the last decimal, exactly representable (ties: printf rounds half to even) and the
  // doubles next to them (not ties: the nearest decimal), where the fast path must hand over.
  for (int d = 0; d <= 6; ++d) {
    for (long m = -2000; m <= 2000; ++m) {
      const double tie = (static_cast<double>(m) + 0.5) / std::pow(2.0, 0) * std::pow(10.0, -d);
      for (double v : {tie, std::nextafter(tie, 1e300), std::nextafter(tie, -1e300),
                       static_cast<double>(m) * 0.125, static_cast<double>(m) / 1024.0}) {
        ASSERT_EQ(fixed(v, d), printf_fixed(v, d)) << v << " with " << d << " decimals";
      }
    }
  }
}

TEST(TextOut, FixedSignsLargeValuesAndNonFinite) {
  EXPECT_EQ(fixed(-1e-9, 6), "-0.000000");  // as printf: the sign of what was rounded away
  EXPECT_EQ(fixed(-0.0, 3), "-0.000");
  EXPECT_EQ(fixed(0.0, 0), "0");
  EXPECT_EQ(fixed(12.5, 0), printf_fixed(12.5, 0));
  EXPECT_EQ(fixed(1e300, 2), printf_fixed(1e300, 2));
  EXPECT_EQ(fixed(-123456789012.25, 1), printf_fixed(-123456789012.25, 1));
  EXPECT_EQ(fixed(std::numeric_limits<double>::quiet_NaN(), 6), "nan");
  EXPECT_EQ(fixed(-std::numeric_limits<double>::infinity(), 6), "-inf");
  char small[4];
  EXPECT_EQ(put_fixed(small, small + sizeof small, 123.456, 3), nullptr);  // no room
}

TEST(TextOut, GeneralEqualsPrintfAndOstream) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-9, 12);
  for (int k = 0; k < 100000; ++k) {
    const double v = mantissa(rng) * std::pow(10.0, exponent(rng));
    char buf[64], ref[64];
    char* end = put_general(buf, buf + sizeof buf, v, 9);
    ASSERT_NE(end, nullptr);
    std::snprintf(ref, sizeof ref, "%.9g", v);
    ASSERT_EQ(std::string(buf, end), ref);
  }
  std::ostringstream os;  // what `out.precision(9); out << v` wrote before
  os.precision(9);
  os << 0.001 << ' ' << 123456.789012 << ' ' << -4.5e-7;
  char buf[80];
  char* p = buf;
  for (double v : {0.001, 123456.789012, -4.5e-7}) {
    if (p != buf) *p++ = ' ';
    p = put_general(p, buf + sizeof buf, v, 9);
  }
  EXPECT_EQ(std::string(buf, p), os.str());
}

TEST(TextOut, TextFileWritesWhatItWasGiven) {
  const std::string path = ::testing::TempDir() + "text_out.tsv";
  {
    TextFile f(path);
    f.text("# a\tb\n");
    for (int k = 0; k < 100000; ++k) {  // more than one 64 KiB buffer
      f.fixed(k * 0.5, 1).tab().integer(-k).tab().value(0.25).newline();
    }
    f.close();
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "# a\tb");
  std::getline(in, line);
  EXPECT_EQ(line, "0.0\t0\t0.25");
  int rows = 1;
  std::string last;
  while (std::getline(in, line)) ++rows, last = line;
  EXPECT_EQ(rows, 100000);
  EXPECT_EQ(last, "49999.5\t-99999\t0.25");
}

TEST(TextOut, TextFileErrorsNameTheFile) {
  EXPECT_THROW(TextFile("/nonexistent/dir/x.tsv"), std::runtime_error);
  try {
    TextFile f("/dev/full");
    for (int k = 0; k < 100000; ++k) f.fixed(k, 3).newline();
    f.close();
    FAIL() << "wrote to /dev/full";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/full: write failed (No space left on device)");
  }
}

}  // namespace
}  // namespace ipamacs::core
