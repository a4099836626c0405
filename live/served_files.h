#pragma once
// The files `ipamacs view PATH` may serve, and nothing else: for a folder, the regular files
// under it (three levels deep, symbolic links only where they stay inside it); for a file,
// that file and the files beside it whose names start with its stem and a dot (a result and its
// plot data: fit.json, fit.png, fit.png.1.tsv). The list is made once; a request names an entry of
// it exactly, so "../", absolute paths, encoded dots and links out of the folder cannot reach
// anything (docs/live_view.md#security).
//
//   ServedFiles files("wedge_out");
//   if (auto p = files.resolve("wedge_grid.csv")) read(*p);

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ipamacs::live {

class ServedFiles {
 public:
  struct Entry {
    std::string name;  ///< relative to the root, '/'-separated
    std::uintmax_t size = 0;
  };

  /// Throws std::runtime_error when `path` is neither a regular file nor a folder.
  explicit ServedFiles(const std::string& path);

  const std::string& path() const { return path_; }  ///< as given
  const std::string& root() const { return root_; }  ///< the folder served (canonical)
  bool is_folder() const { return folder_; }
  /// The entry the page opens first (the file given; for a folder its first entry, or "").
  const std::string& primary() const { return primary_; }
  const std::vector<Entry>& entries() const { return entries_; }
  /// The full path of entry `name`, if it is one.
  std::optional<std::string> resolve(const std::string& name) const;

 private:
  std::string path_, root_, primary_;
  bool folder_ = false;
  std::vector<Entry> entries_;
};

}  // namespace ipamacs::live
