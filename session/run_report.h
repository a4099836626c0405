#pragma once
// The run summary as text: one formatter for every place that reports a control-program run
// (`ipamacs run`, the experiment tables). The `ipamacs run` block is
//   run: P on the B at 50 Hz (mean, 10 samples, velocity correction on, formulas: absolute
//        trajectory)
//     patterns:  9 of 9 run, 600 periods, 12.000 s
//     log:       600 rows -> run.tsv
//     forces:    lateral … mN, normal … mN
//     events:    … limit clips, … periods without exact velocity correction, … camera
//                frames, … overruns
//     limits:    first clip at 1.230 s: X axis at its travel limit        (only after a clip)
//     tracking:  worst: … , then one line per axis and pattern (at most 30)
//     WARNING:   the tracking warning                                     (only with one)
//     timing:    wake-up lateness; real-time setup       (real-time rigs), or
//     speed:     12.000 s in 0.100 s wall (120x real time)   (simulated time)
// and, after a stop, format_run_stop()'s lines ("STOP FAILURES: …", "stopped: …").
//
//   std::fputs(format_run_summary(session, result).c_str(), stdout);
//   std::fputs(format_run_stop(result).c_str(), stdout);

#include <string>

#include "controller/control_program.h"
#include "session/run_session.h"

namespace ipamacs::session {

/// "X axis at its velocity limit": where a run's first limit clip happened (axis X when
/// first_limit_axis is unset).
std::string first_clip_text(const controller::RunSummary& s);

/// One line about a run for a table's notes, times with `decimals` decimals:
/// "aborted at 2.34 s: <stop reason>", "3 clip(s), first at 2.34 s: X axis at its travel
/// limit", or "" for a run that completed without a clip.
std::string run_note(const controller::RunSummary& s, int decimals = 2);

/// What the run will use, printed before it starts (`session` after reference()):
///   controller: force PID (rate-independent) on Z: G 0.3555, Ti 107 reference periods of
///               20 ms (2.14 s), Td 0.01983 s; smoothing mean of 10 samples; velocity
///               correction on; position formulas: absolute trajectory
/// The force PID line names every axis with an F() pattern ("force PID: not used" without),
/// and the options beyond the published law where a gains file switches them on.
std::string format_run_start(const RunSession& session);

/// The `ipamacs run` block above, from "run:" to "timing:"/"speed:" (the tracking warning
/// included, as its "  WARNING:" line). `session` after run() (its options, patterns and
/// resolved control options).
std::string format_run_summary(const RunSession& session, const SessionResult& r);

/// After a stop: "  STOP FAILURES: …" and "  stopped: …" lines, or "  stopped: …; all axes
/// halted, log …"; "" when the run completed.
std::string format_run_stop(const SessionResult& r);

/// What the run's error message says when it ends with a stop ("run stopped: …"); "" when it
/// completed.
std::string run_stop_message(const SessionResult& r);

}  // namespace ipamacs::session
