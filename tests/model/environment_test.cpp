#include "model/environment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {
namespace {

// Positions are O(1) mm and every law is a few products of them, so the results
// agree with hand values to a few ulps; 1e-12 leaves room for that and nothing else.
constexpr double kTol = 1e-12;
// tan 5°, computed by hand (not by std::tan) so the wedge geometry is checked independently.
constexpr double kTan5 = 0.08748866352592401;
// |vx| = 1 mm/s is 1000·v_f (v_f = 1e-3 mm/s): tanh(1000) == 1 in double.
constexpr double kFastMmS = 1.0;

TipState tip_at(double x_mm, double z_mm, double vx_mm_s = 0.0, double vz_mm_s = 0.0,
                double normal_force_mn = 0.0) {
  TipState t;
  t.x_mm = x_mm;
  t.z_mm = z_mm;
  t.vx_mm_s = vx_mm_s;
  t.vz_mm_s = vz_mm_s;
  t.normal_force_mn = normal_force_mn;
  return t;
}

void expect_no_contact(const ChannelLaw& law) {
  EXPECT_EQ(law.constant_mn, 0.0);
  EXPECT_EQ(law.stiffness_mn_per_mm, 0.0);
  EXPECT_EQ(law.damping_mn_s_per_mm, 0.0);
  EXPECT_EQ(law.added_mass_kg, 0.0);
}

// Force the law gives at the tip coordinate q, at rest.
double force_at(const ChannelLaw& law, double q_mm) {
  return law.constant_mn + law.stiffness_mn_per_mm * (law.rest_mm - q_mm);
}

EnvironmentParams plane_params(double angle_deg) {
  EnvironmentParams p;
  p.kind = EnvironmentKind::kPlane;
  p.surface_z0_mm = -1.0;
  p.wedge_angle_deg = angle_deg;
  p.friction_coefficient = 0.1;
  p.contact_stiffness_mn_per_mm = 500.0;
  p.contact_damping_mn_s_per_mm = 0.5;
  p.friction_velocity_mm_s = 1e-3;
  return p;
}

TEST(EnvironmentFree, NeverInContact) {
  auto env = make_environment(EnvironmentParams{});
  EXPECT_EQ(env->kind(), EnvironmentKind::kFree);
  const ContactLaw law = env->contact_law(tip_at(0.0, -100.0, 5.0, -5.0, 10.0));
  expect_no_contact(law.x);
  expect_no_contact(law.z);
}

TEST(EnvironmentPlane, AboveIsFreeAtAndBelowIsTheContactLaw) {
  auto env = make_environment(plane_params(0.0));
  EXPECT_EQ(env->kind(), EnvironmentKind::kPlane);

  const ContactLaw above = env->contact_law(tip_at(0.0, -0.999));
  expect_no_contact(above.x);
  expect_no_contact(above.z);

  for (const double z : {-1.0, -1.01}) {
    const ContactLaw law = env->contact_law(tip_at(0.0, z));
    EXPECT_EQ(law.z.stiffness_mn_per_mm, 500.0);
    EXPECT_EQ(law.z.rest_mm, -1.0);
    EXPECT_EQ(law.z.damping_mn_s_per_mm, 0.5);
    EXPECT_EQ(law.z.constant_mn, 0.0);
    EXPECT_EQ(law.z.added_mass_kg, 0.0);
  }
  // 10 µm into a 500 mN/mm surface pushes the tip up with 5 mN.
  EXPECT_NEAR(force_at(env->contact_law(tip_at(0.0, -1.01)).z, -1.01), 5.0, kTol);
}

TEST(EnvironmentPlane, WedgeHeightIsZ0PlusXTanAlpha) {
  auto env = make_environment(plane_params(5.0));
  // z_s = -1 + x·tan 5°, by hand.
  const struct {
    double x_mm, z_s_mm;
  } cases[] = {{0.0, -1.0},
               {2.0, -0.825022672948152},
               {-3.0, -1.262465990577772},
               {10.0, -0.1251133647407599}};
  for (const auto& c : cases) {
    const ContactLaw in = env->contact_law(tip_at(c.x_mm, c.z_s_mm - 1e-3));
    EXPECT_NEAR(in.z.rest_mm, c.z_s_mm, kTol) << "x = " << c.x_mm;
    EXPECT_EQ(in.z.stiffness_mn_per_mm, 500.0);
    expect_no_contact(env->contact_law(tip_at(c.x_mm, c.z_s_mm + 1e-6)).z);
  }
  // At a fixed tip height, sliding by Δx changes the penetration by Δx·tan α.
  const double z = -1.2, x1 = 0.5, x2 = -1.5;
  const double f1 = force_at(env->contact_law(tip_at(x1, z)).z, z);
  const double f2 = force_at(env->contact_law(tip_at(x2, z)).z, z);
  EXPECT_NEAR(f1 - f2, 500.0 * (x1 - x2) * kTan5, 1e-9);  // O(100 mN)·ulp
}

TEST(EnvironmentPlane, FrictionOpposesSlidingWithMagnitudeMuTimesLoad) {
  auto env = make_environment(plane_params(0.0));
  const double f_n = 5.0, z = -1.01;
  const double mu_fn = 0.1 * f_n;
  EXPECT_NEAR(env->contact_law(tip_at(0.0, z, kFastMmS, 0.0, f_n)).x.constant_mn, -mu_fn, kTol);
  EXPECT_NEAR(env->contact_law(tip_at(0.0, z, -kFastMmS, 0.0, f_n)).x.constant_mn, mu_fn, kTol);
  // Sticking (|vx| < v_f = 1e-3 mm/s): no constant, a damping µ·N/v_f that the beam
  // integrates implicitly, i.e. F = −(µ·N/v_f)·v up to the Coulomb limit.
  const ContactLaw stick = env->contact_law(tip_at(0.0, z, 0.0, 0.0, f_n));
  EXPECT_EQ(stick.x.constant_mn, 0.0);
  EXPECT_NEAR(stick.x.damping_mn_s_per_mm, mu_fn / 1e-3, 1e-9);
  const ContactLaw slow = env->contact_law(tip_at(0.0, z, 0.5e-3, 0.0, f_n));
  EXPECT_NEAR(slow.x.damping_mn_s_per_mm * 0.5e-3, 0.5 * mu_fn, 1e-12);
  // From |vx| = v_f on: the Coulomb force µ·N, no damping.
  const ContactLaw slide = env->contact_law(tip_at(0.0, z, 1e-3, 0.0, f_n));
  EXPECT_NEAR(slide.x.constant_mn, -mu_fn, kTol);
  EXPECT_EQ(slide.x.damping_mn_s_per_mm, 0.0);
  // A tip pulling on the surface (F_n < 0) has no friction.
  EXPECT_EQ(env->contact_law(tip_at(0.0, z, kFastMmS, 0.0, -2.0)).x.constant_mn, 0.0);
  // The lateral channel is a force, not a spring.
  const ContactLaw law = env->contact_law(tip_at(0.0, z, kFastMmS, 0.0, f_n));
  EXPECT_EQ(law.x.stiffness_mn_per_mm, 0.0);
  EXPECT_EQ(law.x.added_mass_kg, 0.0);
  // No friction out of contact.
  expect_no_contact(env->contact_law(tip_at(0.0, 0.0, kFastMmS, 0.0, f_n)).x);
}

TEST(EnvironmentPlane, WedgeNormalReactionPushesDownSlope) {
  auto env = make_environment(plane_params(5.0));
  const double f_n = 5.0, z = -1.01;
  // At rest only the normal's lateral component: −F_n·tan α.
  EXPECT_NEAR(env->contact_law(tip_at(0.0, z, 0.0, 0.0, f_n)).x.constant_mn, -f_n * kTan5, kTol);
  // Sliding up the slope adds friction to it, sliding down subtracts it.
  EXPECT_NEAR(env->contact_law(tip_at(0.0, z, kFastMmS, 0.0, f_n)).x.constant_mn,
              -f_n * (kTan5 + 0.1), kTol);
  EXPECT_NEAR(env->contact_law(tip_at(0.0, z, -kFastMmS, 0.0, f_n)).x.constant_mn,
              -f_n * (kTan5 - 0.1), kTol);
}

EnvironmentParams weight_params() {
  EnvironmentParams p;
  p.kind = EnvironmentKind::kWeight;
  p.weight_mass_mg = 100.0;
  p.weight_pickup_z_mm = 0.5;
  p.gravity_m_s2 = 9.81;
  p.contact_stiffness_mn_per_mm = 500.0;
  p.contact_damping_mn_s_per_mm = 0.5;
  return p;
}

// 100 mg · 9.81 m/s² = 0.981 mN; the wire tension reaches it at 0.5 + 0.981/500 mm.
constexpr double kWeightMn = 0.981;
constexpr double kWeightKg = 1e-4;
constexpr double kLiftZMm = 0.501962;
constexpr double kHysteresisMm = 1e-3;

TEST(EnvironmentWeight, SlackThenTautThenCarried) {
  auto env = make_environment(weight_params());
  EXPECT_EQ(env->kind(), EnvironmentKind::kWeight);

  // Below the pick-up height the rod carries the weight.
  const ContactLaw slack = env->contact_law(tip_at(0.0, 0.499));
  expect_no_contact(slack.x);
  expect_no_contact(slack.z);

  // Taut wire, weight still on the rod: a stiff spring pulling down from the pick-up height.
  const ContactLaw taut = env->contact_law(tip_at(0.0, 0.501));
  EXPECT_EQ(taut.z.stiffness_mn_per_mm, 500.0);
  EXPECT_EQ(taut.z.rest_mm, 0.5);
  EXPECT_EQ(taut.z.damping_mn_s_per_mm, 0.5);
  EXPECT_EQ(taut.z.added_mass_kg, 0.0);
  EXPECT_NEAR(force_at(taut.z, 0.501), -0.5, kTol);
  // The tension reaches m·g exactly at the lift-off height: the force is continuous there.
  EXPECT_NEAR(force_at(taut.z, kLiftZMm), -kWeightMn, kTol);

  // Lifted: the tip carries −m·g and the mass.
  for (const double z : {kLiftZMm + 1e-9, 0.6, 3.0}) {  // 1 nm: clear of the rounded threshold
    const ContactLaw carried = env->contact_law(tip_at(0.0, z));
    EXPECT_NEAR(carried.z.constant_mn, -kWeightMn, kTol) << "z = " << z;
    EXPECT_EQ(carried.z.stiffness_mn_per_mm, 0.0);
    EXPECT_NEAR(carried.z.added_mass_kg, kWeightKg, 1e-18);
    expect_no_contact(carried.x);
  }
}

TEST(EnvironmentWeight, HysteresisHoldsThenLoweringReleases) {
  auto env = make_environment(weight_params());
  const double z_hover = kLiftZMm - 0.5 * kHysteresisMm;

  // Rising to the hover height (never lifted): not carried yet.
  env->update(tip_at(0.0, z_hover), 1e-3);
  EXPECT_EQ(env->contact_law(tip_at(0.0, z_hover)).z.added_mass_kg, 0.0);

  // Lifted, then sinking by less than the hysteresis: still carried; the force follows the
  // wire (continuous), only the mass is held.
  env->update(tip_at(0.0, 0.6), 1e-3);
  env->update(tip_at(0.0, z_hover), 1e-3);
  const ContactLaw hover = env->contact_law(tip_at(0.0, z_hover));
  EXPECT_NEAR(hover.z.added_mass_kg, kWeightKg, 1e-18);
  EXPECT_NEAR(force_at(hover.z, z_hover), -kWeightMn + 500.0 * 0.5 * kHysteresisMm, 1e-9);

  // Sinking past the hysteresis sets the weight down.
  const double z_down = kLiftZMm - 1.5 * kHysteresisMm;
  env->update(tip_at(0.0, z_down), 1e-3);
  EXPECT_EQ(env->contact_law(tip_at(0.0, z_down)).z.added_mass_kg, 0.0);
  // Rising to the hover height again does not pick it up...
  env->update(tip_at(0.0, z_hover), 1e-3);
  EXPECT_EQ(env->contact_law(tip_at(0.0, z_hover)).z.added_mass_kg, 0.0);

  // ...and lowering below the pick-up height releases the wire entirely.
  env->update(tip_at(0.0, 0.6), 1e-3);
  env->update(tip_at(0.0, 0.4), 1e-3);
  expect_no_contact(env->contact_law(tip_at(0.0, 0.4)).z);
}

TEST(EnvironmentProbe, FrictionlessRigidContact) {
  EnvironmentParams p;
  p.kind = EnvironmentKind::kProbe;
  p.probe_z_mm = -2.0;
  p.friction_coefficient = 0.5;  // ignored: the probe is frictionless
  auto env = make_environment(p);
  EXPECT_EQ(env->kind(), EnvironmentKind::kProbe);

  expect_no_contact(env->contact_law(tip_at(3.0, -1.999)).z);
  for (const double x : {-3.0, 0.0, 4.0}) {  // flat: the rest height does not depend on x
    const ContactLaw law = env->contact_law(tip_at(x, -2.1, kFastMmS, 0.0, 20.0));
    EXPECT_EQ(law.z.stiffness_mn_per_mm, p.contact_stiffness_mn_per_mm);
    EXPECT_EQ(law.z.rest_mm, -2.0);
    EXPECT_EQ(law.z.damping_mn_s_per_mm, p.contact_damping_mn_s_per_mm);
    expect_no_contact(law.x);
  }
}

EnvironmentParams pad_params() {
  EnvironmentParams p;
  p.kind = EnvironmentKind::kPad;
  p.pad_z_mm = -1.0;
  p.pad_stiffness_mn_per_mm = 50.0;
  p.pad_adhesion_per_load = 0.5;
  p.pad_adhesion_time_constant_s = 10.0;
  p.pad_friction_coefficient = 1.0;
  p.pad_reference_velocity_mm_s = 0.5;
  p.friction_velocity_mm_s = 1e-3;
  return p;
}

// Pressed 0.1 mm into a 50 mN/mm pad: peak load 5 mN, A∞ = 0.5·5 = 2.5 mN.
constexpr double kPressZMm = -1.1;
constexpr double kDtS = 0.5;  // exact in binary, so t_c = N·dt exactly

// With µ_pad = 1, F_n = 0 and vx ≫ v_f the lateral force is −A: read A through it.
double capacity_mn(const Environment& env, double z_mm, double vz_mm_s = 0.0) {
  return -env.contact_law(tip_at(0.0, z_mm, kFastMmS, vz_mm_s, 0.0)).x.constant_mn;
}

void hold_pressed(Environment& env, int intervals) {
  for (int i = 0; i < intervals; ++i) env.update(tip_at(0.0, kPressZMm), kDtS);
}

TEST(EnvironmentPad, PressingIsTheSpringLaw) {
  auto env = make_environment(pad_params());
  EXPECT_EQ(env->kind(), EnvironmentKind::kPad);
  expect_no_contact(env->contact_law(tip_at(0.0, -0.999)).z);
  const ContactLaw law = env->contact_law(tip_at(0.0, kPressZMm));
  EXPECT_EQ(law.z.stiffness_mn_per_mm, 50.0);
  EXPECT_EQ(law.z.rest_mm, -1.0);
  EXPECT_NEAR(force_at(law.z, kPressZMm), 5.0, kTol);
  // No adhesion before any contact time.
  EXPECT_EQ(capacity_mn(*env, kPressZMm), 0.0);
}

TEST(EnvironmentPad, AdhesionGrowsWithContactTime) {
  auto env = make_environment(pad_params());
  // A = 2.5·(1 − exp(−t/10 s)), by hand.
  hold_pressed(*env, 10);  // t = 5 s
  EXPECT_NEAR(capacity_mn(*env, kPressZMm), 0.9836733507184165, kTol);
  hold_pressed(*env, 10);  // t = 10 s
  EXPECT_NEAR(capacity_mn(*env, kPressZMm), 1.5803013970713942, kTol);
  hold_pressed(*env, 40);  // t = 30 s
  EXPECT_NEAR(capacity_mn(*env, kPressZMm), 2.3755323290803399, kTol);
  // Friction carries the load on top: −µ_pad·(F_n + A), opposing vx.
  EXPECT_NEAR(env->contact_law(tip_at(0.0, kPressZMm, -kFastMmS, 0.0, 5.0)).x.constant_mn,
              5.0 + 2.3755323290803399, kTol);
}

TEST(EnvironmentPad, AdhesionShrinksWithPullVelocity) {
  auto env = make_environment(pad_params());
  hold_pressed(*env, 20);  // t = 10 s, A = 1.5803013970713942 mN at rest
  const double a0 = 1.5803013970713942;
  EXPECT_NEAR(capacity_mn(*env, kPressZMm, 0.5), a0 / 2.0, kTol);  // v = v_ref
  EXPECT_NEAR(capacity_mn(*env, kPressZMm, 1.5), a0 / 4.0, kTol);  // v = 3·v_ref
  EXPECT_NEAR(capacity_mn(*env, kPressZMm, -0.5), a0, kTol);       // pressing: no effect
  // Stretched to 1 mN tension: held when pulled slowly, torn off when pulled at v_ref.
  const double z_stretch = -1.0 + 1.0 / 50.0;
  EXPECT_EQ(env->contact_law(tip_at(0.0, z_stretch, 0.0, 0.0)).z.stiffness_mn_per_mm, 50.0);
  expect_no_contact(env->contact_law(tip_at(0.0, z_stretch, 0.0, 0.5)).z);
}

TEST(EnvironmentPad, StretchesAdhesivelyThenDetachesAndResets) {
  auto env = make_environment(pad_params());
  hold_pressed(*env, 20);  // t = 10 s, A = 1.5803013970713942 mN

  // Retracted 30 µm above the surface: 1.5 mN tension < A, so the pad pulls the tip down.
  const double z_held = -0.97;
  const ContactLaw held = env->contact_law(tip_at(0.0, z_held));
  EXPECT_EQ(held.z.stiffness_mn_per_mm, 50.0);
  EXPECT_NEAR(force_at(held.z, z_held), -1.5, 1e-12);
  env->update(tip_at(0.0, z_held), kDtS);  // t = 10.5 s: A = 2.5·(1 − e^−1.05) = 1.6251 mN

  // 40 µm: 2 mN tension > A: detached, no force.
  const double z_torn = -0.96;
  expect_no_contact(env->contact_law(tip_at(0.0, z_torn)).z);
  env->update(tip_at(0.0, z_torn), kDtS);
  // Back just above the surface (50 µN tension): still free, the pad does not re-grip.
  expect_no_contact(env->contact_law(tip_at(0.0, -0.999)).z);
  env->update(tip_at(0.0, -0.999), kDtS);

  // Pressing again, half as deep, starts from zero contact time and peak load: after 0.5 s
  // A = 0.5·2.5 mN·(1 − e^−0.05), not the 5 mN peak of before.
  const double z_shallow = -1.05;
  EXPECT_EQ(capacity_mn(*env, z_shallow), 0.0);
  env->update(tip_at(0.0, z_shallow), kDtS);
  EXPECT_NEAR(capacity_mn(*env, z_shallow), 0.06096321937410748, kTol);
}

TEST(EnvironmentKinds, NamesRoundTrip) {
  for (const EnvironmentKind k :
       {EnvironmentKind::kFree, EnvironmentKind::kPlane, EnvironmentKind::kWeight,
        EnvironmentKind::kProbe, EnvironmentKind::kPad}) {
    EXPECT_EQ(parse_environment_kind(environment_kind_name(k)), k);
  }
  EXPECT_STREQ(environment_kind_name(EnvironmentKind::kWeight), "weight");
  EXPECT_EQ(parse_environment_kind("wedge"), EnvironmentKind::kPlane);
  EXPECT_EQ(parse_environment_kind("plane"), EnvironmentKind::kPlane);
}

TEST(EnvironmentKinds, UnknownNameListsTheAcceptedOnes) {
  try {
    parse_environment_kind("Wedge");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'Wedge'"), std::string::npos) << msg;
    for (const char* name : {"free", "plane", "wedge", "weight", "probe", "pad"}) {
      EXPECT_NE(msg.find(name), std::string::npos) << name << " missing from: " << msg;
    }
  }
}

// validate() throws std::invalid_argument whose message names `field`.
void expect_rejected(const EnvironmentParams& p, const std::string& field) {
  try {
    p.validate();
    ADD_FAILURE() << "accepted bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_environment(p), std::invalid_argument);
}

TEST(EnvironmentParamsValidate, DefaultsOfEveryKindAreValid) {
  for (const EnvironmentKind k :
       {EnvironmentKind::kFree, EnvironmentKind::kPlane, EnvironmentKind::kWeight,
        EnvironmentKind::kProbe, EnvironmentKind::kPad}) {
    EnvironmentParams p;
    p.kind = k;
    EXPECT_NO_THROW(p.validate()) << environment_kind_name(k);
    EXPECT_EQ(make_environment(p)->kind(), k);
  }
}

TEST(EnvironmentParamsValidate, RejectsBadPlane) {
  EnvironmentParams p = plane_params(5.0);
  p.contact_stiffness_mn_per_mm = -1.0;
  expect_rejected(p, "contact_stiffness_mn_per_mm");

  p = plane_params(5.0);
  p.friction_coefficient = -0.1;
  expect_rejected(p, "friction_coefficient");

  for (const double bad : {45.0, -45.0, 60.0, std::nan("")}) {
    expect_rejected(plane_params(bad), "wedge_angle_deg");
  }
  EXPECT_NO_THROW(plane_params(44.9).validate());
  EXPECT_NO_THROW(plane_params(-44.9).validate());

  p = plane_params(5.0);
  p.friction_velocity_mm_s = 0.0;
  expect_rejected(p, "friction_velocity_mm_s");
  p = plane_params(5.0);
  p.contact_damping_mn_s_per_mm = -0.5;
  expect_rejected(p, "contact_damping_mn_s_per_mm");
}

TEST(EnvironmentParamsValidate, RejectsBadWeightProbeAndPad) {
  for (const double bad : {0.0, -5.0}) {
    EnvironmentParams p = weight_params();
    p.weight_mass_mg = bad;
    expect_rejected(p, "weight_mass_mg");
  }
  // Only the chosen kind's fields are checked: a free environment ignores the weight.
  EnvironmentParams free_params;
  free_params.weight_mass_mg = 0.0;
  EXPECT_NO_THROW(free_params.validate());

  EnvironmentParams probe;
  probe.kind = EnvironmentKind::kProbe;
  probe.contact_stiffness_mn_per_mm = -500.0;
  expect_rejected(probe, "contact_stiffness_mn_per_mm");

  EnvironmentParams pad = pad_params();
  pad.pad_stiffness_mn_per_mm = -50.0;
  expect_rejected(pad, "pad_stiffness_mn_per_mm");
  pad = pad_params();
  pad.pad_friction_coefficient = -1.0;
  expect_rejected(pad, "pad_friction_coefficient");
  pad = pad_params();
  pad.pad_adhesion_time_constant_s = 0.0;
  expect_rejected(pad, "pad_adhesion_time_constant_s");
}

}  // namespace
}  // namespace ipamacs::model
