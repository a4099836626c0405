#include "tuning/variants.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include "core/input_file.h"
#include "core/number_format.h"
#include "core/toml_reader.h"
#include "model/rig_file.h"
#include "model/rig_table.h"
#include "model/rig_toml.h"

namespace ipamacs::tuning {
namespace {

void raise(const std::string& m) { throw std::runtime_error(m); }

void collect(const toml::table& t, const std::string& prefix, const std::string& source,
             std::vector<VariantRange>& out) {
  for (auto&& [k, node] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = node.as_table()) {
      collect(*sub, key, source, out);
      continue;
    }
    const std::string where = core::toml_where(node.source(), source);
    const toml::array* a = node.as_array();
    if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number()) {
      raise(where + key + ": expected a range [low, high] of two numbers");
    }
    VariantRange r;
    r.key = key;
    r.low = (*a)[0].value<double>().value_or(NAN);
    r.high = (*a)[1].value<double>().value_or(NAN);
    r.where = where;
    if (!std::isfinite(r.low) || !std::isfinite(r.high) || r.low > r.high) {
      raise(where + key + " = [" + core::toml_number_text(r.low) + ", " +
            core::toml_number_text(r.high) + "]: expected finite low ≤ high");
    }
    out.push_back(r);
  }
}

}  // namespace

std::vector<VariantRange> parse_variant_ranges(const std::string& text, const std::string& source) {
  const toml::table t = core::parse_toml(text, source, raise);
  std::vector<VariantRange> out;
  collect(t, "", source, out);
  if (out.empty()) raise(source + ": no ranges (KEY = [low, high])");
  return out;
}

std::vector<VariantRange> load_variant_ranges(const std::string& path) {
  return parse_variant_ranges(core::read_input_file(path, {1 << 20, "ranges file"}), path);
}

std::vector<PlantVariant> make_variants(const toml::table& rig_table, const std::string& source,
                                        const std::vector<VariantRange>& ranges, int n,
                                        std::uint64_t seed) {
  if (n < 1 || n > 1000) throw std::invalid_argument("--variants must be in 1…1000");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Latin hypercube: per key a permutation of the strata.
  std::vector<std::vector<double>> u(ranges.size(),
                                     std::vector<double>(static_cast<std::size_t>(n)));
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    std::vector<int> strata(static_cast<std::size_t>(n));
    std::iota(strata.begin(), strata.end(), 0);
    std::shuffle(strata.begin(), strata.end(), rng);
    for (int i = 0; i < n; ++i) {
      u[k][static_cast<std::size_t>(i)] = (strata[static_cast<std::size_t>(i)] + unit(rng)) / n;
    }
  }
  std::vector<PlantVariant> out;
  for (int i = 0; i < n; ++i) {
    toml::table t = rig_table;
    PlantVariant v;
    v.name = "v" + std::to_string(i + 1);
    for (std::size_t k = 0; k < ranges.size(); ++k) {
      const VariantRange& r = ranges[k];
      const double x = u[k][static_cast<std::size_t>(i)];
      const bool log_scale = r.low > 0 && r.high / r.low >= 10.0;
      const double value = r.low == r.high ? r.low
                           : log_scale     ? r.low * std::pow(r.high / r.low, x)
                                           : r.low + x * (r.high - r.low);
      try {
        model::set_rig_number(t, r.key, value);
      } catch (const std::invalid_argument& e) {
        raise(r.where + e.what());
      }
      v.about += (v.about.empty() ? "" : ", ") + r.key + " = " + core::format("%.4g", value);
    }
    try {
      v.rig = model::rig_params_from_table(t, source);
    } catch (const std::exception& e) {
      raise(ranges.front().where + "variant " + v.name + " (" + v.about + "): " + e.what());
    }
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<PlantVariant> sample_fit_variants(const toml::table& rig_table,
                                              const std::string& source,
                                              const model::RigFitUncertainty& fit, int n,
                                              std::uint64_t seed) {
  if (n < 1 || n > 1000) throw std::invalid_argument("--variants must be in 1…1000");
  const auto p = static_cast<Eigen::Index>(fit.keys.size());
  if (p == 0) raise(fit.where + "[fit]: no keys to draw");
  Eigen::MatrixXd cov(p, p);
  for (Eigen::Index i = 0; i < p; ++i) {
    for (Eigen::Index j = 0; j < p; ++j) {
      cov(i, j) = fit.std_errors[static_cast<std::size_t>(i)] *
                  fit.correlation[static_cast<std::size_t>(i * p + j)] *
                  fit.std_errors[static_cast<std::size_t>(j)];
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::MatrixXd l =
      eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<PlantVariant> out;
  for (int i = 0; i < n; ++i) {
    std::string last_error;
    for (int attempt = 0; attempt < 100; ++attempt) {
      Eigen::VectorXd z(p);
      for (Eigen::Index k = 0; k < p; ++k) z(k) = normal(rng);
      const Eigen::VectorXd x = l * z;
      toml::table t = rig_table;
      PlantVariant v;
      v.name = "v" + std::to_string(i + 1);
      for (Eigen::Index k = 0; k < p; ++k) {
        const std::size_t ks = static_cast<std::size_t>(k);
        const double value = fit.values[ks] + x(k);
        try {
          model::set_rig_number(t, fit.keys[ks], value);
        } catch (const std::invalid_argument& e) {
          raise(fit.where + "[fit] " + e.what());
        }
        v.about +=
            (v.about.empty() ? "" : ", ") + fit.keys[ks] + " = " + core::format("%.4g", value);
      }
      try {
        v.rig = model::rig_params_from_table(t, source);
      } catch (const std::exception& e) {
        last_error = e.what();
        continue;  // outside a physical range: draw again
      }
      out.push_back(std::move(v));
      break;
    }
    if (out.size() != static_cast<std::size_t>(i) + 1) {
      raise(fit.where + "[fit]: variant v" + std::to_string(i + 1) +
            ": 100 draws refused by the rig reader, the last: " + last_error);
    }
  }
  return out;
}

std::vector<PlantVariant> variants_from_files(const toml::table& rig_table,
                                              const std::string& source, int n,
                                              const std::string& ranges_file,
                                              const std::string& fitted_file, std::uint64_t seed) {
  if (n == 0) {
    if (!ranges_file.empty() || !fitted_file.empty()) {
      throw std::invalid_argument(
          "--variant-ranges / --variants-from: give the number of variants, --variants N");
    }
    return {};
  }
  if (ranges_file.empty() == fitted_file.empty()) {
    throw std::invalid_argument("--variants " + std::to_string(n) +
                                ": give where they come from, either --variant-ranges "
                                "FILE.toml or --variants-from FITTED.toml");
  }
  if (!ranges_file.empty()) {
    return make_variants(rig_table, source, load_variant_ranges(ranges_file), n, seed);
  }
  const auto u = model::rig_fit_uncertainty(model::load_rig_toml(fitted_file), fitted_file);
  if (!u) {
    throw std::invalid_argument(
        "--variants-from " + fitted_file +
        ": no [fit] table (the uncertainty `fit motor --out` / `fit rig --out` write; a fit "
        "to published ranges has none: use --variant-ranges)");
  }
  return sample_fit_variants(rig_table, source, *u, n, seed);
}

}  // namespace ipamacs::tuning
