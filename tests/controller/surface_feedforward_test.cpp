// The surface feedforward's slope estimate (controller/surface_feedforward.h) on exact
// synthetic readings: the least-squares slope of h = z − F/k on the lateral displacements.
#include "controller/surface_feedforward.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace ipamacs::controller {
namespace {

// Sliding at 0.1 mm per period up a slope of tan 5°, the surface's rise taken up half by the
// Z stage and half by the beam (F changes by −k·Δh/2): h rises by tan α·Δx every period, so
// every pair says tan α and the estimate is exact from the second period on, up to the
// regularisation ε/Σλⁱ·Δx² < 1e-9 relative.
TEST(SurfaceFeedforward, RecoversTheSlopeFromStageAndBeam) {
  const double slope = std::tan(5.0 * M_PI / 180.0), k = 11.0;
  SurfaceFeedforward ff(0.5, 0.02, 1.0);
  double x = 0, z = -2, f = -1;
  for (int n = 0; n < 50; ++n) {
    ff.observe(x, 0.0, z, f, k);
    x += 0.1;
    z += 0.5 * slope * 0.1;
    f -= k * 0.5 * slope * 0.1;
  }
  EXPECT_NEAR(ff.slope_x(), slope, 1e-9 * slope);
  EXPECT_NEAR(ff.slope_y(), 0.0, 1e-9);
  EXPECT_NEAR(ff.velocity(5.0, 0.0), 5.0 * slope, 1e-8);
  SurfaceFeedforward half(0.5, 0.02, 0.5);
  half.observe(0, 0, 0, 0, k);
  half.observe(0.1, 0, 0.1 * slope, 0, k);
  EXPECT_NEAR(half.velocity(5.0, 0.0), 0.5 * 5.0 * slope, 1e-8);
}

// Two lateral axes moving at once (X 0.1, Y 0.04 mm per period, alternating Y direction so the
// displacements are not collinear): the two slopes separately.
TEST(SurfaceFeedforward, SeparatesTheSlopesOfXAndY) {
  const double sx = 0.05, sy = -0.02;
  SurfaceFeedforward ff(0.5, 0.02);
  double x = 0, y = 0;
  for (int n = 0; n < 40; ++n) {
    ff.observe(x, y, sx * x + sy * y, 0.0, 3.3);
    x += 0.1;
    y += n % 2 ? 0.04 : -0.03;
  }
  EXPECT_NEAR(ff.slope_x(), sx, 1e-7);
  EXPECT_NEAR(ff.slope_y(), sy, 1e-7);
  EXPECT_NEAR(ff.velocity(1.0, 2.0), sx + 2 * sy, 1e-6);
}

// Still, the weighted sums decay by λ = exp(−T/window) per period; the estimate keeps the slope
// until they reach ε = (1 µm)²: after a 0.1 mm-per-period slide, Σ ≈ 0.01/(1 − λ) = 0.25 mm²,
// so ln(0.25/1e-12)·window = 13 s. It is still there after 2 s and gone after 30 s.
TEST(SurfaceFeedforward, AStaleSlopeFades) {
  SurfaceFeedforward ff(0.5, 0.02);
  for (int n = 0; n < 50; ++n) ff.observe(0.1 * n, 0, 0.05 * 0.1 * n, 0, 3.3);
  for (int n = 0; n < 100; ++n) ff.observe(4.9, 0, 0.245, 0, 3.3);  // 2 s still
  EXPECT_NEAR(ff.slope_x(), 0.05, 1e-6);
  for (int n = 0; n < 1400; ++n) ff.observe(4.9, 0, 0.245, 0, 3.3);  // 28 s more
  EXPECT_LT(std::fabs(ff.slope_x()), 0.05 * 0.01);
  ff.reset();
  EXPECT_EQ(ff.slope_x(), 0.0);
  // Bad readings are skipped; bad construction throws.
  ff.observe(NAN, 0, 0, 0, 3.3);
  ff.observe(0, 0, 0, 0, 0.0);
  EXPECT_EQ(ff.velocity(1, 1), 0.0);
  EXPECT_THROW(SurfaceFeedforward(0.0, 0.02), std::invalid_argument);
  EXPECT_THROW(SurfaceFeedforward(0.5, 0.02, -1), std::invalid_argument);
}

}  // namespace
}  // namespace ipamacs::controller
