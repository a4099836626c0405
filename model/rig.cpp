#include "model/rig.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ipamacs::model {

void CameraParams::validate() const {
  if (!(motion_lag_s >= 0.0) || motion_lag_s > 1.0) {
    throw std::invalid_argument("camera motion_lag_s must be in [0, 1] s");
  }
}

namespace {
void check_delay(double v, const char* name) {
  if (!(v >= 0.0) || v > 1.0) {
    throw std::invalid_argument(std::string("command_path ") + name + " must be in [0, 1] s");
  }
}
}  // namespace

void RigParams::validate() const {
  for (int a = 0; a < 3; ++a) {
    try {
      stages[a].validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("axis ") + "xyz"[a] + ": " + e.what());
    }
  }
  if (stages[0].units.cycle_s != stages[1].units.cycle_s ||
      stages[0].units.cycle_s != stages[2].units.cycle_s) {
    throw std::invalid_argument("all axes of one motion card share its servo cycle");
  }
  sensor.validate();
  environment.validate();
  camera.validate();
  check_delay(command_path.latency_s, "latency_s");
  check_delay(command_path.jitter_s, "jitter_s");
  if (sample_buffer == 0 || edge_buffer == 0) {
    throw std::invalid_argument("read-out buffers must hold at least one entry");
  }
}

RigParams default_rig_params() {
  RigParams p;
  p.stages[0] = default_stage_params(false);
  p.stages[1] = default_stage_params(false);
  p.stages[1].drive.carried_mass_kg = 0.6;
  p.stages[2] = default_stage_params(true);
  p.sensor = reference_force_sensor();
  return p;
}

namespace {

const RigParams& validated(const RigParams& p) {
  p.validate();
  return p;
}

// The jitter's own stream, derived from the rig's seed so that it never repeats the sensor's.
CommandPathParams command_path_params(const RigParams& p) {
  CommandPathParams c = p.command_path;
  c.cycle_s = p.stages[0].units.cycle_s;
  c.seed = p.seed ^ 0x636f6d6d616e64ULL;  // "command"
  return c;
}

}  // namespace

Rig::Rig(const RigParams& params)
    : params_(validated(params)),
      command_path_(command_path_params(params_)),
      samples_(params.sample_buffer),
      edges_(params.edge_buffer) {
  cycle_s_ = params_.stages[0].units.cycle_s;
  for (int a = 0; a < 3; ++a) stages_[a] = std::make_unique<Stage>(params_.stages[a]);
  sensor_ = std::make_unique<ForceSensor>(params_.sensor, params_.seed);
  environment_ = make_environment(params_.environment, cycle_s_);
  pending_.reserve(64);
}

Rig::~Rig() = default;

double Rig::y_stage_mm() const { return stages_[1]->carriage_position_mm(); }

void Rig::issue(const Command& c) {
  const auto axis = static_cast<std::size_t>(c.axis);
  const double now = time_s();
  const double acts_at = command_path_.schedule(now, lag_exempt_[axis]);
  if (acts_at <= now + 1e-12) {
    apply(c);  // the card acts on it in the cycle that starts now
    return;
  }
  Command queued = c;
  queued.apply_at_s = acts_at;
  // Two commands to one axis that act at the same cycle start: the later overwrites the
  // earlier's registers (model/command_path.h), so only the later is kept.
  for (Command& p : pending_) {
    if (p.axis == c.axis && p.apply_at_s == acts_at) {
      p = queued;
      return;
    }
  }
  pending_.push_back(queued);
}

void Rig::apply(const Command& c) {
  Stage& s = *stages_[c.axis];
  switch (c.kind) {
    case 0:
      s.move_to(c.a, c.b, c.c, c.d);
      break;
    case 1:
      s.set_velocity(c.a, c.b, c.c);
      break;
    case 2:
      s.stop(c.a);
      break;
    default:
      s.abrupt_stop();
      break;
  }
}

void Rig::move_to(Axis axis, double target_mm, double v, double a, double d) {
  // Validate now, not when a delayed command is applied.
  stages_[static_cast<int>(axis)]->validate_motion(v, a, d);
  if (!(v > 0.0)) throw std::invalid_argument("move velocity must be > 0");
  issue({0.0, static_cast<int>(axis), 0, target_mm, v, a, d});
}

void Rig::set_velocity(Axis axis, double v, double a, double d) {
  stages_[static_cast<int>(axis)]->validate_motion(v, a, d);
  issue({0.0, static_cast<int>(axis), 1, v, a, d, 0.0});
}

void Rig::stop(Axis axis, double d) {
  if (!(d > 0.0)) throw std::invalid_argument("deceleration must be > 0");
  issue({0.0, static_cast<int>(axis), 2, d, 0, 0, 0});
}

void Rig::abrupt_stop(Axis axis) { issue({0.0, static_cast<int>(axis), 3, 0, 0, 0, 0}); }

void Rig::start_trigger(double rate_hz, double duration_s) {
  if (!(rate_hz >= 0.0) || !(duration_s >= 0.0)) {
    throw std::invalid_argument("trigger rate and duration must be >= 0");
  }
  if (rate_hz == 0.0) {  // no trigger started: no lag either
    trigger_end_s_ = -1.0;
    return;
  }
  command_path_.hold_until(time_s() + params_.camera.motion_lag_s);
  for (int a = 0; a < 3; ++a) {
    const Stage& st = *stages_[a];
    // Under way: moving, or a motion command to it still on its way to the card.
    bool in_flight = false;
    for (const Command& p : pending_) in_flight = in_flight || (p.axis == a && p.kind <= 1);
    lag_exempt_[static_cast<std::size_t>(a)] =
        st.commanded_velocity_mm_s() != 0.0 || !st.motion_complete() || in_flight;
  }
  trigger_start_s_ = time_s();
  trigger_end_s_ = time_s() + duration_s;
  trigger_period_s_ = 1.0 / rate_hz;
  next_edge_ = 0;
}

void Rig::stop_trigger() { trigger_end_s_ = -1.0; }

TipState Rig::tip() const {
  TipState t;
  t.time_s = time_s();
  t.x_mm = stages_[0]->carriage_position_mm() + sensor_->deflection_x_mm();
  t.y_mm = y_stage_mm();
  t.z_mm = stages_[2]->carriage_position_mm() + sensor_->deflection_z_mm();
  // Carriage velocity over the last cycle plus the beam's own.
  t.vx_mm_s = carriage_velocity_[0] + sensor_->deflection_velocity_x_mm_s();
  t.vy_mm_s = carriage_velocity_[1];
  t.vz_mm_s = carriage_velocity_[2] + sensor_->deflection_velocity_z_mm_s();
  t.normal_force_mn = -true_force_z_mn();  // environment laws: pressing > 0
  return t;
}

double Rig::true_force_x_mn() const { return sensor_->true_force_x_mn(y_stage_mm()); }
double Rig::true_force_z_mn() const { return sensor_->true_force_z_mn(y_stage_mm()); }

void Rig::cycle() {
  const double t0 = time_s();
  const double t1 = t0 + cycle_s_;
  // Due commands, in issue order.
  if (!pending_.empty()) {
    std::size_t kept = 0;
    for (const Command& c : pending_) {
      if (c.apply_at_s <= t0 + 1e-12) {
        apply(c);
      } else {
        pending_[kept++] = c;
      }
    }
    pending_.resize(kept);
  }
  // The beam pushes back on the carriage it hangs from [N]: the reaction to the force
  // the sensor exerts on the object.
  stages_[0]->set_external_force_n(-1e-3 * true_force_x_mn());
  stages_[2]->set_external_force_n(-1e-3 * true_force_z_mn());
  const ContactLaw law = environment_->contact_law(tip());
  const double x0[3] = {stages_[0]->carriage_position_mm(), stages_[1]->carriage_position_mm(),
                        stages_[2]->carriage_position_mm()};
  for (auto& s : stages_) s->step();
  const double x1[3] = {stages_[0]->carriage_position_mm(), stages_[1]->carriage_position_mm(),
                        stages_[2]->carriage_position_mm()};
  for (int k = 0; k < 3; ++k) carriage_velocity_[k] = (x1[k] - x0[k]) / cycle_s_;
  // Beams over the cycle, split at the DAQ sample instants.
  const double rate = params_.sensor.sample_rate_hz;
  double a = t0;
  while (true) {
    const double t_sample = static_cast<double>(next_sample_) / rate;
    const bool sample_here = t_sample <= t1 + 1e-12;
    const double b = sample_here ? t_sample : t1;
    if (b > a) {
      const double u = (0.5 * (a + b) - t0) / cycle_s_;
      CarriageMotion m;
      m.x_mm = x0[0] + u * (x1[0] - x0[0]);
      m.y_mm = x0[1] + u * (x1[1] - x0[1]);
      m.z_mm = x0[2] + u * (x1[2] - x0[2]);
      m.vx_mm_s = (x1[0] - x0[0]) / cycle_s_;
      m.vz_mm_s = (x1[2] - x0[2]) / cycle_s_;
      sensor_->advance(b - a, m, law);
    }
    if (!sample_here) break;
    const double y_at = x0[1] + (b - t0) / cycle_s_ * (x1[1] - x0[1]);
    const ForceSample s = sensor_->sample(b, y_at);
    samples_.push(s);
    ++next_sample_;
    a = b;
  }
  environment_->update(tip(), cycle_s_);
  // Trigger edges in (t0, t1] — the first one at the start instant itself.
  while (trigger_end_s_ >= 0.0) {
    const double edge = trigger_start_s_ + static_cast<double>(next_edge_) * trigger_period_s_;
    if (edge >= trigger_end_s_ - 1e-12) {
      trigger_end_s_ = -1.0;
      break;
    }
    if (edge > t1 + 1e-12) break;
    edges_.push(edge);
    ++next_edge_;
  }
}

void Rig::advance_to(double t_s) {
  while (time_s() < t_s - 1e-12) cycle();
}

std::size_t Rig::read_samples(ForceSample* out, std::size_t max) {
  // docs/model.md#host-latency: a sample taken at t is readable from t + latency on; the ones
  // not yet readable stay buffered (and count towards the buffer's capacity). The 1e-12 s is
  // the rig's tolerance for instants that coincide (sample instants against cycle ends).
  const double latency = params_.sensor.host_latency_s;
  if (latency > 0.0) {
    const double readable_until = time_s() - latency + 1e-12;
    std::size_t n = 0;
    while (n < max && n < samples_.size() && samples_.peek(n).time_s <= readable_until) ++n;
    max = n;
  }
  return samples_.read(out, max);
}

std::size_t Rig::read_trigger_edges(double* out, std::size_t max) { return edges_.read(out, max); }

}  // namespace ipamacs::model
