#include "identification/rig_overlay.h"

#include <filesystem>
#include <sstream>

namespace ipamacs::identification {

std::string overlay_base_path(const std::string& base_rig, const std::string& out_file) {
  namespace fs = std::filesystem;
  const fs::path rig_abs = fs::absolute(base_rig).lexically_normal();
  const fs::path out_dir = fs::absolute(out_file).parent_path();
  const std::string rel = rig_abs.lexically_relative(out_dir).string();
  if (rel.empty() || rel.rfind("../..", 0) == 0) return rig_abs.string();
  return rel;
}

std::vector<RigOverlayTable> group_rig_values(
    const std::vector<std::pair<std::string, double>>& dotted) {
  std::vector<RigOverlayTable> tables;
  for (const auto& [key, value] : dotted) {
    const std::size_t dot = key.rfind('.');
    const std::string table = dot == std::string::npos ? std::string() : key.substr(0, dot);
    const std::string name = dot == std::string::npos ? key : key.substr(dot + 1);
    RigOverlayTable* t = nullptr;
    for (RigOverlayTable& c : tables) {
      if (c.name == table) t = &c;
    }
    if (!t) {
      tables.push_back({table, {}});
      t = &tables.back();
    }
    t->values.emplace_back(name, value);
  }
  return tables;
}

std::string rig_overlay_text(const std::vector<std::string>& comment, const std::string& base_rig,
                             const std::vector<RigOverlayTable>& tables,
                             const model::RigFitUncertainty* fit) {
  std::ostringstream o;
  o.precision(8);
  for (const std::string& line : comment) o << "# " << line << "\n";
  o << "[rig]\nbase = \"" << base_rig << "\"\n";
  for (const RigOverlayTable& t : tables) {
    o << "\n[" << t.name << "]\n";
    for (const auto& [key, value] : t.values) o << key << " = " << value << "\n";
  }
  if (fit && !fit->keys.empty()) {
    const std::size_t p = fit->keys.size();
    const auto list = [&](const double* v, std::size_t n) {
      o << "[";
      for (std::size_t i = 0; i < n; ++i) o << (i ? ", " : "") << v[i];
      o << "]";
    };
    o << "\n# The fit's uncertainty (docs/file_formats.md#fit-table): `tune --variants-from` "
         "samples\n# plants from it. Covariance = diag(std_errors)·correlation·diag(std_errors).\n"
         "[fit]\nkeys = [";
    for (std::size_t i = 0; i < p; ++i) o << (i ? ", " : "") << "\"" << fit->keys[i] << "\"";
    o << "]\nvalues = ";
    list(fit->values.data(), p);
    o << "\nstd_errors = ";
    list(fit->std_errors.data(), p);
    o << "\ncorrelation = [";
    for (std::size_t i = 0; i < p; ++i) {
      o << (i ? ", " : "");
      list(fit->correlation.data() + i * p, p);
    }
    o << "]\n";
  }
  return o.str();
}

}  // namespace ipamacs::identification
