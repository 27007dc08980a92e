// What the throughput entries share (docs/design.md §10): fixed actions and
// the in-process baseline of N envs stepped like a vector env.
#ifndef DEMOGYM_BENCH_IN_PROCESS_ENVS_H_
#define DEMOGYM_BENCH_IN_PROCESS_ENVS_H_

#include <Eigen/Core>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "envs/common/env.h"

namespace demogym {
namespace bench {

// Fixed pseudo-random actions inside the action box, one row per env.
Eigen::MatrixXd MakeActions(const EnvSpec& spec, int num_envs);

// The in-process baseline, stepped like a vector env: per step, `threads`
// threads (the caller and threads - 1 helpers) each step a contiguous share
// of the envs and the step ends when all shares are done.
class InProcessEnvs {
 public:
  // `num_envs` envs of `env_id`, reset with seeds 0 .. num_envs - 1.
  InProcessEnvs(const std::string& env_id, int num_envs, int threads);
  ~InProcessEnvs();

  InProcessEnvs(const InProcessEnvs&) = delete;
  InProcessEnvs& operator=(const InProcessEnvs&) = delete;

  // Steps all envs, one synchronized step after another, for about
  // `seconds`; returns env-steps.
  double Run(double seconds, double* elapsed_s);

 private:
  void HelperLoop(int t);
  // Steps share `t`; an ended episode is reset in place of its next step
  // (NEXT_STEP autoreset), as the server does.
  void StepShare(int t);

  int threads_;
  std::vector<std::unique_ptr<Env>> envs_;
  Eigen::MatrixXd obs_;      // obs_dim x num_envs
  Eigen::MatrixXd actions_;  // act_dim x num_envs
  std::vector<StepInfo> infos_;

  std::mutex mutex_;
  std::condition_variable start_cv_;
  std::condition_variable done_cv_;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
  std::vector<std::thread> helpers_;
};

}  // namespace bench
}  // namespace demogym

#endif  // DEMOGYM_BENCH_IN_PROCESS_ENVS_H_
