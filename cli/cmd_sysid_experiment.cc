// `demogym experiment sysid-...`: the identification experiments of
// experiments/sysid_experiments.h, dispatched from RunExperimentCommand.
#include <iomanip>
#include <iostream>

#include "cli/cli.h"
#include "experiments/sysid_experiments.h"

namespace demogym {
namespace cli {

std::vector<FlagSpec> SysidExperimentFlags() { return {{"quick", false, false}}; }

bool IsSysidExperiment(const std::string& name) { return FindSysidExperiment(name) != nullptr; }

void ListSysidExperiments(std::ostream& out) {
  for (const SysidExperimentSpec& s : SysidExperiments()) {
    out << s.name << "  " << s.source << ": " << s.summary << "\n";
  }
}

int RunSysidExperimentCommand(const Args& args) {
  const SysidExperimentSpec& spec = *FindSysidExperiment(args.positional()[0]);
  SysidExperimentOverrides overrides;
  overrides.quick = args.Has("quick");
  overrides.seed = args.GetUint64("seed", 0);
  const int64_t epochs = args.GetInt("epochs", 0);
  if (epochs < 0 || epochs > 100000) throw UsageError("--epochs must be in [0, 100000]");
  overrides.epochs = static_cast<int>(epochs);
  const std::string out = args.Get("out").value_or("out/" + spec.name);
  Session session(args);
  const nlohmann::json results = RunSysidExperiment(&session.client(), spec, overrides, out);
  const nlohmann::json& rows = results["rows"];
  if (args.Has("json")) {
    nlohmann::json j = {{"experiment", spec.name},
                        {"source", spec.source},
                        {"seed_result", spec.summary},
                        {"rows", rows},
                        {"row", rows},
                        {"seconds", results["seconds"]},
                        {"out", out}};
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << "| experiment | model | quantity | " << spec.source << " | ours |\n";
    for (const nlohmann::json& r : rows) {
      std::cout << "| " << r["experiment"].get<std::string>() << " | "
                << r["model"].get<std::string>() << " | " << r["quantity"].get<std::string>()
                << " | " << r["seed"].get<std::string>() << " | " << r["ours"].get<std::string>()
                << " |\n";
    }
    std::cout << std::setprecision(3) << results["seconds"].get<double>() << " s; results in "
              << out << "/results.json\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
