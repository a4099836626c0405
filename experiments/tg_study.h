#pragma once
// The trajectory-generator study of docs/protocols.md#arx (and the ARX replica of
// docs/model.md#tg), as the published work ran it: the control program commands a velocity sine to
// one axis of the motion card at its operation rate (50 Hz), the commanded position of the card's
// trajectory generator (TG) is logged at every command instant, and an ARX model from commanded
// velocity u to commanded position y is fitted per frequency; R² per frequency tells how far the
// integrator y(n) = y(n−1) + b·u(n−1) (na = nb = nk = 1) describes the TG.
//
// Per frequency f, on a fresh rig built from the rig file (the simulated backend):
//   pattern   dt = duration: fx(t) = A/(2πf)·(1 − cos 2πft), other axes 0, no camera — a
//             position formula whose velocity is A·sin 2πft; the control program commands
//             v_n = (f(t_n + T) − f(t_n))/T each period T = 1/command_hz (velocity
//             contouring, no velocity correction unless asked), the axis' default profile
//             acceleration a; the zero position is −A/(2πf) so the motion is centred.
//   log row n at the command instant t_n (the host tick, rounded up to the servo cycle):
//             u(n) = v_n, the velocity commanded then [mm/s]; y(n) = the TG's commanded
//             position then, before v_n acts, in whole counts as the card reports it, in the
//             card's frame (0 = middle of travel), so y = −A/(2πf)·cos 2πft; also the TG's
//             profile velocity and the encoder. (ARX has no intercept: an offset in y, e.g.
//             y measured from the pattern start, with mean A/(2πf), biases a₁ away from −1.)
//   fit       ARX(na, nb, nk) on (u, y); R² (docs/protocols.md#r2) of the one-step prediction (past
//             measured y) and of the free-run simulation (only u), both over n ≥ first_row.
//
// What the TG does to the pair (why R² falls with f; none of it is added here, it is the
// replica's own behaviour): the TG ramps to each new velocity at a, one step per servo
// cycle, so the N cycles of period n move N·cycle·u(n) − D|D|/(2a) + D·cycle/2 with
// D = u(n) − v_profile (docs/control_laws.md#velocity-correction type II, plus the staircase's half
// step) instead of T·u(n). D grows as A·2πf·T, so the lost distance grows as f² while the position
// amplitude A/(2πf) falls as 1/f. For a sine the loss is in phase with y, so least squares
// reads it as feedback, a₁ ≈ −(1 + κ) with κ ∝ A·(2πf)³·T²/a, and the fitted pole leaves
// the unit circle (the free run diverges) while the one-step prediction stays excellent.
// A period holds 48 or 49 servo cycles (T/409.6 µs = 48.83), and positions and velocities
// are rounded to counts and 16.16 fixed point. The ideal integrator (a₁ = −1, b₁ = T, not
// fitted) is reported beside the fit.
//
// Requires the simulated backend (the commanded position is read from the replica; a
// hardware backend would need the card's GetCommandedPosition). Throws
// std::invalid_argument for bad options, a sine wider than the travel or a program the
// control program refuses; std::runtime_error for a rig or calibration file that cannot be
// read, a backend that is not simulated, or a run that was aborted or clipped at a limit.
//
//   TgStudyOptions o;  o.rig_file = "data/rig/reference.toml";
//   TgStudySummary s = run_tg_study(o);   std::cout << s.table_markdown();

#include <functional>
#include <string>
#include <vector>

#include "identification/arx.h"

namespace ipamacs::experiments {

struct TgStudyOptions {
  std::string rig_file;  ///< rig description (TOML)
  /// Calibration coefficients (docs/file_formats.md#calibration) of the rig's force channels: the
  /// control program reads the forces every period (its force limit stops a run) even when no axis
  /// uses them.
  std::string calibration_file;
  std::vector<double> frequencies_hz = {0.1, 0.2, 0.5, 1, 2, 5};  ///< velocity sines
  double amplitude_mm_s = 1.0;                                    ///< A of the velocity sine
  double duration_s = 20.0;  ///< per frequency; duration·f ≥ 1 (whole periods end at rest)
  double command_hz = 50.0;  ///< the control program's operation frequency
                             ///< (docs/protocols.md#experiments)
  int axis = 0;              ///< 0 X, 1 Y, 2 Z
  bool velocity_correction = false;  ///< type-II correction of the commanded velocities
  identification::ArxOrders orders{1, 1, 1};
  /// Throws std::invalid_argument naming the option: no frequency, f ≤ 0 or f ≥ command_hz/2
  /// (Nyquist), A ≤ 0, duration·f < 1 or duration > 3600 s, bad orders or axis.
  void validate() const;
};

/// What was logged for one frequency, one row per command period.
struct TgLog {
  double frequency_hz = 0.0;
  std::vector<double> time_s;                 ///< command instant from the pattern start
  std::vector<double> velocity_mm_s;          ///< u: velocity commanded at that instant
  std::vector<double> tg_position_mm;         ///< y: TG commanded position (whole counts)
  std::vector<double> profile_velocity_mm_s;  ///< TG velocity at that instant
  std::vector<double> encoder_mm;             ///< actual position, from the pattern start
  /// TAB-separated with a '#' header naming the columns (time_s, commanded_velocity_mm_s,
  /// tg_position_mm, profile_velocity_mm_s, encoder_mm), for `ipamacs fit arx`.
  /// Throws std::runtime_error if the file cannot be written.
  /// With `metadata` lines (docs/file_formats.md#log-metadata) at the top.
  void write_tsv(const std::string& path, const std::string& metadata = "") const;
};

struct TgFrequencyResult {
  double frequency_hz = 0.0;
  identification::ArxModel model;
  double r2_prediction = 0.0;  ///< R² of the fitted model's one-step-ahead prediction
  double r2_simulation = 0.0;  ///< R² of the fitted model's free-run simulation
  /// Largest |pole| of the fitted 1/A(q) (> 1: the free run diverges); 0 when na = 0.
  double largest_pole = 0.0;
  /// R² of the free run of the ideal sampled integrator y(n) = y(n−1) + T·u(n−1) (a₁ = −1,
  /// b₁ = T, nothing fitted), over the same samples: how far the TG departs from it.
  double r2_integrator = 0.0;
  double position_amplitude_mm = 0.0;   ///< half the peak-to-peak of y
  double max_velocity_step_mm_s = 0.0;  ///< largest |u(n) − u(n−1)|
  /// Largest share of a command period the TG spends ramping to the new velocity,
  /// max |u(n) − v_profile(n)| / (a·T), capped at 1.
  double max_ramp_fraction = 0.0;
};

struct TgStudySummary {
  TgStudyOptions options;
  double command_period_s = 0.0;
  double servo_cycle_s = 0.0;
  double acceleration_mm_s2 = 0.0;  ///< the profile acceleration the control program used
  std::vector<TgLog> logs;          ///< per frequency, in the order of the options
  std::vector<TgFrequencyResult> results;
  /// One paragraph: what was run, what the integrator's coefficients are, how R² moves.
  std::string report() const;
  /// Per frequency: f, rows, coefficients, both R², amplitude, ramp share (Markdown table).
  std::string table_markdown() const;
  std::string table_csv() const;
};

/// R² as text: %.6f, or %.3g beyond ±1000 (a diverging free run gives values like −1e13).
std::string r2_text(double r2);

/// The pattern-file text (docs/file_formats.md#patterns) of one study run: one entry, X (or the
/// study axis) following the velocity sine, the other axes still, no camera.
std::string tg_sine_pattern(const TgStudyOptions& options, double frequency_hz);

/// Runs the control program for one frequency on a fresh rig and returns the log.
TgLog record_tg_sine(const TgStudyOptions& options, double frequency_hz);

/// Fits the ARX model of options.orders to one log.
TgFrequencyResult fit_tg_log(const TgLog& log, const TgStudyOptions& options,
                             double acceleration_mm_s2);

/// The whole study; `on_result` (optional) is called after each frequency.
TgStudySummary run_tg_study(const TgStudyOptions& options,
                            const std::function<void(const TgFrequencyResult&)>& on_result = {});

}  // namespace ipamacs::experiments
