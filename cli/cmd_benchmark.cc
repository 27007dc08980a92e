// `demogym benchmark`: the success-rate benchmark of imitation learners
// (experiments/benchmark/benchmark.h, docs/design.md §8.8): list the suites,
// run one (whole or a shard) into OUT with its summary.
#include <iostream>
#include <sstream>

#include "cli/cli.h"
#include "experiments/benchmark/benchmark.h"
#include "experiments/benchmark/suite.h"

namespace demogym {
namespace cli {

const char kBenchmarkUsage[] =
    "usage: demogym benchmark list [--suite-file FILE.json]\n"
    "       demogym benchmark run SUITE [--learners a,b] [--tasks a,b] [--budgets I,J]\n"
    "                             [--seeds K] [--quick] [--epochs N] [--no-robustness]\n"
    "                             [--shard I/N] --out DIR\n"
    "       demogym benchmark run --suite-file FILE.json ... --out DIR\n"
    "\n"
    "Runs a benchmark suite (built in: imitation-v1): every (task, learner, label\n"
    "budget, seed) cell collects at most its budget of teacher labels, trains the\n"
    "learner and scores it on the task's protocols; the reference rows (teacher,\n"
    "zero action, uniform random) are scored too. DIR gets one run.json per cell\n"
    "(DIR/runs/TASK/LEARNER/bBUDGET/seed_S/), DIR/reference/TASK.json,\n"
    "DIR/summary.json (per-cell statistics, across-task IQM, mean, median and\n"
    "optimality gap with bootstrap 95 % intervals, probability of improvement,\n"
    "performance profiles, success against labels) and DIR/summary.md.\n"
    "Robustness: the cells at each task's robustness budget (the largest) also\n"
    "run the task's axes (physical parameters, sensor noise, action delay; each\n"
    "swept over fixed steps on grid36) into robustness.json beside run.json, the\n"
    "reference rows into DIR/reference/TASK.robustness.json; the summary gets\n"
    "each learner's robustness score (mean over the axes of the mean success\n"
    "over the steps) with its bootstrap 95 % interval.\n"
    "A cell whose run.json exists in DIR is kept, so a stopped run resumes; its\n"
    "axes are run from the policy in run.json when robustness.json is missing or\n"
    "was made with other axes (no training again).\n"
    "--budgets takes budget indices (0 = the smallest of each task).\n"
    "--quick: the suite's quick budget, 2 seeds and its quick epoch count, no axes.\n"
    "--shard I/N: only work items j with j mod N = I; join the N directories\n"
    "with `demogym merge --benchmark --out DIR PART...`.\n"
    "  --suite-file FILE  a suite file instead of a built-in SUITE (default: none)\n"
    "  --learners a,b     the learners to run (default: all of the suite's)\n"
    "  --tasks a,b        the tasks to run (default: all of the suite's)\n"
    "  --budgets I,J      budget indices, 0 = the smallest (default: all three)\n"
    "  --seeds K          seeds per cell (default: the suite's, 5 for imitation-v1)\n"
    "  --quick            the quick budget, 2 seeds, the quick epochs (default: off)\n"
    "  --epochs N         training epochs of every cell (default: the suite's)\n"
    "  --no-robustness    skip the robustness axes in a full run (default: run them)\n"
    "  --shard I/N        only work items j with j mod N = I (default: all)\n"
    "  --out DIR          the results folder (required); a stopped run resumes there\n";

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

}  // namespace

int RunBenchmarkCommand(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  for (const char* f :
       {"suite-file", "learners", "tasks", "budgets", "seeds", "epochs", "shard", "out"}) {
    flags.push_back({f, true, false});
  }
  flags.push_back({"quick", false, false});
  flags.push_back({"no-robustness", false, false});
  const Args args(argv, flags);
  if (args.positional().empty()) throw UsageError("give a subcommand: list or run");
  const std::string sub = args.positional()[0];
  if (sub == "list") {
    if (args.Has("suite-file")) {
      ListSuite(LoadSuiteFile(*args.Get("suite-file")));
    } else {
      for (const std::string& name : BuiltinSuiteNames()) ListSuite(BuiltinSuite(name));
    }
    return 0;
  }
  if (sub != "run") throw UsageError("unknown subcommand '" + sub + "' (list or run)");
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
  return 0;
}

}  // namespace cli
}  // namespace demogym
