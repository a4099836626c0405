// The motor fit's rig-file writer: what it writes is a rig file that overrides the fitted axis
// and inherits everything else from its base.
#include "identification/motor_rig_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "model/rig_file.h"

namespace ipamacs::identification {
namespace {

model::StageParams truth_params() {
  return model::load_stage_params(IPAMACS_SOURCE_DIR "/data/motor/truth.toml", model::Axis::kX);
}

TEST(MotorRigFile, FittedRigFileIsARigFile) {
  const model::StageParams truth = truth_params();
  MotorFitResult r;
  r.fitted = truth;
  r.fitted.drive.friction.coulomb_nm = 0.7e-3;
  r.fitted.drive.dead_zone.upper_v = 0.41;
  r.fitted.drive.velocity_backlash_rad_s = 1.5;
  const std::string path = testing::TempDir() + "fitted_rig.toml";
  {
    std::ofstream f(path);
    f << r.rig_file(IPAMACS_SOURCE_DIR "/data/rig/reference.toml", model::Axis::kY, {"a.tsv"});
  }
  const model::StageParams y = model::load_stage_params(path, model::Axis::kY);
  EXPECT_EQ(y.drive.friction.coulomb_nm, 0.7e-3);
  EXPECT_EQ(y.drive.dead_zone.upper_v, 0.41);
  EXPECT_EQ(y.drive.velocity_backlash_rad_s, 1.5);
  // Other axes keep the base's values.
  const model::StageParams x = model::load_stage_params(path, model::Axis::kX);
  EXPECT_EQ(x.drive.friction.coulomb_nm, 0.8e-3);
  std::filesystem::remove(path);
}

TEST(MotorRigFile, MotorTableOnlyWhenAMotorValueWasFitted) {
  MotorFitResult r;
  r.fitted = truth_params();
  r.values.push_back({MotorParameter::kViscous, 0, 0, 0, false});
  const std::string friction_only =
      motor_rig_file(r, "base.toml", model::Axis::kX, {"a.tsv", "b.tsv"});
  EXPECT_NE(friction_only.find("#   a.tsv\n#   b.tsv\n"), std::string::npos) << friction_only;
  EXPECT_NE(friction_only.find("[rig]\nbase = \"base.toml\"\n"), std::string::npos);
  EXPECT_NE(friction_only.find("[axes.x.friction]\n"), std::string::npos);
  EXPECT_EQ(friction_only.find("[axes.x.motor]"), std::string::npos);
  r.fitted.drive.resistance_ohm = 12.5;
  r.values.push_back({MotorParameter::kResistance, 0, 0, 0, false});
  const std::string with_motor = r.rig_file("base.toml", model::Axis::kX, {"a.tsv"});
  EXPECT_NE(with_motor.find("[axes.x.motor]\nresistance_ohm = 12.5\n"), std::string::npos)
      << with_motor;
}

}  // namespace
}  // namespace ipamacs::identification
