#include "session/run_report.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "controller/smoothing.h"
#include "core/number_format.h"

namespace ipamacs::session {
namespace {

// printf into a string (the summary's lines are printf formats, kept byte for byte).
__attribute__((format(printf, 2, 3))) void append(std::string& out, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if (static_cast<std::size_t>(n) < sizeof buf) {
    out.append(buf, static_cast<std::size_t>(n));
    return;
  }
  std::string big(static_cast<std::size_t>(n) + 1, '\0');
  va_start(ap, fmt);
  std::vsnprintf(big.data(), big.size(), fmt, ap);
  va_end(ap);
  big.resize(static_cast<std::size_t>(n));
  out += big;
}

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

char axis_letter(int axis) { return "XYZ"[std::clamp(axis, 0, 2)]; }

// Tracking error per axis and pattern (the worst named), and the late-period warning.
void append_tracking(std::string& out, const controller::RunSummary& s,
                     const controller::PatternFile& patterns) {
  if (s.worst_tracking >= 0) {
    const controller::TrackingError& w = s.tracking[static_cast<std::size_t>(s.worst_tracking)];
    const controller::Pattern& p = patterns.patterns[static_cast<std::size_t>(w.pattern)];
    append(out,
           "  tracking:  worst: pattern %d (%s:%d) %c axis, max %.3f µm at %.3f s, RMS %.3f µm\n",
           w.pattern + 1, patterns.source.c_str(), p.line, "XYZ"[w.axis], w.max_mm * 1e3,
           w.max_at_s, w.rms_mm * 1e3);
    constexpr std::size_t kListed = 30;
    for (std::size_t k = 0; k < s.tracking.size() && k < kListed; ++k) {
      const controller::TrackingError& t = s.tracking[k];
      append(out, "    pattern %d %c: RMS %.3f µm, max %.3f µm\n", t.pattern + 1, "XYZ"[t.axis],
             t.rms_mm * 1e3, t.max_mm * 1e3);
    }
    if (s.tracking.size() > kListed) {
      append(out, "    (%zu more axis-patterns not listed)\n", s.tracking.size() - kListed);
    }
  }
  if (!s.tracking_warning.empty()) append(out, "  WARNING:   %s\n", s.tracking_warning.c_str());
}

}  // namespace

std::string first_clip_text(const controller::RunSummary& s) {
  return std::string(1, axis_letter(s.first_limit_axis)) + " axis at its " + s.first_limit_what;
}

std::string run_note(const controller::RunSummary& s, int decimals) {
  if (s.aborted) return "aborted at " + fixed(s.duration_s, decimals) + " s: " + s.stop_reason;
  if (s.limit_events > 0) {
    return std::to_string(s.limit_events) + " clip(s), first at " +
           fixed(s.first_limit_s, decimals) + " s: " + first_clip_text(s);
  }
  return "";
}

std::string format_run_start(const RunSession& session) {
  const controller::ControlOptions& c = session.control();
  std::string axes_text;
  for (int a = 0; a < 3; ++a) {
    bool force = false;
    for (const controller::Pattern& p : session.patterns().patterns) {
      force = force || p.axes[a].kind == controller::ModeKind::kForce;
    }
    if (!force) continue;
    const controller::ForcePidGains& g = c.gains[a];
    std::string extra;
    if (g.anti_windup) extra += ", anti-windup";
    if (g.schedule_factor > 1.0) {
      extra +=
          core::format(", schedule ×%.4g within %.4g mN", g.schedule_factor, g.schedule_band_mn);
    }
    if (g.setpoint_weight != 1.0 || g.derivative_on_measurement) {
      extra += core::format(", 2-DOF b %.4g%s", g.setpoint_weight,
                            g.derivative_on_measurement ? " (D on the measurement)" : "");
    }
    if (g.braking_curve) {
      extra += core::format(", braking curve to %.4g x |F_ref| beyond %.4g x |F_ref|",
                            1 + g.braking_margin, g.braking_band);
    }
    if (g.integral_band > 0.0) {
      extra += core::format(", integral within %.4g x |F_ref|", g.integral_band);
    }
    if (g.surface_feedforward) {
      extra += core::format(", surface feedforward ×%.4g over %.4g s", g.feedforward_gain,
                            g.feedforward_window_s);
    }
    axes_text += core::format(
        "%s%c: G %.6g, Ti %.6g reference periods of 20 ms (%.4g s), Td %.6g s%s",
        axes_text.empty() ? "" : "; ", "XYZ"[a], g.g, g.ti, g.ti * 0.02, g.td, extra.c_str());
  }
  const bool published = c.pid_form == controller::PidForm::kPublished;
  std::string out = "controller: force PID ";
  out +=
      axes_text.empty()
          ? std::string("not used (no F() pattern)")
          : std::string(published ? "(published form) on " : "(rate-independent) on ") + axes_text;
  std::string filter =
      core::format("%s of %zu samples", controller::smoothing_kind_name(c.smoothing), c.samples);
  if (c.smoothing == controller::SmoothingKind::kLowPass) {
    filter += core::format(" (cut-off %.4g Hz)", c.cutoff_hz);
  }
  if (c.smoothing_across_periods && c.samples > 0) filter += " across periods";
  out += "; smoothing " + filter + "; velocity correction " +
         (c.velocity_correction ? "on" : "off") + "; position formulas: " +
         (c.published_formula ? "published increments" : "absolute trajectory") + "\n";
  return out;
}

std::string format_run_summary(const RunSession& session, const SessionResult& r) {
  const RunOptions& o = session.options();
  const controller::ControlOptions& c = session.control();
  const controller::PatternFile& patterns = session.patterns();
  const controller::RunSummary& s = r.summary;
  std::string out;
  append(out,
         "run: %s on the %s at %g Hz (%s, %zu samples, velocity correction %s, formulas: %s)\n",
         o.patterns_file.c_str(), r.backend_name.c_str(), c.frequency_hz,
         controller::smoothing_kind_name(c.smoothing), c.samples,
         c.velocity_correction ? "on" : "off", s.formula_law.c_str());
  append(out, "  patterns:  %d of %zu run, %ld periods, %.3f s\n", s.patterns_run,
         patterns.patterns.size(), s.periods, s.duration_s);
  append(out, "  log:       %ld rows -> %s%s\n", r.log_rows, o.log_file.c_str(),
         s.log_failed ? " (INCOMPLETE: the log lost rows, see below)" : "");
  append(out, "  forces:    lateral %.3f … %.3f mN, normal %.3f … %.3f mN\n", s.force_min_mn[0],
         s.force_max_mn[0], s.force_min_mn[1], s.force_max_mn[1]);
  append(out,
         "  events:    %ld limit clips, %ld periods without exact velocity correction, "
         "%ld camera frames, %ld overruns\n",
         s.limit_events, s.uncorrectable, s.trigger_edges, s.overruns);
  if (s.first_limit_axis >= 0) {
    append(out, "  limits:    first clip at %.3f s: %s\n", s.first_limit_s,
           first_clip_text(s).c_str());
  }
  append_tracking(out, s, patterns);
  if (r.real_time) {
    append(out, "  timing:    %s; %s\n", s.latency.text().c_str(), r.realtime_text.c_str());
  } else {
    append(out, "  speed:     %.3f s in %.3f s wall (%.0fx real time)\n", s.duration_s, r.wall_s,
           s.duration_s / r.wall_s);
  }
  return out;
}

std::string format_run_stop(const SessionResult& r) {
  const controller::RunSummary& s = r.summary;
  std::string out;
  if (!s.stop_failures.empty()) {
    append(out, "  STOP FAILURES: %s (check the stages!)\n", s.stop_failures.c_str());
    append(out, "  stopped:   %s; the stop did NOT reach every axis (above), log %s\n",
           s.aborted ? s.stop_reason.c_str() : "at the end of the run",
           s.log_failed ? "complete only up to the failed write" : "complete up to the stop");
  } else if (s.aborted) {
    append(out, "  stopped:   %s; all axes halted, log %s\n", s.stop_reason.c_str(),
           s.log_failed ? "complete up to the last row written before the failure"
                        : "complete up to the stop");
  }
  return out;
}

std::string run_stop_message(const SessionResult& r) {
  const controller::RunSummary& s = r.summary;
  if (!s.stop_failures.empty()) {
    return "run stopped: " + (s.aborted ? s.stop_reason : std::string("stop failed")) +
           "; some axes may still move: check the stages";
  }
  if (s.aborted) return "run stopped: " + s.stop_reason;
  return "";
}

}  // namespace ipamacs::session
