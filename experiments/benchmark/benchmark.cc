#include "experiments/benchmark/benchmark.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "core/files.h"
#include "core/statistics.h"
#include "core/status.h"
#include "experiments/benchmark/benchmark_markdown.h"
#include "experiments/benchmark/builtin_suites.h"
#include "experiments/benchmark/robustness_summary.h"
#include "experiments/benchmark/summary_files.h"
#include "experiments/results_file.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr char kManifest[] = "benchmark.json";
using namespace benchmark_files;  // NOLINT: the benchmark's own file helpers

}  // namespace

BenchmarkSelection ResolveSelection(const BenchmarkSuite& suite, BenchmarkSelection s) {
  if (s.tasks.empty()) {
    for (const BenchmarkTask& t : suite.tasks) s.tasks.push_back(t.name);
  }
  if (s.learners.empty()) {
    for (const BenchmarkLearner& l : suite.learners) s.learners.push_back(l.name);
  }
  for (const std::string& t : s.tasks) suite.Task(t);
  for (const std::string& l : s.learners) suite.Learner(l);
  size_t budgets = 1000;
  for (const std::string& t : s.tasks) budgets = std::min(budgets, suite.Task(t).budgets.size());
  if (s.budget_indices.empty()) {
    if (s.quick) {
      s.budget_indices = {suite.quick.budget_index};
    } else {
      for (size_t i = 0; i < budgets; ++i) s.budget_indices.push_back(static_cast<int>(i));
    }
  }
  for (int b : s.budget_indices) {
    if (b < 0 || b >= static_cast<int>(budgets)) {
      throw InvalidArgument("budget index " + std::to_string(b) +
                            " is out of range: the tasks have " + std::to_string(budgets) +
                            " budgets (indices 0.." + std::to_string(budgets - 1) + ")");
    }
  }
  if (s.seeds <= 0) s.seeds = s.quick ? suite.quick.seeds : suite.seeds;
  if (s.epochs <= 0 && s.quick) s.epochs = suite.quick.epochs;
  if (s.quick) s.robustness = false;  // --quick runs no axes
  return s;
}

BenchmarkSelection SelectionFromJson(const json& j) {
  BenchmarkSelection s;
  s.tasks = j.at("tasks").get<std::vector<std::string>>();
  s.learners = j.at("learners").get<std::vector<std::string>>();
  s.budget_indices = j.at("budget_indices").get<std::vector<int>>();
  s.seeds = j.at("seeds").get<int>();
  s.quick = j.at("quick").get<bool>();
  s.epochs = j.at("epochs").get<int>();
  s.robustness = j.value("robustness", false);  // a run made before the axes existed
  return s;
}

json SelectionToJson(const BenchmarkSelection& s) {
  return {
      {"tasks", s.tasks},          {"learners", s.learners}, {"budget_indices", s.budget_indices},
      {"seeds", s.seeds},          {"quick", s.quick},       {"epochs", s.epochs},
      {"robustness", s.robustness}};
}

bool RunsRobustness(const BenchmarkSelection& selection, const BenchmarkTask& task) {
  return selection.robustness && task.robustness.enabled() &&
         std::find(selection.budget_indices.begin(), selection.budget_indices.end(),
                   task.robustness.budget_index) != selection.budget_indices.end();
}

std::vector<BenchmarkCell> BenchmarkCells(const BenchmarkSuite& suite,
                                          const BenchmarkSelection& selection) {
  std::vector<BenchmarkCell> cells;
  for (const std::string& t : selection.tasks) {
    const BenchmarkTask& task = suite.Task(t);
    for (const std::string& l : selection.learners) {
      for (int b : selection.budget_indices) {
        for (int i = 0; i < selection.seeds; ++i) {
          BenchmarkCell c;
          c.task = t;
          c.learner = l;
          c.budget_index = b;
          c.budget = task.budgets.at(b);
          c.seed_index = i;
          c.seed = static_cast<uint64_t>(i) * suite.seed_stride;
          cells.push_back(c);
        }
      }
    }
  }
  return cells;
}

std::string CurrentCommit() {
  std::array<char, 128> buffer{};
  std::string out;
  if (FILE* pipe = popen("git rev-parse HEAD 2>/dev/null", "r")) {
    while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) out += buffer.data();
    if (pclose(pipe) != 0) out.clear();
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (out.size() == 40) return out;
  const std::string built = BuildCommit();
  return built.empty() ? "unknown" : built;
}

json BenchmarkSummary(const std::string& out_dir) {
  const fs::path out(out_dir);
  const json manifest = ReadJson(out / kManifest, "its manifest");
  const BenchmarkSuite suite = ParseSuite(manifest.at("suite"), (out / kManifest).string());
  const BenchmarkSelection sel = SelectionFromJson(manifest.at("selection"));
  const std::string& primary = suite.primary_protocol;
  const int seeds = sel.seeds;

  // reference rows
  json reference = json::object();
  std::map<std::string, std::map<std::string, std::pair<double, double>>> zero_teacher;
  for (const std::string& t : sel.tasks) {
    const json ref = ReadJson(ReferencePath(out, t), "the reference rows");
    json rows = json::object();
    for (const std::string& p : suite.Task(t).protocols) {
      const json& r = ref.at("protocols").at(p);
      json row = json::object();
      for (const char* who : {"teacher", "zero", "random"}) {
        row[who] = {{"successes", r.at(who).at("successes")},
                    {"episodes", r.at(who).at("episodes")},
                    {"success_rate", r.at(who).at("success_rate")}};
      }
      zero_teacher[t][p] = {Rate(r.at("zero")), Rate(r.at("teacher"))};
      rows[p] = row;
    }
    reference[t] = rows;
  }

  // cells: (task, learner, budget index) -> per-seed runs
  std::map<std::tuple<std::string, std::string, int>, std::vector<json>> runs;
  for (const BenchmarkCell& c : BenchmarkCells(suite, sel)) {
    runs[{c.task, c.learner, c.budget_index}].push_back(ReadJson(RunPath(out, c), "the run"));
  }
  json cells = json::array();
  // primary-protocol score matrices per (learner, budget index): (seeds, tasks)
  std::map<std::pair<std::string, int>, Eigen::MatrixXd> rate_matrix, norm_matrix;
  const int tasks = static_cast<int>(sel.tasks.size());
  for (const std::string& l : sel.learners) {
    for (int b : sel.budget_indices) {
      rate_matrix[{l, b}] = Eigen::MatrixXd::Zero(seeds, tasks);
      norm_matrix[{l, b}] = Eigen::MatrixXd::Zero(seeds, tasks);
    }
  }
  bool normalised_defined = true;
  for (int ti = 0; ti < tasks; ++ti) {
    const std::string& t = sel.tasks[ti];
    const BenchmarkTask& task = suite.Task(t);
    for (const std::string& l : sel.learners) {
      for (int b : sel.budget_indices) {
        const std::vector<json>& seed_runs = runs.at({t, l, b});
        json labels = json::array();
        for (const json& r : seed_runs) labels.push_back(r.at("labels").at("used"));
        json protocols = json::object();
        for (const std::string& p : task.protocols) {
          std::vector<int> successes, episodes;
          json normalised = json::array();
          double normalised_sum = 0;
          const auto [zero, teacher] = zero_teacher.at(t).at(p);
          for (int i = 0; i < seeds; ++i) {
            const json& e = seed_runs[i].at("evaluations").at(p);
            successes.push_back(e.at("successes").get<int>());
            episodes.push_back(e.at("episodes").get<int>());
            const double rate = Rate(e);
            const double n = Normalised(rate, zero, teacher);
            normalised.push_back(NumberOrNull(n));
            normalised_sum += n;
            if (p == primary) {
              rate_matrix[{l, b}](i, ti) = rate;
              norm_matrix[{l, b}](i, ti) = n;
              normalised_defined = normalised_defined && std::isfinite(n);
            }
          }
          const CellSummary s =
              SummarizeCell(successes, episodes, Bootstrap(suite, seeds, suite.bootstrap_reps));
          protocols[p] = {{"successes", successes},
                          {"episodes", episodes},
                          {"rates", s.rates},
                          {"mean", s.mean},
                          {"median", s.median},
                          {"iqm", s.iqm},
                          {"pooled_successes", s.successes},
                          {"pooled_episodes", s.episodes},
                          {"wilson95", IntervalJson(s.wilson95)},
                          {"mean_ci", IntervalJson(s.mean_ci)},
                          {"iqm_ci", IntervalJson(s.iqm_ci)},
                          {"normalised", normalised},
                          {"normalised_mean", NumberOrNull(normalised_sum / seeds)}};
        }
        cells.push_back({{"task", t},
                         {"learner", l},
                         {"budget_index", b},
                         {"budget", task.budgets.at(b)},
                         {"labels_used", labels},
                         {"protocols", protocols}});
      }
    }
  }

  // across tasks: aggregates, probability of improvement, profiles, curves
  const std::vector<Aggregate> kinds = {Aggregate::kIqm, Aggregate::kMean, Aggregate::kMedian,
                                        Aggregate::kOptimalityGap};
  const std::vector<std::string> kind_names = {"iqm", "mean", "median", "optimality_gap"};
  const BootstrapOptions boot = Bootstrap(suite, seeds, suite.bootstrap_reps);
  json aggregates = json::array();
  for (const std::string& l : sel.learners) {
    for (int b : sel.budget_indices) {
      for (const char* score : {"success_rate", "normalised"}) {
        const bool norm = std::string(score) == "normalised";
        if (norm && !normalised_defined) continue;
        const Eigen::MatrixXd& m = norm ? norm_matrix.at({l, b}) : rate_matrix.at({l, b});
        const std::vector<Estimate> e = AggregateEstimates(m, kinds, boot);
        json a = {{"learner", l}, {"budget_index", b}, {"score", score}};
        for (size_t k = 0; k < kinds.size(); ++k) a[kind_names[k]] = EstimateJson(e[k]);
        aggregates.push_back(a);
      }
    }
  }
  json improvement = json::array();
  for (int b : sel.budget_indices) {
    for (const std::string& x : sel.learners) {
      for (const std::string& y : sel.learners) {
        if (x == y) continue;
        const Estimate e =
            ProbabilityOfImprovementEstimate(rate_matrix.at({x, b}), rate_matrix.at({y, b}), boot);
        improvement.push_back({{"budget_index", b},
                               {"x", x},
                               {"y", y},
                               {"point", e.point},
                               {"ci", IntervalJson(e.ci)}});
      }
    }
  }
  Eigen::VectorXd taus(21);
  for (int i = 0; i < 21; ++i) taus[i] = i / 20.0;
  json profiles = json::array();
  for (const std::string& l : sel.learners) {
    for (int b : sel.budget_indices) {
      const std::vector<Estimate> e =
          PerformanceProfileEstimates(rate_matrix.at({l, b}), taus, ProfileKind::kRuns,
                                      Bootstrap(suite, seeds, suite.profile_reps));
      json values = json::array(), low = json::array(), high = json::array();
      for (const Estimate& v : e) {
        values.push_back(v.point);
        low.push_back(v.ci.low);
        high.push_back(v.ci.high);
      }
      profiles.push_back(
          {{"learner", l}, {"budget_index", b}, {"values", values}, {"low", low}, {"high", high}});
    }
  }
  json curves = json::array();
  for (const std::string& l : sel.learners) {
    std::vector<Eigen::MatrixXd> per_budget;
    for (int b : sel.budget_indices) per_budget.push_back(rate_matrix.at({l, b}));
    const std::vector<Estimate> e = SampleEfficiencyCurve(per_budget, Aggregate::kIqm, boot);
    json iqm = json::array();
    for (const Estimate& v : e) iqm.push_back(EstimateJson(v));
    curves.push_back({{"learner", l}, {"budget_indices", sel.budget_indices}, {"iqm", iqm}});
  }
  json per_task = json::array();  // success against labels used, per task and learner
  for (const json& c : cells) {
    double labels = 0;
    for (const json& u : c["labels_used"]) labels += u.get<double>();
    per_task.push_back({{"task", c["task"]},
                        {"learner", c["learner"]},
                        {"budget", c["budget"]},
                        {"labels_used_mean", labels / seeds},
                        {"success_mean", c["protocols"][primary]["mean"]},
                        {"success_mean_ci", c["protocols"][primary]["mean_ci"]}});
  }

  json summary = {
      {"format", "demogym-benchmark-summary"},
      {"suite", suite.name},
      {"suite_version", suite.version},
      {"selection", SelectionToJson(sel)},
      {"primary_protocol", primary},
      {"bootstrap",
       {{"reps", suite.bootstrap_reps},
        {"profile_reps", suite.profile_reps},
        {"seed", suite.bootstrap_seed},
        {"confidence", boot.confidence},
        {"method", seeds >= 2 ? "expanded-percentile" : "percentile"}}},
      {"reference", reference},
      {"cells", cells},
      {"aggregates", aggregates},
      {"probability_of_improvement", improvement},
      {"performance_profiles", {{"taus", taus}, {"kind", "runs"}, {"curves", profiles}}},
      {"sample_efficiency", {{"aggregate", "iqm"}, {"curves", curves}, {"points", per_task}}}};
  const json robustness = RobustnessSummary(out, suite, sel, boot);
  if (!robustness.is_null()) summary["robustness"] = robustness;
  return summary;
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// A robustness file made with the task's current axes is kept (a resume);
// one missing, unreadable or of other axes is made again.
bool KeptRobustness(const fs::path& path, const BenchmarkTask& task) {
  std::ifstream in(path);
  if (!in) return false;
  const json doc = json::parse(in, nullptr, /*allow_exceptions=*/false);
  return !doc.is_discarded() && RobustnessMatches(doc, task);
}

void WriteSummaryFiles(const fs::path& out, const json& summary, const std::string& command_line) {
  const std::string commit = CurrentCommit();
  WriteResults((out / "summary.json").string(), summary);
  WriteFileAtomically(
      (out / "summary.md").string(),
      BenchmarkMarkdown(summary, commit, command_line) + BenchmarkTimingMarkdown(out),
      "summary.md");
  // what made the summary, for the page (not in summary.json: a merge's differs)
  WriteResults((out / "provenance.json").string(), {{"commit", commit}, {"command", command_line}});
}

}  // namespace

json RunBenchmark(Client* client, const BenchmarkSuite& suite, const BenchmarkSelection& given,
                  const BenchmarkRunOptions& options, const std::string& out_dir) {
  const BenchmarkSelection sel = ResolveSelection(suite, given);
  if (options.shard_count < 1 || options.shard_index < 0 ||
      options.shard_index >= options.shard_count) {
    throw InvalidArgument("shard " + std::to_string(options.shard_index) + "/" +
                          std::to_string(options.shard_count) + ": give I/N with 0 <= I < N");
  }
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InvalidArgument("cannot create " + out_dir + ": " + ec.message());
  json manifest = Manifest(suite, sel);
  if (options.shard_count > 1) {
    manifest["shard"] = {{"index", options.shard_index}, {"count", options.shard_count}};
  }
  if (fs::exists(out / kManifest)) {
    const json existing = ReadJson(out / kManifest, "its manifest");
    const bool adds_tasks = AddsTasks(existing, manifest);
    const bool other_run =
        !adds_tasks && WithoutLearnerParameters(existing) != WithoutLearnerParameters(manifest);
    if (other_run && !options.replace_other_run) {
      throw InvalidArgument(out_dir +
                            " holds another benchmark run (its benchmark.json differs: "
                            "suite, selection or shard); give a new --out, or --force to "
                            "replace it");
    }
    if (other_run) {
      for (const char* old : {"runs", "reference", "work", "summary.json", "summary.md"}) {
        fs::remove_all(out / old, ec);
      }
    } else if (adds_tasks && options.progress) {
      std::fprintf(stderr,
                   "benchmark: %s: the suite adds tasks to its last run; their cells run, the "
                   "others are kept\n",
                   out_dir.c_str());
    } else if (WithoutRobustness(existing) != WithoutRobustness(manifest) && options.progress) {
      std::fprintf(stderr,
                   "benchmark: %s: the learners' parameters differ from its last run; the cells "
                   "whose run.json records other parameters run again, the others are kept\n",
                   out_dir.c_str());
    } else if (existing != manifest && options.progress) {
      std::fprintf(stderr,
                   "benchmark: %s: the robustness axes differ from its last run; the cells are "
                   "kept and their axes run where missing or different\n",
                   out_dir.c_str());
    }
  }
  WriteResults((out / kManifest).string(), manifest);

  const std::vector<BenchmarkCell> cells = BenchmarkCells(suite, sel);
  const int items = static_cast<int>(sel.tasks.size() + cells.size());
  int done = 0;
  for (int j = 0; j < items; ++j) {
    if (j % options.shard_count != options.shard_index) continue;
    if (j < static_cast<int>(sel.tasks.size())) {
      const BenchmarkTask& task = suite.Task(sel.tasks[j]);
      const fs::path robust_path = ReferenceRobustnessPath(out, task.name);
      if (RunsRobustness(sel, task) && !KeptRobustness(robust_path, task)) {
        fs::create_directories(robust_path.parent_path(), ec);
        const auto start = std::chrono::steady_clock::now();
        WriteResults(robust_path.string(), RunReferenceRobustness(client, task));
        if (options.progress) {
          std::fprintf(stderr, "benchmark: reference %s on the axes in %.1f s\n", task.name.c_str(),
                       SecondsSince(start));
        }
      }
      const fs::path path = ReferencePath(out, sel.tasks[j]);
      if (fs::exists(path)) continue;
      fs::create_directories(path.parent_path(), ec);
      const json ref = RunReferenceRows(client, suite.Task(sel.tasks[j]));
      WriteResults(path.string(), ref);
      if (options.progress) {
        std::string line;
        for (const auto& [p, r] : ref["protocols"].items()) {
          line += " " + p + ": teacher " + std::to_string(r["teacher"]["successes"].get<int>()) +
                  ", zero " + std::to_string(r["zero"]["successes"].get<int>()) + ", random " +
                  std::to_string(r["random"]["successes"].get<int>());
        }
        std::fprintf(stderr, "benchmark: reference %s:%s\n", sel.tasks[j].c_str(), line.c_str());
      }
      continue;
    }
    const BenchmarkCell& cell = cells[j - sel.tasks.size()];
    const fs::path path = RunPath(out, cell);
    const fs::path timing_path = path.parent_path() / "timing.json";
    const fs::path robust_path = RobustnessPath(out, cell);
    json run;
    if (fs::exists(path)) run = ReadJson(path, "the run");
    if (!run.is_null() && StaleCell(suite, cell, run, sel.quick)) {
      if (options.progress) {
        std::fprintf(stderr, "benchmark: %s was made with other learner parameters, run again\n",
                     cell.Path().c_str());
      }
      run = nullptr;
    }
    if (!run.is_null()) {
      if (options.progress)
        std::fprintf(stderr, "benchmark: %s complete, kept\n", cell.Path().c_str());
    } else {
      // the axes of an earlier policy of this cell are not this one's
      fs::remove(robust_path, ec);
      fs::create_directories(path.parent_path(), ec);
      CellRunOptions cell_options;
      cell_options.epochs = sel.epochs;
      cell_options.quick = sel.quick;
      cell_options.progress = options.progress;
      cell_options.work_dir = (out / "work" / cell.Path()).string();
      CellResult r = RunBenchmarkCell(client, suite, cell, cell_options);
      WriteResults(path.string(), r.run);
      WriteResults(timing_path.string(), {{"seconds", r.seconds}});
      run = std::move(r.run);
      ++done;
      if (options.progress) {
        std::fprintf(stderr, "benchmark: %s in %.1f s (%d cells run)\n", cell.Path().c_str(),
                     r.seconds, done);
      }
    }
    const BenchmarkTask& task = suite.Task(cell.task);
    if (CellRunsRobustness(suite, sel, cell) && !KeptRobustness(robust_path, task)) {
      const auto start = std::chrono::steady_clock::now();
      const json robustness = RunCellRobustness(client, task, run);
      WriteResults(robust_path.string(), robustness);
      const double seconds = SecondsSince(start);
      json timing = fs::exists(timing_path) ? ReadJson(timing_path, "the timing") : json::object();
      timing["robustness_seconds"] = seconds;
      WriteResults(timing_path.string(), timing);
      if (options.progress) {
        std::string line;
        for (const json& a : robustness["axes"]) {
          line += " " + a["name"].get<std::string>() + ":";
          for (const json& step : a["steps"]) {
            line += " " + std::to_string(step["successes"].get<int>());
          }
        }
        std::fprintf(stderr, "benchmark: %s axes in %.1f s:%s\n", cell.Path().c_str(), seconds,
                     line.c_str());
      }
    }
  }
  fs::remove_all(out / "work", ec);
  if (options.shard_count > 1) return nullptr;
  const json summary = BenchmarkSummary(out_dir);
  WriteSummaryFiles(out, summary, options.command_line);
  return summary;
}

json MergeBenchmarkParts(const std::vector<std::string>& part_dirs, const std::string& out_dir,
                         const std::string& command_line) {
  if (part_dirs.empty())
    throw InvalidArgument("merge --benchmark takes one or more shard directories");
  json first;
  int count = 0;
  std::map<int, std::string> seen;
  for (const std::string& part : part_dirs) {
    json m = ReadJson(fs::path(part) / kManifest, "its manifest");
    const json shard = m.value("shard", json{{"index", 0}, {"count", 1}});
    m.erase("shard");
    if (first.is_null()) {
      first = m;
      count = shard["count"].get<int>();
    } else if (m != first) {
      throw InvalidArgument("cannot merge: " + part +
                            " is a run of another suite or selection than " + part_dirs.front());
    }
    if (shard["count"].get<int>() != count) {
      throw InvalidArgument("cannot merge: " + part + " is a shard of " +
                            std::to_string(shard["count"].get<int>()) + ", " + part_dirs.front() +
                            " of " + std::to_string(count));
    }
    const int index = shard["index"].get<int>();
    if (seen.count(index) > 0) {
      throw InvalidArgument("cannot merge overlapping shards: " + seen[index] + " and " + part +
                            " are both shard " + std::to_string(index) + "/" +
                            std::to_string(count));
    }
    seen[index] = part;
  }
  for (int i = 0; i < count; ++i) {
    if (seen.count(i) == 0) {
      throw InvalidArgument("cannot merge: shard " + std::to_string(i) + "/" +
                            std::to_string(count) + " is missing (give all " +
                            std::to_string(count) + " shards)");
    }
  }
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InvalidArgument("cannot create " + out_dir + ": " + ec.message());
  for (const std::string& part : part_dirs) {
    for (const char* sub : {"runs", "reference"}) {
      const fs::path from = fs::path(part) / sub;
      if (!fs::exists(from)) continue;
      fs::copy(from, out / sub, fs::copy_options::recursive | fs::copy_options::overwrite_existing,
               ec);
      if (ec) throw InvalidArgument("cannot copy " + from.string() + ": " + ec.message());
    }
  }
  WriteResults((out / kManifest).string(), first);
  const json summary = BenchmarkSummary(out_dir);
  WriteSummaryFiles(out, summary, command_line);
  return summary;
}

}  // namespace demogym
