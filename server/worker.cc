#include "server/worker.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <utility>

#include "core/status.h"
#include "proto/message_conversion.h"
#include "server/step_reply_writer.h"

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

using Duration = std::chrono::steady_clock::duration;

// Whether a Reset/Step that has run envs up to j should stop here to let
// another job run: past its slice while jobs wait (docs/design.md §2.9).
class SliceClock {
 public:
  SliceClock(Duration slice, const std::atomic<int>* waiting)
      : slice_(slice), waiting_(waiting), start_(std::chrono::steady_clock::now()) {}
  bool Over() const {
    return waiting_ != nullptr && waiting_->load(std::memory_order_relaxed) > 0 &&
           std::chrono::steady_clock::now() - start_ >= slice_;
  }

 private:
  Duration slice_;
  const std::atomic<int>* waiting_;
  std::chrono::steady_clock::time_point start_;
};

// resets the shard's envs from `from` on: seeds and start states as in the
// request; returns the env to go on with (the shard's size: done)
size_t RunReset(Job* job, size_t from, const SliceClock& clock) {
  Shard& shard = *job->shard;
  const v1::Reset& request = *job->reset;
  const int obs_dim = shard.envs.front()->obs_dim();
  Eigen::VectorXd start;
  const Eigen::VectorXd* start_ptr = nullptr;
  if (request.initial_states_size() == 1) {
    start = StateFromWire(request.initial_states(0));
    start_ptr = &start;
  }
  for (size_t j = from; j < shard.envs.size(); ++j) {
    if (j > from && clock.Over()) return j;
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
  return shard.envs.size();
}

// steps the shard's envs from `from` on; with autoreset, an env whose
// episode ended on the previous step is reset instead (Gymnasium's NEXT_STEP
// mode); each env's Info goes out as its serialized record, in env order;
// returns the env to go on with (the shard's size: done)
size_t RunStep(Job* job, size_t from, const SliceClock& clock) {
  Shard& shard = *job->shard;
  if (from == 0) job->info_records.clear();
  const int obs_dim = shard.envs.front()->obs_dim();
  const int act_dim = shard.envs.front()->act_dim();
  for (size_t j = from; j < shard.envs.size(); ++j) {
    if (j > from && clock.Over()) return j;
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
    AppendInfoRecord(info, &job->info_records);
  }
  return shard.envs.size();
}

}  // namespace

uint64_t ClientTag(const std::string& client) {
  return std::hash<std::string>{}(client) | 1;  // never 0
}

void RunJob(Job* job, WorkerState* state) {
  job->next_env = 0;
  RunJobSlice(job, state, Duration::max(), nullptr);
}

bool RunJobSlice(Job* job, WorkerState* state, Duration slice, const std::atomic<int>* waiting) {
  const auto start = std::chrono::steady_clock::now();
  const SliceClock clock(slice, waiting);
  const size_t from = static_cast<size_t>(job->next_env);
  if (from == 0) {
    job->code = ErrorCode::kOk;
    job->message.clear();
    job->ran = Duration::zero();
  }
  try {
    switch (job->kind) {
      case JobKind::kMake:
        RunMake(job, state);
        break;
      case JobKind::kReset: {
        const size_t next = RunReset(job, from, clock);
        if (next < job->shard->envs.size()) {
          job->next_env = static_cast<int>(next);
          job->ran += std::chrono::steady_clock::now() - start;
          return false;
        }
        break;
      }
      case JobKind::kStep: {
        const size_t next = RunStep(job, from, clock);
        if (next < job->shard->envs.size()) {
          job->next_env = static_cast<int>(next);
          job->ran += std::chrono::steady_clock::now() - start;
          return false;
        }
        break;
      }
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
  job->next_env = 0;
  job->run_time = job->ran + (std::chrono::steady_clock::now() - start);
  return true;
}

WorkerThread::WorkerThread(Workers* workers, bool spin) : workers_(workers), spin_(spin) {
  lanes_.reserve(64);
  thread_ = std::thread(&WorkerThread::Run, this);
}

WorkerThread::~WorkerThread() { Stop(); }

void WorkerThread::Push(Job* job, bool from_start) {
  // into its client's lane (a new lane goes last in the turn order); wake
  // the worker only if it sleeps (a spinning one sees queued_)
  job->next_in_lane = nullptr;
  if (from_start) job->next_env = 0;
  bool wake = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Lane* lane = nullptr;
    for (Lane& l : lanes_) {
      if (l.client == job->client) {
        lane = &l;
        break;
      }
    }
    if (lane == nullptr) {
      lanes_.push_back(Lane{job->client, nullptr, nullptr});
      lane = &lanes_.back();
    }
    if (lane->tail == nullptr) {
      lane->head = job;
    } else {
      lane->tail->next_in_lane = job;
    }
    lane->tail = job;
    queued_.fetch_add(1, std::memory_order_release);
    wake = sleeping_;
  }
  if (wake) wake_.notify_one();
}

Job* WorkerThread::TakeLocked() {
  // the head of the lane whose turn it is; an emptied lane leaves the turn
  // order, keeping the others' order
  if (lanes_.empty()) return nullptr;
  if (turn_ >= lanes_.size()) turn_ = 0;
  Lane& lane = lanes_[turn_];
  Job* job = lane.head;
  lane.head = job->next_in_lane;
  job->next_in_lane = nullptr;
  if (lane.head == nullptr) {
    lanes_.erase(lanes_.begin() + static_cast<std::ptrdiff_t>(turn_));
  } else {
    ++turn_;
  }
  queued_.fetch_sub(1, std::memory_order_relaxed);
  return job;
}

void WorkerThread::RequeueLocked(Job* job) {
  // back at the head of its lane; its lane's turn comes after the others'
  for (Lane& l : lanes_) {
    if (l.client == job->client) {
      job->next_in_lane = l.head;
      l.head = job;
      queued_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
  }
  // turn_ points at the lane after the one that was taken from (or past
  // the end): inserting the lane just before it puts it last in the turn
  const size_t at = std::min(turn_, lanes_.size());
  lanes_.insert(lanes_.begin() + static_cast<std::ptrdiff_t>(at), Lane{job->client, job, job});
  turn_ = at + 1;
  queued_.fetch_add(1, std::memory_order_relaxed);
}

bool WorkerThread::SpinForWork(std::chrono::microseconds limit) const {
  // pause in the loop; every 64 rounds look at the clock and sched_yield,
  // so that a thread waiting for this core runs first
  const auto deadline = std::chrono::steady_clock::now() + limit;
  for (int spins = 0;; ++spins) {
    if (queued_.load(std::memory_order_acquire) > 0 || stop_.load(std::memory_order_relaxed)) {
      return true;
    }
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
    if ((spins & 63) == 63) {
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::yield();
    }
  }
}

void WorkerThread::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void WorkerThread::Run() {
  // serve jobs until Stop; then `state` frees the envs on this thread
  WorkerState state;
  bool last_short = false;
  for (;;) {
    if (spin_ && last_short && queued_.load(std::memory_order_acquire) == 0) SpinForWork(kSpin);
    Job* job = nullptr;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      while (!stop_ && lanes_.empty()) {
        sleeping_ = true;
        wake_.wait(lock);
        sleeping_ = false;
      }
      if (stop_) return;
      job = TakeLocked();
    }
    if (!RunJobSlice(job, &state, kSlice, &queued_)) {
      // another job waits: this one goes on after it (and after any other
      // client's whose turn comes first)
      std::lock_guard<std::mutex> lock(mutex_);
      RequeueLocked(job);
      last_short = false;
      continue;
    }
    last_short = job->run_time < kShortJob;
    workers_->Return(job);
  }
}

void Workers::StartInline() {
  size_ = 1;
  inline_ = true;
}

void Workers::Start(int threads) {
  // a thread per worker; one eventfd wakes the front end
  size_ = threads;
  completion_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (completion_fd_ < 0) {
    throw Internal("could not make an eventfd for the worker threads: errno " +
                   std::to_string(errno));
  }
  // spinning on a machine without a spare core takes the core the front end
  // or ZeroMQ's I/O thread needs (measured: docs/decisions.md "Fair
  // scheduling over clients")
  const bool spin = static_cast<int>(std::thread::hardware_concurrency()) >= threads + 2;
  for (int k = 0; k < threads; ++k) {
    threads_.push_back(std::make_unique<WorkerThread>(this, spin));
  }
}

void Workers::Dispatch(Job* job) {
  // direct mode: worker 0 is this thread
  if (inline_) {
    RunJob(job, &inline_state_);
    completed_.push_back(job);
    return;
  }
  ++dispatched_;
  threads_[job->worker]->Push(job);
}

void Workers::RunHere(Job* job, std::chrono::steady_clock::duration budget) {
  // a slice as a worker runs it with another job waiting: cut after `budget`
  static const std::atomic<int> always_waiting{1};
  if (inline_) {
    Dispatch(job);
    return;
  }
  job->next_env = 0;
  if (RunJobSlice(job, &inline_state_, budget, &always_waiting)) {
    completed_.push_back(job);
    return;
  }
  ++dispatched_;
  threads_[job->worker]->Push(job, false);
}

void Workers::Return(Job* job) {
  // into the outbox; wake the front end only if it may be asleep (see
  // PrepareToSleep: one of the two sees the other's store)
  {
    std::lock_guard<std::mutex> lock(outbox_mutex_);
    outbox_.push_back(job);
    returned_.fetch_add(1, std::memory_order_seq_cst);
  }
  if (sleeping_.load(std::memory_order_seq_cst)) {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t written = write(completion_fd_, &one, sizeof(one));
  }
}

Job* Workers::TakeCompleted() {
  // worker 0's first, then the outbox's in the order they came back
  if (!completed_.empty()) {
    Job* job = completed_.front();
    completed_.pop_front();
    return job;
  }
  if (outbox_taken_.empty() && returned_.load(std::memory_order_acquire) != taken_) {
    std::lock_guard<std::mutex> lock(outbox_mutex_);
    outbox_taken_.swap(outbox_);
    taken_ = returned_.load(std::memory_order_relaxed);
    std::reverse(outbox_taken_.begin(), outbox_taken_.end());
  }
  if (outbox_taken_.empty()) return nullptr;
  Job* job = outbox_taken_.back();
  outbox_taken_.pop_back();
  return job;
}

bool Workers::PrepareToSleep() {
  sleeping_.store(true, std::memory_order_seq_cst);
  if (returned_.load(std::memory_order_seq_cst) == taken_ && outbox_taken_.empty() &&
      completed_.empty()) {
    return true;
  }
  sleeping_.store(false, std::memory_order_relaxed);
  return false;
}

void Workers::Woke(bool fd_readable) {
  sleeping_.store(false, std::memory_order_relaxed);
  if (!fd_readable) return;
  uint64_t count = 0;
  [[maybe_unused]] const ssize_t got = read(completion_fd_, &count, sizeof(count));
}

Workers::SpinEnd Workers::AwaitCompletion(std::chrono::steady_clock::time_point deadline,
                                          int request_fd) const {
  auto next_probe = std::chrono::steady_clock::now() + kRequestProbe;
  for (int spins = 0;; ++spins) {
    if (returned_.load(std::memory_order_acquire) != taken_) return SpinEnd::kDone;
    if ((spins & 63) == 63) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return SpinEnd::kTimeout;
      if (request_fd >= 0 && now >= next_probe) {
        pollfd probe = {request_fd, POLLIN, 0};
        if (poll(&probe, 1, 0) > 0) return SpinEnd::kRequest;
        next_probe = now + kRequestProbe;
      }
    }
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
}

void Workers::Stop() {
  threads_.clear();  // each joins and frees its shards
  completed_.clear();
  outbox_.clear();
  outbox_taken_.clear();
  inline_state_.shards.clear();
  if (completion_fd_ >= 0) close(completion_fd_);
  completion_fd_ = -1;
}

}  // namespace server_internal
}  // namespace demogym
