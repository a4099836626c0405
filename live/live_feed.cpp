#include "live/live_feed.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace ipamacs::live {

const std::array<const char*, kFieldCount>& field_names() {
  static const std::array<const char*, kFieldCount> names = {"t",
                                                             "wall_ms",
                                                             "pattern",
                                                             "pattern_t",
                                                             "pattern_len",
                                                             "mode_x",
                                                             "mode_y",
                                                             "mode_z",
                                                             "x",
                                                             "y",
                                                             "z",
                                                             "ideal_x",
                                                             "ideal_y",
                                                             "ideal_z",
                                                             "lateral",
                                                             "normal",
                                                             "lateral_ref",
                                                             "normal_ref",
                                                             "volts_x",
                                                             "volts_z",
                                                             "camera",
                                                             "limit_events",
                                                             "uncorrectable",
                                                             "camera_frames",
                                                             "overruns",
                                                             "missed_streak",
                                                             "limit_axis",
                                                             "limit_what"};
  return names;
}

const char* run_state_name(RunState s) {
  switch (s) {
    case RunState::kPreparing:
      return "preparing";
    case RunState::kRunning:
      return "running";
    case RunState::kEnded:
      return "ended";
  }
  return "ended";
}

namespace {

std::size_t ring_rows(double frequency_hz) {
  const double rows = std::ceil(16.0 * std::max(frequency_hz, 1.0));
  return std::max<std::size_t>(4096, static_cast<std::size_t>(rows));
}

double wall_ms() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace

LiveFeed::LiveFeed(double frequency_hz)
    : frequency_hz_(frequency_hz), ring_(ring_rows(frequency_hz)) {}

void LiveFeed::period(const controller::PeriodView& v) noexcept {
  Ring::Record r{};
  r[kTime] = v.time_s;
  r[kWallMs] = wall_ms();
  r[kPattern] = v.pattern;
  r[kPatternTime] = v.pattern_time_s;
  r[kPatternLength] = v.pattern_length_s;
  for (int a = 0; a < 3; ++a) {
    r[kModeX + a] = static_cast<double>(v.modes[a]);
    r[kX + a] = v.position_mm[a];
    r[kIdealX + a] = v.ideal_mm[a];
  }
  r[kLateral] = v.force_mn[0];
  r[kNormal] = v.force_mn[1];
  r[kLateralRef] = v.force_ref_mn[0];
  r[kNormalRef] = v.force_ref_mn[1];
  r[kVoltsX] = v.volts[0];
  r[kVoltsZ] = v.volts[1];
  r[kCamera] = v.camera;
  r[kLimitEvents] = static_cast<double>(v.limit_events);
  r[kUncorrectable] = static_cast<double>(v.uncorrectable);
  r[kCameraFrames] = static_cast<double>(v.camera_frames);
  r[kOverruns] = static_cast<double>(v.overruns);
  r[kMissedStreak] = static_cast<double>(v.missed_streak);
  r[kLimitAxis] = v.last_limit_axis;
  r[kLimitWhat] = static_cast<double>(v.last_limit_kind);
  if (state_.load(std::memory_order_relaxed) == RunState::kPreparing) {
    state_.store(RunState::kRunning, std::memory_order_relaxed);
  }
  ring_.push(r);
}

void LiveFeed::ended(const controller::RunSummary& /*summary*/) noexcept {
  loop_ended_.store(true);
}

void LiveFeed::set_run(std::string info_json) {
  std::lock_guard<std::mutex> lock(mutex_);
  run_ = std::move(info_json);
}

void LiveFeed::set_result(std::string result_json) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    result_ = std::move(result_json);
  }
  loop_ended_.store(true);
  state_.store(RunState::kEnded);
}

std::string LiveFeed::run_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return run_.empty() ? "{}" : run_;
}

std::string LiveFeed::result_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return result_;
}

std::string LiveFeed::status_json() const {
  nlohmann::json j;
  j["mode"] = "run";
  j["state"] = run_state_name(state());
  j["frequency_hz"] = frequency_hz_;
  j["rows"] = ring_.written();
  j["stop_requests"] = stop_requests();
  j["fields"] = field_names();
  j["run"] = nlohmann::json::parse(run_json(), nullptr, false);
  // The latest period, by field name (null before the first; NaN as null).
  nlohmann::json last = nullptr;
  const std::uint64_t w = ring_.written();
  Ring::Record r{};
  if (w > 0 && ring_.read(w - 1, r) == ReadResult::kOk) {
    last = nlohmann::json::object();
    for (std::size_t k = 0; k < kFieldCount; ++k) {
      last[field_names()[k]] = std::isfinite(r[k]) ? nlohmann::json(r[k]) : nlohmann::json();
    }
  }
  j["last"] = last;
  const std::string result = result_json();
  j["result"] = result.empty() ? nlohmann::json() : nlohmann::json::parse(result, nullptr, false);
  return j.dump();
}

}  // namespace ipamacs::live
