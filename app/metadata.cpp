// The command line and the metadata header of what a command writes (app/commands.h).
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "app/commands.h"
#include "app/exit_status.h"
#include "core/data_dir.h"

namespace ipamacs::app {
namespace {

std::string& recorded() {
  static std::string line = "ipamacs";
  return line;
}

}  // namespace

void set_command_line(int argc, const char* const* argv) {
  std::string line = "ipamacs";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain =
        !a.empty() && a.find_first_of(" \t\n'\"\\$*?()[]{};&|<>") == std::string::npos;
    if (plain) {
      line += " " + a;
    } else {
      std::string q = "'";
      for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      line += " " + q + "'";
    }
  }
  recorded() = line;
}

const std::string& command_line() { return recorded(); }

namespace {

constexpr std::uint64_t kFnvOffset = 1469598103934665603ULL, kFnvPrime = 1099511628211ULL;

void fnv(std::uint64_t& h, const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(data[i])) * kFnvPrime;
}

std::string hex(std::uint64_t h) {
  char out[20];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

}  // namespace

std::string text_digest(const std::string& text) {
  std::uint64_t h = kFnvOffset;
  fnv(h, text.data(), text.size());
  return hex(h);
}

std::string file_digest(const std::string& path) {
  std::FILE* f = std::fopen(core::find_input(path).c_str(), "rb");
  if (!f) return "";
  std::uint64_t h = kFnvOffset;
  char buf[1 << 15];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) fnv(h, buf, n);
  std::fclose(f);
  return hex(h);
}

void enforce_gates(const std::vector<std::string>& findings, bool force,
                   const std::string& summary) {
  for (const std::string& f : findings) {
    std::printf("  %s %s\n", force ? "WARNING (--force):" : "REFUSED:", f.c_str());
  }
  if (!findings.empty() && !force) {
    std::fflush(stdout);
    throw CommandFailure(kExitPoorFit, std::to_string(findings.size()) + " " + summary +
                                           " (above); nothing written. --force writes it anyway");
  }
}

std::string metadata_header(const std::vector<std::pair<std::string, std::string>>& fields) {
  std::string out =
      std::string("# ipamacs: ") + IPAMACS_VERSION + "\n# command: " + command_line() + "\n";
  for (const auto& [key, value] : fields) out += "# " + key + ": " + value + "\n";
  return out;
}

}  // namespace ipamacs::app
