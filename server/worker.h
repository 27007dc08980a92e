// Work items the server's front end hands to the threads that own the envs.
//
// A handle's envs are split into contiguous shards; each shard lives on one
// worker and is touched by that worker's thread while it has a job, and by
// the front end only for a short Step between two of its handle's requests
// (RunHere; docs/design.md §2.9). The front end
// pushes a `Job*` into the worker's inbox (a mutex, and a condition variable
// the worker sleeps on after a short spin) and gets the same pointer back in
// the shared outbox when the job is done (the mutexes order the two threads'
// reads and writes of the job); inputs are read from, and outputs written
// into, buffers the front end owns and does not touch meanwhile. An eventfd
// wakes the front end's poll when it sleeps, and it may spin briefly instead
// (docs/design.md §2.9). The inbox is fair over clients: one lane per client,
// served round-robin, and a long Reset/Step yields to another client's job
// between envs once it has run for a slice (docs/design.md §2.9).
#ifndef DEMOGYM_SERVER_WORKER_H_
#define DEMOGYM_SERVER_WORKER_H_

#include <algorithm>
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

// The fair-scheduling key of a client's owner key (server/request_in_progress.h): jobs with
// the same tag share one lane of a worker's inbox. Never 0 (0: no client).
uint64_t ClientTag(const std::string& client);

struct Job {
  JobKind kind = JobKind::kStep;
  int worker = 0;
  uint64_t client = 0;     // ClientTag of the client it is for (0: the server's own)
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
  // to `info_records` instead (server/step_reply_writer.h), cleared first and reused.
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

  // The worker's own (its thread only, between Push and Return): the next
  // env of a Reset/Step cut short to let another client's job run, and the
  // link of the inbox lane the job waits in.
  int next_env = 0;
  std::chrono::steady_clock::duration ran{};
  Job* next_in_lane = nullptr;
};

// The shards one worker owns; only that worker's thread touches it.
struct WorkerState {
  std::unordered_map<Shard*, std::unique_ptr<Shard>> shards;
};

// Runs `job` on the calling thread (the owner of `state`). Never throws; a
// failure is reported in job->code and job->message.
void RunJob(Job* job, WorkerState* state);

// Runs `job` from job->next_env on, as RunJob; a Reset or Step stops after
// the env that takes the run past `slice` while `*waiting` > 0 (other jobs
// are queued), with job->next_env set to the env to go on with, and returns
// false then; true when the job is done. The envs are independent and each
// one's Info record is appended in env order, so the outputs are the same
// bytes however the job is cut.
bool RunJobSlice(Job* job, WorkerState* state, std::chrono::steady_clock::duration slice,
                 const std::atomic<int>* waiting);

class Workers;

// A worker thread: runs the jobs of its inbox, returns each to `workers`'
// outbox and, on Stop, frees the envs it owns on its own thread. The inbox
// has one lane per client (FIFO within it), served round-robin; a Reset or
// Step that has run for kSlice while another job waits is put back at the
// head of its lane and the next lane's job runs (docs/design.md §2.9). The
// lanes are intrusive lists through Job::next_in_lane in a vector that keeps
// its capacity, so pushing and taking allocate nothing once as many clients
// as ever before are queued at once.
class WorkerThread {
 public:
  // a long job yields after this much run time if another job waits
  static constexpr std::chrono::microseconds kSlice{250};
  // with a core to spare (`spin`), after a job shorter than kShortJob the
  // worker spins this long for the next one before sleeping: a wake-up from
  // the condition variable costs tens of microseconds (docs/design.md §2.9)
  static constexpr std::chrono::microseconds kShortJob{100};
  static constexpr std::chrono::microseconds kSpin{300};

  WorkerThread(Workers* workers, bool spin);
  ~WorkerThread();  // stops and joins
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

  // Queues `job` from its first env, or (from_start false) from
  // job->next_env on, as a job cut short goes on.
  void Push(Job* job, bool from_start = true);
  void Stop();

 private:
  struct Lane {
    uint64_t client = 0;
    Job* head = nullptr;
    Job* tail = nullptr;
  };
  void Run();
  // under mutex_: the next lane's head job (round-robin), or nullptr
  Job* TakeLocked();
  // under mutex_: puts a job that yielded back at the head of its lane
  void RequeueLocked(Job* job);
  // true once a job is queued or Stop was called, spinning at most `limit`
  bool SpinForWork(std::chrono::microseconds limit) const;

  Workers* workers_;
  const bool spin_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Lane> lanes_;  // the clients with queued jobs, in turn order
  size_t turn_ = 0;          // the lane whose turn is next
  std::atomic<int> queued_{0};
  bool sleeping_ = false;  // under mutex_: waiting on wake_
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// The workers of one front end: WorkerThreads 0 .. threads - 1, so the
// front end (which reads and writes the sockets) steps no env but for a
// short Step (RunHere, cut after a slice; docs/design.md §2.9); in direct mode (StartInline) worker
// 0 is the caller's thread and its jobs run at once inside Dispatch. Every finished job comes back
// from TakeCompleted. Front end thread only, except Return (the worker threads).
class Workers {
 public:
  Workers() = default;
  ~Workers() { Stop(); }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  // Starts `threads` worker threads and the eventfd. The workers spin for
  // their next job after a short one only when the machine has a core for
  // each of them, the front end and a client besides (docs/design.md §2.9).
  void Start(int threads);
  // Direct mode: one worker, the calling thread itself.
  void StartInline();
  int size() const { return size_; }
  // Hands the job to its worker's thread (direct mode: runs it now).
  void Dispatch(Job* job);
  // Runs a Reset/Step job on the calling thread (the front end) for at most
  // about `budget` (it stops after the env that takes it past `budget`),
  // then hands what is left to the job's worker, which goes on from that env
  // (direct mode: runs it all now). Safe because the job's shard is idle:
  // its handle's previous request has come back (docs/design.md §2.9).
  void RunHere(Job* job, std::chrono::steady_clock::duration budget);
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
  // taken (kDone), `deadline` passes (kTimeout) or, looked at every
  // kRequestProbe, `request_fd` (the ROUTER's ZMQ_FD) polls readable
  // (kRequest: a request came, maybe another handle's Step, which is read
  // and dispatched at once, docs/design.md §2.5.1). For the few
  // microseconds a short Step takes (cheaper than sleeping and being woken
  // on this machine, docs/design.md §2.9).
  enum class SpinEnd { kDone, kTimeout, kRequest };
  static constexpr std::chrono::microseconds kRequestProbe{10};
  SpinEnd AwaitCompletion(std::chrono::steady_clock::time_point deadline, int request_fd) const;
  // True while a job handed to a worker thread has not come back.
  bool Outstanding() const { return returned_.load(std::memory_order_acquire) != dispatched_; }
  // Jobs handed to the worker threads that have not come back.
  uint64_t OutstandingJobs() const {
    return dispatched_ - returned_.load(std::memory_order_acquire);
  }
  // True when the front end may spin on its jobs without taking a core from
  // them: each outstanding job (a busy worker) and the spinning front end
  // have a hardware thread of their own (docs/design.md §2.9).
  bool CoreToSpinOn() const { return OutstandingJobs() + 1 <= hardware_threads_; }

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
  uint64_t taken_ = 0;       // front end only: returned_ when the outbox was last swapped
  uint64_t dispatched_ = 0;  // front end only: jobs handed to the worker threads
  const uint64_t hardware_threads_ = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<bool> sleeping_{false};
  int completion_fd_ = -1;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_WORKER_H_
