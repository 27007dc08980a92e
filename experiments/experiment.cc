#include "experiments/experiment.h"

#include <filesystem>
#include <utility>

#include "core/status.h"

namespace demogym {

const char* ExperimentKindName(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kImitation:
      return "imitation";
    case ExperimentKind::kIdentification:
      return "identification";
    case ExperimentKind::kDagger:
      break;
  }
  return "dagger";
}

std::string ListLine(const Experiment& e) {
  if (e.kind == ExperimentKind::kIdentification) return e.source + ": " + e.summary;
  return e.summary + ", " + e.source + ": " + (e.seed_result.empty() ? "-" : e.seed_result) +
         (e.target_result.empty() ? "" : ", target " + e.target_result);
}

nlohmann::json RunExperiment(Client* client, const Experiment& experiment, const ExperimentRun& run,
                             const std::string& out_dir) {
  if (!experiment.pipeline) throw Internal("experiment '" + experiment.name + "' has no pipeline");
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw InvalidArgument("cannot create " + out_dir + ": " + ec.message());
  return experiment.pipeline(client, experiment, run, out_dir);
}

Experiment NewExperiment(std::string name, ExperimentKind kind, std::string source,
                         std::string seed_result, std::string target_result) {
  Experiment e;
  e.name = std::move(name);
  e.kind = kind;
  e.source = std::move(source);
  e.seed_result = std::move(seed_result);
  e.target_result = std::move(target_result);
  return e;
}

}  // namespace demogym
