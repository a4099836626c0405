#include "controller/calibration_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <stdexcept>
#include <utility>

#include "controller/source_text.h"
#include "core/input_file.h"
#include "core/number_format.h"

namespace ipamacs::controller {
namespace {

struct Key {
  const char* name;
  double ChannelCoefficients::*field;
  bool reserved;
};

constexpr Key kKeys[] = {
    {"a", &ChannelCoefficients::a2, false},
    {"b", &ChannelCoefficients::a1, false},
    {"c", &ChannelCoefficients::a0, false},
    {"j", &ChannelCoefficients::j, true},
    {"v_correct", &ChannelCoefficients::v_correct, true},
    {"v_max", &ChannelCoefficients::v_max, true},
    {"l_ofs", &ChannelCoefficients::l_ofs_mm, false},
    {"crosstalk", &ChannelCoefficients::crosstalk, false},
    {"slope", &ChannelCoefficients::slope_v_per_mn_mm, false},
    {"offset", &ChannelCoefficients::offset_v_per_mn, false},
};

class CalibrationParser {
 public:
  explicit CalibrationParser(const SourceText& src) : src_(src) {}

  CalibrationFile parse() {
    CalibrationFile file;
    file.source = src_.source();
    for (pos_ = src_.skip_blank(0); !src_.at_end(pos_); pos_ = src_.skip_blank(pos_)) {
      parse_entry(file);
    }
    if (!file.x && !file.z) {
      throw src_.error(src_.size(),
                       "no calibration entry in file (expected 'x-koef: …;' or 'z-koef: …;')");
    }
    return file;
  }

 private:
  void parse_entry(CalibrationFile& file) {
    const std::size_t start = pos_;
    std::optional<ChannelCoefficients>* slot = nullptr;
    std::string channel;
    for (const char* name : {"x-koef", "z-koef"}) {
      if (src_.text().compare(pos_, 6, name) == 0 && !is_word_char(src_.at(pos_ + 6))) {
        channel = name;
        slot = channel[0] == 'x' ? &file.x : &file.z;
      }
    }
    if (!slot) {
      std::size_t end = pos_;
      while (is_word_char(src_.at(end)) || src_.at(end) == '-') ++end;
      fail_with("'x-koef:' or 'z-koef:' at the start of an entry",
                end > pos_ ? src_.quote(pos_, end) : src_.found(pos_));
    }
    if (*slot) {
      throw src_.error(start, "duplicate " + channel + " entry (the first is on line " +
                                  std::to_string((*slot)->line) + ")");
    }
    pos_ += channel.size();
    expect(':', "':' after '" + channel + "'");

    ChannelCoefficients coefficients;
    coefficients.line = src_.line(start);
    coefficients.column = src_.column(start);
    for (std::size_t k = 0; k < std::size(kKeys); ++k) {
      const Key& key = kKeys[k];
      const std::string name = key.name;
      pos_ = src_.skip_blank(pos_);
      if (src_.word(pos_) != name) fail_with("'" + name + "='", describe_key(pos_));
      pos_ = src_.word_end(pos_);
      expect('=', "'=' after '" + name + "'");
      pos_ = src_.skip_blank(pos_);
      coefficients.value_at[k] = {src_.line(pos_), src_.column(pos_)};
      value_pos_[k] = pos_;
      coefficients.*key.field = parse_float(name, key.reserved);
      if (k + 1 < std::size(kKeys)) {
        expect(',', "',' after the value of " + name);
      }
    }
    pos_ = src_.skip_blank(pos_);
    if (src_.at_end(pos_)) {
      throw src_.error(pos_, "unterminated entry: expected ';' before end of file");
    }
    expect(';', "';' after the value of offset");
    check_not_identically_zero(channel, coefficients);
    *slot = coefficients;
  }

  // The sense checks that need no rig: k_U and U/F must not vanish at every lever arm.
  void check_not_identically_zero(const std::string& channel, const ChannelCoefficients& c) const {
    if (c.slope_v_per_mn_mm == 0 && c.offset_v_per_mn == 0) {
      throw src_.error(value_pos_[static_cast<std::size_t>(CalibrationKey::kSlope)],
                       channel +
                           ": slope and offset are both 0: U/F = slope·l + offset is 0 V/mN at "
                           "every lever arm (the force U / (U/F) would be infinite)");
    }
    if (c.a2 == 0 && c.a1 == 0 && c.a0 == 0) {
      throw src_.error(value_pos_[static_cast<std::size_t>(CalibrationKey::kA)],
                       channel +
                           ": a, b and c are all 0: k_U = a·l² + b·l + c is 0 V/mm at every "
                           "lever arm (the force feedback's spring constant would be 0)");
    }
  }

  [[noreturn]] void fail_with(const std::string& what, const std::string& found) const {
    throw src_.expected(pos_, what, found);
  }

  void expect(char c, const std::string& what) {
    pos_ = src_.skip_blank(pos_);
    if (src_.at(pos_) != c) fail_with(what, src_.found(pos_));
    ++pos_;
  }

  // 'c=' when a (wrong) key stands at i, else found(i).
  std::string describe_key(std::size_t i) const {
    const std::string w = src_.word(i);
    if (w.empty() || w.size() > 40) return src_.found(i);
    if (src_.at(src_.skip_blank(src_.word_end(i))) != '=') return src_.found(i);
    return "'" + w + "='";
  }

  double parse_float(const std::string& name, bool reserved) {
    pos_ = src_.skip_blank(pos_);
    if (src_.at_end(pos_)) fail_with("the value of " + name, "");
    const std::size_t end = src_.value_end(pos_);
    std::size_t digits = pos_;
    if (src_.at(digits) == '+' || src_.at(digits) == '-') ++digits;
    const std::size_t number_end = src_.unsigned_float_end(digits);
    if (end == pos_ || number_end == digits || number_end != end) {
      throw src_.error(pos_, name + " must be a number" +
                                 (reserved ? std::string(" (reserved term, kept unused)") : "") +
                                 ", found " + src_.found(pos_));
    }
    const std::optional<double> value = src_.float_value(digits, end);
    if (!value) throw src_.error(pos_, name + " is out of range, found " + src_.found(pos_));
    if (*value > kMaxCoefficientMagnitude) {
      char range[32];
      std::snprintf(range, sizeof range, "%g", kMaxCoefficientMagnitude);
      throw src_.error(pos_, name + " is " + src_.quote(pos_, end) + ", outside ±" + range +
                                 ", the range of any real calibration coefficient (a typo or a "
                                 "unit mistake?)");
    }
    const bool negative = src_.at(pos_) == '-';
    pos_ = end;
    return negative ? -*value : *value;
  }

  const SourceText& src_;
  std::size_t pos_ = 0;
  std::size_t value_pos_[std::size(kKeys)] = {};  // of each value of the current entry
};

// The shortest form that reads back as exactly v (locale-independent).
std::string shortest(double v) {
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, result.ptr);
}

void append_channel(std::string& out, const char* name, const ChannelCoefficients& c) {
  for (const Key& key : kKeys) {
    if (!std::isfinite(c.*key.field)) {
      throw std::invalid_argument(std::string("format_calibration_file: ") + name + " " + key.name +
                                  " is not finite");
    }
  }
  out += name;
  out += ":";
  for (const Key& key : kKeys) {
    std::string value = shortest(c.*key.field);
    // The published program writes "v_correct=1.0": keep that form for integral values.
    if (key.field == &ChannelCoefficients::v_correct &&
        value.find_first_of(".e") == std::string::npos) {
      value += ".0";
    }
    out += " ";
    out += key.name;
    out += "=";
    out += value;
    out += key.field == &ChannelCoefficients::offset_v_per_mn ? ";" : ",";
  }
  out += "\n";
}

}  // namespace

CalibrationFile parse_calibration_file(const std::string& text, const std::string& source_name) {
  check_text_size(text, source_name, kMaxCalibrationFileBytes, "calibration");
  const SourceText src(core::strip_utf8_bom(text), source_name);
  return CalibrationParser(src).parse();
}

CalibrationFile load_calibration_file(const std::string& path) {
  return parse_calibration_file(read_source_file(path, kMaxCalibrationFileBytes, "calibration"),
                                path);
}

namespace {

std::string number(double v) {
  return std::isnan(v) ? "nan" : core::format("%.6g", v);  // "nan", not "-nan"
}

std::string where_of(const CalibrationFile& file, const ChannelCoefficients& c,
                     CalibrationKey key) {
  const ValuePosition& p = c.at(key);
  if (p.line <= 0) return file.source;
  return file.source + ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
}

// The smallest value of g among the candidate lever arms (NaN the smallest), and where.
struct Worst {
  double value;
  double lever_mm;
};

template <class F>
Worst minimum_over(F g, std::initializer_list<double> candidates) {
  Worst w{g(*candidates.begin()), *candidates.begin()};
  for (double l : candidates) {
    const double v = g(l);
    // A NaN is the worst of all.
    if (std::isnan(v) || (!std::isnan(w.value) && v < w.value)) w = {v, l};
  }
  return w;
}

// The key whose term (its coefficient times its power of l) is the most negative, or NaN;
// the first if none is.
CalibrationKey most_negative(std::initializer_list<std::pair<CalibrationKey, double>> terms) {
  CalibrationKey key = terms.begin()->first;
  double worst = 0;
  for (const auto& [k, term] : terms) {
    if (term < worst || std::isnan(term)) {
      worst = term;
      key = k;
    }
  }
  return key;
}

}  // namespace

std::vector<CalibrationProblem> calibration_sense_problems(const CalibrationFile& file,
                                                           double y_min_mm, double y_max_mm) {
  if (!std::isfinite(y_min_mm) || !std::isfinite(y_max_mm) || y_min_mm > y_max_mm) {
    throw std::invalid_argument("calibration_sense_problems: Y travel " + number(y_min_mm) + " … " +
                                number(y_max_mm) + " mm is not a finite interval");
  }
  std::vector<CalibrationProblem> problems;
  for (const auto& [name, channel] :
       {std::pair<const char*, const std::optional<ChannelCoefficients>*>{"x-koef", &file.x},
        {"z-koef", &file.z}}) {
    if (!*channel) continue;
    const ChannelCoefficients& c = **channel;
    const double l_lo = c.lever_arm_mm(y_min_mm);
    const double l_hi = c.lever_arm_mm(y_max_mm);
    const std::string range = " (lever arms l = |l_ofs| + Y = " + number(l_lo) + " … " +
                              number(l_hi) + " mm for the Y travel " + number(y_min_mm) + " … " +
                              number(y_max_mm) + " mm)";
    auto at_lever = [&](double l) {
      return "at l = " + number(l) + " mm (Y = " + number(l - std::fabs(c.l_ofs_mm)) + " mm)";
    };

    const auto u_per_f = [&](double l) { return c.volts_per_mn(l); };
    const Worst s = minimum_over(u_per_f, {l_lo, l_hi});
    if (!(s.value > 0) || !std::isfinite(s.value)) {
      const CalibrationKey key =
          most_negative({{CalibrationKey::kSlope, c.slope_v_per_mn_mm * s.lever_mm},
                         {CalibrationKey::kOffset, c.offset_v_per_mn}});
      problems.push_back({where_of(file, c, key),
                          std::string(name) + ": the sensitivity U/F = slope·l + offset is " +
                              number(s.value) + " V/mN " + at_lever(s.lever_mm) +
                              ", expected finite and > 0 over the whole travel" + range +
                              ": the force U / (U/F) would be infinite or of the wrong sign"});
    }

    const auto k_u = [&](double l) { return c.volts_per_mm(l); };
    double vertex = l_lo;
    if (c.a2 != 0) vertex = std::clamp(-c.a1 / (2 * c.a2), l_lo, l_hi);
    const Worst k = minimum_over(k_u, {l_lo, l_hi, vertex});
    if (!(k.value > 0) || !std::isfinite(k.value)) {
      const double l = k.lever_mm;
      const CalibrationKey key = most_negative({{CalibrationKey::kA, c.a2 * l * l},
                                                {CalibrationKey::kB, c.a1 * l},
                                                {CalibrationKey::kC, c.a0}});
      problems.push_back({where_of(file, c, key),
                          std::string(name) + ": the spring constant k_U = a·l² + b·l + c is " +
                              number(k.value) + " V/mm " + at_lever(l) +
                              ", expected finite and > 0 over the whole travel" + range +
                              ", so that k_F = k_U / (U/F) > 0 mN/mm for the force feedback"});
    }
  }
  return problems;
}

std::string format_calibration_file(const CalibrationFile& file, const std::string& comment) {
  if (!file.x && !file.z) {
    throw std::invalid_argument("format_calibration_file: no channel to write");
  }
  std::string out;
  if (!comment.empty()) {
    std::size_t start = 0;
    while (start < comment.size()) {
      std::size_t end = comment.find('\n', start);
      if (end == std::string::npos) end = comment.size();
      out += "#";
      if (end > start) out += " " + comment.substr(start, end - start);
      out += "\n";
      start = end + 1;
    }
  }
  if (file.x) append_channel(out, "x-koef", *file.x);
  if (file.z) append_channel(out, "z-koef", *file.z);
  return out;
}

}  // namespace ipamacs::controller
