#include "server/worker.h"

#include <Eigen/Core>
#include <cerrno>
#include <exception>
#include <utility>

#include "proto/wire.h"

namespace demogym {
namespace server_internal {
namespace {

Eigen::VectorXd StateFromWire(const v1::State& state) {
  return Eigen::Map<const Eigen::VectorXd>(state.values().data(), state.values_size());
}

// makes the shard's envs; the first one may come already made
void RunMake(Job* job, WorkerState* state) {
  auto shard = std::make_unique<Shard>();
  shard->begin = job->begin;
  shard->envs.reserve(job->count);
  shard->seed_streams.reserve(job->count);
  for (int j = 0; j < job->count; ++j) {
    if (j == 0 && job->first_env != nullptr) {
      shard->envs.push_back(std::move(job->first_env));
    } else {
      shard->envs.push_back(job->registry->Make(*job->env_id, *job->options));
    }
    shard->seed_streams.emplace_back(job->seed + static_cast<uint64_t>(job->begin + j),
                                     Stream::kEpisodeSeeds);
  }
  shard->infos.resize(job->count);
  if (job->teacher_id != nullptr && !job->teacher_id->empty()) {
    for (const std::unique_ptr<Env>& env : shard->envs) {
      shard->labelers.push_back(job->teachers->Make(*job->teacher_id, *env, *job->teacher_options));
    }
  }
  job->shard = shard.get();
  state->shards.emplace(shard.get(), std::move(shard));
}

// the labelling teacher's action for env j's observation (episode starts
// reset the teacher)
void Label(Shard* shard, size_t j, const Eigen::Ref<const Eigen::VectorXd>& obs, bool new_episode,
           StepInfo* info) {
  if (shard->labelers.empty()) return;
  Controller& teacher = *shard->labelers[j];
  if (new_episode) teacher.Reset(info->episode_seed);
  info->teacher_action.resize(shard->envs[j]->act_dim());
  teacher.Act(obs, info->teacher_action);
}

// resets every env of the shard: seeds and start states as in the request
void RunReset(Job* job) {
  Shard& shard = *job->shard;
  const v1::Reset& request = *job->reset;
  const int obs_dim = shard.envs.front()->obs_dim();
  Eigen::VectorXd start;
  const Eigen::VectorXd* start_ptr = nullptr;
  if (request.initial_states_size() == 1) {
    start = StateFromWire(request.initial_states(0));
    start_ptr = &start;
  }
  for (size_t j = 0; j < shard.envs.size(); ++j) {
    const int i = shard.begin + static_cast<int>(j);
    uint64_t seed = 0;
    if (request.seeds_size() == 0) {
      seed = shard.seed_streams[j].NextU64();
    } else {
      // a seeded reset also restarts the env's seed stream (Gymnasium)
      seed = request.seeds_size() == 1 ? request.seeds(0) + static_cast<uint64_t>(i)
                                       : request.seeds(i);
      shard.seed_streams[j] = Rng(seed, Stream::kEpisodeSeeds);
    }
    if (request.initial_states_size() > 1) {
      start = StateFromWire(request.initial_states(i));
      start_ptr = &start;
    }
    StepInfo& info = shard.infos[j];
    Eigen::Map<Eigen::VectorXd> obs(job->obs + j * obs_dim, obs_dim);
    shard.envs[j]->Reset(seed, start_ptr, obs, &info);
    info.autoreset = false;
    Label(&shard, j, obs, true, &info);
    InfoToWire(info, job->infos[j]);
  }
}

// steps every env of the shard; with autoreset, an env whose episode ended
// on the previous step is reset instead (Gymnasium's NEXT_STEP mode)
void RunStep(Job* job) {
  Shard& shard = *job->shard;
  const int obs_dim = shard.envs.front()->obs_dim();
  const int act_dim = shard.envs.front()->act_dim();
  for (size_t j = 0; j < shard.envs.size(); ++j) {
    Env& env = *shard.envs[j];
    StepInfo& info = shard.infos[j];
    Eigen::Map<Eigen::VectorXd> obs(job->obs + j * obs_dim, obs_dim);
    if (job->autoreset && env.episode_over()) {
      env.Reset(shard.seed_streams[j].NextU64(), nullptr, obs, &info);
      info.autoreset = true;
      job->rewards[j] = 0.0;
      job->terminated[j] = false;
      job->truncated[j] = false;
      Label(&shard, j, obs, true, &info);
    } else {
      Eigen::Map<const Eigen::VectorXd> action(job->actions + j * act_dim, act_dim);
      env.Step(action, obs, &job->rewards[j], &job->terminated[j], &job->truncated[j], &info);
      Label(&shard, j, obs, false, &info);
    }
    InfoToWire(info, job->infos[j]);
  }
}

// a blocking ZeroMQ call, repeated if a signal interrupted it
template <typename Call>
auto RetryOnSignal(Call call) {
  for (;;) {
    try {
      return call();
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
    }
  }
}

}  // namespace

void RunJob(Job* job, WorkerState* state) {
  job->code = ErrorCode::kOk;
  job->message.clear();
  try {
    switch (job->kind) {
      case JobKind::kMake:
        RunMake(job, state);
        break;
      case JobKind::kReset:
        RunReset(job);
        break;
      case JobKind::kStep:
        RunStep(job);
        break;
      case JobKind::kClose:
        state->shards.erase(job->shard);
        job->shard = nullptr;
        break;
    }
  } catch (const Error& e) {
    job->code = e.code();
    job->message = e.what();
  } catch (const std::exception& e) {
    job->code = ErrorCode::kInternal;
    job->message = std::string("internal error in a worker: ") + e.what();
  }
  // the env's own flag, also after a failure
  if (job->shard != nullptr && !job->shard->envs.empty()) {
    job->episode_over = job->shard->envs.front()->episode_over();
  }
}

WorkerThread::WorkerThread(zmq::context_t* context, std::string endpoint)
    : thread_(&WorkerThread::Run, this, context, std::move(endpoint)) {}

WorkerThread::~WorkerThread() {
  if (thread_.joinable()) thread_.join();
}

void WorkerThread::Run(zmq::context_t* context, const std::string& endpoint) {
  // serve jobs until the context is shut down; then `state` frees the envs
  // on this thread
  WorkerState state;
  try {
    zmq::socket_t socket(*context, zmq::socket_type::pair);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::sndhwm, 0);
    socket.set(zmq::sockopt::rcvhwm, 0);
    socket.connect(endpoint);
    for (;;) {
      Job* job = nullptr;
      const auto got =
          RetryOnSignal([&] { return socket.recv(zmq::mutable_buffer(&job, sizeof(job))); });
      if (!got || got->size != sizeof(job) || job == nullptr) continue;
      job->handoff.load(std::memory_order_acquire);
      RunJob(job, &state);
      job->handoff.store(2, std::memory_order_release);
      RetryOnSignal(
          [&] { return socket.send(zmq::const_buffer(&job, sizeof(job)), zmq::send_flags::none); });
    }
  } catch (const zmq::error_t&) {
    // ETERM: the server is shutting down
  }
}

void Workers::Start(zmq::context_t* context, int threads) {
  // workers 1.. get a thread and an inproc PAIR each
  sockets_.resize(threads);
  for (int k = 1; k < threads; ++k) {
    const std::string endpoint = "inproc://demogym-worker-" +
                                 std::to_string(reinterpret_cast<uintptr_t>(this)) + "-" +
                                 std::to_string(k);
    auto socket = std::make_unique<zmq::socket_t>(*context, zmq::socket_type::pair);
    socket->set(zmq::sockopt::linger, 0);
    socket->set(zmq::sockopt::sndhwm, 0);
    socket->set(zmq::sockopt::rcvhwm, 0);
    socket->bind(endpoint);
    sockets_[k] = std::move(socket);
    threads_.push_back(std::make_unique<WorkerThread>(context, endpoint));
  }
}

void Workers::Dispatch(Job* job) {
  // worker 0 runs on this thread; its results are taken by TakeCompleted
  if (job->worker == 0) {
    RunJob(job, &inline_state_);
    completed_.push_back(job);
    return;
  }
  job->handoff.store(1, std::memory_order_release);
  sockets_[job->worker]->send(zmq::const_buffer(&job, sizeof(job)), zmq::send_flags::none);
}

Job* Workers::Receive(int k) {
  Job* job = nullptr;
  if (!sockets_[k]->recv(zmq::mutable_buffer(&job, sizeof(job)), zmq::recv_flags::dontwait)) {
    return nullptr;
  }
  job->handoff.load(std::memory_order_acquire);
  return job;
}

Job* Workers::TakeCompleted() {
  if (completed_.empty()) return nullptr;
  Job* job = completed_.front();
  completed_.pop_front();
  return job;
}

void Workers::Stop() {
  threads_.clear();
  completed_.clear();
  inline_state_.shards.clear();
}

}  // namespace server_internal
}  // namespace demogym
