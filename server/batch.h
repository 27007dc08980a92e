// Demonstrate and Evaluate: whole episodes run server-side (docs/design.md §2, §6, §8),
// on a batch thread of their own so that long jobs never hold up the
// front end or the step workers. The batch thread takes jobs in order and
// spreads each job's episodes over `threads` threads.
#ifndef DEMOGYM_SERVER_BATCH_H_
#define DEMOGYM_SERVER_BATCH_H_

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace server_internal {

struct BatchContext {
  const EnvRegistry* envs = nullptr;
  const TeacherRegistry* teachers = nullptr;
  int threads = 1;
  // the per-request budgets (docs/design.md §11), defaults as ServerConfig's
  int max_episodes = 256;                         // --max-episodes
  std::size_t max_reply_bytes = 64u << 20;        // --max-message-bytes
  int64_t max_policy_weights = int64_t{1} << 20;  // --max-policy-weights
  int64_t max_request_steps = 4000000;            // --max-request-steps
  const std::atomic<bool>* cancel = nullptr;
};

// What one Demonstrate/Evaluate asks of the server, known before it runs
// (docs/design.md §11).
struct BatchPlan {
  Options options;             // the env options, max_episode_steps set from duration_s
  std::unique_ptr<Env> probe;  // an env made with them (checks the id and options)
  int episodes = 0;
  int64_t steps_per_episode = 0;
  double steps = 0;        // episodes x steps_per_episode
  double reply_bytes = 0;  // the reply's predicted size
};

// Check a request against the per-request budgets before anything big is
// built and return its plan. Throw ResourceExhausted naming the flag
// (--max-episodes, --max-policy-weights for the declared layer sizes of its
// policy, --max-request-steps, --max-message-bytes for its reply), or the
// code of a bad env id, option or duration.
BatchPlan PlanDemonstrate(const v1::Demonstrate& request, const BatchContext& context);
BatchPlan PlanEvaluate(const v1::Evaluate& request, const BatchContext& context);
// The plan of a request holding a Demonstrate or an Evaluate.
BatchPlan PlanBatchJob(const v1::Request& request, const BatchContext& context);

// The whole server's budget (docs/design.md §11): throws ResourceExhausted
// naming --max-reply-bytes-in-flight unless a job whose reply is predicted
// at `reply_bytes` fits beside the `in_flight` bytes of the jobs accepted
// and not yet answered: in_flight + reply_bytes <= limit.
void CheckReplyBytesInFlight(const v1::Request& request, std::size_t reply_bytes,
                             std::size_t in_flight, std::size_t limit);

// Each plans (above), then throws Error (with the code to answer) for a bad request.
void RunDemonstrate(const v1::Demonstrate& request, const BatchContext& context,
                    v1::DemonstrateReply* out);
void RunEvaluate(const v1::Evaluate& request, const BatchContext& context, v1::EvaluateReply* out);

struct DemonstrateRun;  // a Demonstrate under way (server/batch.cc)

// A request handed to the batch thread and back, with its serialized reply.
struct BatchJob {
  BatchJob();
  ~BatchJob();
  BatchJob(const BatchJob&) = delete;
  BatchJob& operator=(const BatchJob&) = delete;

  std::string client;
  bool delimiter = false;
  v1::Request request;
  // planned by the front end when it accepted the job (RunBatchJob plans
  // otherwise, and takes it); the predicted reply bytes count in flight
  // until the job is answered
  std::unique_ptr<BatchPlan> plan;
  std::size_t reply_bytes = 0;
  std::string reply;
  ErrorCode code = ErrorCode::kOk;  // for the log
  std::string message;
  // the batch thread's: a Demonstrate whose episodes have partly run
  std::unique_ptr<DemonstrateRun> run;
};

// Runs `job` on the calling thread (with its plan, made here if it has
// none): job->reply gets the serialized reply (an error reply for a bad
// request, with job->code and job->message set).
void RunBatchJob(BatchJob* job, const BatchContext& context);
// As RunBatchJob, but a Demonstrate runs at most `max_episodes` more
// episodes per call (it is planned and validated in the first): false
// while some are left, true once job->reply is set. The reply's bytes do
// not depend on how its episodes were cut (each is seeded and encoded at
// its own index).
bool RunBatchJobSlice(BatchJob* job, const BatchContext& context, int max_episodes);

// The batch thread. Finished jobs come back as BatchJob* (ownership passes
// back) over an inproc PAIR connected to `done_endpoint`, bound by the
// front end before the runner is made. Jobs wait in one lane per client,
// served round-robin; a Demonstrate runs kChunkRounds x threads episodes at
// a time and, when another client's job waits, lets it run before its next
// chunk (docs/design.md §2.9). Evaluate runs whole.
class BatchRunner {
 public:
  static constexpr int kChunkRounds = 2;

  BatchRunner(zmq::context_t* context, std::string done_endpoint, BatchContext batch);
  ~BatchRunner();  // cancels the running job and joins
  BatchRunner(const BatchRunner&) = delete;
  BatchRunner& operator=(const BatchRunner&) = delete;

  // Queues a job; false when `max_queued` jobs are already waiting.
  bool Submit(std::unique_ptr<BatchJob> job, std::size_t max_queued);

 private:
  void Run(zmq::context_t* context, const std::string& done_endpoint);

  BatchContext batch_;
  std::atomic<bool> cancel_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  struct Lane {
    std::string client;
    std::deque<std::unique_ptr<BatchJob>> jobs;
  };
  std::deque<Lane> lanes_;  // the clients with waiting jobs, in turn order
  size_t turn_ = 0;         // the lane whose turn is next
  std::size_t queued_ = 0;  // jobs waiting (not the running one)
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_BATCH_H_
