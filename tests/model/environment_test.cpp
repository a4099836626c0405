#include "model/environment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/force_sensor.h"
#include "model/rig.h"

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

// ---- contact layer in series (docs/model.md#contact-layer) ----------------------------------

constexpr double kCycleS = 409.6e-6;  // the rig's servo cycle: the interval each law is held

EnvironmentParams layered(EnvironmentParams p, double k_l, double c_l) {
  p.layer.enabled = true;
  p.layer.stiffness_mn_per_mm = k_l;
  p.layer.damping_mn_s_per_mm = c_l;
  return p;
}

TEST(ContactLayer, TwoSpringsAreTheSeriesSpring) {
  // 500 and 3 mN/mm in series: 1500/503 mN/mm, by hand.
  ContactLayer layer({500.0, 0.0}, {3.0, 0.0}, kCycleS);
  EXPECT_EQ(layer.time_constant_s(), 0.0);
  const ChannelLaw law = layer.law(-1.0);
  EXPECT_NEAR(law.stiffness_mn_per_mm, 2.982107355864811, 1e-15);
  EXPECT_EQ(law.damping_mn_s_per_mm, 0.0);
  EXPECT_EQ(law.constant_mn, 0.0);
  EXPECT_EQ(law.rest_mm, -1.0);
  // The layer takes k_s/K of the penetration at once: 0.1 mm · 500/503.
  layer.advance_in_contact(0.0, 0.1, kCycleS);
  EXPECT_NEAR(layer.compression_mm(), 0.09940357852882704, 1e-15);
  layer.relax_free(kCycleS);  // undamped: springs back at once
  EXPECT_EQ(layer.compression_mm(), 0.0);
}

TEST(ContactLayer, RejectsBadElements) {
  EXPECT_THROW(ContactLayer({0.0, 0.0}, {3.0, 0.0}, kCycleS), std::invalid_argument);
  EXPECT_THROW(ContactLayer({500.0, -1.0}, {3.0, 0.0}, kCycleS), std::invalid_argument);
  EXPECT_THROW(ContactLayer({500.0, 0.0}, {std::nan(""), 0.0}, kCycleS), std::invalid_argument);
  EXPECT_THROW(ContactLayer({500.0, 0.0}, {3.0, 0.0}, -1.0), std::invalid_argument);
  EnvironmentParams p = layered(plane_params(0.0), 0.0, 0.0);
  expect_rejected(p, "contact_layer stiffness_mn_per_mm");
  p = layered(plane_params(0.0), 3.0, -0.1);
  expect_rejected(p, "contact_layer damping_mn_s_per_mm");
}

// After a step in penetration held still, the layer's compression relaxes to k_s·d/K with
// τ = (c_s + c_l)/(k_s + k_l), and the force to the series spring's k_s·k_l/K·d — on every kind
// the layer applies to. The update is the exact exponential, so τ comes back to rounding
// (ln of a ratio of O(1e-3 mm) differences: 1e-9 relative).
TEST(ContactLayer, StepInPenetrationRelaxesWithTheSeriesTimeConstant) {
  struct Case {
    const char* name;
    EnvironmentParams p;
    double rest_mm, k_s, c_s;
  };
  EnvironmentParams probe;
  probe.kind = EnvironmentKind::kProbe;
  probe.probe_z_mm = -1.0;
  const Case cases[] = {
      {"plane", plane_params(0.0), -1.0, 500.0, 0.5},
      {"probe", probe, -1.0, 500.0, 0.5},
      {"pad", pad_params(), -1.0, 50.0, 0.5},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const double k_l = 3.0, c_l = 0.3, d = 0.01;
    auto env = make_environment(layered(c.p, k_l, c_l), kCycleS);
    const double k = c.k_s + k_l, tau = (c.c_s + c_l) / k;  // 0.8/503 s on the plane
    const double z = c.rest_mm - d;
    env->update(tip_at(0.0, c.rest_mm + 0.01), kCycleS);  // above: no contact
    env->update(tip_at(0.0, z), kCycleS);                 // the step: contact from here on
    EXPECT_EQ(env->layer_compression_mm(), 0.0);
    const double d_l_end = c.k_s * d / k;
    std::vector<double> gap;
    const int steps = static_cast<int>(40.0 * tau / kCycleS);  // e^−40: settled to rounding
    for (int n = 0; n < steps; ++n) {
      env->update(tip_at(0.0, z), kCycleS);
      gap.push_back(d_l_end - env->layer_compression_mm());
    }
    for (std::size_t n = 1; n < 6; ++n) {
      EXPECT_NEAR(-kCycleS / std::log(gap[n] / gap[n - 1]), tau, 1e-9 * tau) << n;
    }
    EXPECT_NEAR(env->layer_compression_mm(), d_l_end, 1e-12);
    EXPECT_NEAR(force_at(env->contact_law(tip_at(0.0, z)).z, z), c.k_s * k_l / k * d, 1e-12);
  }
}

// The continuous model's dynamic stiffness: two Kelvin–Voigt elements in series,
// Z(ω) = Z_s·Z_l/(Z_s + Z_l), Z = k + iω·c. Fed a sine penetration d₀ + a·sin ωt at the rig's
// interval, each interval's mean force (the law evaluated on the interval's motion) must be
// that of the steady state. The update is exact for d linear over an interval; a sine departs
// from its chords by ≤ a·(ωh)²/8, so the force by ≤ |Z|·a·(ωh)²/8 (2e-3·|Z|·a at 50 Hz).
TEST(ContactLayer, SineResponseIsTheSeriesDynamicStiffness) {
  using C = std::complex<double>;
  const double k_s = 500.0, c_s = 0.5, f_hz = 50.0, d0 = 0.02, a = 0.01;
  const double w = 2.0 * M_PI * f_hz, h = kCycleS;
  for (const double k_l : {0.3, 3.0, 50.0}) {
    for (const double c_l : {0.0, 0.05, 0.5}) {
      SCOPED_TRACE("k_l " + std::to_string(k_l) + " c_l " + std::to_string(c_l));
      auto env = make_environment(layered(plane_params(0.0), k_l, c_l), h);
      const C z_s(k_s, w * c_s), z_l(k_l, w * c_l);
      const C z = z_s * z_l / (z_s + z_l);
      const double k_eq = k_s * k_l / (k_s + k_l);
      auto depth = [&](double t) { return d0 + a * std::sin(w * t); };
      const double rest = -1.0;
      double worst = 0.0;
      env->update(tip_at(0.0, rest - depth(0.0)), h);
      for (int n = 0; n < 5000; ++n) {
        const double t0 = n * h, t1 = (n + 1) * h;
        const double q0 = rest - depth(t0), q1 = rest - depth(t1);
        const ChannelLaw law = env->contact_law(tip_at(0.0, q0)).z;
        const double mean_f = law.constant_mn +
                              law.stiffness_mn_per_mm * (law.rest_mm - 0.5 * (q0 + q1)) -
                              law.damping_mn_s_per_mm * (q1 - q0) / h;
        env->update(tip_at(0.0, q1), h);
        if (t0 < 0.5) continue;  // τ ≤ 2 ms: long settled
        const C e = (std::exp(C(0, w * t1)) - std::exp(C(0, w * t0))) / C(0, w * h);
        const double exact = k_eq * d0 + std::imag(z * a * e);
        worst = std::max(worst, std::fabs(mean_f - exact));
      }
      EXPECT_LE(worst, std::abs(z) * a * (w * h) * (w * h) / 8.0);
    }
  }
}

RigParams pressing_rig(const EnvironmentParams& env) {
  RigParams p = default_rig_params();
  p.sensor.noise_enabled = false;
  p.environment = env;
  return p;
}

// Through the whole rig: Z lowers the carriage 0.2 mm and then 0.4 mm below first contact on a
// flat plane; in static equilibrium the beam's force over the tip's penetration is the
// series stiffness k_s·k_l/K. Stable for a layer of 0.3–50 mN/mm on a 500 mN/mm surface with
// dampings 0–0.5 mN·s/mm at the rig's steps. The carriage is held by its servo within a count
// (1/8000 mm); the beam and the chain settle within ζ and τ to rounding: 1e-6 relative.
TEST(ContactLayer, PressingOnAPlaneThroughTheRigGivesTheSeriesStiffness) {
  for (const double k_l : {0.3, 3.0, 50.0}) {
    for (const double c_s : {0.0, 0.5}) {
      for (const double c_l : {0.0, 0.05, 0.5}) {
        SCOPED_TRACE("k_l " + std::to_string(k_l) + " c_s " + std::to_string(c_s) + " c_l " +
                     std::to_string(c_l));
        EnvironmentParams e = layered(plane_params(0.0), k_l, c_l);
        e.surface_z0_mm = -0.1;
        e.contact_damping_mn_s_per_mm = c_s;
        Rig rig(pressing_rig(e));
        const double k_eq = 500.0 * k_l / (500.0 + k_l);
        for (const double depth : {0.2, 0.4}) {
          rig.move_to(Axis::kZ, -0.1 - depth, 0.5, 100, 100);
          rig.advance_to(rig.time_s() + 3.0);
          double f_min = 1e9, f_max = -1e9;
          const double t_end = rig.time_s() + 0.2;
          while (rig.time_s() < t_end) {
            rig.advance_to(rig.time_s() + 1e-3);
            f_min = std::min(f_min, -rig.true_force_z_mn());
            f_max = std::max(f_max, -rig.true_force_z_mn());
          }
          const TipState tip = rig.tip();
          const double f = -rig.true_force_z_mn();
          const double pen = -0.1 - tip.z_mm;
          EXPECT_NEAR(f / pen, k_eq, 1e-6 * k_eq);
          EXPECT_LT(f_max - f_min, 1e-6 * f);  // settled, not ringing
        }
      }
    }
  }
}

// Sliding up the wedge at v with Z held, the penetration grows at v·tan α; the beam and the chain
// share it, so the normal force grows at v·tan α·k_chain, 1/k_chain = 1/k_F + 1/k_s + 1/k_l (a
// layer of ~k_F halves the rigid rate). 3 % as the rigid-surface rig test: Z is held within two
// counts while the force builds up.
TEST(ContactLayer, SlidingUpTheWedgeLoadsTheSeriesChain) {
  for (const double c_l : {0.0, 0.1}) {
    SCOPED_TRACE("c_l " + std::to_string(c_l));
    EnvironmentParams e = layered(plane_params(5.0), 3.0, c_l);
    e.surface_z0_mm = -0.1;
    const RigParams p = pressing_rig(e);
    Rig rig(p);
    rig.move_to(Axis::kZ, -0.5, 0.5, 100, 100);
    rig.advance_to(2.0);
    const double v = 0.5;
    rig.set_velocity(Axis::kX, v, 100, 100);
    rig.advance_to(2.5);
    const double f0 = -rig.true_force_z_mn(), t0 = rig.time_s();
    rig.advance_to(3.5);
    const double rate = (-rig.true_force_z_mn() - f0) / (rig.time_s() - t0);
    const ChannelCalibration& cal = p.sensor.z.calibration;
    const double k_f = cal.stiffness_mn_per_mm(cal.lever_arm_mm(0.0));
    const double k_chain = 1.0 / (1.0 / k_f + 1.0 / 500.0 + 1.0 / 3.0);
    const double expected = v * std::tan(5.0 * M_PI / 180.0) * k_chain;
    EXPECT_NEAR(rate, expected, 0.03 * expected);
  }
}

// ---- stick–slip (docs/model.md#stick-slip) -------------------------------------------------

TEST(EnvironmentPlane, StickingHoldsUpToStaticFrictionAndSlidesAtKinetic) {
  EnvironmentParams p = plane_params(0.0);
  p.static_friction_coefficient = 0.15;
  auto env = make_environment(p);
  const double f_n = 5.0, z = -1.01;
  // Sticking: the damping µ_s·N/v_f = 0.15·5/1e-3 = 750 mN·s/mm, up to 0.75 mN just below v_f.
  const ContactLaw stick = env->contact_law(tip_at(0.0, z, 0.0, 0.0, f_n));
  EXPECT_EQ(stick.x.constant_mn, 0.0);
  EXPECT_NEAR(stick.x.damping_mn_s_per_mm, 750.0, 1e-9);
  const ContactLaw creep = env->contact_law(tip_at(0.0, z, -0.999e-3, 0.0, f_n));
  EXPECT_NEAR(-creep.x.damping_mn_s_per_mm * -0.999e-3, 0.74925, 1e-12);
  // From v_f on: the kinetic µ·N = 0.5 mN, opposing the motion, no damping.
  for (const double v : {1e-3, kFastMmS}) {
    const ContactLaw slide = env->contact_law(tip_at(0.0, z, -v, 0.0, f_n));
    EXPECT_NEAR(slide.x.constant_mn, 0.5, kTol);
    EXPECT_EQ(slide.x.damping_mn_s_per_mm, 0.0);
  }
  // µ_s < µ is refused.
  p.static_friction_coefficient = 0.09;
  expect_rejected(p, "static_friction_coefficient");
}

struct SlideRecord {
  double normal_mn = 0.0;       // L when the tip first broke loose
  double peak_before_mn = 0.0;  // the beam's largest lateral force k_F·|w| before it
  double friction_before_mn = 0.0, friction_after_mn = 0.0;  // the law's, last stuck/first slid
  int breaks = 0;                                            // stuck → sliding transitions
  std::vector<double> peaks_mn;  // the beam's lateral force at each later break-loose
  double min_after_mn = 1e9, max_after_mn = 0.0;  // the beam's range 0.5 s after the first break
  double beam_damping_force_mn = 0.0;             // c_beam·V: in the tip's force, not the bridge's
  double load_step_mn = 0.0;                      // k_F·V·h: the beam's load gain per cycle
};

// The rig's beam integration (model::ForceSensor with each cycle's law held, as model::Rig
// cycles) without the stages: the carriage presses a flat plane with ~1 mN (Z fixed 0.3 mm
// below the surface) and drags at exactly V = 0.1 mm/s for 3 s. (Through the whole rig the X
// servo's velocity ripple at 0.1 mm/s, ±40 %, flips the stick band by itself.)
SlideRecord drag_on_plane(double mu, double mu_s) {
  EnvironmentParams e = plane_params(0.0);
  e.surface_z0_mm = -0.1;
  e.friction_coefficient = mu;
  e.static_friction_coefficient = mu_s;
  auto env = make_environment(e, kCycleS);
  ForceSensorParams sp = reference_force_sensor();
  sp.noise_enabled = false;
  ForceSensor sensor(sp, 1);
  const double v = 0.1, h = kCycleS, v_f = e.friction_velocity_mm_s;
  const ChannelCalibration& cx = sp.x.calibration;
  const double k_x = cx.stiffness_mn_per_mm(cx.lever_arm_mm(0.0));
  SlideRecord r;
  r.beam_damping_force_mn =
      2.0 * sp.x.beam.damping_ratio * std::sqrt(k_x * sensor.effective_mass_x_kg()) * v;
  r.load_step_mn = k_x * v * h;
  CarriageMotion m;
  m.z_mm = -0.4;
  auto tip_now = [&](double t, double x_c, double vx_c) {
    TipState tip;
    tip.time_s = t;
    tip.x_mm = x_c + sensor.deflection_x_mm();
    tip.z_mm = m.z_mm + sensor.deflection_z_mm();
    tip.vx_mm_s = vx_c + sensor.deflection_velocity_x_mm_s();
    tip.vz_mm_s = sensor.deflection_velocity_z_mm_s();
    tip.normal_force_mn = -sensor.true_force_z_mn(0.0);
    return tip;
  };
  bool sliding = false;
  double friction_prev = 0.0, x_c = 0.0, vx_c = 0.0;
  const int settle = static_cast<int>(1.0 / h), total = static_cast<int>(4.0 / h);
  for (int n = 0; n < total; ++n) {
    const double t = n * h;
    const TipState tip = tip_now(t, x_c, vx_c);
    const ContactLaw law = env->contact_law(tip);
    if (n >= settle) {  // the first second presses and settles, then X drags
      const double friction = law.x.constant_mn - law.x.damping_mn_s_per_mm * tip.vx_mm_s;
      const double beam = sensor.true_force_x_mn(0.0);  // on the tip: +x, against friction
      const bool slides = std::fabs(tip.vx_mm_s) >= v_f;
      if (slides && !sliding) {
        if (r.breaks == 0) {
          r.normal_mn = tip.normal_force_mn;
          r.friction_before_mn = friction_prev;
          r.friction_after_mn = friction;
        } else {
          r.peaks_mn.push_back(beam);
        }
        ++r.breaks;
      }
      if (r.breaks == 0) {
        r.peak_before_mn = std::max(r.peak_before_mn, beam);
      } else if (t > 1.5) {
        r.min_after_mn = std::min(r.min_after_mn, beam);
        r.max_after_mn = std::max(r.max_after_mn, beam);
      }
      sliding = slides;
      friction_prev = friction;
      vx_c = v;
    }
    m.x_mm = x_c + 0.5 * vx_c * h;
    m.vx_mm_s = vx_c;
    sensor.advance(h, m, law);
    x_c += vx_c * h;
    env->update(tip_now(t + h, x_c, vx_c), h);
  }
  return r;
}

// A sticking tip holds until the tip's force reaches µ_s·L, then breaks loose and the friction
// drops to µ·L: the beam springs forward, sticks again, and the cycle repeats (stick–slip). The
// bridge reads the tip's force less the beam's damping force c_beam·V; tolerance: one cycle's
// load gain k_F·V·h (the break is seen at a cycle's start), 0.25 % of µ_s·L.
TEST(EnvironmentPlane, StickSlipBreaksLooseAtStaticAndSlidesAtKineticFriction) {
  const double mu = 0.1, mu_s = 0.15;
  const SlideRecord r = drag_on_plane(mu, mu_s);
  ASSERT_GT(r.breaks, 0);
  const double l = r.normal_mn;
  EXPECT_NEAR(l, 1.0, 0.1);
  EXPECT_NEAR(r.peak_before_mn, mu_s * l - r.beam_damping_force_mn, r.load_step_mn);
  EXPECT_NEAR(-r.friction_before_mn, mu_s * l, r.load_step_mn);  // friction opposes +x
  EXPECT_NEAR(-r.friction_after_mn, mu * l, 1e-12);
  // Stick–slip: breaks again and again, each time at µ_s·L; between, the beam unloads past µ·L
  // (to about (2µ − µ_s)·L undamped).
  EXPECT_GE(r.breaks, 5);
  for (const double peak : r.peaks_mn) {
    EXPECT_NEAR(peak, mu_s * l - r.beam_damping_force_mn, r.load_step_mn);
  }
  EXPECT_LT(r.min_after_mn, mu * l - 0.5 * (mu_s - mu) * l);
}

// With µ_s = µ (the regularised Coulomb law) the tip breaks loose once, at µ·L, and slides on
// steadily: the beam at µ·L once its ringing (τ = 1/(ζ·ω_n) ≈ 35 ms) has died out; 1e-6 of
// µ·L is what is left of it after 0.5 s and of the normal force's own settling.
TEST(EnvironmentPlane, WithoutStictionTheTipSlidesSteadily) {
  const double mu = 0.1;
  const SlideRecord r = drag_on_plane(mu, mu);
  const double l = r.normal_mn;
  EXPECT_EQ(r.breaks, 1);
  EXPECT_NEAR(r.peak_before_mn, mu * l - r.beam_damping_force_mn, r.load_step_mn);
  EXPECT_NEAR(r.min_after_mn, mu * l, 1e-6 * mu * l);
  EXPECT_NEAR(r.max_after_mn, mu * l, 1e-6 * mu * l);
}

}  // namespace
}  // namespace ipamacs::model
