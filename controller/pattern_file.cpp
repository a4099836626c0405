#include "controller/pattern_file.h"

#include <climits>
#include <cmath>
#include <cstdio>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "controller/expression.h"
#include "controller/source_text.h"
#include "core/input_file.h"
#include "core/number_format.h"

namespace ipamacs::controller {
namespace {

constexpr const char* kAxisNames[3] = {"fx", "fy", "fz"};
constexpr int kEvaluationPoints = 11;  // t = 0, dt/10, …, dt
// Checked expressions are remembered so that a repeated text ("0", "0.001*t") is compiled
// once, and a repeated (text, dt) not evaluated again. Bounded: past these sizes the caches
// start afresh (correct, only slower).
constexpr std::size_t kMaxCompiled = 256;
constexpr std::size_t kMaxChecked = 4096;
// Besides letters, digits and '_', the characters of muparser's numbers and built-in
// operators. Anything else is reported here: muparser would call the rest of the
// expression an "unknown name".
constexpr char kOperatorChars[] = ".+-*/^<>=!&|?:(),";

std::string format_number(double v) {
  return std::isnan(v) ? "nan" : core::format("%g", v);  // "nan", not "-nan"
}

// muparser's messages carry positions within the expression text; ours are file positions.
std::string clean_expression_message(std::string m) {
  for (const char* marker :
       {" found at position ", " at expression position ", " at position ", " (position: "}) {
    const std::size_t at = m.find(marker);
    if (at != std::string::npos && at + std::string(marker).size() < m.size() &&
        is_digit(m[at + std::string(marker).size()])) {
      m.erase(at);
    }
  }
  while (!m.empty() && (m.back() == '.' || m.back() == '!')) m.pop_back();
  if (!m.empty() && m[0] >= 'A' && m[0] <= 'Z' && !(m.size() > 1 && m[1] >= 'A' && m[1] <= 'Z')) {
    m[0] = static_cast<char>(m[0] - 'A' + 'a');
  }
  return m;
}

class PatternParser {
 public:
  PatternParser(const SourceText& src, const PatternFileLimits& limits)
      : src_(src), limits_(limits) {}

  PatternFile parse() {
    PatternFile file;
    file.source = src_.source();
    for (pos_ = src_.skip_blank(0); !src_.at_end(pos_); pos_ = src_.skip_blank(pos_)) {
      if (file.patterns.size() >= limits_.max_entries) {
        throw src_.error(pos_, "more than " + std::to_string(limits_.max_entries) +
                                   " entries in a pattern file (the limit: the control program "
                                   "compiles every expression of every entry before the run)");
      }
      file.patterns.push_back(parse_entry());
    }
    if (file.patterns.empty()) {
      throw src_.error(src_.size(),
                       "no pattern in file (expected at least one entry 'dt=<ms>: fx(t)=<mode>, "
                       "fy(t)=<mode>, fz(t)=<mode>, videoRate=<Hz>;')");
    }
    return file;
  }

 private:
  Pattern parse_entry() {
    Pattern p;
    p.line = src_.line(pos_);
    p.column = src_.column(pos_);
    expect_word("dt", "'dt=' at the start of an entry");
    expect('=', "'=' after 'dt'");
    p.duration_ms = parse_count("dt", "dt must be a non-negative integer (milliseconds)", "ms");
    expect(':', "':' after dt value");
    for (int axis = 0; axis < 3; ++axis) {
      const std::string name = kAxisNames[axis];
      expect_word(name, "'" + name + "(t)='");
      expect('(', "'(' after '" + name + "'");
      pos_ = src_.skip_blank(pos_);
      if (src_.word(pos_) != "t") fail("'t' in '" + name + "(t)='");
      pos_ = src_.word_end(pos_);
      expect(')', "')' in '" + name + "(t)='");
      expect('=', "'=' after '" + name + "(t)'");
      p.axes[axis] = parse_mode(name, p.duration_ms);
      expect(',', "',' after " + name + "(t) mode");
    }
    expect_word("videoRate", "'videoRate='");
    expect('=', "'=' after 'videoRate'");
    p.video_rate_hz = parse_count("videoRate", "videoRate must be a non-negative integer", "Hz");
    pos_ = src_.skip_blank(pos_);
    if (src_.at_end(pos_)) {
      throw src_.error(pos_, "unterminated entry: expected ';' before end of file");
    }
    expect(';', "';' after videoRate value");
    return p;
  }

  // Throws "expected <what>, found …" at pos_, or the unterminated-entry form at the end.
  [[noreturn]] void fail(const std::string& what) const { throw src_.expected(pos_, what); }

  [[noreturn]] void fail_with(const std::string& what, const std::string& found) const {
    throw src_.expected(pos_, what, found);
  }

  void expect(char c, const std::string& what) {
    pos_ = src_.skip_blank(pos_);
    if (src_.at(pos_) != c) fail(what);
    ++pos_;
  }

  void expect_word(const std::string& word, const std::string& what) {
    pos_ = src_.skip_blank(pos_);
    if (src_.word(pos_) != word) fail_with(what, describe_header(pos_));
    pos_ = src_.word_end(pos_);
  }

  // 'fx(t)=' or 'videoRate=' when a whole (wrong) header stands at i, else found(i).
  std::string describe_header(std::size_t i) const {
    const std::string w = src_.word(i);
    if (w.empty() || w.size() > 40) return src_.found(i);
    std::size_t k = src_.skip_blank(src_.word_end(i));
    if (src_.at(k) == '=') return "'" + w + "='";
    if (src_.at(k) != '(') return src_.found(i);
    k = src_.skip_blank(k + 1);
    const std::string arg = src_.word(k);
    if (arg.empty() || arg.size() > 40) return src_.found(i);
    k = src_.skip_blank(src_.word_end(k));
    if (src_.at(k) != ')') return src_.found(i);
    k = src_.skip_blank(k + 1);
    if (src_.at(k) != '=') return src_.found(i);
    return "'" + w + "(" + arg + ")='";
  }

  // Whether a header of the next field ('fy(t)=', 'videoRate=', …) starts at i: it ends an
  // expression whose ',' is missing.
  bool is_header_at(std::size_t i) const {
    const std::string w = src_.word(i);
    std::size_t k = src_.skip_blank(src_.word_end(i));
    if (w == "fx" || w == "fy" || w == "fz") {
      if (src_.at(k) != '(') return false;
      k = src_.skip_blank(k + 1);
      if (src_.word_end(k) == k) return false;
      k = src_.skip_blank(src_.word_end(k));
      if (src_.at(k) != ')') return false;
      k = src_.skip_blank(k + 1);
    } else if (w != "videoRate" && w != "dt") {
      return false;
    }
    return src_.at(k) == '=' && src_.at(k + 1) != '=';
  }

  // A NONNEGATIVE INTEGER at pos_ (digits only).
  int parse_count(const std::string& name, const std::string& rule, const std::string& unit) {
    pos_ = src_.skip_blank(pos_);
    if (src_.at_end(pos_)) fail(name + " value");
    const std::size_t end = src_.value_end(pos_);
    bool digits_only = end > pos_;
    long long value = 0;
    bool too_large = false;
    for (std::size_t i = pos_; i < end && digits_only; ++i) {
      if (!is_digit(src_.at(i))) {
        digits_only = false;
      } else if (!too_large) {
        value = value * 10 + (src_.at(i) - '0');
        too_large = value > INT_MAX;
      }
    }
    if (!digits_only) throw src_.error(pos_, rule + ", found " + src_.found(pos_));
    if (too_large) {
      throw src_.error(pos_, name + " is too large (at most " + std::to_string(INT_MAX) + " " +
                                 unit + "), found " + src_.quote(pos_, end));
    }
    pos_ = end;
    return static_cast<int>(value);
  }

  AxisMode parse_mode(const std::string& axis, int duration_ms) {
    const std::size_t begin = src_.skip_blank(pos_);
    std::vector<std::size_t> open;  // positions of unclosed '('
    std::size_t i = begin;
    for (;;) {
      const char c = src_.at(i);
      if (src_.at_end(i) || c == ';' || (c == ',' && open.empty())) break;
      if (c == '(') {
        open.push_back(i);
      } else if (c == ')') {
        if (open.empty()) {
          throw src_.error(i, "unbalanced parentheses: ')' without a matching '('");
        }
        open.pop_back();
      } else if (is_word_start(c)) {
        if (is_header_at(i)) break;
        i = src_.word_end(i);
        continue;
      }
      ++i;
    }
    const std::size_t stop = i;
    std::size_t end = stop;
    while (end > begin && is_blank(src_.at(end - 1))) --end;
    pos_ = stop;
    if (end == begin) {
      fail("a mode for " + axis + "(t) (abs(<number>), F(<expression>) or an expression in t)");
    }
    if (!open.empty()) {
      throw src_.error(open.back(),
                       "unbalanced parentheses: '(' is not closed before " + src_.found(stop));
    }

    AxisMode mode;
    mode.line = src_.line(begin);
    mode.column = src_.column(begin);
    const std::string head = src_.word(begin);
    const std::size_t paren = src_.skip_blank(src_.word_end(begin));
    if ((head == "abs" || head == "F") && src_.at(paren) == '(') {
      const std::size_t close = matching_paren(paren);
      const std::size_t inner_begin = src_.skip_blank(paren + 1);
      std::size_t inner_end = close;
      while (inner_end > inner_begin && is_blank(src_.at(inner_end - 1))) --inner_end;
      if (head == "F") {
        if (close + 1 != end) {
          const std::size_t after = src_.skip_blank(close + 1);
          throw src_.error(after, "F(...) must be the whole mode (force feedback), found " +
                                      src_.found(after) + " after it");
        }
        if (inner_begin == inner_end) {
          throw src_.error(close,
                           "empty force reference in F(): expected an expression in t (mN), "
                           "found ')'");
        }
        mode.kind = ModeKind::kForce;
        mode.expression =
            checked_expression(inner_begin, inner_end, axis + "(t) force reference", duration_ms);
        return mode;
      }
      if (close + 1 == end) {
        if (inner_begin == inner_end) {
          throw src_.error(close,
                           "abs() needs a number (absolute position in mm) or an expression in "
                           "t, found ')'");
        }
        if (auto value = bare_number(inner_begin, inner_end)) {
          mode.kind = ModeKind::kAbsolute;
          mode.absolute_mm = *value;
          return mode;
        }
      }
    }
    mode.kind = ModeKind::kFormula;
    mode.expression = checked_expression(begin, end, axis + "(t) expression", duration_ms);
    return mode;
  }

  // The ')' matching the '(' at i; the caller has checked the balance.
  std::size_t matching_paren(std::size_t i) const {
    int depth = 0;
    for (;; ++i) {
      if (src_.at(i) == '(') ++depth;
      if (src_.at(i) == ')' && --depth == 0) return i;
    }
  }

  // A signed FLOAT filling [begin, end) exactly (blanks allowed after the sign), or nullopt.
  std::optional<double> bare_number(std::size_t begin, std::size_t end) const {
    std::size_t i = begin;
    bool negative = false;
    if (src_.at(i) == '+' || src_.at(i) == '-') {
      negative = src_.at(i) == '-';
      i = src_.skip_blank(i + 1);
    }
    const std::size_t number_end = src_.unsigned_float_end(i);
    if (number_end == i || number_end != end) return std::nullopt;
    const std::optional<double> value = src_.float_value(i, end);
    if (!value) {
      throw src_.error(begin,
                       "abs() position must be a finite number, found " + src_.quote(begin, end));
    }
    return negative ? -*value : *value;
  }

  // The expression [begin, end) with blank runs collapsed to one space, compiled and
  // evaluated over 0 … dt; errors at their file position.
  std::string checked_expression(std::size_t begin, std::size_t end, const std::string& label,
                                 int duration_ms) const {
    std::string text;
    std::vector<std::size_t> origin;  // file index of each character of `text`
    int depth = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const char c = src_.at(i);
      depth += c == '(' ? 1 : c == ')' ? -1 : 0;
      // muparser would evaluate "1, 2" to its last value; only F(...) can hold one.
      if (c == ',' && depth == 0) {
        throw src_.error(i, "unexpected ',' in " + label + " (one expression only)");
      }
      if (is_blank(c)) {
        // muparser takes "sin (t)" for a variable "sin": keep a function name by its '('.
        const bool before_call =
            !text.empty() && is_word_char(text.back()) && src_.at(src_.skip_blank(i)) == '(';
        if (!text.empty() && text.back() != ' ' && !before_call) {
          text += ' ';
          origin.push_back(i);
        }
        continue;
      }
      if (c == '=') {
        const bool comparison =
            src_.at(i + 1) == '=' ||
            (i > begin && std::string("=<>!").find(src_.at(i - 1)) != std::string::npos);
        if (!comparison) {
          throw src_.error(i, "unexpected '=' in " + label + " (comparisons are ==, !=, <=, >=)");
        }
      }
      if (!is_word_char(c) && std::string(kOperatorChars).find(c) == std::string::npos) {
        throw src_.error(i, "unexpected character " + src_.found(i) + " in " + label);
      }
      text += c;
      origin.push_back(i);
    }

    const std::string checked_key = std::to_string(duration_ms) + ":" + text;
    if (checked_.count(checked_key) != 0) return text;
    auto compiled = compiled_.find(text);
    if (compiled == compiled_.end()) {
      std::optional<Expression> fresh;
      try {
        fresh.emplace(text);
      } catch (const ExpressionError& e) {
        const std::size_t k = static_cast<std::size_t>(std::max(e.column(), 1) - 1);
        const std::size_t at = k < origin.size() ? origin[k] : end;
        throw src_.error(at, "invalid " + label + ": " + clean_expression_message(e.what()));
      }
      if (compiled_.size() >= kMaxCompiled) compiled_.clear();
      compiled = compiled_.emplace(text, std::move(*fresh)).first;
    }
    const Expression* expression = &compiled->second;
    const double duration_s = duration_ms / 1000.0;
    for (int k = 0; k < kEvaluationPoints; ++k) {
      const double t = duration_s * k / (kEvaluationPoints - 1);
      double value = 0;
      bool evaluated = true;
      try {
        value = (*expression)(t);
      } catch (...) {  // muparser's own exception type is not a std::exception
        evaluated = false;
      }
      if (!evaluated) {
        throw src_.error(begin, label + " cannot be evaluated at t = " + format_number(t) + " s");
      }
      if (!std::isfinite(value)) {
        throw src_.error(begin, label + " is not finite at t = " + format_number(t) + " s (value " +
                                    format_number(value) + ")");
      }
    }
    if (checked_.size() >= kMaxChecked) checked_.clear();
    checked_.insert(checked_key);
    return text;
  }

  const SourceText& src_;
  PatternFileLimits limits_;
  std::size_t pos_ = 0;
  // Mutable caches of checked_expression(), which is logically const.
  mutable std::unordered_map<std::string, Expression> compiled_;
  mutable std::unordered_set<std::string> checked_;
};

}  // namespace

PatternFile parse_pattern_file(const std::string& text, const std::string& source_name,
                               const PatternFileLimits& limits) {
  check_text_size(text, source_name, limits.max_bytes, "pattern");
  const SourceText src(core::strip_utf8_bom(text), source_name);
  return PatternParser(src, limits).parse();
}

PatternFile load_pattern_file(const std::string& path, const PatternFileLimits& limits) {
  return parse_pattern_file(read_source_file(path, limits.max_bytes, "pattern"), path, limits);
}

}  // namespace ipamacs::controller
