// DAgger's mixture (teachers/common/mixing.h) on the built-in envs and
// teachers, with small hand-written pupils.
#include "teachers/common/mixing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "core/status.h"
#include "envs/common/noise.h"
#include "envs/common/registry.h"
#include "teachers/common/rollout.h"

namespace demogym {
namespace {

// u = gain * sin(obs[2]) - 0.5 * obs[1] + 0.01 * (Act calls since Reset):
// stateful, so that its output shows whether it saw every observation
class CountingPupil : public Controller {
 public:
  explicit CountingPupil(double gain = 6.0) : gain_(gain) {}
  void Reset(uint64_t) override { count_ = 0; }
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> a) override {
    a.setConstant(gain_ * std::sin(obs[2]) - 0.5 * obs[1] + 0.01 * count_++);
  }

 private:
  double gain_;
  int count_ = 0;
};

std::unique_ptr<Env> CartPole(double steps, double actuator_power = 0.1) {
  return BuiltinEnvs().Make("CartPoleSwingUp-v0", {{"sensor_noise_deg", 1.0},
                                                   {"actuator_noise_power", actuator_power},
                                                   {"max_episode_steps", steps}});
}

std::unique_ptr<Controller> Teacher(const std::string& id, const Env& env) {
  return BuiltinTeachers().Make(id, env, {});
}

void ExpectSameRun(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.steps(), b.steps());
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.initial_state, b.initial_state);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.terminations, b.terminations);
  EXPECT_EQ(a.truncations, b.truncations);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.success, b.success);
}

// the labels a fresh teacher gives along the stored observation sequence
Eigen::MatrixXd ReplayTeacher(const std::string& id, const Env& env, const Trajectory& t) {
  std::unique_ptr<Controller> teacher = Teacher(id, env);
  teacher->Reset(t.seed);
  Eigen::MatrixXd labels(t.observations.rows(), env.act_dim());
  Eigen::VectorXd a(env.act_dim());
  for (int i = 0; i < t.observations.rows(); ++i) {
    teacher->Act(t.observations.row(i).transpose(), a);
    labels.row(i) = a.transpose();
  }
  return labels;
}

TEST(MixingTest, BetaOneIsTheTeacherAloneBitForBit) {
  std::unique_ptr<Env> env = CartPole(300);
  std::unique_ptr<Controller> teacher = Teacher("bangbang-pd", *env);
  CountingPupil pupil;
  const Trajectory alone = RunEpisode(env.get(), teacher.get(), 17, nullptr);
  const Trajectory mixed = RunMixedEpisode(env.get(), teacher.get(), &pupil, 1.0, 17, nullptr);
  ExpectSameRun(mixed, alone);
  EXPECT_EQ(mixed.controller_actions, alone.controller_actions);
  EXPECT_TRUE(alone.acted_by.empty());
  ASSERT_EQ(mixed.acted_by.size(), static_cast<size_t>(mixed.steps()));
  EXPECT_EQ(mixed.acted_by, std::vector<uint8_t>(mixed.steps(), 1));
}

TEST(MixingTest, BetaZeroIsThePupilAloneAndKeepsTheTeachersLabels) {
  std::unique_ptr<Env> env = CartPole(300);
  std::unique_ptr<Controller> teacher = Teacher("bangbang-pd", *env);
  CountingPupil pupil;
  const Eigen::VectorXd start = env->FixedInitialState();
  const Trajectory alone = RunEpisode(env.get(), &pupil, 5, &start);
  const Trajectory mixed = RunMixedEpisode(env.get(), teacher.get(), &pupil, 0.0, 5, &start);
  ExpectSameRun(mixed, alone);
  EXPECT_EQ(mixed.acted_by, std::vector<uint8_t>(mixed.steps(), 0));
  // the labels are the teacher's, not what was executed
  EXPECT_EQ(mixed.controller_actions, ReplayTeacher("bangbang-pd", *env, mixed));
  EXPECT_NE(mixed.controller_actions, alone.controller_actions);
}

// furuta-energy-lqr counts steps, draws from its own stream and switches
// modes; muscle-pid integrates the error: their labels depend on the whole
// observation history, which a fresh teacher replayed over the stored
// observations reproduces exactly only if the teacher saw every observation
TEST(MixingTest, LabelsAreAFreshTeachersAnswersAlongTheStoredObservations) {
  struct Case {
    std::string env, teacher;
  };
  for (const Case& c :
       {Case{"FurutaSwingUp-v0", "furuta-energy-lqr"}, Case{"MuscleArmReach-v0", "muscle-pid"},
        Case{"MuscleArmReach-v0", "muscle-mlprs"}, Case{"CartPoleSwingUpHome-v0", "energy-lqr"}}) {
    SCOPED_TRACE(c.teacher);
    std::unique_ptr<Env> env =
        BuiltinEnvs().Make(c.env, {{"sensor_noise_deg", 0.5}, {"max_episode_steps", 400.0}});
    std::unique_ptr<Controller> teacher = Teacher(c.teacher, *env);
    CountingPupil pupil(0.1);
    const Trajectory t = RunMixedEpisode(env.get(), teacher.get(), &pupil, 0.5, 3, nullptr);
    ASSERT_GT(t.steps(), 50);
    EXPECT_EQ(t.controller_actions, ReplayTeacher(c.teacher, *env, t));
    const int teacher_steps = std::count(t.acted_by.begin(), t.acted_by.end(), 1);
    EXPECT_GT(teacher_steps, 0);
    EXPECT_LT(teacher_steps, t.steps());
  }
}

// applied_t = clip(clip(u_t) + d_t) with d_t the env's own disturbance
// stream (untouched by the mixing) and u_t the teacher's label where
// acted_by says teacher, else the pupil's output at its Act call t
TEST(MixingTest, FractionOfTeacherStepsIsNearBetaAndActedByNamesTheAppliedAction) {
  const double beta = 0.3, power = 0.1;
  std::unique_ptr<Env> env = CartPole(200, power);
  std::unique_ptr<Controller> teacher = Teacher("bangbang-pd", *env);
  CountingPupil pupil;
  CountingPupil pupil_replay;
  const BoxSpace& box = env->spec().action_space;
  long steps = 0, teacher_steps = 0, telling = 0;
  for (uint64_t seed = 40; seed < 50; ++seed) {
    const Trajectory t = RunMixedEpisode(env.get(), teacher.get(), &pupil, beta, seed, nullptr);
    ASSERT_EQ(t.acted_by.size(), static_cast<size_t>(t.steps()));
    ActuatorDisturbance disturbance(1, power, 1.0, env->spec().dt);
    disturbance.Reset(seed);
    pupil_replay.Reset(seed);
    Eigen::VectorXd pupil_u(1), mine(1), other(1);
    for (int i = 0; i < t.steps(); ++i) {
      pupil_replay.Act(t.observations.row(i).transpose(), pupil_u);
      const Eigen::VectorXd teacher_u = t.controller_actions.row(i).transpose();
      const Eigen::VectorXd d = disturbance.Next();
      const bool by_teacher = t.acted_by[i] == 1;
      mine = by_teacher ? teacher_u : pupil_u;
      other = by_teacher ? pupil_u : teacher_u;
      box.Clip(mine);
      box.Clip(other);
      mine += d;
      other += d;
      box.Clip(mine);
      box.Clip(other);
      EXPECT_EQ(t.actions(i, 0), mine[0]) << "seed " << seed << " step " << i;
      telling += other[0] != mine[0];
    }
    steps += t.steps();
    teacher_steps += std::count(t.acted_by.begin(), t.acted_by.end(), 1);
  }
  // the check can tell teacher from pupil at most steps
  EXPECT_GT(telling, steps / 2);
  // binomial: |k/N - beta| <= 4 sqrt(beta (1 - beta) / N)
  ASSERT_GE(steps, 1000);
  const double fraction = static_cast<double>(teacher_steps) / steps;
  EXPECT_NEAR(fraction, beta, 4.0 * std::sqrt(beta * (1 - beta) / steps));
}

TEST(MixingTest, DrawsFollowTheEpisodeSeedAndNotTheThreadCount) {
  const auto make_env = [] { return CartPole(100); };
  const auto make_teacher = [](const Env& env) { return Teacher("bangbang-pd", env); };
  const auto make_pupil = [](const Env&) { return std::make_unique<CountingPupil>(); };
  std::vector<EpisodeStart> starts;
  for (uint64_t k = 0; k < 5; ++k) starts.push_back({100 + k, false, {}});
  starts.push_back({100, false, {}});  // a repeated seed repeats the episode
  const std::vector<Trajectory> one =
      RunMixedEpisodes(make_env, make_teacher, make_pupil, 0.5, starts, 1);
  const std::vector<Trajectory> two =
      RunMixedEpisodes(make_env, make_teacher, make_pupil, 0.5, starts, 2);
  for (size_t k = 0; k < starts.size(); ++k) {
    ExpectSameRun(one[k], two[k]);
    EXPECT_EQ(one[k].acted_by, two[k].acted_by);
    EXPECT_EQ(one[k].controller_actions, two[k].controller_actions);
  }
  EXPECT_EQ(one[0].acted_by, one[5].acted_by);
  EXPECT_NE(one[0].acted_by, one[1].acted_by);
  // no pupil: RunEpisode's episodes, without acted_by
  const std::vector<Trajectory> plain =
      RunMixedEpisodes(make_env, make_teacher, nullptr, 1.0, starts, 2);
  const std::vector<Trajectory> evaluated = RunEpisodes(make_env, make_teacher, starts, 1);
  for (size_t k = 0; k < starts.size(); ++k) {
    ExpectSameRun(plain[k], evaluated[k]);
    EXPECT_TRUE(plain[k].acted_by.empty());
  }
}

std::string MessageOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(MixingTest, BadBetaAndAMissingPupilAreErrorsNamingTheField) {
  for (double bad : {-0.1, 1.5, std::nan(""), HUGE_VAL}) {
    EXPECT_FALSE(MixingIsValid(bad, true)) << bad;
    const std::string m = MessageOf([&] { CheckMixing("Demonstrate.beta", bad, true); });
    EXPECT_NE(m.find("Demonstrate.beta must be a number in [0, 1]"), std::string::npos) << m;
  }
  const std::string no_pupil = MessageOf([] { CheckMixing("--beta", 0.5, false); });
  EXPECT_EQ(no_pupil.rfind("--beta = 0.5", 0), 0u) << no_pupil;
  EXPECT_NE(no_pupil.find("needs a pupil"), std::string::npos);
  EXPECT_FALSE(MixingIsValid(0.5, false));
  EXPECT_TRUE(MixingIsValid(1.0, false));
  EXPECT_TRUE(MixingIsValid(0.0, true));
  EXPECT_NO_THROW(CheckMixing("beta", 1.0, false));
  EXPECT_NO_THROW(CheckMixing("beta", 0.0, true));
}

TEST(MixingTest, TheLibraryTakesBetaAsCheckedAndCallsAnUncheckedOneABug) {
  // beta is checked where it enters (CheckMixing); one that reaches the
  // episode runner unchecked is the caller's bug: Internal, no episode run
  const auto make_env = [] { return CartPole(10); };
  const auto make_teacher = [](const Env& env) { return Teacher("bangbang-pd", env); };
  const ControllerMaker pupil = [](const Env&) { return std::make_unique<CountingPupil>(); };
  const struct {
    ControllerMaker make_pupil;
    double beta;
    const char* says;
  } unchecked[] = {{nullptr, 0.9, "without a pupil"}, {pupil, 1.5, "CheckMixing"}};
  for (const auto& c : unchecked) {
    try {
      RunMixedEpisodes(make_env, make_teacher, c.make_pupil, c.beta, {{1, false, {}}}, 1);
      ADD_FAILURE() << "beta " << c.beta << " ran";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInternal) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace demogym
