#pragma once
// ARX identification (docs/protocols.md#arx):
//
//   A(q)·y(t) = q^(−nk)·B(q)·u(t) + e(t)
//   A = 1 + a₁q⁻¹ + … + a_na q^(−na),   B = b₁ + b₂q⁻¹ + … + b_nb q^(−nb+1)
//
// Least squares over one or several experiments (each contributes its own regression
// rows; no row spans two experiments), by orthogonal factorisations only, never the
// normal equations. The N×d regressor matrix Φ is never stored: its rows, with the
// output appended ([Φ | y]), are streamed in blocks of kArxBlockRows through Householder
// QR (Eigen), each block reduced together with the (d+1)×(d+1) triangular factor so far
// (TSQR); the result is [Φ | y] = Q·[R r; 0 ρ], so Qᵀy = (r, ρ) and RSS = ρ². The
// rank-revealing step — a complete orthogonal decomposition (column-pivoted QR) of the
// small d×d factor R, which has Φ's singular values — gives the rank, the solution (the
// minimum-norm one when deficient; then RSS = ρ² + ‖Rθ − r‖²) and the standard errors
// σ̂²·(ΦᵀΦ)⁻¹ = σ̂²·R⁻¹R⁻ᵀ (R⁺R⁺ᵀ when deficient), σ̂² = RSS/(N − d). A rank below the
// number of parameters is reported (e.g. an input that is not persistently exciting:
// a constant with nb ≥ 2, one sine with nb > 2); pivots below max(N, d)·ε of the
// largest count as zero.
// Memory: (kArxBlockRows + d + 1)·(d + 1) doubles, whatever N.
//
// Two model outputs, always named: the one-step-ahead prediction (past measured y)
// and the free-run simulation (past simulated y, only u from the data).
//
//   ArxModel m = fit_arx({{u, y}}, {2, 2, 1});
//   double r2 = r_squared(y, simulate(m, {u, y}), m.first_row());

#include <string>
#include <vector>

#include "core/r_squared.h"

namespace ipamacs::identification {

struct ArxOrders {
  int na = 1, nb = 1, nk = 1;
  /// Throws std::invalid_argument unless na ≥ 0, nb ≥ 1, nk ≥ 0 (and na + nb ≤ 100).
  void validate() const;
  std::string text() const;
};

struct Experiment {
  std::vector<double> u, y;
};

struct ArxModel {
  ArxOrders orders;
  std::vector<double> a, b;        ///< a₁…a_na, b₁…b_nb
  std::vector<double> a_se, b_se;  ///< standard errors
  double noise_variance = 0.0;     ///< σ̂² of the equation error
  double loss = 0.0;               ///< mean squared one-step residual on the estimation data
  long rows = 0;                   ///< regression rows used
  int rank = 0;                    ///< numerical rank of the regressor matrix
  int parameters = 0;              ///< na + nb
  bool rank_deficient() const { return rank < parameters; }
  /// First sample index with a full regressor: max(na, nk + nb − 1).
  int first_row() const;
  double aic() const;  ///< log(loss) + 2d/N
  double mdl() const;  ///< log(loss) + d·log(N)/N
};

/// Regression rows per block of the streaming QR.
constexpr long kArxBlockRows = 2048;

/// Throws std::invalid_argument (orders, experiments of unequal u/y length or too
/// short for the orders).
ArxModel fit_arx(const std::vector<Experiment>& experiments, const ArxOrders& orders);

namespace detail {
/// fit_arx with another block size (≥ 1; tests use tiny blocks to exercise the update).
ArxModel fit_arx_blocked(const std::vector<Experiment>& experiments, const ArxOrders& orders,
                         long block_rows);
}  // namespace detail

/// ŷ(t) from measured past y and u (one-step-ahead prediction); the first
/// first_row() samples are copied from y.
std::vector<double> predict(const ArxModel& model, const Experiment& e);
/// ŷ(t) from past simulated ŷ and measured u (free run); initial samples from y.
std::vector<double> simulate(const ArxModel& model, const Experiment& e);

/// R² = 1 − eᵀe / Σ(y − ȳ)² over samples [from, end) (docs/protocols.md#r2): the one R² of
/// core/r_squared.h (NaN without samples; 1 or 0 for a constant y).
using core::r_squared;

/// Residual analysis: autocorrelation ρ_k of ε (lags 1…L) and cross-correlation r_k of
/// ε with u (lags 0…L). Each is shown against the 95 % band ±1.96/√N of a white,
/// independent residual; the verdict uses the portmanteau statistics
/// Q = N·Σρ_k² ~ χ²(L) and S = N·Σr_k² ~ χ²(L+1) at the 1 % level (a max over 20 lags
/// against a 95 % band would fail a white residual two times in three).
struct ResidualAnalysis {
  int max_lag = 20;
  double band = 0.0;
  double max_autocorrelation = 0.0;
  double max_cross_correlation = 0.0;
  std::vector<double> autocorrelation;             ///< ρ_k, k = 1 … max_lag
  std::vector<double> cross_correlation;           ///< r_k, k = 0 … max_lag
  double q_auto = 0.0, q_cross = 0.0;              ///< portmanteau statistics
  double q_auto_limit = 0.0, q_cross_limit = 0.0;  ///< χ² 99 % quantiles
  bool white() const { return q_auto <= q_auto_limit; }
  bool independent() const { return q_cross <= q_cross_limit; }
  std::string verdict() const;
};
ResidualAnalysis analyse_residuals(const ArxModel& model, const std::vector<Experiment>& data,
                                   int max_lag = 20);

/// Every order up to the maxima (nk fixed to the maximum's nk … searched 0…nk), ranked
/// by the loss of the free-run simulation on the validation data (the estimation data
/// when none is given), with AIC and MDL on the estimation data.
struct OrderCandidate {
  ArxOrders orders;
  double validation_loss = 0.0;
  double validation_r2 = 0.0;
  double aic = 0.0, mdl = 0.0;
};
std::vector<OrderCandidate> select_orders(const std::vector<Experiment>& estimation,
                                          const std::vector<Experiment>& validation,
                                          const ArxOrders& maxima);

}  // namespace ipamacs::identification
