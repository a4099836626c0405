#include "app/cli_checks.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <vector>

#include "core/number_format.h"

namespace ipamacs::app {
namespace {

// The number in all of `s`, or false.
bool parse_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

// What to say about a value that is not a number: a number followed by a unit gets the hint.
std::string not_a_number(const std::string& s) {
  char* end = nullptr;
  std::strtod(s.c_str(), &end);
  const bool unit =
      end != s.c_str() && *end != '\0' && std::isalpha(static_cast<unsigned char>(*end));
  return "'" + s + "' is not a number" +
         (unit ? " (give the number alone, in the unit --help states: " +
                     s.substr(0, static_cast<std::size_t>(end - s.c_str())) + ")"
               : "");
}

std::string text(double v) { return core::format("%g", v); }

// Damerau–Levenshtein (optimal string alignment) distance.
std::size_t distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

// The closest of `candidates` to `word` within the threshold, or "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(1, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  return best;
}

}  // namespace

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0;
        if (!parse_number(s, v)) return not_a_number(s);
        return v > 0 ? "" : s + " is not > 0";
      },
      "POSITIVE");
}

CLI::Validator non_negative_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0;
        if (!parse_number(s, v)) return not_a_number(s);
        return v >= 0 ? "" : s + " is negative (expected ≥ 0)";
      },
      "NONNEGATIVE");
}

CLI::Validator in_range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double v = 0;
        if (!parse_number(s, v)) return not_a_number(s);
        return v >= lo && v <= hi ? "" : s + " is outside " + text(lo) + " … " + text(hi);
      },
      "in " + text(lo) + " … " + text(hi));
}

CLI::Validator axis_name() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::string lower = s;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (lower != "x" && lower != "y" && lower != "z") {
          return "'" + s + "' is not an axis (x, y or z)";
        }
        s = lower;
        return "";
      },
      "x|y|z");
}

std::string did_you_mean(const CLI::App& app, int argc, const char* const* argv) {
  const CLI::App* cmd = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string token = argv[i];
    if (token == "--") break;
    if (token.rfind("--", 0) == 0) {
      const std::string name = token.substr(2, token.find('=') - 2);
      const CLI::Option* opt = nullptr;
      for (const CLI::App* c = cmd; c && !opt; c = c->get_parent()) {
        for (const CLI::Option* o : c->get_options()) {
          const auto& l = o->get_lnames();
          if (std::find(l.begin(), l.end(), name) != l.end()) opt = o;
        }
      }
      if (!opt) {
        std::vector<std::string> names;
        for (const CLI::Option* o : cmd->get_options()) {
          for (const std::string& l : o->get_lnames()) names.push_back(l);
        }
        const std::string c = closest(name, names);
        return c.empty() ? "" : "did you mean --" + c + "?";
      }
      if (token.find('=') == std::string::npos && opt->get_expected_min() > 0) {
        i += opt->get_expected_min();  // its values
      }
      continue;
    }
    if (token.rfind("-", 0) == 0) continue;
    const CLI::App* sub = nullptr;
    std::vector<std::string> names;
    for (const CLI::App* s : cmd->get_subcommands([](const CLI::App*) { return true; })) {
      if (s->get_name() == token) sub = s;
      names.push_back(s->get_name());
    }
    if (sub) {
      cmd = sub;
      continue;
    }
    if (!names.empty()) {
      const std::string c = closest(token, names);
      if (!c.empty()) return "did you mean '" + c + "'?";
      if (cmd->get_options([](const CLI::Option* o) { return o->get_positional(); }).empty()) {
        return "'" + token + "' is not a command of " +
               (cmd == &app ? std::string("ipamacs") : "'" + cmd->get_name() + "'") +
               " (run with --help for the list)";
      }
    }
  }
  return "";
}

}  // namespace ipamacs::app
