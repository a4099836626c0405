#include "hw/gcs/gcs_client.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace ipamacs::hw {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r' || s.back() == '\t')) {
    s.remove_suffix(1);
  }
  return s;
}

// The table below is the subset of PI's controller error list that a DC-servo stage setup
// meets. Numbers, PI_CNTR_ names and meanings are taken from PI's published error list (the
// PI_CNTR_* constants of PI's GCS DLL headers, e.g. as shipped with PI's own EPICS driver,
// epics-modules/motor motorApp/PIGCS2Src/picontrollererrors.h); the wording is ours. Codes
// not listed here are reported by number, never guessed.
struct ErrorEntry {
  int code;
  const char* name;
  const char* text;
};
constexpr ErrorEntry kErrors[] = {
    {0, "PI_CNTR_NO_ERROR", "no error"},
    {1, "PI_CNTR_PARAM_SYNTAX", "parameter syntax error"},
    {2, "PI_CNTR_UNKNOWN_COMMAND", "unknown command"},
    {3, "PI_CNTR_COMMAND_TOO_LONG", "command too long or command buffer overrun"},
    {4, "PI_CNTR_SCAN_ERROR", "error while scanning"},
    {5, "PI_CNTR_MOVE_WITHOUT_REF_OR_NO_SERVO",
     "motion not allowed: the axis is not referenced or its servo is off"},
    {7, "PI_CNTR_POS_OUT_OF_LIMITS", "position out of limits"},
    {8, "PI_CNTR_VEL_OUT_OF_LIMITS", "velocity out of limits"},
    {10, "PI_CNTR_STOP", "controller was stopped by command"},
    {15, "PI_CNTR_INVALID_AXIS_IDENTIFIER", "invalid axis identifier"},
    {16, "PI_CNTR_INVALID_STAGE_NAME", "invalid stage name"},
    {17, "PI_CNTR_PARAM_OUT_OF_RANGE", "parameter out of range"},
    {22, "PI_CNTR_DOUBLE_AXIS", "axis identifier given more than once"},
    {23, "PI_CNTR_ILLEGAL_AXIS", "illegal axis"},
    {24, "PI_CNTR_PARAM_NR", "incorrect number of parameters"},
    {25, "PI_CNTR_INVALID_REAL_NR", "invalid floating-point number"},
    {26, "PI_CNTR_MISSING_PARAM", "parameter missing"},
    {27, "PI_CNTR_SOFT_LIMIT_OUT_OF_RANGE", "soft limit out of range"},
    {31, "PI_CNTR_AXIS_HAS_NO_REFERENCE", "axis has no reference sensor"},
    {32, "PI_CNTR_STAGE_HAS_NO_LIM_SWITCH", "axis has no limit switch"},
    {34, "PI_CNTR_CMD_NOT_ALLOWED_FOR_STAGE", "command not allowed for the selected stage"},
    {45, "PI_CNTR_REFERENCING_FAILED", "referencing failed"},
    {49, "PI_CNTR_MOVE_TO_LIMIT_SWITCH_FAILED", "move to limit switch failed"},
    {50, "PI_CNTR_REF_WITH_REF_DISABLED", "referencing attempted with referencing disabled"},
    {54, "PI_CNTR_UNKNOWN_PARAMETER", "unknown parameter"},
    {60, "PI_CNTR_PARAM_PROTECTION", "protected parameter: command level (CCL) too low"},
    {76, "PI_CNTR_IF_BUFFER_OVERRUN", "interface buffer overrun: a command was not received"},
    {84, "PI_CNTR_MOTOR_IS_OFF", "motor is off"},
    {89, "PI_CNTR_NOT_ALLOWED_IN_CURRENT_MOTION_MODE", "not allowed in the current motion mode"},
    {93, "PI_CNTR_CMD_NOT_ALLOWED_WHILE_AXIS_IN_MOTION",
     "command not allowed while the axis is moving"},
    {96, "PI_CNTR_UNKNOWN_STAGE_NAME", "unknown stage name"},
    {200, "PI_CNTR_NO_AXIS", "no stage connected to the axis"},
    {215, "PI_CNTR_CONN_POSSIBLY_BROKEN",
     "the connection between controller and stage may be broken"},
    {216, "PI_CNTR_ON_LIMIT_SWITCH",
     "the stage has driven into a limit switch (some controllers need CLR to resume)"},
    {304, "PI_CNTR_RECEIVING_BUFFER_OVERFLOW", "received command is too long"},
    {307, "PI_CNTR_RECEIVING_TIMEOUT", "timeout while receiving a command"},
    {308, "PI_CNTR_TIMEOUT", "a lengthy operation did not finish in the expected time"},
    {506, "PI_CNTR_SERVO_LOOP_UNSTABLE", "servo loop was unstable and has been switched off"},
    {555, "PI_CNTR_UNKNOWN_ERROR", "unknown controller error"},
    {1024, "PI_CNTR_MOTION_ERROR",
     "motion error: position error too large, servo switched off automatically"},
};

// A command batch reads "ACC 1 200; MOV 1 5" in messages.
std::string quoted(std::string_view s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\n') {
      out += "; ";
    } else {
      out += c;
    }
  }
  return out + "'";
}

}  // namespace

std::string gcs_error_text(int code) {
  for (const ErrorEntry& e : kErrors) {
    if (e.code == code) return std::string(e.text) + " (" + e.name + ")";
  }
  return "controller error " + std::to_string(code) +
         " (not in ipamacs' table; see the controller's manual)";
}

std::optional<std::string_view> find_axis_value(std::string_view answer, std::string_view axis) {
  while (!answer.empty()) {
    const std::size_t lf = answer.find('\n');
    const std::string_view line = trim(answer.substr(0, lf));
    answer = lf == std::string_view::npos ? std::string_view() : answer.substr(lf + 1);
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    if (trim(line.substr(0, eq)) == axis) return trim(line.substr(eq + 1));
  }
  return std::nullopt;
}

std::vector<std::string> answer_lines(std::string_view answer) {
  std::vector<std::string> lines;
  for (;;) {
    const std::size_t lf = answer.find('\n');
    lines.emplace_back(trim(answer.substr(0, lf)));
    if (lf == std::string_view::npos) break;
    answer.remove_prefix(lf + 1);
  }
  return lines;
}

void GcsClientOptions::validate() const {
  if (!(answer_timeout_s > 0) || !std::isfinite(answer_timeout_s)) {
    throw std::invalid_argument("GCS answer timeout must be > 0 s");
  }
  if (!(write_timeout_s > 0) || !std::isfinite(write_timeout_s)) {
    throw std::invalid_argument("GCS write timeout must be > 0 s");
  }
}

GcsClient::GcsClient(std::unique_ptr<Transport> transport, const GcsClientOptions& options)
    : transport_(std::move(transport)), options_(options), rx_(kMaxAnswer) {
  if (!transport_) throw std::invalid_argument("GcsClient needs a transport");
  options_.validate();
}

std::shared_ptr<GcsClient> GcsClient::open(const std::string& address, int baud,
                                           const GcsClientOptions& options,
                                           double connect_timeout_s) {
  return std::make_shared<GcsClient>(open_transport(address, baud, connect_timeout_s), options);
}

void GcsClient::set_answer_timeout_s(double seconds) {
  GcsClientOptions o = options_;
  o.answer_timeout_s = seconds;
  o.validate();
  options_ = o;
}

void GcsClient::write_line(std::string_view line, bool with_err_query) {
  if (line.empty() || line.size() > kMaxLine || line.front() == '\n' || line.back() == '\n' ||
      line.find("\n\n") != std::string_view::npos) {
    throw std::invalid_argument(device() + ": bad GCS command " + quoted(line) +
                                " (1…256 characters, commands separated by single LFs)");
  }
  std::size_t n = line.size();
  std::memcpy(tx_.data(), line.data(), n);
  tx_[n++] = '\n';
  if (with_err_query) {
    std::memcpy(tx_.data() + n, "ERR?\n", 5);
    n += 5;
  }
  transport_->write_all(tx_.data(), n, options_.write_timeout_s);
}

void GcsClient::push_expected(bool check_error, std::string_view command) {
  if (pending_count_ == kMaxPending) {
    throw GcsProtocolError(device() + ": more than " + std::to_string(kMaxPending) +
                           " answers outstanding; the link needs resync()");
  }
  Expected& e = pending_[(pending_head_ + pending_count_) % kMaxPending];
  e.check_error = check_error;
  const std::size_t n = std::min(command.size(), e.command.size() - 1);
  std::memcpy(e.command.data(), command.data(), n);
  e.command[n] = '\0';
  ++pending_count_;
}

std::optional<std::string_view> GcsClient::next_answer(double deadline_s) {
  for (;;) {
    for (std::size_t i = rx_scan_; i < rx_end_; ++i) {
      if (rx_[i] != '\n') continue;
      if (i > rx_begin_ && rx_[i - 1] == ' ') continue;  // " \n": more lines follow
      const std::string_view answer(rx_.data() + rx_begin_, i - rx_begin_);
      rx_begin_ = rx_scan_ = i + 1;
      return answer;
    }
    rx_scan_ = rx_end_;
    if (rx_begin_ > 0) {  // keep the partial answer at the front
      std::memmove(rx_.data(), rx_.data() + rx_begin_, rx_end_ - rx_begin_);
      rx_end_ -= rx_begin_;
      rx_scan_ -= rx_begin_;
      rx_begin_ = 0;
    }
    if (rx_end_ == rx_.size()) {
      throw GcsProtocolError(device() + ": answer longer than " + std::to_string(kMaxAnswer) +
                             " bytes without a final line");
    }
    const double left = deadline_s - now_s();
    const std::size_t n =
        transport_->read_some(rx_.data() + rx_end_, rx_.size() - rx_end_, std::max(left, 0.0));
    if (n == 0 && left <= 0.0) return std::nullopt;
    rx_end_ += n;
  }
}

int GcsClient::parse_error_code(std::string_view answer, std::string_view command) const {
  const std::string_view t = trim(answer);
  int code = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), code);
  if (ec != std::errc() || end != t.data() + t.size() || t.empty()) {
    ++errors_;
    throw GcsProtocolError(device() + ": unexpected answer " + quoted(answer) + " to ERR? after " +
                           quoted(command));
  }
  return code;
}

void GcsClient::throw_error(int code, std::string_view command) const {
  ++errors_;
  throw GcsError(code, device() + ": " + quoted(command) + " failed: controller error " +
                           std::to_string(code) + ", " + gcs_error_text(code));
}

std::string_view GcsClient::await(std::string_view request, bool own) {
  const double t0 = now_s();
  const double deadline = t0 + options_.answer_timeout_s;
  int first_code = 0;
  Expected first{};
  while (pending_count_ > 0 || own) {
    const std::optional<std::string_view> answer = next_answer(deadline);
    if (!answer) {
      // Everything still expected will come late (or never): discard it when it comes.
      for (std::size_t k = 0; k < pending_count_; ++k) {
        pending_[(pending_head_ + k) % kMaxPending].check_error = false;
      }
      if (own) push_expected(false, request);
      ++errors_;
      char seconds[32];
      std::snprintf(seconds, sizeof seconds, "%.3f", options_.answer_timeout_s);
      throw TransportError(device() + ": no answer to " +
                               quoted(request.empty() ? std::string_view("ERR?") : request) +
                               " within " + seconds + " s",
                           true);
    }
    if (pending_count_ > 0) {
      const Expected e = pending_[pending_head_];
      pending_head_ = (pending_head_ + 1) % kMaxPending;
      --pending_count_;
      if (e.check_error) {
        const int code = parse_error_code(*answer, e.command.data());
        if (code != 0 && first_code == 0) {
          first_code = code;
          first = e;
        }
      }
      continue;
    }
    const double rtt = now_s() - last_write_s_;
    ++stats_.count;
    stats_.last_s = rtt;
    stats_.max_s = std::max(stats_.max_s, rtt);
    stats_.total_s += rtt;
    if (first_code != 0) throw_error(first_code, first.command.data());
    return *answer;
  }
  if (first_code != 0) throw_error(first_code, first.command.data());
  return {};
}

void GcsClient::command(std::string_view line) { command_accepting(line, kGcsNoError); }

int GcsClient::command_accepting(std::string_view line, int accepted) {
  last_write_s_ = now_s();
  write_line(line, true);
  const std::string_view answer = await(line, true);
  const int code = parse_error_code(answer, line);
  if (code != kGcsNoError && code != accepted) throw_error(code, line);
  return code;
}

void GcsClient::command_deferred(std::string_view line) {
  if (pending_count_ == kMaxPending) flush();
  write_line(line, true);
  push_expected(true, line);
}

void GcsClient::flush() {
  if (pending_count_ > 0) await({}, false);
}

void GcsClient::send(std::string_view line) { write_line(line, false); }

std::string_view GcsClient::query(std::string_view line) {
  if (line.find('\n') != std::string_view::npos) {
    throw std::invalid_argument(device() + ": a query is one line: " + quoted(line));
  }
  last_write_s_ = now_s();
  write_line(line, false);
  return await(line, true);
}

int GcsClient::error_code() { return parse_error_code(query("ERR?"), "ERR?"); }

double GcsClient::query_double(std::string_view line, std::string_view axis) {
  const std::string_view answer = query(line);
  const std::optional<std::string_view> v = find_axis_value(answer, axis);
  double x = 0.0;
  if (v) {
    std::string_view t = *v;
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), x);
    if (ec == std::errc() && end == t.data() + t.size() && !t.empty() && std::isfinite(x)) {
      return x;
    }
  }
  ++errors_;
  throw GcsProtocolError(device() + ": unexpected answer " + quoted(answer) + " to " +
                         quoted(line) + " (expected " + std::string(axis) + "=<number>)");
}

bool GcsClient::query_bool(std::string_view line, std::string_view axis) {
  const double x = query_double(line, axis);
  if (x != 0.0 && x != 1.0) {
    throw GcsProtocolError(device() + ": " + quoted(line) + " answered " + std::to_string(x) +
                           " for axis " + std::string(axis) + " (expected 0 or 1)");
  }
  return x == 1.0;
}

std::string GcsClient::identify() { return std::string(trim(query("*IDN?"))); }

std::vector<std::string> GcsClient::axes() {
  std::vector<std::string> ids;
  for (std::string& line : answer_lines(query("SAI?"))) {
    if (!line.empty()) ids.push_back(std::move(line));
  }
  return ids;
}

void GcsClient::resync(double quiet_s) {
  pending_count_ = 0;
  pending_head_ = 0;
  rx_begin_ = rx_end_ = rx_scan_ = 0;
  const double give_up = now_s() + 10.0 * options_.answer_timeout_s;
  while (transport_->read_some(rx_.data(), rx_.size(), quiet_s) > 0) {
    if (now_s() > give_up) {
      throw GcsProtocolError(device() + ": the controller keeps sending; cannot resynchronise");
    }
  }
}

}  // namespace ipamacs::hw
