// ipamacs simulate open-loop | move: one simulated stage, logged to a TSV file.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/commands.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "controller/expression.h"
#include "core/text_out.h"
#include "model/open_loop.h"
#include "model/rig_file.h"
#include "model/stage.h"

namespace ipamacs::app {
namespace {

struct CommonOptions {
  std::string axis = "z";
  std::string rig = default_rig_file();
  std::string log;
  std::string plot;
  double rate_hz = 1000.0;
  std::string trace;  // move: per-servo-cycle PMD trace
};

void add_common(CLI::App& cmd, CommonOptions& o, const std::string& default_log) {
  o.log = default_log;
  cmd.add_option("--axis", o.axis, "Stage to drive: x, y or z")
      ->transform(axis_name())
      ->capture_default_str();
  cmd.add_option("--rig", o.rig, "Rig description file (TOML)")->capture_default_str();
  cmd.add_option("--log", o.log, "TAB-separated log to write (one header line)")
      ->capture_default_str();
  cmd.add_option("--plot", o.plot, "Also draw the log as a PNG (needs gnuplot)");
  cmd.add_option("--rate", o.rate_hz, "Log sample rate [Hz]")
      ->check(in_range(1e-3, 1e6))
      ->capture_default_str();
}

double wall_seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void print_solver(const model::OdeStats& s, long exact_segments, double simulated_s,
                  double wall_s) {
  std::printf(
      "  solver:  %ld closed-form linear intervals, %ld CVODE steps (%ld restarts, %ld root "
      "returns); %.3f s simulated in %.3f s wall (%.0fx real time, log included)\n",
      exact_segments, s.steps, s.resets, s.roots, simulated_s, wall_s, simulated_s / wall_s);
}

// What a real rig adds to an open-loop log (model::OpenLoopOptions).
struct RigEffects {
  double voltage_noise_v = 0.0;
  int glitches = 0;
  double glitch_counts = 50.0;
  std::int64_t seed = 1;  // signed like every --seed (INT in --help), ≥ 0 checked
};

void run_open_loop(const CommonOptions& o, const std::string& voltage_text, double duration_s,
                   const std::string& input, const RigEffects& effects) {
  check_outputs({{"--log", "log", o.log}, {"--plot", "plot", o.plot}},
                {{"--rig", "rig file", o.rig}});
  const model::Axis axis = model::parse_axis(o.axis);
  const model::StageParams params = model::load_stage_params(o.rig, axis);
  std::unique_ptr<controller::Expression> voltage;
  try {
    voltage = std::make_unique<controller::Expression>(voltage_text);
  } catch (const controller::ExpressionError& e) {
    const int column = e.column();
    throw std::runtime_error("--voltage:1:" + std::to_string(column) + ": " + e.what() + "\n  " +
                             voltage_text + "\n  " +
                             std::string(static_cast<size_t>(column - 1), ' ') + "^");
  }
  model::OpenLoopOptions options;
  options.duration_s = duration_s;
  options.sample_rate_hz = o.rate_hz;
  options.input = input == "continuous" ? model::VoltageInput::kContinuous
                                        : model::VoltageInput::kServoRegister;
  options.voltage_noise_v = effects.voltage_noise_v;
  options.encoder_glitches = effects.glitches;
  options.glitch_counts = effects.glitch_counts;
  options.seed = static_cast<std::uint64_t>(effects.seed);
  options.validate();

  core::TextFile log(o.log);
  // What made it (docs/file_formats.md#log-metadata): fit motor checks the axis.
  log.text(metadata_header({{"rig", o.rig},
                            {"rig_digest", file_digest(o.rig)},
                            {"axis", std::string(1, model::axis_name(axis))},
                            {"seed", std::to_string(effects.seed)},
                            {"voltage", voltage_text}}));
  log.text("# time_s\tvoltage_v\tposition_mm\tomega_rad_s\n");
  const auto start = std::chrono::steady_clock::now();
  const model::OpenLoopSummary s = model::run_open_loop(
      params, [&](double t) { return (*voltage)(t); }, options,
      [&](const model::OpenLoopSample& x) {
        // Fixed decimals: µs, µV, 0.1 nm (the encoder's count is 125 nm), µrad/s.
        log.fixed(x.time_s, 6).tab().fixed(x.voltage_v, 6).tab().fixed(x.position_mm, 7).tab();
        log.fixed(x.omega_rad_s, 6).newline();
      });
  const double wall = wall_seconds_since(start);
  log.close();

  std::printf("open-loop run, axis %c, U(t) = %s for %.3f s (%s)\n", model::axis_name(axis),
              voltage_text.c_str(), duration_s,
              options.input == model::VoltageInput::kContinuous
                  ? "continuous analogue drive"
                  : "motor command register written every servo cycle");
  std::printf("  log:     %ld rows at %g Hz -> %s\n", s.samples, o.rate_hz, o.log.c_str());
  if (effects.voltage_noise_v > 0.0 || effects.glitches > 0) {
    std::printf(
        "  effects: amplifier noise %.3g V rms (not in the logged voltage), %d encoder "
        "glitches of ±%g counts, seed %llu\n",
        effects.voltage_noise_v, effects.glitches, effects.glitch_counts,
        static_cast<unsigned long long>(effects.seed));
  }
  std::printf("  encoder: final %.4f mm, range [%.4f, %.4f] mm\n", s.final_position_mm,
              s.min_position_mm, s.max_position_mm);
  std::printf("  motor:   peak speed %.1f rad/s (%.0f rpm)\n", s.peak_omega_rad_s,
              s.peak_omega_rad_s * 60.0 / (2.0 * M_PI));
  print_solver(s.solver, s.exact_segments, duration_s, wall);
  if (!o.plot.empty()) {
    plot_log({o.plot,
              "open-loop run, axis " + std::string(1, model::axis_name(axis)) +
                  ": U(t) = " + voltage_text,
              o.log,
              "time [s]",
              "encoder position [mm]",
              "armature voltage [V]",
              {{3, "encoder position [mm]", false}, {2, "armature voltage [V]", true}}});
    std::printf("  plot:    %s\n", o.plot.c_str());
  }
}

void run_move(const CommonOptions& o, double to_mm, double velocity, double accel, double decel,
              double settle_s) {
  check_outputs(
      {{"--log", "log", o.log}, {"--plot", "plot", o.plot}, {"--trace", "trace", o.trace}},
      {{"--rig", "rig file", o.rig}});
  const model::Axis axis = model::parse_axis(o.axis);
  const model::StageParams params = model::load_stage_params(o.rig, axis);
  if (accel <= 0.0) accel = params.acceleration_mm_s2;
  if (decel <= 0.0) decel = accel;
  const double half_travel = 0.5 * params.travel_mm;
  if (std::fabs(to_mm) > half_travel) {
    throw std::runtime_error("--to " + std::to_string(to_mm) + " mm is outside the travel of " +
                             std::to_string(-half_travel) + " .. " + std::to_string(half_travel) +
                             " mm");
  }
  model::Stage stage(params);
  stage.move_to(to_mm, velocity, accel, decel);  // validates v/a/d before anything is written

  core::TextFile log(o.log);
  log.text(metadata_header({{"rig", o.rig},
                            {"rig_digest", file_digest(o.rig)},
                            {"axis", std::string(1, model::axis_name(axis))}}));
  log.text("# time_s\tcommanded_mm\tactual_mm\tcommanded_velocity_mm_s\tmotor_command\n");
  const double count_mm = 1.0 / params.counts_per_mm();
  // The motion card's trace, one row per servo cycle: what `fit servo` replays.
  std::unique_ptr<core::TextFile> trace;
  if (!o.trace.empty()) {
    trace = std::make_unique<core::TextFile>(o.trace);
    trace->text("# cycle\terror_counts\tvelocity_raw\taccel_raw\tmotor_command\n");
  }
  const auto start = std::chrono::steady_clock::now();
  double max_following_mm = 0.0, overshoot_mm = 0.0, complete_s = -1.0, settled_s = -1.0;
  long rows = 0;
  double next_sample = 0.0;
  auto sample = [&]() {
    log.value(stage.time_s()).tab().value(stage.commanded_position_mm()).tab();
    log.value(stage.actual_position_mm()).tab().value(stage.commanded_velocity_mm_s()).tab();
    log.value(stage.motor_command()).newline();
    ++rows;
  };
  // Sample the latest servo-cycle state at each log instant, as a host polling the card does.
  while (true) {
    while (next_sample <= stage.time_s() + 1e-12) {
      sample();
      next_sample = static_cast<double>(rows) / o.rate_hz;
    }
    if (complete_s >= 0.0 && stage.time_s() >= complete_s + settle_s) break;
    stage.step();
    if (trace) {
      trace->value(stage.cycles()).tab().value(stage.following_error_counts()).tab();
      trace->value(stage.trajectory().velocity()).tab();
      trace->value(stage.trajectory().acceleration()).tab().value(stage.motor_command()).newline();
    }
    max_following_mm =
        std::max(max_following_mm,
                 std::fabs(static_cast<double>(stage.following_error_counts())) * count_mm);
    const double beyond = (stage.actual_position_mm() - to_mm) * (to_mm >= 0 ? 1 : -1);
    overshoot_mm = std::max(overshoot_mm, beyond);
    if (complete_s < 0.0 && stage.motion_complete()) complete_s = stage.time_s();
    const bool inside = std::fabs(stage.actual_position_mm() - to_mm) <= count_mm * 1.0001;
    if (complete_s >= 0.0 && inside && settled_s < 0.0) settled_s = stage.time_s();
    if (!inside) settled_s = -1.0;
    if (stage.time_s() > 600.0) throw std::runtime_error("move did not complete in 600 s");
  }
  const double wall = wall_seconds_since(start);
  log.close();
  if (trace) trace->close();

  const double final_error_counts = (stage.actual_position_mm() - to_mm) / count_mm;
  std::printf(
      "closed-loop move, axis %c: 0 -> %.4f mm at %.3f mm/s (accel %.1f, decel %.1f "
      "mm/s^2)\n",
      model::axis_name(axis), to_mm, velocity, accel, decel);
  std::printf("  log:       %ld rows at %g Hz -> %s\n", rows, o.rate_hz, o.log.c_str());
  std::printf("  profile:   complete after %.4f s; following error max %.2f counts\n", complete_s,
              max_following_mm / count_mm);
  std::printf("  result:    final %.5f mm (error %+.0f counts), overshoot %.2f counts, %s\n",
              stage.actual_position_mm(), final_error_counts, overshoot_mm / count_mm,
              settled_s >= 0.0
                  ? ("settled within ±1 count at " + std::to_string(settled_s) + " s").c_str()
                  : "NOT settled within ±1 count");
  print_solver(stage.drive().solver_stats(), stage.drive().exact_segments(), stage.time_s(), wall);
  if (!o.plot.empty()) {
    plot_log({o.plot,
              "closed-loop move, axis " + std::string(1, model::axis_name(axis)),
              o.log,
              "time [s]",
              "position [mm]",
              "motor command",
              {{2, "commanded position [mm]", false},
               {3, "encoder position [mm]", false},
               {5, "motor command (32767 = 24 V)", true}}});
    std::printf("  plot:      %s\n", o.plot.c_str());
  }
}

}  // namespace

void add_simulate(CLI::App& app) {
  CLI::App* sim = app.add_subcommand("simulate", "Run one simulated stage and log it");
  sim->require_subcommand(1);
  add_contact(*sim);

  auto* ol = sim->add_subcommand(
      "open-loop",
      "Drive one stage open loop with a voltage U(t) (servo filter bypassed) and log\n"
      "time [s], voltage [V], encoder position [mm], motor angular velocity [rad/s].\n"
      "Example: ipamacs simulate open-loop --axis z --voltage '6*sin(2*pi*t)' --duration 5");
  auto common_ol = std::make_shared<CommonOptions>();
  auto voltage = std::make_shared<std::string>();
  auto duration = std::make_shared<double>(1.0);
  auto input = std::make_shared<std::string>("register");
  ol->add_option("--voltage", *voltage,
                 "Armature voltage U(t) [V], a muparser expression in t [s] with the <math.h> "
                 "functions, e.g. '6*sin(2*pi*t)'")
      ->required();
  ol->add_option("--duration", *duration, "Duration [s]")
      ->check(positive_number())
      ->capture_default_str();
  ol->add_option("--input", *input,
                 "How U(t) reaches the motor: 'register' (the motor command register, written "
                 "every servo cycle, 16-bit) or 'continuous' (ideal analogue drive)")
      ->check(CLI::IsMember({"register", "continuous"}))
      ->capture_default_str();
  auto effects = std::make_shared<RigEffects>();
  ol->add_option("--voltage-noise", effects->voltage_noise_v,
                 "Amplifier noise: σ [V] of white noise added to the armature voltage each "
                 "servo cycle (register input only); the log keeps the commanded voltage")
      ->check(non_negative_number())
      ->capture_default_str();
  ol->add_option("--glitches", effects->glitches,
                 "Encoder read-out glitches: this many single samples off by ±--glitch-counts")
      ->check(non_negative_number())
      ->capture_default_str();
  ol->add_option("--glitch-counts", effects->glitch_counts, "Size of a glitch [counts]")
      ->capture_default_str();
  ol->add_option("--seed", effects->seed, "Seed of the noise and glitches")
      ->check(non_negative_number())
      ->capture_default_str();
  add_common(*ol, *common_ol, "open_loop.tsv");
  ol->callback([=]() { run_open_loop(*common_ol, *voltage, *duration, *input, *effects); });

  auto* mv = sim->add_subcommand(
      "move",
      "Closed-loop trapezoidal move from 0 to --to, through the trajectory generator and\n"
      "servo filter replicas; logs commanded and actual position.\n"
      "Example: ipamacs simulate move --axis x --to 1 --velocity 2");
  auto common_mv = std::make_shared<CommonOptions>();
  auto to = std::make_shared<double>(0.0);
  auto velocity = std::make_shared<double>(0.0);
  auto accel = std::make_shared<double>(0.0);
  auto decel = std::make_shared<double>(0.0);
  auto settle = std::make_shared<double>(0.2);
  mv->add_option("--to", *to, "Target position [mm] relative to the start (zero)")->required();
  mv->add_option("--velocity", *velocity, "Profile velocity [mm/s]")
      ->required()
      ->check(positive_number());
  mv->add_option("--accel", *accel, "Acceleration [mm/s^2] (default: the rig file's)")
      ->check(positive_number());
  mv->add_option("--decel", *decel, "Deceleration [mm/s^2] (default: --accel)")
      ->check(positive_number());
  mv->add_option("--settle", *settle, "Time to keep logging after the profile ends [s]")
      ->check(non_negative_number())
      ->capture_default_str();
  add_common(*mv, *common_mv, "move.tsv");
  mv->add_option("--trace", common_mv->trace,
                 "Also write the motion card's trace, one row per servo cycle: cycle, position "
                 "error [counts], commanded velocity and acceleration (16.16 raw), motor command "
                 "(input of 'ipamacs fit servo')");
  mv->callback([=]() { run_move(*common_mv, *to, *velocity, *accel, *decel, *settle); });
}

}  // namespace ipamacs::app
