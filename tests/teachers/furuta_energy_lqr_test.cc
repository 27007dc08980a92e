#include "teachers/furuta_energy_lqr.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/angles.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "envs/furuta.h"
#include "teachers/common/lqr.h"
#include "teachers/common/rollout.h"
#include "tests/envs/env_testing.h"
#include "tests/teachers/teacher_testing.h"

namespace demogym {
namespace {

TEST(FurutaEnergyLqrTest, CatchGainIsStabilisingAndDocumented) {
  const FurutaParams p;
  Eigen::MatrixXd A, B;
  FurutaLinearUpright(p, &A, &B);
  const Eigen::RowVector4d K = FurutaLqrGain(p, Eigen::Vector4d(0.1, 0, 30, 0), 1.0);
  EXPECT_FALSE(IsHurwitz(A));  // the upright is unstable in open loop
  EXPECT_TRUE(IsHurwitz(A - B * K));
  EXPECT_NEAR(K[0], -0.316228, 1e-4);
  EXPECT_NEAR(K[1], -0.293553, 1e-4);
  EXPECT_NEAR(K[2], 6.84976, 1e-4);
  EXPECT_NEAR(K[3], 0.480532, 1e-4);
  // the teacher's default options give this gain: T = -K s in the catch
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
  const Eigen::Vector4d s(0.05, -0.1, 0.02, 0.2);
  ASSERT_LT(std::abs(K.dot(s.transpose())), 0.3);  // inside the default T_max
  Eigen::VectorXd action(1);
  t->Act(Eigen::VectorXd(s), action);
  EXPECT_NEAR(action[0], -K.dot(s.transpose()), 1e-9);
  // stable as sampled too: the 20 ms zero-order-hold closed loop
  const double dt = 0.02;
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(5, 5);
  aug.topLeftCorner(4, 4) = A;
  aug.topRightCorner(4, 1) = B;
  Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(5, 5), term = phi;
  for (int i = 1; i < 30; ++i) {
    term = term * aug * (dt / i);
    phi += term;
  }
  const Eigen::MatrixXd closed = phi.topLeftCorner(4, 4) - phi.topRightCorner(4, 1) * K;
  EXPECT_LT(closed.eigenvalues().cwiseAbs().maxCoeff(), 0.99);
}

TEST(FurutaEnergyLqrTest, CatchHoldsFromPointTwoRadiansUnderTmax) {
  for (double beta0 : {0.2, -0.2})
    for (double t_max : {0.5, 0.3}) {
      SCOPED_TRACE(beta0);
      SCOPED_TRACE(t_max);
      std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {{"T_max", t_max}});
      std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
      const Eigen::VectorXd start = Eigen::Vector4d(0, 0, beta0, 0);
      const Trajectory traj = RunEpisode(env.get(), t.get(), 1, &start);
      EXPECT_LT(traj.states.col(2).cwiseAbs().maxCoeff(), 0.3);  // never left the catch
      EXPECT_LE(traj.actions.cwiseAbs().maxCoeff(), t_max + 1e-12);
      EXPECT_LT(traj.states.col(2).tail(250).cwiseAbs().maxCoeff(), 0.01);
      EXPECT_TRUE(traj.success);
    }
}

TEST(FurutaEnergyLqrTest, HandComputedActions) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
  // catch: T = -K s, K = [-0.316228, -0.293553, 6.84976, 0.480532]
  EXPECT_NEAR(Act(t.get(), 0.1, 0.2, 0.01, 0.02), 0.0316228 + 0.0587106 - 0.0684976 - 0.00961064,
              1e-5);
  // clipped at the default T_max = 0.3
  EXPECT_NEAR(Act(t.get(), 0, 0, 0.3, 0), -0.3, 1e-12);
  // far from upright: swing, u = sat_60(-60 (E - 0.35) betadot cos(beta)
  // - 4 alphadot - 5 alpha), T from the EOM. Hanging at rest: the kick,
  // w = +1, u = 60 (2d + 0.35), T = (a - c^2 / b) u.
  t->Reset(2);
  const FurutaParams p;
  const double a = p.a(), b = p.b(), c = p.c(), d = p.d();
  EXPECT_NEAR(Act(t.get(), 0, 0, M_PI, 0), (a - c * c / b) * 60 * (2 * d + 0.35), 1e-9);
  EXPECT_NEAR(Act(t.get(), 0, 0, M_PI, 0), 0.2187, 1e-3);
  const auto expected = [&](double al, double ald, double beta, double bed) {
    const double sb = std::sin(beta), cb = std::cos(beta);
    const double energy = 0.5 * b * bed * bed + d * (cb - 1);
    const double u = std::clamp(-60 * (energy - 0.35) * bed * cb - 4 * ald - 5 * al, -60.0, 60.0);
    const double bdd =
        (c * cb * u + b * sb * cb * ald * ald + d * sb - p.pendulum_friction * bed) / b;
    const double torque = (a + b * sb * sb) * u - c * cb * bdd + p.arm_friction * ald +
                          2 * b * sb * cb * ald * bed + c * sb * bed * bed;
    return std::clamp(torque, -0.3, 0.3);
  };
  // lower half, unsaturated u: beta = 2.5, alpha = alphadot = 0.1, betadot = 1
  {
    const double sb = std::sin(2.5), cb = std::cos(2.5);
    const double u = -60 * (0.5 * b + d * (cb - 1) - 0.35) * cb - 4 * 0.1 - 5 * 0.1;
    ASSERT_LT(std::abs(u), 60);
    const double torque = (a + b * sb * sb - c * c * cb * cb / b) * u -
                          c * cb * (b * sb * cb * 0.01 + d * sb - p.pendulum_friction) / b +
                          p.arm_friction * 0.1 + 2 * b * sb * cb * 0.1 + c * sb;
    ASSERT_LT(std::abs(torque), 0.3);
    EXPECT_NEAR(Act(t.get(), 0.1, 0.1, 2.5, 1.0), torque, 1e-9);
    EXPECT_NEAR(expected(0.1, 0.1, 2.5, 1.0), torque, 1e-9);
  }
  // horizontal, moving: cos(beta) = 0 -> only the arm spring-damper acts
  EXPECT_NEAR(Act(t.get(), 0.2, 1.0, M_PI / 2, 2.0), expected(0.2, 1.0, M_PI / 2, 2.0), 1e-9);
  // saturated u and torque on the way up
  EXPECT_NEAR(Act(t.get(), -0.3, -2.0, 1.2, 8.0), expected(-0.3, -2.0, 1.2, 8.0), 1e-9);
}

TEST(FurutaEnergyLqrTest, SwingsUpFromHangingAndBalances) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
  const Eigen::VectorXd hanging = Eigen::Vector4d(0, 0, M_PI, 0);
  const Trajectory traj = RunEpisode(env.get(), t.get(), 1, &hanging);
  ASSERT_EQ(traj.steps(), 1000);
  EXPECT_GT(traj.states.col(2).array().cos().tail(500).minCoeff(), 0.995);
  EXPECT_LT(traj.states.col(3).tail(500).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT(traj.states.col(1).tail(250).cwiseAbs().maxCoeff(), 0.5);  // arm at rest
  EXPECT_TRUE(traj.success);
}

// (other envs, unknown options, option types: teacher_contract_test.cc)
TEST(FurutaEnergyLqrTest, RejectsBadOptions) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  const auto expect_error = [&](const Options& o, const std::string& word) {
    SCOPED_TRACE(word);
    ExpectError([&] { BuiltinTeachers().Make("furuta-energy-lqr", *env, o); },
                ErrorCode::kInvalidArgument, word);
  };
  expect_error({{"k_v", -1.0}}, "k_v");
  expect_error({{"r", 0.0}}, "r");
  expect_error({{"q", std::vector<double>{1, 1, 1}}}, "q");
  expect_error({{"catch_angle", 1.0}, {"release_angle", 0.5}}, "release_angle");
  expect_error({{"u_max", -1.0}}, "u_max");
  // modes and their options: the message names the option and what it takes
  expect_error({{"mode", std::string("dance")}}, "option 'mode'");
  expect_error({{"mode", std::string("dance")}}, "swing | track | mlprs | mixed");
  expect_error({{"levels", 1.0}}, "option 'levels'");
  expect_error({{"levels", 1.0}}, "whole number in [2, 1000]");
  expect_error({{"levels", 3.5}}, "whole number");
  expect_error({{"hold_min", 10.0}, {"hold_max", 5.0}},
               "'hold_min' (10) must be <= 'hold_max' (5)");
  expect_error({{"hold_min", 10.0}, {"hold_max", 5.0}}, "lower hold_min or raise hold_max");
  expect_error({{"hold_min", 0.0}}, "option 'hold_min'");
  expect_error({{"level_max", 0.4}}, "raise the env's T_max");  // over the default 0.3
  expect_error({{"level_max", -0.1}}, "option 'level_max'");
  expect_error({{"frequency", -1.0}}, "frequency");
  // level_max follows a small T_max unless given
  std::unique_ptr<Env> weak = BuiltinEnvs().Make("FurutaSwingUp-v0", {{"T_max", 0.05}});
  std::unique_ptr<Controller> t =
      BuiltinTeachers().Make("furuta-energy-lqr", *weak, {{"mode", std::string("mlprs")}});
  EXPECT_DOUBLE_EQ(dynamic_cast<FurutaEnergyLqr&>(*t).levels().back(), 0.05);
}

// One episode stepped by hand, with the teacher's status after every Act.
struct StatusTrace {
  Eigen::MatrixXd states;   // true states, T + 1 rows
  Eigen::VectorXd actions;  // teacher outputs, T
  std::vector<FurutaTeacherStatus> status;
  bool success = false;
};

StatusTrace RunTraced(Env* env, FurutaEnergyLqr* teacher, uint64_t seed,
                      const Eigen::VectorXd& start) {
  const int steps = env->spec().max_episode_steps;
  StatusTrace trace;
  trace.states.resize(steps + 1, 4);
  trace.actions.resize(steps);
  Eigen::VectorXd obs(4), action(1);
  StepInfo info;
  env->Reset(seed, &start, obs, &info);
  teacher->Reset(seed);
  trace.states.row(0) = info.state.transpose();
  double reward;
  bool terminated = false, truncated = false;
  for (int k = 0; k < steps && !truncated; ++k) {
    teacher->Act(obs, action);
    trace.actions[k] = action[0];
    trace.status.push_back(teacher->status());
    env->Step(action, obs, &reward, &terminated, &truncated, &info);
    trace.states.row(k + 1) = info.state.transpose();
  }
  trace.success = info.has_success && info.success;
  return trace;
}

std::unique_ptr<FurutaEnergyLqr> MakeTeacher(const Env& env, const Options& options) {
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("furuta-energy-lqr", env, options);
  return std::unique_ptr<FurutaEnergyLqr>(dynamic_cast<FurutaEnergyLqr*>(c.release()));
}

TEST(FurutaEnergyLqrTest, MlprsLevelsHoldsGuardAndSeeds) {
  // 20 episodes x 60 s from hanging at rest, default options: levels
  // {-0.1, -0.05, 0, 0.05, 0.1} N m, holds 5..25 steps
  std::unique_ptr<Env> env =
      BuiltinEnvs().Make("FurutaSwingUp-v0", {{"max_episode_steps", 3000.0}});
  std::unique_ptr<FurutaEnergyLqr> t = MakeTeacher(*env, {{"mode", std::string("mlprs")}});
  const std::vector<double> expected_levels = {-0.1, -0.05, 0.0, 0.05, 0.1};
  ASSERT_EQ(t->levels(), expected_levels);
  const Eigen::VectorXd hanging = Eigen::Vector4d(0, 0, M_PI, 0);
  std::vector<int> free_lengths, level_count(5, 0);
  int free_holds = 0, uncut_mismatch = 0, guard_steps = 0, total_steps = 0;
  double max_alpha = 0, max_beta_dot = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const StatusTrace tr = RunTraced(env.get(), t.get(), seed, hanging);
    ASSERT_EQ(tr.actions.size(), 3000);
    max_alpha = std::max(max_alpha, tr.states.col(0).cwiseAbs().maxCoeff());
    max_beta_dot = std::max(max_beta_dot, tr.states.col(3).cwiseAbs().maxCoeff());
    // split into holds: a hold starts where status.holds grows
    int start = 0;
    for (int k = 0; k <= 3000; ++k) {
      if (k < 3000) {
        const FurutaTeacherStatus& st = tr.status[k];
        EXPECT_EQ(st.phase, FurutaTeacherPhase::kMlprs);
        ASSERT_GE(st.level, 0);
        EXPECT_EQ(tr.actions[k], expected_levels[st.level]);  // a declared level, bit for bit
        guard_steps += st.guard;
        ++total_steps;
      }
      if (k == 3000 || (k > 0 && tr.status[k].holds != tr.status[k - 1].holds)) {
        if (k > 0) {
          const FurutaTeacherStatus& held = tr.status[start];
          const int realised = k - start;
          EXPECT_LE(realised, held.hold_length);
          if (!held.guard) {
            ++free_holds;
            ++level_count[held.level];
            free_lengths.push_back(held.hold_length);
            // a free hold runs its drawn length unless the guard cut it or the episode ended
            const bool cut = k < 3000 && tr.status[k].guard;
            if (!cut && k < 3000 && realised != held.hold_length) ++uncut_mismatch;
          }
          // consecutive holds switch level unless the guard left one choice
          if (k < 3000 && !tr.status[k].guard) {
            EXPECT_NE(tr.status[k].level, held.level);
          }
        }
        start = k;
      }
    }
  }
  EXPECT_EQ(uncut_mismatch, 0);
  // hold lengths: uniform on {5, ..., 25}, mean 15 steps
  ASSERT_GT(free_lengths.size(), 2000u);
  double mean = 0;
  for (int n : free_lengths) mean += n;
  mean /= free_lengths.size();
  EXPECT_NEAR(mean, 15.0, 0.03 * 15.0);
  EXPECT_EQ(*std::min_element(free_lengths.begin(), free_lengths.end()), 5);
  EXPECT_EQ(*std::max_element(free_lengths.begin(), free_lengths.end()), 25);
  // the free draws use every level about equally often
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(level_count[i] / static_cast<double>(free_holds), 0.2, 0.03) << "level " << i;
  }
  // the guard keeps the arm within +-pi; the pendulum swings freely
  EXPECT_LT(max_alpha, M_PI);
  const double guard_fraction = guard_steps / static_cast<double>(total_steps);
  EXPECT_LT(guard_fraction, 0.5);
  std::printf(
      "mlprs, 20 x 60 s: %d free holds, mean %.3f steps (expected 15), guard active %.1f %% of "
      "steps, max |alpha| %.3f rad, max |betadot| %.2f rad/s\n",
      free_holds, mean, 100 * guard_fraction, max_alpha, max_beta_dot);

  // same seed -> the same signal to the bit; another seed -> another one
  const StatusTrace a = RunTraced(env.get(), t.get(), 7, hanging);
  std::unique_ptr<FurutaEnergyLqr> t2 = MakeTeacher(*env, {{"mode", std::string("mlprs")}});
  const StatusTrace b = RunTraced(env.get(), t2.get(), 7, hanging);
  const StatusTrace c = RunTraced(env.get(), t.get(), 8, hanging);
  ASSERT_EQ(a.actions.size(), b.actions.size());
  EXPECT_EQ(0, std::memcmp(a.actions.data(), b.actions.data(), a.actions.size() * sizeof(double)));
  EXPECT_NE(a.actions, c.actions);
}

TEST(FurutaEnergyLqrTest, MlprsSignalIsOpenLoopWhileTheGuardIsIdle) {
  // two teachers fed different observations, both inside the guard, give
  // the same signal; with two levels every hold switches sign
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  const Options o = {{"mode", std::string("mlprs")}, {"levels", 2.0}};
  std::unique_ptr<FurutaEnergyLqr> t1 = MakeTeacher(*env, o), t2 = MakeTeacher(*env, o);
  t1->Reset(3);
  t2->Reset(3);
  Eigen::VectorXd a1(1), a2(1);
  int switches = 0;
  double last = 0;
  for (int k = 0; k < 500; ++k) {
    t1->Act(Eigen::Vector4d(0, 0, M_PI, 0), a1);
    t2->Act(Eigen::Vector4d(0.2, 0.1, 0.3, -2.0), a2);
    EXPECT_EQ(a1[0], a2[0]);
    EXPECT_EQ(std::abs(a1[0]), 0.1);
    EXPECT_FALSE(t1->status().guard);
    EXPECT_FALSE(t2->status().guard);
    switches += k > 0 && a1[0] != last;
    last = a1[0];
  }
  EXPECT_EQ(switches, t1->status().holds - 1);
  EXPECT_GE(t1->status().holds, 500 / 25);
  // outside the guard angle (stopping angle > 1.5 rad) only the level that
  // pushes back is used, at once
  t1->Act(Eigen::Vector4d(1.6, 0, M_PI, 0), a1);
  EXPECT_EQ(a1[0], -0.1);
  t1->Act(Eigen::Vector4d(-1.0, -4.0, M_PI, 0), a1);  // stopping angle -2.05 rad
  EXPECT_TRUE(t1->status().guard);
  EXPECT_EQ(a1[0], 0.1);
}

TEST(FurutaEnergyLqrTest, TrackFollowsTheSinusoidWhileBalanced) {
  // (sensor noise [deg], feedforward, bound on the RMS tracking error [rad])
  struct Case {
    double noise;
    bool feedforward;
    double bound;
  };
  for (const Case& c : {Case{0.0, true, 0.01}, Case{1.0, true, 0.1}, Case{0.0, false, 0.5}}) {
    const double noise = c.noise;
    SCOPED_TRACE(noise);
    SCOPED_TRACE(c.feedforward);
    std::unique_ptr<Env> env = BuiltinEnvs().Make(
        "FurutaSwingUp-v0", {{"max_episode_steps", 2000.0}, {"sensor_noise_deg", noise}});
    std::unique_ptr<FurutaEnergyLqr> t =
        MakeTeacher(*env, {{"mode", std::string("track")}, {"feedforward", c.feedforward}});
    const StatusTrace tr = RunTraced(env.get(), t.get(), 5, Eigen::Vector4d(0, 0, M_PI, 0));
    // swing, catch, then tracking once the catch has held 3 s (150 steps)
    int first_track = -1;
    for (int k = 0; k < 2000 && first_track < 0; ++k) {
      if (tr.status[k].phase == FurutaTeacherPhase::kTrack) first_track = k;
    }
    ASSERT_GE(first_track, 151);
    for (int k = first_track - 150; k < first_track; ++k) {
      ASSERT_EQ(tr.status[k].phase, FurutaTeacherPhase::kCatch) << k;
    }
    EXPECT_EQ(tr.status[first_track - 151].phase, FurutaTeacherPhase::kSwing);
    const int first_catch = first_track - 150;
    // alpha_ref = alpha_c + 0.5 sin(2 pi 0.2 t), t from the tracking start
    const double alpha_c = tr.status[first_track].alpha_c;
    double sq = 0, max_beta = 0;
    int n = 0;
    for (int k = first_track; k < 2000; ++k) {
      const FurutaTeacherStatus& st = tr.status[k];
      ASSERT_EQ(st.phase, FurutaTeacherPhase::kTrack) << k;
      const double t_k = (k - first_track) * 0.02;
      EXPECT_NEAR(st.alpha_ref, alpha_c + 0.5 * std::sin(2 * M_PI * 0.2 * t_k), 1e-12);
      max_beta = std::max(max_beta, std::abs(WrapPi(tr.states(k, 2))));
      if (k - first_track < 250) continue;  // one period of transient
      const double e = tr.states(k, 0) - st.alpha_ref;
      sq += e * e;
      ++n;
    }
    ASSERT_GT(n, 500);
    const double rms = std::sqrt(sq / n);
    EXPECT_LT(rms, c.bound);
    EXPECT_LT(max_beta, 0.2);
    EXPECT_TRUE(tr.success);
    std::printf(
        "track, %.0f deg noise, feedforward %d: caught at %.2f s, RMS(alpha - alpha_ref) "
        "%.4f rad over %.1f s, max |beta| %.4f rad while tracking\n",
        noise, c.feedforward, first_catch * 0.02, rms, n * 0.02, max_beta);
  }
}

TEST(FurutaEnergyLqrTest, MixedRunsMlprsThenSwingUpThenTracking) {
  // 90 s: 50 s mlprs, swing-up and catch, tracking; several seeds
  std::unique_ptr<Env> env =
      BuiltinEnvs().Make("FurutaSwingUp-v0", {{"max_episode_steps", 4500.0}});
  std::unique_ptr<FurutaEnergyLqr> t = MakeTeacher(*env, {{"mode", std::string("mixed")}});
  for (uint64_t seed : {0, 1, 2, 3}) {
    SCOPED_TRACE(seed);
    const StatusTrace tr = RunTraced(env.get(), t.get(), seed, Eigen::Vector4d(0, 0, M_PI, 0));
    // phases as runs
    std::vector<FurutaTeacherPhase> runs;
    std::vector<int> run_start;
    for (int k = 0; k < 4500; ++k) {
      if (runs.empty() || runs.back() != tr.status[k].phase) {
        runs.push_back(tr.status[k].phase);
        run_start.push_back(k);
      }
    }
    ASSERT_GE(runs.size(), 4u);
    EXPECT_EQ(runs[0], FurutaTeacherPhase::kMlprs);
    EXPECT_EQ(run_start[1], 2500);  // 50 s of excitation
    EXPECT_EQ(runs[1], FurutaTeacherPhase::kSwing);
    for (size_t i = 1; i < runs.size(); ++i) EXPECT_NE(runs[i], FurutaTeacherPhase::kMlprs);
    EXPECT_EQ(runs.back(), FurutaTeacherPhase::kTrack);
    EXPECT_EQ(runs[runs.size() - 2], FurutaTeacherPhase::kCatch);
    EXPECT_GT(4500 - run_start.back(), 500);  // tracks for the rest of the episode (> 10 s)
    EXPECT_LT(tr.states.topRows(2501).col(0).cwiseAbs().maxCoeff(), M_PI);
    EXPECT_TRUE(tr.success);  // balanced at the end, while tracking
    std::printf("mixed seed %d: swing-up from %.1f s, tracking from %.2f s, %zu phase runs\n",
                static_cast<int>(seed), run_start[1] * 0.02, run_start.back() * 0.02, runs.size());
  }
}

}  // namespace
}  // namespace demogym
