#pragma once
// Calibration-coefficient files (docs/file_formats.md#calibration, compatible with the published
// program): one entry per force channel, each at most once, in any order.
//
//   <parameters>      ::= <channel> ":" <spring constant> <reserved> <offset> <crosstalk>
//                         <conversion> ";"
//   <channel>         ::= "x-koef" | "z-koef"
//   <spring constant> ::= "a=" <FLOAT> "," "b=" <FLOAT> "," "c=" <FLOAT> ","
//   <reserved>        ::= "j=" <FLOAT> "," "v_correct=" <FLOAT> "," "v_max=" <FLOAT> ","
//   <offset>          ::= "l_ofs=" <FLOAT> ","
//   <crosstalk>       ::= "crosstalk=" <FLOAT> ","
//   <conversion>      ::= "slope=" <FLOAT> "," "offset=" <FLOAT>
//
// The reserved terms are written "j=1, v_correct=1.0, v_max=10," by the published program;
// any number is accepted there and kept, but nothing uses them. The keys must come in this
// order. A FLOAT is one token: optional sign, digits with optional fraction and exponent
// (-0.016406, 9, 4.3248e-5, .5), finite. Lexical rules as for pattern files (any whitespace
// between tokens, entries may wrap, '#' comment lines; controller/pattern_file.h).
//
// A UTF-8 byte-order mark at the start of the file is skipped (columns count from after it).
// Bounded resources: a regular file or a pipe of at most 1 MiB (kMaxCalibrationFileBytes; a
// real file is < 1 KB); a directory or a device such as /dev/zero is refused before it is
// opened (core/input_file.h).
//
// Physical sense, checked by the parser (no rig needed): every value, reserved terms
// included, lies within ±1e6 (kMaxCoefficientMagnitude: no real beam's coefficient comes
// near it, in any of the units above; 1e300 is a typo or a unit mistake), and neither
// k_U nor U/F below is zero at every lever arm (a = b = c = 0, or slope = offset = 0: the
// force would be 0/0 or infinite). What needs the rig's Y travel — k_F > 0 and U/F > 0 over
// every lever arm the travel allows — is checked by calibration_sense_problems().
//
// The spring constant of the beam at lever arm dist = |l_ofs| + pos_Y [mm]
// (docs/model.md#force-sensor, docs/control_laws.md#force-pid; the law of
// core/force_calibration.h):
//   k_U(dist) = a·dist² + b·dist + c                 [V/mm]   (a = a₂, b = a₁, c = a₀)
//   k_F(dist) = k_U(dist) / (slope·dist + offset)    [mN/mm]
// with slope [V/(mN·mm)] and offset [V/mN].
//
// Errors (ParseError at the 1-based line and column of the offending token, first error
// only):
//   expected 'x-koef:' or 'z-koef:' at the start of an entry, found 'y-koef'
//   expected ':' after 'x-koef', found …
//   expected 'b=', found 'c='                    (a key missing or out of order)
//   expected '=' after 'b', found …
//   b must be a number, found 'x'                (reserved terms: "j must be a number …")
//   b is out of range, found '1e999'
//   expected ',' after the value of b, found …
//   expected ';' after the value of offset, found …
//   unterminated entry: expected ';' before end of file   (any token missing at the end)
//   duplicate x-koef entry (the first is on line 3)
//   c is '1e300', outside ±1e+06, the range of any real calibration coefficient (a typo or
//     a unit mistake?)                          (at the value)
//   x-koef: slope and offset are both 0: U/F = slope·l + offset is 0 V/mN at every lever arm
//     (at slope)
//   x-koef: a, b and c are all 0: k_U = a·l² + b·l + c is 0 V/mm at every lever arm  (at a)
//   no calibration entry in file (expected 'x-koef: …;' or 'z-koef: …;')
//
//   CalibrationFile cal = load_calibration_file("data/calibration/reference.calib");
//   double k_f = cal.z->stiffness_mn_per_mm(cal.z->lever_arm_mm(pos_y_mm));

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "controller/parse_error.h"
#include "core/force_calibration.h"

namespace ipamacs::controller {

/// The largest calibration file read [bytes].
constexpr std::uint64_t kMaxCalibrationFileBytes = std::uint64_t{1} << 20;
/// The largest |value| of any coefficient accepted.
constexpr double kMaxCoefficientMagnitude = 1e6;

/// The keys of an entry, in file order (index into ChannelCoefficients::value_at).
enum class CalibrationKey { kA, kB, kC, kJ, kVCorrect, kVMax, kLOfs, kCrosstalk, kSlope, kOffset };

/// 1-based line and column of a value in its file (0, 0 if not read from a file).
struct ValuePosition {
  int line = 0;
  int column = 0;
};

/// One force channel's entry, as in the file: the channel's calibration (the one type and
/// law, core/force_calibration.h; a, b, c are a2, a1, a0, slope and offset are
/// slope_v_per_mn_mm and offset_v_per_mn) plus what only the file holds: the reserved terms
/// and where each value was read.
struct ChannelCoefficients : core::ChannelCalibration {
  double j = 1;          ///< reserved (compatibility only)
  double v_correct = 1;  ///< reserved
  double v_max = 10;     ///< reserved
  int line = 0;          ///< of the channel name (0 if not read from a file)
  int column = 0;
  std::array<ValuePosition, 10> value_at{};  ///< of each value, by CalibrationKey
  const ValuePosition& at(CalibrationKey key) const {
    return value_at[static_cast<std::size_t>(key)];
  }
};

struct CalibrationFile {
  std::string source;  ///< the name used in messages (the path for load_calibration_file)
  std::optional<ChannelCoefficients> x;  ///< lateral channel (x-koef)
  std::optional<ChannelCoefficients> z;  ///< normal channel (z-koef)
};

/// Parses calibration-file text; `source_name` prefixes error messages. Throws ParseError
/// (also for text above kMaxCalibrationFileBytes).
CalibrationFile parse_calibration_file(const std::string& text, const std::string& source_name);

/// Reads and parses the file at `path`. Throws ParseError (source = path, line 0) if the
/// file cannot or may not be read (not a regular file or pipe, above 1 MiB), or ParseError
/// from the parse.
CalibrationFile load_calibration_file(const std::string& path);

/// One physical-sense problem of a calibration entry, located at the offending value.
struct CalibrationProblem {
  std::string where;    ///< "file:line:column" of the value (file only if not from a file)
  std::string message;  ///< e.g. "z-koef: U/F = slope·l + offset is -0.0201 V/mN at …"
  std::string text() const { return where + ": " + message; }
};

/// The physical-sense problems of `file` on a rig whose Y stage travels y_min_mm … y_max_mm
/// (the positions the controller passes as pos_Y, i.e. the Y axis' travel limits; a rig
/// without a Y axis passes its fixed Y twice). For each present channel, over every lever
/// arm l ∈ [|l_ofs| + y_min, |l_ofs| + y_max] [mm] (docs/model.md#force-sensor,
/// docs/control_laws.md#force-pid):
///   U/F(l) = slope·l + offset   must be finite and > 0 [V/mN]   (the force is U / (U/F))
///   k_U(l) = a·l² + b·l + c     must be finite and > 0 [V/mm]
/// so that k_F(l) = k_U(l) / U/F(l) > 0 [mN/mm] (the force PID divides by it). U/F is linear
/// and k_U a parabola, so both ends and the parabola's vertex (if inside) decide exactly.
/// Each problem names the channel, the worst value with its lever arm and Y, and points at
/// the coefficient whose term is most negative there. Empty if all is well; throws
/// std::invalid_argument if y_min_mm > y_max_mm or either is not finite.
///
///   for (const CalibrationProblem& p : calibration_sense_problems(cal, -12.5, 12.5))
///     issues.push_back({p.where, p.message});
std::vector<CalibrationProblem> calibration_sense_problems(const CalibrationFile& file,
                                                           double y_min_mm, double y_max_mm);

/// The file text for `file`: optional comment lines ('#' is prepended to each line of
/// `comment`), then one line per present channel, x before z, every number in the shortest
/// form that reads back to the same double, so parse_calibration_file returns the same
/// coefficients (line numbers aside). Throws std::invalid_argument if no channel is present
/// or a value is not finite.
std::string format_calibration_file(const CalibrationFile& file, const std::string& comment = "");

}  // namespace ipamacs::controller
