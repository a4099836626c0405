// ipamacs validate: predicted (the twin) against measured (another rig) for one pattern and one
// gains file (docs/protocols.md#validate, tuning/validation.h).
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/exit_status.h"
#include "app/output_file.h"
#include "app/run_options.h"
#include "core/input_file.h"
#include "core/number_format.h"
#include "hw/gcs/sent_replica_axis.h"
#include "identification/log_table.h"
#include "model/rig_file.h"
#include "model/rig_table.h"
#include "model/rig_toml.h"
#include "session/run_report.h"
#include "session/run_session.h"
#include "tuning/tuner.h"
#include "tuning/validation.h"
#include "tuning/variants.h"

namespace ipamacs::app {
namespace {

struct ValidateOptions {
  RunOptions run;  // the other rig and everything `ipamacs run` takes
  std::string pattern;
  std::string twin;
  std::string twin_calib;
  std::string setup;
  int variants = 0;
  std::string variant_ranges, variants_from;
  std::int64_t variant_seed = 1;
  int seeds = 4;
  std::string out = "validate";
};

// The twin's plants: its rig (with --setup), and N variants of it if asked for.
std::vector<tuning::PlantVariant> twin_plants(const ValidateOptions& o) {
  const std::string source = o.twin + (o.setup.empty() ? "" : " (setup " + o.setup + ")");
  toml::table table;
  if (o.setup.empty()) {
    table = model::load_rig_toml(o.twin);
  } else {
    const auto names = model::rig_setup_names(o.twin);
    if (std::find(names.begin(), names.end(), o.setup) == names.end()) {
      throw std::invalid_argument("--setup " + o.setup + ": " + o.twin + " has no [setups." +
                                  o.setup + "]");
    }
    table = model::resolve_rig_base(
        model::parse_rig_toml(model::protocol_overlay_text(o.twin, "validate", o.setup, ""),
                              source),
        source);
  }
  std::vector<tuning::PlantVariant> plants{
      {"nominal", "the twin as fitted", model::rig_params_from_table(table, source)}};
  const std::vector<tuning::PlantVariant> v =
      tuning::variants_from_files(table, source, o.variants, o.variant_ranges, o.variants_from,
                                  static_cast<std::uint64_t>(o.variant_seed));
  plants.insert(plants.end(), v.begin(), v.end());
  return plants;
}

void run_validate(ValidateOptions& o) {
  session::RunOptions s = o.run.resolved();
  s.patterns_file = o.pattern;
  // Both start at the zero position (default the middle of travel, where the twin's stages
  // start): the rig's axes move there first, wherever the last run left them.
  if (!s.control.zero_mm) s.control.zero_mm = std::array<double, 3>{0.0, 0.0, 0.0};
  std::filesystem::create_directories(o.out);
  s.log_file = (std::filesystem::path(o.out) / "measured.tsv").string();
  s.log_header = true;
  const std::string report = (std::filesystem::path(o.out) / "validate.md").string();
  s.extra_outputs.push_back({"--out", "report", report});
  const controller::ControlOptions control = session::resolve_control(s);
  const std::string twin_calib = o.twin_calib.empty() ? s.calibration_file : o.twin_calib;
  const auto calibration = session::load_calibration(twin_calib);
  if (!calibration) throw std::invalid_argument("validate: the twin needs a calibration (--calib)");
  const std::string text = core::read_input_file(o.pattern, {1 << 20, "pattern file"});
  const std::vector<tuning::PlantVariant> plants = twin_plants(o);

  // The other rig, configured (nothing moves yet): where its host sees an axis through a
  // replica of the commands it sent (a GCS controller), the twin's host is given the same view
  // (hw/gcs/sent_replica_axis.h), so both hosts correct from the same kind of v_act.
  session::RunSession session(s, o.run.backend());
  session.prepare_backend();
  // From here on SIGINT/SIGTERM set the session's stop flag instead of ending the process: the
  // predictions check it, so a stop during them ends validate at once, nothing moved.
  const std::atomic<int>* stop = session.control().stop_request;
  const auto stopped = [stop] { return stop ? stop->load() : 0; };
  const std::array<bool, 3> sent_replica = hw::sent_replica_axes(session.backend()->handles());

  // Predicted: every plant × seed, in parallel.
  const int n = o.seeds, jobs = n * static_cast<int>(plants.size());
  std::printf("rig %s: configured (%s), nothing moved; the twin predicts %d run(s) first\n",
              s.rig_file.c_str(), session.backend()->name(), jobs);
  std::fflush(stdout);
  std::vector<tuning::TaskRunMetrics> predicted(static_cast<std::size_t>(jobs));
  std::vector<std::string> errors(static_cast<std::size_t>(jobs));
  tuning::run_jobs(jobs, 0, [&](int j) {
    if (stopped()) return;
    try {
      predicted[static_cast<std::size_t>(j)] = tuning::predict_logged_run(
          plants[static_cast<std::size_t>(j / n)].rig, *calibration, control, text, o.pattern,
          static_cast<std::uint64_t>(j % n) + 1, 0.5, sent_replica);
    } catch (const std::exception& e) {
      errors[static_cast<std::size_t>(j)] = e.what();
    }
  });
  if (const int sig = stopped()) {
    throw CommandFailure(kExitSignalBase + sig,
                         "validate: stopped during the twin's prediction; nothing was moved");
  }
  for (const std::string& e : errors) {
    if (!e.empty()) throw std::invalid_argument("validate (twin): " + e);
  }
  std::printf("twin %s: %zu plant(s) × %d seed(s) predicted%s\n", o.twin.c_str(), plants.size(), n,
              sent_replica[0] || sent_replica[1] || sent_replica[2]
                  ? " (its host sees the GCS axes' command replica, as the rig's does)"
                  : "");
  std::fflush(stdout);

  // Measured: the other rig, through the session `ipamacs run` uses.
  session::SessionResult r;
  try {
    r = session.run();
  } catch (const session::Interrupted& e) {  // a stop before the run started: nothing moved
    throw CommandFailure(kExitSignalBase + e.signal(), e.what());
  }
  std::fputs(session::format_run_summary(session, r).c_str(), stdout);
  const identification::LogTable log = identification::load_log_table(s.log_file);
  const std::vector<double>& t = log.column(log.find("time_s"));
  std::vector<double> y = log.column(log.find("force_z_mn"));
  for (double& v : y) v = -v;
  const controller::PatternFile patterns = controller::parse_pattern_file(text, o.pattern);
  const tuning::TaskRunMetrics measured =
      tuning::score_force_run(patterns, 1.0 / control.frequency_hz, t, y,
                              r.outcome() != session::Outcome::kCompleted, 0.5, o.pattern);
  const std::vector<tuning::TaskRunMetrics> nominal(predicted.begin(), predicted.begin() + n);
  const auto rows =
      tuning::validation_rows(predicted, nominal, measured, 1.0 / control.frequency_hz);
  const std::string table = tuning::validation_table(rows);
  std::string md = "Validate " + o.pattern + ": twin " + o.twin + " (" +
                   std::to_string(plants.size()) + " plants × " + std::to_string(n) +
                   " seeds) against " + s.rig_file + " (" + r.backend_name +
                   "), the logged normal force (docs/protocols.md#validate)\n\n" + table;
  write_text_atomically(report, md);
  std::fputs(("\n" + table).c_str(), stdout);
  std::printf("  report:    %s\n  log:       %s\n", report.c_str(), s.log_file.c_str());
  int inconsistent = 0;
  for (const tuning::ValidationRow& row : rows) inconsistent += row.consistent ? 0 : 1;
  if (inconsistent > 0) {
    throw CommandFailure(kExitPoorFit, std::to_string(inconsistent) +
                                           " metric(s) inconsistent with the twin: the twin does "
                                           "not predict this rig (see the table)");
  }
}

}  // namespace

void add_validate(CLI::App& app) {
  auto o = std::make_shared<ValidateOptions>();
  auto* cmd = app.add_subcommand(
      "validate",
      "Predicted against measured (docs/protocols.md#validate): runs PATTERN with the gains on\n"
      "the twin (--twin, over its plant variants and noise seeds) and on --rig (the hardware, or\n"
      "any rig file, through the same session as 'ipamacs run'), scores both on the logged\n"
      "normal force (reach, overshoot, hold error, sliding offset, RMS) and gives a verdict per\n"
      "metric: consistent when the measured value lies within the twin's range widened by the\n"
      "noise scatter of its seeds. Exit status 5 when a metric is inconsistent. Both start at\n"
      "the zero position (--zero, default 0,0,0: the middle of travel): the rig's axes move\n"
      "there first.\n"
      "Example (the twin behind the GCS emulator and the software DAQ board):\n"
      "  ipamacs emulate gcs --rig data/rig/published.toml --ready &\n"
      "  ipamacs validate wedge.txt --gains tuned.toml --twin data/rig/emulator_wedge.toml \\\n"
      "      --rig data/rig/emulator_wedge.toml --calib data/calibration/published_needle.calib");
  cmd->add_option("PATTERN", o->pattern, "Movement-pattern file with F() on Z")->required();
  add_run_options(*cmd, o->run);
  cmd->add_option("--twin", o->twin, "The twin's rig file (the prediction)")->required();
  cmd->add_option("--twin-calib", o->twin_calib, "The twin's calibration (default: --calib)");
  cmd->add_option("--setup", o->setup, "Select the twin's [setups.NAME]");
  cmd->add_option("--variants", o->variants, "Plant variants of the twin besides the nominal")
      ->check(in_range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--variant-ranges", o->variant_ranges, "TOML: rig key = [low, high]");
  cmd->add_option("--variants-from", o->variants_from, "A fitted rig file's [fit] uncertainty");
  cmd->add_option("--variant-seed", o->variant_seed, "Seed of the variants' sampling")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Noise seeds per plant (the scatter the verdict allows)")
      ->check(in_range(1, 64))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Directory for the report and the measured log")
      ->capture_default_str();
  cmd->footer(
      "Exit status: 0 every metric consistent, 5 some inconsistent (the report says "
      "which), 1 input refused, 3/4/128+N as 'ipamacs run'.");
  cmd->callback([o]() { run_validate(*o); });
}

}  // namespace ipamacs::app
