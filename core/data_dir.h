#pragma once
// Where ipamacs's shared data is (the rig files, patterns, calibrations and published values of
// data/): the *data root*, the folder that holds data/. Never a path baked in at build time:
//   1. $IPAMACS_DATA_DIR, if set and not empty;
//   2. <folder of the running executable>/../share/ipamacs, if it holds data/: an installed
//      ipamacs (<prefix>/bin/ipamacs → <prefix>/share/ipamacs, see docs/packaging.md) and the
//      build tree (build/release/app/ipamacs → build/release/share/ipamacs, a link CMake makes
//      to the source tree's data/ at configure time);
//   3. <that folder>/../../share/ipamacs (a build tree's bench/ or tests/ subfolders' programs
//      one level deeper);
// else none (an empty string): defaults that name data files then fail with the file name.
// A downstream program links no ipamacs executable: it sets IPAMACS_DATA_DIR (or passes
// paths); ipamacsConfig.cmake offers ipamacs_DATA_DIR for that.
//
// Relative names resolve against the working folder (for a file named on the command line) or
// the including file's folder (a rig file's base) first, against the data root second
// (find_input(): `--rig data/rig/published.toml` and `base = "data/rig/reference.toml"` work
// from any folder).
//
//   const std::string rig = core::data_file("data/rig/reference.toml");
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace ipamacs::core {

namespace detail {
inline bool holds_data(const std::filesystem::path& root) {
  std::error_code ec;
  return std::filesystem::is_directory(root / "data", ec);
}
}  // namespace detail

/// The data root (see the header); "" when there is none. Computed once.
inline const std::string& data_root() {
  static const std::string root = [] {
    if (const char* env = std::getenv("IPAMACS_DATA_DIR"); env && *env) return std::string(env);
    char exe[4096];
    const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return std::string();
    exe[n] = '\0';
    const std::filesystem::path dir = std::filesystem::path(exe).parent_path();
    for (const std::filesystem::path& candidate :
         {dir / ".." / "share" / "ipamacs", dir / ".." / ".." / "share" / "ipamacs"}) {
      if (detail::holds_data(candidate)) return candidate.lexically_normal().string();
    }
    return std::string();
  }();
  return root;
}

/// data_root()/relative ("relative" alone when there is no data root).
inline std::string data_file(const std::string& relative) {
  const std::string& root = data_root();
  return root.empty() ? relative : (std::filesystem::path(root) / relative).string();
}

/// Where an input named `path` is read from: `path` itself where it exists or is absolute;
/// else data_file(path) where that exists — a name of the ipamacs data such as
/// "data/rig/published.toml" read from any folder, as the README's examples do; else `path`
/// (whose error then names it).
inline std::string find_input(const std::string& path) {
  std::error_code ec;
  if (path.empty() || path[0] == '/' || std::filesystem::exists(path, ec)) return path;
  if (data_root().empty()) return path;
  const std::string shared = data_file(path);
  return std::filesystem::exists(shared, ec) ? shared : path;
}

}  // namespace ipamacs::core
