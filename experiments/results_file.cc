#include "experiments/results_file.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "core/files.h"

namespace demogym {
namespace {

using nlohmann::json;

bool IsPlainArray(const json& j) {
  for (const json& e : j) {
    if (e.is_structured()) return false;
  }
  return true;
}

// Appends `j` at nesting `depth` (one space per level).
void Format(const json& j, int depth, std::string* out) {
  const std::string inner(depth + 1, ' ');
  if (j.is_object() && !j.empty()) {
    *out += "{\n";
    bool first = true;
    for (const auto& [key, value] : j.items()) {
      *out += (first ? "" : ",\n") + inner + json(key).dump() + ": ";
      Format(value, depth + 1, out);
      first = false;
    }
    *out += "\n" + std::string(depth, ' ') + "}";
  } else if (j.is_array() && !j.empty() && !IsPlainArray(j)) {
    *out += "[\n";
    for (size_t i = 0; i < j.size(); ++i) {
      *out += (i == 0 ? "" : ",\n") + inner;
      Format(j[i], depth + 1, out);
    }
    *out += "\n" + std::string(depth, ' ') + "]";
  } else {
    *out += j.dump();
  }
}

}  // namespace

Dataset DatasetOfDemonstrations(std::string dataset_id, const DemonstrationJob& job,
                                Demonstrations demos, const json& provenance) {
  Dataset dataset;
  dataset.dataset_id = std::move(dataset_id);
  dataset.env_id = job.env_id;
  dataset.observation_space = demos.spec.observation_space;
  dataset.action_space = demos.spec.action_space;
  dataset.provenance = {{"env_id", job.env_id},
                        {"teacher", job.teacher_id},
                        {"episodes", job.episodes},
                        {"seed", job.seed},
                        {"init", job.init},
                        {"duration_s", job.duration_s},
                        {"env_options", OptionsToJson(job.options)},
                        {"max_episode_steps", demos.env_max_episode_steps},
                        {"dt", demos.spec.dt},
                        {"observation_names", demos.spec.observation_space.names},
                        {"action_names", demos.spec.action_space.names},
                        {"state_names", demos.spec.state_names}};
  dataset.provenance.update(provenance);
  dataset.episodes = std::move(demos.episodes);
  return dataset;
}

json ResultsHeader(const std::string& kind, const Experiment& experiment, const std::string& env_id,
                   const EnvSpec& env) {
  return {{"kind", kind},
          {"experiment", experiment.name},
          {"source", experiment.source},
          {"env_id", env_id},
          {"env",
           {{"dt", env.dt},
            {"state_names", env.state_names},
            {"observation_names", env.observation_space.names},
            {"action_names", env.action_space.names}}}};
}

json ResultsRow(const Experiment& experiment, const TrainingRow& r) {
  return {{"experiment", experiment.name},
          {"teacher", r.teacher},
          {"demos", r.demos},
          {"init", r.init},
          {"sensor_noise_deg", r.sensor_noise_deg},
          {"actuator_noise_power", r.actuator_noise_power},
          {"hidden", r.hidden},
          {"source", experiment.source},
          {"seed_result", experiment.seed_result},
          {"target_result", experiment.target_result},
          {"target", r.target},
          {"inputs", r.inputs},
          {"goal", r.goal},
          {"final_mse", r.final_mse},
          {"epochs", r.epochs},
          {"train_seconds", r.train_seconds},
          {"restarts", r.restarts},
          {"train_seconds_per_restart", r.train_seconds / r.restarts},
          {"samples", r.samples}};
}

json FiniteOrNull(const Eigen::Ref<const Eigen::VectorXd>& values) {
  json out = json::array();
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (std::isfinite(values(i))) {
      out.push_back(values(i));
    } else {
      out.push_back(nullptr);
    }
  }
  return out;
}

json RoundedRows(const double* data, int rows, int cols) {
  json out = json::array();
  char text[32];
  for (int r = 0; r < rows; ++r) {
    json row = json::array();
    for (int c = 0; c < cols; ++c) {
      std::snprintf(text, sizeof(text), "%.7g", data[r * cols + c]);
      row.push_back(std::strtod(text, nullptr));
    }
    out.push_back(std::move(row));
  }
  return out;
}

std::string FormatResults(const json& results) {
  std::string out;
  Format(results, 0, &out);
  return out;
}

void WriteResults(const std::string& path, const json& results) {
  WriteFileAtomically(path, FormatResults(results) + "\n", "results file");
}

}  // namespace demogym
