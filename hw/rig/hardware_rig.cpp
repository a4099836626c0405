#include "hw/rig/hardware_rig.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "core/number_format.h"
#include "hw/comedi/comedi_servo_io.h"
#include "hw/comedi/daq_config.h"
#include "hw/sim/model_servo_io.h"

namespace ipamacs::hw {
namespace {

const char kAxisLetter[] = "XYZ";

using core::format;

}  // namespace

void ShadowedAxis::move_to(double target_mm, double v, double a, double d) {
  inner().move_to(target_mm, v, a, d);
  try {
    model_.wait_until(wall_.now_s());
    shadow_.move_to(target_mm, v, a, d);
  } catch (...) {  // see the class comment
  }
}

void ShadowedAxis::set_velocity(double v, double a, double d) {
  inner().set_velocity(v, a, d);
  try {
    model_.wait_until(wall_.now_s());
    const double limit = shadow_.max_velocity_mm_s();
    shadow_.set_velocity(std::clamp(v - offset_mm_ / kShadowTau_s, -limit, limit), a, d);
  } catch (...) {
  }
}

void ShadowedAxis::stop(double d) {
  inner().stop(d);  // the hardware first: if it throws, the shadow does not matter
  try {
    model_.wait_until(wall_.now_s());
    shadow_.stop(d);
  } catch (...) {
  }
}

double ShadowedAxis::position_mm() const {
  const double t0 = wall_.now_s();
  const double p = ForwardingAxis::position_mm();
  const double t = 0.5 * (t0 + wall_.now_s());  // the hardware sampled it about here
  try {
    model_.wait_until(t);  // the model steps whole servo cycles: it may end a little past t
    const double shadow = shadow_.position_mm() - shadow_.velocity_mm_s() * (model_.now_s() - t);
    offset_mm_ = shadow - p;
  } catch (...) {
  }
  return p;
}

HardwareRig::HardwareRig(const model::RigParams& params, const HardwareConfig& config)
    : sim_(params), config_(config), params_(params) {
  clock_.set_follower(sim_.handles().clock);  // the simulated parts catch up with wall time
  name_ = "rig with hardware parts (not configured)";
}

void HardwareRig::on_configure() {
  const model::RigParams& params = params_;
  std::string parts;
  for (int a = 0; a < 3; ++a) {
    const double half = 0.5 * params.stages[a].travel_mm;
    soft_limits_[a] = {-half, half};
    if (!config_.gcs[a]) continue;
    const GcsAxisConfig& c = *config_.gcs[a];
    const std::string table = c.where + "[axes." + std::string(1, "xyz"[a]) + ".gcs]: ";
    std::shared_ptr<GcsClient>& client = controllers_[c.address];
    if (!client) {
      GcsClientOptions o;
      o.answer_timeout_s = c.answer_timeout_s;
      try {
        client = GcsClient::open(c.address, c.baud, o);
        // A controller keeps its error code until ERR? reads it, across connections: an
        // error left by an earlier session (the HLT at its stop: 10) would otherwise fail
        // this session's first command. Read and cleared here, and reported.
        if (const int old = client->error_code(); old != 0) {
          notices_.push_back(table + client->device() + " held controller error " +
                             std::to_string(old) + " from before this connection (" +
                             gcs_error_text(old) + "); read and cleared");
        }
      } catch (const DeviceInUseError& e) {  // no hint about cables: it is there, and busy
        controllers_.erase(c.address);
        throw DeviceInUseError(table + e.what(), e.holder_pid(), e.holder_command());
      } catch (const std::exception& e) {
        controllers_.erase(c.address);
        throw std::runtime_error(table + e.what() +
                                 " (is the controller switched on, connected and at this "
                                 "address? With no hardware: ipamacs emulate gcs)");
      }
    }
    try {
      GcsAxisOptions options = c.axis;  // the rig's per-mode accelerations, as on sim axes
      options.formula_acceleration_mm_s2 = params_.stages[a].formula_acceleration_mm_s2;
      options.force_acceleration_mm_s2 = params_.stages[a].force_acceleration_mm_s2;
      gcs_[a] = std::make_unique<GcsAxis>(client, options);
    } catch (const std::exception& e) {
      throw std::runtime_error(table + e.what());
    }
    const TravelLimits t = gcs_[a]->travel_limits();
    const double origin = c.origin_mm ? *c.origin_mm : 0.5 * (t.min_mm + t.max_mm);
    const TravelLimits program{std::max(t.min_mm - origin, soft_limits_[a].min_mm),
                               std::min(t.max_mm - origin, soft_limits_[a].max_mm)};
    if (!(program.min_mm < program.max_mm)) {
      throw std::runtime_error(
          table + "the controller's travel " + format("%.4g … %.4g mm", t.min_mm, t.max_mm) +
          " and the rig file's soft limits " +
          format("±%.4g mm around origin %.4g mm do not overlap", half, origin));
    }
    framed_[a] = std::make_unique<FramedAxis>(*gcs_[a], origin, program);
    parts += std::string(parts.empty() ? "" : ", ") + kAxisLetter[a];
  }
  std::string analog_parts;
  for (int a = 0; a < 3; ++a) {
    if (!config_.analog[a]) continue;
    const AnalogAxisConfig& c = *config_.analog[a];
    const std::string table = c.where + "[axes." + std::string(1, "xyz"[a]) + ".analog]: ";
    const model::StageParams& stage = params.stages[a];
    AnalogAxisOptions o =
        AnalogAxisOptions::for_stage(stage, stage.counts_per_mm(), c.full_scale_v);
    if (c.servo_rate_hz > 0) o.servo_rate_hz = c.servo_rate_hz;
    o.output_limit_v = c.output_limit_v;
    o.following_error_limit_mm = c.following_error_limit_mm;
    try {
      if (c.model_io) {
        ModelServoIoOptions m = ModelServoIoOptions::for_stage(params.stages[a], c.full_scale_v);
        m.tick_s = 1.0 / o.servo_rate_hz;
        analog_io_[a] = std::make_unique<ModelServoIo>(m);
      } else {
        analog_io_[a] = std::make_unique<ComediServoIo>(comedi_device(c.device), c.comedi);
      }
      analog_[a] = std::make_unique<AnalogAxis>(*analog_io_[a], o);
    } catch (const DeviceInUseError& e) {
      throw DeviceInUseError(table + e.what(), e.holder_pid(), e.holder_command());
    } catch (const std::exception& e) {
      throw std::runtime_error(table + e.what());
    }
    analog_parts += std::string(analog_parts.empty() ? "" : ", ") + kAxisLetter[a];
  }
  if (config_.daq.backend == DaqBackend::kComedi) {
    try {
      ComediDevice& board = comedi_device(config_.daq.force.device);
      force_ = std::make_unique<ComediForceChannels>(board, config_.daq.force, &clock_);
      // Channel, range and reference checked against the board now, before anything moves;
      // the acquisition proper starts at the run's first read.
      force_start_ = force_->start().text();
      force_->stop();
      lazy_force_.force = force_.get();
      lazy_force_.rig = this;
      camera_ = std::make_unique<ComediCameraTrigger>(board, config_.daq.camera, &clock_);
    } catch (const DeviceInUseError& e) {
      throw DeviceInUseError(config_.daq.where + "[daq]: " + e.what(), e.holder_pid(),
                             e.holder_command());
    } catch (const std::exception& e) {
      throw std::runtime_error(config_.daq.where + "[daq]: " + e.what());
    }
  }
  clock_.set_after_wait([this] { after_wait(); });
  // The model's sensor is in use (simulated, or feeding the software board): its contact
  // environment must see the hardware axes move, so their commands go to the model too.
  feeding_ = force_ && double_ && boards_.at(config_.daq.force.device).get() == double_locked_;
  if (!force_ || feeding_) {
    const RigHandles sim = sim_.handles();
    for (int a = 0; a < 3; ++a) {
      MotionAxis* hardware = framed_[a] ? static_cast<MotionAxis*>(framed_[a].get())
                                        : static_cast<MotionAxis*>(analog_[a].get());
      if (hardware) {
        shadowed_[a] =
            std::make_unique<ShadowedAxis>(*hardware, *sim.axes[a], *sim.clock, clock_.real_time());
      }
    }
  }

  std::vector<std::string> kinds;
  if (!parts.empty()) {
    std::string g = parts + " on GCS controller" + (controllers_.size() > 1 ? "s" : "") + " (";
    bool first = true;
    for (const auto& [address, client] : controllers_) {
      g += (first ? "" : ", ") + client->device();
      first = false;
    }
    kinds.push_back(g + ")");
  }
  if (!analog_parts.empty()) kinds.push_back(analog_parts + " on analog servo loops");
  if (force_) kinds.push_back("force and camera on " + config_.daq.force.device);
  name_ = "rig with ";
  for (std::size_t k = 0; k < kinds.size(); ++k) name_ += (k ? ", " : "") + kinds[k];
  name_ += ", the rest simulated, on the wall clock";
}

ComediDevice& HardwareRig::comedi_device(const std::string& name) {
  auto it = boards_.find(name);
  if (it != boards_.end()) return *it->second;
  std::unique_ptr<ComediDevice> device;
  try {
    device = open_daq_device(name);
  } catch (const DeviceInUseError& e) {
    throw DeviceInUseError("device \"" + name + "\": " + e.what(), e.holder_pid(),
                           e.holder_command());
  } catch (const std::exception& e) {
    throw std::runtime_error("device \"" + name + "\": " + e.what());
  }
  auto* software = dynamic_cast<ESeriesDouble*>(device.get());
  auto locked = std::make_unique<LockedComediDevice>(std::move(device));
  if (software && !double_) {
    double_ = software;
    double_locked_ = locked.get();
    // Its analog inputs: the simulated rig's force sensor (lateral X, normal Z).
    for (int i = 0; i < 2; ++i) {
      double_->set_signal(config_.daq.force.channels[i].channel,
                          [this, i](double t) { return feed_volts(i, t); });
    }
  }
  return *boards_.emplace(name, std::move(locked)).first->second;
}

void HardwareRig::after_wait() {
  if (!feeding_) return;
  // The model sensor's new samples into the ring, and the board's time forward with them
  // (batch by batch, so the ring always covers the conversions of the advance), then to now.
  ForceChannels* sim_force = sim_.handles().force;
  VoltageSample batch[64];
  for (;;) {
    const std::size_t n = sim_force->read(batch, 64);
    for (std::size_t k = 0; k < n; ++k) feed_[(feed_count_++) % feed_.size()] = batch[k];
    if (n > 0) advance_board_to(batch[n - 1].time_s);
    if (n < 64) break;
  }
  advance_board_to(clock_.real_time().now_s());
}

void HardwareRig::advance_board_to(double t_s) {
  double_locked_->call([&] {
    if (t_s > double_->time_s()) double_->advance(t_s - double_->time_s());
  });
}

void HardwareRig::catch_up() {
  const double now = clock_.real_time().now_s();
  clock_.follower()->wait_until(now);
  after_wait();
}

double HardwareRig::feed_volts(int channel, double t_s) const {
  // The latest sample of the simulated sensor at or before t (the board samples in between
  // hold it); before the first one, 0 V.
  const std::size_t n = std::min(feed_count_, feed_.size());
  for (std::size_t k = 1; k <= n; ++k) {
    const VoltageSample& v = feed_[(feed_count_ - k) % feed_.size()];
    if (v.time_s <= t_s) return v.volts[channel];
  }
  return 0.0;
}

std::size_t HardwareRig::LazyForce::read(VoltageSample* out, std::size_t max) {
  if (!started) {
    // The software board's time (and the model behind it) to now first: it moves only in
    // the clock's waits, and the time since construction (referencing: tens of seconds) must
    // not be converted, or overflow the buffer, at the next wait.
    rig->catch_up();
    if (force->config().amp_reset) force->reset_amplifier();
    force->start();
    started = true;
  }
  return force->read(out, max);
}

HardwareRig::~HardwareRig() = default;

RigHandles HardwareRig::handles() {
  sync_shadows(/*wait=*/false);  // activate(true) waits for it; else it happens in the tare
  RigHandles h = sim_.handles();
  for (int a = 0; a < 3; ++a) {
    if (framed_[a]) h.axes[a] = framed_[a].get();
    if (analog_[a]) h.axes[a] = analog_[a].get();
    if (shadowed_[a]) h.axes[a] = shadowed_[a].get();
  }
  if (force_) h.force = &lazy_force_;
  if (camera_) h.camera = camera_.get();
  h.clock = &clock_;
  return h;
}

std::string HardwareRig::axis_label(int a) const {
  const std::string axis = std::string(1, kAxisLetter[a]) + " axis";
  if (gcs_[a]) {
    return axis + " (" + gcs_[a]->client().device() + " axis " + gcs_[a]->axis_id() + ")";
  }
  if (analog_[a]) {
    const AnalogAxisConfig& c = *config_.analog[a];
    return axis + (c.model_io ? std::string(" (analog servo loop, model stage)")
                              : " (analog servo loop, " + c.device + ")");
  }
  return axis + " (simulated)";
}

std::vector<std::string> HardwareRig::readiness_problems() {
  std::vector<std::string> problems;
  for (int a = 0; a < 3; ++a) {
    if (!analog_[a]) continue;
    if (!analog_[a]->running()) problems.push_back(axis_label(a) + ": servo loop is not running");
    if (analog_[a]->faulted()) {
      problems.push_back(axis_label(a) + ": faulted: " + analog_[a]->fault_message());
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (!gcs_[a]) continue;
    GcsAxis& g = *gcs_[a];
    const bool servo = g.servo_enabled();
    const bool referenced = g.referenced();
    if (!servo) problems.push_back(axis_label(a) + ": servo is off");
    if (!referenced) {
      problems.push_back(axis_label(a) + ": not referenced (" +
                         reference_command(config_.gcs[a]->axis.reference_method) +
                         " has not been run since power-on)");
    } else {
      const double p = framed_[a]->position_mm();
      const TravelLimits l = framed_[a]->travel_limits();
      if (p < l.min_mm - 1e-6 || p > l.max_mm + 1e-6) {
        problems.push_back(axis_label(a) + ": position " + format("%.4f mm", p) +
                           " is outside the allowed travel " +
                           format("%.4g … %.4g mm", l.min_mm, l.max_mm));
      }
    }
  }
  return problems;
}

void HardwareRig::on_activate(bool reference, const std::atomic<int>* stop) {
  for (int a : {2, 1, 0}) {
    if (!analog_[a]) continue;
    analog_[a]->clear_fault();
    if (!analog_[a]->running()) {
      analog_[a]->start();  // holds the stage where it is: the encoder's 0 is where it started
      for (const std::string& w : analog_[a]->realtime_warnings()) {
        std::fprintf(stderr, "%s: warning: %s\n", axis_label(a).c_str(), w.c_str());
      }
    }
  }
  for (int a : {2, 1, 0}) {  // Z first: lift the tip before anything moves under it
    if (!gcs_[a]) continue;
    GcsAxis& g = *gcs_[a];
    if (!g.servo_enabled()) g.servo_on();
    if (reference && !g.referenced()) {
      std::fprintf(stderr, "%s: referencing (%s) …\n", axis_label(a).c_str(),
                   reference_command(config_.gcs[a]->axis.reference_method));
      g.reference(stop);
    }
  }
  // After referencing the stages stand far from the model's copies: the run starts once they
  // are there. Without it the copies catch up during the tare, as they always did.
  sync_shadows(/*wait=*/reference);
}

void HardwareRig::on_deactivate() noexcept {
  // The host servo loops end as the destructor ends them: loop stopped, output safe off.
  // GCS controllers keep their servo on and hold position (off, a vertical axis could sink,
  // and the next run would need --reference again to switch it back on).
  for (int a : {2, 1, 0}) {
    if (!analog_[a]) continue;
    try {
      analog_[a]->stop_loop();
      analog_io_[a]->safe_off();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: warning: %s\n", axis_label(a).c_str(), e.what());
    }
  }
}

void HardwareRig::sync_shadows(bool wait) {
  // The model's copy of each hardware axis to where the hardware is (the model starts at 0;
  // the stage is wherever referencing or the last run left it). With `wait`, the model is run
  // in wall time until its stages are there (at most 5 s).
  const RigHandles sim = sim_.handles();
  bool any = false;
  for (int a = 0; a < 3; ++a) {
    if (!shadowed_[a]) continue;
    MotionAxis& copy = *sim.axes[a];
    const double target = shadowed_[a]->position_mm();
    if (std::abs(copy.position_mm() - target) <= 1e-3) continue;
    try {
      copy.move_to(target, copy.max_velocity_mm_s(), copy.acceleration_mm_s2(),
                   copy.acceleration_mm_s2());
      any = true;
    } catch (const std::exception&) {  // outside the model's travel: it cannot follow
    }
  }
  if (!any || !wait) return;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    catch_up();
    bool there = true;
    for (int a = 0; a < 3; ++a) {
      if (!shadowed_[a]) continue;
      there = there && sim.axes[a]->velocity_mm_s() == 0.0 &&
              std::abs(sim.axes[a]->position_mm() - shadowed_[a]->position_mm()) <= 1e-3;
    }
    if (there || std::chrono::steady_clock::now() > give_up) return;
  }
}

std::string HardwareRig::describe() {
  std::string out = name_ + "\n";
  for (const auto& [address, client] : controllers_) {
    out += "controller " + client->device() + "\n";
    out += "  *IDN?  " + client->identify() + "\n";
    std::string ids;
    for (const std::string& id : client->axes()) ids += (ids.empty() ? "" : " ") + id;
    out += "  axes   " + ids + "\n";
  }
  for (int a = 0; a < 3; ++a) {
    out += std::string(1, kAxisLetter[a]) + " axis: ";
    if (analog_[a]) {
      const AnalogAxisConfig& c = *config_.analog[a];
      const AnalogAxis& x = *analog_[a];
      out += "analog servo loop on the host, ";
      out += c.model_io
                 ? std::string("model amplifier and stage (io = \"model\")\n")
                 : format("%s counter %u, AO %u channel %u\n", c.device.c_str(),
                          c.comedi.counter_subdevice, c.comedi.ao_subdevice, c.comedi.ao_channel);
      const pmd::ServoGains& g = x.options().gains;
      out +=
          format("  servo rate         %.6g Hz, full scale %.4g V, output limit %.4g V\n",
                 x.options().servo_rate_hz, x.options().full_scale_v, x.options().output_limit_v);
      out += format(
          "  gains              kp %d ki %d kd %d kvff %d kaff %d kout %d, "
          "integration limit %lld\n",
          g.kp, g.ki, g.kd, g.kvff, g.kaff, g.kout, static_cast<long long>(g.integration_limit));
      out +=
          format("  following error    trips at %.4g mm\n", x.options().following_error_limit_mm);
      out += std::string("  servo loop         ") + (x.running() ? "running" : "not running") +
             (x.faulted() ? ", FAULT: " + x.fault_message() : std::string()) + "\n";
      out += format("  position           %.6f mm (encoder %lld counts)\n", x.position_mm(),
                    static_cast<long long>(x.encoder_counts()));
      continue;
    }
    if (!gcs_[a]) {
      out += "simulated (model stage)\n";
      continue;
    }
    GcsAxis& g = *gcs_[a];
    GcsClient& c = g.client();
    const std::string id = g.axis_id();
    const std::string stage(find_axis_value(c.query("CST? " + id), id).value_or("?"));
    const TravelLimits t = g.travel_limits();
    const TravelLimits l = framed_[a]->travel_limits();
    out += c.device() + " axis " + id + ", stage " + stage + "\n";
    out += format("  controller travel  TMN %.6g … TMX %.6g mm\n", t.min_mm, t.max_mm);
    out += format("  origin             %.6g mm (controller frame)\n", framed_[a]->origin_mm());
    out += format(
        "  allowed travel     %.6g … %.6g mm (program frame: controller ∩ rig file "
        "±%.6g mm)\n",
        l.min_mm, l.max_mm, soft_limits_[a].max_mm);
    out += std::string("  servo              ") + (g.servo_enabled() ? "on" : "off") + "\n";
    out += std::string("  referenced         ") + (g.referenced() ? "yes" : "no") + "\n";
    out += format("  position           %.6f mm (program frame), on target: %s\n",
                  framed_[a]->position_mm(), g.on_target() ? "yes" : "no");
    out += format("  max velocity       %.6g mm/s (rig file), acceleration %.6g mm/s²\n",
                  g.max_velocity_mm_s(), g.acceleration_mm_s2());
  }
  if (!force_) {
    out += "force channels, camera trigger: simulated (no [daq] backend = \"comedi\")\n";
  }
  for (const auto& [name, board] : boards_) {
    out += "comedi device " + name +
           (board.get() == double_locked_ ? " (software PCI-6035E fed by the model's sensor)\n"
                                          : "\n");
    out += describe_device(*board);
  }
  if (force_) {
    const ComediForceConfig& f = config_.daq.force;
    for (int i = 0; i < 2; ++i) {
      out += format("%s force: AI %u channel %u, ±%.4g V, aref %s\n", i == 0 ? "lateral" : "normal",
                    f.ai_subdevice, f.channels[i].channel, f.channels[i].range_v,
                    aref_name(f.channels[i].aref));
    }
    out += "  test acquisition:\n";
    std::size_t from = 0;
    while (from < force_start_.size()) {  // the report's lines, indented
      std::size_t to = force_start_.find('\n', from);
      if (to == std::string::npos) to = force_start_.size();
      out += "    " + force_start_.substr(from, to - from) + "\n";
      from = to + 1;
    }
    out += format("camera trigger: counter subdevice %u, duty %.2g\n",
                  config_.daq.camera.counter_subdevice, config_.daq.camera.duty);
  }
  return out;
}

}  // namespace ipamacs::hw
