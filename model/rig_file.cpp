#include "model/rig_file.h"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string_view>
#include <vector>

#include "core/data_dir.h"
#include "model/rig_toml.h"

namespace ipamacs::model {

namespace {

std::string where(const toml::source_region& region, const std::string& fallback) {
  return core::toml_where(region, fallback);
}

// Where each value that the file gave came from: "file:line:column: " and "[table] key = v",
// so that checks across several values (after the per-axis tables have overridden the common
// ones) still point at a line of the file.
struct Origin {
  std::string at;
  std::string label;
};
using Origins = std::map<const void*, Origin>;

// "axis.x.stage" for the table [axis.x.stage]: the chain of single sub-tables under `key`.
std::string table_chain(std::string key, const toml::node& node) {
  const toml::node* n = &node;
  while (n->is_table() && n->as_table()->size() == 1 && n->as_table()->begin()->second.is_table()) {
    const toml::table& t = *n->as_table();
    const toml::node* child = t.get(t.cbegin()->first.str());
    key += "." + std::string(t.cbegin()->first.str());
    n = child;
  }
  return key;
}

constexpr double kTwoPi = 6.283185307179586;
constexpr std::int64_t kMaxRegister = 0x7fffffff;  // TrajectoryGenerator::kMaxRegister
// The PMD processor needs 102.4 µs per enabled axis (docs/model.md#rig: 409.6 µs with 4 axes).
constexpr double kMinServoCycleS = 102.4e-6;
// The sampled servo loop needs this many cycles per mechanical time constant (see
// check_stage): the reference gains lose stability at ≈ 1.2 ms in the linearised loop,
// and a 10 ms cycle ends in a following-error stop.
constexpr double kCyclesPerTimeConstant = 10.0;

// The key catalogue being collected (rig_params_from_table's `keys`), per thread so that
// readers in parallel threads do not see each other's.
thread_local std::vector<RigKeyInfo>* t_keys = nullptr;

// One table's keys and where their values go.
class Binder {
 public:
  using Store =
      std::function<void(const toml::node&, const std::string& at, const std::string& label)>;

  Binder(std::string table, const std::string& source, Origins* origins = nullptr)
      : table_(std::move(table)), source_(source), origins_(origins) {}
  Binder& number(const char* key, double* target, RigRange range) {
    catalogue(key, RigKeyInfo::Kind::kNumber, &range, target);
    return bind(
        key, target,
        [target, range](const toml::node& node, const std::string& at, const std::string& label) {
          *target = rig_quantity(node, at + label, range);
        });
  }
  /// A whole number in [lo, hi] stored as double (counts_per_rev).
  Binder& whole(const char* key, double* target, RigRange range) {
    catalogue(key, RigKeyInfo::Kind::kWhole, &range, target);
    return bind(
        key, target,
        [target, range](const toml::node& node, const std::string& at, const std::string& label) {
          const double v = rig_quantity(node, at + label, range);
          if (v != std::floor(v)) {
            throw RigFileError(at + label + " = " + rig_number_text(v) + ": expected " +
                               range.text());
          }
          *target = v;
        });
  }
  template <typename Int>
  Binder& integer(const char* key, Int* target, std::int64_t lo, std::int64_t hi,
                  const std::string& what, const std::string& why = {}) {
    catalogue(key, RigKeyInfo::Kind::kInteger, nullptr, nullptr);
    return bind(
        key, target, [=](const toml::node& node, const std::string& at, const std::string& label) {
          const std::string range = what + " in [" + std::to_string(lo) + ", " +
                                    std::to_string(hi) + "]" +
                                    (why.empty() ? "" : " (" + why + ")");
          if (!node.is_integer()) throw RigFileError(at + label + ": expected an integer");
          const std::int64_t v = *node.value<std::int64_t>();
          if (v < lo || v > hi) {
            throw RigFileError(at + label + " = " + std::to_string(v) + ": expected " + range);
          }
          *target = static_cast<Int>(v);
        });
  }
  Binder& boolean(const char* key, bool* target) {
    catalogue(key, RigKeyInfo::Kind::kBoolean, nullptr, nullptr);
    return bind(key, target,
                [target](const toml::node& node, const std::string& at, const std::string& label) {
                  if (!node.is_boolean())
                    throw RigFileError(at + label + ": expected true or false");
                  *target = *node.value<bool>();
                });
  }
  /// A string converted by `convert`, whose std::invalid_argument becomes a located error.
  Binder& text(const char* key, std::function<void(const std::string&)> convert) {
    catalogue(key, RigKeyInfo::Kind::kText, nullptr, nullptr);
    return bind(key, nullptr,
                [convert](const toml::node& node, const std::string& at, const std::string& label) {
                  if (!node.is_string()) throw RigFileError(at + label + ": expected a string");
                  try {
                    convert(*node.value<std::string>());
                  } catch (const std::invalid_argument& e) {
                    throw RigFileError(at + label + ": " + e.what());
                  }
                });
  }
  /// Sub-tables of this table that the caller (or hw/) reads.
  Binder& tables(std::vector<std::string> names) {
    tables_ = std::move(names);
    return *this;
  }

  // Applies every key of `table`: known keys are stored, known sub-tables left to their
  // readers, anything else (a misspelt key or table) is an error at its location.
  void apply(const toml::table& table) const {
    for (const auto& [key, node] : table) {
      const std::string k(key.str());
      if (std::find(tables_.begin(), tables_.end(), k) != tables_.end()) continue;
      const Entry* entry = nullptr;
      for (const Entry& e : entries_) {
        if (k == e.key) entry = &e;
      }
      if (!entry) {
        std::string keys, tables;
        for (const Entry& e : entries_) keys += std::string(keys.empty() ? "" : ", ") + e.key;
        for (const std::string& t : tables_) {
          tables += std::string(tables.empty() ? "" : ", ") + "[" + table_ + "." + t + "]";
        }
        if (node.is_table()) {
          throw RigFileError(where(key.source(), source_) + "unknown table '[" + table_ + "." +
                             table_chain(k, node) + "]' (" +
                             (tables.empty() ? "[" + table_ + "] has no tables; its keys: " + keys
                                             : "expected one of: " + tables) +
                             ")");
        }
        throw RigFileError(where(key.source(), source_) + "unknown key '" + k + "' in [" + table_ +
                           "] (expected one of: " + keys + (tables.empty() ? "" : "; tables ") +
                           tables + ")");
      }
      const std::string at = where(node.source(), source_);
      const std::string label = "[" + table_ + "] " + k;
      entry->store(node, at, label);
      if (origins_ && entry->target) {
        std::string shown = label;
        if (node.is_number()) shown += " = " + rig_number_text(*node.value<double>());
        (*origins_)[entry->target] = {at, shown};
      }
    }
  }

 private:
  struct Entry {
    const char* key;
    const void* target;
    Store store;
  };
  // Only the Binders of tables the file has are made, so the catalogue lists those tables.
  // The value the target holds now, before this table is applied, is what the reader uses
  // when the file does not give the key.
  void catalogue(const char* key, RigKeyInfo::Kind kind, const RigRange* range,
                 const double* target) const {
    if (!t_keys) return;
    RigKeyInfo info;
    info.key = table_ + "." + key;
    info.kind = kind;
    if (range) info.range = *range;
    if (target) info.value = *target;
    for (const RigKeyInfo& k : *t_keys) {
      if (k.key == info.key) return;  // [stage] etc. are read once per axis
    }
    t_keys->push_back(std::move(info));
  }
  Binder& bind(const char* key, const void* target, Store store) {
    entries_.push_back({key, target, std::move(store)});
    return *this;
  }

  std::string table_;
  const std::string& source_;
  Origins* origins_;
  std::vector<std::string> tables_;
  std::vector<Entry> entries_;
};

const std::vector<std::string> kStageTables{"stage",     "motor",    "screw", "friction",
                                            "dead_zone", "backlash", "servo", "integrator"};

std::vector<std::pair<std::string, Binder>> bind_stage(StageParams& s, const std::string& source,
                                                       const std::string& prefix,
                                                       Origins* origins) {
  using R = RigRange;
  DriveParams& d = s.drive;
  const std::string divides = "the drive model divides by it";
  std::vector<std::pair<std::string, Binder>> out;
  auto table = [&](const char* name) -> Binder& {
    out.emplace_back(name, Binder(prefix + name, source, origins));
    return out.back().second;
  };
  table("stage")
      .number("servo_cycle_s", &s.units.cycle_s,
              R::between("a servo cycle", "s", kMinServoCycleS, HUGE_VAL, false, false,
                         "the PMD processor needs 102.4 µs per enabled axis: 409.6 µs with 4 "
                         "axes, docs/model.md#rig"))
      .number("supply_v", &s.supply_v, R::positive("a supply voltage", "V"))
      .whole("counts_per_rev", &s.counts_per_rev,
             R::between("a whole number of encoder counts", "counts/rev", 1,
                        std::numeric_limits<std::int32_t>::max(), false, false,
                        "the encoder counts in 32 bits"))
      .number("travel_mm", &s.travel_mm, R::positive("a travel", "mm"))
      .number("max_velocity_mm_s", &s.max_velocity_mm_s, R::positive("a velocity limit", "mm/s"))
      .number("acceleration_mm_s2", &s.acceleration_mm_s2, R::positive("an acceleration", "mm/s²"))
      .number("formula_acceleration_mm_s2", &s.formula_acceleration_mm_s2,
              R::non_negative("an acceleration", "mm/s²", "0: acceleration_mm_s2"))
      .number("force_acceleration_mm_s2", &s.force_acceleration_mm_s2,
              R::non_negative("an acceleration", "mm/s²", "0: acceleration_mm_s2"));
  table("motor")
      .number("resistance_ohm", &d.resistance_ohm, R::positive("a resistance", "Ω", divides))
      .number("inductance_h", &d.inductance_h, R::positive("an inductance", "H", divides))
      .number("back_emf_v_s_per_rad", &d.back_emf_v_s_per_rad,
              R::positive("a back-EMF constant", "V·s/rad"))
      .number("torque_constant_nm_per_a", &d.torque_constant_nm_per_a,
              R::positive("a torque constant", "N·m/A"))
      .number("rotor_inertia_kg_m2", &d.rotor_inertia_kg_m2,
              R::positive("an inertia", "kg·m²", divides));
  table("screw")
      .number("pitch_rev_per_mm", &d.pitch_rev_per_mm, R::positive("a pitch", "rev/mm", divides))
      .number("mass_kg", &d.screw_mass_kg, R::non_negative("a mass", "kg"))
      .number("radius_m", &d.screw_radius_m, R::non_negative("a radius", "m"));
  table("friction")
      .number("viscous_nm_s_per_rad", &d.friction.viscous_nm_s_per_rad,
              R::non_negative("a viscous friction coefficient", "N·m·s/rad"))
      .number("coulomb_nm", &d.friction.coulomb_nm, R::non_negative("a friction torque", "N·m"))
      .number("static_nm", &d.friction.static_nm, R::non_negative("a friction torque", "N·m"));
  table("dead_zone")
      .number("upper_v", &d.dead_zone.upper_v,
              R::non_negative("a dead-zone edge", "V", "U- <= 0 <= U+"))
      .number("lower_v", &d.dead_zone.lower_v,
              R::between("a dead-zone edge", "V", -HUGE_VAL, 0.0, false, false, "U- <= 0 <= U+"));
  table("backlash")
      .number("velocity_rad_s", &d.velocity_backlash_rad_s,
              R::non_negative("a dead band", "rad/s", "0: off"))
      .number("lost_motion_mm", &d.lost_motion_mm, R::non_negative("a lost motion", "mm", "0: off"))
      .number("carriage_hold_force_n", &d.carriage_hold_force_n, R::non_negative("a force", "N"));
  constexpr std::int64_t kGain = std::numeric_limits<std::int32_t>::max();
  table("servo")
      .integer("kp", &s.servo.kp, 0, kGain, "a gain")
      .integer("ki", &s.servo.ki, 0, kGain, "a gain")
      .integer("kd", &s.servo.kd, 0, kGain, "a gain")
      .integer("kvff", &s.servo.kvff, 0, kGain, "a gain")
      .integer("kaff", &s.servo.kaff, 0, kGain, "a gain")
      .integer("kout", &s.servo.kout, 0, pmd::kFixedOne, "an output scale", "65536 = 1")
      .integer("bias", &s.servo.bias, -32767, 32767, "a motor-command bias", "±32767 = ±100 % duty")
      .integer("integration_limit", &s.servo.integration_limit, 0,
               std::numeric_limits<std::int64_t>::max(), "a limit in counts·cycles",
               "0: integrator off")
      .integer("output_limit", &s.servo.output_limit, 0, 32767, "a motor-command limit",
               "32767 = 100 % duty");
  table("integrator")
      .number("relative_tolerance", &s.integrator.relative_tolerance,
              R::between("a relative tolerance", "", 0.0, 1.0, true, true))
      .number("atol_current_a", &s.integrator.atol_current_a,
              R::positive("an absolute tolerance", "A"))
      .number("atol_omega_rad_s", &s.integrator.atol_omega_rad_s,
              R::positive("an absolute tolerance", "rad/s"))
      .number("atol_angle_rad", &s.integrator.atol_angle_rad,
              R::positive("an absolute tolerance", "rad"))
      .number("max_step_s", &s.integrator.max_step_s,
              R::non_negative("a step", "s", "0: unlimited"))
      .boolean("exact_linear_segments", &s.integrator.exact_linear_segments);
  return out;
}

const toml::table* sub_table(const toml::table& parent, const std::string& key,
                             const std::string& source, const std::string& path) {
  const toml::node* node = parent.get(key);
  if (!node) return nullptr;
  if (!node->is_table())
    throw RigFileError(where(node->source(), source) + path + " must be a table");
  return node->as_table();
}

// Every top-level table and every [axes.<a>] is a known one (the contents are checked by
// their readers: the Binders here, hw/ for [daq] and [axes.<a>.gcs|analog]).
void check_tables(const toml::table& root, const std::string& source) {
  static const std::vector<std::string> kTop{
      "rig",         "stage", "motor",        "screw",         "friction", "dead_zone",
      "backlash",    "servo", "integrator",   "axes",          "sensor",   "camera",
      "environment", "daq",   "command_path", "contact_layer", "fit"};
  std::string known;
  for (const std::string& t : kTop) known += std::string(known.empty() ? "" : ", ") + "[" + t + "]";
  for (const auto& [key, node] : root) {
    const std::string k(key.str());
    if (std::find(kTop.begin(), kTop.end(), k) != kTop.end()) continue;
    if (node.is_table()) {
      throw RigFileError(where(key.source(), source) + "unknown table '[" + table_chain(k, node) +
                         "]' (known: " + known + ")");
    }
    throw RigFileError(where(key.source(), source) + "unknown key '" + k +
                       "' outside any table (keys belong in one of: " + known + ")");
  }
  rig_fit_uncertainty(root, source);  // [fit]: checked here, used by `tune --variants-from`
  const toml::table* axes = sub_table(root, "axes", source, "[axes]");
  if (!axes) return;
  for (const auto& [key, node] : *axes) {
    const std::string k(key.str());
    if (k == "x" || k == "y" || k == "z") continue;
    throw RigFileError(where(key.source(), source) +
                       (node.is_table() ? "unknown table '[axes." + table_chain(k, node) + "]'"
                                        : "unknown key '" + k + "' in [axes]") +
                       " (expected one of: [axes.x], [axes.y], [axes.z])");
  }
}

// The first of `candidates` that the file gave, as "file:line:column: [table] key = v: ";
// the file and the axis when none was given (the defaults disagree with a given value).
std::string origin_of(const Origins& origins, std::initializer_list<const void*> candidates,
                      const std::string& source, const std::string& axis) {
  for (const void* c : candidates) {
    const auto it = origins.find(c);
    if (it != origins.end()) return it->second.at + it->second.label + ": ";
  }
  return source + ": axis " + axis + ": ";
}

// Checks across the values of one axis, after the per-axis tables have overridden the common
// ones: what the PMD's integer registers can hold, what the sampled servo loop needs and what
// the motor can do.
void check_stage(const StageParams& p, const Origins& o, const std::string& source,
                 const std::string& a) {
  const DriveParams& d = p.drive;
  const double T = p.units.cycle_s;
  const double cpm = p.counts_per_mm();
  const auto num = [](double v) { return rig_number_text(v); };
  auto fail = [&](std::initializer_list<const void*> at, const std::string& message) {
    throw RigFileError(origin_of(o, at, source, a) + message);
  };
  if (d.friction.static_nm < d.friction.coulomb_nm) {
    fail({&d.friction.static_nm, &d.friction.coulomb_nm},
         "expected a static friction >= the Coulomb friction " + num(d.friction.coulomb_nm) +
             " N·m of axis " + a + " (the carriage would break loose below its sliding torque)");
  }
  // Mechanical time constant τm = R·Jt/(Km·Ke + R·µ) of the linearised drive.
  const double jt = d.total_inertia_kg_m2();
  const double tau_m = d.resistance_ohm * jt /
                       (d.torque_constant_nm_per_a * d.back_emf_v_s_per_rad +
                        d.resistance_ohm * d.friction.viscous_nm_s_per_rad);
  const double max_cycle = tau_m / kCyclesPerTimeConstant;
  if (T > max_cycle) {
    fail({&p.units.cycle_s, &d.rotor_inertia_kg_m2, &d.resistance_ohm, &d.torque_constant_nm_per_a,
          &d.back_emf_v_s_per_rad},
         "expected a servo cycle <= " + num(max_cycle) + " s on axis " + a +
             " (the sampled servo loop needs >= 10 cycles per mechanical time constant "
             "R·Jt/(Km·Ke + R·µ) = " +
             num(tau_m) + " s; the servo cycle is " + num(T) + " s)");
  }
  // The PMD registers: velocity in 16.16 counts/cycle, acceleration in 16.16 counts/cycle²,
  // the target in counts, each in 32 bits (TrajectoryGenerator::kMaxRegister).
  const double v_unit = 1.0 / (pmd::kFixedOne * cpm * T);      // mm/s of one register unit
  const double a_unit = 1.0 / (pmd::kFixedOne * cpm * T * T);  // mm/s² of one register unit
  const std::string regs = " at " + num(cpm) + " counts/mm and a " + num(T) + " s servo cycle";
  const double half_travel_max = static_cast<double>(kMaxRegister) / cpm;
  if (0.5 * p.travel_mm > half_travel_max) {
    fail({&p.travel_mm, &p.counts_per_rev, &d.pitch_rev_per_mm},
         "expected a travel <= " + num(2 * half_travel_max) + " mm on axis " + a +
             " (the PMD position register holds ±2^31 counts" + regs + ")");
  }
  const double v_noload = p.supply_v / d.back_emf_v_s_per_rad / (kTwoPi * d.pitch_rev_per_mm);
  const double v_register = kMaxRegister * v_unit;
  const std::initializer_list<const void*> v_at{&p.max_velocity_mm_s,    &p.supply_v,
                                                &d.back_emf_v_s_per_rad, &p.units.cycle_s,
                                                &p.counts_per_rev,       &d.pitch_rev_per_mm};
  // The tighter of the two bounds first.
  const std::string v_register_text =
      "expected a velocity limit <= " + num(v_register) + " mm/s on axis " + a +
      " (the PMD velocity register, 16.16 counts/cycle in 32 bits, holds no more" + regs + ")";
  const std::string v_noload_text =
      "expected a velocity limit <= " + num(v_noload) + " mm/s on axis " + a +
      " (the motor's no-load speed supply_v/Ke = " + num(p.supply_v / d.back_emf_v_s_per_rad) +
      " rad/s at " + num(d.pitch_rev_per_mm) + " rev/mm)";
  if (p.max_velocity_mm_s > std::min(v_register, v_noload)) {
    fail(v_at, v_register < v_noload ? v_register_text : v_noload_text);
  }
  if (p.max_velocity_mm_s < 0.5 * v_unit) {
    fail(v_at, "expected a velocity limit >= " + num(0.5 * v_unit) + " mm/s on axis " + a +
                   " (smaller rounds to 0 in the PMD velocity register" + regs + ")");
  }
  const double stall_nm = d.torque_constant_nm_per_a * p.supply_v / d.resistance_ohm;
  const double a_stall = stall_nm / jt / (kTwoPi * d.pitch_rev_per_mm);
  const double a_register = kMaxRegister * a_unit;
  // The default acceleration and the per-mode ones (0 there: the default), each inside the
  // register and the stall torque.
  const std::array<std::pair<const double*, const char*>, 3> accelerations{
      {{&p.acceleration_mm_s2, "an acceleration"},
       {&p.formula_acceleration_mm_s2, "a formula acceleration"},
       {&p.force_acceleration_mm_s2, "a force acceleration"}}};
  for (const auto& [acc, what] : accelerations) {
    if (acc != &p.acceleration_mm_s2 && *acc == 0.0) continue;
    const std::string w(what);
    const std::initializer_list<const void*> a_at{acc,
                                                  &p.units.cycle_s,
                                                  &p.supply_v,
                                                  &d.rotor_inertia_kg_m2,
                                                  &d.resistance_ohm,
                                                  &p.counts_per_rev,
                                                  &d.pitch_rev_per_mm,
                                                  &d.carried_mass_kg};
    const std::string a_register_text =
        "expected " + w + " <= " + num(a_register) + " mm/s² on axis " + a +
        " (the PMD acceleration register, 16.16 counts/cycle² in 32 bits, holds no more" + regs +
        ")";
    const std::string a_stall_text = "expected " + w + " <= " + num(a_stall) + " mm/s² on axis " +
                                     a +
                                     " (the motor's stall torque Km·supply_v/R = " + num(stall_nm) +
                                     " N·m on the inertia Jt = " + num(jt) + " kg·m²)";
    if (*acc > std::min(a_register, a_stall)) {
      fail(a_at, a_register < a_stall ? a_register_text : a_stall_text);
    }
    if (*acc < 0.5 * a_unit) {
      fail(a_at, "expected " + w + " >= " + num(0.5 * a_unit) + " mm/s² on axis " + a +
                     " (smaller rounds to 0 in the PMD acceleration register" + regs + ")");
    }
  }
  if (d.vertical) {
    const double max_mass = stall_nm * kTwoPi * d.pitch_rev_per_mm * 1000.0 / d.gravity_m_s2;
    if (d.carried_mass_kg > max_mass) {
      fail({&d.carried_mass_kg, &d.vertical},
           "expected a carried mass <= " + num(max_mass) + " kg on vertical axis " + a +
               " (the motor's stall torque Km·supply_v/R = " + num(stall_nm) +
               " N·m must hold its weight through the screw)");
    }
  }
}

// Into `params` (the origins point at its fields).
void read_stage(const toml::table& root, const std::string& source, Axis axis, StageParams& params,
                Origins& o) {
  check_tables(root, source);
  params = default_stage_params(axis == Axis::kZ);
  for (const auto& [name, binder] : bind_stage(params, source, "", &o)) {
    if (const toml::table* t = sub_table(root, name, source, "[" + name + "]")) binder.apply(*t);
  }
  const std::string a(1, axis_name(axis));
  if (const toml::table* axes = sub_table(root, "axes", source, "[axes]")) {
    if (const toml::table* mine = sub_table(*axes, a, source, "[axes." + a + "]")) {
      std::vector<std::string> tables{"gcs", "analog"};  // hw/rig's tables
      for (const std::string& t : kStageTables) tables.push_back(t);
      Binder("axes." + a, source, &o)
          .number("carried_mass_kg", &params.drive.carried_mass_kg,
                  RigRange::non_negative("a mass", "kg"))
          .boolean("vertical", &params.drive.vertical)
          .text("backend", [](const std::string&) {})  // hw/rig reads it
          .tables(tables)
          .apply(*mine);
      for (const auto& [name, binder] : bind_stage(params, source, "axes." + a + ".", &o)) {
        const std::string path = "[axes." + a + "." + name + "]";
        if (const toml::table* t = sub_table(*mine, name, source, path)) binder.apply(*t);
      }
    }
  }
  check_stage(params, o, source, a);
  try {
    params.validate();  // a net under the checks above: they should leave nothing to find
  } catch (const std::invalid_argument& e) {
    throw RigFileError(source + ": axis " + a + ": " + e.what());
  }
}

StageParams stage_from_table(const toml::table& root, const std::string& source, Axis axis) {
  StageParams params;
  Origins origins;
  read_stage(root, source, axis, params, origins);
  return params;
}

void bind_channel(const toml::table& sensor, const std::string& name, SensorChannelParams& c,
                  const std::string& source) {
  using R = RigRange;
  const std::string path = "sensor." + name;
  const toml::table* t = sub_table(sensor, name, source, "[" + path + "]");
  if (!t) return;
  Binder(path, source)
      .number("a2", &c.calibration.a2, R::finite("a coefficient", "V/mm³"))
      .number("a1", &c.calibration.a1, R::finite("a coefficient", "V/mm²"))
      .number("a0", &c.calibration.a0, R::finite("a coefficient", "V/mm"))
      .number("l_ofs_mm", &c.calibration.l_ofs_mm, R::finite("a lever-arm offset", "mm"))
      .number("slope_v_per_mn_mm", &c.calibration.slope_v_per_mn_mm,
              R::finite("a slope", "V/(mN·mm)"))
      .number("offset_v_per_mn", &c.calibration.offset_v_per_mn, R::finite("an offset", "V/mN"))
      .number("crosstalk", &c.calibration.crosstalk,
              R::between("a crosstalk fraction", "", -1.0, 1.0, true, true))
      .number("amplifier_offset_v", &c.amplifier_offset_v, R::finite("an offset", "V"))
      .number("resonance_hz", &c.beam.resonance_hz, R::positive("a resonance", "Hz"))
      .number("amplifier_cutoff_hz", &c.amplifier_cutoff_hz,
              R::non_negative("a cutoff frequency", "Hz", "0: no amplifier low-pass"))
      .integer("amplifier_order", &c.amplifier_order, 1, 8, "a filter order")
      .number("damping_ratio", &c.beam.damping_ratio, R::non_negative("a damping ratio", ""))
      .tables({"noise", "drift"})
      .apply(*t);
  try {
    c.calibration.validate();
  } catch (const std::invalid_argument& e) {
    throw RigFileError(where(t->source(), source) + "[" + path + "]: " + e.what());
  }
  if (const toml::table* n = sub_table(*t, "noise", source, "[" + path + ".noise]")) {
    Binder(path + ".noise", source)
        .number("sigma_mn", &c.noise.sigma_mn, R::non_negative("a noise σ", "mN", "0: no noise"))
        .number("mean10_reduction", &c.noise.mean10_reduction,
                R::between("a σ reduction", "", 1.0, kWhiteMean10Reduction * (1.0 + 1e-12), true,
                           false, "sqrt(10) is white noise"))
        .number("spike_rate_hz", &c.noise.spike_rate_hz,
                R::between("a spike rate", "1/s", 0.0, c.noise.sample_rate_hz, false, false,
                           "at most one spike per noise sample; 0: off"))
        .number("spike_amplitude_mn", &c.noise.spike_amplitude_mn,
                R::non_negative("a spike amplitude", "mN"))
        .number("spike_decay_s", &c.noise.spike_decay_s, R::positive("a decay time", "s"))
        .number("ar_coefficient", &c.noise.ar_coefficient,
                R::between("an AR pole", "", 0.0, 1.0, false, true))
        .apply(*n);
  }
  if (const toml::table* d = sub_table(*t, "drift", source, "[" + path + ".drift]")) {
    Binder(path + ".drift", source)
        .boolean("enabled", &c.drift.enabled)
        .number("amplitude_mn", &c.drift.amplitude_mn, R::finite("an amplitude", "mN"))
        .number("time_constant_s", &c.drift.time_constant_s, R::positive("a time constant", "s"))
        .number("amplitude_scatter_frac", &c.drift.amplitude_scatter_frac,
                R::non_negative("a relative scatter", ""))
        .number("random_walk_mn_per_sqrt_s", &c.drift.random_walk_mn_per_sqrt_s,
                R::non_negative("a random-walk σ", "mN/√s"))
        .apply(*d);
  }
}

}  // namespace

StageParams parse_stage_params(const std::string& text, const std::string& source, Axis axis) {
  return stage_from_table(parse_rig_toml(text, source), source, axis);
}

RigParams parse_rig_params(const std::string& text, const std::string& source) {
  return rig_params_from_table(resolve_rig_base(parse_rig_toml(text, source), source), source);
}

const char* const kWedgeEnvironmentToml =
    "kind = \"wedge\"\nsurface_z0_mm = -7.0\nwedge_angle_deg = 5.0\nfriction_coefficient = 0.1\n";

std::string protocol_overlay_text(const std::string& base_rig, const std::string& name,
                                  const std::string& setup, const std::string& environment_toml,
                                  long long seed) {
  const std::string base =
      std::filesystem::absolute(core::find_input(base_rig)).lexically_normal().string();
  const std::vector<std::string> setups = rig_setup_names(base_rig);
  const bool has_setup = std::find(setups.begin(), setups.end(), setup) != setups.end();
  std::string t = "[rig]\nbase = \"" + base + "\"\nname = \"" + name + "\"\n";
  if (seed >= 0) t += "seed = " + std::to_string(seed) + "\n";
  if (has_setup) t += "setup = \"" + setup + "\"\n";
  return t + "\n[environment]\n" + environment_toml;
}

RigParams rig_params_from_table(const toml::table& root, const std::string& source,
                                std::vector<RigKeyInfo>* keys) {
  struct Collect {
    std::vector<RigKeyInfo>* previous = t_keys;
    ~Collect() { t_keys = previous; }
  } collect;
  if (keys) keys->clear();
  t_keys = keys;
  return rig_params_from_table(root, source);
}

RigParams rig_params_from_table(const toml::table& root, const std::string& source) {
  using R = RigRange;
  RigParams rig = default_rig_params();
  std::array<Origins, 3> origins;
  for (Axis a : {Axis::kX, Axis::kY, Axis::kZ}) {
    const int i = static_cast<int>(a);
    read_stage(root, source, a, rig.stages[i], origins[i]);
  }
  for (int i = 1; i < 3; ++i) {
    const double c = rig.stages[i].units.cycle_s, c0 = rig.stages[0].units.cycle_s;
    if (c != c0) {
      const std::string a(1, "xyz"[i]);
      throw RigFileError(origin_of(origins[i], {&rig.stages[i].units.cycle_s}, source, a) +
                         "expected the servo cycle of axis x, " + rig_number_text(c0) +
                         " s (all axes of one motion card share its servo cycle)");
    }
  }
  if (const toml::table* t = sub_table(root, "rig", source, "[rig]")) {
    Binder("rig", source)
        .text("name", [&](const std::string&) {})
        .text("description", [&](const std::string&) {})
        .text("backend", [&](const std::string& b) { rig.backend = b; })
        .text("base", [&](const std::string&) {})   // resolved above
        .text("setup", [&](const std::string&) {})  // merged above (model/rig_table.h)
        .integer("seed", &rig.seed, 0, std::numeric_limits<std::int64_t>::max(), "a seed")
        .apply(*t);
  }
  if (const toml::table* t = sub_table(root, "sensor", source, "[sensor]")) {
    Binder("sensor", source)
        .number("sample_rate_hz", &rig.sensor.sample_rate_hz,
                R::between("a sample rate", "Hz", 0.0, 200e3, true, false,
                           "the PCI-6035E samples at most 200 kS/s"))
        .boolean("noise", &rig.sensor.noise_enabled)
        .integer("adc_bits", &rig.sensor.adc.bits, 1, 32, "a resolution in bits")
        .number("adc_range_v", &rig.sensor.adc.range_v, R::positive("an input range", "V"))
        .number("host_latency_s", &rig.sensor.host_latency_s,
                R::between("a latency", "s", 0.0, 1.0, false, false, "0: none"))
        .tables({"x", "z"})
        .apply(*t);
    bind_channel(*t, "x", rig.sensor.x, source);
    bind_channel(*t, "z", rig.sensor.z, source);
  }
  if (const toml::table* t = sub_table(root, "camera", source, "[camera]")) {
    Binder("camera", source)
        .number("motion_lag_s", &rig.camera.motion_lag_s,
                R::between("a lag", "s", 0.0, 1.0, false, false, "0: none"))
        .apply(*t);
  }
  if (const toml::table* t = sub_table(root, "command_path", source, "[command_path]")) {
    Binder("command_path", source)
        .number("latency_s", &rig.command_path.latency_s,
                R::between("a latency", "s", 0.0, 1.0, false, false, "0: none"))
        .number("jitter_s", &rig.command_path.jitter_s,
                R::between("a jitter", "s", 0.0, 1.0, false, false, "0: none"))
        .apply(*t);
  }
  if (const toml::table* t = sub_table(root, "contact_layer", source, "[contact_layer]")) {
    EnvironmentParams::Layer& l = rig.environment.layer;
    Binder("contact_layer", source)
        .boolean("enabled", &l.enabled)
        .number("stiffness_mn_per_mm", &l.stiffness_mn_per_mm, R::positive("a stiffness", "mN/mm"))
        .number("damping_mn_s_per_mm", &l.damping_mn_s_per_mm,
                R::non_negative("a damping", "mN·s/mm", "0: none"))
        .apply(*t);
  }
  if (const toml::table* t = sub_table(root, "environment", source, "[environment]")) {
    EnvironmentParams& e = rig.environment;
    const R stiffness = R::positive("a stiffness", "mN/mm");
    const R damping = R::non_negative("a damping", "mN·s/mm", "0: none");
    Binder("environment", source)
        .text("kind", [&](const std::string& name) { e.kind = parse_environment_kind(name); })
        .number("surface_z0_mm", &e.surface_z0_mm, R::finite("a height", "mm"))
        .number("wedge_angle_deg", &e.wedge_angle_deg,
                R::between("a wedge angle", "deg", -45.0, 45.0, true, true))
        .number("friction_coefficient", &e.friction_coefficient,
                R::non_negative("a friction coefficient", ""))
        .number("static_friction_coefficient", &e.static_friction_coefficient,
                R::non_negative("a friction coefficient", "",
                                ">= friction_coefficient; 0: equal to it"))
        .number("contact_stiffness_mn_per_mm", &e.contact_stiffness_mn_per_mm, stiffness)
        .number("contact_damping_mn_s_per_mm", &e.contact_damping_mn_s_per_mm, damping)
        .number("friction_velocity_mm_s", &e.friction_velocity_mm_s,
                R::positive("a velocity", "mm/s", "it regularises sign(v)"))
        .number("weight_mass_mg", &e.weight_mass_mg, R::positive("a mass", "mg"))
        .number("weight_pickup_z_mm", &e.weight_pickup_z_mm, R::finite("a height", "mm"))
        .number("gravity_m_s2", &e.gravity_m_s2, R::positive("an acceleration", "m/s²"))
        .number("weight_wire_length_mm", &e.weight_wire_length_mm, R::positive("a length", "mm"))
        .number("weight_swing_rad", &e.weight_swing_rad,
                R::non_negative("an amplitude", "rad", "0: none"))
        .number("weight_swing_decay_s", &e.weight_swing_decay_s, R::positive("a decay time", "s"))
        .number("probe_z_mm", &e.probe_z_mm, R::finite("a height", "mm"))
        .number("pad_z_mm", &e.pad_z_mm, R::finite("a height", "mm"))
        .number("pad_stiffness_mn_per_mm", &e.pad_stiffness_mn_per_mm, stiffness)
        .number("pad_adhesion_per_load", &e.pad_adhesion_per_load,
                R::non_negative("an adhesion per load", ""))
        .number("pad_adhesion_time_constant_s", &e.pad_adhesion_time_constant_s,
                R::positive("a time constant", "s"))
        .number("pad_friction_coefficient", &e.pad_friction_coefficient,
                R::non_negative("a friction coefficient", ""))
        .number("pad_reference_velocity_mm_s", &e.pad_reference_velocity_mm_s,
                R::positive("a velocity", "mm/s"))
        .apply(*t);
    if (e.static_friction() < e.friction_coefficient) {
      const toml::node* at = t->get("static_friction_coefficient");
      if (!at) at = t->get("friction_coefficient");
      throw RigFileError(
          where(at->source(), source) + "[environment] static_friction_coefficient = " +
          rig_number_text(e.static_friction_coefficient) + ": expected >= friction_coefficient " +
          rig_number_text(e.friction_coefficient) +
          " (a sticking tip holds at least the sliding friction; 0: equal to it)");
    }
  }
  try {
    rig.validate();  // a net under the checks above: they should leave nothing to find
  } catch (const std::invalid_argument& e) {
    throw RigFileError(source + ": " + e.what());
  }
  return rig;
}

StageParams load_stage_params(const std::string& named, Axis axis) {
  const std::string path = core::find_input(named);
  return parse_stage_params(read_rig_text(path), path, axis);
}

RigParams load_rig_params(const std::string& named) {
  const std::string path = core::find_input(named);
  return parse_rig_params(read_rig_text(path), path);
}

RigFile load_rig_file(const std::string& named) {
  const std::string path = core::find_input(named);
  RigFile file;
  file.path = path;
  file.table = load_rig_toml(path);
  file.params = rig_params_from_table(file.table, path);
  return file;
}

}  // namespace ipamacs::model
