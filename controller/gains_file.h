#pragma once
// Force-controller gains file (TOML), read by `ipamacs run --gains` and written by
// `ipamacs tune`:
//
//   form = "rate-independent"      # or "published" (the literal law of SPEC §6.4)
//   [z]
//   g = 0.3555
//   ti = 107
//   td = 0.01983
//   anti_windup = false       # optional: conditional integration at the velocity limit
//   schedule_factor = 1.0     # optional: gain × this far from the reference (1: off)
//   schedule_band_mn = 1.0    # optional: |error| at which the full factor applies
//
// Axes not given keep the published gains (G = 0.3555, Ti = 107, Td = 0.01983).
// Errors are `file:line:column: message`.

#include <array>
#include <string>

#include "controller/force_pid.h"

namespace ipamacs::controller {

struct GainsFile {
  std::array<ForcePidGains, 3> gains{};
  PidForm form = PidForm::kRateIndependent;
};

/// Throws std::runtime_error with the location of the first problem.
GainsFile load_gains_file(const std::string& path);
GainsFile parse_gains_file(const std::string& text, const std::string& source);

}  // namespace ipamacs::controller
