// The teacher contract of docs/design.md §5, written once and checked for
// every teacher in the registry (BuiltinTeachers()) on every env it drives:
// a new teacher is covered by registering it (and giving it a row in
// FindGridTargets() below, which the grid36 check asks for by name).
//
// Per-teacher data comes from its spec where it carries it (the envs it
// drives, its declared options); FindGridTargets() holds what it does not:
// the env options under which a teacher must solve grid36 (docs/design.md
// §8) and the protocol seed it was validated with. The per-teacher files
// keep what is specific to a controller: hand-computed actions, its
// trajectories, its modes and options.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/status.h"
#include "core/trajectory.h"
#include "envs/common/registry.h"
#include "teachers/common/parallel_episodes.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

// A teacher and one env it drives.
struct Pairing {
  std::string teacher;
  std::string env;
};

void PrintTo(const Pairing& p, std::ostream* os) { *os << p.teacher << " on " << p.env; }

std::vector<Pairing> RegisteredPairings() {
  std::vector<Pairing> pairings;
  for (const TeacherSpec& t : BuiltinTeachers().specs()) {
    for (const std::string& env : t.env_ids) pairings.push_back({t.id, env});
  }
  return pairings;
}

// "bangbang-pd" on "CartPoleSwingUp-v0" -> "bangbang_pd_CartPoleSwingUp_v0".
std::string TestName(const testing::TestParamInfo<Pairing>& info) {
  std::string name = info.param.teacher + "_" + info.param.env;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

// What a teacher's spec does not say: the env options under which it must
// solve grid36 (>= 35 of 36, docs/design.md §8), and the protocol seed.
// No variants: an excitation signal, with no success target.
// env_options: what every env of the pairing is made with (a task chosen by
// option).
struct GridTargets {
  std::vector<Options> variants;
  uint64_t seed = 1000;
  Options env_options = {};
};

const GridTargets* FindGridTargets(const std::string& teacher) {
  static const std::map<std::string, GridTargets> targets = {
      {"bangbang-pd", {{{{"sensor_noise_deg", 0.0}}, {{"sensor_noise_deg", 1.0}}}, 1000}},
      {"energy-lqr", {{{{"sensor_noise_deg", 0.0}}, {{"sensor_noise_deg", 0.1}}}, 1000}},
      // the env's default T_max (0.3) and docs/design.md §4.2's upper bound 0.5
      {"furuta-energy-lqr",
       {{{{"sensor_noise_deg", 0.0}},
         {{"sensor_noise_deg", 1.0}},
         {{"T_max", 0.5}, {"sensor_noise_deg", 0.0}},
         {{"T_max", 0.5}, {"sensor_noise_deg", 1.0}}},
        1000}},
      {"muscle-pid", {{{{"sensor_noise_deg", 0.0}}, {{"sensor_noise_deg", 0.5}}}, 1000000}},
      {"muscle-mlprs", {{}, 0}},
      {"bangbang-excite", {{}, 0}},
      // the env's own encoder and accelerometer noise, and 0.1 deg on every observation besides
      {"flex-lqg", {{{}, {{"sensor_noise_deg", 0.1}}}, 1000, {{"task", std::string("reach")}}}},
      {"uniform-random", {{}, 0}},  // the benchmark reference row: no success target
  };
  auto it = targets.find(teacher);
  return it == targets.end() ? nullptr : &it->second;
}

std::string Describe(const Options& options) {
  std::string text;
  for (const auto& [name, value] : options) {
    text += (text.empty() ? "" : ", ") + name + " " + FormatOptionValue(value);
  }
  return text;
}

class TeacherContractTest : public testing::TestWithParam<Pairing> {
 protected:
  const std::string& teacher() const { return GetParam().teacher; }
  const std::string& env_id() const { return GetParam().env; }
  // `extra` over the pairing's env options (FindGridTargets()).
  Options EnvOptions(const Options& extra = {}) const {
    Options merged = extra;
    if (const GridTargets* t = FindGridTargets(teacher())) {
      merged.insert(t->env_options.begin(), t->env_options.end());
    }
    return merged;
  }
};

// ---- which envs, which options ----

TEST_P(TeacherContractTest, DrivesOnlyItsEnvsAndNamesTheFittingTeachers) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make(env_id(), EnvOptions());
  EXPECT_NE(BuiltinTeachers().Make(teacher(), *env, {}), nullptr);
  const std::vector<std::string> fitting = BuiltinTeachers().TeachersFor(env_id());
  EXPECT_NE(std::find(fitting.begin(), fitting.end(), teacher()), fitting.end());

  // every other env is refused, and the message names that env's teachers
  const TeacherSpec* spec = BuiltinTeachers().Find(teacher());
  ASSERT_NE(spec, nullptr);
  for (const EnvSpec& other : BuiltinEnvs().specs()) {
    if (std::find(spec->env_ids.begin(), spec->env_ids.end(), other.id) != spec->env_ids.end()) {
      continue;
    }
    SCOPED_TRACE(other.id);
    std::string names;
    for (const std::string& t : BuiltinTeachers().TeachersFor(other.id)) {
      names += (names.empty() ? "" : ", ") + t;
    }
    std::unique_ptr<Env> wrong = BuiltinEnvs().Make(other.id, {});
    ExpectError([&] { BuiltinTeachers().Make(teacher(), *wrong, {}); }, ErrorCode::kInvalidArgument,
                "teachers for " + other.id + ": " + (names.empty() ? "none" : names));
  }
}

TEST_P(TeacherContractTest, BadOptionsAreClearErrors) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make(env_id(), EnvOptions());
  const auto make = [&](const Options& o) { BuiltinTeachers().Make(teacher(), *env, o); };
  ExpectError(
      [&] {
        make({{"no_such_option", 1.0}});
      },
      ErrorCode::kInvalidArgument, "unknown option 'no_such_option' for teacher " + teacher());
  // every declared option refuses a value of another type
  ExpectOptionTypesChecked(BuiltinTeachers().Find(teacher())->options, "teacher " + teacher(),
                           make);
}

TEST(TeacherRegistryTest, UnknownTeachersAreNotFound) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make(BuiltinEnvs().specs().front().id, {});
  ExpectError([&] { BuiltinTeachers().Make("no-such-teacher", *env, {}); }, ErrorCode::kNotFound,
              "unknown teacher 'no-such-teacher'");
  EXPECT_EQ(BuiltinTeachers().Find("no-such-teacher"), nullptr);
  // and every registered teacher drives a registered env
  for (const TeacherSpec& t : BuiltinTeachers().specs()) {
    EXPECT_FALSE(t.env_ids.empty()) << t.id;
    for (const std::string& e : t.env_ids) EXPECT_NE(BuiltinEnvs().FindSpec(e), nullptr) << t.id;
  }
}

// ---- behaviour ----

// Reset(seed) makes a teacher a function of the seed and what it sees: the
// same teacher again, or a fresh one, gives the same bytes; its outputs are
// finite and of the action's length.
TEST_P(TeacherContractTest, DeterministicGivenTheSeed) {
  const int steps =
      std::min(BuiltinEnvs().Make(env_id(), EnvOptions())->spec().max_episode_steps, 500);
  const Options noisy =
      EnvOptions({{"sensor_noise_deg", 1.0}, {"max_episode_steps", double(steps)}});
  std::unique_ptr<Env> env = BuiltinEnvs().Make(env_id(), noisy);
  std::unique_ptr<Controller> first = BuiltinTeachers().Make(teacher(), *env, {});
  std::unique_ptr<Controller> fresh = BuiltinTeachers().Make(teacher(), *env, {});
  const Trajectory a = RunEpisode(env.get(), first.get(), 3, nullptr);
  const Trajectory b = RunEpisode(env.get(), first.get(), 3, nullptr);
  const Trajectory c = RunEpisode(env.get(), fresh.get(), 3, nullptr);
  ASSERT_EQ(a.controller_actions.cols(), env->act_dim());
  EXPECT_TRUE(a.controller_actions.allFinite());
  const size_t bytes = a.controller_actions.size() * sizeof(double);
  ASSERT_EQ(a.controller_actions.size(), b.controller_actions.size());
  ASSERT_EQ(a.controller_actions.size(), c.controller_actions.size());
  EXPECT_EQ(0, std::memcmp(a.controller_actions.data(), b.controller_actions.data(), bytes))
      << "the same teacher after Reset";
  EXPECT_EQ(0, std::memcmp(a.controller_actions.data(), c.controller_actions.data(), bytes))
      << "a fresh teacher";

  // Reset clears whatever a run left behind: 1,000 actions on one
  // observation, then 1,007, then 1,000 again
  const Eigen::VectorXd obs = a.observations.row(0).transpose();
  auto sequence = [&](Controller* teacher, int n) {
    teacher->Reset(9);
    Eigen::VectorXd action(env->act_dim());
    std::vector<double> u;
    for (int i = 0; i < n; ++i) {
      teacher->Act(obs, action);
      u.insert(u.end(), action.data(), action.data() + action.size());
    }
    return u;
  };
  const std::vector<double> once = sequence(first.get(), 1000);
  sequence(first.get(), 1007);
  const std::vector<double> twice = sequence(first.get(), 1000);
  EXPECT_EQ(0, std::memcmp(once.data(), twice.data(), once.size() * sizeof(double)));
}

// grid36 with and without sensor noise: at least 35 of 36 and never a
// terminated episode (docs/design.md §5, §8).
TEST_P(TeacherContractTest, Grid36MeetsItsTarget) {
  const GridTargets* targets = FindGridTargets(teacher());
  ASSERT_NE(targets, nullptr) << teacher()
                              << " has no row in FindGridTargets() "
                                 "(tests/teachers/teacher_contract_test.cc): give the env options "
                                 "it must solve grid36 under, or none for an excitation signal";
  if (targets->variants.empty()) GTEST_SKIP() << teacher() << ": excitation, no grid36 target";
  for (const Options& options : targets->variants) {
    SCOPED_TRACE(Describe(options));
    const EvaluationResult r = RunExecutionProtocol(
        [&] { return BuiltinEnvs().Make(env_id(), EnvOptions(options)); },
        [&](const Env& env) { return BuiltinTeachers().Make(teacher(), env, {}); },
        ParseExecutionProtocol("grid36"), targets->seed, 2);
    EXPECT_GE(r.successes, 35);
    for (const EpisodeOutcome& o : r.outcomes) EXPECT_FALSE(o.terminated) << "episode " << o.index;
    std::printf("%s grid36 on %s, %s: %d/36\n", teacher().c_str(), env_id().c_str(),
                Describe(options).c_str(), r.successes);
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, TeacherContractTest, testing::ValuesIn(RegisteredPairings()),
                         TestName);

}  // namespace
}  // namespace demogym
