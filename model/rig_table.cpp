#include "model/rig_table.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/data_dir.h"

namespace ipamacs::model {

void raise_rig_file_error(const std::string& message) { throw RigFileError(message); }

namespace {

// Child tables override the base's key by key (recursively); other values replace.
// Moves, not copies: a copied toml++ node forgets where it came from, and every error
// message needs file:line:column, also for a table that a base file merged underneath.
void merge_into(toml::table& base, toml::table&& child) {
  for (auto&& [key, node] : child) {
    toml::node* existing = base.get(key);
    if (existing && existing->is_table() && node.is_table()) {
      merge_into(*existing->as_table(), std::move(*node.as_table()));
    } else if (node.is_table()) {
      base.insert_or_assign(key, std::move(*node.as_table()));
    } else if (node.is_array()) {
      base.insert_or_assign(key, std::move(*node.as_array()));
    } else {
      const toml::key& k = key;  // C++17 lambdas cannot capture a structured binding (clang)
      node.visit([&](auto&& value) { base.insert_or_assign(k, std::move(value)); });
    }
  }
}

// `[rig] base = "other.toml"` (relative to this file): that file first, this one on top.
toml::table resolve_base(toml::table root, const std::string& source, int depth) {
  const toml::node* base = root.at_path("rig.base").node();
  if (!base) return root;
  if (!base->is_string()) {
    throw RigFileError(rig_file_where(*base, source) + "[rig] base: expected a file name");
  }
  if (depth > 8) throw RigFileError(rig_file_where(*base, source) + "[rig] base: nested too deep");
  const std::string name = *base->value<std::string>();
  std::string path = name;
  const std::size_t slash = source.find_last_of('/');
  if (!path.empty() && path[0] != '/' && slash != std::string::npos) {
    path = source.substr(0, slash + 1) + path;
  }
  // Not beside this file: the ipamacs data root (core/data_dir.h), so that
  // base = "data/rig/reference.toml" works from any folder.
  std::error_code ec;
  if (!name.empty() && name[0] != '/' && !std::filesystem::exists(path, ec)) {
    const std::string shared = core::data_file(name);
    if (!core::data_root().empty() && std::filesystem::exists(shared, ec)) {
      path = shared;
    } else {
      throw RigFileError(
          rig_file_where(*base, source) + "[rig] base = \"" + name + "\": no such rig file (not " +
          path + (core::data_root().empty() ? "" : ", not " + shared + " in the ipamacs data") +
          ")");
    }
  }
  toml::table merged = resolve_base(parse_rig_toml(read_rig_text(path), path), path, depth + 1);
  merge_into(merged, std::move(root));
  return merged;
}

}  // namespace

std::string read_rig_text(const std::string& path) {
  // Only regular files of sane size (a base = "/dev/zero" must not hang the parser).
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw RigFileError(path + ": no such rig file");
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw RigFileError(path + ": cannot open rig file (not a regular file)");
  }
  if (std::filesystem::file_size(path, ec) > (1u << 20)) {
    throw RigFileError(path + ": rig file larger than 1 MiB");
  }
  std::ifstream in(path);
  if (!in) throw RigFileError(path + ": cannot open rig file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

toml::table parse_rig_toml(const std::string& text, const std::string& source) {
  return core::parse_toml(text, source, raise_rig_file_error);
}

toml::table resolve_rig_base(toml::table root, const std::string& source) {
  toml::table merged = resolve_base(std::move(root), source, 0);
  // The setups: checked, the selected one merged over everything, then removed, so the
  // readers of the rig see one plain rig.
  toml::node* setups = merged.get("setups");
  if (setups && !setups->is_table()) {
    throw RigFileError(rig_file_where(*setups, source) +
                       "setups: expected tables [setups.<name>.<table>]");
  }
  std::string known;
  if (setups) {
    for (auto&& [name, node] : *setups->as_table()) {
      if (!node.is_table()) {
        throw RigFileError(rig_file_where(node, source) + "setups." + std::string(name.str()) +
                           ": expected a table of rig tables, [setups." + std::string(name.str()) +
                           ".<table>]");
      }
      known += (known.empty() ? "" : ", ") + std::string(name.str());
    }
  }
  if (const toml::node* select = merged.at_path("rig.setup").node()) {
    if (!select->is_string()) {
      throw RigFileError(rig_file_where(*select, source) + "[rig] setup: expected a setup name");
    }
    const std::string name = *select->value<std::string>();
    toml::node* chosen = setups ? setups->as_table()->get(name) : nullptr;
    if (!chosen) {
      throw RigFileError(rig_file_where(*select, source) + "[rig] setup = \"" + name +
                         "\": no [setups." + name + "] in the rig file (" +
                         (known.empty() ? "it has no setups" : "its setups: " + known) + ")");
    }
    toml::table tables = std::move(*chosen->as_table());
    merged.erase("setups");
    merge_into(merged, std::move(tables));
  } else {
    merged.erase("setups");
  }
  return merged;
}

std::vector<std::string> split_rig_key(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (;;) {
    const std::size_t dot = key.find('.', from);
    parts.push_back(key.substr(from, dot - from));
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  return parts;
}

void set_rig_number(toml::table& root, const std::string& key, double v) {
  const std::vector<std::string> parts = split_rig_key(key);
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) n = &t->insert_or_assign(parts[i], toml::table{}).first->second;
    if (!n->is_table()) {
      throw std::invalid_argument(key + ": '" + parts[i] + "' is not a table");
    }
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), v);
}

std::optional<RigFitUncertainty> rig_fit_uncertainty(const toml::table& root,
                                                     const std::string& source) {
  const toml::node* node = root.get("fit");
  if (!node) return std::nullopt;
  const std::string at = rig_file_where(*node, source);
  const toml::table* t = node->as_table();
  if (!t) throw RigFileError(at + "fit: expected the table [fit]");
  RigFitUncertainty u;
  u.where = at;
  const auto list = [&](const char* name) -> const toml::array& {
    const toml::node* n = t->get(name);
    if (!n || !n->is_array()) {
      throw RigFileError((n ? rig_file_where(*n, source) : at) + "[fit] " + name +
                         ": expected a list");
    }
    return *n->as_array();
  };
  for (const toml::node& k : list("keys")) {
    if (!k.is_string()) {
      throw RigFileError(rig_file_where(k, source) + "[fit] keys: expected dotted key names");
    }
    u.keys.push_back(*k.value<std::string>());
  }
  const std::size_t p = u.keys.size();
  const auto numbers = [&](const toml::array& a, const std::string& what, std::vector<double>& out,
                           double lo) {
    if (a.size() != p) {
      throw RigFileError(rig_file_where(a, source) + "[fit] " + what + ": expected " +
                         std::to_string(p) + " numbers, one per key");
    }
    for (const toml::node& x : a) {
      const double v = x.value<double>().value_or(NAN);
      if (!x.is_number() || !std::isfinite(v) || v < lo) {
        throw RigFileError(rig_file_where(x, source) + "[fit] " + what + ": expected a finite" +
                           (lo == 0 ? " number ≥ 0" : " number"));
      }
      out.push_back(v);
    }
  };
  numbers(list("values"), "values", u.values, -HUGE_VAL);
  numbers(list("std_errors"), "std_errors", u.std_errors, 0.0);
  const toml::array& c = list("correlation");
  if (c.size() != p) {
    throw RigFileError(rig_file_where(c, source) + "[fit] correlation: expected " +
                       std::to_string(p) + " rows");
  }
  for (const toml::node& row : c) {
    if (!row.is_array()) {
      throw RigFileError(rig_file_where(row, source) + "[fit] correlation: expected rows");
    }
    numbers(*row.as_array(), "correlation row", u.correlation, -1.0);
  }
  for (std::size_t i = 0; i < p; ++i) {
    for (std::size_t j = 0; j < p; ++j) {
      const double r = u.correlation[i * p + j];
      const bool ok = i == j ? std::fabs(r - 1.0) < 1e-9
                             : r <= 1.0 && std::fabs(r - u.correlation[j * p + i]) < 1e-9;
      if (!ok) {
        throw RigFileError(rig_file_where(*c.get(i), source) +
                           "[fit] correlation: expected a symmetric matrix with 1 on the "
                           "diagonal and entries in [-1, 1] (row " +
                           std::to_string(i + 1) + ", column " + std::to_string(j + 1) + ")");
      }
    }
  }
  return u;
}

std::vector<std::string> rig_setup_names(const std::string& named) {
  const std::string path = core::find_input(named);
  const toml::table merged = resolve_base(parse_rig_toml(read_rig_text(path), path), path, 0);
  std::vector<std::string> names;
  if (const toml::table* setups = merged["setups"].as_table()) {
    for (auto&& [name, node] : *setups) names.emplace_back(name.str());
  }
  return names;
}

toml::table load_rig_toml(const std::string& named) {
  const std::string path = core::find_input(named);
  return resolve_rig_base(parse_rig_toml(read_rig_text(path), path), path);
}

std::string rig_file_where(const toml::node& node, const std::string& fallback_source) {
  return core::toml_where(node.source(), fallback_source);
}

}  // namespace ipamacs::model
