// `demogym experiment`: one registered experiment (experiments/registry.h)
// end to end, imitation and identification alike, or --list; --seeds K runs
// it over K seeds and summarises the successes (experiments/seed_sweep.h).
#include <iomanip>
#include <iostream>

#include "cli/cli.h"
#include "experiments/registry.h"
#include "experiments/seed_sweep.h"

namespace demogym {
namespace cli {
namespace {

// The imitation table row (--json: the row, the seed's result, the out dir).
void PrintImitation(const Experiment& e, const nlohmann::json& results, const std::string& out,
                    bool json) {
  const nlohmann::json& row = results["row"];
  if (json) {
    nlohmann::json j = row;
    j["seed_result"] = e.seed_result;
    j["row"] = row;
    j["out"] = out;
    std::cout << j.dump() << std::endl;
    return;
  }
  std::cout
      << "| experiment | source result | target | grid36 | random:100,7 | final MSE | train s per "
         "restart |\n"
      << "| " << e.name << " | " << (e.seed_result.empty() ? "-" : e.seed_result) << " | "
      << (e.target_result.empty() ? "-" : e.target_result) << " | " << row.value("grid36", "-")
      << " | " << row.value("random:100,7", "-") << " | " << std::setprecision(4)
      << row["final_mse"].get<double>() << " | " << std::setprecision(3)
      << row["train_seconds_per_restart"].get<double>() << " |\n"
      << "results in " << out << "/results.json\n";
}

// The identification table rows beside the seed's numbers (--json: the rows,
// the summary as "seed_result", the seconds, the out dir).
void PrintIdentification(const Experiment& e, const nlohmann::json& results, const std::string& out,
                         bool json) {
  const nlohmann::json& rows = results["rows"];
  if (json) {
    const nlohmann::json j = {{"experiment", e.name},
                              {"source", e.source},
                              {"seed_result", e.summary},
                              {"rows", rows},
                              {"row", rows},
                              {"seconds", results["seconds"]},
                              {"out", out}};
    std::cout << j.dump() << std::endl;
    return;
  }
  std::cout << "| experiment | model | quantity | " << e.source << " | ours |\n";
  for (const nlohmann::json& r : rows) {
    std::cout << "| " << r["experiment"].get<std::string>() << " | "
              << r["model"].get<std::string>() << " | " << r["quantity"].get<std::string>() << " | "
              << r["seed"].get<std::string>() << " | " << r["ours"].get<std::string>() << " |\n";
  }
  std::cout << std::setprecision(3) << results["seconds"].get<double>() << " s; results in " << out
            << "/results.json\n";
}

// --seeds K: the sweep's progress per seed on stderr, then its table (or its
// document, --json); OUT/summary.json holds the document too.
void RunSweep(Client* client, const Experiment& experiment, const ExperimentRun& run, int seeds,
              const std::string& out, bool json) {
  const auto on_seed = [&run](const SeedRun& r) {
    if (!run.progress) return;
    std::cerr << "seeds: seed " << r.seed << " done in " << std::setprecision(3) << r.seconds
              << " s:";
    for (const std::string& protocol : run.protocols) {
      std::cerr << " " << protocol << " " << r.results["row"].value(protocol, "-");
    }
    std::cerr << "\n";
  };
  const SeedSweep sweep = RunSeedSweep(client, experiment, run, seeds, out, on_seed);
  if (json) {
    std::cout << sweep.document.dump() << std::endl;
    return;
  }
  std::cout << experiment.name << " over " << seeds << " seeds ("
            << (experiment.seed_result.empty() ? "no source result"
                                               : "source result " + experiment.seed_result)
            << ")\n"
            << FormatSeedTable(sweep.runs, sweep.summaries) << "results in " << out
            << "/seed_<s>/results.json, summary in " << out << "/summary.json\n";
}

}  // namespace

std::string ExperimentUsage() {
  // the names, wrapped at 80 columns
  std::string names = "Experiments:";
  size_t line_start = 0;
  for (const Experiment& e : BuiltinExperiments().experiments()) {
    if (names.size() - line_start + e.name.size() + 2 > 80) {
      names += "\n";
      line_start = names.size();
    }
    names += " " + e.name + ",";
  }
  names.back() = ';';
  return "usage: demogym experiment NAME [--out DIR] [--seed S] [--epochs E] [--quick]\n"
         "                               [--force] [--quiet] [common flags]\n"
         "       demogym experiment NAME --seeds K [--seed-index I] [--seed S] [--out DIR]\n"
         "                               [--epochs E] [--force] [--quiet] [common flags]\n"
         "       demogym experiment --list\n"
         "\n"
         "Runs an experiment end to end (docs/design.md §8) and prints its table\n"
         "row(s) beside the source's numbers; writes DIR/dataset and DIR/results.json\n"
         "(python3 -m demogym.report DIR draws the pictures).\n"
         "  imitation       collect the demonstrations, train by behavioural cloning,\n"
         "                  evaluate on grid36 and random:100,7; DIR/policy.json\n"
         "  identification  collect identification data, fit and validate the\n"
         "                  source's models; DIR/<model>.json, DIR/predictions.json\n"
         "  --out DIR       the results folder (default out/NAME); its parents are\n"
         "                  created; a non-empty DIR is replaced only with --force\n"
         "  --seed S        collection and training seed (default 0)\n"
         "  --epochs E      training epochs (default 0: the experiment's own)\n"
         "  --quick         identification: the tests' short version (default off)\n"
         "  --seeds K       run an imitation (or dagger) experiment K times (default:\n"
         "                  once), collection and training seeded s = S + 1000 i,\n"
         "                  i < K (evaluation seeds fixed; --seed s alone repeats\n"
         "                  one), in DIR/seed_<s>/; prints every seed's row and, per\n"
         "                  protocol, the median [min-max] and the interquartile mean\n"
         "                  of the successes and a Wilson 95 % interval on the pooled\n"
         "                  episodes; DIR/summary.json holds them\n"
         "  --seed-index I  with --seeds K: seed I's run alone, in DIR/seed_<s>/ as the\n"
         "                  sweep would (one Slurm array task; default: every seed);\n"
         "                  `demogym merge --experiments --out DIR DIR/seed_*` writes\n"
         "                  the sweep's summary from the K parts\n"
         "  --force         replace a non-empty --out (with --seed-index: its\n"
         "                  seed_<s> folder) (default: refuse)\n"
         "  --quiet         no progress lines (default: on stderr)\n"
         "  --list          list the experiments with their sources and results\n"
         "                  instead of running one (default: run NAME)\n" +
         names +
         " --list describes them.\n"
         "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
         "demogym --help.\n";
}

int RunExperimentCommand(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  for (const char* name : {"out", "seed", "seeds", "epochs", "seed-index"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"list", false, false});
  flags.push_back({"quick", false, false});
  flags.push_back({"force", false, false});
  flags.push_back({"quiet", false, false});
  const Args args(argv, flags);
  const ExperimentRegistry& registry = BuiltinExperiments();
  if (args.Has("list")) {
    for (const Experiment& e : registry.experiments()) {
      std::cout << e.name << "  " << ListLine(e) << "\n";
    }
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("experiment takes one NAME (or --list)");
  const Experiment* found = registry.FindOrNull(args.positional()[0]);
  const bool identification = found != nullptr && found->kind == ExperimentKind::kIdentification;
  if (args.Has("quick") && !identification) {
    throw UsageError("--quick is for the sysid-* experiments");
  }
  const int64_t seeds = args.GetInt("seeds", 0);
  if (args.Has("seeds") && (seeds < 1 || seeds > 100)) {
    throw UsageError("--seeds: the number of seeds, a whole number in [1, 100]");
  }
  if (args.Has("seeds") && identification) {
    // identification rows are model errors with their own units, not
    // success counts: no pooled interval and no common scale to summarise
    throw UsageError("--seeds is for experiments scored by successes (grid36, random:100,7); " +
                     found->name +
                     " is an identification experiment: run it once per --seed S instead");
  }
  const Experiment& experiment = registry.Find(args.positional()[0]);  // NotFound lists them
  ExperimentRun run;
  run.quick = args.Has("quick");
  run.progress = !args.Has("quiet");
  run.seed = args.GetUint64("seed", 0);
  const int64_t epochs = args.GetInt("epochs", 0);
  if (identification && (epochs < 0 || epochs > 100000)) {
    throw UsageError("--epochs must be in [0, 100000]");
  }
  run.epochs = static_cast<int>(epochs);
  const std::string out = args.Get("out").value_or("out/" + experiment.name);
  if (args.Has("seed-index") && !args.Has("seeds")) {
    throw UsageError("--seed-index I needs --seeds K (seed I of a K-seed sweep)");
  }
  const int64_t seed_index = args.GetInt("seed-index", 0);
  if (args.Has("seed-index") && (seed_index < 0 || seed_index >= seeds)) {
    throw UsageError("--seed-index must be in [0, K) for --seeds K");
  }
  // before the work: the results folder can be written and holds no other
  // run's results (unless --force); one seed of a sweep owns DIR/seed_<s>
  if (args.Has("seed-index")) {
    const uint64_t seed = run.seed + static_cast<uint64_t>(seed_index) * kSeedStride;
    CheckOutput(args, "--out", out + "/seed_" + std::to_string(seed), OutputKind::kKeptFolder);
  } else {
    CheckOutput(args, "--out", out, OutputKind::kKeptFolder);
  }
  Session session(args);
  if (args.Has("seed-index")) {
    // one seed of the sweep, where the sweep writes it; merge --experiments sums them
    const SeedRun r = RunSweepSeed(&session.client(), experiment, run, static_cast<int>(seed_index),
                                   static_cast<int>(seeds), out);
    if (args.Has("json")) {
      std::cout << r.results.dump() << std::endl;
      return 0;
    }
    std::cout << experiment.name << " seed " << r.seed << " (" << seed_index + 1 << " of " << seeds
              << "):";
    for (const std::string& protocol : run.protocols) {
      std::cout << " " << protocol << " " << r.results["row"].value(protocol, "-");
    }
    std::cout << "; results in " << r.out_dir << "/results.json\n";
    return 0;
  }
  if (args.Has("seeds")) {
    RunSweep(&session.client(), experiment, run, static_cast<int>(seeds), out, args.Has("json"));
    return 0;
  }
  const nlohmann::json results = RunExperiment(&session.client(), experiment, run, out);
  if (identification) {
    PrintIdentification(experiment, results, out, args.Has("json"));
  } else {
    PrintImitation(experiment, results, out, args.Has("json"));
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
