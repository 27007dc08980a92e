#include "clients/cpp/demonstrations.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "learners/policy_wire.h"
#include "proto/wire.h"

namespace demogym {
namespace {

const EnvSpec& FindSpec(const EnvList& list, const std::string& env_id) {
  for (const EnvSpec& spec : list.envs) {
    if (spec.id == env_id) return spec;
  }
  std::string known;
  for (const EnvSpec& spec : list.envs) known += (known.empty() ? "" : ", ") + spec.id;
  throw NotFound("unknown env id '" + env_id + "'; known envs: " + known);
}

// generous: the server runs well over 100 simulated seconds per wall second
double CallTimeout(const Client& client, int episodes, double duration_s) {
  return client.timeout_s() + episodes * duration_s / 100.0;
}

}  // namespace

Demonstrations CollectDemonstrations(Client* client, const DemonstrationJob& job) {
  // check the job before the first request
  if (job.episodes < 1) {
    throw InvalidArgument("--episodes must be at least 1, got " + std::to_string(job.episodes));
  }
  if (!(job.duration_s > 0) || !std::isfinite(job.duration_s)) {
    throw InvalidArgument("--duration must be a positive number of seconds");
  }
  v1::Demonstrate::InitMode mode = v1::Demonstrate::INIT_FIXED;
  if (job.init == "random") {
    mode = v1::Demonstrate::INIT_RANDOM;
  } else if (job.init == "explicit") {
    mode = v1::Demonstrate::INIT_EXPLICIT;
    if (job.initial_states.size() != 1 &&
        job.initial_states.size() != static_cast<size_t>(job.episodes)) {
      throw InvalidArgument("init explicit needs one initial state or one per episode");
    }
  } else if (job.init != "fixed") {
    throw InvalidArgument("--init must be fixed or random, got '" + job.init + "'");
  }
  const EnvList list = client->ListEnvs();
  const EnvSpec& spec = FindSpec(list, job.env_id);

  // episodes per request: within --max-episodes and the message size
  const double values_per_step =
      spec.observation_space.dim() + 2.0 * spec.action_space.dim() + 1 + spec.state_dim + 0.25;
  const double episode_bytes = 8.0 * values_per_step * std::ceil(job.duration_s / spec.dt);
  int chunk = job.episodes_per_request;
  if (chunk <= 0) {
    const int by_size = static_cast<int>(0.5 * list.limits.max_message_bytes() / episode_bytes);
    const int threads = std::max<int>(1, list.limits.threads());
    chunk = std::min({std::max(by_size, 1), static_cast<int>(list.limits.max_episodes()),
                      std::max(2 * threads, 4)});
  }
  chunk = std::max(1, chunk);

  Demonstrations out;
  const auto start = std::chrono::steady_clock::now();
  for (int first = 0; first < job.episodes; first += chunk) {
    const int n = std::min(chunk, job.episodes - first);
    v1::Request request;
    v1::Demonstrate* d = request.mutable_demonstrate();
    d->set_env_id(job.env_id);
    OptionsToWire(job.options, d->mutable_options());
    d->set_teacher_id(job.teacher_id);
    OptionsToWire(job.teacher_options, d->mutable_teacher_options());
    d->set_episodes(static_cast<uint32_t>(n));
    d->set_seed(job.seed);
    d->set_init_mode(mode);
    if (mode == v1::Demonstrate::INIT_EXPLICIT) {
      for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd& s =
            job.initial_states[job.initial_states.size() == 1 ? 0 : first + i];
        d->add_initial_states()->mutable_values()->Assign(s.data(), s.data() + s.size());
      }
    }
    d->set_duration_s(job.duration_s);
    d->set_first_episode(static_cast<uint32_t>(first));
    const v1::Reply reply = client->Call(request, CallTimeout(*client, n, job.duration_s));
    const v1::DemonstrateReply& r = reply.demonstrate();
    if (out.episodes.empty()) out.spec = EnvSpecFromWire(r.spec());
    for (const v1::Episode& e : r.episodes()) {
      out.episodes.push_back(TrajectoryFromWire(e, out.spec.observation_space.dim(),
                                                out.spec.action_space.dim(), out.spec.state_dim));
    }
    if (job.progress) {
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "demonstrate: %d/%d episodes (%.1f s)\n",
                   static_cast<int>(out.episodes.size()), job.episodes, wall);
    }
  }
  return out;
}

v1::EvaluateReply EvaluateOnServer(Client* client, const EvaluationJob& job) {
  v1::Request request;
  v1::Evaluate* e = request.mutable_evaluate();
  e->set_env_id(job.env_id);
  OptionsToWire(job.options, e->mutable_options());
  if (job.policy != nullptr) {
    PolicyToWire(*job.policy, e->mutable_policy());
  } else {
    e->set_teacher_id(job.teacher_id);
  }
  OptionsToWire(job.teacher_options, e->mutable_teacher_options());
  e->set_protocol(job.protocol);
  e->set_seed(job.seed);
  e->set_duration_s(job.duration_s);
  e->set_return_trajectories(job.return_trajectories);
  const double duration = job.duration_s > 0 ? job.duration_s : 60.0;
  return client->Call(request, CallTimeout(*client, 100, duration)).evaluate();
}

}  // namespace demogym
