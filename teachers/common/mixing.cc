#include "teachers/common/mixing.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>
#include <string>
#include <thread>

#include "core/status.h"
#include "teachers/common/rollout.h"

namespace demogym {

void CheckMixing(double beta, bool has_pupil) {
  if (!std::isfinite(beta) || beta < 0.0 || beta > 1.0) {
    throw InvalidArgument(
        "beta must be a number in [0, 1] (the probability that the teacher's action is "
        "executed at a step), got " +
        std::to_string(beta));
  }
  if (beta < 1.0 && !has_pupil) {
    throw InvalidArgument("beta = " + std::to_string(beta) +
                          " < 1 needs a pupil to execute the other steps: give a pupil "
                          "policy, or leave beta at 1 for plain teacher demonstrations");
  }
}

MixedController::MixedController(Controller* teacher, Controller* pupil, double beta, int act_dim)
    : teacher_(teacher), pupil_(pupil), beta_(beta), act_dim_(act_dim), label_(act_dim) {
  CheckMixing(beta, pupil != nullptr);
}

void MixedController::Reset(uint64_t episode_seed) {
  teacher_->Reset(episode_seed);
  pupil_->Reset(episode_seed);
  rng_ = Rng(episode_seed, Stream::kMixing);
  labels_.clear();
  acted_.clear();
}

void MixedController::Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
                          Eigen::Ref<Eigen::VectorXd> action) {
  // both see the observation; the teacher's answer is the label
  teacher_->Act(obs, label_);
  labels_.insert(labels_.end(), label_.data(), label_.data() + act_dim_);
  pupil_->Act(obs, action);
  // U_t < beta: the teacher's action is executed
  const bool teacher_acts = rng_.Uniform() < beta_;
  acted_.push_back(teacher_acts ? 1 : 0);
  if (teacher_acts) action = label_;
}

void MixedController::Record(Trajectory* t) const {
  const int rows = t->steps() + 1;
  if (static_cast<int>(acted_.size()) < rows) {
    throw Internal("the mixed controller acted " + std::to_string(acted_.size()) +
                   " times in an episode of " + std::to_string(t->steps()) + " steps");
  }
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  t->controller_actions = Eigen::Map<const RowMatrix>(labels_.data(), rows, act_dim_);
  t->acted_by.assign(acted_.begin(), acted_.begin() + t->steps());
}

Trajectory RunMixedEpisode(Env* env, Controller* teacher, Controller* pupil, double beta,
                           uint64_t seed, const Eigen::VectorXd* initial_state) {
  MixedController mixed(teacher, pupil, beta, env->act_dim());
  Trajectory t = RunEpisode(env, &mixed, seed, initial_state);
  mixed.Record(&t);
  return t;
}

std::vector<Trajectory> RunMixedEpisodes(const EnvMaker& make_env,
                                         const ControllerMaker& make_teacher,
                                         const ControllerMaker& make_pupil, double beta,
                                         const std::vector<EpisodeStart>& starts, int threads,
                                         const std::atomic<bool>* cancel) {
  CheckMixing(beta, static_cast<bool>(make_pupil));
  const int n = static_cast<int>(starts.size());
  std::vector<Trajectory> out(n);
  // episodes are independent: hand them out to the threads in order
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;
  auto work = [&] {
    try {
      std::unique_ptr<Env> env = make_env();
      std::unique_ptr<Controller> teacher = make_teacher(*env);
      std::unique_ptr<Controller> pupil = make_pupil ? make_pupil(*env) : nullptr;
      for (int k = next++; k < n && !failed; k = next++) {
        if (cancel != nullptr && cancel->load()) {
          throw FailedPrecondition("the job was cancelled (server shutting down)");
        }
        const EpisodeStart& s = starts[k];
        const Eigen::VectorXd* state = s.has_state ? &s.state : nullptr;
        out[k] = pupil ? RunMixedEpisode(env.get(), teacher.get(), pupil.get(), beta, s.seed, state)
                       : RunEpisode(env.get(), teacher.get(), s.seed, state);
      }
    } catch (...) {
      if (!failed.exchange(true)) failure = std::current_exception();
    }
  };
  const int workers = std::max(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (int i = 1; i < workers; ++i) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

}  // namespace demogym
