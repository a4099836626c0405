#include "identification/motor_rig_file.h"

#include <sstream>

namespace ipamacs::identification {

std::string motor_rig_file(const MotorFitResult& result, const std::string& base_rig,
                           model::Axis axis, const std::vector<std::string>& sources) {
  const model::StageParams& fitted = result.fitted;
  const std::vector<FittedValue>& values = result.values;
  const char a = model::axis_name(axis);
  std::ostringstream o;
  o.precision(8);
  o << "# Written by `ipamacs fit motor`: the " << a << " motor's parameters fitted from\n";
  for (const std::string& s : sources) o << "#   " << s << "\n";
  o << "# on top of the base rig below. Use it wherever --rig is accepted.\n";
  o << "[rig]\nbase = \"" << base_rig << "\"\n\n";
  const model::DriveParams& d = fitted.drive;
  o << "[axes." << a << ".friction]\n"
    << "viscous_nm_s_per_rad = " << d.friction.viscous_nm_s_per_rad << "\n"
    << "coulomb_nm = " << d.friction.coulomb_nm << "\n"
    << "static_nm = " << d.friction.static_nm << "\n\n"
    << "[axes." << a << ".dead_zone]\n"
    << "upper_v = " << d.dead_zone.upper_v << "\n"
    << "lower_v = " << d.dead_zone.lower_v << "\n\n"
    << "[axes." << a << ".backlash]\n"
    << "velocity_rad_s = " << d.velocity_backlash_rad_s << "\n";
  bool motor = false;
  for (const FittedValue& v : values) {
    motor = motor || v.parameter == MotorParameter::kResistance ||
            v.parameter == MotorParameter::kInductance || v.parameter == MotorParameter::kBackEmf ||
            v.parameter == MotorParameter::kInertia;
  }
  if (motor) {
    o << "\n[axes." << a << ".motor]\n"
      << "resistance_ohm = " << d.resistance_ohm << "\n"
      << "inductance_h = " << d.inductance_h << "\n"
      << "back_emf_v_s_per_rad = " << d.back_emf_v_s_per_rad << "\n"
      << "torque_constant_nm_per_a = " << d.torque_constant_nm_per_a << "\n"
      << "rotor_inertia_kg_m2 = " << d.rotor_inertia_kg_m2 << "\n";
  }
  return o.str();
}

}  // namespace ipamacs::identification
