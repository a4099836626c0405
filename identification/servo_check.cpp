#include "identification/servo_check.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

#include "identification/arx.h"

namespace ipamacs::identification {

ServoTrace servo_trace_from_log(const LogTable& log) {
  ServoTrace t;
  const auto& e = log.column(log.find("error_counts"));
  const auto& v = log.column(log.find("velocity_raw"));
  const auto& a = log.column(log.find("accel_raw"));
  const auto& m = log.column(log.find("motor_command"));
  for (std::size_t k = 0; k < e.size(); ++k) {
    t.error_counts.push_back(std::llround(e[k]));
    t.velocity_raw.push_back(std::llround(v[k]));
    t.accel_raw.push_back(std::llround(a[k]));
    t.command.push_back(m[k]);
  }
  return t;
}

ServoReplay replay_servo(const ServoTrace& t, const pmd::ServoGains& gains) {
  pmd::ServoFilter filter(gains);
  std::vector<double> replica;
  ServoReplay r;
  for (std::size_t k = 0; k < t.error_counts.size(); ++k) {
    const double m = filter.update(t.error_counts[k], t.velocity_raw[k], t.accel_raw[k]);
    replica.push_back(m);
    r.identical += m == t.command[k];
  }
  r.samples = static_cast<long>(replica.size());
  r.r2 = r_squared(t.command, replica);
  return r;
}

ServoGainEstimate estimate_servo_gains(const ServoTrace& t, std::int32_t output_limit) {
  const std::size_t n = t.error_counts.size();
  std::vector<std::size_t> use;
  for (std::size_t k = 1; k < n; ++k) {
    if (std::fabs(t.command[k]) < output_limit) use.push_back(k);
  }
  if (use.size() < 20) throw std::invalid_argument("too few unsaturated samples to estimate gains");
  Eigen::MatrixXd phi(static_cast<long>(use.size()), 6);
  Eigen::VectorXd m(static_cast<long>(use.size()));
  std::vector<double> sum(n, 0.0);
  double s = 0;
  for (std::size_t k = 0; k < n; ++k) sum[k] = (s += static_cast<double>(t.error_counts[k]));
  for (std::size_t r = 0; r < use.size(); ++r) {
    const std::size_t k = use[r];
    const double e = static_cast<double>(t.error_counts[k]);
    phi(r, 0) = e;
    phi(r, 1) = e - static_cast<double>(t.error_counts[k - 1]);
    phi(r, 2) = sum[k] / 256.0;
    phi(r, 3) = static_cast<double>(t.velocity_raw[k]) / (4.0 * 65536.0);
    phi(r, 4) = static_cast<double>(t.accel_raw[k]) / (8.0 * 65536.0);
    phi(r, 5) = 1.0;
    m(r) = t.command[k];
  }
  const Eigen::VectorXd g = phi.colPivHouseholderQr().solve(m);
  ServoGainEstimate est;
  est.kp = g(0);
  est.kd = g(1);
  est.ki = g(2);
  est.kvff = g(3);
  est.kaff = g(4);
  est.bias = g(5);
  est.samples_used = static_cast<long>(use.size());
  const Eigen::VectorXd fit = phi * g;
  std::vector<double> y(m.data(), m.data() + m.size()), y_hat(fit.data(), fit.data() + fit.size());
  est.r2 = r_squared(y, y_hat);
  return est;
}

}  // namespace ipamacs::identification
