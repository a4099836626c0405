// ipamacs simulate contact: the Z stage moves at constant velocity into the chosen
// environment; logs time, Z position, true normal force and the sampled Z voltage.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/output_file.h"
#include "app/plot.h"
#include "model/rig_file.h"

namespace ipamacs::app {
namespace {

struct ContactOptions {
  std::string env;
  double z_speed_mm_s = -0.1;
  double x_speed_mm_s = 0.0;
  double duration_s = 10.0;
  std::string rig = default_rig_file();
  std::string log = "contact.tsv";
  std::string plot;
  bool no_noise = false;
  std::int64_t seed = -1;
};

void run_contact(const ContactOptions& o) {
  check_outputs({{"--log", "log", o.log}, {"--plot", "plot", o.plot}},
                {{"--rig", "rig file", o.rig}});
  model::RigParams params = model::load_rig_params(o.rig);
  if (!o.env.empty()) {
    params.environment.kind = model::parse_environment_kind(o.env);
    if (o.env == "plane") params.environment.wedge_angle_deg = 0.0;
  }
  if (o.no_noise) params.sensor.noise_enabled = false;
  if (o.seed >= 0) params.seed = static_cast<std::uint64_t>(o.seed);
  model::Rig rig(params);
  const double accel = params.stages[2].acceleration_mm_s2;
  rig.set_velocity(model::Axis::kZ, o.z_speed_mm_s, accel, accel);
  if (o.x_speed_mm_s != 0.0) {
    rig.set_velocity(model::Axis::kX, o.x_speed_mm_s, params.stages[0].acceleration_mm_s2,
                     params.stages[0].acceleration_mm_s2);
  }

  std::ofstream log(o.log);
  if (!log) throw std::runtime_error(o.log + ": cannot open log file for writing");
  log.precision(9);
  log << metadata_header({{"rig", o.rig}, {"rig_digest", file_digest(o.rig)}});
  log << "# time_s\tz_mm\tnormal_force_mn\tvoltage_z_v\tx_mm\tlateral_force_mn\tvoltage_x_v\n";
  std::vector<model::ForceSample> buf(4096);
  const auto start = std::chrono::steady_clock::now();
  double peak = 0.0, first_contact = -1.0;
  long rows = 0, saturated = 0;
  // One DAQ period at a time, so that position and true force are those of each
  // sample's servo cycle (at most one cycle, 0.41 ms, after the sample instant).
  const double period = 1.0 / params.sensor.sample_rate_hz;
  const long periods = std::lround(o.duration_s / period);
  for (long p = 1; p <= periods; ++p) {
    rig.advance_to(static_cast<double>(p) * period);
    const std::size_t n = rig.read_samples(buf.data(), buf.size());
    const double fz = rig.true_force_z_mn(), fx = rig.true_force_x_mn();
    const double z = rig.stage(model::Axis::kZ).actual_position_mm();
    const double x = rig.stage(model::Axis::kX).actual_position_mm();
    for (std::size_t k = 0; k < n; ++k) {
      const model::ForceSample& s = buf[k];
      log << s.time_s << '\t' << z << '\t' << fz << '\t' << s.volts_z << '\t' << x << '\t' << fx
          << '\t' << s.volts_x << '\n';
      saturated += s.saturated_x || s.saturated_z;
      ++rows;
    }
    if (std::fabs(fz) > std::fabs(peak)) peak = fz;
    if (first_contact < 0.0 && std::fabs(fz) > 0.05) first_contact = rig.time_s();
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log.close();
  if (!log) throw std::runtime_error(o.log + ": write failed");

  std::string env = model::environment_kind_name(params.environment.kind);
  if (params.environment.kind == model::EnvironmentKind::kPlane) {
    env += " (" + std::to_string(params.environment.wedge_angle_deg).substr(0, 4) + "° slope)";
  }
  std::printf("contact run: %s environment, Z at %+.4f mm/s", env.c_str(), o.z_speed_mm_s);
  if (o.x_speed_mm_s != 0.0) std::printf(", X at %+.4f mm/s", o.x_speed_mm_s);
  std::printf(" for %.3f s (seed %llu, noise %s)\n", o.duration_s,
              static_cast<unsigned long long>(params.seed),
              params.sensor.noise_enabled ? "on" : "off");
  std::printf("  log:      %ld DAQ samples at %g Hz -> %s%s\n", rows, params.sensor.sample_rate_hz,
              o.log.c_str(), saturated ? " (some ADC samples saturated)" : "");
  if (first_contact >= 0.0) {
    std::printf("  contact:  |F_z| > 0.05 mN from %.4f s; peak normal force %.4f mN\n",
                first_contact, peak);
  } else {
    std::printf("  contact:  none (|F_z| stayed below 0.05 mN)\n");
  }
  std::printf("  end:      Z %.5f mm, F_z %.4f mN, F_x %.4f mN\n",
              rig.stage(model::Axis::kZ).actual_position_mm(), rig.true_force_z_mn(),
              rig.true_force_x_mn());
  std::printf("  speed:    %.3f s simulated in %.3f s wall (%.0fx real time, log included)\n",
              rig.time_s(), wall, rig.time_s() / wall);
  if (!o.plot.empty()) {
    plot_log({o.plot,
              std::string("contact run: ") + model::environment_kind_name(params.environment.kind),
              o.log,
              "time [s]",
              "force [mN]",
              "Z position [mm]",
              {{3, "true normal force [mN]", false},
               {4, "sampled Z voltage [V]", false},
               {2, "Z position [mm]", true}}});
    std::printf("  plot:     %s\n", o.plot.c_str());
  }
}

}  // namespace

void add_contact(CLI::App& simulate) {
  auto o = std::make_shared<ContactOptions>();
  auto* cmd = simulate.add_subcommand(
      "contact",
      "Move the Z stage at constant velocity into the environment of the rig file (or\n"
      "--env) with the force sensor on; logs per DAQ sample: time [s], Z position [mm],\n"
      "true normal force [mN], sampled Z voltage [V], and the same for X.\n"
      "Example: ipamacs simulate contact --env wedge --z-speed -0.2 --duration 8");
  cmd->add_option("--env", o->env,
                  "Environment: free, plane, wedge, weight, probe or pad (default: the rig "
                  "file's [environment] kind)")
      ->check(CLI::IsMember({"free", "plane", "wedge", "weight", "probe", "pad"}));
  cmd->add_option("--z-speed", o->z_speed_mm_s,
                  "Z velocity [mm/s], + is up: negative presses into plane/wedge/probe/pad "
                  "(below the tip), positive lifts into the weight")
      ->capture_default_str();
  cmd->add_option("--x-speed", o->x_speed_mm_s, "X velocity [mm/s] (slide along the surface)")
      ->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "Duration [s]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--rig", o->rig, "Rig description file (TOML)")->capture_default_str();
  cmd->add_option("--log", o->log, "TAB-separated log (one header line)")->capture_default_str();
  cmd->add_option("--plot", o->plot, "Also draw the log as a PNG (needs gnuplot)");
  cmd->add_flag("--no-noise", o->no_noise, "Switch the sensor noise off");
  cmd->add_option("--seed", o->seed, "Noise seed (default: the rig file's [rig] seed)")
      ->check(non_negative_number());
  cmd->callback([o]() { run_contact(*o); });
}

}  // namespace ipamacs::app
