#include "experiments/benchmark/robustness_summary.h"

#include <map>
#include <sstream>

#include "core/options.h"
#include "core/status.h"
#include "experiments/benchmark/summary_files.h"

namespace demogym {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace benchmark_files;  // NOLINT: the benchmark's own file helpers

namespace {

// The mean over the axes of the mean success rate over each axis's steps.
double AxesScore(const json& axes) {
  double sum = 0;
  for (const json& a : axes) {
    double steps = 0;
    for (const json& step : a.at("steps")) steps += step.at("success_rate").get<double>();
    sum += steps / static_cast<double>(a.at("steps").size());
  }
  return sum / static_cast<double>(axes.size());
}

json ReadRobustness(const fs::path& path, const BenchmarkTask& task, const std::string& what) {
  const json doc = ReadJson(path, what);
  if (!RobustnessMatches(doc, task)) {
    throw InvalidArgument(path.string() + " was made with other axes than the suite's task " +
                          task.name + " has; run the benchmark again with this --out to remake it");
  }
  return doc;
}

// "0.97 1.00 0.50" (a curve's values with two digits).
std::string Curve(const json& values) {
  std::string out;
  for (const json& v : values) out += (out.empty() ? "" : " ") + Fixed(v.get<double>(), 2);
  return out;
}

}  // namespace

json RobustnessSummary(const fs::path& out, const BenchmarkSuite& suite,
                       const BenchmarkSelection& sel, const BootstrapOptions& boot) {
  std::vector<std::string> robust_tasks;
  for (const std::string& t : sel.tasks) {
    if (RunsRobustness(sel, suite.Task(t))) robust_tasks.push_back(t);
  }
  if (robust_tasks.empty()) return nullptr;
  const int seeds = sel.seeds;
  const int count = static_cast<int>(robust_tasks.size());
  std::map<std::string, Eigen::MatrixXd> scores;  // learner -> (seeds, tasks)
  std::map<std::string, double> reference_sum;
  for (const std::string& l : sel.learners) scores[l] = Eigen::MatrixXd::Zero(seeds, count);
  json tasks = json::object();
  for (int ti = 0; ti < count; ++ti) {
    const BenchmarkTask& task = suite.Task(robust_tasks[ti]);
    const int b = task.robustness.budget_index;
    json order = json::array();
    for (const BenchmarkAxis& a : task.robustness.axes) order.push_back(a.name);

    const json ref = ReadRobustness(ReferenceRobustnessPath(out, task.name), task,
                                    "the reference rows on the axes");
    json reference = json::object();
    for (const char* who : {"teacher", "zero", "random"}) {
      const json& axes = ref.at("rows").at(who).at("axes");
      json per_axis = json::object();
      for (const json& a : axes) {
        json success = json::array();
        for (const json& step : a.at("steps")) success.push_back(step.at("success_rate"));
        per_axis[a.at("name").get<std::string>()] = {
            {"option", a.at("option")}, {"values", a.at("values")}, {"success", success}};
      }
      const double score = AxesScore(axes);
      reference_sum[who] += score;
      reference[who] = {{"score", score}, {"axes", per_axis}};
    }

    json learners = json::object();
    for (const std::string& l : sel.learners) {
      std::vector<json> docs;
      json per_seed = json::array();
      for (int i = 0; i < seeds; ++i) {
        BenchmarkCell cell;
        cell.task = task.name;
        cell.learner = l;
        cell.budget_index = b;
        cell.budget = task.budgets.at(b);
        cell.seed_index = i;
        cell.seed = static_cast<uint64_t>(i) * suite.seed_stride;
        docs.push_back(ReadRobustness(RobustnessPath(out, cell), task, "the cell's axes"));
        const double score = AxesScore(docs.back().at("axes"));
        scores[l](i, ti) = score;
        per_seed.push_back(score);
      }
      json per_axis = json::object();
      for (size_t k = 0; k < task.robustness.axes.size(); ++k) {
        const BenchmarkAxis& axis = task.robustness.axes[k];
        json success_mean = json::array();
        double steps_sum = 0;
        for (size_t v = 0; v < axis.values.size(); ++v) {
          double sum = 0;
          for (const json& d : docs) {
            sum += d.at("axes").at(k).at("steps").at(v).at("success_rate").get<double>();
          }
          success_mean.push_back(sum / seeds);
          steps_sum += sum / seeds;
        }
        per_axis[axis.name] = {{"option", axis.option},
                               {"values", axis.values},
                               {"success_mean", success_mean},
                               {"score", steps_sum / static_cast<double>(axis.values.size())}};
      }
      const Estimate e = AggregateEstimate(scores[l].col(ti), Aggregate::kMean, boot);
      learners[l] = {{"score", e.point},
                     {"score_ci", IntervalJson(e.ci)},
                     {"per_seed", per_seed},
                     {"axes", per_axis}};
    }
    tasks[task.name] = {{"budget_index", b},
                        {"budget", task.budgets.at(b)},
                        {"protocol", task.robustness.protocol},
                        {"axes_order", order},
                        {"learners", learners},
                        {"reference", reference}};
  }
  json across = json::object();
  for (const std::string& l : sel.learners) {
    const Estimate e = AggregateEstimate(scores[l], Aggregate::kMean, boot);
    across[l] = {{"score", e.point}, {"score_ci", IntervalJson(e.ci)}};
  }
  json across_reference = json::object();
  for (const auto& [who, sum] : reference_sum) across_reference[who] = sum / count;
  return {
      {"definition", "score = mean over the axes of the mean success rate over the axis's steps"},
      {"tasks_order", robust_tasks},
      {"tasks", tasks},
      {"across_tasks", across},
      {"across_tasks_reference", across_reference}};
}

std::string RobustnessMarkdown(const json& r, const std::vector<std::string>& learners) {
  std::ostringstream md;
  md << "\n## Robustness (score = mean over the axes of the mean success rate over the "
        "axis's steps; bootstrap 95 % over seeds)\n\n| task | budget | protocol |";
  for (const std::string& l : learners) md << " " << l << " |";
  md << " teacher | zero action | uniform random |\n| --- | --- | ---";
  for (size_t i = 0; i < learners.size() + 3; ++i) md << " | ---";
  md << " |\n";
  for (const json& name : r["tasks_order"]) {
    const json& t = r["tasks"][name.get<std::string>()];
    md << "| " << name.get<std::string>() << " | " << t["budget"] << " | "
       << t["protocol"].get<std::string>();
    for (const std::string& l : learners) {
      const json& x = t["learners"][l];
      md << " | " << WithCi({{"point", x["score"]}, {"ci", x["score_ci"]}});
    }
    for (const char* who : {"teacher", "zero", "random"}) {
      md << " | " << Fixed(t["reference"][who]["score"], 2);
    }
    md << " |\n";
  }
  md << "| across tasks (mean) | | |";
  for (const std::string& l : learners) {
    const json& x = r["across_tasks"][l];
    md << " " << WithCi({{"point", x["score"]}, {"ci", x["score_ci"]}}) << " |";
  }
  for (const char* who : {"teacher", "zero", "random"}) {
    md << " " << Fixed(r["across_tasks_reference"][who], 2) << " |";
  }
  md << "\n\n### Robustness per axis (success rate per step, mean over seeds)\n\n"
     << "| task | axis | option: steps | teacher |";
  for (const std::string& l : learners) md << " " << l << " |";
  md << "\n| --- | --- | --- | ---";
  for (size_t i = 0; i < learners.size(); ++i) md << " | ---";
  md << " |\n";
  for (const json& name : r["tasks_order"]) {
    const json& t = r["tasks"][name.get<std::string>()];
    for (const json& axis_name : t["axes_order"]) {
      const std::string axis = axis_name;
      const json& teacher = t["reference"]["teacher"]["axes"][axis];
      md << "| " << name.get<std::string>() << " | " << axis << " | "
         << teacher["option"].get<std::string>() << ": ";
      std::string values;
      for (const json& v : teacher["values"]) {
        values += (values.empty() ? "" : ", ") + FormatOptionValue(v.get<double>());
      }
      md << values << " | " << Curve(teacher["success"]);
      for (const std::string& l : learners) {
        md << " | " << Curve(t["learners"][l]["axes"][axis]["success_mean"]);
      }
      md << " |\n";
    }
  }
  return md.str();
}

}  // namespace demogym
