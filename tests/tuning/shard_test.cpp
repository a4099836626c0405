// Sharded sweeps (tuning/shard.h): the merge of every shard's partial result is bit-identical
// to the one-process run; the sweep's units add up to evaluate_gains(); the start points are
// the Halton points by hand; the merge refuses what is not one complete sweep.
#include "tuning/shard.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "model/rig_file.h"

namespace ipamacs::tuning {
namespace {

const std::string kSource = IPAMACS_SOURCE_DIR;

controller::CalibrationFile calibration() {
  return controller::load_calibration_file(kSource + "/data/calibration/reference.calib");
}

ForceStepProblem step_problem() {
  ForceStepProblem p = make_force_step_problem(kSource + "/data/rig/wedge.toml", calibration());
  p.noise = false;
  p.step_s = 2.0;
  p.approach_s = 2.0;
  return p;
}

// Every shard's partial result text, shard k of n run by `run`.
template <class Run>
std::vector<std::string> shard_texts(int n, const ForceStepProblem& p, TuneOptions o, Run run) {
  std::vector<std::string> texts;
  for (int k = 1; k <= n; ++k) {
    o.shard = Shard{k, n};
    texts.push_back(partial_result_text(run(o), p, "the options", "ipamacs tune ..."));
  }
  return texts;
}

std::vector<std::string> names(std::size_t n) {
  std::vector<std::string> out;
  for (std::size_t k = 1; k <= n; ++k) out.push_back("part" + std::to_string(k) + ".toml");
  return out;
}

TEST(Shard, ParsesKOfNAndOwnsRoundRobin) {
  const Shard s = parse_shard("2/3");
  EXPECT_EQ(s.k, 2);
  EXPECT_EQ(s.n, 3);
  EXPECT_FALSE(s.owns(0));
  EXPECT_TRUE(s.owns(1));
  EXPECT_TRUE(s.owns(4));
  EXPECT_EQ(s.text(), "2/3");
  for (const char* bad : {"0/3", "4/3", "3", "1/0", "a/b", "1/2x", "/2", "1/"}) {
    EXPECT_THROW(parse_shard(bad), std::invalid_argument) << bad;
  }
}

TEST(Shard, StartPointsAreThePublishedGainsThenHaltonPoints) {
  TuneOptions o;
  const controller::ForcePidGains s0 = start_gains(0, o);
  EXPECT_DOUBLE_EQ(s0.g, 0.3555);
  EXPECT_DOUBLE_EQ(s0.ti, 107);
  // Halton point 1 = (1/2, 1/3, 1/5) of the box log G ∈ [log 0.02, log 3], log Ti ∈
  // [log 2, log 5000], Td ∈ [0, 0.1]; point 2 = (1/4, 2/3, 2/5).
  const controller::ForcePidGains s1 = start_gains(1, o);
  EXPECT_NEAR(s1.g, std::sqrt(0.02 * 3.0), 1e-12);
  EXPECT_NEAR(s1.ti, 2.0 * std::cbrt(2500.0), 1e-9);
  EXPECT_NEAR(s1.td, 0.02, 1e-15);
  const controller::ForcePidGains s2 = start_gains(2, o);
  EXPECT_NEAR(s2.g, 0.02 * std::pow(150.0, 0.25), 1e-12);
  EXPECT_NEAR(s2.ti, 2.0 * std::pow(2500.0, 2.0 / 3.0), 1e-9);
  EXPECT_NEAR(s2.td, 0.04, 1e-15);
}

TEST(Shard, MultiStartShardsMergeToTheOneProcessResult) {
  const ForceStepProblem p = step_problem();
  TuneOptions o;
  o.seeds = 1;
  o.starts = 3;
  o.local_evaluations = 4;
  const TuneResult whole = tune(p, o);
  ASSERT_EQ(whole.starts.size(), 3u);
  const auto run = [&](const TuneOptions& s) { return tune(p, s); };
  // Shards in any order; shard 2 of 2 runs start 1 only.
  std::vector<std::string> texts = shard_texts(2, p, o, run);
  std::swap(texts[0], texts[1]);
  const MergedResult m = merge_partial_texts(texts, names(2));
  EXPECT_EQ(m.result.best.cost, whole.best.cost);  // bit for bit
  EXPECT_EQ(m.result.best.gains.g, whole.best.gains.g);
  EXPECT_EQ(m.result.best.gains.ti, whole.best.gains.ti);
  EXPECT_EQ(m.result.best.gains.td, whole.best.gains.td);
  EXPECT_EQ(m.result.evaluations, whole.evaluations);
  ASSERT_EQ(m.result.starts.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m.result.starts[i].index, i);
    EXPECT_EQ(m.result.starts[i].best.cost, whole.starts[i].best.cost);
  }
  EXPECT_EQ(gains_file_text(m.result, m.problem), gains_file_text(whole, p));
  // The best is the lowest cost over the starts.
  for (const StartResult& s : whole.starts) EXPECT_LE(whole.best.cost, s.best.cost);
  // A sequential search cannot be split.
  TuneOptions seq = o;
  seq.starts = 0;
  seq.shard = Shard{1, 2};
  EXPECT_THROW(tune(p, seq), std::invalid_argument);
}

TEST(Shard, SweepUnitsAddUpToTheEvaluationAndShardsMergeToIt) {
  ForceStepProblem p = step_problem();
  p.rig = model::parse_rig_params(
      model::protocol_overlay_text(kSource + "/data/rig/reference.toml", "wedge", "wedge",
                                   model::kWedgeEnvironmentToml),
      "overlay");
  TuneOptions o;
  o.seeds = 2;
  o.task.kind = TaskKind::kWedgeGrid;
  o.task.forces_mn = {1.0, 0.5};
  o.task.velocities_mm_s = {5.0};
  o.task.hold_s = 2.0;
  o.robust = parse_robust("worst");
  for (double k : {600.0, 1200.0}) {
    PlantVariant v{"k" + std::to_string(static_cast<int>(k)), "stiffness", p.rig};
    v.rig.environment.contact_stiffness_mn_per_mm = k;
    o.variants.push_back(v);
  }
  controller::ForcePidGains g;
  g.g = 0.5;
  g.ti = 60;
  EXPECT_EQ(sweep_units(o), 4u);
  const TuneResult whole = evaluate_sweep(p, g, o);
  // Known truth: the whole evaluation of the gains, run as one.
  const Evaluation direct = evaluate_gains(p, g, o);
  EXPECT_NEAR(whole.best.cost, direct.cost, 1e-12 * direct.cost);
  ASSERT_EQ(whole.best.variant_costs.size(), 2u);
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_NEAR(whole.best.variant_costs[v], direct.variant_costs[v], 1e-12 * direct.cost);
  }
  ASSERT_EQ(whole.best.task_runs.size(), 2u);
  EXPECT_NEAR(whole.best.task_runs[1].offset_pct, direct.task_runs[1].offset_pct, 1e-9);
  EXPECT_EQ(whole.best.task_runs[1].label, "0.5 mN, 5 mm/s");
  EXPECT_NEAR(whole.published.cost, evaluate_gains(p, {}, o).cost, 1e-12 * whole.published.cost);

  const auto run = [&](const TuneOptions& s) { return evaluate_sweep(p, g, s); };
  const MergedResult m = merge_partial_texts(shard_texts(3, p, o, run), names(3));
  EXPECT_TRUE(m.result.evaluated);
  EXPECT_EQ(m.result.best.cost, whole.best.cost);  // bit for bit
  EXPECT_EQ(m.result.published.cost, whole.published.cost);
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_EQ(m.result.best.variant_costs[v], whole.best.variant_costs[v]);
    EXPECT_EQ(m.result.published.variant_costs[v], whole.published.variant_costs[v]);
  }
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(m.result.best.task_runs[c].offset_pct, whole.best.task_runs[c].offset_pct);
    EXPECT_EQ(m.result.best.task_runs[c].label, whole.best.task_runs[c].label);
  }
  EXPECT_EQ(m.result.report(), [&] {
    TuneResult w = whole;  // the merge sums the shards' wall times
    w.wall_s = m.result.wall_s;
    return w.report();
  }());
  o.shard = Shard{1, 5};  // more shards than units
  EXPECT_THROW(evaluate_sweep(p, g, o), std::invalid_argument);
}

TEST(Shard, MergeRefusesWhatIsNotOneCompleteSweep) {
  const ForceStepProblem p = step_problem();
  TuneOptions o;
  o.seeds = 1;
  o.starts = 3;
  o.local_evaluations = 2;
  const auto run = [&](const TuneOptions& s) { return tune(p, s); };
  const std::vector<std::string> t = shard_texts(3, p, o, run);
  const auto message = [](const std::vector<std::string>& texts,
                          const std::vector<std::string>& sources) {
    try {
      merge_partial_texts(texts, sources);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(merged)");
  };
  EXPECT_EQ(message({t[0], t[2]}, {"a", "c"}),
            "tune --merge: shard 2/3 missing (2 of 3 files given)");
  EXPECT_EQ(message({t[0], t[1], t[0]}, {"a", "b", "a2"}), "a2: shard 1/3 given twice (also a)");
  std::string other = t[1];
  other.replace(other.find("the options"), 11, "other options");
  EXPECT_NE(message({t[0], other, t[2]}, {"a", "b", "c"}).find("b: a shard of another sweep"),
            std::string::npos);
  EXPECT_EQ(message({"[rig]\n", t[1], t[2]}, {"a", "b", "c"}),
            "a: not a partial result of `ipamacs tune --shard` (no [partial] table)");
  std::string v2 = t[0];
  v2.replace(v2.find("format = 1"), 10, "format = 2");
  EXPECT_NE(message({v2, t[1], t[2]}, {"a", "b", "c"}).find("a:"), std::string::npos);
  EXPECT_NE(message({v2, t[1], t[2]}, {"a", "b", "c"}).find("reads format 1"), std::string::npos);
  // A unit cut off the end of a file.
  std::string cut = t[1];
  cut.erase(cut.rfind("[[unit]]"));
  EXPECT_NE(message({t[0], cut, t[2]}, {"a", "b", "c"}).find("hold 2 of 3 units"),
            std::string::npos);
}

}  // namespace
}  // namespace ipamacs::tuning
