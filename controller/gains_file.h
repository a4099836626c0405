#pragma once
// Force-controller gains file (TOML), read by `ipamacs run --gains` and written by
// `ipamacs tune`:
//
//   form = "rate-independent"      # or "published": docs/control_laws.md#force-pid
//   [z]
//   g = 0.3555                # loop gain G (dimensionless)
//   ti = 107                  # integral time Ti in reference periods of 20 ms (2.14 s)
//   td = 0.01983              # derivative time Td [s]
//   anti_windup = false       # optional: conditional integration at the velocity limit
//   schedule_factor = 1.0     # optional: gain × this far from the reference (1: off)
//   schedule_band_mn = 1.0    # optional: |error| at which the full factor applies
//
// Version 2 (`version = 2` at the top; absent means 1) adds the options beyond the published
// law, each off by default (controller/force_pid.h, controller/surface_feedforward.h):
//   setpoint_weight = 1.0            # b of the 2-DOF form, [0, 1]
//   derivative_on_measurement = false
//   surface_feedforward = false      # [z] only
//   feedforward_gain = 1.0           # [0, 2]
//   feedforward_window_s = 0.5       # the slope estimate's forgetting time [s]
//   integral_band = 0.0              # integrate only while |err| <= this x |F_ref| (0: always)
//   braking_curve = false            # the approach's braking curve (controller/force_pid.h)
//   braking_margin = 0.0             # aim it at (1 + this) x |F_ref|
//   braking_band = 0.5               # the curve drives while |F_ref| - F > this x |F_ref|
// A version-1 file that uses them is refused at the key, naming the version it needs.
//
// Axes not given keep the published gains (G = 0.3555, Ti = 107, Td = 0.01983).
// Errors are `file:line:column: message`. A UTF-8 byte-order mark at the start is skipped
// (columns count from after it). The file must be a regular file or a pipe of at most 1 MiB
// (kMaxGainsFileBytes; a real one is < 1 KB); a directory or a device such as /dev/zero is
// refused before it is opened (core/input_file.h), e.g.
//   /dev/zero: cannot read a gains file from a character device (expected a regular file or a pipe)

#include <array>
#include <cstdint>
#include <string>

#include "controller/force_pid.h"

namespace ipamacs::controller {

/// The largest gains file read [bytes].
constexpr std::uint64_t kMaxGainsFileBytes = std::uint64_t{1} << 20;

struct GainsFile {
  int version = 1;
  std::array<ForcePidGains, 3> gains{};
  PidForm form = PidForm::kRateIndependent;
};

/// Throws std::runtime_error with the location of the first problem.
GainsFile load_gains_file(const std::string& path);
GainsFile parse_gains_file(const std::string& text, const std::string& source);

}  // namespace ipamacs::controller
