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

bool MixingIsValid(double beta, bool has_pupil) {
  return std::isfinite(beta) && beta >= 0.0 && beta <= 1.0 && (beta == 1.0 || has_pupil);
}

void CheckMixing(const std::string& field, double beta, bool has_pupil) {
  if (!std::isfinite(beta) || beta < 0.0 || beta > 1.0) {
    throw InvalidArgument(
        field +
        " must be a number in [0, 1] (the probability that the teacher's action is "
        "executed at a step), got " +
        std::to_string(beta));
  }
  if (!MixingIsValid(beta, has_pupil)) {
    throw InvalidArgument(field + " = " + std::to_string(beta) +
                          " < 1 needs a pupil to execute the other steps: give a pupil "
                          "policy, or leave beta at 1 for plain teacher demonstrations");
  }
}

MixedController::MixedController(Controller* teacher, Controller* pupil, double beta, int act_dim)
    : teacher_(teacher), pupil_(pupil), beta_(beta), act_dim_(act_dim), label_(act_dim) {}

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
  std::vector<Trajectory> out(starts.size());
  RunEpisodesEach(make_env, make_teacher, make_pupil, beta, starts, threads, cancel,
                  [&](int k, Trajectory&& t) { out[k] = std::move(t); });
  return out;
}

}  // namespace demogym
