// Work items the server's front end hands to the threads that own the envs.
//
// A handle's envs are split into contiguous shards; each shard lives on one
// worker and is only ever touched by that worker's thread. The front end
// pushes a `Job*` into the worker's inbox (a mutex and a condition variable)
// and gets the same pointer back in the shared outbox when the job is done
// (the mutexes order the two threads' reads and writes of the job); inputs
// are read from, and outputs written into, buffers the front end owns and
// does not touch meanwhile. An eventfd wakes the front end's poll when it
// sleeps, and it may spin briefly instead (docs/design.md §10).
#ifndef DEMOGYM_SERVER_WORKER_H_
#define DEMOGYM_SERVER_WORKER_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/random.h"
#include "core/status.h"
#include "envs/common/env.h"
#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace server_internal {

// Envs [begin, begin + envs.size()) of one handle.
struct Shard {
  int begin = 0;
  std::vector<std::unique_ptr<Env>> envs;
  std::vector<Rng> seed_streams;  // env i: Rng(seed + i, kEpisodeSeeds)
  std::vector<StepInfo> infos;    // reused across steps
  // with Make.label_with_teacher: one teacher per env labels every observation
  std::vector<std::unique_ptr<Controller>> labelers;
};

enum class JobKind { kMake, kReset, kStep, kClose };

struct Job {
  JobKind kind = JobKind::kStep;
  int worker = 0;
  void* owner = nullptr;   // front end's Op (Make) or Handle (Reset, Step); Close: none
  Shard* shard = nullptr;  // target; a Make job creates it

  // Make: envs [begin, begin + count) with the seed streams of `seed`.
  const EnvRegistry* registry = nullptr;
  const std::string* env_id = nullptr;
  const Options* options = nullptr;
  std::unique_ptr<Env> first_env;             // already made env for index `begin`
  const TeacherRegistry* teachers = nullptr;  // with a labelling teacher:
  const std::string* teacher_id = nullptr;    // empty: no labels
  const Options* teacher_options = nullptr;
  uint64_t seed = 0;
  int begin = 0;
  int count = 0;

  // Reset: the request (validated by the front end).
  const v1::Reset* reset = nullptr;
  // Step: this shard's actions (count x act_dim).
  const double* actions = nullptr;
  bool autoreset = false;  // vector handles: NEXT_STEP autoreset

  // Outputs, already offset to this shard's first env. Reset fills the
  // Info messages `infos`; Step appends each env's serialized Info record
  // to `info_records` instead (server/step_wire.h), cleared first and reused.
  double* obs = nullptr;
  double* rewards = nullptr;
  bool* terminated = nullptr;
  bool* truncated = nullptr;
  v1::Info** infos = nullptr;
  std::string info_records;

  // Result.
  ErrorCode code = ErrorCode::kOk;
  std::string message;
  bool episode_over = false;                       // of the shard's first env, after the job
  std::chrono::steady_clock::duration run_time{};  // how long RunJob took
};

// The shards one worker owns; only that worker's thread touches it.
struct WorkerState {
  std::unordered_map<Shard*, std::unique_ptr<Shard>> shards;
};

// Runs `job` on the calling thread (the owner of `state`). Never throws; a
// failure is reported in job->code and job->message.
void RunJob(Job* job, WorkerState* state);

class Workers;

// A worker thread: runs the jobs of its inbox in order, returns each to
// `workers`' outbox and, on Stop, frees the envs it owns on its own thread.
class WorkerThread {
 public:
  explicit WorkerThread(Workers* workers);
  ~WorkerThread();  // stops and joins
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

  void Push(Job* job);
  void Stop();

 private:
  void Run();

  Workers* workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job*> inbox_;
  bool stop_ = false;
  std::thread thread_;
};

// The workers of one front end: WorkerThreads 0 .. threads - 1, so the
// front end (which reads and writes the sockets) never steps an env
// (docs/design.md §2.9); in direct mode (StartInline) worker 0 is the
// caller's thread and its jobs run at once inside Dispatch. Every finished
// job comes back from TakeCompleted. Front end thread only, except Return
// (the worker threads).
class Workers {
 public:
  Workers() = default;
  ~Workers() { Stop(); }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  // Starts `threads` worker threads and the eventfd.
  void Start(int threads);
  // Direct mode: one worker, the calling thread itself.
  void StartInline();
  int size() const { return size_; }
  // Hands the job to its worker's thread (direct mode: runs it now).
  void Dispatch(Job* job);
  // The oldest finished job nobody has taken yet; nullptr if none.
  Job* TakeCompleted();

  // Waking the front end. Readable (poll it as a raw fd) after a worker
  // thread finished a job while the front end was about to sleep; the
  // handshake: PrepareToSleep() before polling (false: a job finished
  // meanwhile, do not sleep) and Woke() after, with whether the fd polled
  // readable.
  int completion_fd() const { return completion_fd_; }
  bool PrepareToSleep();
  void Woke(bool fd_readable);
  // Spins until a worker thread has finished a job the front end has not
  // taken, or `limit` passes; true if one has. For the few microseconds a
  // short Step takes (cheaper than sleeping and being woken on this
  // machine, docs/design.md §2.9).
  bool AwaitCompletion(std::chrono::microseconds limit) const;

  // Joins the threads (each frees its shards) and frees worker 0's shards
  // and what is left. Idempotent.
  void Stop();

  // Worker threads: hands a finished job back.
  void Return(Job* job);

 private:
  int size_ = 0;
  std::vector<std::unique_ptr<WorkerThread>> threads_;  // [k]: worker k
  bool inline_ = false;                                 // direct mode
  WorkerState inline_state_;
  std::deque<Job*> completed_;  // front end only: finished, not taken yet
  // the outbox the worker threads fill, and how many jobs went into it
  std::mutex outbox_mutex_;
  std::vector<Job*> outbox_;
  std::vector<Job*> outbox_taken_;  // front end only: swapped out of outbox_
  std::atomic<uint64_t> returned_{0};
  uint64_t taken_ = 0;  // front end only: returned_ when the outbox was last swapped
  std::atomic<bool> sleeping_{false};
  int completion_fd_ = -1;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_WORKER_H_
