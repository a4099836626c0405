// The approach bound (tuning/approach_bound.h) against hand-computed values, and the
// quasi-static contact measurement against the reference wedge's known geometry.
#include "tuning/approach_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "controller/calibration_file.h"
#include "model/rig_file.h"

namespace ipamacs::tuning {
namespace {

const std::string kSource = IPAMACS_SOURCE_DIR;

// k = 10 mN/mm, a = 50 mm/s², L = 20 ms, v_max = 10 mm/s, gap 1 mm, q = 0.98.
ContactGeometry hand() {
  ContactGeometry c;
  c.stiffness_mn_per_mm = 10, c.acceleration_mm_s2 = 50, c.latency_s = 0.02;
  c.velocity_limit_mm_s = 10, c.gap_mm = 1.0;
  return c;
}

// 1 mN, 20 %: the budget is B = 1.2/10 = 0.12 mm, 0.02·v + v²/100 = 0.12 ⇒ v² + 2v − 12 = 0,
// v_safe = √13 − 1 = 2.605551 mm/s. The approach: 1 mm from rest, v²/(2a) = 0.0678890 mm of
// ramp in v/a = 0.0521110 s, then (1 − 0.0678890)/v = 0.3577404 s; the press: 0.098 mm at
// v_b(B − x), ∫ dx/v_b = 0.0602302 s (a 2·10⁶-point midpoint sum); + L: 0.4900817 s.
TEST(ApproachBound, SafeVelocityAndReachMatchHandValues) {
  const ContactGeometry c = hand();
  EXPECT_NEAR(safe_approach_velocity(c, 1.0, 0.2), std::sqrt(13.0) - 1, 1e-12);
  EXPECT_NEAR(fastest_reach_s(c, 1.0, 0.2), 0.4900817, 1e-6);
  // 10 mN, 20 %: budget 1.2 mm, v² + 2v − 120 = 0, v = 10 exactly (= v_max).
  EXPECT_NEAR(safe_approach_velocity(c, 10.0, 0.2), 10.0, 1e-12);
  // 20 mN: v_safe = √241 − 1 > v_max: the approach at v_max (ramp 1 mm in 0.2 s, no cruise),
  // the press first at v_max, then under the curve: 0.4370495 s (midpoint sum).
  EXPECT_NEAR(fastest_reach_s(c, 20.0, 0.2), 0.4370495, 1e-6);
  // No latency, no gap: v_b(d) = √(2ad), so ∫₀^X dx/√(2a(B − x)) = (2/√(2a))·(√B − √(B − X)),
  // B = 0.12, X = 0.098 mm: 0.0396172 s.
  ContactGeometry z = c;
  z.latency_s = 0, z.gap_mm = 0;
  EXPECT_NEAR(safe_approach_velocity(z, 1.0, 0.2), std::sqrt(12.0), 1e-12);
  EXPECT_NEAR(fastest_reach_s(z, 1.0, 0.2),
              2 / std::sqrt(100.0) * (std::sqrt(0.12) - std::sqrt(0.022)), 1e-7);
  // More overshoot allowed, or a larger force, never makes the bound slower.
  EXPECT_LT(fastest_reach_s(c, 1.0, 0.5), fastest_reach_s(c, 1.0, 0.2));
  EXPECT_LT(safe_approach_velocity(c, 0.2, 0.2), safe_approach_velocity(c, 1.0, 0.2));
}

TEST(ApproachBound, RefusesOutOfRangeInput) {
  ContactGeometry c = hand();
  EXPECT_THROW(safe_approach_velocity(c, 0.0, 0.2), std::invalid_argument);
  EXPECT_THROW(safe_approach_velocity(c, 1.0, -0.1), std::invalid_argument);
  c.stiffness_mn_per_mm = 0;
  EXPECT_THROW(fastest_reach_s(c, 1.0, 0.2), std::invalid_argument);
  c = hand(), c.acceleration_mm_s2 = NAN;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = hand(), c.reach_fraction = 1.5;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

// The reference wedge: the surface 7 mm below the tip at X = 0, the plate's beam
// (k_F = 3.30 mN/mm at its 27 mm lever arm, the calibration's) in series with the 500 mN/mm
// contact: k = 1/(1/k_F + 1/500). The quasi-static lowering finds both.
TEST(ApproachBound, MeasuresTheContactOfTheReferenceWedge) {
  const model::RigParams rig = model::parse_rig_params(
      model::protocol_overlay_text(kSource + "/data/rig/reference.toml", "wedge", "wedge",
                                   model::kWedgeEnvironmentToml),
      "overlay");
  const controller::CalibrationFile cal =
      controller::load_calibration_file(kSource + "/data/calibration/reference.calib");
  const double k_f = cal.z->stiffness_mn_per_mm(cal.z->lever_arm_mm(0.0));
  const double k = 1 / (1 / k_f + 1 / rig.environment.contact_stiffness_mn_per_mm);
  const ContactGeometry c = measure_contact(rig);
  EXPECT_NEAR(c.stiffness_mn_per_mm, k, 0.01 * k);
  EXPECT_NEAR(c.gap_mm, 7.0, 0.01);
}

}  // namespace
}  // namespace ipamacs::tuning
