// The motor fit's rig-file writer: what it writes is a rig file that overrides the fitted axis
// and inherits everything else from its base.
#include "identification/motor_rig_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "model/rig_file.h"
#include "model/rig_table.h"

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
  EXPECT_EQ(with_motor.find("[fit]"), std::string::npos);  // no covariance: no uncertainty
}

// With a covariance the file carries the fit's uncertainty; the back EMF stands for the torque
// constant too (the model ties Km = Ke), so both keys are listed, perfectly correlated.
TEST(MotorRigFile, FitTableCarriesTheUncertainty) {
  MotorFitResult r;
  r.fitted = truth_params();
  r.values.push_back({MotorParameter::kViscous, 0, 1e-6, 2e-8, false});
  r.values.push_back({MotorParameter::kBackEmf, 0, 0.041, 4e-4, false});
  r.covariance_ok = true;
  r.correlation = {1.0, 0.25, 0.25, 1.0};
  const std::string path = testing::TempDir() + "fitted_with_fit.toml";
  std::ofstream(path) << r.rig_file(IPAMACS_SOURCE_DIR "/data/rig/reference.toml", model::Axis::kZ,
                                    {"z.tsv"});
  EXPECT_NO_THROW(model::load_rig_params(path));
  const auto u = model::rig_fit_uncertainty(model::load_rig_toml(path), path);
  ASSERT_TRUE(u);
  EXPECT_EQ(u->keys, (std::vector<std::string>{"axes.z.friction.viscous_nm_s_per_rad",
                                               "axes.z.motor.back_emf_v_s_per_rad",
                                               "axes.z.motor.torque_constant_nm_per_a"}));
  EXPECT_EQ(u->std_errors, (std::vector<double>{2e-8, 4e-4, 4e-4}));
  EXPECT_EQ(u->correlation, (std::vector<double>{1, 0.25, 0.25, 0.25, 1, 1, 0.25, 1, 1}));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ipamacs::identification
