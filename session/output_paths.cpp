#include "session/output_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace ipamacs::session {

namespace {

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

bool same_file(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

}  // namespace

void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const NamedPath& out = outputs[k];
    if (out.path.empty()) continue;
    const std::string head = out.role + " " + out.path + ": ";
    struct stat st {};
    if (::stat(out.path.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode)) throw std::runtime_error(head + "is a folder, not a file");
      if (!S_ISREG(st.st_mode) && !S_ISCHR(st.st_mode) && !S_ISFIFO(st.st_mode)) {
        throw std::runtime_error(head + "is not a regular file");
      }
      if (S_ISREG(st.st_mode)) {
        for (const NamedPath& in : inputs) {
          struct stat is {};
          if (in.path.empty() || ::stat(in.path.c_str(), &is) != 0) continue;
          if (same_file(st, is)) {
            throw std::runtime_error(head + "is the " + in.what + " (" + in.role +
                                     "); refusing to overwrite an input");
          }
        }
        for (std::size_t j = 0; j < k; ++j) {
          struct stat os {};
          if (outputs[j].path.empty() || ::stat(outputs[j].path.c_str(), &os) != 0) continue;
          if (same_file(st, os)) {
            throw std::runtime_error(head + "is also the " + outputs[j].what + " (" +
                                     outputs[j].role + "); give each output its own file");
          }
        }
      }
      if (::access(out.path.c_str(), W_OK) != 0) {
        throw std::runtime_error(head + "cannot be written (" + std::strerror(errno) + ")");
      }
      continue;
    }
    // A new file: its folder must exist and take it; no other output may name it too.
    const std::string folder = folder_of(out.path);
    struct stat ds {};
    if (::stat(folder.c_str(), &ds) != 0 || !S_ISDIR(ds.st_mode)) {
      throw std::runtime_error(head + "the folder " + folder + " does not exist");
    }
    if (::access(folder.c_str(), W_OK | X_OK) != 0) {
      throw std::runtime_error(head + "cannot create a file in " + folder + " (" +
                               std::strerror(errno) + ")");
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (outputs[j].path == out.path) {
        throw std::runtime_error(head + "is also the " + outputs[j].what + " (" + outputs[j].role +
                                 "); give each output its own file");
      }
    }
  }
}

}  // namespace ipamacs::session
