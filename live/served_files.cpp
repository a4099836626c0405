#include "live/served_files.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace ipamacs::live {
namespace fs = std::filesystem;

namespace {

constexpr int kMaxDepth = 3;
constexpr std::size_t kMaxEntries = 2000;

// `p` lies inside `root` (both canonical).
bool inside(const fs::path& p, const fs::path& root) {
  auto r = root.begin();
  auto q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (q == p.end() || *q != *r) return false;
  }
  return true;
}

}  // namespace

ServedFiles::ServedFiles(const std::string& path) : path_(path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !(fs::is_regular_file(st) || fs::is_directory(st))) {
    throw std::runtime_error(path + ": no such file or folder to view");
  }
  const fs::path canonical = fs::canonical(path);
  folder_ = fs::is_directory(st);
  const fs::path root = folder_ ? canonical : canonical.parent_path();
  root_ = root.string();
  if (folder_) {
    fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec);
    for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (it.depth() >= kMaxDepth) it.disable_recursion_pending();
      const fs::path real = fs::canonical(it->path(), ec);
      if (ec) {
        ec.clear();
        continue;
      }
      if (!inside(real, root)) {  // a link out of the folder: neither listed nor followed
        if (it->is_directory()) it.disable_recursion_pending();
        continue;
      }
      if (!fs::is_regular_file(real)) continue;
      entries_.push_back({fs::relative(it->path(), root).generic_string(), fs::file_size(real)});
      if (entries_.size() >= kMaxEntries) break;
    }
  } else {
    const std::string stem = canonical.stem().string();
    for (const fs::directory_entry& e : fs::directory_iterator(root, ec)) {
      const std::string name = e.path().filename().string();
      if (name != canonical.filename().string() && name.rfind(stem + ".", 0) != 0) continue;
      const fs::path real = fs::canonical(e.path(), ec);
      if (ec || !inside(real, root) || !fs::is_regular_file(real)) {
        ec.clear();
        continue;
      }
      entries_.push_back({name, fs::file_size(real)});
    }
    primary_ = canonical.filename().string();
  }
  std::sort(entries_.begin(), entries_.end(),
            [](const Entry& a, const Entry& b) { return a.name < b.name; });
  if (folder_ && !entries_.empty()) primary_ = entries_.front().name;
}

std::optional<std::string> ServedFiles::resolve(const std::string& name) const {
  for (const Entry& e : entries_) {
    if (e.name == name) return (fs::path(root_) / name).string();
  }
  return std::nullopt;
}

}  // namespace ipamacs::live
