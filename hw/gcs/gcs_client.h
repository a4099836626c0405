#pragma once
// Client side of PI's General Command Set (GCS 2.0, ASCII) over a Transport.
//
// Framing, as PI specifies it: a command is one line terminated by LF ("MOV 1 2.5\n").
// Commands without '?' produce no answer; queries answer with one or more lines, and every
// non-final line of an answer ends in space + LF:
//   "POS? 1\n"      → "1=2.500000\n"
//   "TMN?\n"        → "1=-12.5 \n2=-12.5 \n3=-12.5\n"      (all axes: a multi-line answer)
// Per-axis answers are "axis=value" lines (find_axis_value() picks one).
// The controller keeps one error code, set by a failed command and cleared by reading it
// with "ERR?". So every command() is sent as "<command>\nERR?\n" in one write and the ERR?
// answer read; a non-zero code throws GcsError with the code's documented meaning
// (gcs_error_text()). A controller does not answer an unknown or malformed query at all (it
// only sets the error code), so such a query ends in a timeout.
//
// Per-period use (the control loop) has two allocation-free paths:
//   - command_deferred(): writes "<command>\nERR?\n" and returns at once; the ERR? answer is
//     collected by the next exchange (or flush()), which throws if it was non-zero. One write
//     per period instead of a round trip; errors surface one exchange later.
//   - query() / query_double(): one write, one answer; the answer view lives in the client's
//     buffer until the next call.
// Answers arrive in request order. When an answer times out the client still expects it and
// discards it when it comes, so a late answer is never taken for the next query's. An answer
// that never comes (a query the controller refused) leaves the client one answer behind:
// call resync() after such a timeout (it drops everything pending and in flight).
//
// Errors: TransportError (link failure, closed peer, timeout — timed_out()), GcsError (the
// controller's code), GcsProtocolError (an answer of the wrong shape). Not thread-safe; one
// client may serve several axes of one controller from one thread.
//
//   auto gcs = GcsClient::open("127.0.0.1:50000");
//   gcs->command("SVO 1 1");   double x = gcs->query_double("POS? 1", "1");

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hw/gcs/gcs_transport.h"

namespace ipamacs::hw {

/// The controller refused a command: ERR? returned a non-zero code.
class GcsError : public std::runtime_error {
 public:
  GcsError(int code, const std::string& what) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

/// An answer that does not have the shape its query asks for.
class GcsProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// GCS controller error codes used by this toolkit (numbers and names from PI's list).
enum GcsErrorCode : int {
  kGcsNoError = 0,
  kGcsParamSyntax = 1,
  kGcsUnknownCommand = 2,
  kGcsMoveWithoutRefOrNoServo = 5,
  kGcsPosOutOfLimits = 7,
  kGcsVelOutOfLimits = 8,
  kGcsStop = 10,
  kGcsInvalidAxisIdentifier = 15,
  kGcsParamOutOfRange = 17,
};

/// "position out of limits (PI_CNTR_POS_OUT_OF_LIMITS)" for code 7, … ; codes not in the
/// table: "controller error 1234 (not in ipamacs' table; see the controller's manual)".
std::string gcs_error_text(int code);

/// The value text of `axis` in a per-axis answer ("1=0.5 \n2=1.25" → "0.5" for "1"), with
/// the continuation space and any CR removed; nullopt if the axis has no line.
std::optional<std::string_view> find_axis_value(std::string_view answer, std::string_view axis);
/// The lines of an answer, continuation spaces and CRs removed.
std::vector<std::string> answer_lines(std::string_view answer);

struct GcsClientOptions {
  double answer_timeout_s = 1.0;  ///< per answer, from the write to its final LF
  double write_timeout_s = 1.0;
  /// Throws std::invalid_argument unless both are > 0 and finite.
  void validate() const;
};

/// Round trips of query() and command() (write start → final LF of the answer).
struct RoundTripStats {
  long count = 0;
  double last_s = 0.0;
  double max_s = 0.0;
  double total_s = 0.0;
  double mean_s() const { return count > 0 ? total_s / static_cast<double>(count) : 0.0; }
};

class GcsClient {
 public:
  static constexpr std::size_t kMaxLine = 256;          ///< longest command line [bytes]
  static constexpr std::size_t kMaxAnswer = 64 * 1024;  ///< longest answer kept [bytes]
  static constexpr std::size_t kMaxPending = 32;        ///< unanswered requests in flight

  /// Takes the link; throws std::invalid_argument for bad options or a null transport.
  explicit GcsClient(std::unique_ptr<Transport> transport, const GcsClientOptions& options = {});
  /// Opens `address` (device path, host or host:port; see open_transport()).
  static std::shared_ptr<GcsClient> open(const std::string& address, int baud = 115200,
                                         const GcsClientOptions& options = {},
                                         double connect_timeout_s = 2.0);

  /// Sends `line` followed by ERR? in one write; throws GcsError for a non-zero code.
  /// `line` is one command, or several separated by LF (≤ kMaxLine in all, no empty one);
  /// the ERR? after them reports an error of any of them.
  void command(std::string_view line);
  /// As command(), but `accepted` (e.g. kGcsStop after HLT) also counts as success. Returns
  /// the code ERR? gave.
  int command_accepting(std::string_view line, int accepted);
  /// Writes `line` + ERR? without waiting; the next exchange checks the code (see above).
  void command_deferred(std::string_view line);
  /// Collects the ERR? answers of deferred commands; throws GcsError for the first non-zero.
  void flush();
  /// Writes `line` as is, expecting no answer and checking nothing (tests, raw sessions).
  void send(std::string_view line);
  /// Sends a query (one line, no LF) and waits for its whole answer (final LF removed; non-final
  /// lines keep their " \n"). The view is valid until the next call on this client.
  std::string_view query(std::string_view line);
  /// ERR?: the controller's error code, which reading clears.
  int error_code();
  /// query() and the axis' value as a number / as 0-or-1. Throw GcsProtocolError if the
  /// answer has no such axis or the value does not parse.
  double query_double(std::string_view line, std::string_view axis);
  bool query_bool(std::string_view line, std::string_view axis);
  /// *IDN?
  std::string identify();
  /// SAI?: the controller's axis identifiers.
  std::vector<std::string> axes();
  /// Forgets every answer still expected and discards input until the link has been quiet
  /// for `quiet_s` (bounded by 10 answer timeouts). For use after a timeout.
  void resync(double quiet_s = 0.05);
  void close() { transport_->close(); }

  const std::string& device() const { return transport_->name(); }
  const RoundTripStats& round_trips() const { return stats_; }
  /// How many errors (refusals, timeouts, bad answers) this client has reported so far; a
  /// user caching what the controller was sent re-sends everything once this changes.
  long errors_reported() const { return errors_; }
  double answer_timeout_s() const { return options_.answer_timeout_s; }
  /// Throws std::invalid_argument unless > 0.
  void set_answer_timeout_s(double seconds);

 private:
  struct Expected {
    bool check_error = false;                  // a deferred command's ERR?; else a stale answer
    std::array<char, kMaxLine + 1> command{};  // the command, for the error message
  };
  void write_line(std::string_view line, bool with_err_query);
  // Waits for the answers still expected and then (if `own`) the caller's; returns the own
  // answer. Throws the first non-zero deferred ERR? code after all answers are in.
  std::string_view await(std::string_view request, bool own);
  std::optional<std::string_view> next_answer(double deadline_s);
  void push_expected(bool check_error, std::string_view command);
  [[noreturn]] void throw_error(int code, std::string_view command) const;
  int parse_error_code(std::string_view answer, std::string_view command) const;

  std::unique_ptr<Transport> transport_;
  GcsClientOptions options_;
  std::array<char, 2 * kMaxLine + 16> tx_{};
  std::vector<char> rx_;
  std::size_t rx_begin_ = 0, rx_end_ = 0, rx_scan_ = 0;
  std::array<Expected, kMaxPending> pending_{};
  std::size_t pending_head_ = 0, pending_count_ = 0;
  double last_write_s_ = 0.0;
  mutable long errors_ = 0;
  RoundTripStats stats_;
};

}  // namespace ipamacs::hw
