// The rig factory: the rig file read once and handed to each part, backends by name.
#include "hw/rig/rig_factory.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "hw/rig/hardware_config.h"
#include "hw/sim/sim_rig.h"
#include "hw/testing/scripted_rig.h"
#include "model/rig_toml.h"

namespace ipamacs::hw {
namespace {

const std::string kData = IPAMACS_SOURCE_DIR "/data";

std::string write_rig(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(RigFile, IsReadOnceAndEachPartTakesItsSectionFromTheTable) {
  const std::string path =
      write_rig("read_once.toml", "[rig]\nbase = \"" + kData +
                                      "/rig/reference.toml\"\n[daq]\nbackend = \"comedi\"\n"
                                      "device = \"double:ni-6035e\"\n[daq.force.x]\nchannel = 3\n");
  const model::RigFile rig = model::load_rig_file(path);
  EXPECT_EQ(rig.params.stages[0].max_velocity_mm_s,
            model::load_rig_params(path).stages[0].max_velocity_mm_s);
  std::remove(path.c_str());  // what follows must not read the file again
  const HardwareConfig hw = hardware_config_from(rig);
  EXPECT_EQ(hw.daq.backend, DaqBackend::kComedi);
  EXPECT_EQ(hw.daq.force.device, "double:ni-6035e");
  EXPECT_EQ(hw.daq.force.channels[0].channel, 3u);
  // Positions still name the file (and the base file for what it gave): the table was moved,
  // never copied.
  EXPECT_EQ(hw.daq.where, path + ":3:1: ");
}

TEST(RigFile, TheModelPartIsCheckedFirstWithTheSameMessages) {
  const std::string path = write_rig("bad_model.toml", "[screw]\nmass_kg = -0.1\n");
  std::string from_file, from_params;
  try {
    model::load_rig_file(path);
  } catch (const model::RigFileError& e) {
    from_file = e.what();
  }
  try {
    model::load_rig_params(path);
  } catch (const model::RigFileError& e) {
    from_params = e.what();
  }
  EXPECT_EQ(from_file, path + ":2:11: [screw] mass_kg = -0.1: expected a mass >= 0 kg");
  EXPECT_EQ(from_file, from_params);
}

TEST(RigBackendRegistry, AnUnknownNameIsLocatedAndListsTheRegisteredNames) {
  const std::string path =
      write_rig("unknown_backend.toml",
                "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\nbackend = \"gcs\"\n");
  try {
    make_rig_backend(path);
    FAIL() << "an unregistered [rig] backend must be refused";
  } catch (const model::RigFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              path +
                  ":3:11: [rig] backend = \"gcs\" is not known (expected \"sim\" or "
                  "\"loopback\"; hardware is chosen per part: [axes.<x|y|z>] backend = "
                  "\"gcs\")");
  }
  EXPECT_EQ(builtin_rig_backends().names(), (std::vector<std::string>{"sim", "loopback"}));
}

TEST(RigBackendRegistry, ABackendRegisteredByNameIsSelectedByTheRigFile) {
  RigBackendRegistry backends = builtin_rig_backends();
  int made = 0;
  backends.add("scripted", [&made](const RigBackendRequest& r) -> std::unique_ptr<RigBackend> {
    ++made;
    EXPECT_EQ(r.params.seed, 7u);  // the caller's seed, applied before the factory
    return std::make_unique<testing::ScriptedRig>();
  });
  EXPECT_THROW(backends.add("sim", nullptr), std::invalid_argument);
  EXPECT_THROW(backends.add("", nullptr), std::invalid_argument);
  const std::string path =
      write_rig("scripted.toml",
                "[rig]\nbase = \"" + kData + "/rig/reference.toml\"\nbackend = \"scripted\"\n");
  const auto rig = make_rig_backend(path, 7, backends);
  EXPECT_EQ(made, 1);
  EXPECT_STREQ(rig->name(), testing::ScriptedRig().name());
  // The built-in registry is untouched, and its message lists what it holds.
  try {
    make_rig_backend(path);
    FAIL();
  } catch (const model::RigFileError& e) {
    EXPECT_NE(std::string(e.what()).find("(expected \"sim\" or \"loopback\";"), std::string::npos)
        << e.what();
  }
  const std::string wedge = kData + "/rig/wedge.toml";  // no backend key: "sim"
  EXPECT_STREQ(make_rig_backend(wedge, std::nullopt, backends)->name(), "simulated rig");
}

}  // namespace
}  // namespace ipamacs::hw
