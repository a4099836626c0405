#pragma once
// Subcommand registration for the ipamacs CLI. Each add_* registers its options
// and a callback on `app`; errors are reported by main() as "ipamacs: message".

#include <CLI/CLI.hpp>

namespace ipamacs::app {

void add_simulate(CLI::App& app);
/// `simulate contact`, registered on the `simulate` subcommand.
void add_contact(CLI::App& simulate);
/// `run` and `check`: the control program.
void add_run(CLI::App& app);
/// `fit arx` (identification).
void add_fit(CLI::App& app);

}  // namespace ipamacs::app
