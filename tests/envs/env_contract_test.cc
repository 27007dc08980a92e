// The env contract of docs/design.md §3, written once and checked for every
// env in the registry (BuiltinEnvs()), the way Gymnasium's tests/envs run one
// set of checks over all registered envs: a new env is covered by
// registering it (and giving it a row in FindPlantFacts() below, which the
// success and termination checks ask for by name).
//
// Per-env data comes from the spec wherever it carries it: the action space
// (clipping, bad actions, the test signal), the observation space (every
// observation lies in it), dt and max_episode_steps (truncation, the noise
// hold, episode lengths), the execution grid and FixedInitialState()
// (starts), the declared options (bad option values). The per-env files keep
// what is specific to a plant: its physics against its reference model, its
// own options, its start distribution, its success predicate on hand-made
// windows.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/status.h"
#include "envs/common/env.h"
#include "envs/common/registry.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

// What the spec does not say about a plant (one row per env). "At rest"
// means under the action at the centre of the action space (zero for every
// env so far).
struct PlantFacts {
  // a goal at rest: from here the task stays solved to the end of the episode
  Eigen::VectorXd solved_start;
  double solved_reward = 0;  // the reward of every step from solved_start
  // from here the episode ends by termination; empty: the env never terminates
  Eigen::VectorXd terminal_start;
};

const PlantFacts* FindPlantFacts(const std::string& id) {
  static const std::map<std::string, PlantFacts> facts = [] {
    const Eigen::VectorXd upright = Eigen::Vector4d::Zero();  // [x or alpha, rate, angle, rate]
    Eigen::VectorXd on_target(5);  // [theta, thetadot, p1, p2, theta_ref]
    on_target << 0, 0, 3, 3, 0;
    std::map<std::string, PlantFacts> m;
    m["CartPoleSwingUp-v0"] = {upright, 1.0, {}};
    // 0.1 m before the track end, running out at 2 m/s
    m["CartPoleSwingUpHome-v0"] = {upright, 1.0, Eigen::Vector4d(2.3, 2.0, M_PI, 0)};
    m["FurutaSwingUp-v0"] = {upright, 1.0, {}};
    m["MuscleArmReach-v0"] = {on_target, 0.0, {}};
    // [q; qd] with 6 segments a link: hub 1 turning at 0.1 rad/s counts as excited
    Eigen::VectorXd turning = Eigen::VectorXd::Zero(28);
    turning[14] = 0.1;
    m["FlexArm-v0"] = {turning, 0.0, {}};
    // task reach: at rest on the targets (30 deg, -20 deg), straight links
    Eigen::VectorXd on_targets = Eigen::VectorXd::Zero(30);
    on_targets[0] = on_targets[28] = 30 * M_PI / 180;
    on_targets[7] = on_targets[29] = -20 * M_PI / 180;
    m["FlexArm-v0 task=reach"] = {on_targets, 0.0, {}};
    m["FlexArm-v0 task=reach observe_estimate"] = {on_targets, 0.0, {}};
    return m;
  }();
  auto it = facts.find(id);
  return it == facts.end() ? nullptr : &it->second;
}

std::vector<std::string> RegisteredEnvIds() {
  std::vector<std::string> ids;
  for (const EnvSpec& s : BuiltinEnvs().specs()) ids.push_back(s.id);
  return ids;
}

// An env as the contract checks it: a registered id made with `options`
// (a task other than the default, say) added to every option a check gives.
struct EnvVariant {
  std::string id;
  Options options;
  std::string name;  // the key of FindPlantFacts() and the test name
};

// Every registered env with its defaults, and the tasks chosen by option.
std::vector<EnvVariant> EnvVariants() {
  std::vector<EnvVariant> variants;
  for (const std::string& id : RegisteredEnvIds()) variants.push_back({id, {}, id});
  variants.push_back({"FlexArm-v0", {{"task", std::string("reach")}}, "FlexArm-v0 task=reach"});
  // the observer in the observation: its state must follow Reset and the seed as the plant's does
  variants.push_back({"FlexArm-v0",
                      {{"task", std::string("reach")}, {"observe_estimate", true}},
                      "FlexArm-v0 task=reach observe_estimate"});
  return variants;
}

// `extra` over the variant's own options (extra wins).
Options WithVariant(const EnvVariant& v, const Options& extra) {
  Options merged = extra;
  merged.insert(v.options.begin(), v.options.end());  // keeps the keys extra has
  return merged;
}

std::unique_ptr<Env> MakeVariant(const EnvVariant& v, const Options& extra) {
  return BuiltinEnvs().Make(v.id, WithVariant(v, extra));
}

void ExpectVariantRejects(const EnvVariant& v, const Options& options,
                          const std::string& fragment) {
  ExpectInvalidOptions(v.id, WithVariant(v, options), fragment);
}

// "CartPoleSwingUp-v0" -> "CartPoleSwingUp_v0" (test names take [A-Za-z0-9_]).
std::string TestName(const testing::TestParamInfo<EnvVariant>& info) {
  std::string name = info.param.name;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

bool SameBytes(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// One env and the buffers of its current episode.
struct Episode {
  std::unique_ptr<Env> env;
  Eigen::VectorXd obs;
  StepInfo info;
  double reward = 0;
  bool terminated = false, truncated = false;

  Episode(const EnvVariant& v, const Options& options)
      : env(MakeVariant(v, options)), obs(Eigen::VectorXd::Zero(env->obs_dim())) {}
  void Reset(uint64_t seed, const Eigen::VectorXd* start) {
    env->Reset(seed, start, obs, &info);
    terminated = truncated = false;
  }
  void Step(const Eigen::VectorXd& action) {
    env->Step(action, obs, &reward, &terminated, &truncated, &info);
  }
  bool over() const { return terminated || truncated; }
};

class EnvContractTest : public testing::TestWithParam<EnvVariant> {
 protected:
  // the registry's spec for an env with its defaults, else the made env's
  const EnvSpec& spec() const {
    if (GetParam().options.empty()) {
      const EnvSpec* s = BuiltinEnvs().FindSpec(GetParam().id);
      if (s == nullptr) throw Internal("no spec for " + GetParam().id);
      return *s;
    }
    if (made_spec_.id.empty()) made_spec_ = MakeVariant(GetParam(), {})->spec();
    return made_spec_;
  }
  // The middle of the action space: "at rest" (zero for every env so far).
  Eigen::VectorXd Centre() const {
    return 0.5 * (spec().action_space.low + spec().action_space.high);
  }
  Eigen::VectorXd HalfRange() const {
    return 0.5 * (spec().action_space.high - spec().action_space.low);
  }
  Eigen::VectorXd Fixed() const { return MakeVariant(GetParam(), {})->FixedInitialState(); }
  // The row of FindPlantFacts(); fails the test without one.
  const PlantFacts& Facts() const {
    const PlantFacts* facts = FindPlantFacts(GetParam().name);
    if (facts == nullptr) {
      throw Internal(GetParam().name +
                     " has no row in FindPlantFacts() (tests/envs/env_contract_test.cc): give "
                     "it a solved start at rest and, if it can terminate, a terminal start");
    }
    return *facts;
  }

 private:
  mutable EnvSpec made_spec_;
};

// ---- spaces and spec ----

TEST_P(EnvContractTest, SpecIsConsistentAndMatchesTheEnv) {
  const EnvSpec& s = spec();
  std::unique_ptr<Env> env = MakeVariant(GetParam(), {});
  const EnvSpec& made = env->spec();
  EXPECT_EQ(made.id, s.id);
  EXPECT_EQ(made.dt, s.dt);
  EXPECT_EQ(made.max_episode_steps, s.max_episode_steps);
  EXPECT_EQ(made.state_dim, s.state_dim);
  EXPECT_EQ(made.observation_space.low, s.observation_space.low);
  EXPECT_EQ(made.observation_space.high, s.observation_space.high);
  EXPECT_EQ(made.action_space.low, s.action_space.low);
  EXPECT_EQ(made.action_space.high, s.action_space.high);
  EXPECT_GT(s.dt, 0.0);
  EXPECT_GT(s.max_episode_steps, 0);
  EXPECT_GT(s.state_dim, 0);
  EXPECT_EQ(static_cast<int>(s.state_names.size()), s.state_dim);

  // boxes: one name and unit per component, low <= high
  for (const BoxSpace* box : {&s.observation_space, &s.action_space}) {
    EXPECT_GT(box->dim(), 0);
    EXPECT_EQ(box->high.size(), box->dim());
    EXPECT_EQ(static_cast<int>(box->names.size()), box->dim());
    EXPECT_EQ(static_cast<int>(box->units.size()), box->dim());
    EXPECT_TRUE((box->low.array() <= box->high.array()).all());
  }
  // actions are clipped into a finite, non-empty box
  EXPECT_TRUE(s.action_space.low.allFinite());
  EXPECT_TRUE(s.action_space.high.allFinite());
  EXPECT_TRUE((s.action_space.low.array() < s.action_space.high.array()).all());

  // options: each declared once, the common ones included
  std::set<std::string> names;
  for (const OptionSpec& o : s.options) EXPECT_TRUE(names.insert(o.name).second) << o.name;
  for (const OptionSpec& o : CommonOptionSpecs(1, 1.0))
    EXPECT_EQ(names.count(o.name), 1u) << o.name;

  // starts: the fixed one and grid36 (docs/design.md §8), published in the spec
  const Eigen::VectorXd fixed = env->FixedInitialState();
  EXPECT_EQ(fixed.size(), s.state_dim);
  EXPECT_TRUE(fixed.allFinite());
  EXPECT_EQ(s.execution_grid.size(), 36u);
  const std::vector<Eigen::VectorXd> grid = env->ExecutionGrid();
  ASSERT_EQ(grid.size(), s.execution_grid.size());
  ASSERT_EQ(made.execution_grid.size(), s.execution_grid.size());
  for (size_t k = 0; k < grid.size(); ++k) {
    EXPECT_EQ(grid[k].size(), s.state_dim) << k;
    EXPECT_TRUE(grid[k].allFinite()) << k;
    EXPECT_EQ(grid[k], s.execution_grid[k]) << k;
    EXPECT_EQ(made.execution_grid[k], s.execution_grid[k]) << k;
  }
}

TEST_P(EnvContractTest, ObservationsLieInTheObservationSpace) {
  const EnvSpec& s = spec();
  Episode e(GetParam(), {});
  const BoxSpace& box = e.env->spec().observation_space;
  auto run = [&](uint64_t seed, const Eigen::VectorXd* start) {
    e.Reset(seed, start);
    EXPECT_TRUE(box.Contains(e.obs)) << "reset " << e.obs.transpose();
    for (int i = 0; i < 10 && !e.over(); ++i) {
      e.Step(Centre());
      EXPECT_TRUE(box.Contains(e.obs)) << "step " << i << ": " << e.obs.transpose();
    }
  };
  for (const Eigen::VectorXd& start : s.execution_grid) run(0, &start);
  const Eigen::VectorXd fixed = Fixed();
  run(0, &fixed);
  for (uint64_t seed = 0; seed < 10; ++seed) run(seed, nullptr);  // the start distribution
}

// ---- seeding and reset determinism ----

TEST_P(EnvContractTest, SameSeedSameBytesDifferentSeedDifferent) {
  const EnvSpec& s = spec();
  // the noise sources: sensor noise, and an actuator disturbance of std 5 %
  // of the half range held for two control periods
  const double hold = 2 * s.dt;
  const double power = std::pow(0.05 * HalfRange().minCoeff(), 2) * hold;
  const Options sensor = {{"sensor_noise_deg", 1.0}};
  const Options actuator = {{"actuator_noise_power", power}, {"actuator_noise_hold_s", hold}};
  Options noisy = sensor;
  noisy.insert(actuator.begin(), actuator.end());
  const int steps = std::min(s.max_episode_steps, 1000);
  // everything one episode reports, from `start` (nullptr: a random start)
  auto record = [&](Episode* e, uint64_t seed, const Eigen::VectorXd* start) {
    std::vector<double> bytes;
    auto put = [&](const Eigen::VectorXd& v) {
      bytes.insert(bytes.end(), v.data(), v.data() + v.size());
    };
    e->Reset(seed, start);
    put(e->obs);
    put(e->info.state);
    for (int i = 0; i < steps && !e->over(); ++i) {
      const Eigen::VectorXd action = Centre() + 0.2 * std::sin(0.1 * i) * HalfRange();
      e->Step(action);
      put(e->obs);
      put(e->info.state);
      put(e->info.applied_action);
      bytes.push_back(e->reward);
    }
    return bytes;
  };
  Episode first(GetParam(), noisy), twin(GetParam(), noisy), other(GetParam(), noisy);
  const std::vector<double> a = record(&first, 7, nullptr);
  EXPECT_TRUE(SameBytes(a, record(&twin, 7, nullptr))) << "another env, the same seed";
  EXPECT_TRUE(SameBytes(a, record(&first, 7, nullptr))) << "the same env reset, the same seed";
  EXPECT_FALSE(SameBytes(a, record(&other, 8, nullptr))) << "another seed";

  // from one explicit start each noise source alone follows the seed
  const Eigen::VectorXd start = Fixed();
  for (const Options& one : {sensor, actuator}) {
    SCOPED_TRACE(one.begin()->first);
    Episode x(GetParam(), one), y(GetParam(), one);
    const std::vector<double> b = record(&x, 7, &start);
    EXPECT_TRUE(SameBytes(b, record(&y, 7, &start)));
    EXPECT_FALSE(SameBytes(b, record(&y, 8, &start)));
  }
}

TEST_P(EnvContractTest, InitialStatesOptionIsUsedInTurnAndResetReportsTheStart) {
  const EnvSpec& s = spec();
  ASSERT_GE(s.execution_grid.size(), 2u);
  const Eigen::VectorXd& row0 = s.execution_grid.front();
  const Eigen::VectorXd& row1 = s.execution_grid[s.execution_grid.size() / 2];
  ASSERT_NE(row0, row1);
  std::vector<double> rows(row0.data(), row0.data() + row0.size());
  rows.insert(rows.end(), row1.data(), row1.data() + row1.size());
  Episode e(GetParam(), {{"initial_states", rows}});
  auto expect_start = [&](const Eigen::VectorXd& expected) {
    ASSERT_EQ(e.info.state.size(), s.state_dim);
    for (int i = 0; i < s.state_dim; ++i) {
      EXPECT_NEAR(e.info.state[i], expected[i], 1e-9 * (1 + std::abs(expected[i]))) << i;
    }
    EXPECT_EQ(e.env->state(), e.info.state);
  };
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    e.Reset(k, nullptr);
    expect_start(k % 2 == 0 ? row0 : row1);
    EXPECT_EQ(e.env->episodes_started(), k + 1);
    EXPECT_EQ(e.info.episode_seed, static_cast<uint64_t>(k));
    EXPECT_EQ(e.info.elapsed_steps, 0);
    EXPECT_FALSE(e.info.has_success);
    EXPECT_EQ(e.info.applied_action, Eigen::VectorXd::Zero(s.action_space.dim()));
  }
  // an explicit start overrides the option
  const Eigen::VectorXd fixed = Fixed();
  e.Reset(3, &fixed);
  expect_start(fixed);
}

// ---- options ----

TEST_P(EnvContractTest, BadOptionsAreClearErrors) {
  const EnvSpec& s = spec();
  const int n_obs = s.observation_space.dim();
  ExpectVariantRejects(GetParam(), {{"no_such_option", 1.0}}, "unknown option 'no_such_option'");
  ExpectVariantRejects(GetParam(), {{"physics_dt", 0.3 * s.dt}}, "physics_dt");
  ExpectVariantRejects(GetParam(), {{"max_episode_steps", 2.5}}, "whole number of steps");
  ExpectVariantRejects(GetParam(), {{"sensor_noise_std", std::vector<double>(n_obs + 1, 0.1)}},
                       "needs " + std::to_string(n_obs) + " values");
  ExpectVariantRejects(
      GetParam(),
      {{"sensor_noise_std", std::vector<double>(n_obs, 0.1)}, {"sensor_noise_deg", 1.0}},
      "not both");
  if (s.state_dim > 1) {
    ExpectVariantRejects(GetParam(),
                         {{"initial_states", std::vector<double>(s.state_dim - 1, 0.0)}},
                         "multiple of " + std::to_string(s.state_dim));
  }
  // every declared option refuses a value of another type
  ExpectOptionTypesChecked(s.options, s.id, [&](const Options& o) { MakeVariant(GetParam(), o); });
}

TEST(EnvRegistryTest, UnknownIdsAndDoubleRegistrationsAreErrors) {
  ExpectError([] { BuiltinEnvs().Make("NoSuchEnv-v9", {}); }, ErrorCode::kNotFound,
              "unknown env id 'NoSuchEnv-v9'");
  EXPECT_EQ(BuiltinEnvs().FindSpec("NoSuchEnv-v9"), nullptr);
  for (const std::string& id : RegisteredEnvIds()) {
    ExpectError([] { BuiltinEnvs().Make("NoSuchEnv-v9", {}); }, ErrorCode::kNotFound, id);
  }
  // a registry refuses an id twice, and a factory that makes another env
  const std::string id = RegisteredEnvIds().front();
  const EnvFactory make = [id](const Options& o) { return BuiltinEnvs().Make(id, o); };
  EnvRegistry registry;
  registry.Add(id, make);
  ASSERT_NE(registry.FindSpec(id), nullptr);
  ExpectError([&] { registry.Add(id, make); }, ErrorCode::kInternal, "registered twice");
  ExpectError([&] { registry.Add("Other-v0", make); }, ErrorCode::kInternal, "reports id");
}

// ---- actions ----

TEST_P(EnvContractTest, ClippingIsReportedAndApplied) {
  const EnvSpec& s = spec();
  const Eigen::VectorXd start = Fixed();
  const Eigen::VectorXd range = s.action_space.high - s.action_space.low;
  for (const bool upper : {true, false}) {
    SCOPED_TRACE(upper ? "above high" : "below low");
    const Eigen::VectorXd& bound = upper ? s.action_space.high : s.action_space.low;
    const Eigen::VectorXd beyond = bound + (upper ? 1.5 : -1.5) * range;
    Episode over(GetParam(), {}), at(GetParam(), {});
    over.Reset(0, &start);
    over.Step(beyond);
    EXPECT_TRUE(over.info.action_clipped);
    EXPECT_EQ(over.info.applied_action, bound);
    // the same as asking for the bound itself
    at.Reset(0, &start);
    at.Step(bound);
    EXPECT_FALSE(at.info.action_clipped);
    EXPECT_EQ(at.info.applied_action, bound);
    EXPECT_EQ(over.obs, at.obs);
    EXPECT_EQ(over.info.state, at.info.state);
    EXPECT_EQ(over.reward, at.reward);
  }
  // inside the box the action is applied as given
  Episode inside(GetParam(), {});
  inside.Reset(0, &start);
  const Eigen::VectorXd action = Centre() + 0.5 * HalfRange();
  inside.Step(action);
  EXPECT_FALSE(inside.info.action_clipped);
  EXPECT_EQ(inside.info.applied_action, action);
}

TEST_P(EnvContractTest, BadActionsBadStartsAndStepBeforeResetLeaveTheEnvAlone) {
  const EnvSpec& s = spec();
  Episode e(GetParam(), {});
  ExpectError([&] { e.Step(Centre()); }, ErrorCode::kFailedPrecondition, "before reset");
  ExpectError([&] { e.env->CheckAction(Centre()); }, ErrorCode::kFailedPrecondition,
              "before reset");
  EXPECT_FALSE(e.env->has_reset());

  e.Reset(3, nullptr);
  const Eigen::VectorXd state = e.env->state(), obs = e.obs;
  const int n = s.action_space.dim();
  for (int i = 0; i < n; ++i) {
    for (double bad :
         {std::nan(""), static_cast<double>(INFINITY), -static_cast<double>(INFINITY)}) {
      Eigen::VectorXd action = Centre();
      action[i] = bad;
      ExpectError([&] { e.Step(action); }, ErrorCode::kInvalidArgument, "actions must be finite");
    }
  }
  for (int length : {n - 1, n + 1}) {
    ExpectError([&] { e.Step(Eigen::VectorXd::Zero(length)); }, ErrorCode::kInvalidArgument,
                "takes an action of " + std::to_string(n) + " values");
  }
  // starts of the wrong length or with a NaN are refused before anything changes
  Eigen::VectorXd nan_start = Fixed();
  nan_start[0] = std::nan("");
  const Eigen::VectorXd short_start = Eigen::VectorXd::Zero(s.state_dim - 1);
  ExpectError([&] { e.Reset(4, &short_start); }, ErrorCode::kInvalidArgument,
              "initial state needs");
  ExpectError([&] { e.Reset(4, &nan_start); }, ErrorCode::kInvalidArgument, "NaN or Inf");
  EXPECT_EQ(e.env->state(), state);
  EXPECT_EQ(e.obs, obs);
  EXPECT_EQ(e.env->elapsed_steps(), 0);
  EXPECT_EQ(e.env->episode_seed(), 3u);
  EXPECT_EQ(e.env->episodes_started(), 1);

  // the episode goes on as if nothing had been asked
  e.Step(Centre());
  EXPECT_EQ(e.env->elapsed_steps(), 1);
}

// ---- action delay ----

// One episode of `e` from `start` under `actions` (stopping early if it
// ends): every observation, true state, applied action, reward and the
// clipping flags, as bytes to compare.
struct Recorded {
  std::vector<double> bytes;
  std::vector<bool> clipped;
  int steps = 0;
  bool terminated = false;
};

Recorded RecordEpisode(Episode* e, uint64_t seed, const Eigen::VectorXd& start,
                       const std::vector<Eigen::VectorXd>& actions) {
  Recorded r;
  auto put = [&](const Eigen::VectorXd& v) {
    r.bytes.insert(r.bytes.end(), v.data(), v.data() + v.size());
  };
  e->Reset(seed, &start);
  put(e->obs);
  for (const Eigen::VectorXd& a : actions) {
    if (e->over()) break;
    e->Step(a);
    put(e->obs);
    put(e->info.state);
    put(e->info.applied_action);
    r.bytes.push_back(e->reward);
    r.clipped.push_back(e->info.action_clipped);
    ++r.steps;
  }
  r.terminated = e->terminated;
  return r;
}

TEST_P(EnvContractTest, ActionDelayShiftsTheActionsByWholeStepsBitForBit) {
  const EnvSpec& s = spec();
  // both noise sources on, so that their streams are shown to stay in step
  const double hold = 2 * s.dt;
  const Options noisy = {
      {"sensor_noise_deg", 1.0},
      {"actuator_noise_power", std::pow(0.05 * HalfRange().minCoeff(), 2) * hold},
      {"actuator_noise_hold_s", hold}};
  const int steps = std::min(s.max_episode_steps, 150);
  // a test signal that leaves the action Box at its peaks (clipped on entry)
  std::vector<Eigen::VectorXd> actions;
  for (int i = 0; i < steps; ++i)
    actions.push_back(Centre() + 1.3 * std::sin(0.1 * i + 0.3) * HalfRange());
  const Eigen::VectorXd start = s.execution_grid[s.execution_grid.size() / 3];

  // d = 0 is the env without the option, bit for bit
  {
    Options zero = noisy;
    zero["action_delay_steps"] = 0.0;
    Episode plain(GetParam(), noisy), explicit_zero(GetParam(), zero);
    EXPECT_EQ(explicit_zero.env->action_delay_steps(), 0);
    const Recorded a = RecordEpisode(&plain, 5, start, actions);
    const Recorded b = RecordEpisode(&explicit_zero, 5, start, actions);
    EXPECT_TRUE(SameBytes(a.bytes, b.bytes));
  }

  for (const int d : {1, 3}) {
    SCOPED_TRACE("action_delay_steps " + std::to_string(d));
    Options delayed_options = noisy;
    delayed_options["action_delay_steps"] = static_cast<double>(d);
    Episode delayed(GetParam(), delayed_options), undelayed(GetParam(), noisy);
    ASSERT_EQ(delayed.env->action_delay_steps(), d);
    const Eigen::VectorXd neutral = delayed.env->NeutralAction();
    ASSERT_EQ(neutral.size(), s.action_space.dim());
    EXPECT_TRUE(s.action_space.Contains(neutral));
    // the undelayed env is given (neutral x d, a_0 .. a_{T-1-d})
    std::vector<Eigen::VectorXd> shifted(d, neutral);
    shifted.insert(shifted.end(), actions.begin(), actions.end() - d);
    // two episodes in a row: Reset refills the queue with the neutral action
    for (const uint64_t seed : {11u, 12u}) {
      SCOPED_TRACE(seed);
      const Recorded a = RecordEpisode(&delayed, seed, start, actions);
      const Recorded b = RecordEpisode(&undelayed, seed, start, shifted);
      EXPECT_EQ(a.steps, b.steps);
      EXPECT_EQ(a.terminated, b.terminated);
      EXPECT_TRUE(SameBytes(a.bytes, b.bytes))
          << "the delayed episode differs from the shifted one";
      // action_clipped speaks of the action just given, not of the one applied
      int clipped = 0;
      for (int k = 0; k + d < b.steps; ++k) {
        EXPECT_EQ(a.clipped[k], b.clipped[k + d]) << "step " << k;
        clipped += a.clipped[k];
      }
      EXPECT_GT(clipped, 0) << "the test signal should leave the action Box";
    }
    // without the disturbance the first d applied actions are the neutral one
    Episode quiet(GetParam(), {{"action_delay_steps", static_cast<double>(d)}});
    quiet.Reset(0, &start);
    for (int k = 0; k < d; ++k) {
      quiet.Step(actions[k]);
      EXPECT_EQ(quiet.info.applied_action, neutral) << "step " << k;
    }
    quiet.Step(actions[d]);
    Eigen::VectorXd first = actions[0];
    s.action_space.Clip(first);
    EXPECT_EQ(quiet.info.applied_action, first);
  }
}

TEST_P(EnvContractTest, ActionDelayRefusesValuesOutsideWholeStepsUpTo100) {
  const EnvSpec& s = spec();
  for (const double bad : {-1.0, 2.5, 101.0, 1e9}) {
    SCOPED_TRACE(bad);
    ExpectVariantRejects(GetParam(), {{"action_delay_steps", bad}},
                         "option 'action_delay_steps' of " + s.id +
                             " must be a whole number of control periods in [0, 100]");
  }
  EXPECT_EQ(MakeVariant(GetParam(), {{"action_delay_steps", 100.0}})->action_delay_steps(), 100);
}

// ---- truncation, termination, success ----

TEST_P(EnvContractTest, TruncatesAtMaxEpisodeStepsAndThenRefusesToStep) {
  Episode e(GetParam(), {{"max_episode_steps", 5.0}});
  EXPECT_EQ(e.env->spec().max_episode_steps, 5);
  const Eigen::VectorXd start = Fixed();
  e.Reset(1, &start);
  for (int i = 1; i <= 5; ++i) {
    SCOPED_TRACE(i);
    e.Step(Centre());
    EXPECT_FALSE(e.terminated);
    EXPECT_EQ(e.truncated, i == 5);
    EXPECT_EQ(e.info.has_success, i == 5);
    EXPECT_EQ(e.info.elapsed_steps, i);
    EXPECT_EQ(e.env->elapsed_steps(), i);
    EXPECT_EQ(e.env->episode_over(), i == 5);
    EXPECT_EQ(e.info.episode_seed, 1u);
  }
  ExpectError([&] { e.Step(Centre()); }, ErrorCode::kFailedPrecondition, "episode is over");
  EXPECT_EQ(e.env->elapsed_steps(), 5);
  // a reset starts the next episode
  e.Reset(2, nullptr);
  EXPECT_FALSE(e.env->episode_over());
  EXPECT_EQ(e.env->elapsed_steps(), 0);
  e.Step(Centre());
  EXPECT_EQ(e.info.elapsed_steps, 1);
}

TEST_P(EnvContractTest, TerminationEndsTheEpisodeAsAFailure) {
  const EnvSpec& s = spec();
  const PlantFacts& facts = Facts();
  if (facts.terminal_start.size() == 0) {
    // the env never terminates: at rest from every sixth grid start it runs
    // until the truncation
    for (size_t k = 0; k < s.execution_grid.size(); k += 6) {
      const Eigen::VectorXd& start = s.execution_grid[k];
      Episode e(GetParam(), {});
      e.Reset(0, &start);
      while (!e.over()) e.Step(Centre());
      EXPECT_FALSE(e.terminated) << "from " << start.transpose();
      EXPECT_EQ(e.info.elapsed_steps, s.max_episode_steps);
    }
    return;
  }
  Episode e(GetParam(), {});
  e.Reset(0, &facts.terminal_start);
  while (!e.over()) e.Step(Centre());
  EXPECT_TRUE(e.terminated);
  EXPECT_FALSE(e.truncated);
  EXPECT_LT(e.info.elapsed_steps, s.max_episode_steps);
  EXPECT_TRUE(e.env->episode_over());
  EXPECT_TRUE(e.info.has_success);
  EXPECT_FALSE(e.info.success);
  ExpectError([&] { e.Step(Centre()); }, ErrorCode::kFailedPrecondition, "episode is over");
}

TEST_P(EnvContractTest, SuccessIsJudgedOnceAtTheEndOfTheEpisode) {
  const EnvSpec& s = spec();
  const PlantFacts& facts = Facts();
  // a goal at rest stays solved: success at the end, and a verdict only there
  Episode e(GetParam(), {});
  e.Reset(0, &facts.solved_start);
  int early_verdicts = 0, other_rewards = 0;
  while (!e.over()) {
    e.Step(Centre());
    early_verdicts += e.info.has_success && !e.over();
    other_rewards += e.reward != facts.solved_reward;
  }
  EXPECT_FALSE(e.terminated);
  EXPECT_EQ(e.info.elapsed_steps, s.max_episode_steps);
  EXPECT_TRUE(e.info.has_success);
  EXPECT_TRUE(e.info.success);
  EXPECT_DOUBLE_EQ(e.reward, facts.solved_reward);
  EXPECT_EQ(early_verdicts, 0);
  EXPECT_EQ(other_rewards, 0);

  // the nominal start is not solved by doing nothing
  const Eigen::VectorXd fixed = Fixed();
  e.Reset(0, &fixed);
  while (!e.over()) e.Step(Centre());
  EXPECT_FALSE(e.terminated);
  EXPECT_TRUE(e.info.has_success);
  EXPECT_FALSE(e.info.success);

  // the success window fits the episode; success_window_s, where declared, sets it
  EXPECT_GE(e.env->success_window_steps(), 1);
  EXPECT_LE(e.env->success_window_steps(), s.max_episode_steps);
  for (const OptionSpec& o : s.options) {
    if (o.name != "success_window_s") continue;
    std::unique_ptr<Env> short_window = MakeVariant(GetParam(), {{o.name, 10 * s.dt}});
    EXPECT_EQ(short_window->success_window_steps(), 10);
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EnvContractTest, testing::ValuesIn(EnvVariants()), TestName);

}  // namespace
}  // namespace demogym
