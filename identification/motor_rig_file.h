#pragma once
// The rig-file writer of the motor fit (`ipamacs fit motor --out`): a rig file (model/
// rig_file.h's format) that inherits a base rig and overrides the fitted drive values of
// one axis, so `--rig` accepts the fit everywhere.
//
// Written: a comment naming the logs, `[rig] base = "<base_rig>"` (the path as given, so a
// caller writes it relative to where the file will be), then for the axis the
// [axes.<a>.friction] (viscous, coulomb, static), [axes.<a>.dead_zone] (upper, lower) and
// [axes.<a>.backlash] tables from result.fitted, and [axes.<a>.motor] only when one of the
// motor's values (resistance, inductance, back EMF, inertia) was fitted. Numbers with 8
// significant digits. Nothing is checked or thrown: the values are the fit's.
//
//   std::string toml = motor_rig_file(r, "data/rig/reference.toml", model::Axis::kX,
//                                     {"x_1hz.tsv"});   // also r.rig_file(…)

#include <string>
#include <vector>

#include "identification/motor_fit.h"
#include "model/axis.h"

namespace ipamacs::identification {

/// The rig file of `result` for `axis` on top of `base_rig`; `sources` are named in its
/// header comment (see above).
std::string motor_rig_file(const MotorFitResult& result, const std::string& base_rig,
                           model::Axis axis, const std::vector<std::string>& sources);

}  // namespace ipamacs::identification
