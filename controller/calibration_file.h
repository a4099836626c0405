#pragma once
// Calibration-coefficient files (SPEC §7.2, compatible with the published program): one entry
// per force channel, each at most once, in any order.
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
// The spring constant of the beam at lever arm dist = |l_ofs| + pos_Y [mm] (SPEC §4, §6.4):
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
//   no calibration entry in file (expected 'x-koef: …;' or 'z-koef: …;')
//
//   CalibrationFile cal = load_calibration_file("data/calibration/reference.calib");
//   double k_u = cal.z->a * d * d + cal.z->b * d + cal.z->c;

#include <optional>
#include <string>

#include "controller/parse_error.h"

namespace ipamacs::controller {

/// The coefficients of one force channel, as in the file.
struct ChannelCoefficients {
  double a = 0;          ///< a₂ of k_U [V/mm³]
  double b = 0;          ///< a₁ of k_U [V/mm²]
  double c = 0;          ///< a₀ of k_U [V/mm]
  double j = 1;          ///< reserved (compatibility only)
  double v_correct = 1;  ///< reserved
  double v_max = 10;     ///< reserved
  double l_ofs_mm = 0;   ///< support offset of the beam [mm]
  double crosstalk = 0;  ///< coupling between the channels (0 on the reference rig)
  double slope = 0;      ///< voltage/force–lever-arm slope [V/(mN·mm)]
  double offset = 0;     ///< voltage/force–lever-arm offset [V/mN]
  int line = 0;          ///< of the channel name (0 if not read from a file)
  int column = 0;
};

struct CalibrationFile {
  std::string source;  ///< the name used in messages (the path for load_calibration_file)
  std::optional<ChannelCoefficients> x;  ///< lateral channel (x-koef)
  std::optional<ChannelCoefficients> z;  ///< normal channel (z-koef)
};

/// Parses calibration-file text; `source_name` prefixes error messages. Throws ParseError.
CalibrationFile parse_calibration_file(const std::string& text, const std::string& source_name);

/// Reads and parses the file at `path`. Throws ParseError (source = path, line 0) if the
/// file cannot be read, or ParseError from the parse.
CalibrationFile load_calibration_file(const std::string& path);

/// The file text for `file`: optional comment lines ('#' is prepended to each line of
/// `comment`), then one line per present channel, x before z, every number in the shortest
/// form that reads back to the same double, so parse_calibration_file returns the same
/// coefficients (line numbers aside). Throws std::invalid_argument if no channel is present
/// or a value is not finite.
std::string format_calibration_file(const CalibrationFile& file, const std::string& comment = "");

}  // namespace ipamacs::controller
