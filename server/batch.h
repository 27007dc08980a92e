// Demonstrate and Evaluate: whole episodes run server-side (docs/design.md §2, §6, §8),
// on a batch thread of their own so that long jobs never hold up the
// front end or the step workers. The batch thread takes jobs in order and
// spreads each job's episodes over `threads` threads.
#ifndef DEMOGYM_SERVER_BATCH_H_
#define DEMOGYM_SERVER_BATCH_H_

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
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
  int max_episodes = 256;  // per request (--max-episodes)
  std::size_t max_reply_bytes = 64u << 20;
  const std::atomic<bool>* cancel = nullptr;
};

// Each throws Error (with the code to answer) for a bad request.
void RunDemonstrate(const v1::Demonstrate& request, const BatchContext& context,
                    v1::DemonstrateReply* out);
void RunEvaluate(const v1::Evaluate& request, const BatchContext& context, v1::EvaluateReply* out);

// A request handed to the batch thread and back, with its serialized reply.
struct BatchJob {
  std::string client;
  bool delimiter = false;
  v1::Request request;
  std::string reply;
  ErrorCode code = ErrorCode::kOk;  // for the log
  std::string message;
};

// Runs `job` on the calling thread: job->reply gets the serialized reply
// (an error reply for a bad request, with job->code and job->message set).
void RunBatchJob(BatchJob* job, const BatchContext& context);

// The batch thread. Finished jobs come back as BatchJob* (ownership passes
// back) over an inproc PAIR connected to `done_endpoint`, bound by the
// front end before the runner is made.
class BatchRunner {
 public:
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
  std::deque<std::unique_ptr<BatchJob>> queue_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_BATCH_H_
