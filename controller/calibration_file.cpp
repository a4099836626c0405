#include "controller/calibration_file.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace ipamacs::controller {
namespace {

struct Key {
  const char* name;
  double ChannelCoefficients::*field;
  bool reserved;
};

constexpr Key kKeys[] = {
    {"a", &ChannelCoefficients::a, false},
    {"b", &ChannelCoefficients::b, false},
    {"c", &ChannelCoefficients::c, false},
    {"j", &ChannelCoefficients::j, true},
    {"v_correct", &ChannelCoefficients::v_correct, true},
    {"v_max", &ChannelCoefficients::v_max, true},
    {"l_ofs", &ChannelCoefficients::l_ofs_mm, false},
    {"crosstalk", &ChannelCoefficients::crosstalk, false},
    {"slope", &ChannelCoefficients::slope, false},
    {"offset", &ChannelCoefficients::offset, false},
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
    *slot = coefficients;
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
    const bool negative = src_.at(pos_) == '-';
    pos_ = end;
    return negative ? -*value : *value;
  }

  const SourceText& src_;
  std::size_t pos_ = 0;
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
    out += key.field == &ChannelCoefficients::offset ? ";" : ",";
  }
  out += "\n";
}

}  // namespace

CalibrationFile parse_calibration_file(const std::string& text, const std::string& source_name) {
  const SourceText src(text, source_name);
  return CalibrationParser(src).parse();
}

CalibrationFile load_calibration_file(const std::string& path) {
  return parse_calibration_file(read_source_file(path), path);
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
