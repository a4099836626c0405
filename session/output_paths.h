#pragma once
// The output checks of a command, done before anything moves or is written.
//
// Every output path is checked (check_outputs): it must not be one of the command's inputs
// (same file, also through another name or a link), not another output, not a directory,
// and its folder must exist and be writable. The error names the option and says what is
// wrong, e.g.
//   --log data/patterns/sawtooth.txt: is the pattern file (PATTERNS); refusing to overwrite an
//   input
//
//   check_outputs({{"--log", "log file", "run.tsv"}}, {{"PATTERNS", "pattern file", "p.txt"}});

#include <string>
#include <vector>

namespace ipamacs::session {

/// A file the command reads or writes, with what the user calls it ("--log", "PATTERNS").
struct NamedPath {
  std::string role;  ///< option or argument name, e.g. "--calib"
  std::string what;  ///< e.g. "calibration file"
  std::string path;  ///< empty: not given (skipped)
};

/// Checks every output against every input and every other output, and that it can be
/// created (folder exists and is writable; an existing output is a regular file or a
/// character device such as /dev/null, and writable). Throws std::runtime_error on the first
/// problem (the CLI's exit status 1: input refused). Creates nothing.
void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

}  // namespace ipamacs::session
