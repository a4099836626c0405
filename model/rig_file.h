#pragma once
// The rig description file (TOML, data/rig/reference.toml): one file describes the
// whole rig. This unit reads the stage part: common tables [stage], [motor], [screw],
// [friction], [dead_zone], [backlash], [servo], [integrator], each overridable per
// axis under [axes.<x|y|z>.<table>], plus per-axis keys in [axes.<x|y|z>]
// (carried_mass_kg, vertical). Keys not set keep the built-in defaults (the values
// of docs/model.md#reference-values). Errors are `file:line:column: message` (the file is the base
// file for a value that a `[rig] base = …` file gave):
//  - an unknown key, or an unknown table at any depth ([stagee], [axis.x.stage],
//    [axes.w], [motor.extra]); the contents of [daq] and [axes.<a>.gcs|analog] belong to
//    hw/ (hw/rig/hardware_config.h), and load_stage_params() leaves the contents of the
//    non-stage tables to load_rig_params();
//  - a wrong type;
//  - a number outside its physical range (RigRange in model/rig_toml.h: "[screw] mass_kg =
//    -0.1: expected a mass >= 0 kg"), NaN and ±inf included;
//  - checks across values, after the per-axis overrides, reported at the value that was
//    given: servo cycle in [102.4 µs (the PMD, per axis), τm/10] with τm = R·Jt/(Km·Ke + R·µ);
//    velocity limit ≤ the PMD's 16.16 counts/cycle register and the motor's no-load speed
//    supply_v/Ke; default acceleration ≤ the 16.16 counts/cycle² register and the stall
//    acceleration (Km·supply_v/R)/Jt, and ≥ half a register unit; travel within ±2^31
//    counts; static ≥ Coulomb friction; a vertical axis' weight below the stall torque;
//    one servo cycle for all axes (load_rig_params).
// What these readers accept, the model's validate() accepts (fuzz/rig_file_fuzz.cpp).
//
//   StageParams z = load_stage_params("data/rig/reference.toml", Axis::kZ);
//   Stage stage(z);

#include <stdexcept>
#include <string>

#include "model/axis.h"
#include "model/rig.h"
#include "model/rig_file_error.h"
#include "model/stage.h"

namespace ipamacs::model {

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

/// The [environment] of the force-feedback protocol (docs/protocols.md#wedge): the 5° metal
/// wedge with Teflon and grease 7 mm below the tip, as data/rig/wedge.toml has it.
extern const char* const kWedgeEnvironmentToml;

/// A protocol's overlay of `base_rig`: `[rig] base = "<base_rig, absolute>"`, `name`, the
/// noise `seed` if ≥ 0, `setup = "<setup>"` where the base defines that setup
/// (model/rig_table.h: it goes over the environment given here), then `[environment]` with
/// `environment_toml` (its keys). What `experiment reproduce` and `tune --task` run each
/// protocol on; parse it with parse_rig_params, or write it as a file.
std::string protocol_overlay_text(const std::string& base_rig, const std::string& name,
                                  const std::string& setup, const std::string& environment_toml,
                                  long long seed = -1);

}  // namespace ipamacs::model
