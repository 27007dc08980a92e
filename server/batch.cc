#include "server/batch.h"

#include <cmath>
#include <memory>
#include <utility>

#include "proto/policy_wire.h"
#include "proto/wire.h"
#include "teachers/common/evaluation.h"
#include "teachers/common/mixing.h"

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

}  // namespace

void RunDemonstrate(const v1::Demonstrate& request, const BatchContext& c,
                    v1::DemonstrateReply* out) {
  out->Clear();
  // validate: env, options, teacher, counts, starts
  Options options = JobOptions(request.options(), "Demonstrate");
  std::unique_ptr<Env> probe = ProbeEnv(c, request.env_id(), options);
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
  CheckMixing(beta, pupil != nullptr);
  const int n = static_cast<int>(request.episodes());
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
  SetDuration(request.duration_s(), *probe, &options);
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
  // the reply must fit in one message
  const EnvSpec& spec = probe->spec();
  const double values_per_step = spec.observation_space.dim() + 2.0 * spec.action_space.dim() + 1 +
                                 spec.state_dim + 0.25 +
                                 (pupil != nullptr ? 0.125 : 0.0);  // acted_by
  const double bytes =
      8.0 * values_per_step * n * std::get<double>(options.at("max_episode_steps"));
  if (bytes > static_cast<double>(c.max_reply_bytes)) {
    throw ResourceExhausted("the reply to " + std::to_string(n) + " episodes of " +
                            std::to_string(request.duration_s()) + " s would be about " +
                            std::to_string(static_cast<long long>(bytes / 1e6)) +
                            " MB, above the server's message limit (--max-message-bytes); ask "
                            "for fewer episodes per request");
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

  // run and record
  ControllerMaker make_pupil;
  if (pupil != nullptr) {
    make_pupil = [&](const Env& env) {
      return std::make_unique<PolicyController>(*pupil, env.spec());
    };
  }
  const std::vector<Trajectory> episodes = RunMixedEpisodes(
      [&] { return c.envs->Make(request.env_id(), options); },
      [&](const Env& env) { return c.teachers->Make(request.teacher_id(), env, teacher_options); },
      make_pupil, beta, starts, c.threads, c.cancel);
  EnvSpecToWire(c.envs->Make(request.env_id(), options)->spec(), out->mutable_spec());
  for (const std::string& t : c.teachers->TeachersFor(request.env_id())) {
    out->mutable_spec()->add_teachers(t);
  }
  out->set_first_episode(request.first_episode());
  for (const Trajectory& t : episodes) TrajectoryToWire(t, out->add_episodes());
}

void RunEvaluate(const v1::Evaluate& request, const BatchContext& c, v1::EvaluateReply* out) {
  out->Clear();
  // validate: env, options, controller, protocol, duration
  Options options = JobOptions(request.options(), "Evaluate");
  std::unique_ptr<Env> probe = ProbeEnv(c, request.env_id(), options);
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
  if (!protocol.grid && protocol.episodes > c.max_episodes) {
    throw ResourceExhausted("protocol " + protocol.text + " runs " +
                            std::to_string(protocol.episodes) +
                            " episodes, above the server's limit of " +
                            std::to_string(c.max_episodes) + " per request (--max-episodes)");
  }
  if (request.duration_s() != 0) SetDuration(request.duration_s(), *probe, &options);

  // run the protocol
  const EvaluationResult result = RunExecutionProtocol(
      [&] { return c.envs->Make(request.env_id(), options); }, make_controller, protocol,
      request.seed(), c.threads, request.return_trajectories(), c.cancel);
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
    if (request.return_trajectories()) TrajectoryToWire(o.trajectory, w->mutable_trajectory());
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
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() >= max_queued) return false;
    queue_.push_back(std::move(job));
  }
  wake_.notify_one();
  return true;
}

void RunBatchJob(BatchJob* job, const BatchContext& context) {
  v1::Reply reply;
  reply.set_request_id(job->request.request_id());
  try {
    if (job->request.has_demonstrate()) {
      RunDemonstrate(job->request.demonstrate(), context, reply.mutable_demonstrate());
    } else {
      RunEvaluate(job->request.evaluate(), context, reply.mutable_evaluate());
    }
  } catch (const Error& e) {
    job->code = e.code();
    job->message = e.what();
  } catch (const std::exception& e) {
    job->code = ErrorCode::kInternal;
    job->message = std::string("internal error in a batch job: ") + e.what();
  }
  if (job->code != ErrorCode::kOk) {
    reply.Clear();
    reply.set_request_id(job->request.request_id());
    reply.mutable_error()->set_code(ErrorCodeToWire(job->code));
    reply.mutable_error()->set_message(job->message);
  }
  job->reply = reply.SerializeAsString();
}

void BatchRunner::Run(zmq::context_t* context, const std::string& done_endpoint) {
  // take jobs in order, answer each with a serialized reply
  try {
    zmq::socket_t done(*context, zmq::socket_type::pair);
    done.set(zmq::sockopt::linger, 0);
    done.set(zmq::sockopt::sndhwm, 0);
    done.connect(done_endpoint);
    for (;;) {
      std::unique_ptr<BatchJob> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
        if (stop_) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      RunBatchJob(job.get(), batch_);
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
