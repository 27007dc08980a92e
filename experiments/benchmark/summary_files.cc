#include "experiments/benchmark/summary_files.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <utility>

#include "core/status.h"

namespace demogym {
namespace benchmark_files {

namespace fs = std::filesystem;
using nlohmann::json;

json ReadJson(const fs::path& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) {
    throw InvalidArgument("the benchmark directory misses " + what + " " + path.string() +
                          " (run its cell, or merge every shard)");
  }
  const json doc = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) throw InvalidArgument(path.string() + " is not valid JSON");
  return doc;
}

fs::path RunPath(const fs::path& out, const BenchmarkCell& cell) {
  return out / "runs" / cell.Path() / "run.json";
}

fs::path ReferencePath(const fs::path& out, const std::string& task) {
  return out / "reference" / (task + ".json");
}

fs::path RobustnessPath(const fs::path& out, const BenchmarkCell& cell) {
  return out / "runs" / cell.Path() / "robustness.json";
}

fs::path ReferenceRobustnessPath(const fs::path& out, const std::string& task) {
  return out / "reference" / (task + ".robustness.json");
}

bool CellRunsRobustness(const BenchmarkSuite& suite, const BenchmarkSelection& sel,
                        const BenchmarkCell& cell) {
  const BenchmarkTask& task = suite.Task(cell.task);
  return RunsRobustness(sel, task) && cell.budget_index == task.robustness.budget_index;
}

// The manifest without the robustness fields: two runs equal in this are the
// same cells, so axes may be added to (or changed in) an existing OUT.
json WithoutRobustness(json manifest) {
  if (manifest.contains("suite") && manifest["suite"].contains("tasks")) {
    for (json& t : manifest["suite"]["tasks"]) t.erase("robustness");
  }
  if (manifest.contains("selection")) manifest["selection"].erase("robustness");
  return manifest;
}

json WithoutLearnerParameters(json manifest) {
  manifest = WithoutRobustness(std::move(manifest));
  if (!manifest.contains("suite")) return manifest;
  json& suite = manifest["suite"];
  if (suite.contains("learners") && suite["learners"].is_array()) {
    for (json& l : suite["learners"]) {
      if (l.is_object()) l = {{"name", l.value("name", "")}, {"kind", l.value("kind", "")}};
    }
  }
  if (suite.contains("tasks") && suite["tasks"].is_array()) {
    for (json& t : suite["tasks"]) t.erase("learners");
  }
  // caps on the recipes in quick runs, checked per cell as the recipes are
  if (suite.contains("quick") && suite["quick"].is_object()) suite["quick"].erase("learner_caps");
  return manifest;
}

bool AddsTasks(const json& existing, const json& manifest) {
  json before = WithoutLearnerParameters(existing), after = WithoutLearnerParameters(manifest);
  if (!before.contains("suite") || !after.contains("suite") || !before.contains("selection") ||
      !after.contains("selection") || !before["suite"]["tasks"].is_array() ||
      !after["suite"]["tasks"].is_array()) {
    return false;
  }
  std::set<std::string> earlier;
  for (const json& t : before["suite"]["tasks"]) earlier.insert(t.value("name", ""));
  json kept_tasks = json::array();
  for (const json& t : after["suite"]["tasks"]) {
    if (earlier.count(t.value("name", "")) > 0) kept_tasks.push_back(t);
  }
  if (kept_tasks.size() == after["suite"]["tasks"].size()) return false;  // nothing added
  after["suite"]["tasks"] = kept_tasks;
  json kept_selection = json::array();
  for (const json& name : after["selection"].value("tasks", json::array())) {
    if (earlier.count(name.get<std::string>()) > 0) kept_selection.push_back(name);
  }
  after["selection"]["tasks"] = kept_selection;
  for (json* m : {&before, &after}) {
    (*m)["suite"].erase("version");
    (*m)["suite"].erase("description");
  }
  return before == after;
}

bool StaleCell(const BenchmarkSuite& suite, const BenchmarkCell& cell, const json& run,
               bool quick) {
  const BenchmarkLearner& learner = suite.Learner(cell.learner);
  return run.value("learner_kind", "") != learner.kind ||
         run.value("parameters", json()) !=
             suite.CellParameters(learner, suite.Task(cell.task), quick);
}

json IntervalJson(const Interval& i) { return json::array({i.low, i.high}); }
json EstimateJson(const Estimate& e) { return {{"point", e.point}, {"ci", IntervalJson(e.ci)}}; }

json Manifest(const BenchmarkSuite& suite, const BenchmarkSelection& selection) {
  return {{"format", "demogym-benchmark"},
          {"suite", suite.document},
          {"selection", SelectionToJson(selection)}};
}

BootstrapOptions Bootstrap(const BenchmarkSuite& suite, int runs, int reps) {
  BootstrapOptions o;
  o.reps = reps;
  o.seed = suite.bootstrap_seed;
  // the expanded percentile needs two runs per task; one seed: the plain one
  o.method = runs >= 2 ? IntervalMethod::kExpandedPercentile : IntervalMethod::kPercentile;
  return o;
}

double Rate(const json& evaluation) { return evaluation.at("success_rate").get<double>(); }

// (learner - zero) / (teacher - zero); NaN where teacher == zero.
double Normalised(double rate, double zero, double teacher) {
  return teacher > zero ? (rate - zero) / (teacher - zero) : std::nan("");
}

json NumberOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

std::string Fixed(double x, int digits) {
  if (!std::isfinite(x)) return "–";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, x);
  return buffer;
}

std::string WithCi(const json& estimate, int digits) {
  if (estimate.is_null()) return "–";
  return Fixed(estimate["point"].get<double>(), digits) + " [" +
         Fixed(estimate["ci"][0].get<double>(), digits) + ", " +
         Fixed(estimate["ci"][1].get<double>(), digits) + "]";
}

}  // namespace benchmark_files
}  // namespace demogym
