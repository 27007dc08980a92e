#include "experiments/benchmark/archive.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/files.h"
#include "core/status.h"
#include "experiments/benchmark/benchmark.h"
#include "experiments/benchmark/builtin_suites.h"
#include "experiments/benchmark/cell.h"
#include "experiments/benchmark/suite.h"
#include "experiments/benchmark/summary_files.h"
#include "experiments/results_file.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr char kManifest[] = "benchmark.json";
constexpr char kUserSuffix[] = "-user";
const char* const kReferenceRows[] = {"teacher", "zero", "random"};

using benchmark_files::ReadJson;

// benchmark.json of a whole (or merged) run; InvalidArgument otherwise.
json RunManifest(const fs::path& dir) {
  if (!fs::exists(dir / kManifest)) {
    throw InvalidArgument(dir.string() +
                          " is not a benchmark run: it has no benchmark.json (give the --out "
                          "directory of `demogym benchmark run` or of the Python benchmark)");
  }
  const json m = ReadJson(dir / kManifest, "its manifest");
  if (!m.is_object() || m.value("format", "") != "demogym-benchmark" || !m.contains("suite") ||
      !m.contains("selection")) {
    throw InvalidArgument((dir / kManifest).string() + " is not a benchmark run's manifest");
  }
  if (m.contains("shard")) {
    throw InvalidArgument(dir.string() + " is shard " + m["shard"]["index"].dump() + "/" +
                          m["shard"]["count"].dump() +
                          " of a run: join the shards first (demogym merge --benchmark)");
  }
  return m;
}

fs::path CellDir(const fs::path& out, const std::string& task, const std::string& learner,
                 int budget, uint64_t seed) {
  BenchmarkCell c;
  c.task = task;
  c.learner = learner;
  c.budget = budget;
  c.seed = seed;
  return out / "runs" / c.Path();
}

// An evaluation {"episodes", "successes", "success_rate", "per_episode"}
// as {"outcomes", "steps"}, its counts checked against its episodes.
json CompactEvaluation(const json& e, const std::string& what) {
  const json& episodes = e.at("per_episode");
  std::string outcomes;
  std::vector<int> steps;
  int successes = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    const json& o = episodes[i];
    if (o.contains("index") && o["index"].get<size_t>() != i) {
      throw InvalidArgument(what + ": episode " + std::to_string(i) + " has index " +
                            o["index"].dump() + " (the episodes must be in protocol order)");
    }
    const bool success = o.at("success").get<bool>();
    outcomes += success ? '1' : '0';
    successes += success;
    steps.push_back(o.at("steps").get<int>());
  }
  const int n = static_cast<int>(episodes.size());
  if (e.at("successes").get<int>() != successes || e.at("episodes").get<int>() != n ||
      e.at("success_rate").get<double>() != (n == 0 ? 0.0 : static_cast<double>(successes) / n)) {
    throw InvalidArgument(what + ": its successes, episodes and success_rate disagree with its " +
                          std::to_string(n) + " per-episode outcomes");
  }
  return {{"outcomes", outcomes}, {"steps", steps}};
}

json ExpandEvaluation(const json& c) {
  const std::string outcomes = c.at("outcomes");
  const std::vector<int> steps = c.at("steps");
  if (steps.size() != outcomes.size()) {
    throw InvalidArgument("an archive entry has " + std::to_string(outcomes.size()) +
                          " outcomes and " + std::to_string(steps.size()) + " step counts");
  }
  json per_episode = json::array();
  int successes = 0;
  for (size_t i = 0; i < outcomes.size(); ++i) {
    if (outcomes[i] != '0' && outcomes[i] != '1') {
      throw InvalidArgument("an archive entry's outcomes hold '" + outcomes.substr(i, 1) +
                            "' (only 0 and 1)");
    }
    const bool success = outcomes[i] == '1';
    successes += success;
    per_episode.push_back({{"index", i}, {"success", success}, {"steps", steps[i]}});
  }
  const int n = static_cast<int>(outcomes.size());
  return {{"episodes", n},
          {"successes", successes},
          {"success_rate", n == 0 ? 0.0 : static_cast<double>(successes) / n},
          {"per_episode", per_episode}};
}

json CompactAxes(const json& axes, const std::string& what) {
  json out = json::array();
  for (const json& a : axes) {
    json steps = json::array();
    for (const json& s : a.at("steps")) {
      json c = CompactEvaluation(s, what + " axis " + a.at("name").get<std::string>());
      c["value"] = s.at("value");
      steps.push_back(c);
    }
    out.push_back({{"name", a.at("name")},
                   {"option", a.at("option")},
                   {"values", a.at("values")},
                   {"steps", steps}});
  }
  return out;
}

json ExpandAxes(const json& axes) {
  json out = json::array();
  for (const json& a : axes) {
    json steps = json::array();
    for (const json& s : a.at("steps")) {
      json e = ExpandEvaluation(s);
      e["value"] = s.at("value");
      steps.push_back(e);
    }
    out.push_back({{"name", a.at("name")},
                   {"option", a.at("option")},
                   {"values", a.at("values")},
                   {"steps", steps}});
  }
  return out;
}

json ArchiveReference(const fs::path& dir, const BenchmarkTask& task) {
  const fs::path path = dir / "reference" / (task.name + ".json");
  const json ref = ReadJson(path, "the reference rows");
  json protocols = json::object();
  for (const std::string& p : task.protocols) {
    for (const char* who : kReferenceRows) {
      protocols[p][who] =
          CompactEvaluation(ref.at("protocols").at(p).at(who), path.string() + " " + p + " " + who);
    }
  }
  json entry = {{"task", task.name}, {"protocols", protocols}};
  const fs::path robust = dir / "reference" / (task.name + ".robustness.json");
  if (fs::exists(robust)) {
    const json r = ReadJson(robust, "the reference robustness rows");
    json rows = json::object();
    for (const auto& [who, row] : r.at("rows").items()) {
      rows[who] = {{"axes", CompactAxes(row.at("axes"), robust.string() + " " + who)}};
    }
    entry["robustness"] = {{"protocol", r.at("protocol")}, {"rows", rows}};
  }
  return entry;
}

// The run.json (and robustness.json) of an archive cell under `learner`.
// `parsed` is `suite` parsed and `quick` the archived selection's: every cell
// of an archive ran with its suite's recipe, so run.json records it as a run
// does (learner_kind, parameters) and a resumed run keeps the cell.
void WriteCell(const fs::path& out, const json& cell, const json& suite, const std::string& learner,
               const BenchmarkSuite& parsed, bool quick) {
  const BenchmarkLearner& recipe = parsed.Learner(learner);
  const fs::path dir = CellDir(out, cell.at("task"), learner, cell.at("budget"), cell.at("seed"));
  fs::create_directories(dir);
  json evaluations = json::object();
  for (const auto& [p, c] : cell.at("protocols").items()) evaluations[p] = ExpandEvaluation(c);
  WriteResults((dir / "run.json").string(),
               {{"format", "demogym-benchmark-run"},
                {"unpacked_from", kBenchmarkArchiveFormat},
                {"suite", suite.at("name")},
                {"suite_version", suite.at("version")},
                {"task", cell.at("task")},
                {"learner", learner},
                {"learner_kind", recipe.kind},
                {"parameters", parsed.CellParameters(
                                   recipe, parsed.Task(cell.at("task").get<std::string>()), quick)},
                {"budget_index", cell.at("budget_index")},
                {"budget", cell.at("budget")},
                {"seed_index", cell.at("seed_index")},
                {"seed", cell.at("seed")},
                {"epochs_override", cell.at("epochs")},
                {"labels", {{"budget", cell.at("budget")}, {"used", cell.at("labels_used")}}},
                {"evaluations", evaluations}});
  if (cell.contains("robustness")) {
    const json& r = cell["robustness"];
    WriteResults((dir / "robustness.json").string(), {{"task", cell.at("task")},
                                                      {"learner", learner},
                                                      {"budget", cell.at("budget")},
                                                      {"seed", cell.at("seed")},
                                                      {"protocol", r.at("protocol")},
                                                      {"axes", ExpandAxes(r.at("axes"))}});
  }
}

void WriteReference(const fs::path& out, const json& entry) {
  const std::string task = entry.at("task");
  fs::create_directories(out / "reference");
  json protocols = json::object();
  for (const auto& [p, rows] : entry.at("protocols").items()) {
    for (const auto& [who, c] : rows.items()) protocols[p][who] = ExpandEvaluation(c);
  }
  WriteResults((out / "reference" / (task + ".json")).string(),
               {{"format", "demogym-benchmark-reference"},
                {"unpacked_from", kBenchmarkArchiveFormat},
                {"task", task},
                {"protocols", protocols}});
  if (entry.contains("robustness")) {
    const json& r = entry["robustness"];
    json rows = json::object();
    for (const auto& [who, row] : r.at("rows").items()) {
      rows[who] = {{"axes", ExpandAxes(row.at("axes"))}};
    }
    WriteResults((out / "reference" / (task + ".robustness.json")).string(),
                 {{"task", task}, {"protocol", r.at("protocol")}, {"rows", rows}});
  }
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string Fixed2(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f", x);
  return buffer;
}

// summary.md's section for a comparison: each run learner against each
// baseline learner.
std::string CompareMarkdown(const json& summary, const json& compare) {
  std::ostringstream md;
  md << "\n## Against the shipped baselines (" << compare["baseline"].get<std::string>()
     << " version " << compare["baseline_version"].get<std::string>()
     << "; seeds per learner: " << summary["selection"]["seeds"]
     << "; the baselines' cells read from the archive, not rerun)\n\n"
     << "| learner | baseline | budget index | probability of improvement [95 %] |\n"
     << "| --- | --- | --- | --- |\n";
  for (const json& p : summary["probability_of_improvement"]) {
    const json& users = compare["run_learners"];
    const json& bases = compare["baseline_learners"];
    if (std::find(users.begin(), users.end(), p["x"]) == users.end()) continue;
    if (std::find(bases.begin(), bases.end(), p["y"]) == bases.end()) continue;
    md << "| " << p["x"].get<std::string>() << " | " << p["y"].get<std::string>() << " | "
       << p["budget_index"] << " | " << Fixed2(p["point"]) << " [" << Fixed2(p["ci"][0]) << ", "
       << Fixed2(p["ci"][1]) << "] |\n";
  }
  if (compare["run_seeds"] != summary["selection"]["seeds"]) {
    md << "\nThe run has " << compare["run_seeds"] << " seeds and the baseline "
       << compare["baseline_seeds"] << ": every learner is compared on the first "
       << summary["selection"]["seeds"] << ".\n";
  }
  return md.str();
}

}  // namespace

json ArchiveCell(const json& run, const json& robustness) {
  const std::string what = "run " + run.value("task", std::string("?")) + "/" +
                           run.value("learner", std::string("?")) + " seed " +
                           run.value("seed", json(0)).dump();
  json protocols = json::object();
  for (const auto& [p, e] : run.at("evaluations").items()) {
    protocols[p] = CompactEvaluation(e, what + " " + p);
  }
  json cell = {{"epochs", run.value("epochs_override", 0)},
               {"labels_used", run.at("labels").at("used")},
               {"protocols", protocols}};
  // a run.json of another writer (the Python benchmark) may leave these to
  // its folder: PackBenchmarkArchive sets them from the cell
  for (const char* key : {"task", "learner", "budget_index", "budget", "seed_index", "seed"}) {
    if (run.contains(key)) cell[key] = run[key];
  }
  if (!robustness.is_null()) {
    cell["robustness"] = {{"protocol", robustness.at("protocol")},
                          {"axes", CompactAxes(robustness.at("axes"), what + " robustness")}};
  }
  return cell;
}

std::string PackBenchmarkArchive(const std::string& run_dir) {
  const fs::path dir(run_dir);
  const json manifest = RunManifest(dir);
  if (manifest.contains("compare")) {
    throw InvalidArgument(run_dir + " is a comparison (benchmark compare), not a run: archive " +
                          "the run it compared");
  }
  const BenchmarkSuite suite = ParseSuite(manifest["suite"], (dir / kManifest).string());
  const BenchmarkSelection sel = SelectionFromJson(manifest["selection"]);
  std::string text = "{\"format\":" + json(kBenchmarkArchiveFormat).dump() +
                     ",\"version\":" + std::to_string(kBenchmarkArchiveVersion) +
                     ",\n\"suite\":" + manifest["suite"].dump() +
                     ",\n\"selection\":" + manifest["selection"].dump() + ",\n\"reference\":[";
  for (size_t i = 0; i < sel.tasks.size(); ++i) {
    text += (i == 0 ? "\n" : ",\n") + ArchiveReference(dir, suite.Task(sel.tasks[i])).dump();
  }
  text += "\n],\n\"cells\":[";
  bool first = true;
  for (const BenchmarkCell& c : BenchmarkCells(suite, sel)) {
    const fs::path cell_dir = dir / "runs" / c.Path();
    const json run = ReadJson(cell_dir / "run.json", "the run");
    const json robustness = fs::exists(cell_dir / "robustness.json")
                                ? ReadJson(cell_dir / "robustness.json", "the robustness run")
                                : json(nullptr);
    json cell = ArchiveCell(run, robustness);
    // the cell's place in the selection, whatever the run.json says
    cell["task"] = c.task;
    cell["learner"] = c.learner;
    cell["budget_index"] = c.budget_index;
    cell["budget"] = c.budget;
    cell["seed_index"] = c.seed_index;
    cell["seed"] = c.seed;
    text += (first ? "\n" : ",\n") + cell.dump();
    first = false;
  }
  text += "\n]}\n";
  return text;
}

json ParseBenchmarkArchive(const std::string& text, const std::string& source) {
  const json a = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (a.is_discarded() || !a.is_object()) {
    throw InvalidArgument(source + " is not valid JSON (a benchmark archive is one JSON object)");
  }
  if (a.value("format", "") != kBenchmarkArchiveFormat) {
    throw InvalidArgument(source + " is not a benchmark archive (format '" + a.value("format", "") +
                          "', expected '" + kBenchmarkArchiveFormat +
                          "'; make one with demogym benchmark archive DIR --out FILE)");
  }
  if (a.value("version", 0) != kBenchmarkArchiveVersion) {
    throw InvalidArgument(source + " is a benchmark archive of version " +
                          a.value("version", json(0)).dump() + "; this demogym reads version " +
                          std::to_string(kBenchmarkArchiveVersion));
  }
  for (const char* key : {"suite", "selection", "reference", "cells"}) {
    if (!a.contains(key)) throw InvalidArgument(source + " misses '" + key + "'");
  }
  return a;
}

void UnpackBenchmarkArchive(const json& archive, const std::string& out_dir) {
  const fs::path out(out_dir);
  fs::create_directories(out);
  WriteResults((out / kManifest).string(), {{"format", "demogym-benchmark"},
                                            {"suite", archive.at("suite")},
                                            {"selection", archive.at("selection")}});
  for (const json& r : archive.at("reference")) WriteReference(out, r);
  const BenchmarkSuite parsed = ParseSuite(archive.at("suite"), "the archive's suite");
  const bool quick = archive.at("selection").value("quick", false);
  for (const json& c : archive.at("cells")) {
    WriteCell(out, c, archive.at("suite"), c.at("learner"), parsed, quick);
  }
}

std::vector<std::string> BuiltinBaselineNames() {
  std::vector<std::string> names;
  for (const BuiltinSuiteText& b : BuiltinBaselineTexts()) names.push_back(b.name);
  return names;
}

json BuiltinBaseline(const std::string& name) {
  for (const BuiltinSuiteText& b : BuiltinBaselineTexts()) {
    if (b.name == name) return ParseBenchmarkArchive(b.text, b.file);
  }
  throw InvalidArgument("no shipped baseline '" + name + "'; shipped: " +
                        Join(BuiltinBaselineNames()) + " (or give --baseline FILE.json)");
}

json CompareWithBaseline(const std::string& run_dir, const json& archive,
                         const std::string& out_dir, const std::string& command_line) {
  const fs::path dir(run_dir), out(out_dir);
  const json manifest = RunManifest(dir);
  if (manifest.contains("compare")) {
    throw InvalidArgument(run_dir + " is itself a comparison; give the run it compared");
  }
  const json& run_suite = manifest["suite"];
  const json& base_suite = archive.at("suite");
  const std::string base_name = base_suite.at("name"), base_version = base_suite.at("version");
  const std::string run_name = run_suite.value("name", ""),
                    run_version = run_suite.value("version", "");
  if (run_name != base_name) {
    throw InvalidArgument(run_dir + " is a run of suite '" + run_name +
                          "', the baseline is of suite '" + base_name + "'");
  }
  if (run_version != base_version) {
    throw InvalidArgument(run_dir + " is a run of " + run_name + " version " + run_version +
                          ", the baseline of version " + base_version +
                          ": rerun with this demogym's suite, or give a baseline archive of "
                          "version " +
                          run_version + " (--baseline FILE.json)");
  }
  const BenchmarkSuite suite = ParseSuite(base_suite, "the baseline's suite");
  const BenchmarkSelection run = SelectionFromJson(manifest["selection"]);
  const BenchmarkSelection base = SelectionFromJson(archive.at("selection"));
  if (run_suite.value("seed_stride", json(1000)).get<uint64_t>() != suite.seed_stride) {
    throw InvalidArgument(run_dir + "'s suite has another seed_stride than the baseline's");
  }

  // the baseline's cells and reference rows by key
  std::map<std::tuple<std::string, std::string, int, int>, const json*> cells;
  for (const json& c : archive.at("cells")) {
    cells[{c.at("task"), c.at("learner"), c.at("budget_index"), c.at("seed_index")}] = &c;
  }
  std::map<std::string, const json*> reference;
  for (const json& r : archive.at("reference")) reference[r.at("task")] = &r;

  for (const std::string& t : run.tasks) {
    if (std::find(base.tasks.begin(), base.tasks.end(), t) == base.tasks.end()) {
      throw InvalidArgument("the baseline " + base_name + " has no task '" + t +
                            "' (its tasks: " + Join(base.tasks) + ")");
    }
    std::vector<int> run_budgets;
    for (const json& task : run_suite.at("tasks")) {
      if (task.at("name") == t) run_budgets = task.at("budgets").get<std::vector<int>>();
    }
    if (run_budgets != suite.Task(t).budgets) {
      throw InvalidArgument(run_dir + "'s task " + t +
                            " has other label budgets than the baseline's");
    }
  }
  for (int b : run.budget_indices) {
    if (std::find(base.budget_indices.begin(), base.budget_indices.end(), b) ==
        base.budget_indices.end()) {
      std::string budgets;
      for (const std::string& t : run.tasks) {
        budgets += (budgets.empty() ? "" : ", ") + t + " " +
                   std::to_string(suite.Task(t).budgets.at(b)) + " labels";
      }
      throw InvalidArgument("the baseline " + base_name + " has no cells at budget index " +
                            std::to_string(b) + " (" + budgets + "); it has budget indices " +
                            json(base.budget_indices).dump());
    }
  }
  const int seeds = std::min(run.seeds, base.seeds);

  // learners: the baseline's, then the run's (renamed where a name is taken)
  std::vector<std::string> run_learners;
  for (const std::string& l : run.learners) {
    const bool taken =
        std::find(base.learners.begin(), base.learners.end(), l) != base.learners.end();
    run_learners.push_back(taken ? l + kUserSuffix : l);
  }

  // the output: a new folder or an earlier comparison's, never the run's own
  std::error_code ec;
  if (fs::exists(out) && fs::exists(dir) && fs::equivalent(out, dir, ec)) {
    throw InvalidArgument("--out " + out_dir + " is the run itself; give another folder");
  }
  if (fs::exists(out) && !fs::is_empty(out, ec)) {
    const json previous =
        fs::exists(out / kManifest) ? ReadJson(out / kManifest, "") : json(nullptr);
    if (!previous.is_object() || !previous.contains("compare")) {
      throw InvalidArgument(out_dir + " holds other files (not an earlier comparison); give a " +
                            "new --out");
    }
    fs::remove_all(out / "runs");
    fs::remove_all(out / "reference");
  }
  fs::create_directories(out);

  for (const std::string& t : run.tasks) WriteReference(out, *reference.at(t));
  for (const std::string& l : base.learners) {
    for (const std::string& t : run.tasks) {
      for (int b : run.budget_indices) {
        for (int i = 0; i < seeds; ++i) {
          const auto it = cells.find({t, l, b, i});
          if (it == cells.end()) {
            throw InvalidArgument("the baseline " + base_name + " misses its cell " + t + "/" + l +
                                  " budget index " + std::to_string(b) + " seed index " +
                                  std::to_string(i));
          }
          WriteCell(out, *it->second, base_suite, l, suite, base.quick);
        }
      }
    }
  }
  for (size_t k = 0; k < run.learners.size(); ++k) {
    for (const std::string& t : run.tasks) {
      for (int b : run.budget_indices) {
        for (int i = 0; i < seeds; ++i) {
          const uint64_t seed = static_cast<uint64_t>(i) * suite.seed_stride;
          const int labels = suite.Task(t).budgets.at(b);
          const fs::path from = CellDir(dir, t, run.learners[k], labels, seed);
          const fs::path to = CellDir(out, t, run_learners[k], labels, seed);
          if (!fs::exists(from / "run.json")) {
            throw InvalidArgument("the run misses " + (from / "run.json").string() +
                                  " (run its cell, or merge every shard)");
          }
          fs::create_directories(to);
          for (const char* file : {"run.json", "robustness.json"}) {
            if (fs::exists(from / file)) {
              fs::copy_file(from / file, to / file, fs::copy_options::overwrite_existing);
            }
          }
        }
      }
    }
  }

  BenchmarkSelection sel;
  sel.tasks = run.tasks;
  sel.learners = base.learners;
  sel.learners.insert(sel.learners.end(), run_learners.begin(), run_learners.end());
  sel.budget_indices = run.budget_indices;
  sel.seeds = seeds;
  sel.quick = false;
  sel.epochs = base.epochs;
  const json compare = {{"baseline", base_name},
                        {"baseline_version", base_version},
                        {"baseline_learners", base.learners},
                        {"baseline_seeds", base.seeds},
                        {"baseline_epochs", base.epochs},
                        {"run_learners", run_learners},
                        {"run_learner_names", run.learners},
                        {"run_seeds", run.seeds},
                        {"run_epochs", run.epochs}};
  WriteResults((out / kManifest).string(), {{"format", "demogym-benchmark"},
                                            {"suite", base_suite},
                                            {"selection", SelectionToJson(sel)},
                                            {"compare", compare}});
  const json summary = BenchmarkSummary(out_dir);
  WriteResults((out / "summary.json").string(), summary);
  WriteFileAtomically(
      (out / "summary.md").string(),
      BenchmarkMarkdown(summary, CurrentCommit(), command_line) + CompareMarkdown(summary, compare),
      "summary.md");
  return summary;
}

}  // namespace demogym
