#include "identification/arx.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace ipamacs::identification {

void ArxOrders::validate() const {
  if (na < 0 || nb < 1 || nk < 0 || na + nb > 100) {
    throw std::invalid_argument("ARX orders need na >= 0, nb >= 1, nk >= 0, na + nb <= 100 (got " +
                                text() + ")");
  }
}

std::string ArxOrders::text() const {
  return "na=" + std::to_string(na) + " nb=" + std::to_string(nb) + " nk=" + std::to_string(nk);
}

int ArxModel::first_row() const { return std::max(orders.na, orders.nk + orders.nb - 1); }

double ArxModel::aic() const {
  return std::log(loss) + 2.0 * parameters / static_cast<double>(rows);
}

double ArxModel::mdl() const {
  return std::log(loss) + parameters * std::log(static_cast<double>(rows)) / rows;
}

namespace {

// Streaming QR of the augmented regressor matrix [Φ | y] (TSQR with a flat tree).
// Rows are written into a block below the current (d+1)×(d+1) triangular factor R̃ and
// [R̃; block] is Householder-factored in place; its top rows are the next R̃. Since every
// step is an orthogonal transformation of the rows, the final R̃ is the R factor of the
// whole N×(d+1) matrix (up to row signs), and Φ itself is never held in memory:
//
//   [Φ | y] = Q·R̃,   R̃ = [R  r]      R: d×d, r = (Qᵀy)[0..d), ρ² = RSS of the LS fit
//                       [0  ρ]      (plus ‖Rθ − r‖² when R is rank-deficient).
class StreamingQr {
 public:
  StreamingQr(int width, long block_rows)
      : width_(width),
        block_rows_(block_rows),
        stack_(Eigen::MatrixXd::Zero(width + block_rows, width)) {}

  /// Rows [width, width + block_rows) of the stack take the next regression rows.
  long room() const { return block_rows_ - filled_; }
  long next_row() const { return width_ + filled_; }
  Eigen::MatrixXd& stack() { return stack_; }
  void added(long rows) {
    filled_ += rows;
    if (filled_ == block_rows_) reduce();
  }

  /// The triangular factor of every row added so far.
  Eigen::MatrixXd factor() {
    if (filled_ > 0) reduce();
    return stack_.topRows(width_).triangularView<Eigen::Upper>();
  }

 private:
  void reduce() {
    Eigen::Ref<Eigen::MatrixXd> rows = stack_.topRows(width_ + filled_);
    const Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(rows);  // in place
    // Below the diagonal of the top rows Eigen left the Householder vectors: clear them so
    // the top rows are R̃ again for the next block.
    stack_.topRows(width_).triangularView<Eigen::StrictlyLower>().setZero();
    filled_ = 0;
  }

  int width_;
  long block_rows_;
  Eigen::MatrixXd stack_;
  long filled_ = 0;
};

}  // namespace

namespace detail {

ArxModel fit_arx_blocked(const std::vector<Experiment>& experiments, const ArxOrders& orders,
                         long block_rows) {
  orders.validate();
  if (block_rows < 1) throw std::invalid_argument("ARX block_rows must be >= 1");
  ArxModel m;
  m.orders = orders;
  m.parameters = orders.na + orders.nb;
  const int start = m.first_row();
  long rows = 0;
  for (const Experiment& e : experiments) {
    if (e.u.size() != e.y.size()) throw std::invalid_argument("input and output lengths differ");
    if (static_cast<long>(e.y.size()) <= start) continue;
    rows += static_cast<long>(e.y.size()) - start;
  }
  if (rows < 2L * m.parameters) {
    throw std::invalid_argument("too few samples for " + orders.text() + ": " +
                                std::to_string(rows) + " regression rows");
  }
  const int d = m.parameters;
  m.rows = rows;
  // Regressor rows of sample t: [−y(t−1) … −y(t−na), u(t−nk) … u(t−nk−nb+1) | y(t)],
  // written column by column into the stack (column-major: sequential copies). A block may
  // hold rows of two experiments, but every row uses the samples of one experiment only.
  StreamingQr qr(d + 1, std::min(block_rows, rows));
  for (const Experiment& e : experiments) {
    const long size = static_cast<long>(e.y.size());
    const Eigen::Map<const Eigen::VectorXd> y(e.y.data(), size);
    const Eigen::Map<const Eigen::VectorXd> u(e.u.data(), size);
    for (long t = start; t < size;) {
      const long n = std::min(size - t, qr.room());
      const long r = qr.next_row();
      Eigen::MatrixXd& s = qr.stack();
      for (int i = 0; i < orders.na; ++i) s.col(i).segment(r, n) = -y.segment(t - 1 - i, n);
      for (int j = 0; j < orders.nb; ++j) {
        s.col(orders.na + j).segment(r, n) = u.segment(t - orders.nk - j, n);
      }
      s.col(d).segment(r, n) = y.segment(t, n);
      t += n;
      qr.added(n);
    }
  }
  const Eigen::MatrixXd factor = qr.factor();
  const Eigen::MatrixXd r_phi = factor.topLeftCorner(d, d);
  const Eigen::VectorXd qty = factor.col(d).head(d);
  // Rank-revealing step on the small factor: R has the singular values of Φ, and the
  // complete orthogonal decomposition (column-pivoted QR, then a right orthogonal
  // transform when deficient) gives the minimum-norm solution and R⁺. Rank tolerance:
  // pivots below max(N, d)·ε of the largest count as zero (the MATLAB rank() / NumPy
  // matrix_rank convention). Eigen's default, d·ε, misses dependencies that rounding of
  // the data already blurs to ~1e-15 (a sampled sine obeys u(t) = 2cos(ω)·u(t−1) − u(t−2)
  // only to within a few ε·|u|, so nb > 2 on it looked full rank).
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(d, d);
  cod.setThreshold(static_cast<double>(std::max<long>(rows, d)) *
                   std::numeric_limits<double>::epsilon());
  cod.compute(r_phi);
  m.rank = static_cast<int>(cod.rank());
  const Eigen::VectorXd theta = cod.solve(qty);
  const double rss = factor(d, d) * factor(d, d) + (r_phi * theta - qty).squaredNorm();
  m.noise_variance = rss / std::max<long>(1, rows - d);
  // σ̂²·(ΦᵀΦ)⁻¹ = σ̂²·R⁻¹R⁻ᵀ (R⁺R⁺ᵀ, the pseudo-inverse, when deficient).
  const Eigen::MatrixXd r_pinv = cod.pseudoInverse();
  const Eigen::MatrixXd cov = m.noise_variance * (r_pinv * r_pinv.transpose());
  m.loss = rss / rows;
  for (int i = 0; i < orders.na; ++i) {
    m.a.push_back(theta(i));
    m.a_se.push_back(std::sqrt(std::max(0.0, cov(i, i))));
  }
  for (int j = 0; j < orders.nb; ++j) {
    m.b.push_back(theta(orders.na + j));
    m.b_se.push_back(std::sqrt(std::max(0.0, cov(orders.na + j, orders.na + j))));
  }
  return m;
}

}  // namespace detail

ArxModel fit_arx(const std::vector<Experiment>& experiments, const ArxOrders& orders) {
  return detail::fit_arx_blocked(experiments, orders, kArxBlockRows);
}

namespace {

std::vector<double> run(const ArxModel& m, const Experiment& e, bool free_run) {
  const ArxOrders& o = m.orders;
  std::vector<double> yh(e.y.size());
  const std::size_t start = std::min<std::size_t>(m.first_row(), e.y.size());
  for (std::size_t t = 0; t < start; ++t) yh[t] = e.y[t];
  const std::vector<double>& past = free_run ? yh : e.y;
  for (std::size_t t = start; t < e.y.size(); ++t) {
    double v = 0.0;
    for (int i = 0; i < o.na; ++i) v -= m.a[i] * past[t - 1 - i];
    for (int j = 0; j < o.nb; ++j) v += m.b[j] * e.u[t - o.nk - j];
    yh[t] = v;
  }
  return yh;
}

double correlation(const std::vector<double>& x, const std::vector<double>& y, int lag) {
  // Normalised sample correlation of x(t) and y(t − lag), zero means assumed.
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t t = 0; t < x.size(); ++t) {
    sxx += x[t] * x[t];
    syy += y[t] * y[t];
    if (static_cast<long>(t) - lag >= 0) sxy += x[t] * y[t - lag];
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

}  // namespace

std::vector<double> predict(const ArxModel& m, const Experiment& e) { return run(m, e, false); }
std::vector<double> simulate(const ArxModel& m, const Experiment& e) { return run(m, e, true); }

std::string ResidualAnalysis::verdict() const {
  std::ostringstream s;
  s << (white() ? "residuals look white" : "residuals are correlated (model misses dynamics)")
    << "; "
    << (independent() ? "no correlation with the input"
                      : "residuals correlate with the input (try other orders or delay)")
    << " (Q = " << q_auto << " vs " << q_auto_limit << ", S = " << q_cross << " vs "
    << q_cross_limit << " at 1 %; largest |rho| " << max_autocorrelation << ", |r| "
    << max_cross_correlation << " against the 95 % band +-" << band << ")";
  return s.str();
}

ResidualAnalysis analyse_residuals(const ArxModel& m, const std::vector<Experiment>& data,
                                   int max_lag) {
  ResidualAnalysis r;
  r.max_lag = max_lag;
  std::vector<double> eps, u;
  for (const Experiment& e : data) {
    const std::vector<double> yh = predict(m, e);
    double mean_u = 0;
    for (double v : e.u) mean_u += v;
    mean_u /= std::max<std::size_t>(1, e.u.size());
    for (std::size_t t = m.first_row(); t < e.y.size(); ++t) {
      eps.push_back(e.y[t] - yh[t]);
      u.push_back(e.u[t] - mean_u);
    }
  }
  double mean_e = 0;
  for (double v : eps) mean_e += v;
  mean_e /= std::max<std::size_t>(1, eps.size());
  for (double& v : eps) v -= mean_e;
  const double n = static_cast<double>(std::max<std::size_t>(1, eps.size()));
  r.band = 1.96 / std::sqrt(n);
  for (int lag = 1; lag <= max_lag; ++lag) {
    const double rho = correlation(eps, eps, lag);
    r.autocorrelation.push_back(rho);
    r.max_autocorrelation = std::max(r.max_autocorrelation, std::fabs(rho));
    r.q_auto += n * rho * rho;
  }
  for (int lag = 0; lag <= max_lag; ++lag) {
    const double c = correlation(eps, u, lag);
    r.cross_correlation.push_back(c);
    r.max_cross_correlation = std::max(r.max_cross_correlation, std::fabs(c));
    r.q_cross += n * c * c;
  }
  // χ² quantile by Wilson–Hilferty: k·(1 − 2/(9k) + z·√(2/(9k)))³, z₀.₉₉ = 2.326.
  auto chi2_99 = [](double k) {
    const double c = 2.0 / (9.0 * k);
    return k * std::pow(1.0 - c + 2.326 * std::sqrt(c), 3);
  };
  r.q_auto_limit = chi2_99(max_lag);
  r.q_cross_limit = chi2_99(max_lag + 1);
  return r;
}

std::vector<OrderCandidate> select_orders(const std::vector<Experiment>& estimation,
                                          const std::vector<Experiment>& validation,
                                          const ArxOrders& maxima) {
  maxima.validate();
  const std::vector<Experiment>& val = validation.empty() ? estimation : validation;
  std::vector<OrderCandidate> out;
  for (int na = 0; na <= maxima.na; ++na) {
    for (int nb = 1; nb <= maxima.nb; ++nb) {
      for (int nk = 0; nk <= maxima.nk; ++nk) {
        const ArxOrders o{na, nb, nk};
        ArxModel m;
        try {
          m = fit_arx(estimation, o);
        } catch (const std::invalid_argument&) {
          continue;
        }
        OrderCandidate c;
        c.orders = o;
        c.aic = m.aic();
        c.mdl = m.mdl();
        double se = 0, r2 = 0;
        long n = 0;
        for (const Experiment& e : val) {
          const std::vector<double> yh = simulate(m, e);
          for (std::size_t t = m.first_row(); t < e.y.size(); ++t, ++n) {
            se += (e.y[t] - yh[t]) * (e.y[t] - yh[t]);
          }
          r2 += r_squared(e.y, yh, m.first_row());
        }
        c.validation_loss = n ? se / n : INFINITY;
        if (!std::isfinite(c.validation_loss)) c.validation_loss = INFINITY;
        c.validation_r2 = r2 / val.size();
        out.push_back(c);
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const OrderCandidate& x, const OrderCandidate& y) {
    return x.validation_loss < y.validation_loss;
  });
  return out;
}

}  // namespace ipamacs::identification
