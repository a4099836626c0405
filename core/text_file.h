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

/// The metadata header of docs/file_formats.md#log-metadata ("# key: value" lines) for a
/// Markdown file: the same lines without their "# ", inside an HTML comment, so the table
/// renders unchanged. Empty for an empty header. CSV and TSV files take the lines as they are.
inline std::string markdown_metadata(const std::string& metadata) {
  if (metadata.empty()) return "";
  std::string out = "<!--\n";
  std::size_t at = 0;
  while (at < metadata.size()) {
    std::size_t end = metadata.find('\n', at);
    if (end == std::string::npos) end = metadata.size();
    std::string line = metadata.substr(at, end - at);
    if (line.rfind("# ", 0) == 0) line.erase(0, 2);
    // "--" cannot appear inside an HTML comment: a command line's options become "- -".
    for (std::size_t k = line.find("--"); k != std::string::npos; k = line.find("--", k + 2)) {
      line.replace(k, 2, "- -");
    }
    out += line + "\n";
    at = end + 1;
  }
  return out + "-->\n";
}

}  // namespace ipamacs::core
