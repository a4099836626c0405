#pragma once
// Backlash as a play (hysteresis) operator with dead band of width D:
//
//   y ← u − D/2   if u − y > D/2     (engaged, driving forwards)
//   y ← u + D/2   if u − y < −D/2    (engaged, driving backwards)
//   y unchanged   otherwise           (in the gap: the output holds)
//
// This is exact for any input that is monotone between two calls to update();
// callers that integrate continuous signals must call it at every extremum of the
// input (LeadscrewDrive stops its integrator there). D = 0 makes y ≡ u.
//
// The drive uses it twice (docs/model.md#drive): on the motor angular-velocity signal (the
// published Simulink element, D in rad/s) and on carriage position (physical lost
// motion between motor shaft and carriage, D in mm).
//
//   PlayOperator play(0.001);          // 1 µm of lost motion, in mm
//   double carriage = play.update(x);  // follows x, lags 1 µm after a reversal

namespace ipamacs::model {

class PlayOperator {
 public:
  /// Throws std::invalid_argument if width < 0 or not finite.
  explicit PlayOperator(double width = 0.0, double initial_output = 0.0);

  /// Feeds the current input, returns the new output.
  double update(double input) {
    output_ = engaged_output(output_, input, half_width_);
    return output_;
  }
  /// Output a monotone input segment starting at output `y0` has when it reaches `u`.
  static double engaged_output(double y0, double u, double half_width) {
    if (u - y0 > half_width) return u - half_width;
    if (u - y0 < -half_width) return u + half_width;
    return y0;
  }

  double output() const { return output_; }
  double width() const { return 2.0 * half_width_; }
  void reset(double output) { output_ = output; }

 private:
  double half_width_;
  double output_;
};

}  // namespace ipamacs::model
