#include "server/batch.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "learners/policy_controller.h"
#include "proto/message_conversion.h"
#include "proto/policy_conversion.h"
#include "server/episode_writer.h"
#include "server/log.h"
#include "server/seeds.h"
#include "teachers/common/mixing.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace server_internal {
namespace {

Eigen::VectorXd StateFromWire(const v1::State& state) {
  return Eigen::Map<const Eigen::VectorXd>(state.values().data(), state.values_size());
}

// env options of a job: the user's, minus the two the job controls
Options JobOptions(const google::protobuf::Map<std::string, v1::OptionValue>& wire,
                   const std::string& request) {
  Options options = OptionsFromWire(wire);
  if (options.count("initial_states")) {
    throw InvalidArgument(request + " sets start states itself: drop the 'initial_states' option " +
                          (request == "Demonstrate" ? "and use init_mode INIT_EXPLICIT with "
                                                      "initial_states"
                                                    : "(the protocol chooses the starts)"));
  }
  if (options.count("max_episode_steps")) {
    throw InvalidArgument(request +
                          " sets the episode length from duration_s: drop the "
                          "'max_episode_steps' option");
  }
  return options;
}

// makes one env to check the env id, the options and the teacher
std::unique_ptr<Env> ProbeEnv(const BatchContext& c, const std::string& env_id,
                              const Options& options) {
  return c.envs->Make(env_id, options);
}

void SetDuration(double duration_s, const Env& probe, Options* options) {
  if (!std::isfinite(duration_s) || duration_s <= 0 || duration_s > 1e6) {
    throw InvalidArgument("duration_s must be a positive number of seconds (at most 1e6), got " +
                          std::to_string(duration_s));
  }
  const double steps = std::ceil(duration_s / probe.spec().dt - 1e-9);
  (*options)["max_episode_steps"] = std::max(1.0, steps);
}

// bytes of one recorded step on the wire: obs, action, applied action,
// reward, state, the flags (and who acted)
double BytesPerStep(const EnvSpec& spec, bool acted_by) {
  return 8.0 * (spec.observation_space.dim() + 2.0 * spec.action_space.dim() + 1 + spec.state_dim +
                0.25 + (acted_by ? 0.125 : 0.0));
}

// the policy's declared size within --max-policy-weights, before it is built
void CheckPolicySize(const v1::Mlp& mlp, const BatchContext& c, const std::string& what) {
  const int64_t weights = DeclaredPolicyWeights(mlp, c.max_policy_weights);
  if (weights > c.max_policy_weights) {
    throw ResourceExhausted(what + "'s layer_sizes declare more than " +
                            std::to_string(c.max_policy_weights) +
                            " weights, the server's limit per policy (--max-policy-weights); "
                            "send a smaller network or restart the server with a larger "
                            "--max-policy-weights");
  }
}

// episodes x steps within --max-request-steps
void CheckSteps(const std::string& what, double duration_s, const BatchContext& c,
                BatchPlan* plan) {
  plan->steps = static_cast<double>(plan->episodes) * static_cast<double>(plan->steps_per_episode);
  if (plan->steps > static_cast<double>(c.max_request_steps)) {
    throw ResourceExhausted(
        what + " of " + std::to_string(plan->episodes) + " episodes x " +
        std::to_string(plan->steps_per_episode) + " steps (" + FormatNumber(duration_s) +
        " s at dt " + FormatNumber(plan->probe->spec().dt) +
        " s) = " + std::to_string(static_cast<long long>(plan->steps)) +
        " steps exceeds the server's limit of " + std::to_string(c.max_request_steps) +
        " per request (--max-request-steps); ask for fewer or shorter episodes per request (the "
        "demogym client sizes its requests by ListEnvs' limits) or restart the server with a "
        "larger --max-request-steps");
  }
}

}  // namespace

BatchPlan PlanDemonstrate(const v1::Demonstrate& request, const BatchContext& c) {
  // env and options, the pupil's declared size, episodes, steps, reply size
  BatchPlan plan;
  plan.options = JobOptions(request.options(), "Demonstrate");
  if (request.has_pupil()) {
    plan.options = WithObservationConvention(OptionsFromWire(request.pupil().observation_options()),
                                             plan.options, "Demonstrate.pupil");
  }
  plan.probe = ProbeEnv(c, request.env_id(), plan.options);
  if (request.has_pupil()) CheckPolicySize(request.pupil(), c, "Demonstrate.pupil");
  if (request.episodes() == 0) {
    throw InvalidArgument("Demonstrate needs episodes >= 1");
  }
  if (request.episodes() > static_cast<uint32_t>(c.max_episodes)) {
    throw ResourceExhausted("Demonstrate of " + std::to_string(request.episodes()) +
                            " episodes exceeds the server's limit of " +
                            std::to_string(c.max_episodes) +
                            " per request (--max-episodes); split the job into several "
                            "requests (the demogym client does)");
  }
  plan.episodes = static_cast<int>(request.episodes());
  if (!v1::Demonstrate::InitMode_IsValid(request.init_mode())) {
    throw InvalidArgument("Demonstrate.init_mode = " + std::to_string(request.init_mode()) +
                          " is not a defined value; valid values: INIT_FIXED (0), INIT_RANDOM "
                          "(1), INIT_EXPLICIT (2)");
  }
  // episode k = first_episode + i is seeded seed + k (docs/design.md §2.4)
  if (request.seeds_size() == 0) {
    CheckSeedSpan("Demonstrate.seed", request.seed(),
                  static_cast<uint64_t>(request.first_episode()) + request.episodes(),
                  "episodes (first_episode + episodes)");
  }
  SetDuration(request.duration_s(), *plan.probe, &plan.options);
  plan.steps_per_episode =
      static_cast<int64_t>(std::get<double>(plan.options.at("max_episode_steps")));
  CheckSteps("Demonstrate", request.duration_s(), c, &plan);
  // the reply must fit in one message
  plan.reply_bytes = BytesPerStep(plan.probe->spec(), request.has_pupil()) * plan.steps;
  if (plan.reply_bytes > static_cast<double>(c.max_reply_bytes)) {
    throw ResourceExhausted("the reply to " + std::to_string(plan.episodes) + " episodes of " +
                            std::to_string(request.duration_s()) + " s would be about " +
                            std::to_string(static_cast<long long>(plan.reply_bytes / 1e6)) +
                            " MB, above the server's message limit (--max-message-bytes); ask "
                            "for fewer episodes per request");
  }
  return plan;
}

BatchPlan PlanEvaluate(const v1::Evaluate& request, const BatchContext& c) {
  // env and options, the policy's declared size, episodes, steps, reply size
  BatchPlan plan;
  plan.options = JobOptions(request.options(), "Evaluate");
  if (request.controller_case() == v1::Evaluate::kPolicy) {
    plan.options = WithObservationConvention(
        OptionsFromWire(request.policy().observation_options()), plan.options, "Evaluate.policy");
  }
  plan.probe = ProbeEnv(c, request.env_id(), plan.options);
  if (request.controller_case() == v1::Evaluate::kPolicy) {
    CheckPolicySize(request.policy(), c, "Evaluate.policy");
  }
  // the episodes: the request's range of the protocol's list
  const ExecutionProtocol protocol =
      ParseExecutionProtocol(request.protocol().empty() ? "grid36" : request.protocol());
  const EpisodeRange range = ResolveEpisodeRange(protocol, ProtocolEpisodes(protocol, *plan.probe),
                                                 request.first_episode(), request.episodes());
  if (!protocol.grid && range.count > c.max_episodes) {
    throw ResourceExhausted("protocol " + protocol.text + " runs " + std::to_string(range.count) +
                            " episodes" +
                            (range.count < protocol.episodes ? " in this range" : "") +
                            ", above the server's limit of " + std::to_string(c.max_episodes) +
                            " per request (--max-episodes); ask for a smaller episode range "
                            "(first_episode, episodes)");
  }
  plan.episodes = range.count;
  // episode k is seeded seed + k (grid36) or SEED + k (random:N,SEED), docs/design.md §2.4
  const uint64_t seeded = static_cast<uint64_t>(range.first) + static_cast<uint64_t>(range.count);
  if (protocol.grid) {
    CheckSeedSpan("Evaluate.seed", request.seed(), seeded, "episodes (up to the range's end)");
  } else {
    CheckSeedSpan("the SEED of Evaluate.protocol " + protocol.text, protocol.seed, seeded,
                  "episodes (up to the range's end)");
  }
  if (request.duration_s() != 0) SetDuration(request.duration_s(), *plan.probe, &plan.options);
  const EnvSpec& spec = plan.probe->spec();
  plan.steps_per_episode =
      request.duration_s() != 0
          ? static_cast<int64_t>(std::get<double>(plan.options.at("max_episode_steps")))
          : spec.max_episode_steps;
  CheckSteps("Evaluate", plan.steps_per_episode * spec.dt, c, &plan);
  // an outcome per episode (index, seed, start, flags, steps, reward, final
  // window mean), and the trajectories when asked; within one message
  plan.reply_bytes = plan.episodes * (16.0 * spec.state_dim + 64.0) +
                     (request.return_trajectories() ? BytesPerStep(spec, false) * plan.steps : 0);
  if (plan.reply_bytes > static_cast<double>(c.max_reply_bytes)) {
    throw ResourceExhausted("the reply to Evaluate (" + std::to_string(plan.episodes) +
                            " episodes, trajectories " +
                            (request.return_trajectories() ? "on" : "off") + ") would be about " +
                            std::to_string(static_cast<long long>(plan.reply_bytes / 1e6)) +
                            " MB, above the server's message limit (--max-message-bytes); ask "
                            "for fewer or shorter episodes or no trajectories");
  }
  return plan;
}

BatchPlan PlanBatchJob(const v1::Request& request, const BatchContext& c) {
  return request.has_demonstrate() ? PlanDemonstrate(request.demonstrate(), c)
                                   : PlanEvaluate(request.evaluate(), c);
}

void CheckReplyBytesInFlight(const v1::Request& request, std::size_t reply_bytes,
                             std::size_t in_flight, std::size_t limit) {
  if (reply_bytes <= limit && in_flight <= limit - reply_bytes) return;
  throw ResourceExhausted(
      std::string(request.has_demonstrate() ? "Demonstrate" : "Evaluate") + " with a reply of " +
      "about " + std::to_string(reply_bytes) + " bytes would bring the replies in flight (the " +
      "Demonstrate/Evaluate jobs of all clients accepted and not yet answered) to " +
      std::to_string(in_flight + reply_bytes) + " bytes, above the server's limit of " +
      std::to_string(limit) +
      " (--max-reply-bytes-in-flight); retry when earlier jobs have been answered, ask for fewer "
      "episodes per request, or restart the server with a larger --max-reply-bytes-in-flight");
}

namespace {

// The serialized v1::Reply (request_id, demonstrate) of a Demonstrate:
// each episode is encoded straight into the reply by the thread that ran
// it, as it ends.
}  // namespace

// A Demonstrate validated and under way: its episodes run a chunk at a time
// (RunDemonstrateChunk), each encoded into `reply` at its own index, so the
// bytes are the same however the episodes are cut into chunks.
struct DemonstrateRun {
  const v1::Demonstrate* request = nullptr;
  BatchPlan plan;
  Options teacher_options;
  std::shared_ptr<const Policy> pupil;
  double beta = 1.0;
  std::vector<EpisodeStart> starts;
  std::unique_ptr<DemonstrateReplyWriter> reply;
  int next = 0;  // the first episode not run yet
};

namespace {

std::unique_ptr<DemonstrateRun> StartDemonstrate(const v1::Demonstrate& request, BatchPlan plan,
                                                 const BatchContext& c, uint64_t request_id) {
  // validate (the plan has checked the env, options and budgets): teacher, pupil, starts
  const std::unique_ptr<Env>& probe = plan.probe;
  if (request.teacher_id().empty()) {
    throw InvalidArgument(std::string(request.has_pupil()
                                          ? "Demonstrate with a pupil needs a teacher_id too "
                                            "(the teacher labels every observation)"
                                          : "Demonstrate needs a teacher_id") +
                          "; teachers for " + request.env_id() + ": " + [&] {
                            std::string t;
                            for (const std::string& id : c.teachers->TeachersFor(request.env_id()))
                              t += (t.empty() ? "" : ", ") + id;
                            return t.empty() ? std::string("none") : t;
                          }());
  }
  const Options teacher_options = OptionsFromWire(request.teacher_options());
  c.teachers->Make(request.teacher_id(), *probe, teacher_options);
  // the pupil (DAgger), checked against the env, and the mixing probability
  std::shared_ptr<const Policy> pupil;
  if (request.has_pupil()) {
    try {
      pupil = std::make_shared<const Policy>(PolicyFromWire(request.pupil()));
      PolicyController check(*pupil, probe->spec());
    } catch (const Error& e) {
      throw InvalidArgument("Demonstrate.pupil does not fit " + request.env_id() + ": " + e.what());
    }
  }
  const double beta = request.has_beta() ? request.beta() : 1.0;
  CheckMixing("Demonstrate.beta", beta, pupil != nullptr);
  const int n = plan.episodes;
  if (request.seeds_size() != 0 && request.seeds_size() != n) {
    throw InvalidArgument(
        "Demonstrate takes no seeds (episode k gets seed + k) or one per "
        "episode (" +
        std::to_string(n) + "), got " + std::to_string(request.seeds_size()));
  }
  const int state_dim = probe->spec().state_dim;
  if (request.init_mode() != v1::Demonstrate::INIT_EXPLICIT && request.initial_states_size() > 0) {
    throw InvalidArgument("initial_states are only read with init_mode INIT_EXPLICIT");
  }
  if (request.init_mode() == v1::Demonstrate::INIT_EXPLICIT) {
    if (request.initial_states_size() != 1 && request.initial_states_size() != n) {
      throw InvalidArgument(
          "init_mode INIT_EXPLICIT needs one initial state for all episodes or "
          "one per episode (" +
          std::to_string(n) + "), got " + std::to_string(request.initial_states_size()));
    }
    for (const v1::State& s : request.initial_states()) {
      if (s.values_size() != state_dim || !StateFromWire(s).allFinite()) {
        throw InvalidArgument("each initial state of " + request.env_id() + " needs " +
                              std::to_string(state_dim) + " finite values (" +
                              [&] {
                                std::string names;
                                for (const std::string& x : probe->spec().state_names)
                                  names += (names.empty() ? "" : ", ") + x;
                                return names;
                              }() +
                              ")");
      }
    }
  }

  // the episodes: seeds and starts
  std::vector<EpisodeStart> starts(n);
  for (int i = 0; i < n; ++i) {
    const uint64_t k = static_cast<uint64_t>(request.first_episode()) + i;
    EpisodeStart& s = starts[i];
    s.seed = request.seeds_size() > 0 ? request.seeds(i) : request.seed() + k;
    switch (request.init_mode()) {
      case v1::Demonstrate::INIT_EXPLICIT:
        s.has_state = true;
        s.state = StateFromWire(request.initial_states(request.initial_states_size() == 1 ? 0 : i));
        break;
      case v1::Demonstrate::INIT_RANDOM:
        break;  // the task's distribution, drawn from the episode seed
      default:
        s.has_state = true;
        s.state = probe->FixedInitialState();
        break;
    }
  }

  // the reply's header: the spec of the episodes' envs (the probe's with
  // their episode length) and first_episode
  v1::DemonstrateReply header;
  EnvSpec spec = probe->spec();
  spec.max_episode_steps = static_cast<int>(plan.steps_per_episode);
  EnvSpecToWire(spec, header.mutable_spec());
  for (const std::string& t : c.teachers->TeachersFor(request.env_id())) {
    header.mutable_spec()->add_teachers(t);
  }
  header.set_first_episode(request.first_episode());
  std::vector<uint64_t> seeds(n);
  for (int i = 0; i < n; ++i) seeds[i] = starts[i].seed;
  EpisodeShape shape;
  shape.obs_dim = static_cast<size_t>(spec.observation_space.dim());
  shape.act_dim = static_cast<size_t>(spec.action_space.dim());
  shape.state_dim = static_cast<size_t>(spec.state_dim);
  shape.max_steps = plan.steps_per_episode;
  shape.acted_by = pupil != nullptr;
  auto run = std::make_unique<DemonstrateRun>();
  run->reply = std::make_unique<DemonstrateReplyWriter>(request_id, header, seeds, shape);
  run->request = &request;
  run->plan = std::move(plan);
  run->teacher_options = teacher_options;
  run->pupil = std::move(pupil);
  run->beta = beta;
  run->starts = std::move(starts);
  return run;
}

// runs the next `max_episodes` episodes (at least one); true when all have run
bool RunDemonstrateChunk(DemonstrateRun* run, const BatchContext& c, int max_episodes) {
  const v1::Demonstrate& request = *run->request;
  ControllerMaker make_pupil;
  if (run->pupil != nullptr) {
    make_pupil = [run](const Env& env) {
      return std::make_unique<PolicyController>(*run->pupil, env.spec());
    };
  }
  const int n = static_cast<int>(run->starts.size());
  const int first = run->next;
  const int count = std::min(n - first, std::max(1, max_episodes));
  const std::vector<EpisodeStart> chunk(run->starts.begin() + first,
                                        run->starts.begin() + first + count);
  RunEpisodesEach([&] { return c.envs->Make(request.env_id(), run->plan.options); },
                  [&](const Env& env) {
                    return c.teachers->Make(request.teacher_id(), env, run->teacher_options);
                  },
                  make_pupil, run->beta, chunk, c.threads, c.cancel,
                  [&](int k, Trajectory&& t) { run->reply->Write(first + k, t); });
  run->next = first + count;
  return run->next >= n;
}

std::string RunDemonstratePlanned(const v1::Demonstrate& request, BatchPlan plan,
                                  const BatchContext& c, uint64_t request_id) {
  std::unique_ptr<DemonstrateRun> run = StartDemonstrate(request, std::move(plan), c, request_id);
  while (!RunDemonstrateChunk(run.get(), c, static_cast<int>(run->starts.size()))) {
  }
  return run->reply->Finish();
}

// The reply of an Evaluate with outcomes but no trajectories, and (when
// asked) each outcome's trajectory bytes, encoded on the episode's thread.
void RunEvaluatePlanned(const v1::Evaluate& request, BatchPlan plan, const BatchContext& c,
                        v1::EvaluateReply* out, std::vector<std::string>* trajectories) {
  out->Clear();
  trajectories->clear();
  // validate (the plan has checked the env, options, protocol and budgets): the controller
  const Options& options = plan.options;
  const std::unique_ptr<Env>& probe = plan.probe;
  const Options teacher_options = OptionsFromWire(request.teacher_options());
  ControllerMaker make_controller;
  if (request.controller_case() == v1::Evaluate::kTeacherId) {
    c.teachers->Make(request.teacher_id(), *probe, teacher_options);  // validates
    make_controller = [&](const Env& env) {
      return c.teachers->Make(request.teacher_id(), env, teacher_options);
    };
  } else if (request.controller_case() == v1::Evaluate::kPolicy) {
    const Policy policy = PolicyFromWire(request.policy());
    PolicyController check(policy, probe->spec());  // validates against the env
    make_controller = [policy](const Env& env) {
      return std::make_unique<PolicyController>(policy, env.spec());
    };
  } else {
    throw InvalidArgument("Evaluate needs a controller: set teacher_id or policy");
  }
  const ExecutionProtocol protocol =
      ParseExecutionProtocol(request.protocol().empty() ? "grid36" : request.protocol());

  // run the protocol
  std::vector<std::string> encoded(plan.episodes);
  const EvaluationResult result = RunExecutionProtocol(
      [&] { return c.envs->Make(request.env_id(), options); }, make_controller, protocol,
      request.seed(), c.threads, false, c.cancel,
      {static_cast<int>(request.first_episode()), static_cast<int>(request.episodes())},
      [&](int i, const Trajectory& t) {
        if (request.return_trajectories() && i < plan.episodes) encoded[i] = EpisodeBytes(t);
      });
  if (result.outcomes.size() != encoded.size()) {
    throw Internal("Evaluate ran " + std::to_string(result.outcomes.size()) +
                   " episodes, planned " + std::to_string(encoded.size()));
  }
  if (request.return_trajectories()) *trajectories = std::move(encoded);
  out->set_protocol(protocol.text);
  out->set_episodes(static_cast<uint32_t>(result.outcomes.size()));
  out->set_successes(static_cast<uint32_t>(result.successes));
  out->set_success_rate(result.success_rate);
  for (const EpisodeOutcome& o : result.outcomes) {
    v1::EpisodeOutcome* w = out->add_outcomes();
    w->set_index(static_cast<uint32_t>(o.index));
    w->set_seed(o.seed);
    w->mutable_initial_state()->Assign(o.initial_state.data(),
                                       o.initial_state.data() + o.initial_state.size());
    w->set_success(o.success);
    w->set_terminated(o.terminated);
    w->set_steps(static_cast<uint32_t>(o.steps));
    w->set_total_reward(o.total_reward);
    w->mutable_final_window_mean()->Assign(o.final_window_mean.data(),
                                           o.final_window_mean.data() + o.final_window_mean.size());
  }
}

}  // namespace

void RunDemonstrate(const v1::Demonstrate& request, const BatchContext& c,
                    v1::DemonstrateReply* out) {
  // parsed from the bytes the server would send
  v1::Reply reply;
  if (!reply.ParseFromString(RunDemonstratePlanned(request, PlanDemonstrate(request, c), c, 0))) {
    throw Internal("a Demonstrate reply did not parse");
  }
  out->Swap(reply.mutable_demonstrate());
}

void RunEvaluate(const v1::Evaluate& request, const BatchContext& c, v1::EvaluateReply* out) {
  std::vector<std::string> trajectories;
  RunEvaluatePlanned(request, PlanEvaluate(request, c), c, out, &trajectories);
  for (size_t i = 0; i < trajectories.size(); ++i) {
    if (!out->mutable_outcomes(static_cast<int>(i))
             ->mutable_trajectory()
             ->ParseFromString(trajectories[i])) {
      throw Internal("a trajectory did not parse");
    }
  }
}

BatchRunner::BatchRunner(zmq::context_t* context, std::string done_endpoint, BatchContext batch)
    : batch_(batch) {
  batch_.cancel = &cancel_;
  thread_ = std::thread(&BatchRunner::Run, this, context, std::move(done_endpoint));
}

BatchRunner::~BatchRunner() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cancel_ = true;
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool BatchRunner::Submit(std::unique_ptr<BatchJob> job, std::size_t max_queued) {
  // into its client's lane; a new lane goes last in the turn order
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queued_ >= max_queued) return false;
    auto lane = std::find_if(lanes_.begin(), lanes_.end(),
                             [&](const Lane& l) { return l.client == job->client; });
    if (lane == lanes_.end()) {
      lanes_.push_back(Lane{job->client, {}});
      lane = lanes_.end() - 1;
    }
    lane->jobs.push_back(std::move(job));
    ++queued_;
  }
  wake_.notify_one();
  return true;
}

BatchJob::BatchJob() = default;
BatchJob::~BatchJob() = default;

void RunBatchJob(BatchJob* job, const BatchContext& context) {
  while (!RunBatchJobSlice(job, context, std::numeric_limits<int>::max())) {
  }
}

bool RunBatchJobSlice(BatchJob* job, const BatchContext& context, int max_episodes) {
  // the reply: its header, then the episodes' bytes as they were encoded
  const uint64_t request_id = job->request.request_id();
  try {
    if (job->run == nullptr) {
      BatchPlan plan =
          job->plan != nullptr ? std::move(*job->plan) : PlanBatchJob(job->request, context);
      job->plan.reset();
      if (job->request.has_demonstrate()) {
        job->run =
            StartDemonstrate(job->request.demonstrate(), std::move(plan), context, request_id);
      } else {
        v1::EvaluateReply header;
        std::vector<std::string> episodes;
        RunEvaluatePlanned(job->request.evaluate(), std::move(plan), context, &header, &episodes);
        job->reply =
            EvaluateReplyBytes(request_id, header,
                               job->request.evaluate().return_trajectories() ? &episodes : nullptr);
        return true;
      }
    }
    if (!RunDemonstrateChunk(job->run.get(), context, max_episodes)) return false;
    job->reply = job->run->reply->Finish();
    job->run.reset();
  } catch (const Error& e) {
    job->code = e.code();
    job->message = e.what();
  } catch (const std::exception& e) {
    job->code = ErrorCode::kInternal;
    job->message = std::string("internal error in a batch job: ") + e.what();
  }
  if (job->code != ErrorCode::kOk) {
    job->run.reset();
    v1::Reply reply;
    reply.set_request_id(request_id);
    reply.mutable_error()->set_code(ErrorCodeToWire(job->code));
    reply.mutable_error()->set_message(job->message);
    job->reply = reply.SerializeAsString();
  }
  return true;
}

void BatchRunner::Run(zmq::context_t* context, const std::string& done_endpoint) {
  // Round-robin over the clients' lanes, a chunk of a Demonstrate at a time
  // (docs/design.md §2.9): a job not done after its chunk goes back to the
  // head of its lane when another client waits, and on at once otherwise.
  // Each job is answered with its serialized reply.
  const int chunk = kChunkRounds * std::max(1, batch_.threads);
  try {
    zmq::socket_t done(*context, zmq::socket_type::pair);
    done.set(zmq::sockopt::linger, 0);
    done.set(zmq::sockopt::sndhwm, 0);
    done.connect(done_endpoint);
    for (;;) {
      std::unique_ptr<BatchJob> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !lanes_.empty(); });
        if (stop_) return;
        if (turn_ >= lanes_.size()) turn_ = 0;
        Lane& lane = lanes_[turn_];
        job = std::move(lane.jobs.front());
        lane.jobs.pop_front();
        --queued_;
        if (lane.jobs.empty()) {
          lanes_.erase(lanes_.begin() + static_cast<std::ptrdiff_t>(turn_));
        } else {
          ++turn_;
        }
      }
      for (;;) {
        if (RunBatchJobSlice(job.get(), batch_, chunk)) break;
        std::lock_guard<std::mutex> lock(mutex_);
        if (lanes_.empty()) continue;  // nobody else waits: go on
        // the job waits its turn again, at the head of its lane
        ++queued_;
        auto lane = std::find_if(lanes_.begin(), lanes_.end(),
                                 [&](const Lane& l) { return l.client == job->client; });
        if (lane != lanes_.end()) {
          lane->jobs.push_front(std::move(job));
        } else {
          const size_t at = std::min(turn_, lanes_.size());
          lanes_.insert(lanes_.begin() + static_cast<std::ptrdiff_t>(at), Lane{job->client, {}});
          lanes_[at].jobs.push_front(std::move(job));
          turn_ = at + 1;
        }
        break;
      }
      if (job == nullptr) continue;  // requeued
      BatchJob* raw = job.get();
      done.send(zmq::const_buffer(&raw, sizeof(raw)), zmq::send_flags::none);
      job.release();  // the front end owns it now
    }
  } catch (const zmq::error_t&) {
    // ETERM: the server is shutting down
  }
}

}  // namespace server_internal
}  // namespace demogym
