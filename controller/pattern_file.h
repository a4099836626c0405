#pragma once
// Movement-pattern files (docs/file_formats.md#patterns, compatible with the published program):
// one pattern per entry, run in file order.
//
//   <pattern>    ::= <time> ":" <axes> <video rate> ";"
//   <time>       ::= "dt=" <NONNEGATIVE INTEGER>                  duration [ms]
//   <axes>       ::= "fx(t)=" <mode> "," "fy(t)=" <mode> "," "fz(t)=" <mode> ","
//   <mode>       ::= "abs(" <FLOAT> ")" | "F(" <EXPRESSION> ")" | <EXPRESSION>
//   <video rate> ::= "videoRate=" <NONNEGATIVE INTEGER>           camera trigger [Hz], 0 = off
//
// Lexical rules: any whitespace, line breaks included, may stand between any two tokens (so
// `fx ( t ) =`, `dt = 5000 :` and entries wrapped over lines are fine; keywords are
// case-sensitive and a number is one token). A line whose first non-blank character is '#'
// is a comment, also inside a wrapped entry; '#' anywhere else is an error. A file holds one
// or more entries; a file without any is an error.
//
// Modes (docs/control_laws.md#modes):
//  - `abs(<FLOAT>)`, a bare number with optional sign (blanks allowed inside the
//    parentheses): absolute positioning to that position [mm] from the zero position. The
//    number must be finite. `abs(t-1)`, `abs(sin(t))`, even `abs(pi)` or `abs(-(2))` are
//    position formulae that use the absolute-value function.
//  - `F(<EXPRESSION>)`: force feedback; the expression in t is the force reference [mN].
//    F(...) must be the whole mode.
//  - otherwise a position formula in t [s] → mm, relative to where the pattern starts.
// An EXPRESSION is muparser syntax with the variable t, the constants pi and e and the
// <math.h> functions (controller/expression.h). It extends to the ',' that ends the mode at
// parenthesis depth 0, so `pow(t, 2)` keeps its comma. It is checked here: compiled, and
// evaluated at 11 evenly spaced times over 0 … dt, every value must be finite.
//
// A UTF-8 byte-order mark at the start of the file is skipped (columns count from after it).
//
// Bounded resources (issue 13; PatternFileLimits): a pattern file is a regular file or a pipe
// (a directory or a device such as /dev/zero is refused before it is opened) of at most
// 16 MiB (far above any hand-written or generated file: 100 000 one-line entries are ~5 MB),
// with at most 100 000 entries: ControlProgram compiles one muparser expression per entry and
// axis before the run (about 8 KB each, see pattern_file.cpp), so 100 000 entries cost ~2.4 GB
// at most there; at 1 ms each they already make 100 s of motion.
//   big.txt: is 17000000 bytes, above the limit of 16777216 bytes (16 MiB) for a pattern file
//   /dev/zero: cannot read a pattern file from a character device (expected a regular file or a
//   pipe) p.txt:100001:1: more than 100000 entries in a pattern file (the limit: …)
// Identical expression texts are compiled once while parsing, so parse time grows with the
// number of distinct expressions, not of entries.
//
// Errors: the first error in the file aborts the parse with a ParseError at the 1-based line
// and column of the offending character or token, naming what was found and what was
// expected, e.g. `patterns.txt:7:23: expected ',' after fy(t) mode, found 'fz'`. The messages:
//   expected 'dt=' at the start of an entry, found …
//   expected '=' after 'dt', found …            (likewise '(' 't' ')' '=' in 'fx(t)=' etc.)
//   dt must be a non-negative integer (milliseconds), found '-5'
//   dt is too large (at most 2147483647 ms), found …
//   expected ':' after dt value, found …
//   expected 'fy(t)=', found 'fx(t)='
//   expected a mode for fx(t) (abs(<number>), F(<expression>) or an expression in t), found ','
//   expected ',' after fy(t) mode, found 'fz'
//   expected 'videoRate=', found …
//   videoRate must be a non-negative integer, found '2.5'
//   videoRate is too large (at most 2147483647 Hz), found …
//   expected ';' after videoRate value, found …
//   unterminated entry: expected ';' before end of file    (likewise any token missing at the end)
//   unbalanced parentheses: '(' is not closed before …      (at the '(')
//   unbalanced parentheses: ')' without a matching '('      (at the ')')
//   abs() needs a number (absolute position in mm) or an expression in t, found ')'
//   abs() position must be a finite number, found '1e999'
//   empty force reference in F(): expected an expression in t (mN), found ')'
//   F(...) must be the whole mode (force feedback), found '*' after it
//   unexpected '=' in fx(t) expression (comparisons are ==, !=, <=, >=)
//   unexpected ',' in fz(t) force reference (one expression only)    (F(1, 2))
//   unexpected character '{' in fx(t) expression   (only letters, digits, _ and .+-*/^<>=!&|?:(),)
//   invalid fx(t) expression: unknown name 'x' (only the variable t, …)   (at the name)
//   invalid fz(t) force reference: <muparser's message, e.g. unexpected end of expression>
//   fx(t) expression is not finite at t = 0 s (value -inf)
//   no pattern in file (expected at least one entry 'dt=<ms>: fx(t)=<mode>, …;')
//
//   PatternFile f = load_pattern_file("data/patterns/wedge.txt");   // throws ParseError
//   for (const Pattern& p : f.patterns) run(p);

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "controller/parse_error.h"

namespace ipamacs::controller {

/// How one axis moves during a pattern (docs/control_laws.md#modes).
enum class ModeKind {
  kAbsolute,  ///< `abs(P)`: move to P [mm] over the pattern's duration
  kFormula,   ///< position formula f(t) [mm], relative to the pattern's start
  kForce,     ///< `F(g(t))`: force feedback to the reference g(t) [mN]
};

/// One axis's mode as written in the file.
struct AxisMode {
  ModeKind kind = ModeKind::kFormula;
  double absolute_mm = 0;  ///< kAbsolute: target position [mm]; 0 otherwise
  /// kFormula: the formula in t [s] → mm; kForce: the expression inside F(), t [s] → mN;
  /// empty for kAbsolute. Blank runs (line breaks, comment lines) are collapsed to one space,
  /// and dropped between a function name and its '(' (muparser needs "sin(", not "sin (").
  std::string expression;
  int line = 0;    ///< of the mode text's first character ('a' of abs, 'F', or the formula)
  int column = 0;  ///< 1-based, in characters
};

/// One entry of a pattern file.
struct Pattern {
  int duration_ms = 0;           ///< dt: how long the pattern runs [ms]
  std::array<AxisMode, 3> axes;  ///< x, y, z
  int video_rate_hz = 0;         ///< camera trigger rate [Hz]; 0 = no trigger
  int line = 0;                  ///< of "dt"
  int column = 0;
};

struct PatternFile {
  std::string source;  ///< the name used in messages (the path for load_pattern_file)
  std::vector<Pattern> patterns;
  /// The patterns' durations added up [s] (each dt as written, not rounded to periods).
  double duration_s() const {
    long long ms = 0;
    for (const Pattern& p : patterns) ms += p.duration_ms;
    return static_cast<double>(ms) * 1e-3;
  }
};

/// The resource limits of the pattern reader (the defaults are the documented ones; tests
/// pass small ones).
struct PatternFileLimits {
  std::uint64_t max_bytes = std::uint64_t{16} << 20;  ///< file size [bytes]
  std::size_t max_entries = 100000;                   ///< entries (patterns) per file
};

/// Parses pattern-file text; `source_name` prefixes error messages. Throws ParseError (also
/// when `text` is larger than limits.max_bytes).
PatternFile parse_pattern_file(const std::string& text, const std::string& source_name,
                               const PatternFileLimits& limits = {});

/// Reads and parses the file at `path`. Throws ParseError (source = path, line 0) if the
/// file cannot or may not be read (not a regular file or pipe, above the size limit), or
/// ParseError from the parse.
PatternFile load_pattern_file(const std::string& path, const PatternFileLimits& limits = {});

}  // namespace ipamacs::controller
