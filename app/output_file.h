#pragma once
// Output files of the CLI.
//
// Result files (rig files, gains, calibrations) are written whole or not at all: the text
// goes to PATH.tmp, which replaces PATH only once it is complete, so a failed run never
// leaves a half-written file behind.
//
// Every output path is checked before anything moves or is written: check_outputs and
// NamedPath live in session/output_paths.h (the run session checks its log there too); the
// CLI's commands use them under their app:: names.

#include <string>

#include "session/output_paths.h"

namespace ipamacs::app {

using session::check_outputs;
using session::NamedPath;

/// Throws std::runtime_error naming the path (cannot open, write failed, cannot replace).
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace ipamacs::app
