#include "model/rig_file.h"

#include <toml++/toml.h>

#include <cctype>
#include <fstream>
#include <sstream>
#include <string_view>
#include <vector>

namespace ipamacs::model {
namespace {

std::string where(const std::string& source, const toml::source_region& region) {
  return source + ":" + std::to_string(region.begin.line) + ":" +
         std::to_string(region.begin.column) + ": ";
}

// One table's keys and where their values go.
class Binder {
 public:
  Binder(std::string table, const std::string& source)
      : table_(std::move(table)), source_(source) {}
  Binder& number(const char* key, double* target) {
    entries_.push_back({key, target, nullptr, nullptr, nullptr});
    return *this;
  }
  Binder& integer(const char* key, std::int64_t* target) {
    entries_.push_back({key, nullptr, target, nullptr, nullptr});
    return *this;
  }
  Binder& integer32(const char* key, std::int32_t* target) {
    entries_.push_back({key, nullptr, nullptr, target, nullptr});
    return *this;
  }
  Binder& boolean(const char* key, bool* target) {
    entries_.push_back({key, nullptr, nullptr, nullptr, target});
    return *this;
  }
  bool has(std::string_view key) const {
    for (const Entry& e : entries_) {
      if (key == e.key) return true;
    }
    return false;
  }

  // Applies every key of `table`; `skip` lists keys that belong to someone else.
  void apply(const toml::table& table, const std::vector<std::string>& skip = {}) const {
    for (const auto& [key, node] : table) {
      const std::string k(key.str());
      bool skipped = false;
      for (const std::string& s : skip) skipped = skipped || s == k;
      if (skipped) continue;
      const Entry* entry = nullptr;
      for (const Entry& e : entries_) {
        if (k == e.key) entry = &e;
      }
      if (!entry) {
        std::string known;
        for (const Entry& e : entries_) known += std::string(known.empty() ? "" : ", ") + e.key;
        throw RigFileError(where(source_, key.source()) + "unknown key '" + k + "' in [" + table_ +
                           "] (expected one of: " + known + ")");
      }
      store(*entry, k, node);
    }
  }

 private:
  struct Entry {
    const char* key;
    double* number;
    std::int64_t* integer;
    std::int32_t* integer32;
    bool* boolean;
  };

  void store(const Entry& e, const std::string& key, const toml::node& node) const {
    const std::string at = where(source_, node.source()) + "[" + table_ + "] " + key + ": ";
    if (e.number) {
      if (auto v = node.value<double>(); v && (node.is_floating_point() || node.is_integer())) {
        *e.number = *v;
        return;
      }
      throw RigFileError(at + "expected a number");
    }
    if (e.integer || e.integer32) {
      if (!node.is_integer()) throw RigFileError(at + "expected an integer");
      const std::int64_t v = *node.value<std::int64_t>();
      if (e.integer) {
        *e.integer = v;
      } else {
        if (v < INT32_MIN || v > INT32_MAX) throw RigFileError(at + "out of 32-bit range");
        *e.integer32 = static_cast<std::int32_t>(v);
      }
      return;
    }
    if (!node.is_boolean()) throw RigFileError(at + "expected true or false");
    *e.boolean = *node.value<bool>();
  }

  std::string table_;
  const std::string& source_;
  std::vector<Entry> entries_;
};

struct Sections {
  std::vector<std::pair<std::string, Binder>> tables;
};

Sections bind(StageParams& s, const std::string& source) {
  DriveParams& d = s.drive;
  Sections out;
  out.tables.emplace_back("stage", Binder("stage", source)
                                       .number("servo_cycle_s", &s.units.cycle_s)
                                       .number("supply_v", &s.supply_v)
                                       .number("counts_per_rev", &s.counts_per_rev)
                                       .number("travel_mm", &s.travel_mm)
                                       .number("max_velocity_mm_s", &s.max_velocity_mm_s)
                                       .number("acceleration_mm_s2", &s.acceleration_mm_s2));
  out.tables.emplace_back("motor",
                          Binder("motor", source)
                              .number("resistance_ohm", &d.resistance_ohm)
                              .number("inductance_h", &d.inductance_h)
                              .number("back_emf_v_s_per_rad", &d.back_emf_v_s_per_rad)
                              .number("torque_constant_nm_per_a", &d.torque_constant_nm_per_a)
                              .number("rotor_inertia_kg_m2", &d.rotor_inertia_kg_m2));
  out.tables.emplace_back("screw", Binder("screw", source)
                                       .number("pitch_rev_per_mm", &d.pitch_rev_per_mm)
                                       .number("mass_kg", &d.screw_mass_kg)
                                       .number("radius_m", &d.screw_radius_m));
  out.tables.emplace_back("friction",
                          Binder("friction", source)
                              .number("viscous_nm_s_per_rad", &d.friction.viscous_nm_s_per_rad)
                              .number("coulomb_nm", &d.friction.coulomb_nm)
                              .number("static_nm", &d.friction.static_nm));
  out.tables.emplace_back("dead_zone", Binder("dead_zone", source)
                                           .number("upper_v", &d.dead_zone.upper_v)
                                           .number("lower_v", &d.dead_zone.lower_v));
  out.tables.emplace_back("backlash",
                          Binder("backlash", source)
                              .number("velocity_rad_s", &d.velocity_backlash_rad_s)
                              .number("lost_motion_mm", &d.lost_motion_mm)
                              .number("carriage_hold_force_n", &d.carriage_hold_force_n));
  out.tables.emplace_back("servo", Binder("servo", source)
                                       .integer32("kp", &s.servo.kp)
                                       .integer32("ki", &s.servo.ki)
                                       .integer32("kd", &s.servo.kd)
                                       .integer32("kvff", &s.servo.kvff)
                                       .integer32("kaff", &s.servo.kaff)
                                       .integer32("kout", &s.servo.kout)
                                       .integer32("bias", &s.servo.bias)
                                       .integer("integration_limit", &s.servo.integration_limit)
                                       .integer32("output_limit", &s.servo.output_limit));
  out.tables.emplace_back(
      "integrator", Binder("integrator", source)
                        .number("relative_tolerance", &s.integrator.relative_tolerance)
                        .number("atol_current_a", &s.integrator.atol_current_a)
                        .number("atol_omega_rad_s", &s.integrator.atol_omega_rad_s)
                        .number("atol_angle_rad", &s.integrator.atol_angle_rad)
                        .number("max_step_s", &s.integrator.max_step_s)
                        .boolean("exact_linear_segments", &s.integrator.exact_linear_segments));
  return out;
}

const toml::table* sub_table(const toml::table& parent, const std::string& key,
                             const std::string& source, const std::string& path) {
  const toml::node* node = parent.get(key);
  if (!node) return nullptr;
  if (!node->is_table())
    throw RigFileError(where(source, node->source()) + path + " must be a table");
  return node->as_table();
}

}  // namespace

Axis parse_axis(const std::string& name) {
  if (name.size() == 1) {
    switch (std::tolower(static_cast<unsigned char>(name[0]))) {
      case 'x':
        return Axis::kX;
      case 'y':
        return Axis::kY;
      case 'z':
        return Axis::kZ;
    }
  }
  throw std::invalid_argument("unknown axis '" + name + "' (expected x, y or z)");
}

char axis_name(Axis axis) { return "xyz"[static_cast<int>(axis)]; }

StageParams parse_stage_params(const std::string& text, const std::string& source, Axis axis) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw RigFileError(where(source, e.source()) + std::string(e.description()));
  }
  StageParams params = default_stage_params(axis == Axis::kZ);
  Sections sections = bind(params, source);
  for (const auto& [name, binder] : sections.tables) {
    if (const toml::table* t = sub_table(root, name, source, "[" + name + "]")) binder.apply(*t);
  }
  const std::string a(1, axis_name(axis));
  if (const toml::table* axes = sub_table(root, "axes", source, "[axes]")) {
    if (const toml::table* mine = sub_table(*axes, a, source, "[axes." + a + "]")) {
      Binder axis_keys("axes." + a, source);
      axis_keys.number("carried_mass_kg", &params.drive.carried_mass_kg)
          .boolean("vertical", &params.drive.vertical);
      std::vector<std::string> section_names;
      for (const auto& [name, binder] : sections.tables) section_names.push_back(name);
      axis_keys.apply(*mine, section_names);
      Sections axis_sections = bind(params, source);
      for (const auto& [name, binder] : axis_sections.tables) {
        const std::string path = "[axes." + a + "." + name + "]";
        if (const toml::table* t = sub_table(*mine, name, source, path)) binder.apply(*t);
      }
    }
  }
  try {
    params.validate();
  } catch (const std::invalid_argument& e) {
    throw RigFileError(source + ": axis " + a + ": " + e.what());
  }
  return params;
}

StageParams load_stage_params(const std::string& path, Axis axis) {
  std::ifstream in(path);
  if (!in) throw RigFileError(path + ": cannot open rig file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_stage_params(text.str(), path, axis);
}

}  // namespace ipamacs::model
