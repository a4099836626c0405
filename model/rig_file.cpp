#include "model/rig_file.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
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
  using Store = std::function<void(const toml::node&, const std::string& at)>;

  Binder(std::string table, const std::string& source)
      : table_(std::move(table)), source_(source) {}
  Binder& number(const char* key, double* target) {
    return bind(key, [target](const toml::node& node, const std::string& at) {
      if (!(node.is_floating_point() || node.is_integer())) {
        throw RigFileError(at + "expected a number");
      }
      *target = *node.value<double>();
    });
  }
  Binder& integer(const char* key, std::int64_t* target) {
    return bind(key, [target](const toml::node& node, const std::string& at) {
      if (!node.is_integer()) throw RigFileError(at + "expected an integer");
      *target = *node.value<std::int64_t>();
    });
  }
  Binder& integer32(const char* key, std::int32_t* target) {
    return bind(key, [target](const toml::node& node, const std::string& at) {
      if (!node.is_integer()) throw RigFileError(at + "expected an integer");
      const std::int64_t v = *node.value<std::int64_t>();
      if (v < INT32_MIN || v > INT32_MAX) throw RigFileError(at + "out of 32-bit range");
      *target = static_cast<std::int32_t>(v);
    });
  }
  Binder& boolean(const char* key, bool* target) {
    return bind(key, [target](const toml::node& node, const std::string& at) {
      if (!node.is_boolean()) throw RigFileError(at + "expected true or false");
      *target = *node.value<bool>();
    });
  }
  /// A string converted by `convert`, whose std::invalid_argument becomes a located error.
  Binder& text(const char* key, std::function<void(const std::string&)> convert) {
    return bind(key, [convert](const toml::node& node, const std::string& at) {
      if (!node.is_string()) throw RigFileError(at + "expected a string");
      try {
        convert(*node.value<std::string>());
      } catch (const std::invalid_argument& e) {
        throw RigFileError(at + e.what());
      }
    });
  }

  // Applies every key of `table`; `skip` lists keys that belong to someone else.
  void apply(const toml::table& table, const std::vector<std::string>& skip = {}) const {
    for (const auto& [key, node] : table) {
      const std::string k(key.str());
      if (std::find(skip.begin(), skip.end(), k) != skip.end()) continue;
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
      entry->store(node, where(source_, node.source()) + "[" + table_ + "] " + k + ": ");
    }
  }

 private:
  struct Entry {
    const char* key;
    Store store;
  };
  Binder& bind(const char* key, Store store) {
    entries_.push_back({key, std::move(store)});
    return *this;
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

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw RigFileError(where(source, e.source()) + std::string(e.description()));
  }
}

StageParams stage_from_table(const toml::table& root, const std::string& source, Axis axis) {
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
          .boolean("vertical", &params.drive.vertical)
          .text("backend", [](const std::string&) {});  // hw/rig reads it
      std::vector<std::string> section_names{"gcs", "analog"};  // hw/rig's tables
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

void bind_channel(const toml::table& sensor, const std::string& name, SensorChannelParams& c,
                  const std::string& source) {
  const toml::table* t = sub_table(sensor, name, source, "[sensor." + name + "]");
  if (!t) return;
  Binder(std::string("sensor.") + name, source)
      .number("a2", &c.calibration.a2)
      .number("a1", &c.calibration.a1)
      .number("a0", &c.calibration.a0)
      .number("l_ofs_mm", &c.calibration.l_ofs_mm)
      .number("slope_v_per_mn_mm", &c.calibration.slope_v_per_mn_mm)
      .number("offset_v_per_mn", &c.calibration.offset_v_per_mn)
      .number("crosstalk", &c.calibration.crosstalk)
      .number("amplifier_offset_v", &c.amplifier_offset_v)
      .number("resonance_hz", &c.beam.resonance_hz)
      .number("damping_ratio", &c.beam.damping_ratio)
      .apply(*t, {"noise", "drift"});
  if (const toml::table* n = sub_table(*t, "noise", source, "[sensor." + name + ".noise]")) {
    Binder("sensor." + name + ".noise", source)
        .number("sigma_mn", &c.noise.sigma_mn)
        .number("mean10_reduction", &c.noise.mean10_reduction)
        .number("spike_rate_hz", &c.noise.spike_rate_hz)
        .number("spike_amplitude_mn", &c.noise.spike_amplitude_mn)
        .number("spike_decay_s", &c.noise.spike_decay_s)
        .number("ar_coefficient", &c.noise.ar_coefficient)
        .apply(*n);
  }
  if (const toml::table* d = sub_table(*t, "drift", source, "[sensor." + name + ".drift]")) {
    Binder("sensor." + name + ".drift", source)
        .boolean("enabled", &c.drift.enabled)
        .number("amplitude_mn", &c.drift.amplitude_mn)
        .number("time_constant_s", &c.drift.time_constant_s)
        .number("amplitude_scatter_frac", &c.drift.amplitude_scatter_frac)
        .number("random_walk_mn_per_sqrt_s", &c.drift.random_walk_mn_per_sqrt_s)
        .apply(*d);
  }
}

}  // namespace

StageParams parse_stage_params(const std::string& text, const std::string& source, Axis axis) {
  return stage_from_table(parse_toml(text, source), source, axis);
}

namespace {

std::string read_file(const std::string& path);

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
      node.visit([&](auto&& value) { base.insert_or_assign(key, std::move(value)); });
    }
  }
}

// `[rig] base = "other.toml"` (relative to this file): that file first, this one on top.
toml::table resolve_base(toml::table root, const std::string& source, int depth) {
  const toml::node* base = root.at_path("rig.base").node();
  if (!base) return root;
  if (!base->is_string()) {
    throw RigFileError(where(source, base->source()) + "[rig] base: expected a file name");
  }
  if (depth > 8) throw RigFileError(where(source, base->source()) + "[rig] base: nested too deep");
  std::string path = *base->value<std::string>();
  const std::size_t slash = source.find_last_of('/');
  if (!path.empty() && path[0] != '/' && slash != std::string::npos) {
    path = source.substr(0, slash + 1) + path;
  }
  toml::table merged = resolve_base(parse_toml(read_file(path), path), path, depth + 1);
  merge_into(merged, std::move(root));
  return merged;
}

}  // namespace

RigParams parse_rig_params(const std::string& text, const std::string& source) {
  const toml::table root = resolve_base(parse_toml(text, source), source, 0);
  RigParams rig = default_rig_params();
  for (Axis a : {Axis::kX, Axis::kY, Axis::kZ}) {
    rig.stages[static_cast<int>(a)] = stage_from_table(root, source, a);
  }
  std::int64_t seed = static_cast<std::int64_t>(rig.seed);
  std::string ignored;
  if (const toml::table* t = sub_table(root, "rig", source, "[rig]")) {
    Binder("rig", source)
        .text("name", [&](const std::string&) {})
        .text("description", [&](const std::string&) {})
        .text("backend", [&](const std::string& b) { rig.backend = b; })
        .text("base", [&](const std::string&) {})  // resolved above
        .integer("seed", &seed)
        .apply(*t);
  }
  if (seed < 0) throw RigFileError(source + ": [rig] seed must be >= 0");
  rig.seed = static_cast<std::uint64_t>(seed);
  if (const toml::table* t = sub_table(root, "sensor", source, "[sensor]")) {
    std::int64_t bits = rig.sensor.adc.bits;
    Binder("sensor", source)
        .number("sample_rate_hz", &rig.sensor.sample_rate_hz)
        .boolean("noise", &rig.sensor.noise_enabled)
        .integer("adc_bits", &bits)
        .number("adc_range_v", &rig.sensor.adc.range_v)
        .apply(*t, {"x", "z"});
    rig.sensor.adc.bits = static_cast<int>(bits);
    bind_channel(*t, "x", rig.sensor.x, source);
    bind_channel(*t, "z", rig.sensor.z, source);
  }
  if (const toml::table* t = sub_table(root, "camera", source, "[camera]")) {
    Binder("camera", source).number("motion_lag_s", &rig.camera.motion_lag_s).apply(*t);
  }
  if (const toml::table* t = sub_table(root, "environment", source, "[environment]")) {
    EnvironmentParams& e = rig.environment;
    Binder("environment", source)
        .text("kind", [&](const std::string& name) { e.kind = parse_environment_kind(name); })
        .number("surface_z0_mm", &e.surface_z0_mm)
        .number("wedge_angle_deg", &e.wedge_angle_deg)
        .number("friction_coefficient", &e.friction_coefficient)
        .number("contact_stiffness_mn_per_mm", &e.contact_stiffness_mn_per_mm)
        .number("contact_damping_mn_s_per_mm", &e.contact_damping_mn_s_per_mm)
        .number("friction_velocity_mm_s", &e.friction_velocity_mm_s)
        .number("weight_mass_mg", &e.weight_mass_mg)
        .number("weight_pickup_z_mm", &e.weight_pickup_z_mm)
        .number("gravity_m_s2", &e.gravity_m_s2)
        .number("weight_wire_length_mm", &e.weight_wire_length_mm)
        .number("weight_swing_rad", &e.weight_swing_rad)
        .number("weight_swing_decay_s", &e.weight_swing_decay_s)
        .number("probe_z_mm", &e.probe_z_mm)
        .number("pad_z_mm", &e.pad_z_mm)
        .number("pad_stiffness_mn_per_mm", &e.pad_stiffness_mn_per_mm)
        .number("pad_adhesion_per_load", &e.pad_adhesion_per_load)
        .number("pad_adhesion_time_constant_s", &e.pad_adhesion_time_constant_s)
        .number("pad_friction_coefficient", &e.pad_friction_coefficient)
        .number("pad_reference_velocity_mm_s", &e.pad_reference_velocity_mm_s)
        .apply(*t);
  }
  try {
    rig.validate();
  } catch (const std::invalid_argument& e) {
    throw RigFileError(source + ": " + e.what());
  }
  return rig;
}

namespace {
std::string read_file(const std::string& path) {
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
}  // namespace

StageParams load_stage_params(const std::string& path, Axis axis) {
  return parse_stage_params(read_file(path), path, axis);
}

RigParams load_rig_params(const std::string& path) {
  return parse_rig_params(read_file(path), path);
}

toml::table load_rig_toml(const std::string& path) {
  return resolve_base(parse_toml(read_file(path), path), path, 0);
}

std::string rig_file_where(const toml::node& node, const std::string& fallback_source) {
  const toml::source_region& r = node.source();
  const std::string source = r.path && !r.path->empty() ? *r.path : fallback_source;
  return where(source, r);
}

}  // namespace ipamacs::model
