// The backends' lifecycle (hw/interfaces.h): configure → activate → deactivate.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "hw/rig/rig_factory.h"
#include "hw/testing/scripted_rig.h"

namespace ipamacs::hw {
namespace {

using Steps = std::vector<std::string>;

TEST(RigLifecycle, StepsRunInOrderAndEachTransitionOnce) {
  testing::ScriptedRig rig;
  EXPECT_EQ(rig.state(), RigState::kUnconfigured);
  rig.configure();
  EXPECT_EQ(rig.state(), RigState::kInactive);
  rig.configure();  // already configured: nothing to do
  rig.activate(true);
  EXPECT_EQ(rig.state(), RigState::kActive);
  rig.activate(false);  // already active: referencing is not repeated
  rig.deactivate();
  EXPECT_EQ(rig.state(), RigState::kInactive);
  rig.deactivate();
  EXPECT_EQ(rig.lifecycle, (Steps{"configure", "activate reference", "deactivate"}));
  rig.activate(false);  // inactive again: a second run activates again, without configuring
  EXPECT_EQ(rig.lifecycle, (Steps{"configure", "activate reference", "deactivate", "activate"}));
}

TEST(RigLifecycle, ActivateConfiguresFirstAndDeactivateNeedsAnActiveRig) {
  testing::ScriptedRig rig;
  rig.deactivate();  // never activated: nothing to halt
  EXPECT_TRUE(rig.lifecycle.empty());
  rig.activate(false);
  EXPECT_EQ(rig.lifecycle, (Steps{"configure", "activate"}));
}

TEST(RigLifecycle, AFailedActivationLeavesTheRigInactive) {
  testing::ScriptedRig rig;
  rig.configure();
  rig.activate_error = "referencing interrupted";
  EXPECT_THROW(rig.activate(true), std::runtime_error);
  EXPECT_EQ(rig.state(), RigState::kInactive);
  rig.deactivate();  // not active: on_deactivate is not called
  rig.activate(true);
  EXPECT_EQ(rig.lifecycle, (Steps{"configure", "activate reference"}));
}

TEST(RigLifecycle, TheFactoryReturnsConfiguredBackends) {
  const std::string data = IPAMACS_SOURCE_DIR "/data/rig/";
  for (const char* file : {"reference.toml", "loopback.toml"}) {
    const auto rig = make_rig_backend(data + file, 1);
    EXPECT_EQ(rig->state(), RigState::kInactive) << file;
    EXPECT_TRUE(rig->readiness_problems().empty()) << file;
    rig->activate(false);
    EXPECT_EQ(rig->state(), RigState::kActive) << file;
    rig->deactivate();
    EXPECT_EQ(rig->state(), RigState::kInactive) << file;
  }
}

}  // namespace
}  // namespace ipamacs::hw
