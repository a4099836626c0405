#include "core/toml_reader.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace ipamacs::core {
namespace {

// The caller's own error type: the layer must raise it, not one of its own.
struct TestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
[[noreturn]] void raise_test(const std::string& m) { throw TestError(m); }

// The message the reader raises while reading `text` with `read`.
template <typename Read>
std::string error_of(const std::string& text, Read read) {
  const TomlReader r("file.toml", raise_test);
  try {
    const toml::table root = r.parse(text);
    read(r, root);
  } catch (const TestError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TomlReader, SyntaxErrorIsLocatedAndRaisedAsTheCallersType) {
  const TomlReader r("file.toml", raise_test);
  EXPECT_THROW(r.parse("[a]\nx = = 1\n"), TestError);
  const std::string e = error_of("[a]\nx = = 1\n", [](const TomlReader&, const toml::table&) {});
  EXPECT_EQ(e.rfind("file.toml:2:", 0), 0u) << e;  // line 2, the column of the second '='
}

TEST(TomlReader, WrongTypesNameTheValueAndWhatWasExpected) {
  auto read = [](const char* key, auto get) {
    return error_of(std::string("[t]\n") + key, [&](const TomlReader& r, const toml::table& root) {
      get(r, *root.at_path("t.k").node());
    });
  };
  EXPECT_EQ(read("k = 1", [](const TomlReader& r, const toml::node& n) { r.text(n, "[t] k"); }),
            "file.toml:2:5: [t] k: expected a string");
  EXPECT_EQ(read("k = 'x'", [](const TomlReader& r, const toml::node& n) { r.number(n, "[t] k"); }),
            "file.toml:2:5: [t] k: expected a number");
  EXPECT_EQ(read("k = inf", [](const TomlReader& r, const toml::node& n) { r.number(n, "[t] k"); }),
            "file.toml:2:5: [t] k: expected a finite number");
  EXPECT_EQ(read("k = 0", [](const TomlReader& r, const toml::node& n) { r.positive(n, "[t] k"); }),
            "file.toml:2:5: [t] k: expected a number > 0");
  EXPECT_EQ(read("k = 1", [](const TomlReader& r, const toml::node& n) { r.boolean(n, "[t] k"); }),
            "file.toml:2:5: [t] k: expected true or false");
  EXPECT_EQ(
      read("k = 256", [](const TomlReader& r, const toml::node& n) { r.index(n, "[t] k", 255); }),
      "file.toml:2:5: [t] k: expected an integer in 0 … 255");
  EXPECT_EQ(read("k = 1.5", [](const TomlReader& r, const toml::node& n) { r.index(n, "[t] k"); }),
            "file.toml:2:5: [t] k: expected an integer >= 0");
  EXPECT_EQ(read("k = 1", [](const TomlReader& r, const toml::node& n) { r.table(n, "[t.k]"); }),
            "file.toml:2:5: [t.k]: expected a table");
}

TEST(TomlReader, RealAcceptsInfinityWhereTheCallerGivesItAMeaning) {
  const TomlReader r("file.toml", raise_test);
  const toml::table root = r.parse("ti = inf\n");
  EXPECT_EQ(r.real(*root.get("ti"), "ti"), HUGE_VAL);
}

TEST(TomlReader, QuantityOutsideItsRangeSaysTheRangeWithItsUnit) {
  auto quantity = [](const std::string& value, const TomlRange& range) {
    return error_of("[screw]\nmass_kg = " + value + "\n",
                    [&](const TomlReader& r, const toml::table& root) {
                      r.quantity(*root.at_path("screw.mass_kg").node(), "[screw] mass_kg", range);
                    });
  };
  const TomlRange mass = TomlRange::non_negative("a mass", "kg");
  EXPECT_EQ(quantity("-0.1", mass),
            "file.toml:2:11: [screw] mass_kg = -0.1: expected a mass >= 0 kg");
  EXPECT_EQ(quantity("nan", mass),
            "file.toml:2:11: [screw] mass_kg = nan: expected a mass >= 0 kg");
  EXPECT_EQ(quantity("'x'", mass), "file.toml:2:11: [screw] mass_kg: expected a number");
  EXPECT_EQ(quantity("2", TomlRange::between("a duty cycle", "", 0.0, 1.0, true, true)),
            "file.toml:2:11: [screw] mass_kg = 2: expected a duty cycle in (0, 1)");
  EXPECT_EQ(quantity("0", TomlRange::positive("a lag", "s", "why")),
            "file.toml:2:11: [screw] mass_kg = 0: expected a lag > 0 s (why)");
  EXPECT_EQ(quantity("inf", TomlRange::finite("a height", "mm")),
            "file.toml:2:11: [screw] mass_kg = inf: expected a finite number (a height) in mm");
  const TomlReader r("file.toml", raise_test);
  const toml::table ok = r.parse("m = 0.25\n");
  EXPECT_EQ(r.quantity(*ok.get("m"), "m", mass), 0.25);
}

TEST(TomlReader, UnknownKeysAndTablesAreLocatedAndListTheKnownOnes) {
  auto unknown = [](const std::string& text, const char* key) {
    return error_of(text, [&](const TomlReader& r, const toml::table& root) {
      r.unknown(*root.at_path(std::string("daq.") + key).node(), key, "[daq]", "a, b");
    });
  };
  EXPECT_EQ(unknown("[daq]\na = 1\nrat_hz = 5\n", "rat_hz"),
            "file.toml:3:10: unknown key 'rat_hz' in [daq] (expected one of: a, b)");
  EXPECT_EQ(unknown("[daq]\n[daq.forse]\nx = 1\n", "forse"),
            "file.toml:2:1: unknown table '[daq.forse]' (expected one of: a, b)");
}

TEST(TomlReader, NumbersAreShownWithAllDigitsOrSixSignificant) {
  EXPECT_EQ(toml_number_text(409.6e-6), "0.0004096");
  EXPECT_EQ(toml_number_text(2147483647.0), "2147483647");
  EXPECT_EQ(toml_number_text(-HUGE_VAL), "-inf");
}

}  // namespace
}  // namespace ipamacs::core
