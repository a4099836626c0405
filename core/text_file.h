#pragma once
// A text file written in one go, with errors that name it: the result tables, reports and
// traces of the studies. (Result files that must never be half-written — rig files, gains,
// calibrations — go through app/output_file.h's write_text_atomically instead.)
//
//   core::write_text_file(dir / "report.md", markdown);

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace ipamacs::core {

/// Writes `text` to `path` (replacing it). Throws std::runtime_error "<path>: cannot open for
/// writing" or "<path>: write failed".
inline void write_text_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path.string() + ": cannot open for writing");
  f << text;
  f.close();
  if (!f) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace ipamacs::core
