#include "teachers/uniform_random.h"

#include <cmath>
#include <string>
#include <utility>

#include "core/random.h"
#include "core/status.h"
#include "envs/common/env.h"
#include "envs/common/registry.h"

namespace demogym {
namespace {

class UniformRandom : public Controller {
 public:
  UniformRandom(Eigen::VectorXd low, Eigen::VectorXd high)
      : low_(std::move(low)), high_(std::move(high)) {}

  void Reset(uint64_t episode_seed) override { rng_ = Rng(episode_seed, Stream::kTeacher); }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& /*obs*/,
           Eigen::Ref<Eigen::VectorXd> action) override {
    for (Eigen::Index i = 0; i < action.size(); ++i) action[i] = rng_.Uniform(low_[i], high_[i]);
  }

 private:
  Eigen::VectorXd low_, high_;
  Rng rng_;
};

}  // namespace

TeacherSpec UniformRandomSpec() {
  TeacherSpec spec;
  spec.id = "uniform-random";
  spec.description =
      "reference: every action component uniform over the action bounds each step, seeded "
      "by the episode (the benchmark's random row)";
  spec.source = "docs/design.md §8.8 (benchmark reference rows)";
  for (const EnvSpec& env : BuiltinEnvs().specs()) spec.env_ids.push_back(env.id);
  return spec;
}

std::unique_ptr<Controller> MakeUniformRandom(const Env& env, const Options& options) {
  OptionReader reader("teacher uniform-random", {}, options);
  const BoxSpace& space = env.spec().action_space;
  for (int i = 0; i < space.dim(); ++i) {
    if (!std::isfinite(space.low[i]) || !std::isfinite(space.high[i])) {
      throw InvalidArgument("teacher uniform-random needs finite action bounds; " + env.spec().id +
                            "'s action '" + space.names[i] + "' is unbounded");
    }
  }
  return std::make_unique<UniformRandom>(space.low, space.high);
}

}  // namespace demogym
