#pragma once
// The rig description file (TOML, data/rig/reference.toml): one file describes the
// whole rig. This unit reads the stage part: common tables [stage], [motor], [screw],
// [friction], [dead_zone], [backlash], [servo], [integrator], each overridable per
// axis under [axes.<x|y|z>.<table>], plus per-axis keys in [axes.<x|y|z>]
// (carried_mass_kg, vertical). Keys not set keep the built-in defaults (the values
// of SPEC §11). Unknown keys and wrong types in these tables are errors, reported as
// `file:line:column: message`; other top-level tables belong to other parts of the
// rig and are left alone.
//
//   StageParams z = load_stage_params("data/rig/reference.toml", Axis::kZ);
//   Stage stage(z);

#include <stdexcept>
#include <string>

#include "model/axis.h"
#include "model/rig.h"
#include "model/stage.h"

namespace ipamacs::model {

/// An error in a rig file, with its location in what().
class RigFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameters of one axis. Throws RigFileError (syntax, unknown key, wrong type,
/// invalid value with its location) or RigFileError if the file cannot be read.
StageParams load_stage_params(const std::string& path, Axis axis);
/// Same from TOML text; `source_name` is used in messages.
StageParams parse_stage_params(const std::string& toml_text, const std::string& source_name,
                               Axis axis);

/// The whole rig: the three axes as above, plus [rig] (name, description, seed),
/// [sensor] (sample_rate_hz, noise, adc_bits, adc_range_v), [sensor.x] / [sensor.z]
/// (calibration a2 a1 a0 l_ofs_mm slope_v_per_mn_mm offset_v_per_mn crosstalk,
/// amplifier_offset_v, beam resonance_hz damping_ratio, sub-tables noise and drift),
/// [camera] (motion_lag_s) and [environment] (kind and its parameters). Same error
/// rules as load_stage_params.
RigParams load_rig_params(const std::string& path);
RigParams parse_rig_params(const std::string& toml_text, const std::string& source_name);

}  // namespace ipamacs::model
