#pragma once
// Plant variants for robust tuning (`ipamacs tune --variants N`, docs/protocols.md#tuning):
// copies of one rig with chosen numeric keys drawn from ranges, so that gains are judged over
// the plants identification leaves open rather than on one.
//
// Ranges file (`--variant-ranges FILE.toml`): TOML, one dotted rig key per entry with a
// two-number [low, high], in tables or as dotted keys:
//     command_path.latency_s = [0.0113, 0.0210]
//     [environment]
//     contact_stiffness_mn_per_mm = [700, 1300]
// Keys are those of the rig as the task sees it (after its setup is merged:
// `sensor.z.l_ofs_mm`, not `setups.wedge.sensor.z.l_ofs_mm`).
//
// Sampling: a Latin hypercube of N points, seeded: each key's range is cut into N equal strata
// and every stratum is used once, in a random order per key (a pseudo-random generator seeded by
// `seed`, std::mt19937_64), a uniform point inside each; keys whose range spans a decade or
// more (low > 0) are sampled in log scale. So N = 8 variants cover every key's range evenly,
// which independent uniform draws do not. Each variant is the rig's merged table with the keys
// set, read by model::rig_params_from_table (its checks apply).
//
// Errors: std::runtime_error "file:line:column: ..." for a value that is not a two-number
// range, low > high, or a key the rig does not know (with the reader's message); N outside
// 1…1000 std::invalid_argument.
//
//   auto ranges = load_variant_ranges("data/variants/published_30pct.toml");
//   std::vector<PlantVariant> v = make_variants(table, "published.toml", ranges, 8, 1);
#include <toml++/toml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "model/rig_table.h"
#include "tuning/tuner.h"

namespace ipamacs::tuning {

struct VariantRange {
  std::string key;  ///< dotted rig key
  double low = 0.0, high = 0.0;
  std::string where;  ///< "file:line:column" of the entry
};

/// Reads a ranges file (see above). Throws std::runtime_error with the location.
std::vector<VariantRange> parse_variant_ranges(const std::string& text, const std::string& source);
std::vector<VariantRange> load_variant_ranges(const std::string& path);

/// N variants drawn from a fit's uncertainty (the [fit] table a fitted rig file carries,
/// model/rig_table.h; `tune --variants-from FITTED.toml`): x = μ + L·z, z ~ N(0, I) seeded
/// (std::mt19937_64), L·Lᵀ = Σ = diag(σ)·R·diag(σ) from the eigendecomposition of Σ (Eigen;
/// negative eigenvalues of a rounded R clamped to 0, so a correlation of ±1 is allowed). A draw
/// the rig reader refuses (outside a key's physical range, a check across keys) is drawn again,
/// up to 100 times, then std::runtime_error says which variant and why. Keys must be keys of
/// the task's rig (plain dotted keys: a fit of setups.* keys has none to give).
std::vector<PlantVariant> sample_fit_variants(const toml::table& rig_table,
                                              const std::string& source,
                                              const model::RigFitUncertainty& fit, int n,
                                              std::uint64_t seed);

/// The variants a command line asks for (`tune` and `validate`: --variants N with one of
/// --variant-ranges RANGES or --variants-from FITTED): make_variants over the ranges file, or
/// sample_fit_variants over the fitted file's [fit] table; none for N = 0. Throws
/// std::invalid_argument for N > 0 with neither or both files, a file without N, or a fitted
/// file without a [fit] table.
std::vector<PlantVariant> variants_from_files(const toml::table& rig_table,
                                              const std::string& source, int n,
                                              const std::string& ranges_file,
                                              const std::string& fitted_file, std::uint64_t seed);

/// N variants of the rig whose merged table is `rig_table` (`source` names it in messages),
/// "v1"…"vN", each with `about` listing its values. Throws as described above.
std::vector<PlantVariant> make_variants(const toml::table& rig_table, const std::string& source,
                                        const std::vector<VariantRange>& ranges, int n,
                                        std::uint64_t seed);

}  // namespace ipamacs::tuning
