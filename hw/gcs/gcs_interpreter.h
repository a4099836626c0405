#pragma once
// The command interpreter of the GCS emulator (hw/gcs/gcs_emulator.h): a PI GCS motion
// controller's state and command set with the reference rig's stages behind it, each axis a
// model::Stage (trajectory generator, servo filter, drive and encoder replicas). It knows
// no sockets, threads or clock: the server hands it one line at a time and tells it the
// model time, so a test can feed command lines and check the replies directly.
//
// Axes "1", "2", "3" are the rig's X, Y, Z. Commands (answers end as GCS specifies: non-final
// lines with " \n"; queries without axes answer for all axes):
//   *IDN?  ERR?  HLP?  SAI?  CST? [ax…]
//   SVO ax 0|1 …   SVO? [ax…]          servo; off = motor command 0 (the model's open loop)
//   FRF|FNL|FPL [ax…]   FRF? [ax…]     referencing: moves to the reference switch (0, the
//                                      middle of travel) or to a travel end at
//                                      reference_velocity_mm_s; referenced when there
//   MOV ax pos …   MOV? [ax…]          absolute move with the axis' VEL, ACC (speeding up)
//                                      and DEC (slowing down); a MOV during a move blends
//   VEL|ACC|DEC ax value …   VEL?|ACC?|DEC? [ax…]   settings; they act from the next MOV
//   POS? [ax…]   ONT? [ax…]            encoder position; on target = profile ended, servo on,
//                                      |encoder − commanded| ≤ on_target_window_mm
//   HLT [ax…]   STP                    smooth stop at DEC / abrupt stop (all axes); both set
//                                      error 10, as PI controllers do
//   TMN? [ax…]   TMX? [ax…]            travel limits ±travel_mm/2
// Error behaviour, like a controller: the command is not executed, the code is kept until
// ERR? reads it (a later error replaces it), and a refused *query* sends no answer.
//   unknown command 2 · bad number or argument count 1 · unknown axis 15 · MOV with servo
//   off, unreferenced or while referencing 5 · MOV outside TMN…TMX 7 · VEL outside
//   (0, max_velocity_mm_s] 8 · ACC/DEC outside (0, 1e5] 17 · FRF/FNL/FPL with servo off 5.
// The codes and their meanings are PI's (gcs_client.cpp's table says where from); which code
// a given PI controller raises for which refusal, and that a refused query stays silent, is
// our reading of PI's documentation and drivers, not a recorded C-863/C-884 session.
// Not modelled: limit switches, following-error servo-off (1024), the single-character
// commands (#5, #7, #24), RON, SPA parameters, macros, the data recorder.
//
// Positions: at power-on the carriage is at power_on_position_mm (true frame, reference
// switch at 0) and the position counter reads 0 there; referencing moves to the switch or
// travel end and sets the counter to the true position (FRF: 0, FNL: TMN, FPL: TMX).
//
// Model time: advance_to(t) runs every stage to t [s since power-on] (t never decreasing) and
// completes a referencing run whose move has ended; execute() acts at the current model time.
//
// Threading: none; one caller at a time (the emulator serialises it under its mutex).
// Bad input: the constructor throws std::invalid_argument (GcsEmulatorOptions::validate());
// execute() never throws for any line (a refused line sets the error code, see above);
// axis() throws std::out_of_range for an index outside 0 … 2.
//
//   GcsInterpreter gcs(emulator_options_for_rig(model::default_rig_params()));
//   gcs.execute("SVO? 1 2");   // "1=0 \n2=0\n"
//   gcs.execute("MOV 1 1");    // "" (refused: servo off), then ERR? answers "5\n"

#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "model/command_path.h"
#include "model/rig.h"
#include "model/stage.h"

namespace ipamacs::hw {

struct GcsEmulatorOptions {
  std::array<model::StageParams, 3> stages;  ///< X, Y, Z as axes "1", "2", "3"
  std::array<std::string, 3> stage_names{"IPAMACS-REF-X", "IPAMACS-REF-Y", "IPAMACS-REF-Z"};
  /// True carriage position at power-on [mm] (the reference switch is at 0).
  std::array<double, 3> power_on_position_mm{0.0, 0.0, 0.0};
  /// Servo on and referenced at power-on (skips SVO and FRF; for quick manual sessions).
  bool power_on_ready = false;
  double reference_velocity_mm_s = 5.0;
  double on_target_window_mm = 0.001;   ///< 8 counts of the reference encoder
  double power_on_velocity_mm_s = 1.0;  ///< VEL before any VEL command
  std::string idn = "ipamacs, GCS emulator (model/ stages), 0, 0.1";
  /// SCHED_FIFO priority of the emulator's thread, where the system permits it (else normal
  /// scheduling; GcsEmulator::realtime() says which). A controller has its own processor: the
  /// host's load must not delay its answers or its commands, or a busy machine starves the
  /// emulated hardware and a host loop on SCHED_FIFO waits for it all the same (seen: 441 ms
  /// periods). Below the run's 80, so it does not preempt the loop it serves. 0: normal.
  int realtime_priority = 70;
  /// How late MOV and HLT act on the stages (model/command_path.h: latency, jitter, FIFO, the
  /// first servo cycle at or after the arrival), as the rig's [command_path] says: the host's
  /// command path of the emulated controller, so the emulator behind a twin is as late as the
  /// twin. Queries answer at once, STP and SVO 0 act at once and drop what is pending. The
  /// cycle is the X stage's servo cycle. Default: none (every command at once).
  model::CommandPathParams command_path;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// The rig file's stages (model::load_rig_params) behind the emulator.
GcsEmulatorOptions emulator_options_for_rig(const model::RigParams& rig);

/// Ground truth of one axis, in the controller's frame.
struct GcsAxisSnapshot {
  double time_s = 0;        ///< model time (seconds since the emulator started)
  double position_mm = 0;   ///< what POS? answers
  double commanded_mm = 0;  ///< trajectory generator position
  double profile_velocity_mm_s = 0;
  double velocity_setting_mm_s = 0;  ///< VEL?
  double target_mm = 0;              ///< MOV?
  bool servo = false;
  bool referenced = false;
  bool referencing = false;
  bool moving = false;  ///< profile not ended
  /// When the last MOV took effect: the start of the servo cycle it acts from, on
  /// std::chrono::steady_clock [s since its epoch], so a test can compare it with its own
  /// send times (the emulator's thread may take a command up late on a busy machine). 0: none.
  double move_started_s = 0;
};

class GcsInterpreter {
 public:
  static constexpr int kAxes = 3;  ///< "1", "2", "3": the rig's X, Y, Z

  /// The stages at their power-on state, model time 0. `origin_s`: the steady_clock time
  /// [s since its epoch] of model time 0, for GcsAxisSnapshot::move_started_s. Throws
  /// std::invalid_argument (options.validate()).
  explicit GcsInterpreter(GcsEmulatorOptions options, double origin_s = 0.0);
  ~GcsInterpreter();
  GcsInterpreter(const GcsInterpreter&) = delete;
  GcsInterpreter& operator=(const GcsInterpreter&) = delete;

  /// Runs the stages to model time t_s [s] and ends referencing runs that have arrived.
  void advance_to(double t_s);
  /// Executes one command line (without its LF; a trailing CR already removed) and returns
  /// the answer, framed as GCS specifies: "" for commands and for refused queries.
  std::string execute(std::string_view line);
  /// Sets the error code ERR? reports next, for refusals of the transport (3: a line too long).
  void set_error(int code);

  /// Ground truth of axis `index` (0 … 2) at the current model time.
  GcsAxisSnapshot axis(int index) const;
  /// Lines executed so far (blank ones included).
  long commands() const;
  const GcsEmulatorOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ipamacs::hw
