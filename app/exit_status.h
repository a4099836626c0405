#pragma once
// Exit status of the ipamacs command (documented in the README, "Exit status"):
//   0    success
//   1    input refused: a file, option or rig that fails validation; nothing moved and no
//        output file was written (also: check found problems, a device is in use)
//   2    command-line usage error (unknown option, missing argument…)
//   3    a fault ended the run: all axes halted, the log complete up to the fault (force
//        limit, device error, log write failure, following error, missed deadlines…)
//   4    a fault ended the run and the stop could not be delivered to every axis: check
//        the stages
//   5    a fit not to be trusted: `fit motor`, `fit arx`, `calibrate` refused by a gate
//        (identification/fit_gates.h), `fit rig` poor (a key at its bound, keys the runs
//        cannot tell apart, a run not reproduced); nothing written unless --force;
//        `validate`: a metric of the measured run is inconsistent with the twin's prediction
//   128+N  stopped by signal N (130: SIGINT / Ctrl-C, 143: SIGTERM); axes halted, log
//        complete
// A command throws CommandFailure to end with one of these; any other exception is
// reported as "ipamacs: message" with status 1.

#include <stdexcept>
#include <string>

namespace ipamacs::app {

enum ExitStatus : int {
  kExitOk = 0,
  kExitInputRefused = 1,
  kExitUsage = 2,
  kExitRunFault = 3,
  kExitStopFailure = 4,
  kExitPoorFit = 5,
  kExitSignalBase = 128,
};

class CommandFailure : public std::runtime_error {
 public:
  CommandFailure(int status, const std::string& message)
      : std::runtime_error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

}  // namespace ipamacs::app
