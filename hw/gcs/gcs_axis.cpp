#include "hw/gcs/gcs_axis.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace ipamacs::hw {
namespace {

bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

ReferenceMethod parse_reference_method(const std::string& name) {
  const std::string n = lower(name);
  if (n == "frf") return ReferenceMethod::kReferenceSwitch;
  if (n == "fnl") return ReferenceMethod::kNegativeLimit;
  if (n == "fpl") return ReferenceMethod::kPositiveLimit;
  throw std::invalid_argument("unknown referencing method '" + name +
                              "' (expected FRF, FNL or FPL)");
}

const char* reference_command(ReferenceMethod method) {
  switch (method) {
    case ReferenceMethod::kNegativeLimit:
      return "FNL";
    case ReferenceMethod::kPositiveLimit:
      return "FPL";
    case ReferenceMethod::kReferenceSwitch:
      break;
  }
  return "FRF";
}

void GcsAxisOptions::validate() const {
  if (axis_id.empty() || axis_id.size() > 16 ||
      axis_id.find_first_of(" \t\r\n=") != std::string::npos) {
    throw std::invalid_argument("GCS axis identifier '" + axis_id +
                                "' must be 1…16 characters without spaces or '='");
  }
  if (!finite_positive(max_velocity_mm_s)) {
    throw std::invalid_argument("GCS axis " + axis_id + ": max_velocity_mm_s must be > 0");
  }
  if (!(acceleration_mm_s2 >= 0.0) || !std::isfinite(acceleration_mm_s2)) {
    throw std::invalid_argument("GCS axis " + axis_id +
                                ": acceleration_mm_s2 must be > 0 (or 0: ask the controller)");
  }
  for (double a : {formula_acceleration_mm_s2, force_acceleration_mm_s2}) {
    if (!(a >= 0.0) || !std::isfinite(a)) {
      throw std::invalid_argument("GCS axis " + axis_id +
                                  ": per-mode accelerations must be ≥ 0 (0: acceleration_mm_s2)");
    }
  }
  if (!finite_positive(reference_timeout_s)) {
    throw std::invalid_argument("GCS axis " + axis_id + ": reference_timeout_s must be > 0");
  }
  if (!(deadman_s >= 0.0) || !std::isfinite(deadman_s)) {
    throw std::invalid_argument("GCS axis " + axis_id +
                                ": deadman_s must be >= 0 (0: far target at the travel limit)");
  }
}

GcsAxis::GcsAxis(std::shared_ptr<GcsClient> client, GcsAxisOptions options)
    : client_(std::move(client)), options_(std::move(options)) {
  if (!client_) throw std::invalid_argument("GcsAxis needs a GcsClient");
  options_.validate();
  const std::string& id = options_.axis_id;
  const std::vector<std::string> axes = client_->axes();
  if (std::find(axes.begin(), axes.end(), id) == axes.end()) {
    std::string list;
    for (const std::string& a : axes) list += (list.empty() ? "" : ", ") + a;
    throw std::invalid_argument(client_->device() + " has no axis '" + id +
                                "' (its axes: " + (list.empty() ? "none" : list) + ")");
  }
  if (!options_.stage_name.empty()) {
    const std::string q = "CST? " + id;
    const std::optional<std::string_view> name = find_axis_value(client_->query(q), id);
    if (!name || *name != options_.stage_name) {
      throw std::invalid_argument(client_->device() + " axis " + id +
                                  ": the controller has stage '" + std::string(name ? *name : "?") +
                                  "' configured, the rig file expects '" + options_.stage_name +
                                  "'");
    }
  }
  format_query(pos_query_, "POS?");
  format_query(ont_query_, "ONT?");
  format_query(svo_query_, "SVO?");
  format_query(frf_query_, "FRF?");
  refresh_limits();
  acceleration_mm_s2_ = options_.acceleration_mm_s2;
  if (acceleration_mm_s2_ == 0.0) {
    acceleration_mm_s2_ = client_->query_double("ACC? " + id, id);
    if (!finite_positive(acceleration_mm_s2_)) {
      throw std::invalid_argument(client_->device() + " axis " + id + ": ACC? gave " +
                                  std::to_string(acceleration_mm_s2_) + " (expected > 0)");
    }
  }
  const double p = position_mm();
  replica_.reset(now_s(), p);
}

void GcsAxis::format_query(Text& out, const char* command) const {
  std::snprintf(out.data(), out.size(), "%s %s", command, options_.axis_id.c_str());
}

double GcsAxis::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void GcsAxis::append(std::string_view cmd, double value) {
  char* out = batch_.data() + batch_len_;
  const std::size_t room = batch_.size() - batch_len_;
  const int n =
      std::snprintf(out, room, "%s%.*s %s %.6f", batch_len_ > 0 ? "\n" : "",
                    static_cast<int>(cmd.size()), cmd.data(), options_.axis_id.c_str(), value);
  if (n > 0 && static_cast<std::size_t>(n) < room) batch_len_ += static_cast<std::size_t>(n);
}

void GcsAxis::append_if_changed(std::string_view cmd, double value, Text& last, bool force) {
  Text now{};
  std::snprintf(now.data(), now.size(), "%.6f", value);
  if (!force && std::strcmp(now.data(), last.data()) == 0) return;
  append(cmd, value);
  last = now;
}

void GcsAxis::check_caches() {
  if (client_->errors_reported() == errors_seen_) return;
  errors_seen_ = client_->errors_reported();
  vel_sent_ = acc_sent_ = dec_sent_ = Text{};
  contouring_ = stopping_ = false;
}

void GcsAxis::move_to(double target_mm, double v, double a, double d) {
  if (!std::isfinite(target_mm) || !finite_positive(v) || !finite_positive(a) ||
      !finite_positive(d) || v > options_.max_velocity_mm_s) {
    throw std::invalid_argument("GCS axis " + options_.axis_id +
                                ": move_to needs a finite target, 0 < v ≤ " +
                                std::to_string(options_.max_velocity_mm_s) + " and a, d > 0");
  }
  check_caches();
  batch_len_ = 0;
  append_if_changed("ACC", a, acc_sent_, false);
  append_if_changed("DEC", d, dec_sent_, false);
  append_if_changed("VEL", v, vel_sent_, false);
  append("MOV", target_mm);
  const double t_write = now_s();
  client_->command(std::string_view(batch_.data(), batch_len_));
  contouring_ = false;
  stopping_ = false;
  // Executed before its ERR? was answered: half way through this exchange.
  replica_.move(0.5 * (t_write + now_s()), target_mm, v, a, d);
}

void GcsAxis::set_velocity(double v, double a, double d) {
  if (!std::isfinite(v) || !finite_positive(a) || !finite_positive(d) ||
      std::fabs(v) > options_.max_velocity_mm_s) {
    throw std::invalid_argument("GCS axis " + options_.axis_id + ": set_velocity needs |v| ≤ " +
                                std::to_string(options_.max_velocity_mm_s) + " and a, d > 0");
  }
  // Below VEL's printed resolution (1e-6 mm/s) a speed would read "VEL 1 0.000000", which
  // controllers refuse: such a command is a stop.
  if (std::fabs(v) < 0.5e-6) v = 0.0;
  check_caches();
  const double t = now_s();
  replica_.advance(t);
  double target, speed;
  bool renew = false;  // the dead-man target is running out: push it on
  if (v != 0.0) {
    speed = std::fabs(v);
    const double limit = v > 0.0 ? limits_.max_mm : limits_.min_mm;
    if (options_.deadman_s > 0.0) {
      // Far enough that the controller holds the speed for deadman_s after its braking
      // distance, near enough that a lost link stops the stage within that.
      const double u = std::max(std::fabs(replica_.velocity_mm_s()), speed);
      const double brake = u * u / (2.0 * d);
      const double p = replica_.position_mm();
      const double remaining = (contouring_target_ - p) * (v > 0.0 ? 1.0 : -1.0);
      renew = !contouring_ || (contouring_target_ - p) * v < 0.0 ||
              remaining < 0.5 * speed * options_.deadman_s + brake;
      const double ahead = (speed * options_.deadman_s + brake) * (v > 0.0 ? 1.0 : -1.0);
      target = renew ? p + ahead : contouring_target_;
      target = v > 0.0 ? std::min(target, limit) : std::max(target, limit);
      if (!renew && contouring_target_ != target) renew = true;
    } else {
      target = limit;
    }
  } else {
    if (replica_.at_rest() || stopping_) return;  // standing, or already ramping down
    const double u = replica_.velocity_mm_s();
    // Round the speed up to the VEL resolution so the stop is a pure ramp-down at d.
    speed = std::max(std::ceil(std::fabs(u) * 1e6) * 1e-6, 1e-6);
    target = std::clamp(replica_.position_mm() + u * std::fabs(u) / (2.0 * d), limits_.min_mm,
                        limits_.max_mm);
  }
  Text vel{};
  std::snprintf(vel.data(), vel.size(), "%.6f", speed);
  Text acc{}, dec{};
  std::snprintf(acc.data(), acc.size(), "%.6f", a);
  std::snprintf(dec.data(), dec.size(), "%.6f", d);
  if (v != 0.0 && contouring_ && !renew && contouring_target_ == target &&
      std::strcmp(vel.data(), vel_sent_.data()) == 0 &&
      std::strcmp(acc.data(), acc_sent_.data()) == 0 &&
      std::strcmp(dec.data(), dec_sent_.data()) == 0) {
    return;  // the far target at this speed is already running
  }
  batch_len_ = 0;
  append_if_changed("ACC", a, acc_sent_, false);
  append_if_changed("DEC", d, dec_sent_, false);
  append_if_changed("VEL", speed, vel_sent_, false);
  append("MOV", target);
  const double t_write = now_s();
  const std::string_view batch(batch_.data(), batch_len_);
  double t_effect;
  if (options_.deferred_error_check) {
    client_->command_deferred(batch);
    t_effect = effect_time(t_write);
  } else {
    client_->command(batch);
    t_effect = 0.5 * (t_write + now_s());
  }
  contouring_ = v != 0.0;
  stopping_ = v == 0.0;
  contouring_target_ = target;
  replica_.move(t_effect, target, speed, a, d);
}

void GcsAxis::stop(double d) {
  if (!finite_positive(d)) {
    throw std::invalid_argument("GCS axis " + options_.axis_id + ": stop needs d > 0");
  }
  check_caches();
  batch_len_ = 0;
  append_if_changed("DEC", d, dec_sent_, false);
  char* out = batch_.data() + batch_len_;
  batch_len_ +=
      static_cast<std::size_t>(std::snprintf(out, batch_.size() - batch_len_, "%sHLT %s",
                                             batch_len_ > 0 ? "\n" : "", options_.axis_id.c_str()));
  const double t_write = now_s();
  client_->command_accepting(std::string_view(batch_.data(), batch_len_), kGcsStop);
  contouring_ = false;
  stopping_ = true;  // a later set_velocity(0) has nothing to add
  const double t = 0.5 * (t_write + now_s());
  replica_.advance(t);
  const double u = replica_.velocity_mm_s();
  if (u == 0.0) {
    replica_.reset(t, replica_.position_mm());
  } else {
    replica_.move(t, replica_.position_mm() + u * std::fabs(u) / (2.0 * d), std::fabs(u),
                  acceleration_mm_s2_, d);
  }
}

double GcsAxis::position_mm() const {
  const double t0 = now_s();
  const double p = client_->query_double(std::string_view(pos_query_.data()), options_.axis_id);
  const double t1 = now_s();
  const double rtt = t1 - t0;
  ++pos_stats_.count;
  pos_stats_.last_s = rtt;
  pos_stats_.max_s = std::max(pos_stats_.max_s, rtt);
  pos_stats_.total_s += rtt;
  // A running typical round trip: one stalled exchange must not shift every later command.
  rtt_estimate_s_ = pos_stats_.count == 1
                        ? rtt
                        : 0.9 * rtt_estimate_s_ + 0.1 * std::min(rtt, 3.0 * rtt_estimate_s_);
  const double t = 0.5 * (t0 + t1);  // the controller sampled the position about here
  last_pos_mm_[0] = last_pos_mm_[1];
  last_pos_t_s_[0] = last_pos_t_s_[1];
  last_pos_mm_[1] = p;
  last_pos_t_s_[1] = t;
  ++pos_readings_;
  replica_.advance(t);
  following_error_mm_ = replica_.position_mm() - p;
  if (replica_.at_rest()) replica_.reset(t, p);
  return p;
}

double GcsAxis::velocity_mm_s() const {
  replica_.advance(now_s());
  return replica_.velocity_mm_s();
}

double GcsAxis::profile_position_mm() const {
  replica_.advance(now_s());
  return replica_.position_mm();
}

double GcsAxis::measured_velocity_mm_s() const {
  if (pos_readings_ < 2 || last_pos_t_s_[1] <= last_pos_t_s_[0]) return 0.0;
  return (last_pos_mm_[1] - last_pos_mm_[0]) / (last_pos_t_s_[1] - last_pos_t_s_[0]);
}

void GcsAxis::servo_on() { client_->command("SVO " + options_.axis_id + " 1"); }

void GcsAxis::servo_off() {
  client_->command("SVO " + options_.axis_id + " 0");
  contouring_ = false;
  stopping_ = false;
  replica_.reset(now_s(), position_mm());
}

bool GcsAxis::servo_enabled() const {
  return client_->query_bool(std::string_view(svo_query_.data()), options_.axis_id);
}

bool GcsAxis::referenced() const {
  return client_->query_bool(std::string_view(frf_query_.data()), options_.axis_id);
}

bool GcsAxis::on_target() const {
  return client_->query_bool(std::string_view(ont_query_.data()), options_.axis_id);
}

void GcsAxis::reference(const std::atomic<int>* stop) {
  const char* cmd = reference_command(options_.reference_method);
  client_->command(std::string(cmd) + " " + options_.axis_id);
  contouring_ = false;
  stopping_ = false;
  const double give_up = now_s() + options_.reference_timeout_s;
  while (!referenced()) {
    if (stop && stop->load()) {
      client_->command_accepting("HLT " + options_.axis_id, kGcsStop);
      throw std::runtime_error(client_->device() + " axis " + options_.axis_id + ": " + cmd +
                               " interrupted; axis halted");
    }
    if (now_s() > give_up) {
      client_->command_accepting("HLT " + options_.axis_id, kGcsStop);
      throw std::runtime_error(client_->device() + " axis " + options_.axis_id + ": " + cmd +
                               " did not finish within " +
                               std::to_string(options_.reference_timeout_s) + " s; axis halted");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  replica_.reset(now_s(), position_mm());
}

void GcsAxis::refresh_limits() {
  const std::string& id = options_.axis_id;
  TravelLimits l;
  l.min_mm = client_->query_double("TMN? " + id, id);
  l.max_mm = client_->query_double("TMX? " + id, id);
  if (!(l.min_mm < l.max_mm)) {
    throw std::invalid_argument(client_->device() + " axis " + id + ": TMN? " +
                                std::to_string(l.min_mm) + " is not below TMX? " +
                                std::to_string(l.max_mm));
  }
  limits_ = l;
}

}  // namespace ipamacs::hw
