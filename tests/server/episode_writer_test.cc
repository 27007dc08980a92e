// Replies built from episode bytes (server/episode_writer.h) equal protobuf's
// own serialization of the same messages byte for byte, and the batch jobs'
// replies equal the messages the episodes and specs give.
#include "server/episode_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "envs/common/registry.h"
#include "proto/message_conversion.h"
#include "server/batch.h"
#include "teachers/common/parallel_episodes.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace {

using server_internal::BatchContext;
using server_internal::BatchJob;
using server_internal::DemonstrateReplyBytes;
using server_internal::EpisodeBytes;
using server_internal::EvaluateReplyBytes;
using server_internal::RunBatchJob;

// An episode of T steps with distinct values (and the edge cases asked)
Trajectory MakeTrajectory(int steps, uint64_t seed, bool success, bool acted_by) {
  Trajectory t;
  t.seed = seed;
  t.initial_state = Eigen::Vector4d(0.5, -0.0, M_PI, 1e-300);
  t.observations = Eigen::MatrixXd::Random(steps + 1, 5);
  t.actions = Eigen::MatrixXd::Random(steps, 1);
  t.controller_actions = Eigen::MatrixXd::Random(steps + 1, 1);
  t.rewards = Eigen::VectorXd::Random(steps);
  t.terminations.assign(steps, 0);
  t.truncations.assign(steps, 0);
  if (steps > 0) {
    t.truncations.back() = 2;  // any nonzero flag is true on the wire
    t.observations(0, 1) = std::numeric_limits<double>::quiet_NaN();
    t.rewards(0) = -std::numeric_limits<double>::infinity();
  }
  t.states = Eigen::MatrixXd::Random(steps + 1, 4);
  if (acted_by) {
    for (int i = 0; i < steps; ++i) t.acted_by.push_back(i % 3 == 0 ? 1 : 0);
  }
  t.success = success;
  return t;
}

std::string ProtobufBytes(const Trajectory& t) {
  v1::Episode e;
  TrajectoryToWire(t, &e);
  return e.SerializeAsString();
}

TEST(EpisodeWriterTest, EpisodeBytesAreProtobufsSerialization) {
  std::vector<Trajectory> cases = {
      MakeTrajectory(50, 7, true, false), MakeTrajectory(3, 0, false, true),  // seed 0 omitted
      MakeTrajectory(0, ~uint64_t{0}, false, false),       // no steps; a 10-byte seed
      MakeTrajectory(300, uint64_t{1} << 40, true, true),  // multi-byte lengths
  };
  Trajectory bare = MakeTrajectory(2, 1, false, false);
  bare.states.resize(0, 4);  // no states recorded
  cases.push_back(bare);
  cases.push_back(Trajectory());  // all defaults: no bytes
  for (const Trajectory& t : cases) {
    EXPECT_EQ(EpisodeBytes(t), ProtobufBytes(t)) << t.steps() << " steps, seed " << t.seed;
  }
  EXPECT_TRUE(EpisodeBytes(Trajectory()).empty());
}

TEST(EpisodeWriterTest, ReplyBytesAreProtobufsSerialization) {
  const std::vector<Trajectory> episodes = {MakeTrajectory(20, 3, true, false), Trajectory(),
                                            MakeTrajectory(200, 4, false, true)};
  std::vector<std::string> bytes;
  for (const Trajectory& t : episodes) bytes.push_back(EpisodeBytes(t));
  for (const uint64_t request_id : {uint64_t{0}, uint64_t{5}, ~uint64_t{0}}) {
    // Demonstrate: the header (spec, first_episode), then the episodes
    v1::Reply demonstrate;
    demonstrate.set_request_id(request_id);
    v1::DemonstrateReply* d = demonstrate.mutable_demonstrate();
    EnvSpecToWire(BuiltinEnvs().Make("CartPoleSwingUp-v0", {})->spec(), d->mutable_spec());
    d->set_first_episode(request_id == 0 ? 0 : 12);
    const v1::DemonstrateReply header = *d;
    for (const Trajectory& t : episodes) TrajectoryToWire(t, d->add_episodes());
    EXPECT_EQ(DemonstrateReplyBytes(request_id, header, bytes), demonstrate.SerializeAsString());
    EXPECT_EQ(DemonstrateReplyBytes(request_id, header, {}), [&] {
      v1::Reply r = demonstrate;
      r.mutable_demonstrate()->clear_episodes();
      return r.SerializeAsString();
    }());

    // Evaluate: the header, then each outcome with its trajectory, or none
    v1::Reply evaluate;
    evaluate.set_request_id(request_id);
    v1::EvaluateReply* e = evaluate.mutable_evaluate();
    e->set_protocol("random:3,1");
    e->set_episodes(3);
    e->set_successes(1);
    e->set_success_rate(1.0 / 3);
    for (int i = 0; i < 3; ++i) {
      v1::EpisodeOutcome* o = e->add_outcomes();
      o->set_index(i);
      o->set_seed(i == 0 ? 0 : 1000 + i);
      o->set_success(i == 0);
      o->set_steps(static_cast<uint32_t>(episodes[i].steps()));
      o->set_total_reward(-2.5 * i);
      o->mutable_final_window_mean()->Add(0.25);
    }
    const v1::EvaluateReply without = *e;
    EXPECT_EQ(EvaluateReplyBytes(request_id, without, nullptr), evaluate.SerializeAsString());
    for (int i = 0; i < 3; ++i)
      TrajectoryToWire(episodes[i], e->mutable_outcomes(i)->mutable_trajectory());
    EXPECT_EQ(EvaluateReplyBytes(request_id, without, &bytes), evaluate.SerializeAsString());
  }
}

TEST(EpisodeWriterTest, RepliesWrittenInPlaceEqualTheReplyFromEpisodeBytes) {
  // rooms for 40 steps: all full (the bytes as written), some shorter or
  // failed (moved down), one longer than its room (set aside), in any order
  v1::DemonstrateReply header;
  EnvSpecToWire(BuiltinEnvs().Make("CartPoleSwingUp-v0", {})->spec(), header.mutable_spec());
  header.set_first_episode(3);
  server_internal::EpisodeShape shape;
  shape.obs_dim = 5;
  shape.act_dim = 1;
  shape.state_dim = 4;
  shape.max_steps = 40;
  const std::vector<std::vector<Trajectory>> cases = {
      {MakeTrajectory(40, 3, true, false), MakeTrajectory(40, 1ull << 50, true, false)},
      {MakeTrajectory(40, 3, false, false), MakeTrajectory(7, 4, true, false),
       MakeTrajectory(0, 0, false, false), MakeTrajectory(40, 6, true, false)},
      {MakeTrajectory(40, 3, true, false), MakeTrajectory(41, 4, true, false),
       MakeTrajectory(12, 5, false, false)},
      {},
  };
  for (const bool acted_by : {false, true}) {
    shape.acted_by = acted_by;
    for (std::vector<Trajectory> episodes : cases) {
      std::vector<uint64_t> seeds;
      std::vector<std::string> bytes;
      for (Trajectory& t : episodes) {
        if (!acted_by) t.acted_by.clear();
        if (acted_by) t.acted_by.assign(t.steps(), 1);
        seeds.push_back(t.seed);
        bytes.push_back(EpisodeBytes(t));
      }
      server_internal::DemonstrateReplyWriter writer(77, header, seeds, shape);
      for (int k = static_cast<int>(episodes.size()) - 1; k >= 0; --k) writer.Write(k, episodes[k]);
      EXPECT_EQ(writer.Finish(), DemonstrateReplyBytes(77, header, bytes))
          << episodes.size() << " episodes, acted_by " << acted_by;
    }
  }
}

BatchContext Context() {
  BatchContext c;
  c.envs = &BuiltinEnvs();
  c.teachers = &BuiltinTeachers();
  c.threads = 2;
  return c;
}

// The job's reply, checked to be protobuf's serialization of what it parses to.
v1::Reply RunJob(const v1::Request& request) {
  BatchJob job;
  job.request = request;
  RunBatchJob(&job, Context());
  EXPECT_EQ(job.code, ErrorCode::kOk) << job.message;
  v1::Reply reply;
  EXPECT_TRUE(reply.ParseFromString(job.reply));
  EXPECT_EQ(reply.SerializeAsString(), job.reply);
  EXPECT_EQ(reply.request_id(), request.request_id());
  return reply;
}

TEST(EpisodeWriterTest, DemonstrateRepliesHoldTheEpisodesAndTheEpisodesEnvsSpec) {
  // every env with a teacher: one short episode; the spec is the one an env
  // made with the episode length has
  int checked = 0;
  for (const EnvSpec& known : BuiltinEnvs().specs()) {
    const std::vector<std::string> teachers = BuiltinTeachers().TeachersFor(known.id);
    if (teachers.empty()) continue;
    ++checked;
    v1::Request request;
    request.set_request_id(41);
    v1::Demonstrate* d = request.mutable_demonstrate();
    d->set_env_id(known.id);
    d->set_teacher_id(teachers.front());
    d->set_episodes(3);
    d->set_first_episode(2);
    d->set_seed(9);
    d->set_duration_s(3 * known.dt);
    const v1::Reply reply = RunJob(request);
    Options options;
    options["max_episode_steps"] = 3.0;
    v1::EnvSpec spec;
    EnvSpecToWire(BuiltinEnvs().Make(known.id, options)->spec(), &spec);
    for (const std::string& t : teachers) spec.add_teachers(t);
    EXPECT_EQ(reply.demonstrate().spec().SerializeAsString(), spec.SerializeAsString()) << known.id;
    EXPECT_EQ(reply.demonstrate().first_episode(), 2u);
    ASSERT_EQ(reply.demonstrate().episodes_size(), 3) << known.id;

    // the episodes run in-process, as the wire gives them
    std::vector<EpisodeStart> starts;
    for (int k = 2; k < 5; ++k) {
      starts.push_back({9u + k, true, BuiltinEnvs().Make(known.id, options)->FixedInitialState()});
    }
    const std::vector<Trajectory> local = RunEpisodes(
        [&] { return BuiltinEnvs().Make(known.id, options); },
        [&](const Env& env) { return BuiltinTeachers().Make(teachers.front(), env, {}); }, starts,
        1);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(reply.demonstrate().episodes(i).SerializeAsString(), ProtobufBytes(local[i]))
          << known.id << " episode " << i;
    }
  }
  EXPECT_GE(checked, 4);
}

TEST(EpisodeWriterTest, EvaluateRepliesWithAndWithoutTrajectories) {
  v1::Request request;
  request.set_request_id(3);
  v1::Evaluate* e = request.mutable_evaluate();
  e->set_env_id("CartPoleSwingUp-v0");
  e->set_teacher_id("bangbang-pd");
  e->set_protocol("grid36");
  e->set_first_episode(30);
  e->set_duration_s(0.2);
  const v1::Reply plain = RunJob(request);
  e->set_return_trajectories(true);
  const v1::Reply with = RunJob(request);
  ASSERT_EQ(with.evaluate().outcomes_size(), 6);
  for (int i = 0; i < 6; ++i) {
    const v1::EpisodeOutcome& o = with.evaluate().outcomes(i);
    EXPECT_FALSE(plain.evaluate().outcomes(i).has_trajectory());
    EXPECT_EQ(o.trajectory().steps(), 20u);
    EXPECT_EQ(o.trajectory().seed(), o.seed());
    v1::EpisodeOutcome bare = o;
    bare.clear_trajectory();
    EXPECT_EQ(bare.SerializeAsString(), plain.evaluate().outcomes(i).SerializeAsString());
  }
}

}  // namespace
}  // namespace demogym
