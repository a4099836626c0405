#include "identification/log_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace ipamacs::identification {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string field;
  while (in >> field) out.push_back(field);
  return out;
}

}  // namespace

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

void LogTable::require_increasing(std::size_t index) const {
  const std::vector<double>& c = column(index);
  for (std::size_t k = 1; k < c.size(); ++k) {
    if (!(c[k] > c[k - 1])) {
      throw LogError(source + ": column " + std::to_string(index + 1) +
                     " (time) does not increase at data row " + std::to_string(k + 1));
    }
  }
}

LogTable parse_log_table(const std::string& text, const std::string& source) {
  LogTable t;
  t.source = source;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    if (line[first] == '#') {
      if (t.columns.empty() && t.names.empty()) t.names = split(line.substr(first + 1));
      continue;
    }
    const std::vector<std::string> fields = split(line);
    if (t.columns.empty()) {
      t.columns.resize(fields.size());
      if (!t.names.empty() && t.names.size() != fields.size()) t.names.clear();  // not a header
    }
    if (fields.size() != t.columns.size()) {
      throw LogError(source + ":" + std::to_string(line_no) + ": expected " +
                     std::to_string(t.columns.size()) + " fields, found " +
                     std::to_string(fields.size()));
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(fields[c].c_str(), &end);
      if (!end || *end != '\0' || !std::isfinite(v)) {
        throw LogError(source + ":" + std::to_string(line_no) + ": field " + std::to_string(c + 1) +
                       " is not a finite number: '" + fields[c] + "'");
      }
      t.columns[c].push_back(v);
    }
  }
  if (t.rows() == 0) throw LogError(source + ": no data rows");
  return t;
}

LogTable load_log_table(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LogError(path + ": cannot open log file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_log_table(text.str(), path);
}

}  // namespace ipamacs::identification
