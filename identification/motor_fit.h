#pragma once
// Motor parameters from open-loop sine responses (docs/protocols.md#motor-fit), by nonlinear least
// squares with Ceres.
//
// Each log is an open-loop run: time t_n [s], the commanded armature voltage U_n [V]
// and the encoder position x_n [mm] (as `ipamacs simulate open-loop` writes them, or a
// host program on the rig). For a candidate parameter vector p the drive model
// (model/LeadscrewDrive through model/run_open_loop: dead zone, Coulomb/viscous
// friction with stiction, the published velocity backlash) is run with the logged
// voltage. The model's encoder angle before quantisation, less half a count, is the
// expected value of the reading (a reading n means the angle lies in [n, n+1)
// counts): x̂_n(p). The residual per sample, in encoder counts (c = counts/mm), is
// by default the travel over a window of W samples (velocity matching),
//
//   r_n(p) = c·[(x̂_n − x̂_{n−W}) − (x_n − x_{n−W})],      W = window_s·rate,
//
// or the position itself, r_n = c·(x̂_n − x_n) (`match = kPosition`). Velocity is the
// default because open-loop position integrates every unmodelled disturbance
// (amplifier noise, load ripple) into a random walk that a position fit would absorb
// into the friction parameters; the travel over 10 ms does not accumulate it, and
// still carries the steady-speed information. All logs are fitted jointly. Ceres
// minimises ½·Σ ρ(r_n²) over the free parameters, in units of their start values (so
// one step size suits µ ≈ 1e-6 and U₊ ≈ 0.3), inside physical bounds, in two stages:
// a Huber loss ρ (scale `loss_scale_counts`), which converges from far off, then a
// Cauchy loss from there, under which a read-out glitch stops pulling at all.
//
// Voltage reconstruction: the logged voltage is the register value the motion card
// applied at the sample time, i.e. the value written at the start of the servo cycle
// that contains t_n. Each sample thus fixes U at k·T (k = ⌊t_n/T⌋); cycles between
// samples get the cubic (four-point Lagrange) interpolation of those knots, not
// rounded to the register: the card rounded the true value, which the interpolation
// estimates to within a fraction of a register step; rounding the estimate would
// miss the card's value by a whole step where the two straddle a step.
//
// Derivatives: central differences of the simulation (Ceres numeric differentiation).
// The drive's held-voltage cycles are advanced by their closed-form solution, exact
// to rounding, so differences with a 1e-6 relative step are accurate; forward
// sensitivities (CVODES) would need jump conditions at every friction-mode switch
// and backlash engagement, of which a 10 s log has thousands, and the closed form
// is not integrated by CVODE at all. Residual blocks (one per log) are evaluated in
// parallel.
//
// Uncertainty: the Ceres covariance of the free parameters at the optimum, scaled by
// the residual variance σ̂² = Σρ/(N − k) times τ ≥ 1, the long-run variance factor of
// the residuals' autocorrelation (Bartlett weights up to 200 lags): the residuals of
// neighbouring samples are correlated, which an unweighted covariance ignores.
//
//   MotorFitOptions o;                          // viscous, coulomb, deadzone, backlash
//   MotorFitResult r = fit_motor(logs, model::load_stage_params(rig, Axis::kX), o);
//   std::puts(r.report().c_str());

#include <string>
#include <vector>

#include "model/axis.h"
#include "model/stage.h"

namespace ipamacs::identification {

/// One open-loop response. Throws std::invalid_argument from validate() (fewer than
/// 20 samples, unequal columns, time not increasing, non-finite values).
struct SineLog {
  std::string name;
  std::vector<double> time_s, voltage_v, position_mm;
  /// The 1-based file line of each sample (LogTable::lines); empty if not read from a file.
  std::vector<int> lines;
  /// The axis the log says it drove (its "# axis: z" metadata line); "" when it does not say.
  std::string axis;
  /// Where the positions started [mm] (they are kept relative to it).
  double first_position_mm = 0.0;
  void validate() const;
  /// Where sample k (0-based) stands, for messages: "name:LINE" when the file line is known,
  /// else "name: sample k+1".
  std::string where(std::size_t k) const;
  /// Dominant frequency of the voltage [Hz]: the periodogram's peak, refined by a
  /// least-squares sine fit (0 if there is none); identification/periodogram.h.
  double frequency_hz() const;
};

/// Reads a log: columns by name or number (LogTable::find); time must increase.
SineLog load_sine_log(const std::string& path, const std::string& time_column = "time_s",
                      const std::string& voltage_column = "voltage_v",
                      const std::string& position_column = "position_mm");

enum class MotorParameter {
  kViscous,     ///< µ [N·m·s/rad]
  kCoulomb,     ///< Mc [N·m] (static friction keeps its start ratio Ms/Mc unless free)
  kStatic,      ///< Ms [N·m]
  kUpper,       ///< U₊ [V]
  kLower,       ///< U₋ [V]
  kBacklash,    ///< D of the published velocity backlash [rad/s]
  kResistance,  ///< R [Ω]
  kInductance,  ///< L [H]
  kBackEmf,     ///< Ke = Km [V·s/rad]
  kInertia,     ///< rotor inertia Im [kg·m²]
};
const char* parameter_name(MotorParameter p);
const char* parameter_unit(MotorParameter p);
/// "viscous,coulomb,deadzone,backlash" → the list ("deadzone" = upper and lower).
/// Throws std::invalid_argument naming the unknown word and the known ones.
std::vector<MotorParameter> parse_free_parameters(const std::string& text);

enum class ResidualKind { kVelocity, kPosition };

struct MotorFitOptions {
  ResidualKind match = ResidualKind::kVelocity;
  double window_s = 0.01;  ///< W·Δt of the velocity residual
  std::vector<MotorParameter> free = {MotorParameter::kViscous, MotorParameter::kCoulomb,
                                      MotorParameter::kUpper, MotorParameter::kLower,
                                      MotorParameter::kBacklash};
  double loss_scale_counts = 10.0;  ///< Huber/Cauchy scale: residuals beyond it are outliers
  int max_iterations = 100;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-9;
  int threads = 0;        ///< 0: one per core
  bool progress = false;  ///< print Ceres' per-iteration line to stdout
  /// Throws std::invalid_argument (no free parameter, a duplicate, scale ≤ 0, …).
  void validate() const;
};

struct FittedValue {
  MotorParameter parameter;
  double start = 0.0, value = 0.0, standard_error = 0.0;
  bool at_bound = false;
  /// Not at a bound, but closer to one than its standard error: the logs cannot tell it from
  /// the bound.
  bool near_bound = false;
};

struct LogFitQuality {
  std::string name;
  double frequency_hz = 0.0;
  long samples = 0;
  long outliers = 0;         ///< samples with |r| > max(20 counts, 8·MAD), left out of R²
  double rms_counts = 0.0;   ///< RMS residual without the outliers
  double r2_position = 0.0;  ///< docs/protocols.md#r2 R² of the simulated encoder position
  double r2_velocity = 0.0;  ///< R² of the velocity (10 ms central differences)
  double r2_start = 0.0;     ///< position R² with the start values
};

struct MotorFitResult {
  model::StageParams start, fitted;
  std::vector<FittedValue> values;
  std::vector<LogFitQuality> logs;
  int iterations = 0;
  int residual_evaluations = 0, jacobian_evaluations = 0;
  double initial_cost = 0.0, huber_cost = 0.0, final_cost = 0.0;
  bool converged = false;
  std::string termination;  ///< Ceres' message
  std::string matched;      ///< what the residual compares
  double wall_s = 0.0;
  long simulations = 0;  ///< model runs, all logs counted
  bool covariance_ok = false;
  double correlation_factor = 1.0;  ///< σ̂² inflation for correlated residuals (≥ 1)
  /// Correlations of `values` (p×p row-major, from the covariance; empty without one).
  std::vector<double> correlation;
  std::string report() const;
  /// A rig file that inherits `base_rig` (as `[rig] base = "…"`, written as given)
  /// and overrides the fitted values of `axis`; `--rig` accepts it everywhere
  /// (motor_rig_file() of identification/motor_rig_file.h).
  std::string rig_file(const std::string& base_rig, model::Axis axis,
                       const std::vector<std::string>& sources) const;
};

/// Throws std::invalid_argument (options, logs, start parameters).
MotorFitResult fit_motor(const std::vector<SineLog>& logs, const model::StageParams& start,
                         const MotorFitOptions& options = {});

/// The model's encoder position before quantisation at the log's sample times, driven
/// by the log's voltage, less half a count [mm]: the expected value of the logged
/// reading, so the residual in counts is c·(simulated − logged).
std::vector<double> simulate_log(const model::StageParams& params, const SineLog& log);

}  // namespace ipamacs::identification
