// ipamacs hw-info --rig FILE: what the rig file's hardware is, as the devices report it
// (identification, axes, stage names, travel limits, servo and reference state), without
// moving anything.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "hw/rig/rig_factory.h"

namespace ipamacs::app {

void add_hw_info(CLI::App& app) {
  auto rig = std::make_shared<std::string>(default_rig_file());
  auto* cmd = app.add_subcommand(
      "hw-info",
      "Print what the rig file's hardware is: each controller's *IDN? and axes, per axis its\n"
      "stage, travel limits (controller and rig file), servo and reference state and position;\n"
      "then whether the rig is ready for `ipamacs run`. Queries only: nothing moves.\n"
      "Example: ipamacs hw-info --rig data/rig/gcs_emulator.toml");
  cmd->add_option("--rig", *rig, "Rig description file (TOML)")->capture_default_str();
  cmd->callback([rig]() {
    auto backend = hw::make_rig_backend(*rig);
    for (const std::string& n : backend->notices()) std::printf("note: %s\n", n.c_str());
    std::printf("%s", backend->describe().c_str());
    const std::vector<std::string> problems = backend->readiness_problems();
    if (problems.empty()) {
      std::printf("ready: yes\n");
      return;
    }
    std::printf("ready: no\n");
    for (const std::string& p : problems) std::printf("  %s\n", p.c_str());
    std::printf("  (`ipamacs run --reference` switches the servos on and references first)\n");
  });
}

}  // namespace ipamacs::app
