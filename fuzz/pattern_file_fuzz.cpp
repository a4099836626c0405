// libFuzzer target: the movement-pattern parser (controller/pattern_file.h,
// docs/file_formats.md#patterns). Any input must end in a PatternFile or a ParseError; another
// exception, a crash, a hang or a sanitizer report is a bug. A successful parse must also hold what
// the header promises, which the controller relies on. Build and run: fuzz/README.md.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "controller/expression.h"
#include "controller/pattern_file.h"
#include "fuzz/require.h"

using ipamacs::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ipamacs::controller;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const PatternFile file = parse_pattern_file(text, "fuzz");
    require(!file.patterns.empty());
    for (const Pattern& p : file.patterns) {
      require(p.duration_ms >= 0 && p.video_rate_hz >= 0 && p.line >= 1 && p.column >= 1);
      for (const AxisMode& m : p.axes) {
        require(m.line >= 1 && m.column >= 1);
        if (m.kind == ModeKind::kAbsolute) {
          require(std::isfinite(m.absolute_mm) && m.expression.empty());
        } else {
          // The kept text must compile again and be finite at t = 0 (checked by the parser).
          const Expression e(m.expression);
          require(std::isfinite(e(0.0)));
        }
      }
    }
  } catch (const ParseError& e) {
    require(e.line() >= 1 && e.column() >= 1 && !e.message().empty());
    require(std::string(e.what()).rfind("fuzz:", 0) == 0);
  }
  return 0;
}
