// ipamacs view PATH: the live view's page for a finished run or result (live/live_server.h in
// view mode): a log, a result file with the files named after it (fit motor, fit rig, tune,
// calibrate: the JSON, the plot data), or an experiment's output folder. Serves until Ctrl-C
// (or --for seconds); nothing but the listed files is reachable.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "app/commands.h"
#include "live/live_server.h"
#include "live/served_files.h"
#include "session/stop_on_signals.h"

namespace ipamacs::app {
namespace {

struct ViewOptions {
  std::string path;
  std::string serve = "127.0.0.1:8080";
  std::string token;
  double for_s = 0;
};

void view(const ViewOptions& o) {
  const live::ServeAddress address = live::parse_serve_address(o.serve);
  const live::ServedFiles files(o.path);
  live::LiveServerOptions so;
  so.token = o.token;
  live::LiveServer server(address, so, files);
  session::StopOnSignals signals;
  server.start();
  std::printf("  view: %s\n", server.url().c_str());
  std::printf("  serving %zu file%s of %s; Ctrl-C ends\n", files.entries().size(),
              files.entries().size() == 1 ? "" : "s", o.path.c_str());
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  while (signals.flag()->load() == 0) {
    if (o.for_s > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
            o.for_s) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  server.stop();
}

}  // namespace

void add_view(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  auto* cmd = app.add_subcommand(
      "view",
      "Show a finished run or result in the browser: a 9-column log (the live view's scopes),\n"
      "a result file and the files named after it (fit.json with fit.png.1.tsv: measured vs\n"
      "model with the residual below), or an experiment's output folder (tables, figures,\n"
      "logs). docs/live_view.md\n"
      "Example: ipamacs view wedge_out --serve 8080   (then open http://127.0.0.1:8080/)");
  cmd->add_option("PATH", o->path, "A log, a result file or a folder")->required();
  cmd->add_option("--serve", o->serve,
                  "[HOST:]PORT to serve at (default host 127.0.0.1; port 0: an ephemeral one, "
                  "printed)")
      ->capture_default_str();
  cmd->add_option("--serve-token", o->token,
                  "Every request must carry this token (?token=); required for an address "
                  "other than loopback");
  cmd->add_option("--for", o->for_s, "Serve this many seconds, then exit (default: until Ctrl-C)")
      ->check(non_negative_number());
  cmd->footer(
      "Only the files listed on the page can be fetched: for a folder, its files (three levels,\n"
      "no link out of it); for a file, it and the files beside it whose names start with its\n"
      "stem and a dot. Exit status 0 when ended by Ctrl-C, SIGTERM or --for.");
  cmd->callback([o]() { view(*o); });
}

}  // namespace ipamacs::app
