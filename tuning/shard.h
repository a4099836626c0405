#pragma once
// Sweeps beyond one machine (`ipamacs tune --shard K/N`, `ipamacs tune --merge FILES…`,
// docs/protocols.md#shards): the *independent* evaluations of a sweep are split over N
// processes by a fixed rule, each writes a partial result file, and the merge combines the
// files into exactly the result one process would have computed. A sequential search (the
// DIRECT-L global stage, a local polish) cannot be split and is refused.
//
// Two sweeps have independent units:
//   starts  the multi-start global stage (`tune --starts M`): unit i is the local search from
//           start point i (tuner.h); the merged best is the lowest cost over all starts, the
//           lower index on a tie, as in one process.
//   sweep   the evaluation of given gains (`tune --evaluate GAINS`) and of the published gains
//           over every plant variant × every cell of the task (the runs of the wedge grid: one
//           per force × velocity; a slide or a pattern: one; the step: one), all seeds each:
//           unit u = variant·cells + cell. A variant's cost is the mean over its cells of the
//           cells' costs (the mean over the seeds), the variants combine by --robust.
// Shard K/N owns the units u with u mod N = K − 1 (round robin, so a shard's share of a grid
// is spread over its forces and velocities). N may not exceed the number of units.
//
// Partial result file (TOML, format 1): [partial] what, shard = "K/N", units, fingerprint (the
// options that define the sweep: every shard of one sweep must have the same); [context] what
// the report and the gains file need; [published] the published gains' evaluation (starts);
// one [[unit]] per owned unit. Numbers are written to round-trip exactly, so a merge is
// bit-identical to the one-process run (tests/tuning/shard_test.cpp checks it).
//
// Merge errors (std::runtime_error, naming the file): a file that is not a format-1 partial
// result (file:line:column for TOML errors), shards of different sweeps (what, N, units or
// fingerprint differ), a shard given twice, a shard missing (all of them listed).
//
//   TuneOptions o = ...;  o.starts = 8;  o.shard = parse_shard("2/4");
//   TuneResult part = tune(problem, o);
//   write("part2.toml", partial_result_text(part, problem, fingerprint));
//   ...
//   MergedResult all = merge_partial_results({"part1.toml", …, "part4.toml"});
#include <cstddef>
#include <string>
#include <vector>

#include "tuning/tuner.h"

namespace ipamacs::tuning {

/// "K/N" with 1 ≤ K ≤ N ≤ 100000. Throws std::invalid_argument naming --shard.
Shard parse_shard(const std::string& spec);

/// The given gains and the published gains over every variant × cell of the task (the sweep
/// above), the units the shard of `options` owns. A TuneResult whose `best` is `gains`
/// (evaluated = true, evaluations = 0); with a partial shard only the owned units are set.
TuneResult evaluate_sweep(const ForceStepProblem& problem, const controller::ForcePidGains& gains,
                          const TuneOptions& options);

/// Number of units of the sweep: variants (1 without) × cells of the task.
std::size_t sweep_units(const TuneOptions& options);

/// The partial result file of a shard's result (starts: tune(); sweep: evaluate_sweep()).
/// `fingerprint` is the sweep's defining options, `command` the command line (comment).
std::string partial_result_text(const TuneResult& result, const ForceStepProblem& problem,
                                const std::string& fingerprint, const std::string& command);

struct MergedResult {
  TuneResult result;
  /// What gains_file_text needs of the problem (preload, reference, rate, PID form).
  ForceStepProblem problem;
  std::string fingerprint;
};

/// Reads and combines every shard's partial result (see the header for the errors).
MergedResult merge_partial_results(const std::vector<std::string>& paths);
/// The same from texts (`sources` name them in messages).
MergedResult merge_partial_texts(const std::vector<std::string>& texts,
                                 const std::vector<std::string>& sources);

}  // namespace ipamacs::tuning
