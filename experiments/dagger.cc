#include "experiments/dagger.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <utility>

#include "clients/cpp/demonstrations.h"
#include "core/files.h"
#include "core/status.h"
#include "experiments/imitation.h"
#include "experiments/results_file.h"
#include "learners/behavioural_cloning.h"
#include "learners/dataset.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr uint64_t kCollectionBase = 1000000;  // B = kCollectionBase (1 + seed)
constexpr uint64_t kRoundStride = 1000;        // round r's episodes start at B + 1000 r

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A whole finite number.
bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  std::istringstream in(text);
  in >> *value;
  return !in.fail() && in.eof() && std::isfinite(*value);
}

// The options of the execution protocol: the collection's without the
// actuator disturbance (sensor noise stays).
Options ExecutionOptions(const Options& collection) {
  Options out = collection;
  out.erase("actuator_noise_power");
  out.erase("actuator_noise_hold_s");
  return out;
}

struct Score {
  std::string protocol;
  int successes = 0;
  int episodes = 0;
  nlohmann::json per_episode;  // with `env`: the outcomes and their trajectories
};

// With `env`, the episodes' trajectories too (the report's video).
Score Evaluate(Client* client, const DaggerSpec& spec, std::shared_ptr<const Policy> policy,
               const std::string& protocol, const EnvSpec* env = nullptr) {
  EvaluationJob eval;
  eval.env_id = spec.env_id;
  eval.options = ExecutionOptions(spec.env_options);
  eval.policy = std::move(policy);
  eval.protocol = protocol;
  eval.return_trajectories = env != nullptr;
  const v1::EvaluateReply r = EvaluateOnServer(client, eval);
  Score s{protocol, static_cast<int>(r.successes()), static_cast<int>(r.episodes()), nullptr};
  if (env != nullptr) s.per_episode = OutcomesToJson(r, env->state_dim, env->action_space.dim());
  return s;
}

// The spec of `env_id` as the server lists it.
EnvSpec ListedSpec(Client* client, const std::string& env_id) {
  for (EnvSpec& spec : client->ListEnvs().envs) {
    if (spec.id == env_id) return spec;
  }
  throw NotFound("the server does not list env '" + env_id + "'");
}

json OptionNumber(const Options& options, const char* name) {
  const auto it = options.find(name);
  if (it == options.end() || !std::holds_alternative<double>(it->second)) return 0.0;
  return std::get<double>(it->second);
}

// What a round leaves for the rounds after it and for the result.
struct RoundOutcome {
  json record;  // its entry of rounds.json
  std::shared_ptr<const Policy> policy;
  std::vector<Trajectory> episodes;  // its new episodes
  int validation_successes = 0;
  int samples = 0;  // teacher-labelled, aggregated
  double train_mse = 0;
  double train_seconds = 0;
  int restarts = 1;
  int epochs = 0;
};

// round_<r>/round.json, written last in a round: the job, rounds.json's
// entry and the training figures the result needs.
constexpr char kRoundMarker[] = "round.json";

void WriteRoundMarker(const fs::path& dir, const json& job, const RoundOutcome& o) {
  const json marker = {{"job", job},
                       {"record", o.record},
                       {"train_seconds", o.train_seconds},
                       {"restarts", o.restarts},
                       {"epochs", o.epochs}};
  WriteFileAtomically((dir / kRoundMarker).string(), marker.dump() + "\n", "DAgger round");
}

// The round in `dir` when it is complete and of the job `job`: its marker,
// dataset and policy read back (the same numbers as when it ran: HDF5 keeps
// the doubles, policy.json their shortest exact decimal form).
std::optional<RoundOutcome> LoadCompleteRound(const fs::path& dir, const json& job) {
  std::ifstream in(dir / kRoundMarker);
  if (!in) return std::nullopt;
  const json marker = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (marker.is_discarded() || !marker.is_object() || marker.value("job", json()) != job) {
    return std::nullopt;
  }
  try {
    RoundOutcome o;
    o.record = marker.at("record");
    o.train_seconds = marker.at("train_seconds").get<double>();
    o.restarts = marker.at("restarts").get<int>();
    o.epochs = marker.at("epochs").get<int>();
    o.validation_successes = o.record.at("validation").at("successes").get<int>();
    o.samples = o.record.at("teacher_labelled_samples").get<int>();
    o.train_mse = o.record.at("train_mse").get<double>();
    o.episodes = ReadDataset((dir / "dataset").string()).episodes;
    o.policy = std::make_shared<const Policy>(LoadPolicy((dir / "policy.json").string()));
    return o;
  } catch (const std::exception&) {
    return std::nullopt;  // damaged: the round runs again
  }
}

// Runs round r into `dir`: its new episodes (with the round r-1 `pupil`;
// the collection journalled in dir/dataset.journal, so that a killed run
// resumes it by episode), the retraining on `previous` + the new episodes
// and the validation. Writes dir/dataset and dir/policy.json.
RoundOutcome RunRound(Client* client, const DaggerSpec& spec, const BetaSchedule& schedule, int r,
                      const fs::path& dir, const std::shared_ptr<const Policy>& pupil,
                      const std::vector<Trajectory>& previous) {
  const auto start = Clock::now();
  std::error_code ec;
  fs::create_directories(dir, ec);
  const double beta = schedule.Beta(r);  // 1 in round 0: the teacher's demonstrations

  // 1. this round's new episodes: the initial data, or the pupil in the loop
  Dataset fresh;
  if (r == 0 && !spec.init_data_dir.empty()) {
    fresh = ReadDataset(spec.init_data_dir);
  } else {
    DemonstrationJob job;
    job.env_id = spec.env_id;
    job.options = spec.env_options;
    job.teacher_id = spec.teacher;
    job.teacher_options = spec.teacher_options;
    job.episodes = r == 0 ? spec.init_episodes : spec.episodes_per_round;
    job.seed = kCollectionBase * (1 + spec.seed) + kRoundStride * r;
    job.init = r == 0 ? spec.init : "random";
    job.duration_s = r == 0 ? spec.init_duration_s : spec.duration_s;
    job.pupil = r == 0 ? nullptr : pupil;
    job.beta = beta;
    job.progress = false;
    job.journal_dir = JournalDirFor((dir / "dataset").string());
    Demonstrations demos = CollectDemonstrations(client, job);
    if (demos.resumed_episodes > 0 && spec.progress) {
      std::fprintf(stderr, "dagger: round %d resumed its collection after %d/%d episodes\n", r,
                   demos.resumed_episodes, job.episodes);
    }
    fresh = DatasetOfDemonstrations(spec.dataset_id, job, std::move(demos),
                                    {{"dagger_round", r},
                                     {"beta", job.beta},
                                     {"env_options", OptionsToJson(spec.env_options)}});
  }
  WriteDataset((dir / "dataset").string(), fresh);
  RemoveJournal(JournalDirFor((dir / "dataset").string()));
  const int samples = fresh.total_steps();
  const double collect_seconds = SecondsSince(start);

  // 2. retrain on the aggregate: round 0 fresh (best of the restarts by
  // training MSE); later rounds' candidates are the warm start from round
  // r-1 and round_restarts - 1 fresh starts, each validated (3.)
  Dataset all = fresh;
  all.episodes = previous;
  all.episodes.insert(all.episodes.end(), fresh.episodes.begin(), fresh.episodes.end());
  const int candidates = r == 0 ? 1 : spec.round_restarts;
  // the observation convention the data were collected under (docs/design.md §7.4)
  const Options convention =
      ObservationConvention(ListedSpec(client, spec.env_id), spec.env_options);
  const std::string validation = "random:" + std::to_string(spec.validation_episodes) + "," +
                                 std::to_string(kDaggerValidationSeed);
  std::optional<BcResult> trained;
  std::shared_ptr<const Policy> policy;
  Score v;
  double train_seconds = 0;
  for (int c = 0; c < candidates; ++c) {
    BcOptions bc;
    bc.hidden = spec.hidden;
    bc.inputs = spec.inputs;
    bc.target = spec.target;
    bc.goal = spec.goal;
    bc.seed = spec.seed + 100 * static_cast<uint64_t>(r) + static_cast<uint64_t>(c);
    const bool warm = r > 0 && c == 0;
    bc.epochs = warm && spec.round_epochs > 0 ? spec.round_epochs : spec.epochs;
    bc.restarts = r == 0 ? spec.restarts : 1;
    bc.net_init = spec.net_init;
    if (warm) bc.warm_start = &pupil->net;
    BcResult candidate = TrainBehaviouralCloning(all, bc);
    train_seconds += candidate.train_seconds;
    candidate.policy.env_id = spec.env_id;
    candidate.policy.observation_options = convention;
    auto candidate_policy = std::make_shared<const Policy>(candidate.policy);

    // 3. validation (chooses the candidate and the round)
    const Score cv = Evaluate(client, spec, candidate_policy, validation);
    if (!trained.has_value() || cv.successes > v.successes) {
      trained = std::move(candidate);
      policy = std::move(candidate_policy);
      v = cv;
    }
  }
  SavePolicy((dir / "policy.json").string(), *policy);

  const double seconds = SecondsSince(start);
  RoundOutcome o;
  o.record = {{"round", r},
              {"beta", beta},
              {"episodes", fresh.episodes.size()},
              {"samples", samples},
              {"teacher_labelled_samples", trained->samples},
              {"train_mse", trained->training.mse_final},
              {"validation",
               {{"protocol", v.protocol}, {"successes", v.successes}, {"episodes", v.episodes}}},
              {"seconds", seconds},
              {"policy", "round_" + std::to_string(r) + "/policy.json"},
              {"dataset", "round_" + std::to_string(r) + "/dataset"}};
  std::string grid_text;  // grid36 for the picture only: not timed, never chooses
  if (spec.grid36) {
    const Score g = Evaluate(client, spec, policy, "grid36");
    o.record["grid36"] = {{"successes", g.successes}, {"episodes", g.episodes}};
    grid_text = ", grid36 " + std::to_string(g.successes) + "/" + std::to_string(g.episodes);
  }
  if (spec.progress) {
    std::fprintf(stderr,
                 "dagger: round %d beta %.3g: %d new samples (%d labelled), collect %.2f s, "
                 "train %.2f s (mse %.4g), validation %d/%d%s, %.2f s\n",
                 r, beta, samples, trained->samples, collect_seconds, train_seconds,
                 trained->training.mse_final, v.successes, v.episodes, grid_text.c_str(), seconds);
  }
  o.policy = policy;
  o.episodes = std::move(fresh.episodes);
  o.validation_successes = v.successes;
  o.samples = trained->samples;
  o.train_mse = trained->training.mse_final;
  o.train_seconds = train_seconds;
  o.restarts = r == 0 ? spec.restarts : candidates;
  o.epochs = trained->training.epochs;
  return o;
}

}  // namespace

nlohmann::json DaggerJobFingerprint(const DaggerSpec& spec) {
  return {{"env_id", spec.env_id},
          {"teacher", spec.teacher},
          {"env_options", OptionsToJson(spec.env_options)},
          {"teacher_options", OptionsToJson(spec.teacher_options)},
          {"init_data_dir", spec.init_data_dir},
          {"init_episodes", spec.init_episodes},
          {"init", spec.init},
          {"init_duration_s", spec.init_duration_s},
          {"episodes_per_round", spec.episodes_per_round},
          {"duration_s", spec.duration_s},
          {"beta_schedule", spec.beta_schedule},
          {"hidden", spec.hidden},
          {"inputs", spec.inputs},
          {"target", spec.target},
          {"epochs", spec.epochs},
          {"round_epochs", spec.round_epochs},
          {"restarts", spec.restarts},
          {"round_restarts", spec.round_restarts},
          {"goal", spec.goal},
          {"seed", spec.seed},
          {"validation_episodes", spec.validation_episodes},
          {"grid36", spec.grid36},
          {"dataset_id", spec.dataset_id}};
}

double BetaSchedule::Beta(int round) const {
  if (round <= 0) return 1.0;
  switch (kind) {
    case Kind::kLinear:
      return std::max(0.0, 1.0 - round / parameter);
    case Kind::kExp:
      return std::pow(parameter, round);
    case Kind::kConstant:
      break;
  }
  return parameter;
}

BetaSchedule ParseBetaSchedule(const std::string& text) {
  const std::string usage = "; use linear:R0 (R0 > 0), exp:P (P in [0, 1]) or a constant in [0, 1]";
  BetaSchedule s;
  s.text = text;
  double value = 0;
  if (text.rfind("linear:", 0) == 0) {
    s.kind = BetaSchedule::Kind::kLinear;
    if (!ParseNumber(text.substr(7), &value) || !(value > 0)) {
      throw InvalidArgument("beta schedule '" + text + "': R0 must be a number > 0" + usage);
    }
  } else if (text.rfind("exp:", 0) == 0) {
    s.kind = BetaSchedule::Kind::kExp;
    if (!ParseNumber(text.substr(4), &value) || value < 0 || value > 1) {
      throw InvalidArgument("beta schedule '" + text + "': P must be in [0, 1]" + usage);
    }
  } else {
    s.kind = BetaSchedule::Kind::kConstant;
    if (!ParseNumber(text, &value)) {
      throw InvalidArgument("beta schedule '" + text + "' is not one" + usage);
    }
    if (value < 0 || value > 1) {
      throw InvalidArgument("beta '" + text + "' is outside [0, 1]" + usage);
    }
  }
  s.parameter = value;
  return s;
}

void CheckDaggerSpec(Client* client, const DaggerSpec& spec) {
  // the numbers, then the server's env and teacher, then the initial data
  if (spec.rounds < 1 || spec.rounds >= static_cast<int>(kRoundStride)) {
    throw InvalidArgument("rounds: must be in [1, 999], got " + std::to_string(spec.rounds));
  }
  if (spec.episodes_per_round < 1 || spec.episodes_per_round >= static_cast<int>(kRoundStride)) {
    throw InvalidArgument("episodes_per_round: must be in [1, 999]");
  }
  if (spec.init_data_dir.empty() &&
      (spec.init_episodes < 1 || spec.init_episodes >= static_cast<int>(kRoundStride))) {
    throw InvalidArgument("init_episodes: must be in [1, 999] (or give init_data_dir)");
  }
  if (spec.init != "fixed" && spec.init != "random") {
    throw InvalidArgument("init: must be fixed or random, got '" + spec.init + "'");
  }
  if (!(spec.duration_s > 0)) throw InvalidArgument("duration_s: must be > 0 seconds");
  if (!(spec.init_duration_s > 0)) throw InvalidArgument("init_duration_s: must be > 0 seconds");
  if (spec.target != "teacher") {
    throw InvalidArgument("target: must be teacher (DAgger learns the teacher's labels; '" +
                          spec.target + "' would imitate the pupil's own actions)");
  }
  if (spec.validation_episodes < 1) throw InvalidArgument("validation_episodes: must be >= 1");
  if (spec.epochs < 1 || spec.round_epochs < 0) throw InvalidArgument("epochs: must be >= 1");
  if (spec.restarts < 1 || spec.round_restarts < 1) {
    throw InvalidArgument("restarts: must be >= 1");
  }
  try {
    ParseBetaSchedule(spec.beta_schedule);
  } catch (const Error& e) {
    throw InvalidArgument(std::string("beta_schedule: ") + e.what());
  }
  const EnvList list = client->ListEnvs();
  const auto env = std::find_if(list.envs.begin(), list.envs.end(),
                                [&](const EnvSpec& e) { return e.id == spec.env_id; });
  if (env == list.envs.end()) throw InvalidArgument("env_id: unknown env '" + spec.env_id + "'");
  if (std::find(env->teachers.begin(), env->teachers.end(), spec.teacher) == env->teachers.end()) {
    std::string known;
    for (const std::string& t : env->teachers) known += (known.empty() ? "" : ", ") + t;
    throw InvalidArgument("teacher: unknown teacher '" + spec.teacher + "' for " + spec.env_id +
                          " (its teachers: " + known + ")");
  }
  if (!spec.init_data_dir.empty()) {
    Dataset initial;
    try {
      initial = ReadDataset(spec.init_data_dir);
    } catch (const Error& e) {
      throw InvalidArgument(std::string("init_data_dir: ") + e.what());
    }
    if (initial.env_id != spec.env_id) {
      throw InvalidArgument("init_data_dir: the dataset " + spec.init_data_dir + " is of " +
                            initial.env_id + ", not " + spec.env_id);
    }
    try {
      WithInitDataConvention(*env, initial, spec.init_data_dir, spec.env_options);
    } catch (const Error& e) {
      throw InvalidArgument(std::string("init_data_dir: ") + e.what());
    }
  }
}

Options WithInitDataConvention(const EnvSpec& env, const Dataset& initial, const std::string& dir,
                               const Options& options) {
  if (!initial.provenance.is_object() || !initial.provenance.contains("env_options")) {
    return options;  // no record: the options as given
  }
  const Options collected =
      OptionsFromJson(initial.provenance["env_options"], "the dataset " + dir + "'s env_options");
  return WithObservationConvention(ObservationConvention(env, collected), options,
                                   "the dataset " + dir);
}

DaggerResult RunDagger(Client* client, const DaggerSpec& given, const std::string& out_dir) {
  CheckDaggerSpec(client, given);
  // initial data collected under an observation convention: the rounds run under it too
  DaggerSpec spec = given;
  if (!spec.init_data_dir.empty()) {
    spec.env_options = WithInitDataConvention(ListedSpec(client, spec.env_id),
                                              DatasetReader(spec.init_data_dir).header(),
                                              spec.init_data_dir, spec.env_options);
  }
  const BetaSchedule schedule = ParseBetaSchedule(spec.beta_schedule);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InvalidArgument("cannot create " + out_dir + ": " + ec.message());

  // the rounds: each complete one of this job in out_dir is kept (a run
  // started again continues after the last complete round), the rest run
  json rounds = json::array();
  std::vector<Trajectory> aggregate;  // every round's episodes
  std::shared_ptr<const Policy> pupil;
  DaggerResult result;
  int best_successes = -1;
  const json job = DaggerJobFingerprint(spec);
  bool resuming = true;  // while the rounds in out_dir are complete ones of this job
  for (int r = 0; r <= spec.rounds; ++r) {
    const fs::path dir = fs::path(out_dir) / ("round_" + std::to_string(r));
    std::optional<RoundOutcome> o;
    if (resuming) o = LoadCompleteRound(dir, job);
    resuming = o.has_value();
    if (o.has_value()) {
      if (spec.progress) {
        std::fprintf(stderr, "dagger: round %d complete in %s, kept\n", r, dir.c_str());
      }
    } else {
      o = RunRound(client, spec, schedule, r, dir, pupil, aggregate);
      WriteRoundMarker(dir, job, *o);
    }
    aggregate.insert(aggregate.end(), o->episodes.begin(), o->episodes.end());
    rounds.push_back(o->record);

    // the best by validation so far (ties: the earlier round)
    if (o->validation_successes > best_successes) {
      best_successes = o->validation_successes;
      result.chosen_round = r;
      result.policy = o->policy;
      result.samples = o->samples;
      result.train_mse = o->train_mse;
      result.train_seconds = o->train_seconds;
      result.restarts = o->restarts;
      result.epochs = o->epochs;
    }
    pupil = o->policy;
  }

  SavePolicy((fs::path(out_dir) / "policy.json").string(), *result.policy);
  result.rounds = {{"kind", "dagger"},
                   {"env_id", spec.env_id},
                   {"teacher", spec.teacher},
                   {"beta_schedule", schedule.text},
                   {"inputs", result.policy->observation_layout},
                   {"hidden", spec.hidden},
                   {"target", spec.target},
                   {"validation_protocol_first_seed", kDaggerValidationSeed},
                   {"rounds", rounds},
                   {"chosen_round", result.chosen_round},
                   {"chosen_by", "validation"}};
  WriteResults((fs::path(out_dir) / "rounds.json").string(), result.rounds);
  if (spec.progress) {
    std::fprintf(stderr, "dagger: chosen round %d (validation %d/%d, %d labelled samples)\n",
                 result.chosen_round, best_successes, spec.validation_episodes, result.samples);
  }
  return result;
}

namespace {

json RunDaggerExperiment(Client* client, const Experiment& experiment, DaggerSpec spec,
                         const ExperimentRun& run, const std::string& out_dir) {
  // DAgger with the run's seed, then the kept policy on the protocols
  spec.seed = run.seed;
  spec.progress = run.progress;
  if (run.epochs > 0) spec.epochs = spec.round_epochs = run.epochs;
  spec.dataset_id = "demogym/" + experiment.name + "-v0";
  const DaggerResult d = RunDagger(client, spec, out_dir);
  TrainingRow t;
  t.teacher = spec.teacher;
  t.demos = std::to_string(spec.init_episodes) + " x " +
            std::to_string(static_cast<int>(spec.init_duration_s)) + " s + " +
            std::to_string(d.chosen_round) + " x " + std::to_string(spec.episodes_per_round) +
            " x " + std::to_string(static_cast<int>(spec.duration_s)) + " s DAgger";
  t.init = spec.init;
  t.sensor_noise_deg = OptionNumber(spec.env_options, "sensor_noise_deg").get<double>();
  t.actuator_noise_power = OptionNumber(spec.env_options, "actuator_noise_power").get<double>();
  t.hidden = spec.hidden;
  t.target = spec.target;
  t.inputs = spec.inputs;
  t.goal = spec.goal;
  t.final_mse = d.train_mse;
  t.epochs = d.epochs;
  t.train_seconds = d.train_seconds;
  t.restarts = d.restarts;
  t.samples = d.samples;
  json row = ResultsRow(experiment, t);
  row["chosen_round"] = d.chosen_round;
  row["beta_schedule"] = spec.beta_schedule;
  // grid36 with its trajectories, for the report's video
  const EnvSpec env = ListedSpec(client, spec.env_id);
  json evaluations = json::object();
  for (const std::string& protocol : run.protocols) {
    const Score s =
        Evaluate(client, spec, d.policy, protocol, protocol == "grid36" ? &env : nullptr);
    evaluations[protocol] = {{"episodes", s.episodes},
                             {"successes", s.successes},
                             {"success_rate", static_cast<double>(s.successes) / s.episodes}};
    if (!s.per_episode.is_null()) evaluations[protocol]["per_episode"] = s.per_episode;
    row[protocol] = std::to_string(s.successes) + "/" + std::to_string(s.episodes);
    if (run.progress) {
      std::fprintf(stderr, "evaluate %s: %s\n", protocol.c_str(),
                   row[protocol].get<std::string>().c_str());
    }
  }
  json results = ResultsHeader("dagger", experiment, spec.env_id, env);
  results["row"] = row;
  results["evaluations"] = evaluations;
  results["rounds"] = d.rounds;
  results["chosen_round"] = d.chosen_round;
  results["files"] = {{"rounds", "rounds.json"},
                      {"policy", "policy.json"},
                      {"round_dirs", "round_<r>/{dataset,policy.json}"}};
  WriteResults((fs::path(out_dir) / "results.json").string(), results);
  return results;
}

}  // namespace

Experiment DaggerExperiment(std::string name, std::string source, std::string seed_result,
                            std::string target_result, DaggerSpec spec) {
  Experiment e = NewExperiment(std::move(name), ExperimentKind::kDagger, std::move(source),
                               std::move(seed_result), std::move(target_result));
  std::ostringstream summary, collect, train;
  summary << spec.env_id << " " << spec.teacher << ", DAgger: " << spec.init_episodes << " x "
          << spec.init_duration_s << " s " << spec.init << " + up to " << spec.rounds << " x "
          << spec.episodes_per_round << " x " << spec.duration_s << " s random, beta "
          << spec.beta_schedule << ", noise " << OptionNumber(spec.env_options, "sensor_noise_deg")
          << " deg / " << OptionNumber(spec.env_options, "actuator_noise_power")
          << " (action unit)^2";
  e.summary = summary.str();
  collect << "round 0: " << spec.init_episodes << " demonstrations of " << spec.teacher
          << "; rounds 1.." << spec.rounds << ": " << spec.episodes_per_round
          << " random starts with the pupil in the loop, labelled by the teacher";
  train << "train an MLP (hidden";
  for (int h : spec.hidden) train << " " << h;
  train << ") on the aggregate by LM, warm-started; keep the round best on random:"
        << spec.validation_episodes << "," << kDaggerValidationSeed;
  e.steps = {collect.str(), train.str(), "evaluate the kept policy on grid36 and random:100,7"};
  e.pipeline = [spec](Client* client, const Experiment& experiment, const ExperimentRun& run,
                      const std::string& out_dir) {
    return RunDaggerExperiment(client, experiment, spec, run, out_dir);
  };
  return e;
}

}  // namespace demogym
