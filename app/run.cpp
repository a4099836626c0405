// ipamacs run PATTERNS / ipamacs check PATTERNS: the control program on the rig the
// rig file describes (default: the simulated reference rig). The session around it (order of
// checks, signals, referencing, log writer, real-time setup, summary) is the library
// session/run_session.h; this file maps the command line onto it and its outcome onto the
// exit status.
#include <signal.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/exit_status.h"
#include "app/json_out.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "app/run_options.h"
#include "live/live_feed.h"
#include "live/live_server.h"
#include "session/run_report.h"
#include "session/run_session.h"
#include "session/stop_on_signals.h"

namespace ipamacs::app {
namespace {

// PATTERNS and the options `run`, `check` and `fit rig` share (app/run_options.h): check
// validates exactly what run would (the same control options, gains, calibration and rig).
void add_shared(CLI::App& cmd, RunOptions& cli) {
  cmd.add_option("PATTERNS", cli.session.patterns_file,
                 "Movement-pattern file (docs/file_formats.md#patterns)")
      ->required();
  add_run_options(cmd, cli);
}

int run_check(const RunOptions& cli) {
  session::RunSession session(cli.resolved(), cli.backend());
  const session::CheckResult c = session.check();
  const session::RunOptions& o = session.options();
  for (const auto& i : c.issues) std::printf("%s\n", i.text().c_str());
  for (const auto& p : c.rig_problems) std::printf("%s: %s\n", o.rig_file.c_str(), p.c_str());
  const std::size_t n = c.issues.size() + c.rig_problems.size();
  if (n != 0) {
    std::printf("%s: %zu problem%s; nothing would run\n", o.patterns_file.c_str(), n,
                n == 1 ? "" : "s");
    return 1;
  }
  std::printf("%s: OK, %zu pattern%s, %.3f s at %g Hz on the %s\n", o.patterns_file.c_str(),
              c.patterns, c.patterns == 1 ? "" : "s", c.total_s, session.control().frequency_hz,
              c.backend_name.c_str());
  return 0;
}

// The exit status of a run that ended (exit_status.h).
int status_of(const session::SessionResult& r) {
  switch (r.outcome()) {
    case session::Outcome::kCompleted:
      return kExitOk;
    case session::Outcome::kFault:
      return kExitRunFault;
    case session::Outcome::kStopFailure:
      return kExitStopFailure;
    case session::Outcome::kSignal:
      return kExitSignalBase + r.summary.stop_signal;
  }
  return kExitRunFault;
}

// The run's result document (docs/file_formats.md#json, schema ipamacs.run).
nlohmann::json run_json(const session::RunSession& session, const session::SessionResult& r,
                        int status) {
  const session::RunOptions& o = session.options();
  const controller::ControlOptions& c = session.control();
  const controller::RunSummary& s = r.summary;
  nlohmann::json j = json_document("run");
  j["patterns_file"] = o.patterns_file;
  j["rig_file"] = o.rig_file;
  j["rig_digest"] = file_digest(o.rig_file);
  j["backend"] = r.backend_name;
  j["log_file"] = o.log_file;
  j["log_rows"] = r.log_rows;
  j["frequency_hz"] = c.frequency_hz;
  j["smoothing"] = {{"kind", controller::smoothing_kind_name(c.smoothing)},
                    {"samples", c.samples},
                    {"cutoff_hz", c.cutoff_hz},
                    {"across_periods", c.smoothing_across_periods}};
  j["velocity_correction"] = c.velocity_correction;
  j["formula_law"] = s.formula_law;
  j["pid_form"] = c.pid_form == controller::PidForm::kPublished ? "published" : "rate-independent";
  nlohmann::json gains = nlohmann::json::object();
  for (int a = 0; a < 3; ++a) gains[std::string(1, "xyz"[a])] = json_gains(c.gains[a]);
  j["gains"] = gains;
  j["outcome"] = {{"completed", r.outcome() == session::Outcome::kCompleted},
                  {"exit_status", status},
                  {"stop_reason", s.stop_reason}};
  j["patterns_run"] = s.patterns_run;
  j["periods"] = s.periods;
  j["duration_s"] = s.duration_s;
  j["wall_s"] = r.wall_s;
  j["force_mn"] = {{"lateral", {s.force_min_mn[0], s.force_max_mn[0]}},
                   {"normal", {s.force_min_mn[1], s.force_max_mn[1]}}};
  j["events"] = {{"limit_clips", s.limit_events},
                 {"uncorrectable_periods", s.uncorrectable},
                 {"camera_frames", s.trigger_edges},
                 {"overruns", s.overruns}};
  nlohmann::json tracking = nlohmann::json::array();
  for (const controller::TrackingError& t : s.tracking) {
    tracking.push_back({{"pattern", t.pattern + 1},
                        {"axis", std::string(1, "xyz"[t.axis])},
                        {"rms_mm", t.rms_mm},
                        {"max_mm", t.max_mm},
                        {"max_at_s", t.max_at_s}});
  }
  j["tracking"] = tracking;
  if (r.real_time) {  // wall-clock rigs (hardware, loopback, --realtime): wake-up lateness
    const hw::LatencyStats& l = s.latency;
    j["timing"] = {{"wakeups", l.samples},
                   {"median_us", l.median_s * 1e6},
                   {"p99_us", l.p99_s * 1e6},
                   {"p999_us", l.p999_s * 1e6},
                   {"max_us", l.max_s * 1e6},
                   {"missed", l.missed},
                   {"longest_missed_streak", l.longest_streak}};
  } else {
    j["timing"] = nullptr;
  }
  return j;
}

// What the live view shows of the run before its first period (live/live_feed.h).
nlohmann::json live_run_info(session::RunSession& session) {
  const session::RunOptions& o = session.options();
  nlohmann::json j;
  j["patterns_file"] = o.patterns_file;
  j["rig_file"] = o.rig_file;
  j["backend"] = session.backend() ? session.backend()->name() : "";
  j["log_file"] = o.log_file;
  j["frequency_hz"] = session.control().frequency_hz;
  nlohmann::json patterns = nlohmann::json::array();
  static const char* const kModes[] = {"abs", "formula", "force"};
  for (const controller::Pattern& p : session.patterns().patterns) {
    nlohmann::json axes = nlohmann::json::array();
    for (int a = 0; a < 3; ++a) {
      const controller::AxisMode& m = p.axes[a];
      axes.push_back({{"mode", kModes[static_cast<int>(m.kind)]},
                      {"text", m.kind == controller::ModeKind::kAbsolute
                                   ? "abs(" + json_number(m.absolute_mm).dump() + ")"
                                   : m.expression}});
    }
    patterns.push_back({{"duration_s", p.duration_ms * 1e-3}, {"axes", axes}});
  }
  j["patterns"] = patterns;
  j["total_s"] = session.patterns().duration_s();
  return j;
}

// The live view of --serve around one run: the feed the loop publishes into and the server
// that shows it; started once the backend exists (stop requests are caught from then on).
struct LiveView {
  live::LiveFeed feed;
  std::unique_ptr<live::LiveServer> server;
  explicit LiveView(double frequency_hz) : feed(frequency_hz) {}
};

std::unique_ptr<LiveView> start_live_view(const RunOptions& cli, session::RunSession& session) {
  if (cli.serve.empty()) return nullptr;
  auto v = std::make_unique<LiveView>(session.control().frequency_hz);
  live::LiveServerOptions so;
  so.token = cli.serve_token;
  v->server =
      std::make_unique<live::LiveServer>(live::parse_serve_address(cli.serve), so, v->feed, [] {
        static const char kMsg[] = "ipamacs: stop requested from the live view\n";
        std::fputs(kMsg, stderr);
        session::StopOnSignals::request(SIGINT);  // exactly Ctrl-C's safe stop
      });
  v->feed.set_run(live_run_info(session).dump());
  v->server->start();
  std::printf("  live view: %s\n", v->server->url().c_str());
  std::fflush(stdout);
  return v;
}

void run_patterns(const RunOptions& cli) {
  session::RunOptions resolved = cli.resolved();
  // What made the log (docs/file_formats.md#log-metadata), before its column names.
  resolved.log_metadata =
      metadata_header({{"rig", resolved.rig_file},
                       {"rig_digest", file_digest(resolved.rig_file)},
                       {"pattern", resolved.patterns_file},
                       {"pattern_digest", file_digest(resolved.patterns_file)},
                       {"seed", cli.seed >= 0 ? std::to_string(cli.seed) : "the rig file's"},
                       {"gains", resolved.gains_file.empty() ? "published" : resolved.gains_file},
                       {"calibration", resolved.calibration_file}});
  if (!cli.json.empty()) resolved.extra_outputs.push_back({"--json", "JSON result", cli.json});
  session::RunSession session(resolved, cli.backend());
  // --serve's address is checked before anything is read or moved.
  if (!cli.serve.empty()) {
    live::require_token_off_loopback(live::parse_serve_address(cli.serve), cli.serve_token);
  }
  std::unique_ptr<LiveView> live;
  try {
    session.validate();
    session.prepare_backend();
    live = start_live_view(cli, session);
    session.reference();  // readiness / referencing
  } catch (const session::Interrupted& e) {
    throw CommandFailure(kExitSignalBase + e.signal(), e.what());
  }
  const session::RunOptions& o = session.options();
  std::fputs(session::format_run_start(session).c_str(), stdout);
  std::fflush(stdout);
  const double total_s = session.patterns().duration_s();
  auto last = std::chrono::steady_clock::now();
  const bool tty = isatty(fileno(stderr));
  const session::SessionResult r = session.run(
      [&](int k, int n, double t) {
        const auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - last).count() < 0.5) return;
        last = now;
        std::fprintf(stderr, "%s  pattern %d of %d, %.2f of %.2f s%s", tty ? "\r" : "", k + 1, n, t,
                     total_s, tty ? "   " : "\n");
      },
      live ? &live->feed : nullptr);
  if (live) {  // the page shows how it ended; open streams get the end, then the server goes
    const int status = status_of(r);
    live->feed.set_result(nlohmann::json{
        {"completed", r.outcome() == session::Outcome::kCompleted},
        {"exit_status", status},
        {"stop_reason", r.summary.stop_reason},
        {"log_file", o.log_file},
        {"log_rows", r.log_rows},
        {"periods",
         r.summary.periods}}.dump());
    live->server->drain(2.0);
    live->server->stop();
  }
  if (tty) std::fprintf(stderr, "\r%60s\r", "");
  if (!r.summary.tracking_warning.empty()) {
    std::fprintf(stderr, "warning: %s\n", r.summary.tracking_warning.c_str());
  }
  std::fputs(session::format_run_summary(session, r).c_str(), stdout);
  if (!cli.plot.empty() && r.log_rows > 0) {
    plot_log({cli.plot,
              "ipamacs run " + short_name(o.patterns_file),
              o.log_file,
              "time [s]",
              "position [mm]",
              "force [mN]",
              {{3, "X [mm]", false},
               {4, "Y [mm]", false},
               {5, "Z [mm]", false},
               {6, "lateral force [mN]", true},
               {7, "normal force [mN]", true}}});
    std::printf("  plot:      %s\n", cli.plot.c_str());
  }
  if (!cli.json.empty()) {
    write_json(cli.json, run_json(session, r, status_of(r)));
    std::printf("  json:      %s\n", cli.json.c_str());
  }
  if (r.outcome() != session::Outcome::kCompleted) {
    std::fputs(session::format_run_stop(r).c_str(), stdout);
    std::fflush(stdout);
    throw CommandFailure(status_of(r), session::run_stop_message(r));
  }
}

}  // namespace

void add_run(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* run = app.add_subcommand(
      "run",
      "Run a movement-pattern file with the control program on the rig of --rig\n"
      "(default: the simulated reference rig) and stream the 9-column log.\n"
      "Example: ipamacs run data/patterns/wedge_force_feedback.txt --log wedge.tsv --plot "
      "wedge.png");
  add_shared(*run, *o);
  run->footer(
      "Everything is validated before anything moves or is written; a fault during the run\n"
      "halts all axes and leaves the log complete up to it. Exit status: 0 done, 1 input\n"
      "refused (nothing moved), 2 usage, 3 a fault ended the run, 4 the stop did not reach\n"
      "every axis, 130/143 Ctrl-C/SIGTERM.");
  run->add_option("--seed", o->seed, "Noise seed of the simulated rig (default: rig file)")
      ->check(non_negative_number());
  run->add_option("--log", o->session.log_file,
                  "Log file (9 TAB-separated columns, docs/file_formats.md#log)")
      ->capture_default_str();
  run->add_flag("--log-header", o->session.log_header,
                "Start the log with its metadata lines (docs/file_formats.md#log-metadata) and "
                "a '#' line naming the columns; without it the log is the bare 9 columns");
  run->add_option("--json", o->json,
                  "Write the run's result as JSON (docs/file_formats.md#json: outcome, forces, "
                  "tracking, the controller used)");
  run->add_option("--plot", o->plot, "Draw positions and forces as a PNG (gnuplot)");
  run->add_option("--serve", o->serve,
                  "Serve the live view of the run at [HOST:]PORT (default host 127.0.0.1; port "
                  "0: an ephemeral one, printed): scopes, the operator panel and a Stop button "
                  "that is Ctrl-C's safe stop (docs/live_view.md)");
  run->add_option("--serve-token", o->serve_token,
                  "With --serve: every request must carry this token (?token=, the page's "
                  "address as printed); required for an address other than loopback");
  run->add_flag("--realtime", o->realtime,
                "Pace a simulated rig at wall-clock speed (the run lasts as long as its "
                "patterns, timed as on hardware): to rehearse a protocol in the live view");
  run->add_flag("--reference", o->session.reference,
                "Hardware axes: switch the servos on and reference them (FRF/FNL/FPL as the "
                "rig file says) before the run; without it a rig that is not ready is refused");
  run->callback([o]() { run_patterns(*o); });

  auto c = std::make_shared<RunOptions>();
  auto* check = app.add_subcommand(
      "check",
      "Validate a movement-pattern file without running it, exactly as 'run' would with the\n"
      "same options: syntax, expressions finite over the whole pattern, force references\n"
      "inside --force-limit, patterns at least half a period long, travel range, velocity\n"
      "limit, camera buffer, F() only where a force channel exists, calibration where\n"
      "forces are needed, the rig file and the rig's readiness. Exit status 1 on any problem.");
  add_shared(*check, *c);
  check->callback([c]() {
    if (run_check(*c) != 0) throw CLI::RuntimeError(1);
  });
}

}  // namespace ipamacs::app
