#pragma once
// The error of the text-file parsers of controller/ (movement patterns, calibration
// coefficients): where in which source, and what was found against what was expected. The
// lexer that produces these positions is controller/source_text.h.
//
// Positions are 1-based. Columns count characters (UTF-8 code points; a tab is one column), so
// an editor's column display matches; line 0 means no position (e.g. the file cannot be read).
//
//   try { load_pattern_file("patterns.txt"); }
//   catch (const ParseError& e) { std::cerr << e.what(); }  // "patterns.txt:3:7: expected …"

#include <stdexcept>
#include <string>
#include <utility>

namespace ipamacs::controller {

/// A bad input file: where (source name, 1-based line and column of the offending character)
/// and what (found vs expected). what() is "source:line:column: message", or
/// "source: message" when line is 0 (no position, e.g. the file cannot be read).
class ParseError : public std::runtime_error {
 public:
  ParseError(std::string source, int line, int column, std::string message)
      : std::runtime_error(compose(source, line, column, message)),
        source_(std::move(source)),
        line_(line),
        column_(column),
        message_(std::move(message)) {}

  const std::string& source() const { return source_; }
  int line() const { return line_; }
  int column() const { return column_; }
  /// The message without the location prefix.
  const std::string& message() const { return message_; }

 private:
  static std::string compose(const std::string& source, int line, int column,
                             const std::string& message) {
    if (line <= 0) return source + ": " + message;
    return source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
  }

  std::string source_;
  int line_;
  int column_;
  std::string message_;
};

}  // namespace ipamacs::controller
