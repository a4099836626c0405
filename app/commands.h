#pragma once
// Subcommand registration for the ipamacs CLI. Each add_* registers its options
// and a callback on `app`; errors are reported by main() as "ipamacs: message".

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "app/cli_checks.h"
#include "core/data_dir.h"

namespace ipamacs::app {

/// A file of the ipamacs data (core/data_dir.h: installed, in the build tree, or
/// $IPAMACS_DATA_DIR), e.g. data_file("data/rig/reference.toml").
inline std::string data_file(const std::string& relative) { return core::data_file(relative); }
/// The command line as given (main() records it): "ipamacs simulate open-loop --axis z …",
/// words with blanks or quotes single-quoted, for the metadata header of what a command writes.
void set_command_line(int argc, const char* const* argv);
const std::string& command_line();

/// The metadata header of a log or result file (docs/file_formats.md#log-metadata): "# key:
/// value" lines — ipamacs and its version, the command line, then `fields` in order (rig,
/// its content digest, axis, seed, …). Deterministic: no time stamp, so a rerun is
/// byte-identical.
std::string metadata_header(const std::vector<std::pair<std::string, std::string>>& fields);
/// FNV-1a 64 of a file's bytes as 16 hex digits ("" when it cannot be read): the rig's digest.
std::string file_digest(const std::string& path);
/// The same digest of a text in memory.
std::string text_digest(const std::string& text);

/// The gates' findings of a fit (identification/fit_gates.h), each printed as "  REFUSED: …",
/// or "  WARNING (--force): …" with `force`. Refused (findings, no --force): throws
/// CommandFailure(kExitPoorFit, "N <summary> (above); nothing written. --force writes it
/// anyway"), so the caller writes its outputs only after this returns.
void enforce_gates(const std::vector<std::string>& findings, bool force,
                   const std::string& summary);
/// The defaults of --rig and --calib: the reference rig and its calibration.
inline std::string default_rig_file() { return data_file("data/rig/reference.toml"); }
inline std::string default_calibration_file() {
  return data_file("data/calibration/reference.calib");
}

void add_simulate(CLI::App& app);
/// `simulate contact`, registered on the `simulate` subcommand.
void add_contact(CLI::App& simulate);
/// `run` and `check`: the control program.
void add_run(CLI::App& app);
/// `fit arx`, `fit motor`, `fit servo`, `fit rig` (identification).
void add_fit(CLI::App& app);
/// `fit motor`, registered on the `fit` subcommand.
void add_fit_motor(CLI::App& fit);
/// `fit rig`, registered on the `fit` subcommand (docs/protocols.md#rig-fit).
void add_fit_rig(CLI::App& fit);
/// `calibrate`: the force-sensor calibration (docs/protocols.md#sensor-calibration).
void add_calibrate(CLI::App& app);
/// `experiment` and its subcommands (`experiment tg-study`, docs/protocols.md#arx).
void add_experiment(CLI::App& app);
/// `tune`: force-PID gains from simulated step responses (docs/protocols.md#tuning).
void add_tune(CLI::App& app);
void add_validate(CLI::App& app);
/// `rt-check`: the control loop's wake-up latency on this machine.
void add_rt_check(CLI::App& app);
/// `emulate gcs`: a PI GCS stage controller in software, the model behind it.
void add_emulate(CLI::App& app);
/// `hw-info`: what the rig file's hardware reports, without moving anything.
void add_hw_info(CLI::App& app);
/// `view`: a finished run, result or experiment folder in the browser (docs/live_view.md).
void add_view(CLI::App& app);

}  // namespace ipamacs::app
