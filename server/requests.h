// The request handlers (docs/design.md §2): Ping and ListEnvs answer at
// once; Make, Reset and Step check the request, hand one job per shard to
// the workers (Begin*) and reply once every job is back (Finish*); Close
// frees a handle's shards without waiting for them. Front end thread only.
#ifndef DEMOGYM_SERVER_REQUESTS_H_
#define DEMOGYM_SERVER_REQUESTS_H_

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "server/config.h"
#include "server/handle_table.h"
#include "server/log.h"
#include "server/replies.h"
#include "server/reply_cache.h"
#include "server/request_in_progress.h"
#include "server/worker.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace server_internal {

// Throws InvalidArgument naming the flag for a budget of the whole server
// (docs/design.md §11) that is not a positive number.
void CheckBudgets(const ServerConfig& config);

class Requests {
 public:
  // What the handlers need from the front end.
  class Host {
   public:
    virtual ~Host() = default;
    // Runs `job` on its worker; the job comes back through OnJobDone.
    virtual void Dispatch(Job* job) = 0;
    // Runs a Step job on the front end's thread for at most about `budget`,
    // the rest on its worker (Workers::RunHere); it comes back through
    // OnJobDone.
    virtual void RunHere(Job* job, Clock::duration budget) = 0;
    // True when no job is out with a worker and no request waits to be
    // read: a Step run on the front end now delays nobody else's.
    virtual bool FrontEndIdle() = 0;
    // Routes `op` as if it had just arrived (the requests that waited on a
    // handle).
    virtual void ProcessOp(std::unique_ptr<Op> op) = 0;
    // Before a Make of `n` envs by `client` is checked against the limits:
    // at --max-clients or --max-envs-total, frees the handles of clients
    // that disconnected (within their grace), oldest first, until it fits.
    virtual void MakeRoom(const std::string& client, int64_t n) = 0;
  };

  // Every pointer and reference must outlive the handlers.
  Requests(const ServerConfig& config, const EnvRegistry& registry, const TeacherRegistry& teachers,
           HandleTable* table, ReplyCache* cache, Replier* replier, Host* host, Logger log)
      : config_(config),
        registry_(registry),
        teachers_(teachers),
        table_(table),
        cache_(cache),
        replier_(replier),
        host_(host),
        log_(log) {}

  // Shards go to `threads` workers (0 .. threads - 1), the least loaded first.
  void SetThreads(int threads) { worker_load_.assign(threads, 0); }
  int threads() const { return static_cast<int>(worker_load_.size()); }

  // Each of these throws Error (with the code to answer) for a bad request,
  // before anything has changed.
  void Ping(const Op& op);
  void ListEnvs(const Op& op);
  // Takes *op (unless it throws) until its shards are made.
  void BeginMake(std::unique_ptr<Op>* op);
  // Take *op until the shards are done; `h` must be idle.
  void BeginReset(Handle* h, std::unique_ptr<Op>* op);
  void BeginStep(Handle* h, std::unique_ptr<Op>* op);
  // Replies, then routes the requests that waited on `h` (they find no handle).
  void Close(Handle* h, std::unique_ptr<Op>* op);
  // A job is back from its worker: finishes its request once all are.
  void OnJobDone(Job* job);
  // True (once) after a Reset/Step was dispatched whose handle's previous
  // request ran for less than kSpinWorthyRun on every shard: its reply is
  // microseconds away, so the front end may spin on it for a moment instead
  // of sleeping (Workers::AwaitCompletion, docs/design.md §2.9).
  bool TakeAwaitingShards() {
    const bool awaiting = awaiting_shards_;
    awaiting_shards_ = false;
    return awaiting;
  }
  // Takes `h` out of the table, has its shards freed by their workers and
  // returns the requests that waited on it.
  std::deque<std::unique_ptr<Op>> Release(Handle* h);
  // Stop: frees the Makes and Closes in flight.
  void Clear();

 private:
  void FinishMake(Op* op);
  void FinishHandleOp(Handle* h);
  void SendStepReply(const Handle& h, const Op& op);
  void DrainQueue(uint64_t id);
  void SendDetachedClose(int worker, Shard* shard);
  void SpecToWire(const EnvSpec& spec, v1::EnvSpec* out) const;
  // every shard to its worker thread (in direct mode worker 0 runs it at once)
  template <typename Jobs>
  void DispatchAll(Jobs* jobs) {
    for (auto& job : *jobs) host_->Dispatch(JobPtr(job));
  }
  static Job* JobPtr(Job& job) { return &job; }
  static Job* JobPtr(const std::unique_ptr<Job>& job) { return job.get(); }

  const ServerConfig& config_;
  const EnvRegistry& registry_;
  const TeacherRegistry& teachers_;
  HandleTable* table_;
  ReplyCache* cache_;
  Replier* replier_;
  Host* host_;
  const Logger log_;
  std::vector<int64_t> worker_load_;  // envs per worker
  std::unordered_map<Op*, std::unique_ptr<Op>> pending_makes_;
  std::unordered_map<Job*, std::unique_ptr<Job>> detached_jobs_;
  std::vector<const std::string*> info_parts_;  // SendStepReply's, reused
  bool awaiting_shards_ = false;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_REQUESTS_H_
