// Work items the server's front end hands to the threads that own the envs.
//
// A handle's envs are split into contiguous shards; each shard lives on one
// worker and is only ever touched by that worker's thread. The front end
// passes a `Job*` (an 8-byte message over an inproc PAIR socket) and gets the
// same pointer back when the job is done; inputs are read from, and outputs
// written into, buffers the front end owns and does not touch meanwhile.
#ifndef DEMOGYM_SERVER_WORKER_H_
#define DEMOGYM_SERVER_WORKER_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>
#include <zmq.hpp>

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

  // Outputs, already offset to this shard's first env.
  double* obs = nullptr;
  double* rewards = nullptr;
  bool* terminated = nullptr;
  bool* truncated = nullptr;
  v1::Info** infos = nullptr;

  // Hand-over flag: stored (release) by the sender right before the pointer
  // goes out and loaded (acquire) by the receiver right after it arrives.
  // ZeroMQ already orders the two threads; this states it in C++ terms (and
  // lets ThreadSanitizer see it).
  std::atomic<int> handoff{0};

  // Result.
  ErrorCode code = ErrorCode::kOk;
  std::string message;
  bool episode_over = false;  // of the shard's first env, after the job
};

// The shards one worker owns; only that worker's thread touches it.
struct WorkerState {
  std::unordered_map<Shard*, std::unique_ptr<Shard>> shards;
};

// Runs `job` on the calling thread (the owner of `state`). Never throws; a
// failure is reported in job->code and job->message.
void RunJob(Job* job, WorkerState* state);

// A worker thread serving jobs from an inproc PAIR socket bound at
// `endpoint` by the front end. Ends when the context is shut down and then
// frees the envs it owns.
class WorkerThread {
 public:
  WorkerThread(zmq::context_t* context, std::string endpoint);
  ~WorkerThread();  // joins; the context must have been shut down
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

 private:
  void Run(zmq::context_t* context, const std::string& endpoint);

  std::thread thread_;
};

// The workers of one front end. Worker 0 is the front end thread itself:
// its jobs run at once inside Dispatch and come back from TakeCompleted.
// Workers 1.. are WorkerThreads behind inproc PAIR sockets the front end
// polls. Front end thread only.
class Workers {
 public:
  Workers() = default;
  ~Workers() { Stop(); }  // the context must have been shut down
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  // Starts `threads` workers (threads - 1 threads) in `context`.
  void Start(zmq::context_t* context, int threads);
  int size() const { return static_cast<int>(sockets_.size()); }
  // The PAIR socket of worker k >= 1, to poll.
  zmq::socket_t& socket(int k) { return *sockets_[k]; }
  // Runs a job of worker 0 now, or hands the job to its worker's thread.
  void Dispatch(Job* job);
  // A job worker k >= 1 has finished, without blocking; nullptr if none.
  Job* Receive(int k);
  // The oldest job worker 0 has run and nobody has taken yet; nullptr if none.
  Job* TakeCompleted();
  void CloseSockets() { sockets_.clear(); }
  // Joins the threads (they end once the context is shut down) and frees
  // worker 0's shards and what is left.
  void Stop();

 private:
  std::vector<std::unique_ptr<zmq::socket_t>> sockets_;  // [0] unused
  std::vector<std::unique_ptr<WorkerThread>> threads_;
  WorkerState inline_state_;
  std::deque<Job*> completed_;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_WORKER_H_
