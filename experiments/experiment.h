// One experiment of docs/design.md §8 (and the issues' additions): a record
// with its name, kind, source, the steps it runs, the source's numbers and
// the target, and the pipeline that runs it against a server. Three kinds:
//   imitation       collect demonstrations -> train by behavioural cloning ->
//                   evaluate (experiments/imitation.h)
//   identification  collect identification data -> fit the seed's models ->
//                   validate them (experiments/identification.h)
//   dagger          BC, then rounds of the pupil in the loop labelled by the
//                   teacher, aggregate, retrain -> evaluate the round kept
//                   by validation (experiments/dagger.h)
// The built-in experiments are registered one line each in
// experiments/register_experiments.cc, each defined in its own file.
#ifndef DEMOGYM_EXPERIMENTS_EXPERIMENT_H_
#define DEMOGYM_EXPERIMENTS_EXPERIMENT_H_

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"

namespace demogym {

enum class ExperimentKind { kImitation, kIdentification, kDagger };

// "imitation" | "identification" | "dagger".
const char* ExperimentKindName(ExperimentKind kind);

// What the command line changes in a run.
struct ExperimentRun {
  bool quick = false;  // identification: the tests' short version (shorter data, fewer epochs)
  int epochs = 0;      // > 0: the training epochs (imitation) or every model's (identification)
  uint64_t seed = 0;   // data episode k seeded seed + k (+ the experiment's offset); weights
  std::vector<std::string> protocols = {"grid36", "random:100,7"};  // imitation's evaluation
  bool progress = true;                                             // lines on stderr
};

struct Experiment;

// Runs `experiment` against `client`'s server, writes its files (results.json
// among them) to `out_dir`, which exists, and returns results.json's document.
using ExperimentPipeline =
    std::function<nlohmann::json(Client* client, const Experiment& experiment,
                                 const ExperimentRun& run, const std::string& out_dir)>;

struct Experiment {
  std::string name;  // `demogym experiment NAME`
  ExperimentKind kind = ExperimentKind::kImitation;
  std::string source;   // where it and its numbers come from: "source 001", "source 000 system, source 001 recipe"
  std::string summary;  // one line: the data, the models, the quantities
  std::vector<std::string> steps;  // what it runs, in order ("collect ...", "train ...", ...)
  std::string seed_result;         // the source's numbers ("" = none)
  std::string target_result;       // the target, e.g. ">= 30/36" ("" = the source's)
  ExperimentPipeline pipeline;
};

// A record with its name, kind, source and the source's and the issue's
// numbers set; the caller adds the summary, the steps and the pipeline.
Experiment NewExperiment(std::string name, ExperimentKind kind, std::string source,
                         std::string seed_result, std::string target_result);

// The `demogym experiment --list` line after the name: imitation and dagger "SUMMARY,
// SOURCE: SEED_RESULT[, target TARGET]", identification "SOURCE: SUMMARY".
std::string ListLine(const Experiment& experiment);

// Creates `out_dir` and runs the experiment's pipeline there; returns the
// results document (results.json), whose "kind" tells the pipeline.
nlohmann::json RunExperiment(Client* client, const Experiment& experiment, const ExperimentRun& run,
                             const std::string& out_dir);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_EXPERIMENT_H_
