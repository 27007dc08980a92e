// Demonstrate with a pupil in the loop (DAgger): the batch functions
// directly (server/batch.h), a dataset round trip, and the C++ client's
// split jobs through a real server on tcp://127.0.0.1:*.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "core/random.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "learners/dataset.h"
#include "learners/policy_controller.h"
#include "proto/message_conversion.h"
#include "proto/policy_conversion.h"
#include "server/batch.h"
#include "server/server.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace {

using server_internal::BatchContext;
using server_internal::RunDemonstrate;
using server_internal::RunEvaluate;
namespace fs = std::filesystem;

BatchContext Context(int max_episodes = 36) {
  BatchContext c;
  c.envs = &BuiltinEnvs();
  c.teachers = &BuiltinTeachers();
  c.threads = 2;
  c.max_episodes = max_episodes;
  return c;
}

void SetNumber(google::protobuf::Map<std::string, v1::OptionValue>* options,
               const std::string& name, double value) {
  (*options)[name].set_number(value);
}

// a small tansig net on sin/cos features, weights from seed 11 (scaled up
// so that it pushes hard and differs from the teacher)
Policy Pupil(const std::string& env_id, const std::vector<std::string>& layout, int outputs = 1) {
  Mlp net({static_cast<int>(layout.size()), 6, outputs},
          {Activation::kTansig, Activation::kPurelin});
  net.InitializeNguyenWidrow(11);
  net.set_weights(3.0 * net.weights());
  Policy policy(std::move(net));
  policy.env_id = env_id;
  policy.observation_layout = layout;
  policy.action_layout.assign(outputs, "u");
  return policy;
}

Policy CartPolePupil() {
  return Pupil("CartPoleSwingUp-v0", {"x", "x_dot", "sin(theta)", "cos(theta)", "theta_dot"});
}

v1::Demonstrate Demo(int episodes, double duration_s) {
  v1::Demonstrate d;
  d.set_env_id("CartPoleSwingUp-v0");
  d.set_teacher_id("bangbang-pd");
  d.set_episodes(episodes);
  d.set_duration_s(duration_s);
  d.set_seed(100);
  d.set_init_mode(v1::Demonstrate::INIT_RANDOM);
  SetNumber(d.mutable_options(), "sensor_noise_deg", 1.0);
  SetNumber(d.mutable_options(), "actuator_noise_power", 0.1);
  return d;
}

v1::Demonstrate WithPupil(v1::Demonstrate d, const Policy& pupil, double beta) {
  PolicyToWire(pupil, d.mutable_pupil());
  d.set_beta(beta);
  return d;
}

v1::DemonstrateReply Demonstrate(const v1::Demonstrate& d) {
  v1::DemonstrateReply r;
  RunDemonstrate(d, Context(), &r);
  return r;
}

std::vector<bool> ActedBy(const v1::Episode& e) {
  return std::vector<bool>(e.acted_by().begin(), e.acted_by().end());
}

// the labels a fresh teacher gives along an episode's stored observations
std::vector<double> ReplayTeacher(const std::string& teacher_id, const Env& env,
                                  const v1::Episode& e) {
  std::unique_ptr<Controller> teacher = BuiltinTeachers().Make(teacher_id, env, {});
  teacher->Reset(e.seed());
  const int obs_dim = env.obs_dim(), act_dim = env.act_dim();
  std::vector<double> labels;
  Eigen::VectorXd a(act_dim);
  for (uint32_t t = 0; t <= e.steps(); ++t) {
    teacher->Act(Eigen::Map<const Eigen::VectorXd>(e.observations().data() + t * obs_dim, obs_dim),
                 a);
    labels.insert(labels.end(), a.data(), a.data() + act_dim);
  }
  return labels;
}

TEST(DemonstratePupilTest, BetaOneIsTodaysDemonstrateByteForByte) {
  const v1::DemonstrateReply plain = Demonstrate(Demo(3, 2.0));
  v1::Demonstrate unit = Demo(3, 2.0);
  unit.set_beta(1.0);  // beta = 1 set without a pupil: the same request
  EXPECT_EQ(Demonstrate(unit).SerializeAsString(), plain.SerializeAsString());
  v1::DemonstrateReply mixed = Demonstrate(WithPupil(Demo(3, 2.0), CartPolePupil(), 1.0));
  ASSERT_EQ(mixed.episodes_size(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(plain.episodes(i).acted_by_size(), 0);
    v1::Episode* e = mixed.mutable_episodes(i);
    EXPECT_EQ(ActedBy(*e), std::vector<bool>(e->steps(), true));
    e->clear_acted_by();
  }
  EXPECT_EQ(mixed.SerializeAsString(), plain.SerializeAsString());
}

TEST(DemonstratePupilTest, BetaZeroExecutesWhatEvaluateOfThePupilExecutes) {
  // Evaluate's grid36 runs episode k from grid start k seeded seed + k;
  // Demonstrate gets the same starts explicitly (INIT_EXPLICIT) and seed
  const Policy pupil = CartPolePupil();
  v1::Evaluate eval;
  eval.set_env_id("CartPoleSwingUp-v0");
  SetNumber(eval.mutable_options(), "sensor_noise_deg", 1.0);
  SetNumber(eval.mutable_options(), "actuator_noise_power", 0.1);
  PolicyToWire(pupil, eval.mutable_policy());
  eval.set_protocol("grid36");
  eval.set_seed(7);
  eval.set_duration_s(1.5);
  eval.set_return_trajectories(true);
  v1::EvaluateReply evaluated;
  RunEvaluate(eval, Context(), &evaluated);
  ASSERT_EQ(evaluated.outcomes_size(), 36);

  v1::Demonstrate d = WithPupil(Demo(36, 1.5), pupil, 0.0);
  d.set_seed(7);
  d.set_init_mode(v1::Demonstrate::INIT_EXPLICIT);
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  for (const Eigen::VectorXd& s : env->ExecutionGrid()) {
    d.add_initial_states()->mutable_values()->Assign(s.data(), s.data() + s.size());
  }
  const v1::DemonstrateReply demo = Demonstrate(d);
  ASSERT_EQ(demo.episodes_size(), 36);
  for (int k = 0; k < 36; ++k) {
    const v1::Episode &a = demo.episodes(k), &b = evaluated.outcomes(k).trajectory();
    SCOPED_TRACE(k);
    EXPECT_EQ(a.seed(), b.seed());
    ASSERT_EQ(a.steps(), b.steps());
    EXPECT_EQ(a.initial_state().size(), b.initial_state().size());
    EXPECT_TRUE(
        std::equal(a.initial_state().begin(), a.initial_state().end(), b.initial_state().begin()));
    EXPECT_TRUE(
        std::equal(a.observations().begin(), a.observations().end(), b.observations().begin()));
    EXPECT_TRUE(std::equal(a.actions().begin(), a.actions().end(), b.actions().begin()));
    EXPECT_TRUE(std::equal(a.states().begin(), a.states().end(), b.states().begin()));
    EXPECT_TRUE(std::equal(a.rewards().begin(), a.rewards().end(), b.rewards().begin()));
    EXPECT_EQ(a.success(), b.success());
    EXPECT_EQ(ActedBy(a), std::vector<bool>(a.steps(), false));
    // Evaluate records the pupil's outputs, Demonstrate the teacher's labels
    EXPECT_EQ(std::vector<double>(a.teacher_actions().begin(), a.teacher_actions().end()),
              ReplayTeacher("bangbang-pd", *env, a));
  }
}

TEST(DemonstratePupilTest, EveryLabelIsTheTeachersActionOnTheStoredObservation) {
  // furuta-energy-lqr is stateful (a step counter, its own stream, modes)
  const Policy pupil =
      Pupil("FurutaSwingUp-v0", {"sin(alpha)", "cos(alpha)", "alpha_dot", "beta", "beta_dot"});
  v1::Demonstrate d = WithPupil(Demo(3, 4.0), pupil, 0.5);
  d.set_env_id("FurutaSwingUp-v0");
  d.set_teacher_id("furuta-energy-lqr");
  d.mutable_options()->erase("actuator_noise_power");
  const v1::DemonstrateReply r = Demonstrate(d);
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  for (const v1::Episode& e : r.episodes()) {
    ASSERT_GT(e.steps(), 100u);
    EXPECT_EQ(std::vector<double>(e.teacher_actions().begin(), e.teacher_actions().end()),
              ReplayTeacher("furuta-energy-lqr", *env, e));
    const int teacher_steps = std::count(e.acted_by().begin(), e.acted_by().end(), true);
    EXPECT_GT(teacher_steps, 0);
    EXPECT_LT(teacher_steps, static_cast<int>(e.steps()));
  }
}

TEST(DemonstratePupilTest, TeacherStepsAreNearBetaAndActedByNamesTheAppliedAction) {
  // no actuator noise: applied = clip(u), u the teacher's label or the pupil's
  const double beta = 0.4;
  const Policy pupil = CartPolePupil();
  v1::Demonstrate d = WithPupil(Demo(8, 2.0), pupil, beta);
  d.mutable_options()->erase("actuator_noise_power");
  const v1::DemonstrateReply r = Demonstrate(d);
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  PolicyController replay(pupil, env->spec());
  long steps = 0, teacher_steps = 0, telling = 0;
  Eigen::VectorXd u(1);
  for (const v1::Episode& e : r.episodes()) {
    ASSERT_EQ(e.acted_by_size(), static_cast<int>(e.steps()));
    for (uint32_t t = 0; t < e.steps(); ++t) {
      replay.Act(Eigen::Map<const Eigen::VectorXd>(e.observations().data() + 4 * t, 4), u);
      const double by_pupil = std::clamp(u[0], -20.0, 20.0);
      const double by_teacher = std::clamp(e.teacher_actions(t), -20.0, 20.0);
      EXPECT_EQ(e.actions(t), e.acted_by(t) ? by_teacher : by_pupil) << t;
      telling += by_pupil != by_teacher;
    }
    steps += e.steps();
    teacher_steps += std::count(e.acted_by().begin(), e.acted_by().end(), true);
  }
  EXPECT_GT(telling, steps * 9 / 10);
  // binomial: |k/N - beta| <= 4 sqrt(beta (1 - beta) / N), N = 1600
  EXPECT_NEAR(static_cast<double>(teacher_steps) / steps, beta,
              4.0 * std::sqrt(beta * (1 - beta) / steps));
}

std::string MessageOf(const v1::Demonstrate& d) {
  try {
    Demonstrate(d);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(DemonstratePupilTest, BadBetaAndBadPupilsAreErrorsNamingTheField) {
  const Policy pupil = CartPolePupil();
  for (double bad : {-0.1, 1.5, std::nan(""), HUGE_VAL}) {
    const std::string m = MessageOf(WithPupil(Demo(1, 1.0), pupil, bad));
    EXPECT_NE(m.find("beta must be a number in [0, 1]"), std::string::npos) << m;
  }
  v1::Demonstrate no_pupil = Demo(1, 1.0);
  no_pupil.set_beta(0.5);
  std::string m = MessageOf(no_pupil);
  EXPECT_NE(m.find("beta"), std::string::npos) << m;
  EXPECT_NE(m.find("needs a pupil"), std::string::npos) << m;

  v1::Demonstrate no_teacher = WithPupil(Demo(1, 1.0), pupil, 0.5);
  no_teacher.clear_teacher_id();
  m = MessageOf(no_teacher);
  EXPECT_NE(m.find("with a pupil needs a teacher_id"), std::string::npos) << m;
  EXPECT_NE(m.find("bangbang-pd"), std::string::npos) << m;  // the fix: a teacher to use

  const Policy other_env = Pupil("FurutaSwingUp-v0", {"alpha", "alpha_dot", "beta", "beta_dot"});
  const Policy unknown_input = Pupil("CartPoleSwingUp-v0", {"x", "phi"});
  const Policy two_outputs = Pupil("CartPoleSwingUp-v0", {"x", "theta"}, 2);
  for (const Policy* bad : {&other_env, &unknown_input, &two_outputs}) {
    m = MessageOf(WithPupil(Demo(1, 1.0), *bad, 0.5));
    EXPECT_EQ(m.rfind("Demonstrate.pupil does not fit CartPoleSwingUp-v0: ", 0), 0u) << m;
  }
  // a malformed net on the wire
  v1::Demonstrate broken = WithPupil(Demo(1, 1.0), pupil, 0.5);
  broken.mutable_pupil()->mutable_weights()->RemoveLast();
  m = MessageOf(broken);
  EXPECT_EQ(m.rfind("Demonstrate.pupil does not fit", 0), 0u) << m;
}

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

Dataset DatasetOf(const v1::DemonstrateReply& r) {
  Dataset d;
  d.dataset_id = "demogym/dagger-test-v0";
  d.env_id = "CartPoleSwingUp-v0";
  d.provenance = {{"teacher", "bangbang-pd"}};
  const EnvSpec spec = EnvSpecFromWire(r.spec());
  d.observation_space = spec.observation_space;
  d.action_space = spec.action_space;
  for (const v1::Episode& e : r.episodes()) {
    d.episodes.push_back(TrajectoryFromWire(e, 4, 1, spec.state_dim));
  }
  return d;
}

TEST(DemonstratePupilTest, ActedByRoundTripsThroughTheWireAndDatasets) {
  const fs::path dir =
      fs::temp_directory_path() / ("demogym_pupil_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const v1::DemonstrateReply mixed = Demonstrate(WithPupil(Demo(3, 1.0), CartPolePupil(), 0.5));
  const Dataset d = DatasetOf(mixed);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(d.episodes[i].acted_by.size(), mixed.episodes(i).steps());
    EXPECT_TRUE(std::equal(d.episodes[i].acted_by.begin(), d.episodes[i].acted_by.end(),
                           mixed.episodes(i).acted_by().begin()));
  }
  WriteDataset((dir / "mixed").string(), d);
  const Dataset back = ReadDataset((dir / "mixed").string());
  ASSERT_EQ(back.episodes.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back.episodes[i].acted_by, d.episodes[i].acted_by);
    EXPECT_EQ(back.episodes[i].controller_actions, d.episodes[i].controller_actions);
  }
  EXPECT_NE(FileBytes(dir / "mixed" / "data" / "main_data.hdf5").find("acted_by"),
            std::string::npos);
  // without a pupil: no acted_by anywhere, on the wire or on disk
  const Dataset plain = DatasetOf(Demonstrate(Demo(3, 1.0)));
  WriteDataset((dir / "plain").string(), plain);
  EXPECT_EQ(FileBytes(dir / "plain" / "data" / "main_data.hdf5").find("acted_by"),
            std::string::npos);
  for (const Trajectory& t : ReadDataset((dir / "plain").string()).episodes) {
    EXPECT_TRUE(t.acted_by.empty());
  }
  // a wrong count is refused on the wire
  v1::Episode bad = mixed.episodes(0);
  bad.add_acted_by(true);
  EXPECT_THROW(TrajectoryFromWire(bad, 4, 1, 4), Error);
  fs::remove_all(dir);
}

TEST(DemonstratePupilTest, ABadBetaOverTheWireIsInvalidArgumentNamingTheFieldAndItsRange) {
  // the C++ client sends beta as given: the server's request decoding is
  // where it is checked (CheckMixing), once
  ServerConfig config;
  config.bind = "tcp://127.0.0.1:*";
  config.threads = 1;
  config.log = false;
  Server server(config, BuiltinEnvs());
  server.Start();
  Client client(server.endpoint());
  for (double bad : {1.5, -0.25, std::nan("")}) {
    v1::Request request;
    *request.mutable_demonstrate() = WithPupil(Demo(1, 0.1), CartPolePupil(), bad);
    try {
      client.Call(request);
      ADD_FAILURE() << "beta " << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
      EXPECT_NE(std::string(e.what()).find("Demonstrate.beta must be a number in [0, 1]"),
                std::string::npos)
          << e.what();
    }
  }
  v1::Request no_pupil;
  *no_pupil.mutable_demonstrate() = Demo(1, 0.1);
  no_pupil.mutable_demonstrate()->set_beta(0.5);
  try {
    client.Call(no_pupil);
    ADD_FAILURE() << "beta 0.5 without a pupil was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
    EXPECT_EQ(std::string(e.what()).find("Demonstrate.beta = 0.5"), 0u) << e.what();
  }
}

TEST(DemonstratePupilTest, TheCppClientSplitsPupilJobsLikeAnyOther) {
  ServerConfig config;
  config.bind = "tcp://127.0.0.1:*";
  config.threads = 2;
  config.log = false;
  config.max_episodes = 2;  // forces the client to split jobs
  Server server(config, BuiltinEnvs());
  server.Start();
  Client client(server.endpoint());
  DemonstrationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
  job.teacher_id = "bangbang-pd";
  job.episodes = 5;
  job.duration_s = 1.0;
  job.init = "random";
  job.progress = false;
  job.pupil = std::make_shared<const Policy>(CartPolePupil());
  job.beta = 0.5;
  const Demonstrations split = CollectDemonstrations(&client, job);  // 2 + 2 + 1
  ASSERT_EQ(split.episodes.size(), 5u);
  // the same job as one request, run directly
  v1::Demonstrate whole = WithPupil(Demo(5, 1.0), *job.pupil, 0.5);
  whole.set_seed(0);
  const v1::DemonstrateReply direct = Demonstrate(whole);
  for (int k = 0; k < 5; ++k) {
    const Trajectory& t = split.episodes[k];
    EXPECT_EQ(t.seed, static_cast<uint64_t>(k));
    ASSERT_EQ(t.acted_by.size(), direct.episodes(k).steps());
    EXPECT_TRUE(
        std::equal(t.acted_by.begin(), t.acted_by.end(), direct.episodes(k).acted_by().begin()));
    for (int i = 0; i < t.observations.rows(); ++i) {
      for (int j = 0; j < 4; ++j) {
        EXPECT_EQ(t.observations(i, j), direct.episodes(k).observations(4 * i + j));
      }
    }
  }
  // a plain job takes no acted_by, and beta < 1 without a pupil fails
  job.pupil = nullptr;
  job.beta = 1.0;
  for (const Trajectory& t : CollectDemonstrations(&client, job).episodes) {
    EXPECT_TRUE(t.acted_by.empty());
  }
  job.beta = 0.5;
  EXPECT_THROW(CollectDemonstrations(&client, job), Error);
}

}  // namespace
}  // namespace demogym
