#include "identification/log_table.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "core/input_file.h"

namespace ipamacs::identification {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// A field as quoted in a message: at most 40 bytes.
std::string quote_field(std::string_view field) {
  constexpr std::size_t kMax = 40;
  return "'" + std::string(field.size() > kMax ? field.substr(0, kMax) : field) +
         (field.size() > kMax ? "..." : "") + "'";
}

// The fields of [begin, end): separated by commas where the line has one (CSV; blanks around
// a field are dropped, an empty field is kept as ""), else by runs of blanks. No allocation
// beyond `out`'s capacity: the fields point into the line.
void split(const char* begin, const char* end, std::vector<std::string_view>& out) {
  out.clear();
  const bool csv = std::memchr(begin, ',', static_cast<std::size_t>(end - begin)) != nullptr;
  const char* p = begin;
  if (csv) {
    for (;;) {
      const char* comma =
          static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(end - p)));
      const char* stop = comma ? comma : end;
      const char* a = p;
      const char* b = stop;
      while (a < b && is_blank(*a)) ++a;
      while (b > a && is_blank(b[-1])) --b;
      out.emplace_back(a, static_cast<std::size_t>(b - a));
      if (!comma) break;
      p = comma + 1;
    }
    return;
  }
  while (p < end) {
    while (p < end && is_blank(*p)) ++p;
    const char* word = p;
    while (p < end && !is_blank(*p)) ++p;
    if (p > word) out.emplace_back(word, static_cast<std::size_t>(p - word));
  }
}

// A number in the whole of `f`; false otherwise. std::from_chars first (fast, no allocation;
// a leading '+' skipped); what it does not take — hexadecimal, "infinity" — strtod, as the
// reader always accepted.
bool parse_number(std::string_view f, double& v) {
  const char* first = f.data();
  const char* last = first + f.size();
  if (first < last && *first == '+') ++first;
  if (first == last) return false;
  const std::from_chars_result r = std::from_chars(first, last, v);
  if (r.ec == std::errc() && r.ptr == last) return true;
  if (r.ec == std::errc::result_out_of_range) {  // 1e999: strtod's ±inf, refused as not finite
    v = std::strtod(std::string(f).c_str(), nullptr);
    return true;
  }
  const std::string text(f);
  char* stop = nullptr;
  v = std::strtod(text.c_str(), &stop);
  return stop != text.c_str() && *stop == '\0';
}

// A header name: without the double quotes a CSV writer may put around it.
std::string header_name(std::string_view f) {
  if (f.size() >= 2 && f.front() == '"' && f.back() == '"') f = f.substr(1, f.size() - 2);
  return std::string(f);
}

std::string line_too_long(const std::string& source, int line, const LogLimits& limits) {
  return source + ":" + std::to_string(line) + ": line is longer than " +
         core::describe_bytes(limits.max_line_bytes) + ", the limit for a log line";
}

// Builds the table one line at a time, so load_log_table never holds the whole text.
class LogParser {
 public:
  LogParser(const std::string& source, const LogLimits& limits) : limits_(limits) {
    table_.source = source;
  }

  // One line without its '\n'.
  void line(const char* begin, const char* end) {
    ++line_no_;
    if (line_no_ == 1 && end - begin >= 3 && std::string(begin, 3) == "\xEF\xBB\xBF") begin += 3;
    if (static_cast<std::size_t>(end - begin) > limits_.max_line_bytes) {
      throw LogError(line_too_long(table_.source, line_no_, limits_));
    }
    const char* first = begin;
    while (first < end && is_blank(*first)) ++first;
    if (first == end) return;
    if (*first == '#') {
      if (metadata_line(first + 1, end)) return;
      if (table_.columns.empty() && table_.names.empty()) {
        split(first + 1, end, fields_);
        for (std::string_view f : fields_) table_.names.push_back(header_name(f));
      }
      return;
    }
    split(first, end, fields_);
    LogTable& t = table_;
    if (t.columns.empty()) {
      // A header without '#' (pandas, spreadsheets): a first line that is not all numbers
      // names the columns.
      // Every field a non-number (an index column's empty name included), so a data row with
      // a bad field is still reported as such.
      double ignored = 0.0;
      bool words = true;
      for (std::string_view f : fields_) words = words && !parse_number(f, ignored);
      if (words && t.names.empty() && !bare_header_seen_) {
        bare_header_seen_ = true;
        for (std::string_view f : fields_) t.names.push_back(header_name(f));
        return;
      }
      t.columns.resize(fields_.size());
      first_data_line_ = line_no_;
      if (!t.names.empty() && t.names.size() != fields_.size()) t.names.clear();  // not a header
    }
    if (fields_.size() != t.columns.size()) {
      throw LogError(here() + "expected " + std::to_string(t.columns.size()) +
                     " columns (as on line " + std::to_string(first_data_line_) + "), found " +
                     std::to_string(fields_.size()));
    }
    values_ += fields_.size();
    if (values_ > limits_.max_values) {
      throw LogError(here() + "more than " + std::to_string(limits_.max_values) +
                     " values (rows × columns), the limit for a log");
    }
    for (std::size_t c = 0; c < fields_.size(); ++c) {
      double v = 0.0;
      if (!parse_number(fields_[c], v)) {
        throw LogError(here() + t.column_label(c) +
                       (fields_[c].empty() ? std::string(" is empty")
                                           : " is not a number: " + quote_field(fields_[c])));
      }
      if (!std::isfinite(v)) {
        throw LogError(here() + t.column_label(c) + " is not finite: " + quote_field(fields_[c]));
      }
      t.columns[c].push_back(v);
    }
    t.lines.push_back(line_no_);
  }

  int next_line() const { return line_no_ + 1; }

  // "# key: value" → table_.metadata; false for any other comment (the column names, prose).
  bool metadata_line(const char* p, const char* end) {
    while (p < end && is_blank(*p)) ++p;
    const char* key = p;
    while (p < end && (std::isalnum(static_cast<unsigned char>(*p)) || *p == '_' || *p == '.')) ++p;
    if (p == key || p >= end || *p != ':' || !std::isalpha(static_cast<unsigned char>(*key))) {
      return false;
    }
    const std::string k(key, p);
    ++p;
    while (p < end && is_blank(*p)) ++p;
    const char* last = end;
    while (last > p && is_blank(last[-1])) --last;
    table_.metadata.emplace_back(k, std::string(p, last));
    return true;
  }

  LogTable finish() {
    if (table_.rows() == 0) throw LogError(table_.source + ": no data rows");
    return std::move(table_);
  }

 private:
  std::string here() const { return table_.source + ":" + std::to_string(line_no_) + ": "; }

  LogLimits limits_;
  LogTable table_;
  std::vector<std::string_view> fields_;
  bool bare_header_seen_ = false;
  int line_no_ = 0;
  int first_data_line_ = 0;
  std::uint64_t values_ = 0;
};

}  // namespace

std::string LogTable::meta(const std::string& key) const {
  for (const auto& [k, v] : metadata) {
    if (k == key) return v;
  }
  return "";
}

std::size_t LogTable::find(const std::string& key) const {
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k] == key) return k;
  }
  char* end = nullptr;
  const long n = std::strtol(key.c_str(), &end, 10);
  if (end && *end == '\0' && !key.empty() && n >= 1 &&
      static_cast<std::size_t>(n) <= columns.size()) {
    return static_cast<std::size_t>(n - 1);
  }
  std::string known;
  for (const std::string& s : names) known += (known.empty() ? "" : ", ") + s;
  throw LogError(source + ": no column '" + key + "' (" +
                 (known.empty() ? "the log has no header; " : "names: " + known + "; ") +
                 "or a number 1…" + std::to_string(columns.size()) + ")");
}

std::string LogTable::where(std::size_t row) const {
  if (row < lines.size()) return source + ":" + std::to_string(lines[row]);
  return source + ": data row " + std::to_string(row + 1);
}

std::string LogTable::column_label(std::size_t index) const {
  std::string s = "column " + std::to_string(index + 1);
  if (index < names.size()) s += " (" + names[index] + ")";
  return s;
}

void LogTable::require_increasing(std::size_t index) const {
  const std::vector<double>& c = column(index);
  for (std::size_t k = 1; k < c.size(); ++k) {
    if (!(c[k] > c[k - 1])) {
      char values[80];
      std::snprintf(values, sizeof values, "%.9g after %.9g", c[k], c[k - 1]);
      const std::string previous =
          k - 1 < lines.size() ? " on line " + std::to_string(lines[k - 1]) : " in the row before";
      throw LogError(where(k) + ": " + column_label(index) + " does not increase: " + values +
                     previous);
    }
  }
}

LogTable parse_log_table(const std::string& text, const std::string& source,
                         const LogLimits& limits) {
  if (text.size() > limits.max_bytes) {
    throw LogError(source + ": " +
                   core::size_limit_message(text.size(), {limits.max_bytes, "log"}));
  }
  LogParser parser(source, limits);
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    parser.line(text.data() + start, text.data() + end);
    start = end + 1;
  }
  return parser.finish();
}

LogTable load_log_table(const std::string& path, const LogLimits& limits) {
  try {
    core::InputStream in(path, {limits.max_bytes, "log"});
    LogParser parser(path, limits);
    std::string pending;  // the start of a line whose '\n' has not been read yet
    std::vector<char> buf(std::size_t{1} << 20);
    for (std::size_t n; (n = in.read(buf.data(), buf.size())) > 0;) {
      const char* p = buf.data();
      const char* end = p + n;
      while (p < end) {
        const char* nl =
            static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
        const char* stop = nl ? nl : end;
        if (nl && pending.empty()) {  // a whole line in the chunk: parsed where it lies
          if (static_cast<std::size_t>(stop - p) > limits.max_line_bytes + 3) {
            throw LogError(line_too_long(path, parser.next_line(), limits));
          }
          parser.line(p, stop);
          p = nl + 1;
          continue;
        }
        // +3: a byte-order mark on line 1 does not count towards the limit.
        if (pending.size() + static_cast<std::size_t>(stop - p) > limits.max_line_bytes + 3) {
          throw LogError(line_too_long(path, parser.next_line(), limits));
        }
        pending.append(p, stop);
        if (!nl) break;
        parser.line(pending.data(), pending.data() + pending.size());
        pending.clear();
        p = nl + 1;
      }
    }
    if (!pending.empty()) parser.line(pending.data(), pending.data() + pending.size());
    return parser.finish();
  } catch (const core::InputFileError& e) {
    throw LogError(e.what());
  }
}

}  // namespace ipamacs::identification
