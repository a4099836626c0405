// ipamacs — model-based control of micropositioning and force-feedback rigs.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "app/commands.h"
#include "app/exit_status.h"
#include "core/data_dir.h"

int main(int argc, char** argv) {
  CLI::App app{
      "ipamacs: simulate, identify, tune and run the control program of an insect-pad\n"
      "adhesion rig (three leadscrew DC stages, PMD motion card, 2-D force sensor).\n"
      "Run 'ipamacs <command> --help' for the options of a command."};
  app.set_version_flag("--version", std::string("ipamacs ") + IPAMACS_VERSION);
  app.add_flag_callback(
      "--data-dir",
      [] {
        const std::string& root = ipamacs::core::data_root();
        if (root.empty())
          throw CLI::RuntimeError("ipamacs: no data folder found (docs/packaging.md)", 1);
        std::cout << root << "\n";
        throw CLI::Success();
      },
      "Print the folder that holds ipamacs's data/ (rig files, patterns, calibrations; "
      "docs/packaging.md) and exit, e.g. cp \"$(ipamacs --data-dir)/data/rig/reference.toml\" .");
  app.require_subcommand(1);
  ipamacs::app::add_simulate(app);
  ipamacs::app::add_run(app);
  ipamacs::app::add_fit(app);
  ipamacs::app::add_calibrate(app);
  ipamacs::app::add_experiment(app);
  ipamacs::app::add_tune(app);
  ipamacs::app::add_validate(app);
  ipamacs::app::add_rt_check(app);
  ipamacs::app::add_emulate(app);
  ipamacs::app::add_hw_info(app);
  ipamacs::app::add_view(app);
  ipamacs::app::set_command_line(argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {  // a command's own "exit with status N"
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {  // usage errors are status 2; --help, --version 0
    const int status = app.exit(e);
    if (status == 0) return 0;
    const std::string hint = ipamacs::app::did_you_mean(app, argc, argv);
    if (!hint.empty()) std::cerr << "ipamacs: " << hint << "\n";
    return ipamacs::app::kExitUsage;
  } catch (const ipamacs::app::CommandFailure& e) {
    std::cerr << "ipamacs: " << e.what() << "\n";
    return e.status();
  } catch (const std::exception& e) {
    std::cerr << "ipamacs: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
