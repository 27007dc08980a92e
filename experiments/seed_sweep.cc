#include "experiments/seed_sweep.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/status.h"
#include "experiments/registry.h"
#include "experiments/results_file.h"
#include "learners/json_file.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool AllDigits(const std::string& s) {
  if (s.empty() || s.size() > 9) return false;  // fits an int
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

std::string Number(const char* format, double x) {
  char text[64];
  std::snprintf(text, sizeof(text), format, x);
  return text;
}

}  // namespace

SuccessFraction ParseSuccessFraction(const std::string& text) {
  const size_t slash = text.find('/');
  const std::string k = text.substr(0, slash);
  const std::string n = slash == std::string::npos ? "" : text.substr(slash + 1);
  if (!AllDigits(k) || !AllDigits(n)) {
    throw InvalidArgument("'" + text + "' is not a success fraction k/n");
  }
  SuccessFraction f{std::stoi(k), std::stoi(n)};
  if (f.episodes < 1 || f.successes > f.episodes) {
    throw InvalidArgument("'" + text + "' is not a success fraction k/n with 0 <= k <= n, n >= 1");
  }
  return f;
}

std::vector<ProtocolSummary> SummariseSeeds(const std::vector<json>& rows,
                                            const std::vector<std::string>& protocols) {
  if (rows.empty()) throw InvalidArgument("a seed summary needs at least one row");
  std::vector<ProtocolSummary> out;
  for (const std::string& protocol : protocols) {
    ProtocolSummary s;
    s.protocol = protocol;
    std::vector<double> successes;
    for (size_t i = 0; i < rows.size(); ++i) {
      const auto it = rows[i].find(protocol);
      if (it == rows[i].end() || !it->is_string()) {
        throw InvalidArgument("row " + std::to_string(i) + " has no \"" + protocol +
                              "\" fraction (k/n)");
      }
      try {
        s.per_seed.push_back(ParseSuccessFraction(it->get<std::string>()));
      } catch (const Error& e) {
        throw InvalidArgument("row " + std::to_string(i) + ", " + protocol + ": " + e.what());
      }
      successes.push_back(s.per_seed.back().successes);
      s.pooled_successes += s.per_seed.back().successes;
      s.pooled_episodes += s.per_seed.back().episodes;
    }
    s.median = Median(successes);
    s.min = Min(successes);
    s.max = Max(successes);
    s.iqm = InterquartileMean(successes);
    s.wilson95 = WilsonInterval(s.pooled_successes, s.pooled_episodes);
    out.push_back(std::move(s));
  }
  return out;
}

json SummaryToJson(const ProtocolSummary& s) {
  json successes = json::array(), episodes = json::array();
  for (const SuccessFraction& f : s.per_seed) {
    successes.push_back(f.successes);
    episodes.push_back(f.episodes);
  }
  return {{"successes", successes},
          {"episodes", episodes},
          {"median", s.median},
          {"min", s.min},
          {"max", s.max},
          {"iqm", s.iqm},
          {"pooled", std::to_string(s.pooled_successes) + "/" + std::to_string(s.pooled_episodes)},
          {"wilson95", {s.wilson95.low, s.wilson95.high}}};
}

std::string SummaryLine(const ProtocolSummary& s) {
  std::ostringstream line;
  line << s.protocol << ": median " << Number("%g", s.median) << " [" << Number("%g", s.min)
       << "\u2013" << Number("%g", s.max) << "], IQM " << Number("%.2f", s.iqm) << ", Wilson 95 % ["
       << Number("%.3f", s.wilson95.low) << ", " << Number("%.3f", s.wilson95.high) << "] over "
       << s.per_seed.size() << " seeds (pooled " << s.pooled_successes << "/" << s.pooled_episodes
       << ")";
  return line.str();
}

std::string FormatSeedTable(const std::vector<SeedRun>& runs,
                            const std::vector<ProtocolSummary>& summaries) {
  std::ostringstream table;
  table << "| seed |";
  for (const ProtocolSummary& s : summaries) table << " " << s.protocol << " |";
  table << " final MSE | train s per restart | seconds |\n";
  for (const SeedRun& r : runs) {
    const json& row = r.results.at("row");
    table << "| " << r.seed << " |";
    for (const ProtocolSummary& s : summaries) table << " " << row.value(s.protocol, "-") << " |";
    const auto number = [&row](const char* key, const char* format) {
      return row.contains(key) && row[key].is_number() ? Number(format, row[key].get<double>())
                                                       : std::string("-");
    };
    table << " " << number("final_mse", "%.4g") << " | "
          << number("train_seconds_per_restart", "%.3g") << " | " << Number("%.1f", r.seconds)
          << " |\n";
  }
  for (const ProtocolSummary& s : summaries) table << SummaryLine(s) << "\n";
  return table.str();
}

json SweepToJson(const Experiment& experiment, const std::vector<SeedRun>& runs,
                 const std::vector<ProtocolSummary>& summaries, const std::string& out_dir) {
  json seeds = json::array(), per_seed = json::array(), protocols = json::array();
  double seconds = 0;
  for (const SeedRun& r : runs) {
    seeds.push_back(r.seed);
    per_seed.push_back(
        {{"seed", r.seed}, {"out", r.out_dir}, {"seconds", r.seconds}, {"row", r.results["row"]}});
    seconds += r.seconds;
  }
  json summary = json::object();
  for (const ProtocolSummary& s : summaries) {
    protocols.push_back(s.protocol);
    summary[s.protocol] = SummaryToJson(s);
  }
  return {{"experiment", experiment.name},
          {"kind", runs.empty() ? json(nullptr) : runs.front().results.value("kind", json())},
          {"source", experiment.source},
          {"seed_result", experiment.seed_result},
          {"target_result", experiment.target_result},
          {"seeds", seeds},
          {"protocols", protocols},
          {"runs", per_seed},
          {"summary", summary},
          {"seconds", seconds},
          {"out", out_dir}};
}

SeedRun RunSweepSeed(Client* client, const Experiment& experiment, const ExperimentRun& run,
                     int index, int seeds, const std::string& out_dir) {
  if (seeds < 1) throw InvalidArgument("a seed sweep needs at least one seed");
  if (index < 0 || index >= seeds) {
    throw InvalidArgument("--seed-index " + std::to_string(index) + " is not one of the " +
                          std::to_string(seeds) + " seeds 0.." + std::to_string(seeds - 1));
  }
  if (experiment.kind == ExperimentKind::kIdentification) {
    throw InvalidArgument("'" + experiment.name +
                          "' is an identification experiment: its rows are model errors, not "
                          "success counts, so there is nothing to pool over seeds");
  }
  // one whole pipeline per seed: collection and training seeded s
  ExperimentRun seeded = run;
  seeded.seed = run.seed + static_cast<uint64_t>(index) * kSeedStride;
  SeedRun r;
  r.seed = seeded.seed;
  r.out_dir = (fs::path(out_dir) / ("seed_" + std::to_string(r.seed))).string();
  if (run.progress) {
    std::fprintf(stderr, "seeds: %s seed %llu (%d of %d)\n", experiment.name.c_str(),
                 static_cast<unsigned long long>(r.seed), index + 1, seeds);
  }
  const auto start = std::chrono::steady_clock::now();
  r.results = RunExperiment(client, experiment, seeded, r.out_dir);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!r.results.contains("row") || !r.results["row"].is_object()) {
    throw InvalidArgument("'" + experiment.name + "' gives no results row to summarise");
  }
  SummariseSeeds({r.results["row"]}, run.protocols);  // a row without fractions fails early
  WriteResults((fs::path(r.out_dir) / kSeedRunFile).string(), {{"experiment", experiment.name},
                                                               {"seeds", seeds},
                                                               {"seed_index", index},
                                                               {"seed", r.seed},
                                                               {"out", r.out_dir},
                                                               {"seconds", r.seconds}});
  return r;
}

SeedSweep RunSeedSweep(Client* client, const Experiment& experiment, const ExperimentRun& run,
                       int seeds, const std::string& out_dir,
                       const std::function<void(const SeedRun&)>& on_seed) {
  if (seeds < 1) throw InvalidArgument("a seed sweep needs at least one seed");
  SeedSweep sweep;
  std::vector<json> rows;
  for (int i = 0; i < seeds; ++i) {
    sweep.runs.push_back(RunSweepSeed(client, experiment, run, i, seeds, out_dir));
    rows.push_back(sweep.runs.back().results["row"]);
    if (on_seed) on_seed(sweep.runs.back());
  }
  sweep.summaries = SummariseSeeds(rows, run.protocols);
  sweep.document = SweepToJson(experiment, sweep.runs, sweep.summaries, out_dir);
  WriteResults((fs::path(out_dir) / "summary.json").string(), sweep.document);
  return sweep;
}

SeedSweep SummariseSeedParts(const std::vector<std::string>& part_dirs,
                             const std::vector<std::string>& protocols,
                             const std::string& out_dir) {
  if (part_dirs.empty()) throw InvalidArgument("a seed summary needs at least one part");
  // every part by its seed index
  std::map<int, std::pair<json, std::string>> parts;
  std::string name;
  int seeds = 0;
  for (const std::string& dir : part_dirs) {
    const fs::path file = fs::path(dir) / kSeedRunFile;
    const json part = ReadJsonFile(file.string(), "seed part",
                                   "run `demogym experiment NAME --seeds K --seed-index I`");
    if (!part.contains("seed_index") || !part.contains("seeds") || !part.contains("experiment")) {
      throw InvalidArgument(file.string() + " is not a seed sweep's part file");
    }
    if (parts.empty()) {
      name = part["experiment"].get<std::string>();
      seeds = part["seeds"].get<int>();
    }
    for (const auto& [field, value] : {std::pair<const char*, json>{"experiment", json(name)},
                                       std::pair<const char*, json>{"seeds", json(seeds)}}) {
      if (part[field] != value) {
        throw InvalidArgument("cannot merge: the parts disagree on " + std::string(field) + ": " +
                              part_dirs.front() + " has " + value.dump() + ", " + dir + " has " +
                              part[field].dump());
      }
    }
    const int index = part["seed_index"].get<int>();
    const auto [it, fresh] = parts.emplace(index, std::make_pair(part, dir));
    if (!fresh) {
      throw InvalidArgument("cannot merge overlapping parts: " + it->second.second + " and " + dir +
                            " are both seed index " + std::to_string(index));
    }
  }
  for (int i = 0; i < seeds; ++i) {
    if (parts.count(i) == 0) {
      throw InvalidArgument("cannot merge: seed index " + std::to_string(i) + " of " +
                            std::to_string(seeds) + " is missing");
    }
  }
  if (static_cast<int>(parts.size()) != seeds) {
    throw InvalidArgument("cannot merge: a seed index beyond the sweep's " + std::to_string(seeds) +
                          " seeds");
  }
  // the runs in seed order, as RunSeedSweep keeps them
  SeedSweep sweep;
  std::vector<json> rows;
  for (const auto& [index, part] : parts) {
    SeedRun r;
    r.seed = part.first["seed"].get<uint64_t>();
    r.out_dir = part.first["out"].get<std::string>();
    r.seconds = part.first["seconds"].get<double>();
    r.results = ReadJsonFile((fs::path(part.second) / "results.json").string(), "results file",
                             "the seed's run writes it");
    rows.push_back(r.results.at("row"));
    sweep.runs.push_back(std::move(r));
  }
  sweep.summaries = SummariseSeeds(rows, protocols);
  Experiment experiment;
  experiment.name = name;
  const ExperimentRegistry& registry = BuiltinExperiments();
  if (const Experiment* found = registry.FindOrNull(name)) experiment = *found;
  sweep.document = SweepToJson(experiment, sweep.runs, sweep.summaries, out_dir);
  WriteResults((fs::path(out_dir) / "summary.json").string(), sweep.document);
  return sweep;
}

}  // namespace demogym
