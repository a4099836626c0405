// The command line and the metadata header of what a command writes (app/commands.h).
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "app/commands.h"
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

std::string file_digest(const std::string& path) {
  std::FILE* f = std::fopen(core::find_input(path).c_str(), "rb");
  if (!f) return "";
  std::uint64_t h = 1469598103934665603ULL;
  char buf[1 << 15];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    for (std::size_t i = 0; i < n; ++i)
      h = (h ^ static_cast<unsigned char>(buf[i])) * 1099511628211ULL;
  }
  std::fclose(f);
  char out[20];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

std::string metadata_header(const std::vector<std::pair<std::string, std::string>>& fields) {
  std::string out =
      std::string("# ipamacs: ") + IPAMACS_VERSION + "\n# command: " + command_line() + "\n";
  for (const auto& [key, value] : fields) out += "# " + key + ": " + value + "\n";
  return out;
}

}  // namespace ipamacs::app
