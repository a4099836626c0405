#pragma once
// A PI GCS motion controller in software, with the reference rig's stages behind it: each
// axis is a model::Stage (trajectory generator, servo filter, drive and encoder replicas),
// advanced in real time (CLOCK_MONOTONIC) by the emulator's own thread. It speaks the GCS
// subset the ipamacs client uses, over TCP and over a pseudo-terminal (a serial line without
// hardware), so the hardware path (GcsClient, GcsAxis, the real-time loop) can be run and
// tested with no controller attached.
//
// The command set, its error codes and the position counter are the interpreter's
// (hw/gcs/gcs_interpreter.h); the emulator is its server: it reads lines from every client,
// hands them to the interpreter in arrival order, queues the answers and advances the model
// to the monotonic clock between them. A line longer than 1024 bytes without LF is discarded
// with error 3.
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

#include "hw/gcs/gcs_interpreter.h"

namespace ipamacs::hw {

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
