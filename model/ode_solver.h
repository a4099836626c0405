#pragma once
// RAII wrapper around SUNDIALS CVODE (BDF, dense direct linear solver, analytic
// Jacobian, root finding). It is the only place that sees SUNDIALS types.
//
// The system is described by an OdeSystem; the solver integrates it from the state
// given to reset() until a stop time or the first root of the system's root
// functions, whichever comes first, and lands exactly on the stop time. Callers
// with piecewise inputs (a voltage held for one servo cycle, a friction mode)
// change the system between calls and call reset() so that the multistep history
// never straddles a discontinuity.
//
//   OdeSolver solver(system, options);
//   solver.reset(0.0, y);
//   OdeSolver::Result r = solver.advance(0.01, y);   // r.root tells why it stopped

#include <memory>
#include <string>
#include <vector>

namespace ipamacs::model {

/// The right-hand side y' = f(t, y), its Jacobian and root functions g(t, y).
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual void rhs(double t, const double* y, double* ydot) = 0;
  /// Dense Jacobian ∂f/∂y written column-major: jac[i + n·j] = ∂f_i/∂y_j.
  virtual void jacobian(double t, const double* y, double* jac) = 0;
  /// Root functions g_k(t, y), k < OdeOptions::root_count.
  virtual void roots(double /*t*/, const double* /*y*/, double* /*g*/) {}
};

struct OdeOptions {
  int size = 0;  ///< number of states n
  double relative_tolerance = 1e-6;
  std::vector<double> absolute_tolerance;  ///< one per state
  int root_count = 0;
  double max_step_s = 0.0;      ///< 0: unlimited
  double initial_step_s = 0.0;  ///< first step after each reset; 0: CVODE estimates it
  long max_steps = 50000;       ///< per advance() call

  /// Throws std::invalid_argument with a message on inconsistent options.
  void validate() const;
};

struct OdeStats {
  long steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long resets = 0;
  long roots = 0;
};

class OdeSolver {
 public:
  struct Result {
    double t = 0.0;     ///< time reached [s]
    bool root = false;  ///< stopped at a root; see root_flags()
  };

  /// The system must outlive the solver. Throws std::invalid_argument on bad options,
  /// std::runtime_error if SUNDIALS cannot allocate.
  OdeSolver(OdeSystem& system, const OdeOptions& options);
  ~OdeSolver();
  OdeSolver(OdeSolver&&) noexcept;
  OdeSolver& operator=(OdeSolver&&) noexcept;
  OdeSolver(const OdeSolver&) = delete;
  OdeSolver& operator=(const OdeSolver&) = delete;

  /// Restarts the integration at (t, y): discards the multistep history.
  void reset(double t, const double* y);
  /// Root k is reported only when g_k crosses zero in this direction
  /// (+1 increasing, −1 decreasing, 0 both). Takes effect immediately.
  void set_root_directions(const int* directions);
  /// Integrates to t_out or to the first root; writes the state there into y.
  /// With `land_exactly` the integrator stops at t_out (use it where the system
  /// changes next); without, it may step beyond t_out and interpolates the output
  /// there, which is cheaper for sampling a smooth solution.
  /// Throws std::runtime_error on solver failure (with CVODE's message).
  Result advance(double t_out, double* y, bool land_exactly = true);
  /// After a root: flags[k] ≠ 0 for each root function that crossed zero
  /// (+1 increasing, −1 decreasing).
  const std::vector<int>& root_flags() const;
  OdeStats stats() const;
  int size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ipamacs::model
