#include "core/toml_reader.h"

#include <cstdio>
#include <stdexcept>
#include <string_view>

namespace ipamacs::core {

std::string toml_where(const toml::source_region& region, const std::string& fallback) {
  const std::string source = region.path && !region.path->empty() ? *region.path : fallback;
  return source + ":" + std::to_string(region.begin.line) + ":" +
         std::to_string(region.begin.column) + ": ";
}

toml::table parse_toml(const std::string& text, const std::string& source, TomlRaise raise) {
  try {
    return toml::parse(std::string_view(text), std::string_view(source));
  } catch (const toml::parse_error& e) {
    raise(toml_where(e.source(), source) + std::string(e.description()));
  }
  return {};  // not reached: raise throws
}

// ---- ranges -------------------------------------------------------------------------------

TomlRange TomlRange::positive(std::string what, std::string unit, std::string why) {
  return between(std::move(what), std::move(unit), 0.0, HUGE_VAL, true, false, std::move(why));
}
TomlRange TomlRange::non_negative(std::string what, std::string unit, std::string why) {
  return between(std::move(what), std::move(unit), 0.0, HUGE_VAL, false, false, std::move(why));
}
TomlRange TomlRange::finite(std::string what, std::string unit) {
  return between(std::move(what), std::move(unit), -HUGE_VAL, HUGE_VAL);
}
TomlRange TomlRange::between(std::string what, std::string unit, double lo, double hi, bool lo_open,
                             bool hi_open, std::string why) {
  TomlRange r;
  r.what = std::move(what);
  r.unit = std::move(unit);
  r.lo = lo;
  r.hi = hi;
  r.lo_open = lo_open;
  r.hi_open = hi_open;
  r.why = std::move(why);
  return r;
}
bool TomlRange::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  return hi_open ? v < hi : v <= hi;
}
std::string TomlRange::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  std::string t = what;
  if (has_lo && has_hi) {
    t += std::string(" in ") + (lo_open ? "(" : "[") + toml_number_text(lo) + ", " +
         toml_number_text(hi) + (hi_open ? ")" : "]");
  } else if (has_lo) {
    t += std::string(lo_open ? " > " : " >= ") + toml_number_text(lo);
  } else if (has_hi) {
    t += std::string(hi_open ? " < " : " <= ") + toml_number_text(hi);
  } else {
    t = "a finite number (" + what + ")";
  }
  if (!unit.empty()) t += (has_lo || has_hi ? " " : " in ") + unit;
  if (!why.empty()) t += " (" + why + ")";
  return t;
}

std::string toml_number_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);  // counts, gains, limits: all digits
  } else {
    std::snprintf(buf, sizeof buf, "%.6g", v);
  }
  return buf;
}

double toml_quantity(const toml::node& n, const std::string& prefix, const TomlRange& range,
                     TomlRaise raise) {
  if (!n.is_number()) raise(prefix + ": expected a number");
  const double v = *n.value<double>();
  if (!range.contains(v)) {
    raise(prefix + " = " + toml_number_text(v) + ": expected " + range.text());
  }
  return v;
}

// ---- the reader ---------------------------------------------------------------------------

void TomlReader::fail(const std::string& message) const {
  raise_(message);
  throw std::logic_error("TomlRaise returned: " + message);  // a raise that does not throw
}

const std::string& TomlReader::text(const toml::node& n, const std::string& key) const {
  if (!n.is_string()) fail(at(n) + key + ": expected a string");
  return n.as_string()->get();
}

double TomlReader::real(const toml::node& n, const std::string& key) const {
  if (!n.is_number()) fail(at(n) + key + ": expected a number");
  return *n.value<double>();
}

double TomlReader::number(const toml::node& n, const std::string& key) const {
  const double v = real(n, key);
  if (!std::isfinite(v)) fail(at(n) + key + ": expected a finite number");
  return v;
}

double TomlReader::positive(const toml::node& n, const std::string& key) const {
  const double v = number(n, key);
  if (!(v > 0.0)) fail(at(n) + key + ": expected a number > 0");
  return v;
}

bool TomlReader::boolean(const toml::node& n, const std::string& key) const {
  if (!n.is_boolean()) fail(at(n) + key + ": expected true or false");
  return *n.value<bool>();
}

unsigned TomlReader::index(const toml::node& n, const std::string& key, long long max) const {
  if (!n.is_integer()) fail(at(n) + key + ": expected an integer >= 0");
  const long long v = n.as_integer()->get();
  if (v < 0 || v > max) {
    fail(at(n) + key + ": expected an integer in 0 … " + std::to_string(max));
  }
  return static_cast<unsigned>(v);
}

const toml::table& TomlReader::table(const toml::node& n, const std::string& key) const {
  if (!n.is_table()) fail(at(n) + key + ": expected a table");
  return *n.as_table();
}

void TomlReader::unknown(const toml::node& n, const std::string& key, const std::string& path,
                         const char* expected) const {
  if (n.is_table()) {
    fail(at(n) + "unknown table '" + path.substr(0, path.size() - 1) + "." + key +
         "]' (expected one of: " + expected + ")");
  }
  fail(at(n) + "unknown key '" + key + "' in " + path + " (expected one of: " + expected + ")");
}

}  // namespace ipamacs::core
