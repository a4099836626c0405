// libFuzzer target: the log reader used by `fit` and `calibrate` (identification/log_table.h).
// Any input must end in a LogTable or a LogError whose message starts with the source name;
// another exception, a crash, a hang or a sanitizer report is a bug. A successful parse must
// hold what the header promises: a rectangular table of finite numbers, at least one row,
// each row with its increasing file line, names only when they match the columns. The limits
// are small here so that the fuzzer reaches them. Build and run: fuzz/README.md.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/require.h"
#include "identification/log_table.h"

using ipamacs::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ipamacs::identification;
  const std::string text(reinterpret_cast<const char*>(data), size);
  LogLimits limits;
  limits.max_line_bytes = 200;
  limits.max_values = 2000;
  try {
    const LogTable t = parse_log_table(text, "fuzz", limits);
    require(t.rows() >= 1 && !t.columns.empty() && t.lines.size() == t.rows());
    require(t.names.empty() || t.names.size() == t.columns.size());
    for (const std::vector<double>& c : t.columns) {
      require(c.size() == t.rows());
      for (double v : c) require(std::isfinite(v));
    }
    for (std::size_t r = 0; r < t.rows(); ++r) {
      require(t.lines[r] >= 1 && (r == 0 || t.lines[r] > t.lines[r - 1]));
    }
    try {
      t.require_increasing(0);
    } catch (const LogError& e) {
      require(std::string(e.what()).rfind("fuzz:", 0) == 0);
    }
    (void)t.find("1");
  } catch (const LogError& e) {
    require(std::string(e.what()).rfind("fuzz:", 0) == 0);
  }
  return 0;
}
