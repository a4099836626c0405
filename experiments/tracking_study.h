#pragma once
// Tracking study (issue 14, docs/protocols.md#tracking): R² of the logged position against the
// ideal trajectory for the published sines and the sawtooth, per command rate, formula law
// (default absolute trajectory or --published-formula) and with/without velocity correction,
// on the simulated rig, with the targets checked.
//
// R² is docs/protocols.md#r2's: 1 − Σ(x − x_ideal)² / Σ(x − x̄)² over the logged rows of X, x_ideal
// = x₀ + f(t) − f(0) chained pattern by pattern (the sawtooth's nine 1 s ramps), evaluated at
// each row's logged time.
//
//   TrackingStudyOptions o;  o.rig_file = "data/rig/reference.toml";
//   TrackingStudyResult r = run_tracking_study(o);  std::puts(r.table().c_str());

#include <string>
#include <vector>

namespace ipamacs::experiments {

struct TrackingCase {
  /// sine1, sine2, sine3, sawtooth, sawtooth_abs (the sawtooth as absolute moves)
  std::string name;
  double rate_hz = 50;
  bool published = false;  ///< --published-formula
  bool correction = true;
  double r2 = 0;
  /// R² of the profile (commanded) position at each reading against the same ideal: the law's
  /// own tracking, without the card servo's following error (which the host cannot command).
  double r2_profile = 0;
  /// RMS of profile − encoder at the readings [mm]: the servo's following error.
  double following_rms_mm = 0;
  long uncorrectable = 0;   ///< periods without an exact correction
  double amplitude_mm = 0;  ///< (max − min)/2 of X from 1 s to 1 s before the end (sines)
};

struct TrackingStudyOptions {
  std::string rig_file;
  std::string calibration_file;   ///< docs/file_formats.md#calibration (the rig's force channels
                                  ///< need one)
  double acceleration_mm_s2 = 0;  ///< > 0: overrides [stage] acceleration_mm_s2
  std::vector<std::string> cases{"sine1", "sine2", "sine3", "sawtooth"};
  std::vector<double> rates_hz{50, 200, 1000};
  unsigned threads = 0;  ///< runs in parallel (0: hardware concurrency)
};

struct TrackingStudyResult {
  std::vector<TrackingCase> cases;
  /// The table, one line per case and rate with the four law/correction columns.
  std::string table() const;
  /// The targets that apply at the reference acceleration (200 mm/s², acceleration
  /// 0), each line "met"/"NOT met" with the numbers. With a slow card profile (acceleration
  /// > 0 [mm/s²]) the slow-profile targets instead, per sine case: the default law (with and
  /// without correction) at least as good as the published law without correction, the
  /// published law with correction at least as good as without, and the amplitude within 5 %
  /// of the formula's, printed with the bound a·P²/32 that no periodic motion of period P
  /// with |x''| ≤ a can exceed (of the profile: the encoder adds the servo's response).
  std::string verdict(double acceleration_mm_s2 = 0) const;
  const TrackingCase* find(const std::string& name, double rate, bool published,
                           bool correction) const;
};

/// One run: the named case on the rig file (acceleration overridden when > 0).
TrackingCase run_tracking_case(const std::string& rig_file, const std::string& calibration_file,
                               double acceleration_mm_s2, const std::string& name, double rate_hz,
                               bool published, bool correction);

TrackingStudyResult run_tracking_study(const TrackingStudyOptions& options);

}  // namespace ipamacs::experiments
