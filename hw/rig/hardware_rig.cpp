#include "hw/rig/hardware_rig.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace ipamacs::hw {
namespace {

const char kAxisLetter[] = "XYZ";

template <typename... Args>
std::string format(const char* fmt, Args... args) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

}  // namespace

HardwareRig::HardwareRig(const model::RigParams& params, const HardwareConfig& config)
    : sim_(params), config_(config) {
  clock_.sim = sim_.handles().clock;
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
      } catch (const std::exception& e) {
        controllers_.erase(c.address);
        throw std::runtime_error(table + e.what() +
                                 " (is the controller switched on, connected and at this "
                                 "address? With no hardware: ipamacs emulate gcs)");
      }
    }
    try {
      gcs_[a] = std::make_unique<GcsAxis>(client, c.axis);
    } catch (const std::exception& e) {
      throw std::runtime_error(table + e.what());
    }
    const TravelLimits t = gcs_[a]->travel_limits();
    const double origin = c.origin_mm ? *c.origin_mm : 0.5 * (t.min_mm + t.max_mm);
    const TravelLimits program{std::max(t.min_mm - origin, soft_limits_[a].min_mm),
                               std::min(t.max_mm - origin, soft_limits_[a].max_mm)};
    if (!(program.min_mm < program.max_mm)) {
      throw std::runtime_error(
          c.where + "[axes." + std::string(1, "xyz"[a]) + ".gcs]: the controller's travel " +
          format("%.4g … %.4g mm", t.min_mm, t.max_mm) + " and the rig file's soft limits " +
          format("±%.4g mm around origin %.4g mm do not overlap", half, origin));
    }
    framed_[a] = std::make_unique<FramedAxis>(*gcs_[a], origin, program);
    parts += std::string(parts.empty() ? "" : ", ") + kAxisLetter[a];
  }
  name_ = "rig with " + parts + " on GCS controller" + (controllers_.size() > 1 ? "s" : "") +
          " (" ;
  bool first = true;
  for (const auto& [address, client] : controllers_) {
    name_ += (first ? "" : ", ") + client->device();
    first = false;
  }
  name_ += "), the rest simulated, on the wall clock";
}

HardwareRig::~HardwareRig() = default;

RigHandles HardwareRig::handles() {
  RigHandles h = sim_.handles();
  for (int a = 0; a < 3; ++a) {
    if (framed_[a]) h.axes[a] = framed_[a].get();
  }
  h.clock = &clock_;
  return h;
}

std::string HardwareRig::axis_label(int a) const {
  return std::string(1, kAxisLetter[a]) + " axis (" + gcs_[a]->client().device() + " axis " +
         gcs_[a]->axis_id() + ")";
}

std::vector<std::string> HardwareRig::readiness_problems() {
  std::vector<std::string> problems;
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
    }
    if (referenced) {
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

void HardwareRig::prepare(bool reference) {
  for (int a : {2, 1, 0}) {  // Z first: lift the tip before anything moves under it
    if (!gcs_[a]) continue;
    GcsAxis& g = *gcs_[a];
    if (!g.servo_enabled()) g.servo_on();
    if (reference && !g.referenced()) {
      std::fprintf(stderr, "%s: referencing (%s) …\n", axis_label(a).c_str(),
                   reference_command(config_.gcs[a]->axis.reference_method));
      g.reference();
    }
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
    out += format("  allowed travel     %.6g … %.6g mm (program frame: controller ∩ rig file "
                  "±%.6g mm)\n",
                  l.min_mm, l.max_mm, soft_limits_[a].max_mm);
    out += std::string("  servo              ") + (g.servo_enabled() ? "on" : "off") + "\n";
    out += std::string("  referenced         ") + (g.referenced() ? "yes" : "no") + "\n";
    out += format("  position           %.6f mm (program frame), on target: %s\n",
                  framed_[a]->position_mm(), g.on_target() ? "yes" : "no");
    out += format("  max velocity       %.6g mm/s (rig file), acceleration %.6g mm/s²\n",
                  g.max_velocity_mm_s(), g.acceleration_mm_s2());
  }
  out += "force channels, camera trigger: simulated (no DAQ backend configured)\n";
  return out;
}

}  // namespace ipamacs::hw
