#pragma once
// The options of `ipamacs run` that other commands share (`check`, `fit rig`): one
// definition of each option, its default (controller::ControlOptions') and its help text.
//
//   RunOptions o;  add_run_options(*cmd, o);   // then o.resolved() in the callback

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "app/commands.h"
#include "controller/smoothing.h"
#include "session/run_session.h"

namespace ipamacs::app {

// The command line's view of session::RunOptions. Every control default is
// controller::ControlOptions' (bound directly, or, for the options the command line spells
// differently, initialised from it): one set of defaults.
struct RunOptions {
  session::RunOptions session;
  std::string filter = controller::smoothing_kind_name(controller::ControlOptions{}.smoothing);
  bool no_correction = !controller::ControlOptions{}.velocity_correction;
  std::int64_t seed = -1;
  std::string plot;
  std::string json;         // run: the result as JSON (app/json_out.h)
  bool realtime = false;    // run --realtime: a simulated rig paced at wall-clock speed
  std::string serve;        // run --serve [HOST:]PORT (live/live_server.h; empty: none)
  std::string serve_token;  // run --serve-token
  std::vector<double> zero;
  RunOptions() {
    session.rig_file = default_rig_file();
    session.calibration_file = default_calibration_file();
  }
  /// The command line's spellings, into the session's options.
  session::RunOptions resolved() const;
  /// The rig file's backend, with --seed if given; with --realtime a simulated one is paced at
  /// wall-clock speed (hw/paced_rig.h).
  session::BackendFactory backend() const;
};

/// --rig, --calib, --freq, --zero, --gains, --filter, --samples, --cutoff and the other
/// control options of `ipamacs run` (everything but PATTERNS and the outputs), bound to `cli`.
void add_run_options(CLI::App& cmd, RunOptions& cli);

}  // namespace ipamacs::app
