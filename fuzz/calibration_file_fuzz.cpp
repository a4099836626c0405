// libFuzzer target: the calibration-file parser (controller/calibration_file.h,
// docs/file_formats.md#calibration). Any input must end in a CalibrationFile or a ParseError;
// another exception, a crash, a hang or a sanitizer report is a bug. A successful parse must also
// survive the round trip through format_calibration_file bit for bit, and
// calibration_sense_problems must neither throw nor point outside the file. Build and run:
// fuzz/README.md.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

#include "controller/calibration_file.h"
#include "fuzz/require.h"

namespace {

using ipamacs::controller::ChannelCoefficients;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same(const ChannelCoefficients& a, const ChannelCoefficients& b) {
  return same_bits(a.a2, b.a2) && same_bits(a.a1, b.a1) && same_bits(a.a0, b.a0) &&
         same_bits(a.j, b.j) && same_bits(a.v_correct, b.v_correct) &&
         same_bits(a.v_max, b.v_max) && same_bits(a.l_ofs_mm, b.l_ofs_mm) &&
         same_bits(a.crosstalk, b.crosstalk) &&
         same_bits(a.slope_v_per_mn_mm, b.slope_v_per_mn_mm) &&
         same_bits(a.offset_v_per_mn, b.offset_v_per_mn);
}

}  // namespace

using ipamacs::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ipamacs::controller;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const CalibrationFile file = parse_calibration_file(text, "fuzz");
    require(file.x || file.z);
    const CalibrationFile back = parse_calibration_file(format_calibration_file(file), "again");
    require(file.x.has_value() == back.x.has_value() && file.z.has_value() == back.z.has_value());
    if (file.x) require(same(*file.x, *back.x));
    if (file.z) require(same(*file.z, *back.z));
    // The sense check never throws on a parsed file and always points into it.
    for (const auto& [y_min, y_max] : {std::pair{-12.5, 12.5}, std::pair{0.0, 0.0}}) {
      for (const CalibrationProblem& p : calibration_sense_problems(file, y_min, y_max)) {
        require(p.where.rfind("fuzz:", 0) == 0 && !p.message.empty());
      }
    }
  } catch (const ParseError& e) {
    require(e.line() >= 1 && e.column() >= 1 && !e.message().empty());
  }
  return 0;
}
