#pragma once
// A PI GCS motion controller in software, with the reference rig's stages behind it: each
// axis is a model::Stage (trajectory generator, servo filter, drive and encoder replicas),
// advanced in real time (CLOCK_MONOTONIC) by the emulator's own thread. It speaks the GCS
// subset the ipamacs client uses, over TCP and over a pseudo-terminal (a serial line without
// hardware), so the hardware path (GcsClient, GcsAxis, the real-time loop) can be run and
// tested with no controller attached.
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
// Test hooks: set_answer_delay() holds answers back (a stalled controller; infinity: none
// is ever sent), drop_connections() closes every client connection and the pty (the client
// sees a closed link). axis() is the model's ground truth. All methods are thread-safe.
//
//   GcsEmulator emu;                        // reference rig, servo off, not referenced
//   int port = emu.listen_tcp("127.0.0.1", 0);
//   auto gcs = GcsClient::open("127.0.0.1:" + std::to_string(port));

#include <array>
#include <memory>
#include <string>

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

class GcsEmulator {
 public:
  /// Starts the emulator thread (stages at power-on state). Throws std::invalid_argument.
  explicit GcsEmulator(GcsEmulatorOptions options);
  GcsEmulator();  ///< the reference rig (model::default_rig_params())
  /// Stops the thread and closes every connection, the listener and the pty.
  ~GcsEmulator();
  GcsEmulator(const GcsEmulator&) = delete;
  GcsEmulator& operator=(const GcsEmulator&) = delete;

  /// Listens on address:port (port 0: an ephemeral port). Returns the bound port. Throws
  /// std::runtime_error (address, errno text) if it cannot; one listener at a time.
  int listen_tcp(const std::string& address = "127.0.0.1", int port = 50000);
  /// Opens a pseudo-terminal and returns the slave's path (/dev/pts/N), which a client opens
  /// as its serial device. One pty at a time; a new call after drop_connections() opens a
  /// new one. Throws std::runtime_error.
  std::string open_pty();

  /// Answers leave at least `seconds` after their query arrived (order kept); infinity:
  /// queries that arrive while it is set are never answered (commands still execute).
  void set_answer_delay(double seconds);
  /// Closes all client connections (TCP) and the pty; the listener stays open.
  void drop_connections();

  GcsAxisSnapshot axis(int index) const;  ///< index 0 … 2
  long commands_received() const;
  /// Whether the thread runs on SCHED_FIFO (options.realtime_priority granted); false until
  /// the thread has started.
  bool realtime() const;
  long connections_accepted() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ipamacs::hw
