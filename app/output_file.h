#pragma once
// Output files of the CLI.
//
// Result files (rig files, gains, calibrations) are written whole or not at all: the text
// goes to PATH.tmp, which replaces PATH only once it is complete, so a failed run never
// leaves a half-written file behind.
//
// Every output path is checked before anything moves or is written (check_outputs): it must
// not be one of the command's inputs (same file, also through another name or a link), not
// another output, not a directory, and its folder must exist and be writable. The error
// names the option and says what is wrong, e.g.
//   --log data/patterns/sawtooth.txt: is the pattern file (PATTERNS); refusing to overwrite an
//   input

#include <string>
#include <vector>

namespace ipamacs::app {

/// Throws std::runtime_error naming the path (cannot open, write failed, cannot replace).
void write_text_atomically(const std::string& path, const std::string& text);

/// A file the command reads or writes, with what the user calls it ("--log", "PATTERNS").
struct NamedPath {
  std::string role;  ///< option or argument name, e.g. "--calib"
  std::string what;  ///< e.g. "calibration file"
  std::string path;  ///< empty: not given (skipped)
};

/// Checks every output against every input and every other output, and that it can be
/// created (folder exists and is writable; an existing output is a regular file or a
/// character device such as /dev/null, and writable). Throws std::runtime_error
/// (CommandFailure status 1 is the caller's choice) on the first problem. Creates nothing.
void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

}  // namespace ipamacs::app
