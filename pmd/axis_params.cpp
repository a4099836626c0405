#include "pmd/axis_params.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::pmd {

void AxisParams::validate() const {
  servo.validate();
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("stage parameter ") + name + " must be > 0");
    }
  };
  positive(units.cycle_s, "servo_cycle_s");
  positive(travel_mm, "travel_mm");
  positive(max_velocity_mm_s, "max_velocity_mm_s");
  positive(acceleration_mm_s2, "acceleration_mm_s2");
  auto optional = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("stage parameter ") + name +
                                  " must be >= 0 (0: acceleration_mm_s2)");
    }
  };
  optional(formula_acceleration_mm_s2, "formula_acceleration_mm_s2");
  optional(force_acceleration_mm_s2, "force_acceleration_mm_s2");
}

// Servo gains for the reference stage. Linearised plant from motor command M to
// encoder counts: G(s) = K / (s·(τm·s + 1)), with K = (24 V / 32767)·(1/Ke)·(4000/2π)
// ≈ 11.4 counts/s per command unit and τm = R·Jt/(Km² + R·µ) ≈ 10 ms.
//  - PD with its zero on the mechanical pole, Kd·T = Kp/(100 s⁻¹) (T = servo cycle),
//    leaves an integrator loop K·Kp/s: Kp = 60 puts the crossover near 680 rad/s
//    (≈ 110 Hz), phase margin ≈ 65° after the 1.5-cycle computation + PWM delay.
//  - Kvff = 4·(Ke·ω per count/cycle)/(24 V/32767) ≈ 860 supplies the back-EMF voltage
//    of the commanded velocity; Kaff = 8·(Jt·R/Km·α per count/cycle²)/(24 V/32767)
//    ≈ 42000 the acceleration current. With both, the following error is left to the
//    dead zone and Coulomb friction (≈ 0.4 V ≈ 550 command units).
//  - Ki = 400 (integral corner ≈ 60 rad/s, a decade below crossover) pulls through
//    that dead band within tens of ms; the integration limit caps the integral term
//    (Ki/256·ΣE) near 3.7 V.
// Chosen from simulated 0.01–1 mm moves at 0.05–10 mm/s on X and Z (`ipamacs
// simulate move`): overshoot ≤ 7 counts, settled within ±1 count 40–60 ms after the
// profile ends, no limit cycle. tests/model/stage_test.cpp certifies it.
ServoGains reference_servo_gains() {
  ServoGains g;
  g.kp = 60;
  g.kd = 1500;
  g.ki = 400;
  g.kvff = 860;
  g.kaff = 42000;
  g.kout = 65536;
  g.bias = 0;
  g.integration_limit = 3200;
  g.output_limit = 32767;
  return g;
}

}  // namespace ipamacs::pmd
