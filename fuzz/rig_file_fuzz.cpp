// libFuzzer target: the rig description parser (model/rig_file.h). Any input must end in
// RigParams or an exception derived from std::exception (RigFileError for bad files); any
// other exception, a crash, a hang or a sanitizer report is a bug. With
// IPAMACS_FUZZ_STRICT=1 in the environment, a std::exception that is not a RigFileError
// (e.g. a toml++ or standard-library error that escaped unlocated) is a bug too. What the
// parser accepts, the model must accept: an accepted file that model::Rig refuses means a
// range check is missing at parse time (where the error would have had its line:column),
// so that is a bug in every mode. Build and run: fuzz/README.md.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string>

#include "model/rig.h"
#include "model/rig_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool strict = [] {
    const char* v = std::getenv("IPAMACS_FUZZ_STRICT");
    return v != nullptr && std::string(v) == "1";
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  ipamacs::model::RigParams params;
  try {
    params = ipamacs::model::parse_rig_params(text, "fuzz");
  } catch (const ipamacs::model::RigFileError&) {
    return 0;
  } catch (const std::exception&) {
    if (strict) __builtin_trap();
    return 0;
  }
  try {
    const ipamacs::model::Rig rig(params);
  } catch (const std::exception&) {
    __builtin_trap();  // accepted by the parser, refused by the model: a missing range check
  }
  return 0;
}
