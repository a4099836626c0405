#include "model/rig_table.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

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
  std::string path = *base->value<std::string>();
  const std::size_t slash = source.find_last_of('/');
  if (!path.empty() && path[0] != '/' && slash != std::string::npos) {
    path = source.substr(0, slash + 1) + path;
  }
  toml::table merged = resolve_base(parse_rig_toml(read_rig_text(path), path), path, depth + 1);
  merge_into(merged, std::move(root));
  return merged;
}

}  // namespace

std::string read_rig_text(const std::string& path) {
  // Only regular files of sane size (a base = "/dev/zero" must not hang the parser).
  std::error_code ec;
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

std::vector<std::string> rig_setup_names(const std::string& path) {
  const toml::table merged = resolve_base(parse_rig_toml(read_rig_text(path), path), path, 0);
  std::vector<std::string> names;
  if (const toml::table* setups = merged["setups"].as_table()) {
    for (auto&& [name, node] : *setups) names.emplace_back(name.str());
  }
  return names;
}

toml::table load_rig_toml(const std::string& path) {
  return resolve_rig_base(parse_rig_toml(read_rig_text(path), path), path);
}

std::string rig_file_where(const toml::node& node, const std::string& fallback_source) {
  return core::toml_where(node.source(), fallback_source);
}

}  // namespace ipamacs::model
