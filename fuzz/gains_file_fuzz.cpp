// libFuzzer target: the force-controller gains file (controller/gains_file.h, TOML). Any
// input must end in a GainsFile or a std::runtime_error whose message starts with the
// source name (every error is located in the file); another exception, a crash, a hang or
// a sanitizer report is a bug. A successful parse must hold what the header promises: every
// gain valid for ForcePid. Build and run: fuzz/README.md.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "controller/gains_file.h"
#include "fuzz/require.h"

using ipamacs::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ipamacs::controller;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const GainsFile file = parse_gains_file(text, "fuzz");
    for (const ForcePidGains& g : file.gains) {
      g.validate();  // throws std::invalid_argument: not a runtime_error, so a finding
      require(std::isfinite(g.g) && g.g > 0 && g.ti > 0 && std::isfinite(g.td) && g.td >= 0);
    }
  } catch (const std::runtime_error& e) {
    require(std::string(e.what()).rfind("fuzz:", 0) == 0);
  }
  return 0;
}
