#pragma once
// Fits that refuse to lie (docs/protocols.md#fit-gates): after a fit has "converged", the
// checks that say whether its result may be used. Each finding names what is wrong and what
// to do; a command that finds any exits with status 5 and writes nothing, unless --force
// (then it writes and prints them as warnings).
//
// fit motor (motor_fit_findings):
//   r2         a log's R² of the simulated encoder position below min_r2 (default 0.9)
//   bound      a fitted parameter at a bound of its range, or nearer to one than its standard
//              error (its value there tells nothing: a wrong model or fixed parameter, or a
//              parameter to fix instead of fitting)
//   correlated two parameters correlated above max_correlation (default 0.95) in |ρ|: the
//              logs do not tell them apart
//   covariance no covariance at all (a rank-deficient Jacobian): some free parameter is not
//              determined
//   travel     a log's positions spanning more than the axis' travel (a column in µm, counts)
//   moving     a log whose stage moves at its start (the model starts at rest): the first
//              three samples' speed above 5 % of the log's peak speed and 2 encoder counts
//   axis       a log that says it drove another axis ("# axis: z") than --axis
//   validate   a held-out log (--validate) whose R² with the fitted values is below min_r2
// fit arx (arx_findings): the one-step prediction's R² below min_r2.
// calibrate: read-back errors above a threshold (app/calibrate.cpp).
//
//   const auto found = motor_fit_findings(result, logs, stage, model::Axis::kX, {});
//   for (const FitFinding& f : found) std::puts(f.message.c_str());

#include <string>
#include <vector>

#include "identification/motor_fit.h"
#include "model/stage.h"

namespace ipamacs::identification {

struct FitGateOptions {
  double min_r2 = 0.9;
  double max_correlation = 0.95;
};

struct FitFinding {
  std::string
      gate;  ///< "r2", "bound", "correlated", "covariance", "travel", "moving", "axis", "validate"
  std::string message;  ///< what is wrong and what to do, one line
};

/// The findings of a motor fit on `logs` (those it was fitted to) for `axis` of a stage with
/// `stage`'s travel and encoder.
std::vector<FitFinding> motor_fit_findings(const MotorFitResult& result,
                                           const std::vector<SineLog>& logs,
                                           const model::StageParams& stage, model::Axis axis,
                                           const FitGateOptions& options = {});

/// R² of the encoder position that `fitted` predicts for a held-out log.
double validation_r2(const model::StageParams& fitted, const SineLog& log);

}  // namespace ipamacs::identification
