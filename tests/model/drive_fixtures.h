#pragma once
// Shared parameter sets for the drive tests.

#include "model/leadscrew_drive.h"

namespace ipamacs::model::testing_fixtures {

/// Reference motor with every nonlinearity off (viscous friction only, no dead zone,
/// no backlash, horizontal): the drive ODE is linear and has closed-form solutions.
inline DriveParams linear_drive_params() {
  DriveParams p;
  p.friction = {1e-6, 0.0, 0.0};
  p.dead_zone = {0.0, 0.0};
  p.velocity_backlash_rad_s = 0.0;
  p.lost_motion_mm = 0.0;
  p.vertical = false;
  return p;
}

/// CVODE alone at tolerances far below anything the tests resolve: the reference run.
inline DriveIntegratorOptions tight_cvode(double rtol = 1e-10) {
  DriveIntegratorOptions o;
  o.relative_tolerance = rtol;
  o.atol_current_a = rtol * 1e-2;
  o.atol_omega_rad_s = rtol;
  o.atol_angle_rad = rtol * 1e-2;
  o.exact_linear_segments = false;
  return o;
}

}  // namespace ipamacs::model::testing_fixtures
