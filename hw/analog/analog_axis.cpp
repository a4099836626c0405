#include "hw/analog/analog_axis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/number_format.h"
#include "hw/realtime_clock.h"
#include "hw/realtime_setup.h"

namespace ipamacs::hw {
namespace {

using pmd::Fixed16;
using pmd::kFixedOne;
using pmd::TrajectoryGenerator;

bool finite_positive(double v) { return v > 0.0 && std::isfinite(v); }

std::string number(double v) { return core::format("%.6g", v); }

}  // namespace

void AnalogAxisOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!finite_positive(v)) {
      throw std::invalid_argument(std::string("analog axis: ") + name + " must be finite and > 0" +
                                  " (got " + number(v) + ")");
    }
  };
  positive(servo_rate_hz, "servo_rate_hz");
  positive(counts_per_mm, "counts_per_mm");
  positive(full_scale_v, "full_scale_v");
  positive(output_limit_v, "output_limit_v");
  positive(following_error_limit_mm, "following_error_limit_mm");
  positive(max_velocity_mm_s, "max_velocity_mm_s");
  positive(acceleration_mm_s2, "acceleration_mm_s2");
  if (!std::isfinite(travel.min_mm) || !std::isfinite(travel.max_mm) ||
      !(travel.min_mm < travel.max_mm)) {
    throw std::invalid_argument("analog axis: travel limits must be finite with min < max (got " +
                                number(travel.min_mm) + " … " + number(travel.max_mm) + " mm)");
  }
  if (realtime_priority < 0 || realtime_priority > 99) {
    throw std::invalid_argument("analog axis: realtime_priority must be in [0, 99]");
  }
  try {
    gains.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("analog axis: gains: ") + e.what());
  }
}

AnalogAxisOptions AnalogAxisOptions::for_stage(const pmd::AxisParams& stage, double counts_per_mm,
                                               double full_scale_v) {
  AnalogAxisOptions o;
  o.servo_rate_hz = 1.0 / stage.units.cycle_s;
  o.counts_per_mm = counts_per_mm;
  o.gains = stage.servo;
  o.full_scale_v = full_scale_v;
  o.output_limit_v = full_scale_v;
  o.travel = {-0.5 * stage.travel_mm, 0.5 * stage.travel_mm};
  o.max_velocity_mm_s = stage.max_velocity_mm_s;
  o.acceleration_mm_s2 = stage.acceleration_mm_s2;
  o.formula_acceleration_mm_s2 = stage.formula_acceleration_mm_s2;
  o.force_acceleration_mm_s2 = stage.force_acceleration_mm_s2;
  return o;
}

std::string ServoLoopSummary::text() const {
  std::string s = std::to_string(ticks) + " ticks at " + number(servo_rate_hz) + " Hz, " +
                  std::to_string(overruns) + " overrun(s), " + std::to_string(skipped_ticks) +
                  " skipped; wake-up lateness " + latency.text() + "; " + scheduling;
  for (const std::string& w : warnings) s += "\nwarning: " + w;
  return s;
}

AnalogAxis::AnalogAxis(ServoIo& io, const AnalogAxisOptions& options)
    : io_(io), options_(options), filter_(pmd::ServoGains{}) {
  options_.validate();
  const double limit_v = io_.command_limit_v();
  if (!(options_.output_limit_v <= limit_v)) {
    throw std::invalid_argument("analog axis: output_limit_v " + number(options_.output_limit_v) +
                                " V exceeds the output's command limit of " + number(limit_v) +
                                " V");
  }
  units_.counts_per_mm = options_.counts_per_mm;
  units_.cycle_s = 1.0 / options_.servo_rate_hz;
  limit_counts_ = options_.following_error_limit_mm * options_.counts_per_mm;
  min_counts_ = pmd::mm_to_counts(options_.travel.min_mm, units_);
  max_counts_ = pmd::mm_to_counts(options_.travel.max_mm, units_);
  if (std::max(std::llabs(min_counts_), std::llabs(max_counts_)) >
      TrajectoryGenerator::kMaxRegister) {
    throw std::invalid_argument("analog axis: travel limits exceed the profile's register range");
  }
  filter_.set_gains(options_.gains);
  counts_ = io_.read_encoder_counts();
  tg_.reset(counts_);
  publish();
}

AnalogAxis::~AnalogAxis() {
  stop_loop();
  io_.safe_off();
}

// ---- caller's side -------------------------------------------------------------------------

void AnalogAxis::check_fault() const {
  if (!fault_.load()) return;
  throw std::runtime_error("analog axis faulted: " + fault_message() +
                           " (clear_fault() to resume)");
}

void AnalogAxis::check_motion(double v_mm_s, double a_mm_s2, double d_mm_s2,
                              bool positive_v) const {
  if (!std::isfinite(v_mm_s) || !(std::fabs(v_mm_s) <= options_.max_velocity_mm_s)) {
    throw std::invalid_argument("analog axis: velocity " + number(v_mm_s) +
                                " mm/s exceeds the maximum of " +
                                number(options_.max_velocity_mm_s) + " mm/s");
  }
  if (positive_v && !(v_mm_s > 0.0)) {
    throw std::invalid_argument("analog axis: move velocity must be > 0 (got " + number(v_mm_s) +
                                " mm/s)");
  }
  if (!finite_positive(a_mm_s2) || !finite_positive(d_mm_s2)) {
    throw std::invalid_argument("analog axis: acceleration and deceleration must be > 0 (got " +
                                number(a_mm_s2) + ", " + number(d_mm_s2) + " mm/s²)");
  }
}

Fixed16 AnalogAxis::accel_fixed(double a_mm_s2, const char* what) const {
  const Fixed16 a = pmd::accel_to_fixed(a_mm_s2, units_);
  if (a < 1 || a > TrajectoryGenerator::kMaxRegister) {
    throw std::invalid_argument(
        std::string("analog axis: ") + what + " " + number(a_mm_s2) +
        " mm/s² is outside the profile's range at " + number(options_.servo_rate_hz) + " Hz (1 … " +
        std::to_string(TrajectoryGenerator::kMaxRegister) + " × 1/65536 count/tick²)");
  }
  return a;
}

void AnalogAxis::post(const Command& c) {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  check_fault();
  const std::uint64_t s = seq_.load(std::memory_order_relaxed);
  seq_.store(s + 1, std::memory_order_relaxed);
  // Release stores (not a release fence, which ThreadSanitizer does not model): a reader
  // that sees any of them sees the odd sequence before them (Boehm's fence-free seqlock).
  slot_kind_.store(static_cast<int>(c.kind), std::memory_order_release);
  slot_target_.store(c.target_counts, std::memory_order_release);
  slot_velocity_.store(c.velocity, std::memory_order_release);
  slot_accel_.store(c.accel, std::memory_order_release);
  slot_decel_.store(c.decel, std::memory_order_release);
  seq_.store(s + 2, std::memory_order_release);
}

void AnalogAxis::move_to(double target_mm, double v_mm_s, double a_mm_s2, double d_mm_s2) {
  check_fault();
  check_motion(v_mm_s, a_mm_s2, d_mm_s2, true);
  if (!std::isfinite(target_mm) || target_mm < options_.travel.min_mm ||
      target_mm > options_.travel.max_mm) {
    throw std::invalid_argument(
        "analog axis: target " + number(target_mm) + " mm is outside the travel limits " +
        number(options_.travel.min_mm) + " … " + number(options_.travel.max_mm) + " mm");
  }
  Command c;
  c.kind = Kind::kMove;
  c.target_counts = pmd::mm_to_counts(target_mm, units_);
  c.velocity = std::max<Fixed16>(1, pmd::velocity_to_fixed(v_mm_s, units_));
  c.accel = accel_fixed(a_mm_s2, "acceleration");
  c.decel = accel_fixed(d_mm_s2, "deceleration");
  post(c);
}

void AnalogAxis::set_velocity(double v_mm_s, double a_mm_s2, double d_mm_s2) {
  check_fault();
  check_motion(v_mm_s, a_mm_s2, d_mm_s2, false);
  Command c;
  c.kind = Kind::kVelocity;
  c.velocity = pmd::velocity_to_fixed(v_mm_s, units_);
  c.accel = accel_fixed(a_mm_s2, "acceleration");
  c.decel = accel_fixed(d_mm_s2, "deceleration");
  post(c);
}

void AnalogAxis::stop(double d_mm_s2) {
  check_fault();
  if (!finite_positive(d_mm_s2)) {
    throw std::invalid_argument("analog axis: deceleration must be > 0 (got " + number(d_mm_s2) +
                                " mm/s²)");
  }
  Command c;
  c.kind = Kind::kStop;
  c.decel = accel_fixed(d_mm_s2, "deceleration");
  post(c);
}

void AnalogAxis::clear_fault() {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  if (!fault_.load()) return;
  // Order matters: the tick reads fault_ first, so once it sees the fault cleared it also
  // sees the reset request. An empty command overwrites anything posted before the fault.
  reset_requested_.store(true);
  const std::uint64_t s = seq_.load(std::memory_order_relaxed);
  seq_.store(s + 1, std::memory_order_relaxed);
  slot_kind_.store(static_cast<int>(Kind::kNone), std::memory_order_release);  // as in post()
  seq_.store(s + 2, std::memory_order_release);
  {
    std::lock_guard<std::mutex> f(fault_mutex_);
    fault_text_[0] = '\0';
  }
  fault_.store(false);
}

std::string AnalogAxis::fault_message() const {
  std::lock_guard<std::mutex> lock(fault_mutex_);
  return fault_text_;
}

double AnalogAxis::position_mm() const {
  return static_cast<double>(encoder_counts_.load()) / options_.counts_per_mm;
}

double AnalogAxis::velocity_mm_s() const {
  return pmd::fixed_to_velocity(velocity_fixed_.load(), units_);
}

double AnalogAxis::following_error_mm() const {
  return static_cast<double>(following_error_counts_.load()) / options_.counts_per_mm;
}

double AnalogAxis::commanded_position_mm() const {
  return static_cast<double>(commanded_fixed_.load()) / kFixedOne / options_.counts_per_mm;
}

std::vector<std::string> AnalogAxis::realtime_warnings() const {
  std::lock_guard<std::mutex> lock(loop_mutex_);
  return warnings_;
}

// ---- the tick ------------------------------------------------------------------------------

bool AnalogAxis::take(Command& c) {
  const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
  if (s1 == last_seq_ || (s1 & 1U) != 0) return false;  // nothing new, or being written
  // Acquire loads pair with post()'s release stores: a value of a newer write brings its odd
  // sequence along, so the check below sees the change (no fence: TSan does not model them).
  c.kind = static_cast<Kind>(slot_kind_.load(std::memory_order_acquire));
  c.target_counts = slot_target_.load(std::memory_order_acquire);
  c.velocity = slot_velocity_.load(std::memory_order_acquire);
  c.accel = slot_accel_.load(std::memory_order_acquire);
  c.decel = slot_decel_.load(std::memory_order_acquire);
  if (seq_.load(std::memory_order_relaxed) != s1) return false;  // torn: next tick
  last_seq_ = s1;
  return true;
}

void AnalogAxis::apply(const Command& c) {
  // The arguments were range-checked by the caller, so the generator does not throw here.
  switch (c.kind) {
    case Kind::kNone:
      break;
    case Kind::kMove:
      tg_.move_to(c.target_counts, c.velocity, c.accel, c.decel);
      contouring_ = false;
      break;
    case Kind::kVelocity:
      tg_.set_velocity(c.velocity, c.accel, c.decel);
      contouring_ = true;
      contour_accel_ = c.accel;
      contour_decel_ = c.decel;
      break;
    case Kind::kStop:
      tg_.stop(c.decel);
      contouring_ = true;
      contour_accel_ = c.decel;
      contour_decel_ = c.decel;
      break;
  }
}

void AnalogAxis::guard_travel() {
  const Fixed16 v = tg_.velocity();
  if (!contouring_ || v == 0) return;
  const int dir = v > 0 ? 1 : -1;
  const std::int64_t limit = dir > 0 ? max_counts_ : min_counts_;
  const double w = std::fabs(static_cast<double>(v)) / kFixedOne;  // counts/tick
  const double d = static_cast<double>(contour_decel_) / kFixedOne;
  const double braking = w * w / (2.0 * d) + w;  // the discrete stop, plus one tick
  const double room =
      dir * (static_cast<double>(limit) - static_cast<double>(tg_.position_fixed()) / kFixedOne);
  if (room > braking) return;
  if (room > 0.0) {
    tg_.move_to(limit, std::min<Fixed16>(std::llabs(v), TrajectoryGenerator::kMaxRegister),
                contour_accel_, contour_decel_);
  } else {
    tg_.stop(contour_decel_);
  }
  contouring_ = false;
  limit_stops_.fetch_add(1);
}

void AnalogAxis::publish() noexcept {
  encoder_counts_.store(counts_);
  commanded_fixed_.store(tg_.position_fixed());
  velocity_fixed_.store(tg_.velocity());
  following_error_counts_.store(tg_.position_counts() - counts_);
  motion_complete_.store(tg_.motion_complete());
}

void AnalogAxis::halt_output() noexcept {
  io_.safe_off();
  tg_.abrupt_stop();
  contouring_ = false;
  command_v_.store(0.0);
  motor_command_.store(0);
  publish();
}

void AnalogAxis::latch_following_error(std::int64_t error_counts) noexcept {
  halt_output();
  {
    std::lock_guard<std::mutex> lock(fault_mutex_);
    std::snprintf(fault_text_, sizeof fault_text_,
                  "following error %.4f mm exceeds the limit of %.4f mm; output off, profile "
                  "halted",
                  static_cast<double>(error_counts) / options_.counts_per_mm,
                  options_.following_error_limit_mm);
  }
  drop_pending_and_fault();
}

void AnalogAxis::latch_device(const char* what) noexcept {
  halt_output();
  {
    std::lock_guard<std::mutex> lock(fault_mutex_);
    std::snprintf(fault_text_, sizeof fault_text_, "servo I/O error: %s; output off", what);
  }
  drop_pending_and_fault();
}

void AnalogAxis::drop_pending_and_fault() noexcept {
  // A command posted before the fault must not run after clear_fault(), which overwrites
  // the slot anyway; dropping it here keeps the slot quiet meanwhile.
  last_seq_ = seq_.load(std::memory_order_acquire) & ~std::uint64_t{1};
  fault_.store(true);
}

void AnalogAxis::tick() noexcept {
  ticks_.fetch_add(1, std::memory_order_relaxed);
  if (fault_.load()) {
    // Halted: keep reading the position (if the device lets us) and keep the output off.
    try {
      counts_ = io_.read_encoder_counts();
    } catch (...) {
    }
    publish();
    io_.safe_off();
    return;
  }
  try {
    counts_ = io_.read_encoder_counts();
    if (reset_requested_.exchange(false)) {
      tg_.reset(counts_);
      filter_.reset();
      contouring_ = false;
    }
    Command c;
    if (take(c)) apply(c);
    guard_travel();
    tg_.step();
    publish();
    const std::int64_t error = tg_.position_counts() - counts_;
    if (std::fabs(static_cast<double>(error)) > limit_counts_) {
      latch_following_error(error);
      return;
    }
    const std::int16_t m = filter_.update(error, tg_.velocity(), tg_.acceleration());
    const double u = std::clamp(pmd::command_to_duty(m) * options_.full_scale_v,
                                -options_.output_limit_v, options_.output_limit_v);
    io_.write_command_v(u);
    motor_command_.store(m);
    command_v_.store(u);
  } catch (const std::exception& e) {
    latch_device(e.what());
  } catch (...) {
    latch_device("unknown exception");
  }
}

void AnalogAxis::step() {
  if (running_.load()) throw std::logic_error("analog axis: step() while the servo thread runs");
  tick();
}

// ---- the servo thread ----------------------------------------------------------------------

void AnalogAxis::start() {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  if (running_.load()) throw std::logic_error("analog axis: servo thread already running");
  quit_.store(false);
  overruns_.store(0);
  {
    std::lock_guard<std::mutex> l(loop_mutex_);
    started_ = false;
  }
  running_.store(true);
  thread_ = std::thread([this] {
    auto signal = [this] {
      {
        std::lock_guard<std::mutex> l(loop_mutex_);
        started_ = true;
      }
      started_cv_.notify_all();
    };
    try {
      // Scheduling first, so the warnings are known when start() returns.
      RealtimeSetup rt(options_.realtime_priority);
      {
        std::lock_guard<std::mutex> l(loop_mutex_);
        warnings_ = rt.warnings();
        summary_ = ServoLoopSummary{};
        summary_.servo_rate_hz = options_.servo_rate_hz;
        summary_.scheduling = rt.text();
        summary_.warnings = rt.warnings();
      }
      signal();
      run_loop();
    } catch (const std::exception& e) {
      latch_device(e.what());
      signal();
    }
  });
  std::unique_lock<std::mutex> l(loop_mutex_);
  started_cv_.wait(l, [this] { return started_; });
}

void AnalogAxis::run_loop() {
  RealTimeClock clock;
  const double period = units_.cycle_s;
  long n = 0, skipped = 0;
  while (!quit_.load(std::memory_order_acquire)) {
    tick();
    ++n;
    const double now = clock.now_s();
    if (now > static_cast<double>(n + 1) * period) {
      // More than a whole period behind: drop the missed ticks rather than run them back to
      // back (the profile and the filter assume one tick per period).
      const long behind = static_cast<long>(std::floor(now / period));
      skipped += behind - n;
      n = behind;
    }
    clock.wait_until(static_cast<double>(n) * period);
    overruns_.store(clock.overruns(), std::memory_order_relaxed);
  }
  std::lock_guard<std::mutex> l(loop_mutex_);
  summary_.ticks = n - skipped;
  summary_.overruns = clock.overruns();
  summary_.skipped_ticks = skipped;
  summary_.latency = clock.latency();
}

ServoLoopSummary AnalogAxis::stop_loop() {
  if (!thread_.joinable()) return {};
  quit_.store(true, std::memory_order_release);
  thread_.join();
  running_.store(false);
  std::lock_guard<std::mutex> l(loop_mutex_);
  return summary_;
}

}  // namespace ipamacs::hw
