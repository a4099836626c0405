#pragma once
// The source-text lexer shared by the text-file parsers of controller/ (movement patterns,
// calibration coefficients): reading a file with bounded resources, the lexical rules,
// tokens and the positions every ParseError (controller/parse_error.h) carries.
//
// Both formats share the lexical rules: any whitespace (including line breaks) may separate
// tokens, and a line whose first non-blank character is '#' is a comment. SourceText applies
// the comment rule once, by blanking comment lines to spaces, so a parser only ever skips
// whitespace and every byte keeps its original line and column.
//
// A UTF-8 byte-order mark (EF BB BF) at the start of a file is skipped by the parsers before
// SourceText sees the text (core::strip_utf8_bom), so line 1's columns count from after it.
//
// Positions are 1-based. Columns count characters (UTF-8 code points; a tab is one
// column), so an editor's column display matches. An error "found" at the end of the file is
// reported just after the last non-blank character, where the missing token belongs.
//
// Bad input: none in the lexer itself (any bytes are text; index arguments past the end read
// as '\0' / the end of the file); read_source_file() and check_text_size() throw ParseError.
//
//   SourceText src(text, "patterns.txt");
//   throw src.expected(i, "':' after dt value");  // "expected ':' after dt value, found 'fx'"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "controller/parse_error.h"
#include "core/input_file.h"

namespace ipamacs::controller {

/// Character classes of the file formats (ASCII only: bytes >= 0x80 are never letters,
/// digits or blanks, so no <cctype> sign-extension pitfalls).
inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}
inline bool is_digit(char c) { return c >= '0' && c <= '9'; }
inline bool is_word_start(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
inline bool is_word_char(char c) { return is_word_start(c) || is_digit(c); }

/// A file's text as the parsers see it: comment lines blanked, positions kept.
/// Index arguments may equal size() (the end of the file).
class SourceText {
 public:
  SourceText(const std::string& text, std::string source_name)
      : text_(text), source_(std::move(source_name)) {
    blank_comment_lines();
    index_positions();
  }

  const std::string& source() const { return source_; }
  /// The text with every comment line replaced by spaces (line breaks kept).
  const std::string& text() const { return text_; }
  std::size_t size() const { return text_.size(); }
  /// The byte at i, or '\0' at and past the end (the formats never use '\0' as a token).
  char at(std::size_t i) const { return i < text_.size() ? text_[i] : '\0'; }
  bool at_end(std::size_t i) const { return i >= text_.size(); }

  /// The first non-blank index at or after i.
  std::size_t skip_blank(std::size_t i) const {
    while (i < text_.size() && is_blank(text_[i])) ++i;
    return i;
  }
  /// The index after the word (letters, digits, '_') starting at i; i if none starts there.
  std::size_t word_end(std::size_t i) const {
    if (!is_word_start(at(i))) return i;
    while (is_word_char(at(i))) ++i;
    return i;
  }
  /// The word starting at i ("" if none).
  std::string word(std::size_t i) const { return text_.substr(i, word_end(i) - i); }
  /// The index after a number-like token at i: an optional sign, then letters, digits, '_'
  /// and '.', with a sign allowed after an exponent 'e'/'E' ("-5", "2.5", "1e-3", "5000ms").
  /// i if no such token starts there.
  std::size_t value_end(std::size_t i) const {
    std::size_t j = i;
    if (at(j) == '+' || at(j) == '-') ++j;
    const std::size_t body = j;
    while (is_word_char(at(j)) || at(j) == '.') {
      if ((at(j) == 'e' || at(j) == 'E') && j > body && (is_digit(at(j - 1)) || at(j - 1) == '.') &&
          (at(j + 1) == '+' || at(j + 1) == '-')) {
        ++j;
      }
      ++j;
    }
    return j == body ? i : j;
  }

  /// The index after an unsigned FLOAT at i (digits with an optional fraction and exponent:
  /// 12, 0.5, .5, 5., 1e-3), or i if none starts there.
  std::size_t unsigned_float_end(std::size_t i) const {
    std::size_t j = i;
    std::size_t digits = 0;
    for (; is_digit(at(j)); ++j) ++digits;
    if (at(j) == '.') {
      for (++j; is_digit(at(j)); ++j) ++digits;
    }
    if (digits == 0) return i;
    if (at(j) == 'e' || at(j) == 'E') {
      std::size_t k = j + 1;
      if (at(k) == '+' || at(k) == '-') ++k;
      if (is_digit(at(k))) {
        while (is_digit(at(k))) ++k;
        j = k;
      }
    }
    return j;
  }
  /// The value of the unsigned FLOAT [begin, end) (independent of the C locale), or nullopt
  /// if it is out of the range of double.
  std::optional<double> float_value(std::size_t begin, std::size_t end) const {
    double value = 0;
    const char* last = text_.data() + end;
    const auto [ptr, ec] = std::from_chars(text_.data() + begin, last, value);
    if (ec != std::errc() || ptr != last || !std::isfinite(value)) return std::nullopt;
    return value;
  }

  int line(std::size_t i) const { return line_[std::min(i, text_.size())]; }
  int column(std::size_t i) const { return column_[std::min(i, text_.size())]; }

  /// What the parser found at i, for "found …" in messages: the word or number there in
  /// quotes ('fz', '-5', '2.5'), else the one character ('…', non-printable bytes as \xHH),
  /// or "end of file". Long tokens are shortened.
  std::string found(std::size_t i) const {
    if (at_end(i)) return "end of file";
    std::size_t end = value_end(i);
    if (end == i) end = word_end(i);
    if (end == i) end = i + char_length(i);
    return quote(i, end);
  }
  /// The text [begin, end) in quotes, shortened past 40 bytes, non-printable bytes escaped.
  std::string quote(std::size_t begin, std::size_t end) const {
    constexpr std::size_t kMaxBytes = 40;
    end = std::min(end, text_.size());
    std::string out = "'";
    std::size_t i = begin;
    for (; i < end && i - begin < kMaxBytes; ++i) {
      const auto b = static_cast<unsigned char>(text_[i]);
      if (b >= 0x20 && b != 0x7f && (b < 0x80 || valid_utf8_at(i, begin))) {
        out += text_[i];
      } else {
        static constexpr char kHex[] = "0123456789abcdef";
        out += "\\x";
        out += kHex[b >> 4];
        out += kHex[b & 0xf];
      }
    }
    // Never cut inside a UTF-8 sequence.
    while (!out.empty() && i < end && (static_cast<unsigned char>(text_[i]) & 0xc0) == 0x80) {
      out += text_[i++];
    }
    if (i < end) out += "...";
    return out + "'";
  }

  /// "expected <what>, found <found>" at i (with a hint when a '#' stands mid-line), or
  /// "unterminated entry: expected <what> before end of file" at the end.
  ParseError expected(std::size_t i, const std::string& what, const std::string& found) const {
    if (at_end(i)) return error(i, "unterminated entry: expected " + what + " before end of file");
    std::string message = "expected " + what + ", found " + found;
    if (at(i) == '#') {
      message += " ('#' starts a comment only as the first non-blank character of a line)";
    }
    return error(i, message);
  }
  ParseError expected(std::size_t i, const std::string& what) const {
    return expected(i, what, found(i));
  }

  /// A ParseError at i; at the end of the file, just after the last non-blank character.
  ParseError error(std::size_t i, const std::string& message) const {
    std::size_t at = std::min(i, text_.size());
    if (at == text_.size()) {
      std::size_t last = at;
      while (last > 0 && is_blank(text_[last - 1])) --last;
      at = last;  // one past the last non-blank byte (0 for an all-blank file: 1:1)
    }
    return ParseError(source_, line(at), column(at), message);
  }

 private:
  void blank_comment_lines() {
    std::size_t start = 0;
    while (start < text_.size()) {
      std::size_t end = text_.find('\n', start);
      if (end == std::string::npos) end = text_.size();
      std::size_t first = start;
      while (first < end && is_blank(text_[first])) ++first;
      if (first < end && text_[first] == '#') {
        std::fill(text_.begin() + static_cast<std::ptrdiff_t>(first),
                  text_.begin() + static_cast<std::ptrdiff_t>(end), ' ');
      }
      start = end + 1;
    }
  }

  // Precomputed so that positions cost O(1) even for long single-line files.
  void index_positions() {
    line_.resize(text_.size() + 1);
    column_.resize(text_.size() + 1);
    int line = 1;
    int column = 1;
    for (std::size_t i = 0; i < text_.size(); ++i) {
      line_[i] = line;
      column_[i] = column;
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else if ((static_cast<unsigned char>(text_[i]) & 0xc0) != 0x80) {
        ++column;  // continuation bytes belong to the character before them
      }
    }
    // A continuation byte's column is that of the character after its sequence; the parsers
    // only ever point at sequence starts, and the end-of-file position relies on this.
    line_[text_.size()] = line;
    column_[text_.size()] = column;
  }

  // Length of a well-formed UTF-8 sequence starting at i, else 1.
  std::size_t char_length(std::size_t i) const {
    const auto b = static_cast<unsigned char>(text_[i]);
    std::size_t n = b >= 0xf0 && b < 0xf5 ? 4 : b >= 0xe0 ? 3 : b >= 0xc2 && b < 0xe0 ? 2 : 1;
    if (b >= 0xf5) n = 1;
    if (i + n > text_.size()) return 1;
    for (std::size_t k = 1; k < n; ++k) {
      if ((static_cast<unsigned char>(text_[i + k]) & 0xc0) != 0x80) return 1;
    }
    return n;
  }

  // Whether byte i (>= 0x80) is part of a well-formed UTF-8 sequence that starts at or after
  // `from`.
  bool valid_utf8_at(std::size_t i, std::size_t from) const {
    std::size_t lead = i;
    while (lead > from && (static_cast<unsigned char>(text_[lead]) & 0xc0) == 0x80) --lead;
    const std::size_t n = char_length(lead);
    return n > 1 && i < lead + n;
  }

  std::string text_;
  std::string source_;
  std::vector<int> line_;
  std::vector<int> column_;
};

/// The bytes of the file at `path`, read with bounded resources (core/input_file.h): only a
/// regular file or a pipe of at most `max_bytes`; `kind` ("pattern", "calibration") names the
/// file in messages. Throws ParseError(path, 0, 0, …) if it cannot or may not be read, e.g.
/// "/dev/zero: cannot read a pattern file from a character device (expected a regular file or
/// a pipe)" or "big.txt: is 17000000 bytes, above the limit of 16777216 bytes (16 MiB) for a
/// pattern file".
inline std::string read_source_file(const std::string& path, std::uint64_t max_bytes,
                                    const char* kind) {
  try {
    return core::read_input_file(path, {max_bytes, kind});
  } catch (const core::InputFileError& e) {
    throw ParseError(path, 0, 0, e.message());
  }
}

/// Throws the size error of read_source_file() if `text` (given directly to a parser) is
/// larger than `max_bytes`.
inline void check_text_size(const std::string& text, const std::string& source,
                            std::uint64_t max_bytes, const char* kind) {
  if (text.size() > max_bytes) {
    throw ParseError(source, 0, 0, core::size_limit_message(text.size(), {max_bytes, kind}));
  }
}

}  // namespace ipamacs::controller
