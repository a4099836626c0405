#include "controller/velocity_correction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace ipamacs::controller {
namespace {

// ---- brute force: execute the velocity plan in fine time steps ---------------------------------
// Each step the velocity moves toward its target by at most a·dt; the position integrates the
// step's velocity with the trapezoid rule, which is exact for the piecewise-linear velocity except
// in a step where a ramp ends mid-step (error aτ(dt−τ)/2 ≤ a·dt²/8 per ramp end). Summation
// rounding over ≤ 3e6 steps of distances < 10 mm stays below 1e-8 mm.
constexpr double kRoundingMm = 1e-8;

// Type II: from v_act, ramp toward v_new at ±a, then hold; distance after T.
double simulate_type2(double v_new, double v_act, double a, double T, int steps) {
  const double dt = T / steps;
  double v = v_act;
  double x = 0;
  for (int i = 0; i < steps; ++i) {
    const double v_next = v + std::clamp(v_new - v, -a * dt, a * dt);
    x += 0.5 * (v + v_next) * dt;
    v = v_next;
  }
  return x;
}
double type2_tolerance(double a, double T, int steps) {
  const double dt = T / steps;
  return a * dt * dt / 8 + kRoundingMm;
}

// Type I: ramp toward v_new at ±a and hold it, until the time left is no more than the braking
// time |v|/a (checked at each step start); then brake to rest at ±a. Returns the distance to rest
// and the time of rest. Starting the brake up to one step late adds at most |v_new|·dt of cruise
// and delays the rest by at most dt (plus one step for the final partial step).
struct Type1Run {
  double distance_mm;
  double rest_s;
};
Type1Run simulate_type1(double v_new, double v_act, double a, double t_exc, double dt) {
  double v = v_act;
  double x = 0;
  double t = 0;
  bool braking = false;
  for (long i = 0; i < 100000000L; ++i) {
    if (!braking && t_exc - t <= std::abs(v) / a) braking = true;
    const double target = braking ? 0.0 : v_new;
    const double v_next = v + std::clamp(target - v, -a * dt, a * dt);
    x += 0.5 * (v + v_next) * dt;
    t += dt;
    v = v_next;
    if (braking && v == 0) break;
  }
  return {x, t};
}
double type1_tolerance(double v_new, double v_act, double a, double dt) {
  return (std::max(std::abs(v_new), std::abs(v_act)) * dt) + a * dt * dt / 4 + kRoundingMm;
}

// The published case equations of docs/control_laws.md#velocity-correction, f(v_new) = distance
// (they equal v_ref·t at the root).
double published_type1_p1(double v, double v_act, double a, double t) {
  return v * t - (v - v_act) * (v - v_act) / (2 * a) - v * v / (2 * a);
}
double published_type1_p2(double v, double v_act, double a, double t) {
  return v * t + (v - v_act) * (v - v_act) / (2 * a) + v * v / (2 * a);
}
double published_type1_p3(double v, double v_act, double a, double t) {
  return v * t + (v - v_act) * (v - v_act) / (2 * a) - v * v / (2 * a);
}
double published_type2_up(double v, double v_act, double a, double T) {
  return v * T - (v - v_act) * (v - v_act) / (2 * a);
}
double published_type2_down(double v, double v_act, double a, double T) {
  return v * T + (v - v_act) * (v - v_act) / (2 * a);
}

// Solves c2·v² + c1·v + c0 = 0 and returns the real root closer to v_ref, as the published
// program did (the rule of docs/control_laws.md#velocity-correction), independent of the
// implementation under test.
double published_root(double c2, double c1, double c0, double v_ref) {
  if (c2 == 0) return -c0 / c1;
  const double disc = c1 * c1 - 4 * c2 * c0;
  EXPECT_GE(disc, -1e-12) << "published equation has no real root";
  const double s = std::sqrt(std::max(0.0, disc));
  const double r1 = (-c1 + s) / (2 * c2);
  const double r2 = (-c1 - s) / (2 * c2);
  return std::abs(r1 - v_ref) < std::abs(r2 - v_ref) ? r1 : r2;
}

// ---- type II -----------------------------------------------------------------------------------
constexpr double kA = 200;   // mm/s², the reference rig's default profile acceleration
constexpr double kT = 0.02;  // s, 50 Hz
constexpr int kSteps2 = 100000;

struct Type2Case {
  const char* name;
  double v_act;
  double v_ref;
  bool speeding_up;  // v_new > v_act (signed), selects the published equation
};

TEST(VelocityCorrectionType2, EveryCaseTravelsTheIntendedDistance) {
  // aT = 4 mm/s: every |v_ref − v_act| ≤ aT/2 = 2 mm/s is reachable.
  const Type2Case cases[] = {
      {"positive, speeding up", 3.0, 4.0, true},
      {"positive, slowing down", 5.0, 4.0, false},
      {"negative, speeding up (|v| grows)", -3.0, -4.5, false},
      {"negative, slowing down (|v| shrinks)", -5.0, -3.5, true},
      {"through zero, positive to negative", 1.0, -0.8, false},
      {"through zero, negative to positive", -1.0, 0.9, true},
      {"from rest", 0.0, 1.7, true},
  };
  for (const Type2Case& c : cases) {
    SCOPED_TRACE(c.name);
    const CorrectionResult r = correct_type2(c.v_ref, c.v_act, kA, kT);
    EXPECT_TRUE(r.exact);
    EXPECT_EQ(r.v_new_mm_s > c.v_act, c.speeding_up);
    // The correction overshoots v_ref in the direction of the change, to make up for the ramp.
    EXPECT_GT(std::abs(r.v_new_mm_s - c.v_act), std::abs(c.v_ref - c.v_act));
    const double brute = simulate_type2(r.v_new_mm_s, c.v_act, kA, kT, kSteps2);
    EXPECT_NEAR(brute, c.v_ref * kT, type2_tolerance(kA, kT, kSteps2));
    EXPECT_NEAR(r.distance_error_mm, 0.0, 1e-15);
    EXPECT_NEAR(type2_distance(r.v_new_mm_s, c.v_act, kA, kT), brute,
                type2_tolerance(kA, kT, kSteps2));
    // Uncorrected, the stage would miss by (v_ref − v_act)²/(2a): the check is not vacuous.
    const double uncorrected = simulate_type2(c.v_ref, c.v_act, kA, kT, kSteps2);
    EXPECT_GT(std::abs(uncorrected - c.v_ref * kT), 1e-3);

    // The published equation of the case reproduces the distance, and its root closer to v_ref
    // is our v_new. Up: −v²/(2a) + (T + v_act/a)·v − v_act²/(2a) − v_ref·T = 0; down: signs of
    // the squares flipped.
    const double s = c.speeding_up ? 1.0 : -1.0;
    const double published = c.speeding_up ? published_type2_up(r.v_new_mm_s, c.v_act, kA, kT)
                                           : published_type2_down(r.v_new_mm_s, c.v_act, kA, kT);
    EXPECT_NEAR(published, c.v_ref * kT, 1e-14);
    const double root = published_root(-s / (2 * kA), kT + s * c.v_act / kA,
                                       -s * c.v_act * c.v_act / (2 * kA) - c.v_ref * kT, c.v_ref);
    EXPECT_NEAR(root, r.v_new_mm_s, 1e-9);
  }
}

TEST(VelocityCorrectionType2, UnchangedVelocityNeedsNoCorrection) {
  const CorrectionResult r = correct_type2(-2.5, -2.5, kA, kT);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.v_new_mm_s, -2.5);
  EXPECT_EQ(r.distance_error_mm, 0.0);
}

TEST(VelocityCorrectionType2, ReachableLimitIsExactWithRampFillingTheFrame) {
  // a·T = 256·2⁻⁶ = 4 exactly: v_ref − v_act = aT/2 is the last reachable change, whose root is
  // the vertex v_act + aT (the ramp ends exactly at the end of the frame).
  const double a = 256;
  const double T = 0.015625;
  const CorrectionResult r = correct_type2(3.0, 1.0, a, T);
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.v_new_mm_s, 5.0);
  EXPECT_NEAR(simulate_type2(r.v_new_mm_s, 1.0, a, T, kSteps2), 3.0 * T,
              type2_tolerance(a, T, kSteps2));
}

TEST(VelocityCorrectionType2, NoRealRootGivesTheReachableExtreme) {
  struct NoRoot {
    double v_act, v_ref, v_expected;
  };
  // Changes beyond aT/2 = 2 mm/s: the extreme is v_act ± aT = v_act ± 4 mm/s.
  const NoRoot cases[] = {
      {0.0, 3.0, 4.0}, {2.0, -1.5, -2.0}, {-6.0, -9.0, -10.0}, {-6.0, -12.0, -10.0}};
  for (const NoRoot& c : cases) {
    SCOPED_TRACE(c.v_ref);
    const CorrectionResult r = correct_type2(c.v_ref, c.v_act, kA, kT);
    EXPECT_FALSE(r.exact);
    EXPECT_DOUBLE_EQ(r.v_new_mm_s, c.v_expected);
    const double brute_error =
        simulate_type2(r.v_new_mm_s, c.v_act, kA, kT, kSteps2) - c.v_ref * kT;
    EXPECT_NEAR(r.distance_error_mm, brute_error, type2_tolerance(kA, kT, kSteps2));
    // Hand value: error = v_act·T ± aT²/2 − v_ref·T.
    EXPECT_NEAR(r.distance_error_mm,
                c.v_act * kT + (c.v_expected - c.v_act) * kT / 2 - c.v_ref * kT, 1e-15);
    // Nothing does better: scan v_new over ±20 mm/s with the brute force.
    constexpr int kScanSteps = 2000;
    for (double v = -20; v <= 20; v += 0.01) {
      const double e = simulate_type2(v, c.v_act, kA, kT, kScanSteps) - c.v_ref * kT;
      ASSERT_GE(std::abs(e), std::abs(r.distance_error_mm) - type2_tolerance(kA, kT, kScanSteps))
          << "v_new = " << v;
    }
    // ... in particular not the published fallback, v_ref uncorrected. While |v_ref − v_act| <
    // aT its ramp ends inside the frame and it travels strictly less far; beyond, it ramps all
    // frame as well (same distance) but ends the frame short of v_ref, off any plan.
    const double published_error = simulate_type2(c.v_ref, c.v_act, kA, kT, kSteps2) - c.v_ref * kT;
    if (std::abs(c.v_ref - c.v_act) < kA * kT) {
      EXPECT_GT(std::abs(published_error), std::abs(r.distance_error_mm) + 1e-4);
    } else {
      EXPECT_NEAR(published_error, r.distance_error_mm, type2_tolerance(kA, kT, kSteps2));
    }
  }
}

// ---- type I ------------------------------------------------------------------------------------
constexpr double kTexc = 0.5;  // s; a·t_exc = 100 mm/s
constexpr double kDt1 = 2e-7;  // s, brute-force step (2.5e6 steps per move)

enum class Published { kP1, kP2, kP3, kP3Mirrored };

struct Type1Case {
  const char* name;
  double v_act;
  double v_ref;
  Published equation;  // the sign case the root must fall in (header table)
};

bool in_case(Published eq, double v_new, double v_act) {
  const double dv = v_new - v_act;
  switch (eq) {
    case Published::kP1:
      return dv >= 0 && v_new >= 0;
    case Published::kP2:
      return dv < 0 && v_new < 0;
    case Published::kP3:
      return dv < 0 && v_new >= 0;
    case Published::kP3Mirrored:
      return dv >= 0 && v_new < 0;
  }
  return false;
}

TEST(VelocityCorrectionType1, EverySignCaseTravelsTheIntendedDistanceAndStopsAtTexc) {
  const Type1Case cases[] = {
      {"v_act > 0, speed up", 4.0, 8.0, Published::kP1},
      {"v_act > 0, slow down", 10.0, 3.0, Published::kP3},
      {"v_act > 0, reverse through zero", 10.0, -2.0, Published::kP2},
      {"v_act < 0, speed up", -4.0, -8.0, Published::kP2},
      {"v_act < 0, slow down", -10.0, -3.0, Published::kP3Mirrored},
      {"v_act < 0, reverse through zero", -10.0, 2.0, Published::kP1},
      {"from rest, forward", 0.0, 5.0, Published::kP1},
      {"from rest, backward", 0.0, -5.0, Published::kP2},
      // v_ref = v_act still needs v_new > v_act, to make up for the final stop.
      {"v_ref = v_act", 5.0, 5.0, Published::kP1},
  };
  for (const Type1Case& c : cases) {
    SCOPED_TRACE(c.name);
    const double target = c.v_ref * kTexc;
    const CorrectionResult r = correct_type1(c.v_ref, c.v_act, kA, kTexc);
    EXPECT_TRUE(r.exact);
    EXPECT_TRUE(in_case(c.equation, r.v_new_mm_s, c.v_act)) << "v_new = " << r.v_new_mm_s;
    EXPECT_NEAR(r.distance_error_mm, 0.0, 1e-14);

    const Type1Run run = simulate_type1(r.v_new_mm_s, c.v_act, kA, kTexc, kDt1);
    EXPECT_NEAR(run.distance_mm, target, type1_tolerance(r.v_new_mm_s, c.v_act, kA, kDt1));
    EXPECT_NEAR(run.rest_s, kTexc, 2 * kDt1);
    EXPECT_NEAR(type1_distance(r.v_new_mm_s, c.v_act, kA, kTexc), run.distance_mm,
                type1_tolerance(r.v_new_mm_s, c.v_act, kA, kDt1));
    // Commanding v_ref uncorrected misses by more than a micrometre: the check is not vacuous.
    const Type1Run uncorrected = simulate_type1(c.v_ref, c.v_act, kA, kTexc, kDt1);
    EXPECT_GT(std::abs(uncorrected.distance_mm - target), 1e-3);

    // The published equation of the case holds at v_new, and its root closer to v_ref is v_new.
    // Each is c2·v² + c1·v + c0 with c0 = ∓v_act²/(2a) − v_ref·t (P3 and P3' are linear).
    const double v = r.v_new_mm_s;
    const double va = c.v_act;
    const double a2 = 2 * kA;
    switch (c.equation) {
      case Published::kP1:  // v·t − (v − v_act)²/(2a) − v²/(2a)
        EXPECT_NEAR(published_type1_p1(v, va, kA, kTexc), target, 1e-13);
        EXPECT_NEAR(published_root(-2 / a2, kTexc + va / kA, -va * va / a2 - target, c.v_ref), v,
                    1e-9);
        break;
      case Published::kP2:  // v·t + (v − v_act)²/(2a) + v²/(2a)
        EXPECT_NEAR(published_type1_p2(v, va, kA, kTexc), target, 1e-13);
        EXPECT_NEAR(published_root(2 / a2, kTexc - va / kA, va * va / a2 - target, c.v_ref), v,
                    1e-9);
        break;
      case Published::kP3:  // v·t + (v − v_act)²/(2a) − v²/(2a)
        EXPECT_NEAR(published_type1_p3(v, va, kA, kTexc), target, 1e-13);
        EXPECT_NEAR(published_root(0, kTexc - va / kA, va * va / a2 - target, c.v_ref), v, 1e-9);
        break;
      case Published::kP3Mirrored:
        // P3 holds for the mirrored motion (−v_new from −v_act covers −v_ref·t) ...
        EXPECT_NEAR(published_type1_p3(-v, -va, kA, kTexc), -target, 1e-13);
        // ... while P3 applied literally to the signed velocities is wrong here.
        EXPECT_GT(std::abs(published_type1_p3(v, va, kA, kTexc) - target), 0.1);
        break;
    }
  }
}

TEST(VelocityCorrectionType1, RandomReachableTargetsAreReproduced) {
  // Over the whole reachable domain the solution lies in the feasible interval and reproduces
  // the distance; a coarser brute force (dt = 1e-5 s) confirms a sample of them.
  std::mt19937_64 rng(20080607);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    const double a = 50 + 950 * (unit(rng) + 1) / 2;
    const double t = 0.05 + (unit(rng) + 1) / 2;
    const double v_act = 0.95 * unit(rng) * a * t;
    const double v_lo = (v_act - a * t) / 2;
    const double v_hi = (v_act + a * t) / 2;
    const double v_true = v_lo + (v_hi - v_lo) * (unit(rng) + 1) / 2;
    const double v_ref = type1_distance(v_true, v_act, a, t) / t;
    const CorrectionResult r = correct_type1(v_ref, v_act, a, t);
    ASSERT_TRUE(r.exact) << i;
    ASSERT_GE(r.v_new_mm_s, v_lo) << i;
    ASSERT_LE(r.v_new_mm_s, v_hi) << i;
    // Rounding: a few ulps of the largest term of d₁, which is of order a·t².
    const double tol = 1e-14 * (a * t * t + std::abs(v_ref * t) + 1);
    ASSERT_NEAR(type1_distance(r.v_new_mm_s, v_act, a, t), v_ref * t, tol) << i;
    ASSERT_NEAR(r.distance_error_mm, 0.0, tol) << i;
    if (i % 100 == 0) {
      const double dt = 1e-5;
      const Type1Run run = simulate_type1(r.v_new_mm_s, v_act, a, t, dt);
      EXPECT_NEAR(run.distance_mm, v_ref * t, type1_tolerance(r.v_new_mm_s, v_act, a, dt)) << i;
      EXPECT_NEAR(run.rest_s, t, 2 * dt) << i;
    }
  }
}

TEST(VelocityCorrectionType1, NoRealRootGivesTheTriangularExtreme) {
  // t_exc = 0.1 s, a·t = 20 mm/s, v_act = 2: feasible v_new ∈ [−9, 11]; the extremes travel
  //   d(11) = 1.1 − 9²/400 − 11²/400 = 0.595 mm,  d(−9) = −0.9 + 11²/400 + 9²/400 = −0.395 mm.
  const double t = 0.1;
  const double v_act = 2.0;
  struct NoRoot {
    double v_ref, v_expected, error_expected;
  };
  const NoRoot cases[] = {{8.0, 11.0, 0.595 - 0.8}, {-8.0, -9.0, -0.395 + 0.8}};
  for (const NoRoot& c : cases) {
    SCOPED_TRACE(c.v_ref);
    const CorrectionResult r = correct_type1(c.v_ref, v_act, kA, t);
    EXPECT_FALSE(r.exact);
    EXPECT_DOUBLE_EQ(r.v_new_mm_s, c.v_expected);
    EXPECT_NEAR(r.distance_error_mm, c.error_expected, 1e-14);
    const Type1Run run = simulate_type1(r.v_new_mm_s, v_act, kA, t, kDt1);
    EXPECT_NEAR(r.distance_error_mm, run.distance_mm - c.v_ref * t,
                type1_tolerance(r.v_new_mm_s, v_act, kA, kDt1));
    EXPECT_NEAR(run.rest_s, t, 2 * kDt1);  // still at rest at t_exc
    // No feasible v_new does better (brute force, dt = 1e-5 s, over the feasible interval).
    const double dt = 1e-5;
    for (double v = -9.0; v <= 11.0; v += 0.05) {
      const Type1Run scan = simulate_type1(v, v_act, kA, t, dt);
      ASSERT_GE(std::abs(scan.distance_mm - c.v_ref * t),
                std::abs(r.distance_error_mm) - type1_tolerance(v, v_act, kA, dt))
          << "v_new = " << v;
    }
  }
}

TEST(VelocityCorrectionType1, TooFastToStopInTimeBrakesAtOnce) {
  // |v_act| = 6 > a·t_exc = 4: braking at once is the earliest rest, 6/200 = 0.03 s, after
  // 6²/(2·200) = 0.09 mm; the intended 1·0.02 = 0.02 mm is missed by 0.07 mm.
  const double t = 0.02;
  const CorrectionResult r = correct_type1(1.0, 6.0, kA, t);
  EXPECT_FALSE(r.exact);
  EXPECT_EQ(r.v_new_mm_s, 0.0);
  EXPECT_NEAR(r.distance_error_mm, 0.07, 1e-15);
  const Type1Run run = simulate_type1(0.0, 6.0, kA, t, kDt1);
  EXPECT_NEAR(r.distance_error_mm, run.distance_mm - 0.02, type1_tolerance(0, 6.0, kA, kDt1));
  EXPECT_NEAR(run.rest_s, 0.03, 2 * kDt1);
  const CorrectionResult mirrored = correct_type1(-1.0, -6.0, kA, t);
  EXPECT_EQ(mirrored.v_new_mm_s, 0.0);
  EXPECT_NEAR(mirrored.distance_error_mm, -0.07, 1e-15);
}

TEST(VelocityCorrection, InvalidArgumentsReturnVrefUncorrected) {
  for (const CorrectionResult& r :
       {correct_type2(3.0, 1.0, 0.0, kT), correct_type2(3.0, 1.0, kA, -1.0),
        correct_type2(3.0, NAN, kA, kT), correct_type1(3.0, 1.0, -5.0, kTexc),
        correct_type1(3.0, 1.0, kA, 0.0), correct_type1(3.0, 1.0, INFINITY, kTexc)}) {
    EXPECT_EQ(r.v_new_mm_s, 3.0);
    EXPECT_FALSE(r.exact);
    EXPECT_TRUE(std::isnan(r.distance_error_mm));
  }
}

}  // namespace
}  // namespace ipamacs::controller
