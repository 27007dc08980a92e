#include "experiments/benchmark/benchmark_markdown.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "core/statistics.h"
#include "experiments/benchmark/robustness_summary.h"
#include "experiments/benchmark/summary_files.h"

namespace demogym {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace benchmark_files;  // NOLINT: the benchmark's own file helpers

std::string BenchmarkMarkdown(const json& summary, const std::string& commit,
                              const std::string& command_line) {
  std::ostringstream md;
  const std::string primary = summary["primary_protocol"];
  md << "# Benchmark " << summary["suite"].get<std::string>() << " (version "
     << summary["suite_version"].get<std::string>() << ")\n\n"
     << "- commit: `" << commit << "`\n"
     << "- command: `" << command_line << "`\n"
     << "- seeds: " << summary["selection"]["seeds"]
     << ", bootstrap: " << summary["bootstrap"]["reps"] << " replicates, "
     << summary["bootstrap"]["method"].get<std::string>() << " 95 % intervals\n\n";

  md << "## Reference rows\n\n| task | protocol | teacher | zero action | uniform random |\n"
     << "| --- | --- | --- | --- | --- |\n";
  for (const json& task_name : summary["selection"]["tasks"]) {
    const std::string task = task_name;
    for (const auto& [protocol, row] : summary["reference"][task].items()) {
      md << "| " << task << " | " << protocol;
      for (const char* who : {"teacher", "zero", "random"}) {
        md << " | " << row[who]["successes"] << "/" << row[who]["episodes"];
      }
      md << " |\n";
    }
  }

  md << "\n## Cells (" << primary
     << ": mean success rate over seeds [bootstrap 95 %], IQM, pooled Wilson 95 %)\n\n"
     << "| task | learner | budget | labels used | " << primary
     << " mean | IQM | pooled | Wilson 95 % | normalised |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const json& c : summary["cells"]) {
    const json& p = c["protocols"][primary];
    int used = 0;
    for (const json& u : c["labels_used"]) used = std::max(used, u.get<int>());
    md << "| " << c["task"].get<std::string>() << " | " << c["learner"].get<std::string>() << " | "
       << c["budget"] << " | ≤ " << used << " | "
       << WithCi({{"point", p["mean"]}, {"ci", p["mean_ci"]}}) << " | " << Fixed(p["iqm"], 2)
       << " | " << p["pooled_successes"] << "/" << p["pooled_episodes"] << " | ["
       << Fixed(p["wilson95"][0], 2) << ", " << Fixed(p["wilson95"][1], 2) << "] | "
       << (p["normalised_mean"].is_null() ? std::string("–") : Fixed(p["normalised_mean"], 2))
       << " |\n";
  }

  md << "\n## Across tasks (" << primary << " success rate, stratified bootstrap 95 %)\n\n"
     << "| learner | budget index | IQM | mean | median | optimality gap |\n"
     << "| --- | --- | --- | --- | --- | --- |\n";
  for (const json& a : summary["aggregates"]) {
    if (a["score"] != "success_rate") continue;
    md << "| " << a["learner"].get<std::string>() << " | " << a["budget_index"] << " | "
       << WithCi(a["iqm"]) << " | " << WithCi(a["mean"]) << " | " << WithCi(a["median"]) << " | "
       << WithCi(a["optimality_gap"]) << " |\n";
  }

  std::set<int> budgets;
  std::vector<std::string> learners = summary["selection"]["learners"];
  for (const json& b : summary["selection"]["budget_indices"]) budgets.insert(b.get<int>());
  for (int b : budgets) {
    md << "\n## Probability of improvement, budget index " << b
       << " (row learner better than column)\n\n| |";
    for (const std::string& y : learners) md << " " << y << " |";
    md << "\n| ---";
    for (size_t i = 0; i < learners.size(); ++i) md << " | ---";
    md << " |\n";
    for (const std::string& x : learners) {
      md << "| " << x;
      for (const std::string& y : learners) {
        std::string text = "–";
        for (const json& p : summary["probability_of_improvement"]) {
          if (p["budget_index"] == b && p["x"] == x && p["y"] == y) text = WithCi(p);
        }
        md << " | " << text;
      }
      md << " |\n";
    }
  }
  if (summary.contains("robustness")) md << RobustnessMarkdown(summary["robustness"], learners);
  return md.str();
}

// The wall time per cell from the runs' timing.json files, per task and
// learner (not in summary.json: times differ from run to run).
std::string BenchmarkTimingMarkdown(const fs::path& out) {
  std::map<std::pair<std::string, std::string>, std::vector<double>> seconds, axes;
  std::error_code ec;
  for (const auto& entry : fs::recursive_directory_iterator(out / "runs", ec)) {
    if (entry.path().filename() != "timing.json") continue;
    // runs/TASK/LEARNER/bBUDGET/seed_S/timing.json
    const fs::path seed_dir = entry.path().parent_path();
    const fs::path learner_dir = seed_dir.parent_path().parent_path();
    const std::string learner = learner_dir.filename().string();
    const std::string task = learner_dir.parent_path().filename().string();
    std::ifstream in(entry.path());
    const json t = json::parse(in, nullptr, false);
    if (t.is_object() && t.contains("seconds")) {
      seconds[{task, learner}].push_back(t["seconds"].get<double>());
    }
    if (t.is_object() && t.contains("robustness_seconds")) {
      axes[{task, learner}].push_back(t["robustness_seconds"].get<double>());
    }
  }
  if (seconds.empty() && axes.empty()) return "";
  std::ostringstream md;
  double total = 0, axes_total = 0;
  md << "\n## Wall time per cell (this machine; not part of summary.json)\n\n"
     << "| task | learner | cells | mean s | max s | cells with axes | axes mean s |\n"
     << "| --- | --- | --- | --- | --- | --- | --- |\n";
  std::set<std::pair<std::string, std::string>> keys;
  for (const auto& [key, values] : seconds) keys.insert(key);
  for (const auto& [key, values] : axes) keys.insert(key);
  for (const auto& key : keys) {
    const std::vector<double>& v = seconds[key];
    const std::vector<double>& a = axes[key];
    double sum = 0, axes_sum = 0;
    for (double x : v) sum += x;
    for (double x : a) axes_sum += x;
    total += sum;
    axes_total += axes_sum;
    md << "| " << key.first << " | " << key.second << " | " << v.size() << " | "
       << (v.empty() ? "–" : Fixed(sum / v.size(), 1)) << " | "
       << (v.empty() ? "–" : Fixed(Max(v), 1)) << " | " << a.size() << " | "
       << (a.empty() ? "–" : Fixed(axes_sum / a.size(), 1)) << " |\n";
  }
  md << "\nTotal over the cells: " << Fixed(total, 0) << " s";
  if (axes_total > 0) md << ", their robustness axes " << Fixed(axes_total, 0) << " s";
  md << ".\n";
  return md.str();
}

}  // namespace demogym
