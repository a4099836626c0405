#pragma once
// Result files of the CLI (rig files, gains, calibrations) are written whole or not at
// all: the text goes to PATH.tmp, which replaces PATH only once it is complete, so a
// failed run never leaves a half-written file behind.

#include <string>

namespace ipamacs::app {

/// Throws std::runtime_error naming the path (cannot open, write failed, cannot replace).
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace ipamacs::app
