#include "hw/gcs/gcs_interpreter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <functional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/number_format.h"
#include "hw/gcs/gcs_client.h"

namespace ipamacs::hw {
namespace {

constexpr int kAxes = GcsInterpreter::kAxes;
constexpr double kMaxAccel_mm_s2 = 1e5;  // keeps the TG's Fixed16 registers far from overflow

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_number(std::string_view text, double& x) {
  if (text.empty() || text.size() > 64) return false;
  char buf[72];
  std::memcpy(buf, text.data(), text.size());
  buf[text.size()] = '\0';
  char* end = nullptr;
  x = std::strtod(buf, &end);
  return end == buf + text.size() && std::isfinite(x);
}

// GCS answers carry six decimals.
std::string number(double x) { return core::format("%.6f", x); }

// GCS answer framing: lines joined with " \n", the final one with "\n".
std::string frame(const std::vector<std::string>& lines) {
  std::string out;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    out += lines[k];
    out += k + 1 < lines.size() ? " \n" : "\n";
  }
  return out;
}

enum class Referencing { kNone, kSwitch, kNegative, kPositive };

}  // namespace

void GcsEmulatorOptions::validate() const {
  for (int a = 0; a < kAxes; ++a) {
    stages[a].validate();
    const double half = 0.5 * stages[a].travel_mm;
    if (!std::isfinite(power_on_position_mm[a]) || std::fabs(power_on_position_mm[a]) > half) {
      throw std::invalid_argument("GCS emulator: power_on_position_mm of axis " +
                                  std::to_string(a + 1) + " is outside the travel");
    }
    if (stage_names[a].empty() || stage_names[a].find_first_of(" \n=") != std::string::npos) {
      throw std::invalid_argument("GCS emulator: stage name of axis " + std::to_string(a + 1) +
                                  " must be non-empty without spaces or '='");
    }
    if (!(reference_velocity_mm_s > 0) || reference_velocity_mm_s > stages[a].max_velocity_mm_s ||
        !(power_on_velocity_mm_s > 0) || power_on_velocity_mm_s > stages[a].max_velocity_mm_s) {
      throw std::invalid_argument(
          "GCS emulator: reference and power-on velocities must be in (0, max_velocity_mm_s]");
    }
  }
  if (realtime_priority < 0 || realtime_priority > 99) {
    throw std::invalid_argument("GCS emulator: realtime_priority must be in 0 … 99 (0: normal)");
  }
  if (!(on_target_window_mm > 0) || !std::isfinite(on_target_window_mm)) {
    throw std::invalid_argument("GCS emulator: on_target_window_mm must be > 0");
  }
  if (idn.empty() || idn.find('\n') != std::string::npos) {
    throw std::invalid_argument("GCS emulator: idn must be one non-empty line");
  }
}

GcsEmulatorOptions emulator_options_for_rig(const model::RigParams& rig) {
  GcsEmulatorOptions o;
  o.stages = rig.stages;
  o.command_path = rig.command_path;
  return o;
}

struct GcsInterpreter::Impl {
  struct Axis {
    std::string id;
    std::string stage_name;
    std::unique_ptr<model::Stage> stage;
    double offset_mm = 0;  // true position = counter + offset
    bool servo = false;
    bool referenced = false;
    Referencing referencing = Referencing::kNone;
    double vel = 1, acc = 200, dec = 200;
    double target_mm = 0;       // controller frame
    double move_started_s = 0;  // steady_clock time of the last MOV (GcsAxisSnapshot)
    double tmn = -12.5, tmx = 12.5, vmax = 15;

    double position() const { return stage->actual_position_mm() - offset_mm; }
    double commanded() const { return stage->commanded_position_mm() - offset_mm; }
    int pending = 0;  // MOV/HLT issued, not yet acting (the command path)
    bool moving() const {
      return referencing != Referencing::kNone || pending > 0 || !stage->motion_complete();
    }
  };
  struct Pending {
    double at_s;
    Axis* axis;
    std::function<void()> act;
  };

  GcsEmulatorOptions options;
  std::array<Axis, kAxes> axes;
  int error = 0;
  double origin_s = 0;
  long commands = 0;
  model::CommandPath path;
  std::deque<Pending> pending;  // in arrival order (the path is first in, first out)

  Impl(GcsEmulatorOptions o, double origin)
      : options(std::move(o)), origin_s(origin), path(path_params(options)) {
    options.validate();
    for (int a = 0; a < kAxes; ++a) {
      Axis& x = axes[a];
      const model::StageParams& p = options.stages[a];
      x.id = std::to_string(a + 1);
      x.stage_name = options.stage_names[a];
      x.stage = std::make_unique<model::Stage>(p, options.power_on_position_mm[a]);
      x.tmx = 0.5 * p.travel_mm;
      x.tmn = -x.tmx;
      x.vmax = p.max_velocity_mm_s;
      x.acc = x.dec = p.acceleration_mm_s2;
      x.vel = options.power_on_velocity_mm_s;
      if (options.power_on_ready) {
        x.servo = x.referenced = true;
        x.offset_mm = 0;
      } else {
        x.offset_mm = options.power_on_position_mm[a];  // the counter starts at 0
        x.stage->set_motor_command(0);                  // servo off
      }
      x.target_mm = x.commanded();
    }
  }

  // ---- the command path: MOV and HLT act when it says --------------------------------
  static model::CommandPathParams path_params(const GcsEmulatorOptions& o) {
    model::CommandPathParams p = o.command_path;
    p.cycle_s = o.stages[0].units.cycle_s;
    return p;
  }
  // Acts now where the path is immediate, else when it says (issue order kept).
  void defer(Axis& x, std::function<void()> act) {
    if (path.immediate()) {
      act();
      return;
    }
    ++x.pending;
    pending.push_back({path.schedule(axes[0].stage->time_s()), &x, std::move(act)});
  }
  void drop_pending(Axis* x) {
    pending.erase(std::remove_if(pending.begin(), pending.end(),
                                 [x](const Pending& p) { return !x || p.axis == x; }),
                  pending.end());
    for (Axis& a : axes) {
      if (!x || &a == x) a.pending = 0;
    }
  }

  // ---- model time ---------------------------------------------------------------------
  void advance_to(double t) {
    while (!pending.empty() && pending.front().at_s <= t) {
      const Pending p = pending.front();
      pending.pop_front();
      run_axes_until(p.at_s);
      --p.axis->pending;
      p.act();
    }
    run_axes_until(t);
  }
  void run_axes_until(double t) {
    for (Axis& x : axes) {
      x.stage->run_until(t);
      if (x.referencing != Referencing::kNone && x.stage->motion_complete()) {
        x.referencing = Referencing::kNone;
        x.referenced = true;
        x.offset_mm = 0;  // the counter now reads the true position
        x.target_mm = x.commanded();
      }
    }
  }

  // ---- command interpreter ------------------------------------------------------------
  Axis* find_axis(std::string_view id) {
    for (Axis& x : axes) {
      if (x.id == id) return &x;
    }
    return nullptr;
  }

  // The axes a query or an axis-only command names (all when none); nullopt: refused.
  bool axis_list(const std::vector<std::string_view>& args, std::vector<Axis*>& out) {
    out.clear();
    if (args.size() <= 1) {
      for (Axis& x : axes) out.push_back(&x);
      return true;
    }
    for (std::size_t k = 1; k < args.size(); ++k) {
      Axis* x = find_axis(args[k]);
      if (!x) {
        error = kGcsInvalidAxisIdentifier;
        return false;
      }
      out.push_back(x);
    }
    return true;
  }

  // "CMD ax value ax value …" → pairs; false (error set) on a malformed list or bad axis.
  bool pairs(const std::vector<std::string_view>& args,
             std::vector<std::pair<Axis*, double>>& out) {
    out.clear();
    if (args.size() < 3 || args.size() % 2 == 0) {
      error = kGcsParamSyntax;
      return false;
    }
    for (std::size_t k = 1; k + 1 < args.size(); k += 2) {
      Axis* x = find_axis(args[k]);
      if (!x) {
        error = kGcsInvalidAxisIdentifier;
        return false;
      }
      double v = 0;
      if (!parse_number(args[k + 1], v)) {
        error = kGcsParamSyntax;
        return false;
      }
      out.emplace_back(x, v);
    }
    return true;
  }

  template <typename Fn>
  std::string per_axis(const std::vector<std::string_view>& args, Fn value) {
    std::vector<Axis*> list;
    if (!axis_list(args, list)) return {};
    std::vector<std::string> lines;
    for (Axis* x : list) lines.push_back(x->id + "=" + value(*x));
    return frame(lines);
  }

  // A speed the controller accepts (VEL > 0, printed to 1e-6 mm/s) may be below what the
  // emulated card's trajectory generator can represent (1/65536 count per servo cycle, about
  // 2.5e-6 mm/s on the reference stage); the card then moves at its smallest speed.
  static double card_speed(const model::Stage& stage, double v) {
    const model::StageParams& p = stage.params();
    const double smallest = 1.0 / pmd::kFixedOne / (p.counts_per_mm() * p.units.cycle_s);
    return std::max(v, smallest);
  }

  void start_move(Axis& x, double target_ctrl_mm) {
    x.target_mm = target_ctrl_mm;
    const double to = target_ctrl_mm + x.offset_mm, v = card_speed(*x.stage, x.vel);
    const double acc = x.acc, dec = x.dec;
    defer(x, [this, &x, to, v, acc, dec] {
      x.stage->move_to(to, v, acc, dec);
      x.move_started_s = origin_s + x.stage->time_s();
    });
  }

  std::string help() const {
    return frame({"ipamacs GCS emulator, commands:", "*IDN? identification",
                  "ERR? error code (reading clears it)", "HLP? this list", "SAI? axis identifiers",
                  "CST? [ax] stage names", "SVO ax 0|1 / SVO? [ax] servo",
                  "FRF|FNL|FPL [ax] referencing / FRF? [ax]",
                  "MOV ax pos / MOV? [ax] absolute move", "VEL|ACC|DEC ax value / VEL?|ACC?|DEC?",
                  "POS? [ax] position", "ONT? [ax] on target", "HLT [ax] smooth stop",
                  "STP stop all axes", "TMN? [ax] / TMX? [ax] travel limits"});
  }

  // Executes one line; returns the answer ("" for commands and refused queries).
  std::string execute(std::string_view line) {
    ++commands;
    const std::vector<std::string_view> args = split(line);
    if (args.empty()) return {};
    const std::string_view cmd = args[0];
    std::vector<Axis*> list;
    std::vector<std::pair<Axis*, double>> values;

    if (cmd == "*IDN?") return options.idn + "\n";
    if (cmd == "ERR?") {
      const int code = error;
      error = 0;
      return std::to_string(code) + "\n";
    }
    if (cmd == "HLP?") return help();
    if (cmd == "SAI?") {
      std::vector<std::string> ids;
      for (const Axis& x : axes) ids.push_back(x.id);
      return frame(ids);
    }
    if (cmd == "CST?") return per_axis(args, [](const Axis& x) { return x.stage_name; });
    if (cmd == "POS?") return per_axis(args, [](const Axis& x) { return number(x.position()); });
    if (cmd == "MOV?") return per_axis(args, [](const Axis& x) { return number(x.target_mm); });
    if (cmd == "VEL?") return per_axis(args, [](const Axis& x) { return number(x.vel); });
    if (cmd == "ACC?") return per_axis(args, [](const Axis& x) { return number(x.acc); });
    if (cmd == "DEC?") return per_axis(args, [](const Axis& x) { return number(x.dec); });
    if (cmd == "TMN?") return per_axis(args, [](const Axis& x) { return number(x.tmn); });
    if (cmd == "TMX?") return per_axis(args, [](const Axis& x) { return number(x.tmx); });
    if (cmd == "SVO?") {
      return per_axis(args, [](const Axis& x) { return std::string(x.servo ? "1" : "0"); });
    }
    if (cmd == "FRF?") {
      return per_axis(args, [](const Axis& x) { return std::string(x.referenced ? "1" : "0"); });
    }
    if (cmd == "ONT?") {
      const double window = options.on_target_window_mm;
      return per_axis(args, [window](const Axis& x) {
        const bool on =
            x.servo && !x.moving() &&
            std::fabs(x.stage->actual_position_mm() - x.stage->commanded_position_mm()) <= window;
        return std::string(on ? "1" : "0");
      });
    }
    if (cmd == "SVO") {
      if (!pairs(args, values)) return {};
      for (const auto& [x, v] : values) {
        if (v != 0.0 && v != 1.0) {
          error = kGcsParamSyntax;
          return {};
        }
      }
      for (const auto& [x, v] : values) {
        const bool on = v == 1.0;
        if (on && !x->servo) {
          x->stage->close_loop();  // the profile restarts at rest at the actual position
          x->target_mm = x->commanded();
        } else if (!on && x->servo) {
          drop_pending(x);
          x->stage->set_motor_command(0);
          x->referencing = Referencing::kNone;
        }
        x->servo = on;
      }
      return {};
    }
    if (cmd == "VEL" || cmd == "ACC" || cmd == "DEC") {
      if (!pairs(args, values)) return {};
      for (const auto& [x, v] : values) {
        if (cmd == "VEL" && !(v > 0.0 && v <= x->vmax)) {
          error = kGcsVelOutOfLimits;
          return {};
        }
        if (cmd != "VEL" && !(v > 0.0 && v <= kMaxAccel_mm_s2)) {
          error = kGcsParamOutOfRange;
          return {};
        }
      }
      for (const auto& [x, v] : values)
        (cmd == "VEL" ? x->vel : cmd == "ACC" ? x->acc : x->dec) = v;
      return {};
    }
    if (cmd == "MOV") {
      if (!pairs(args, values)) return {};
      for (const auto& [x, v] : values) {
        if (!x->servo || !x->referenced || x->referencing != Referencing::kNone) {
          error = kGcsMoveWithoutRefOrNoServo;
          return {};
        }
        if (v < x->tmn || v > x->tmx) {
          error = kGcsPosOutOfLimits;
          return {};
        }
      }
      for (const auto& [x, v] : values) start_move(*x, v);
      return {};
    }
    if (cmd == "FRF" || cmd == "FNL" || cmd == "FPL") {
      if (!axis_list(args, list)) return {};
      for (Axis* x : list) {
        if (!x->servo) {
          error = kGcsMoveWithoutRefOrNoServo;
          return {};
        }
      }
      for (Axis* x : list) {
        x->referenced = false;
        double to_true = 0.0;
        if (cmd == "FRF") {
          x->referencing = Referencing::kSwitch;
        } else if (cmd == "FNL") {
          x->referencing = Referencing::kNegative;
          to_true = x->tmn;
        } else {
          x->referencing = Referencing::kPositive;
          to_true = x->tmx;
        }
        x->stage->move_to(to_true, card_speed(*x->stage, options.reference_velocity_mm_s), x->acc,
                          x->dec);
      }
      return {};
    }
    if (cmd == "HLT") {
      if (!axis_list(args, list)) return {};
      for (Axis* x : list) {
        if (x->servo) {
          const double dec = x->dec;
          defer(*x, [x, dec] {
            if (x->servo) x->stage->stop(dec);
          });
        }
        x->referencing = Referencing::kNone;
      }
      error = kGcsStop;
      return {};
    }
    if (cmd == "STP") {
      drop_pending(nullptr);
      for (Axis& x : axes) {
        if (x.servo) x.stage->abrupt_stop();
        x.referencing = Referencing::kNone;
      }
      error = kGcsStop;
      return {};
    }
    error = kGcsUnknownCommand;
    return {};
  }
};

GcsInterpreter::GcsInterpreter(GcsEmulatorOptions options, double origin_s)
    : impl_(std::make_unique<Impl>(std::move(options), origin_s)) {}

GcsInterpreter::~GcsInterpreter() = default;

void GcsInterpreter::advance_to(double t_s) { impl_->advance_to(t_s); }

std::string GcsInterpreter::execute(std::string_view line) {
  // A value the emulated stage refuses (a model precondition the GCS checks above do not
  // cover) is the controller's "parameter out of range", never an exception out of the
  // server thread.
  try {
    return impl_->execute(line);
  } catch (const std::exception&) {
    impl_->error = kGcsParamOutOfRange;
    return {};
  }
}

void GcsInterpreter::set_error(int code) { impl_->error = code; }

GcsAxisSnapshot GcsInterpreter::axis(int index) const {
  if (index < 0 || index >= kAxes) throw std::out_of_range("GCS emulator: axis index 0…2");
  const Impl::Axis& x = impl_->axes[index];
  GcsAxisSnapshot s;
  s.time_s = x.stage->time_s();
  s.position_mm = x.position();
  s.commanded_mm = x.commanded();
  s.profile_velocity_mm_s = x.stage->commanded_velocity_mm_s();
  s.velocity_setting_mm_s = x.vel;
  s.target_mm = x.target_mm;
  s.servo = x.servo;
  s.referenced = x.referenced;
  s.referencing = x.referencing != Referencing::kNone;
  s.moving = x.moving();
  s.move_started_s = x.move_started_s;
  return s;
}

long GcsInterpreter::commands() const { return impl_->commands; }

const GcsEmulatorOptions& GcsInterpreter::options() const { return impl_->options; }

}  // namespace ipamacs::hw
