#include "app/run_options.h"

#include <array>
#include <cstdio>
#include <memory>
#include <optional>

#include "hw/paced_rig.h"
#include "hw/rig/rig_factory.h"

namespace ipamacs::app {

session::RunOptions RunOptions::resolved() const {
  session::RunOptions r = session;
  r.control.smoothing = controller::parse_smoothing_kind(filter);
  r.control.velocity_correction = !no_correction;
  if (!zero.empty()) r.control.zero_mm = std::array<double, 3>{zero[0], zero[1], zero[2]};
  if (!plot.empty()) r.extra_outputs.push_back({"--plot", "plot", plot});
  r.message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  return r;
}

session::BackendFactory RunOptions::backend() const {
  const std::string rig = session.rig_file;
  const std::optional<std::uint64_t> s =
      seed >= 0 ? std::optional<std::uint64_t>(seed) : std::nullopt;
  const bool paced = realtime;
  return [rig, s, paced]() -> std::unique_ptr<hw::RigBackend> {
    std::unique_ptr<hw::RigBackend> b = hw::make_rig_backend(rig, s);
    if (!paced || b->real_time()) return b;  // hardware and loopback rigs keep their own pace
    return std::make_unique<hw::PacedRig>(std::move(b));
  };
}

void add_run_options(CLI::App& cmd, RunOptions& cli) {
  session::RunOptions& o = cli.session;
  controller::ControlOptions& c = o.control;
  cmd.add_option("--rig", o.rig_file,
                 "Rig description file: which rig ([rig] backend) and its model")
      ->capture_default_str();
  cmd.add_option("--calib", o.calibration_file,
                 "Calibration-coefficient file (docs/file_formats.md#calibration), 'none' for none")
      ->capture_default_str();
  cmd.add_option("--freq", c.frequency_hz, "Operation frequency [Hz] (published program: 50)")
      ->check(in_range(0.1, 10000.0))
      ->capture_default_str();
  cmd.add_option("--zero", cli.zero,
                 "Zero position X,Y,Z [mm from the middle of travel]: the axes move there "
                 "first; abs() targets and logged positions are relative to it")
      ->delimiter(',')
      ->expected(3);
  cmd.add_option("--gains", o.gains_file, "Force-controller gains file (TOML; default: published)");
  cmd.add_option("--filter", cli.filter, "Force smoothing per period: mean, median or lowpass")
      ->check(CLI::IsMember({"mean", "median", "lowpass"}))
      ->capture_default_str();
  cmd.add_option("--samples", c.samples, "Use the last N samples of each period (0: all)")
      ->capture_default_str();
  cmd.add_flag("--across-periods", c.smoothing_across_periods,
               "The --samples window spans period boundaries: the newest N samples (the same N ms "
               "at any rate) instead of the period's own (one per period at 1 kHz)");
  cmd.add_option("--cutoff", c.cutoff_hz, "Low-pass cut-off [Hz]")
      ->check(positive_number())
      ->capture_default_str();
  cmd.add_flag(
      "--no-velocity-correction", cli.no_correction,
      "Send the intended velocities uncorrected (docs/control_laws.md#velocity-correction)");
  cmd.add_option("--force-limit", c.force_limit_mn,
                 "|F| above this stops all axes [mN]; force references must stay inside it")
      ->check(positive_number())
      ->capture_default_str();
  cmd.add_flag("--trigger-with-motion", c.trigger_with_motion,
               "Start the camera trigger after the first motion command of each pattern, "
               "so the published ~32 ms trigger-to-motion lag disappears");
  cmd.add_option("--following-error-limit", c.following_error_limit_mm,
                 "Stop all axes when an axis' following error (profile - actual) exceeds "
                 "this [mm] (0: never)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd.add_option("--max-missed-deadlines", c.max_missed_deadlines,
                 "Stop all axes after this many control periods missed in a row "
                 "(real-time rigs; 0: never)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd.add_flag("--published-formula", c.published_formula,
               "Position formulas by the published law v = (f(t+T) - f(t))/T (a distance a "
               "period misses is never made up; v_ref uncorrected where the correction has no "
               "root) instead of tracking the absolute trajectory x0 + f(t) - f(0)");
  cmd.add_option("--command-latency", c.command_latency_s,
                 "How late a command acts on the card [s], as identified (the rig's "
                 "[command_path] latency_s, e.g. from 'fit rig'): position tracking plans from "
                 "where the profile will be then, so it does not ring (0: commands act at once)")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  cmd.add_option("--sensor-lag", c.sensor_lag_s,
                 "How late the force signal is before the DAQ samples it [s], e.g. the bridge "
                 "amplifier's low-pass: 1/(2*pi*f_c) for one pole at f_c (the rig's [sensor.z] "
                 "amplifier): the braking curve's lead makes it up (0: none)")
      ->check(in_range(0.0, 1.0))
      ->capture_default_str();
  cmd.add_option("--max-tracking-error", c.max_tracking_error_mm,
                 "Stop all axes when an axis' position deviates from its ideal trajectory by "
                 "more than this [mm] (0: never)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd.add_flag(
      "--published-pid", o.published_pid,
      "Use the literal period-bound force law of docs/control_laws.md#force-pid instead of the "
      "rate-independent form");
}

}  // namespace ipamacs::app
