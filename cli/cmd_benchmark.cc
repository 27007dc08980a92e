// `demogym benchmark`: the success-rate benchmark of imitation learners
// (experiments/benchmark/benchmark.h, docs/design.md §8.8): list the suites,
// run one (whole or a shard) into OUT with its summary.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli/benchmark_page.h"
#include "cli/cli.h"
#include "core/files.h"
#include "experiments/benchmark/archive.h"
#include "experiments/benchmark/benchmark.h"
#include "experiments/benchmark/suite.h"
#include "experiments/results_file.h"

namespace demogym {
namespace cli {

const char kBenchmarkUsage[] =
    "usage: demogym benchmark list [--suite-file FILE.json]\n"
    "       demogym benchmark run SUITE [--learners a,b] [--tasks a,b] [--budgets I,J]\n"
    "                             [--seeds K] [--quick] [--epochs N] [--no-robustness]\n"
    "                             [--shard I/N] [--force] --out DIR\n"
    "       demogym benchmark run --suite-file FILE.json ... --out DIR\n"
    "       demogym benchmark archive DIR --out FILE.json\n"
    "       demogym benchmark unpack ARCHIVE --out DIR\n"
    "       demogym benchmark compare DIR [--baseline ARCHIVE] [--out DIR2]\n"
    "\n"
    "Runs a benchmark suite (built in: imitation-v1): every (task, learner, label\n"
    "budget, seed) cell collects at most its budget of teacher labels, trains the\n"
    "learner and scores it on the task's protocols; the reference rows (teacher,\n"
    "zero action, uniform random) are scored too. DIR gets one run.json per cell\n"
    "(DIR/runs/TASK/LEARNER/bBUDGET/seed_S/), DIR/reference/TASK.json,\n"
    "DIR/summary.json (per-cell statistics, across-task IQM, mean, median and\n"
    "optimality gap with bootstrap 95 % intervals, probability of improvement,\n"
    "performance profiles, success against labels), DIR/summary.md and the\n"
    "results page DIR/index.html (drawn by python3 -m demogym.report DIR; without\n"
    "Python the command to run is printed instead).\n"
    "Robustness: the cells at each task's robustness budget (the largest) also\n"
    "run the task's axes (physical parameters, sensor noise, action delay; each\n"
    "swept over fixed steps on grid36) into robustness.json beside run.json, the\n"
    "reference rows into DIR/reference/TASK.robustness.json; the summary gets\n"
    "each learner's robustness score (mean over the axes of the mean success\n"
    "over the steps) with its bootstrap 95 % interval.\n"
    "A cell whose run.json exists in DIR is kept, so a stopped run resumes; its\n"
    "axes are run from the policy in run.json when robustness.json is missing or\n"
    "was made with other axes (no training again). A suite that differs only in\n"
    "its learners' parameters is the same run: a cell whose run.json records\n"
    "other parameters runs again (with its axes), the others are kept; so is a\n"
    "suite that adds tasks to it: the new tasks' cells run.\n"
    "--budgets takes budget indices (0 = the smallest of each task).\n"
    "--quick: the suite's quick budget, 2 seeds and its quick epoch count, no axes.\n"
    "--shard I/N: only work items j with j mod N = I; join the N directories\n"
    "with `demogym merge --benchmark --out DIR PART...`.\n"
    "--force: a DIR holding another run (other suite, selection or shard) is\n"
    "emptied and run anew (a DIR of the same run always resumes).\n"
    "\n"
    "archive: DIR's outcomes (not its policies) in one compact JSON file: per\n"
    "cell the labels used and every episode's outcome and steps, the reference\n"
    "rows, the suite and the selection; the same run gives the same bytes.\n"
    "unpack: an archive back into a run directory with its summary.\n"
    "compare: DIR's runs (any learner names) beside a baseline archive's runs on\n"
    "DIR's tasks, budgets and seeds, without rerunning anything: DIR2 gets\n"
    "summary.json and summary.md over both, with the probability of improvement\n"
    "of each of DIR's learners over each baseline learner. ARCHIVE is a shipped\n"
    "baseline's name (imitation-v1, the suite's own baseline runs) or a file.\n"
    "  --suite-file FILE  a suite file instead of a built-in SUITE (default: none)\n"
    "  --learners a,b     the learners to run (default: all of the suite's)\n"
    "  --tasks a,b        the tasks to run (default: all of the suite's)\n"
    "  --budgets I,J      budget indices, 0 = the smallest (default: all three)\n"
    "  --seeds K          seeds per cell (default: the suite's, 5 for imitation-v1)\n"
    "  --quick            the quick budget, 2 seeds, the quick epochs (default: off)\n"
    "  --epochs N         training epochs of every cell (default: the suite's)\n"
    "  --no-robustness    skip the robustness axes in a full run (default: run them)\n"
    "  --shard I/N        only work items j with j mod N = I (default: all)\n"
    "  --out DIR          the results folder (required); a stopped run resumes there;\n"
    "                     compare's DIR2 (default: DIR/compare-ARCHIVE)\n"
    "  --force            replace another run in DIR (default: refuse)\n"
    "  --baseline ARCHIVE compare: a shipped baseline or an archive file\n"
    "                     (default: the shipped baseline of DIR's suite)\n";

namespace {

std::string CommandLine(const std::vector<std::string>& argv) {
  std::string out = "demogym benchmark";
  for (const std::string& a : argv) out += " " + a;
  return out;
}

BenchmarkSuite SuiteOf(const Args& args, size_t positional_index) {
  if (args.Has("suite-file")) return LoadSuiteFile(*args.Get("suite-file"));
  if (args.positional().size() <= positional_index) {
    throw UsageError("benchmark run needs a SUITE (demogym benchmark list) or --suite-file");
  }
  try {
    return BuiltinSuite(args.positional()[positional_index]);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

void ListSuite(const BenchmarkSuite& s) {
  std::cout << s.name << " (version " << s.version << "): " << s.seeds << " seeds, protocols";
  for (const std::string& p : s.tasks.front().protocols) std::cout << " " << p;
  std::cout << "\n  learners:";
  for (const BenchmarkLearner& l : s.learners) std::cout << " " << l.name;
  std::cout << "\n";
  for (const BenchmarkTask& t : s.tasks) {
    std::cout << "  " << t.name << ": " << t.env_id << ", teacher " << t.teacher << ", " << t.init
              << " starts, label budgets";
    for (int b : t.budgets) std::cout << " " << b;
    std::cout << "\n";
    if (t.robustness.enabled()) {
      std::cout << "    robustness at budget " << t.budgets.at(t.robustness.budget_index) << " on "
                << t.robustness.protocol << ":";
      for (const BenchmarkAxis& a : t.robustness.axes) {
        std::cout << " " << a.option << " {";
        for (size_t i = 0; i < a.values.size(); ++i) {
          std::cout << (i > 0 ? ", " : "") << FormatOptionValue(a.values[i]);
        }
        std::cout << "}";
      }
      std::cout << "\n";
    }
  }
}

// --baseline: a file (a path that exists, or one ending in .json) or a
// shipped baseline's name.
nlohmann::json BaselineOf(const std::string& given) {
  if (std::filesystem::exists(given) ||
      (given.size() > 5 && given.compare(given.size() - 5, 5, ".json") == 0)) {
    std::ifstream in(given, std::ios::binary);
    if (!in) throw UsageError("--baseline " + given + ": no such file");
    std::ostringstream text;
    text << in.rdbuf();
    return ParseBenchmarkArchive(text.str(), given);
  }
  try {
    return BuiltinBaseline(given);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

std::string SuiteNameOf(const std::string& dir) {
  std::ifstream in(std::filesystem::path(dir) / "benchmark.json");
  const nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
  if (m.is_object() && m.contains("suite") && m["suite"].contains("name")) {
    return m["suite"]["name"];
  }
  return "imitation-v1";  // CompareWithBaseline says what DIR lacks
}

int ArchiveCommand(const Args& args) {
  if (args.positional().size() != 2) throw UsageError("benchmark archive takes one DIR");
  if (!args.Has("out")) throw UsageError("--out FILE.json is required");
  const std::string out = *args.Get("out");
  CheckOutput(args, "--out", out, OutputKind::kFile);
  const std::string bytes = PackBenchmarkArchive(args.positional()[1]);
  WriteFileAtomically(out, bytes, "benchmark archive");
  const nlohmann::json a = ParseBenchmarkArchive(bytes, out);
  std::cout << "archived " << a["cells"].size() << " cells and " << a["reference"].size()
            << " tasks' reference rows of " << args.positional()[1] << " to " << out << " ("
            << bytes.size() << " bytes)\n";
  return 0;
}

int UnpackCommand(const Args& args, const std::string& command_line) {
  if (args.positional().size() != 2) throw UsageError("benchmark unpack takes one ARCHIVE");
  if (!args.Has("out")) throw UsageError("--out DIR is required");
  const std::string out = *args.Get("out");
  CheckOutput(args, "--out", out, OutputKind::kKeptFolder);
  UnpackBenchmarkArchive(BaselineOf(args.positional()[1]), out);
  const nlohmann::json summary = BenchmarkSummary(out);
  WriteResults(out + "/summary.json", summary);
  WriteFileAtomically(out + "/summary.md",
                      BenchmarkMarkdown(summary, CurrentCommit(), command_line), "summary.md");
  std::cout << "unpacked " << args.positional()[1] << " to " << out << ": summary in " << out
            << "/summary.json and " << out << "/summary.md\n";
  return 0;
}

int CompareCommand(const Args& args, const std::string& command_line) {
  if (args.positional().size() != 2) throw UsageError("benchmark compare takes one DIR");
  const std::string dir = args.positional()[1];
  const std::string baseline_name = args.Has("baseline") ? *args.Get("baseline") : SuiteNameOf(dir);
  const nlohmann::json baseline = BaselineOf(baseline_name);
  const std::string stem = std::filesystem::path(baseline_name).stem().string();
  const std::string out = args.Has("out")
                              ? *args.Get("out")
                              : (std::filesystem::path(dir) / ("compare-" + stem)).string();
  const nlohmann::json summary = CompareWithBaseline(dir, baseline, out, command_line);

  if (args.Has("json")) {
    std::cout << summary.dump() << std::endl;
  } else {
    std::ifstream md(out + "/summary.md");
    std::cout << md.rdbuf() << "\nsummary in " << out << "/summary.json and " << out
              << "/summary.md\n";
  }
  WriteBenchmarkPage(out, args.Has("json") ? std::cerr : std::cout);
  return 0;
}

}  // namespace

int RunBenchmarkCommand(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  for (const char* f : {"suite-file", "learners", "tasks", "budgets", "seeds", "epochs", "shard",
                        "out", "baseline"}) {
    flags.push_back({f, true, false});
  }
  flags.push_back({"quick", false, false});
  flags.push_back({"force", false, false});
  flags.push_back({"no-robustness", false, false});
  const Args args(argv, flags);
  if (args.positional().empty()) {
    throw UsageError("give a subcommand: list, run, archive, unpack or compare");
  }
  const std::string sub = args.positional()[0];
  if (sub == "archive") return ArchiveCommand(args);
  if (sub == "unpack") return UnpackCommand(args, CommandLine(argv));
  if (sub == "compare") return CompareCommand(args, CommandLine(argv));
  if (sub == "list") {
    if (args.Has("suite-file")) {
      ListSuite(LoadSuiteFile(*args.Get("suite-file")));
    } else {
      const std::vector<std::string> baselines = BuiltinBaselineNames();
      for (const std::string& name : BuiltinSuiteNames()) {
        ListSuite(BuiltinSuite(name));
        if (std::find(baselines.begin(), baselines.end(), name) == baselines.end()) continue;
        const nlohmann::json b = BuiltinBaseline(name);
        const nlohmann::json& sel = b["selection"];
        std::cout << "  shipped baseline (benchmark compare): " << b["cells"].size()
                  << " cells, budget indices " << sel["budget_indices"].dump() << ", "
                  << sel["seeds"] << " seeds, epochs "
                  << (sel["epochs"] == 0 ? std::string("the suite's") : sel["epochs"].dump())
                  << "\n";
      }
    }
    return 0;
  }
  if (sub != "run") {
    throw UsageError("unknown subcommand '" + sub + "' (list, run, archive, unpack or compare)");
  }
  if (!args.Has("out")) throw UsageError("--out DIR is required");
  const BenchmarkSuite suite = SuiteOf(args, 1);
  BenchmarkSelection selection;
  if (args.Has("tasks")) selection.tasks = SplitNames(*args.Get("tasks"));
  if (args.Has("learners")) selection.learners = SplitNames(*args.Get("learners"));
  if (args.Has("budgets")) {
    for (double b : args.GetDoubleList("budgets")) {
      if (b != static_cast<int>(b)) throw UsageError("--budgets takes budget indices 0, 1, ...");
      selection.budget_indices.push_back(static_cast<int>(b));
    }
  }
  selection.seeds = static_cast<int>(args.GetInt("seeds", 0));
  if (args.Has("seeds") && selection.seeds < 1) throw UsageError("--seeds must be >= 1");
  selection.quick = args.Has("quick");
  selection.robustness = !args.Has("no-robustness");
  selection.epochs = static_cast<int>(args.GetInt("epochs", 0));
  try {
    selection = ResolveSelection(suite, selection);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  BenchmarkRunOptions options;
  if (args.Has("shard")) {
    const std::string text = *args.Get("shard");
    const size_t slash = text.find('/');
    int index = -1, count = 0;
    if (slash != std::string::npos) {
      std::istringstream i(text.substr(0, slash)), n(text.substr(slash + 1));
      i >> index;
      n >> count;
    }
    if (count < 1 || index < 0 || index >= count) {
      throw UsageError("--shard " + text + ": give I/N with 0 <= I < N, e.g. 0/4");
    }
    options.shard_index = index;
    options.shard_count = count;
  }
  options.progress = !args.Has("json");
  options.replace_other_run = args.Has("force");
  options.command_line = CommandLine(argv);
  Session session(args);
  const std::string out = *args.Get("out");
  const nlohmann::json summary = RunBenchmark(&session.client(), suite, selection, options, out);
  if (args.Has("json")) {
    std::cout << (summary.is_null() ? nlohmann::json{{"out", out}, {"shard", *args.Get("shard")}}
                                    : summary)
                     .dump()
              << std::endl;
  } else if (summary.is_null()) {
    std::cout << "shard " << *args.Get("shard") << " done in " << out
              << "; join the shards with demogym merge --benchmark\n";
  } else {
    std::cout << BenchmarkMarkdown(summary, CurrentCommit(), options.command_line)
              << "\nsummary in " << out << "/summary.json and " << out << "/summary.md\n";
  }
  if (!summary.is_null()) WriteBenchmarkPage(out, args.Has("json") ? std::cerr : std::cout);
  return 0;
}

}  // namespace cli
}  // namespace demogym
