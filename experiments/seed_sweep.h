// An experiment over K seeds (docs/design.md §8, "Reporting success"): a
// success rate from one run is one draw, so `demogym experiment NAME --seeds
// K` runs the whole pipeline K times, collection and training seeds varied
// (ExperimentRun.seed s = S + i kSeedStride, i = 0..K-1; the evaluation
// protocols' seeds stay fixed), each in OUT/seed_<s>/, and summarises every
// protocol's successes over the seeds:
//   median, min-max and interquartile mean (core/statistics.h: IQM =
//   scipy.stats.trim_mean(x, 0.25)) of the per-seed successes, and the
//   Wilson 95 % interval of the pooled episodes (sum of successes over sum
//   of episodes).
// Any experiment whose results "row" holds the protocols as "k/n" fractions
// can be swept (imitation, dagger); identification experiments cannot.
#ifndef DEMOGYM_EXPERIMENTS_SEED_SWEEP_H_
#define DEMOGYM_EXPERIMENTS_SEED_SWEEP_H_

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "core/statistics.h"
#include "experiments/experiment.h"

namespace demogym {

// The step between a sweep's seeds. A run seeds demonstration k with s + k
// and restart r's weights with s + r, so consecutive seeds s, s + 1 would
// share all but one demonstration and all but one initial weights (the runs
// would not be independent draws); s = S + i * 1000 keeps them apart for
// up to 1000 demonstrations, and below the evaluation seeds (10^6 + k) for
// S + 1000 K < 999000.
constexpr uint64_t kSeedStride = 1000;

// A success count "k/n": 0 <= k <= n, n >= 1.
struct SuccessFraction {
  int successes = 0;
  int episodes = 0;
};

// Parses "k/n" (digits only, no spaces or signs); InvalidArgument naming the
// text otherwise.
SuccessFraction ParseSuccessFraction(const std::string& text);

// One protocol's successes over the seeds.
struct ProtocolSummary {
  std::string protocol;
  std::vector<SuccessFraction> per_seed;
  double median = 0;  // of the per-seed successes
  double min = 0;
  double max = 0;
  double iqm = 0;
  int pooled_successes = 0;  // sum over the seeds
  int pooled_episodes = 0;
  Interval wilson95;  // of pooled_successes / pooled_episodes
};

// Summarises `protocols` over `rows` (one results "row" per seed, each with
// every protocol as a "k/n" string); InvalidArgument for no rows, or a row
// without a protocol or with a malformed fraction (naming the row's index).
std::vector<ProtocolSummary> SummariseSeeds(const std::vector<nlohmann::json>& rows,
                                            const std::vector<std::string>& protocols);

// {"successes": [k...], "episodes": [n...], "median", "min", "max", "iqm",
//  "pooled": "K/N", "wilson95": [low, high]}.
nlohmann::json SummaryToJson(const ProtocolSummary& summary);

// The text summary line: "PROTOCOL: median M [MIN–MAX], IQM X, Wilson 95 %
// [A, B] over K seeds (pooled K/N)".
std::string SummaryLine(const ProtocolSummary& summary);

// One seed's run of a sweep.
struct SeedRun {
  uint64_t seed = 0;
  std::string out_dir;  // OUT/seed_<seed>
  double seconds = 0;   // the pipeline's wall time
  nlohmann::json results;
};

// The table: one line per seed (its protocols' fractions, final MSE, train
// seconds per restart when the row has them, the wall seconds), then one
// SummaryLine per protocol.
std::string FormatSeedTable(const std::vector<SeedRun>& runs,
                            const std::vector<ProtocolSummary>& summaries);

// The sweep's document (OUT/summary.json and --json): "experiment", "kind",
// "seeds", "protocols", "runs": [{"seed", "out", "seconds", "row"}...],
// "summary": {PROTOCOL: SummaryToJson...}, "seconds" (the total), "out".
nlohmann::json SweepToJson(const Experiment& experiment, const std::vector<SeedRun>& runs,
                           const std::vector<ProtocolSummary>& summaries,
                           const std::string& out_dir);

// A finished sweep: its runs, their summaries and SweepToJson's document.
struct SeedSweep {
  std::vector<SeedRun> runs;
  std::vector<ProtocolSummary> summaries;
  nlohmann::json document;
};

// Runs `experiment` for seeds s = run.seed + i kSeedStride, i < `seeds`, in
// OUT/seed_<s>/ (calling `on_seed` after each), writes OUT/summary.json and
// returns the sweep. InvalidArgument for seeds < 1, an identification
// experiment (its rows are model errors, not success counts) or, right after
// the first seed, a row without run.protocols' fractions.
SeedSweep RunSeedSweep(Client* client, const Experiment& experiment, const ExperimentRun& run,
                       int seeds, const std::string& out_dir,
                       const std::function<void(const SeedRun&)>& on_seed = nullptr);

// The part file every seed's run writes beside its results.json:
// OUT/seed_<s>/seed_run.json = {"experiment", "seeds", "seed_index", "seed",
// "out", "seconds"}.
constexpr char kSeedRunFile[] = "seed_run.json";

// Seed `index` (0 <= index < seeds) of the sweep alone (`demogym experiment
// NAME --seeds K --seed-index I`, one Slurm array task): run i's pipeline at
// s = run.seed + i kSeedStride in OUT/seed_<s>/ with its part file, exactly
// as RunSeedSweep runs it. InvalidArgument as RunSeedSweep, or for an index
// out of range.
SeedRun RunSweepSeed(Client* client, const Experiment& experiment, const ExperimentRun& run,
                     int index, int seeds, const std::string& out_dir);

// The sweep from its parts (`demogym merge --experiments --out OUT PART...`,
// each PART a seed_<s> directory with seed_run.json and results.json): the
// runs in seed order, summarised over `protocols`, SweepToJson's document
// written to OUT/summary.json (as RunSeedSweep writes it). InvalidArgument
// when the parts disagree on the experiment or K, overlap (an index twice)
// or miss a seed (naming its index).
SeedSweep SummariseSeedParts(const std::vector<std::string>& part_dirs,
                             const std::vector<std::string>& protocols, const std::string& out_dir);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_SEED_SWEEP_H_
