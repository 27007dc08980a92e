// Demonstrate, Evaluate and teacher labels: the batch functions directly and
// through a real server over tcp://127.0.0.1:*.
#include "server/batch.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "core/status.h"
#include "envs/common/registry.h"
#include "proto/message_conversion.h"
#include "server/server.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace {

using server_internal::BatchContext;
using server_internal::RunDemonstrate;
using server_internal::RunEvaluate;

BatchContext Context(int max_episodes = 16) {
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

v1::Demonstrate Demo(int episodes, double duration_s) {
  v1::Demonstrate d;
  d.set_env_id("CartPoleSwingUp-v0");
  d.set_teacher_id("bangbang-pd");
  d.set_episodes(episodes);
  d.set_duration_s(duration_s);
  d.set_seed(100);
  SetNumber(d.mutable_options(), "sensor_noise_deg", 1.0);
  return d;
}

ErrorCode CodeOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const Error& e) {
    return e.code();
  }
  return ErrorCode::kOk;
}

TEST(DemonstrateTest, RecordsWholeTrajectoriesWithSeedsAndStarts) {
  v1::Demonstrate d = Demo(3, 2.0);
  d.set_first_episode(4);
  v1::DemonstrateReply r;
  RunDemonstrate(d, Context(), &r);
  ASSERT_EQ(r.episodes_size(), 3);
  EXPECT_EQ(r.spec().id(), "CartPoleSwingUp-v0");
  EXPECT_EQ(r.spec().teachers(0), "bangbang-pd");
  for (int i = 0; i < 3; ++i) {
    const v1::Episode& e = r.episodes(i);
    EXPECT_EQ(e.seed(), 100u + 4 + i);  // seed + k, k counted over the whole job
    ASSERT_EQ(e.steps(), 200u);
    EXPECT_EQ(e.observations_size(), 201 * 4);
    EXPECT_EQ(e.actions_size(), 200);
    EXPECT_EQ(e.teacher_actions_size(), 201);
    EXPECT_EQ(e.rewards_size(), 200);
    EXPECT_TRUE(e.truncations(199));
    EXPECT_EQ(std::vector<double>(e.initial_state().begin(), e.initial_state().end()),
              std::vector<double>({0, 0, M_PI, 0}));
    // no actuator noise: the applied action is the teacher's, clipped to 20 N
    for (int t = 0; t < 200; ++t) {
      EXPECT_DOUBLE_EQ(e.actions(t), std::clamp(e.teacher_actions(t), -20.0, 20.0)) << t;
    }
  }
  EXPECT_NE(r.episodes(0).observations(4), r.episodes(1).observations(4));  // fresh noise
}

TEST(DemonstrateTest, ActuatorDisturbanceIsInTheAppliedActionOnly) {
  v1::Demonstrate d = Demo(1, 3.0);
  SetNumber(d.mutable_options(), "actuator_noise_power", 0.1);
  v1::DemonstrateReply r;
  RunDemonstrate(d, Context(), &r);
  const v1::Episode& e = r.episodes(0);
  // the disturbance is held for 1 s (100 steps) and has std sqrt(0.1)
  const double d0 = e.actions(0) - e.teacher_actions(0);
  EXPECT_NE(d0, 0.0);
  for (int t = 1; t < 100; ++t) EXPECT_NEAR(e.actions(t) - e.teacher_actions(t), d0, 1e-12) << t;
  EXPECT_GT(std::abs(e.actions(100) - e.teacher_actions(100) - d0), 1e-9);
}

TEST(DemonstrateTest, SameSeedsSameBytesAndSplittingDoesNotMatter) {
  v1::Demonstrate whole = Demo(4, 1.0);
  whole.set_init_mode(v1::Demonstrate::INIT_RANDOM);
  v1::DemonstrateReply a, b;
  RunDemonstrate(whole, Context(), &a);
  RunDemonstrate(whole, Context(), &b);
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
  // the job as two requests of two episodes gives the same episodes
  v1::Demonstrate first = whole, second = whole;
  first.set_episodes(2);
  second.set_episodes(2);
  second.set_first_episode(2);
  v1::DemonstrateReply p, q;
  RunDemonstrate(first, Context(), &p);
  RunDemonstrate(second, Context(), &q);
  EXPECT_EQ(a.episodes(1).SerializeAsString(), p.episodes(1).SerializeAsString());
  EXPECT_EQ(a.episodes(3).SerializeAsString(), q.episodes(1).SerializeAsString());
  // random starts [r3, r4, pi + r1, r2] differ per episode
  EXPECT_NE(a.episodes(0).initial_state(2), a.episodes(1).initial_state(2));
}

TEST(DemonstrateTest, ExplicitStarts) {
  v1::Demonstrate d = Demo(2, 0.5);
  d.set_init_mode(v1::Demonstrate::INIT_EXPLICIT);
  for (double theta : {1.0, 2.0}) {
    v1::State* s = d.add_initial_states();
    for (double v : {0.0, 0.0, theta, 0.0}) s->add_values(v);
  }
  v1::DemonstrateReply r;
  RunDemonstrate(d, Context(), &r);
  EXPECT_EQ(r.episodes(0).initial_state(2), 1.0);
  EXPECT_EQ(r.episodes(1).initial_state(2), 2.0);
}

TEST(DemonstrateTest, BadRequestsAreRejectedWithTheRightCode) {
  v1::DemonstrateReply r;
  auto run = [&](const v1::Demonstrate& d) {
    return CodeOf([&] { RunDemonstrate(d, Context(), &r); });
  };
  v1::Demonstrate d = Demo(1, 1.0);
  d.set_teacher_id("no-such-teacher");
  EXPECT_EQ(run(d), ErrorCode::kNotFound);
  d = Demo(1, 1.0);
  d.set_teacher_id("energy-lqr");  // drives the Home task only
  EXPECT_EQ(run(d), ErrorCode::kInvalidArgument);
  d = Demo(1, 1.0);
  d.set_env_id("NoSuchEnv-v0");
  EXPECT_EQ(run(d), ErrorCode::kNotFound);
  d = Demo(0, 1.0);
  EXPECT_EQ(run(d), ErrorCode::kInvalidArgument);
  d = Demo(17, 1.0);
  EXPECT_EQ(run(d), ErrorCode::kResourceExhausted);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    d = Demo(1, bad);
    EXPECT_EQ(run(d), ErrorCode::kInvalidArgument) << bad;
  }
  d = Demo(1, 1.0);
  SetNumber(d.mutable_options(), "max_episode_steps", 10);
  EXPECT_EQ(run(d), ErrorCode::kInvalidArgument);
  d = Demo(1, 1.0);
  d.set_init_mode(v1::Demonstrate::INIT_EXPLICIT);
  d.add_initial_states()->add_values(1.0);  // 1 value, state_dim 4
  EXPECT_EQ(run(d), ErrorCode::kInvalidArgument);
  d = Demo(2, 1.0);
  d.add_seeds(1);  // one seed for two episodes
  EXPECT_EQ(run(d), ErrorCode::kInvalidArgument);
  d = Demo(1, 1.0);
  (*d.mutable_teacher_options())["kp"].set_text("high");
  EXPECT_EQ(run(d), ErrorCode::kInvalidArgument);
}

TEST(EvaluateTest, TeacherOnGrid36AndRandomStarts) {
  v1::Evaluate e;
  e.set_env_id("CartPoleSwingUp-v0");
  e.set_teacher_id("bangbang-pd");
  e.set_protocol("grid36");
  e.set_seed(1000);
  v1::EvaluateReply r;
  RunEvaluate(e, Context(), &r);
  ASSERT_EQ(r.episodes(), 36u);
  EXPECT_GE(r.successes(), 35u);
  EXPECT_DOUBLE_EQ(r.success_rate(), r.successes() / 36.0);
  EXPECT_NEAR(r.outcomes(18).initial_state(2), M_PI, 1e-12);
  EXPECT_EQ(r.outcomes(18).seed(), 1018u);
  EXPECT_EQ(r.outcomes(0).steps(), 3000u);  // 30 s

  e.set_protocol("random:3,7");
  e.set_duration_s(5.0);
  RunEvaluate(e, Context(), &r);
  ASSERT_EQ(r.episodes(), 3u);
  EXPECT_EQ(r.outcomes(2).seed(), 9u);
  EXPECT_EQ(r.outcomes(2).steps(), 500u);

  e.set_protocol("grid37");
  EXPECT_EQ(CodeOf([&] { RunEvaluate(e, Context(), &r); }), ErrorCode::kInvalidArgument);
  e.set_protocol("random:50,1");
  EXPECT_EQ(CodeOf([&] { RunEvaluate(e, Context(), &r); }), ErrorCode::kResourceExhausted);
}

TEST(EvaluateTest, AnEpisodeRangeRunsThoseEpisodesAsInTheWholeRun) {
  v1::Evaluate e;
  e.set_env_id("CartPoleSwingUp-v0");
  e.set_teacher_id("bangbang-pd");
  e.set_seed(1000);
  e.set_duration_s(0.3);
  for (const char* protocol : {"grid36", "random:6,7"}) {
    e.set_protocol(protocol);
    e.clear_first_episode();
    e.clear_episodes();
    v1::EvaluateReply whole, part;
    RunEvaluate(e, Context(), &whole);
    const uint32_t n = whole.episodes();
    e.set_first_episode(n - 3);
    e.set_episodes(2);
    RunEvaluate(e, Context(), &part);
    ASSERT_EQ(part.episodes(), 2u) << protocol;
    EXPECT_EQ(part.protocol(), protocol);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(part.outcomes(i).SerializeAsString(),
                whole.outcomes(static_cast<int>(n) - 3 + i).SerializeAsString())
          << protocol;
    }
    e.set_episodes(0);  // the rest of the list
    RunEvaluate(e, Context(), &part);
    EXPECT_EQ(part.episodes(), 3u);
    EXPECT_EQ(part.outcomes(2).index(), n - 1);
    // past the list: InvalidArgument naming the range and the count
    e.set_first_episode(n - 1);
    e.set_episodes(2);
    try {
      RunEvaluate(e, Context(), &part);
      ADD_FAILURE() << "no error";
    } catch (const Error& error) {
      EXPECT_EQ(error.code(), ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(error.what()).find(std::to_string(n) + " episodes"), std::string::npos)
          << error.what();
    }
    e.set_first_episode(n);
    e.set_episodes(0);
    EXPECT_EQ(CodeOf([&] { RunEvaluate(e, Context(), &part); }), ErrorCode::kInvalidArgument);
  }
  // a range of a protocol longer than --max-episodes fits the limit
  e.set_protocol("random:50,1");
  e.set_first_episode(40);
  e.set_episodes(2);
  v1::EvaluateReply r;
  RunEvaluate(e, Context(), &r);
  EXPECT_EQ(r.outcomes(1).seed(), 42u);
  EXPECT_EQ(r.outcomes(1).index(), 41u);
}

// ---------------------------------------------------------------- server

class BatchServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.threads = 2;
    config.log = false;
    server_ = std::make_unique<Server>(config, BuiltinEnvs());
    server_->Start();
    socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::dealer);
    socket_->set(zmq::sockopt::linger, 0);
    socket_->connect(server_->endpoint());
  }

  v1::Reply Call(v1::Request request) {
    request.set_request_id(++id_);
    socket_->send(zmq::buffer(request.SerializeAsString()), zmq::send_flags::none);
    std::vector<zmq::pollitem_t> items = {{socket_->handle(), 0, ZMQ_POLLIN, 0}};
    v1::Reply reply;
    if (zmq::poll(items, std::chrono::milliseconds(20000)) == 0) {
      ADD_FAILURE() << "no reply";
      return reply;
    }
    zmq::message_t frame;
    EXPECT_TRUE(socket_->recv(frame));
    EXPECT_TRUE(reply.ParseFromArray(frame.data(), frame.size()));
    EXPECT_EQ(reply.request_id(), id_);
    return reply;
  }

  zmq::context_t context_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<zmq::socket_t> socket_;
  uint64_t id_ = 0;
};

TEST_F(BatchServerTest, DemonstrateAndEvaluateOverTheWire) {
  v1::Request request;
  *request.mutable_demonstrate() = Demo(2, 1.0);
  v1::Reply reply = Call(request);
  ASSERT_EQ(reply.error().code(), v1::Error::OK) << reply.error().message();
  ASSERT_EQ(reply.demonstrate().episodes_size(), 2);
  // the same episodes as the batch function gives
  v1::DemonstrateReply direct;
  RunDemonstrate(Demo(2, 1.0), Context(), &direct);
  EXPECT_EQ(reply.demonstrate().episodes(1).SerializeAsString(),
            direct.episodes(1).SerializeAsString());

  // a bad one is answered and the server goes on
  request.mutable_demonstrate()->set_teacher_id("nope");
  reply = Call(request);
  EXPECT_EQ(reply.error().code(), v1::Error::NOT_FOUND);
  v1::Request evaluate;
  v1::Evaluate* e = evaluate.mutable_evaluate();
  e->set_env_id("CartPoleSwingUpHome-v0");
  e->set_teacher_id("energy-lqr");
  e->set_protocol("random:2,5");
  reply = Call(evaluate);
  ASSERT_EQ(reply.error().code(), v1::Error::OK) << reply.error().message();
  EXPECT_EQ(reply.evaluate().episodes(), 2u);

  // ListEnvs names each env's teachers
  v1::Request list;
  list.mutable_list_envs();
  reply = Call(list);
  for (const v1::EnvSpec& spec : reply.list_envs().envs()) {
    const std::vector<std::string> expected = BuiltinTeachers().TeachersFor(spec.id());
    EXPECT_EQ(std::vector<std::string>(spec.teachers().begin(), spec.teachers().end()), expected)
        << spec.id();
    if (spec.id() == "CartPoleSwingUp-v0") {
      EXPECT_EQ(expected, (std::vector<std::string>{"bangbang-pd", "uniform-random"}));
    }
    if (spec.id() == "CartPoleSwingUpHome-v0") {
      EXPECT_EQ(expected, (std::vector<std::string>{"energy-lqr", "uniform-random"}));
    }
  }
  EXPECT_EQ(reply.list_envs().limits().max_episodes(), 256u);
}

TEST_F(BatchServerTest, StepInfosCarryTheTeachersLabel) {
  v1::Request make;
  make.mutable_make()->set_env_id("CartPoleSwingUp-v0");
  make.mutable_make()->set_num_envs(3);
  make.mutable_make()->set_seed(4);
  make.mutable_make()->set_label_with_teacher("bangbang-pd");
  v1::Reply reply = Call(make);
  ASSERT_EQ(reply.error().code(), v1::Error::OK) << reply.error().message();
  const uint64_t handle = reply.make().handle();
  v1::Request reset;
  reset.mutable_reset()->set_handle(handle);
  reply = Call(reset);
  ASSERT_EQ(reply.reset().infos_size(), 3);

  // the label is the teacher's action for the returned observation
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  std::unique_ptr<Controller> teacher = BuiltinTeachers().Make("bangbang-pd", *env, {});
  auto expect_labels = [&](const google::protobuf::RepeatedField<double>& obs,
                           const google::protobuf::RepeatedPtrField<v1::Info>& infos) {
    for (int i = 0; i < 3; ++i) {
      Eigen::VectorXd o = Eigen::Map<const Eigen::VectorXd>(obs.data() + 4 * i, 4), a(1);
      teacher->Act(o, a);
      ASSERT_EQ(infos[i].teacher_action_size(), 1);
      EXPECT_DOUBLE_EQ(infos[i].teacher_action(0), a[0]);
    }
  };
  expect_labels(reply.reset().obs(), reply.reset().infos());
  for (int t = 0; t < 5; ++t) {
    v1::Request step;
    step.mutable_step()->set_handle(handle);
    for (double a : {1.0, -2.0, 0.5}) step.mutable_step()->add_actions(a);
    reply = Call(step);
    ASSERT_EQ(reply.error().code(), v1::Error::OK);
    expect_labels(reply.step().obs(), reply.step().infos());
  }

  make.mutable_make()->set_label_with_teacher("energy-lqr");  // another env's teacher
  EXPECT_EQ(Call(make).error().code(), v1::Error::INVALID_ARGUMENT);
  make.mutable_make()->set_label_with_teacher("nope");
  EXPECT_EQ(Call(make).error().code(), v1::Error::NOT_FOUND);
}

}  // namespace
}  // namespace demogym
