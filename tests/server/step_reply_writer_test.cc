// server/step_reply_writer.h: the Step reply written by hand is protobuf's own
// serialization of the same Reply, byte for byte, for Infos that hit every
// field's default and non-default encodings.
#include "server/step_reply_writer.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/random.h"
#include "proto/demogym.pb.h"
#include "proto/message_conversion.h"

namespace demogym {
namespace server_internal {
namespace {

Eigen::VectorXd RandomVector(int n, Rng* rng) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = rng->Uniform(-3, 3);
  return v;
}

// an Info with each field at its default or not, by the bits of `pattern`
StepInfo MakeInfo(int pattern, Rng* rng) {
  StepInfo info;
  info.action_clipped = pattern & 1;
  info.has_success = pattern & 2;
  info.success = pattern & 4;
  info.autoreset = pattern & 8;
  info.episode_seed = (pattern & 16) ? rng->NextU64() >> (pattern % 60) : 0;
  info.elapsed_steps = (pattern & 32) ? static_cast<int>(rng->NextU64() % 100000) : 0;
  if (pattern & 64) info.elapsed_steps = -3;  // written as 0, as InfoToWire does
  if (pattern & 128) info.state = RandomVector(1 + pattern % 7, rng);
  if (pattern & 256) info.applied_action = RandomVector(1 + pattern % 3, rng);
  if (pattern & 512) info.teacher_action = RandomVector(2, rng);
  return info;
}

// the reply protobuf serializes, and the hand-written one from the same data
void ExpectSameBytes(uint64_t request_id, int num_envs, int obs_dim, int num_parts, Rng* rng) {
  std::vector<double> obs(static_cast<size_t>(num_envs) * obs_dim);
  std::vector<double> rewards(num_envs);
  std::unique_ptr<bool[]> terminated(new bool[num_envs]);
  std::unique_ptr<bool[]> truncated(new bool[num_envs]);
  v1::Reply reply;
  reply.set_request_id(request_id);
  v1::StepReply* step = reply.mutable_step();
  std::vector<std::string> parts(num_parts);
  for (int i = 0; i < num_envs; ++i) {
    for (int c = 0; c < obs_dim; ++c) obs[i * obs_dim + c] = rng->Uniform(-5, 5);
    obs[i * obs_dim] = i % 3 == 0 ? -0.0 : obs[i * obs_dim];
    rewards[i] = i % 4 == 0 ? 0.0 : rng->Uniform(-1, 1);
    terminated[i] = i % 5 == 1;
    truncated[i] = i % 7 == 2;
    const StepInfo info = MakeInfo(static_cast<int>(rng->NextU64() % 1024), rng);
    InfoToWire(info, step->add_infos());
    AppendInfoRecord(info, &parts[static_cast<size_t>(i) * num_parts / num_envs]);
  }
  step->mutable_obs()->Assign(obs.begin(), obs.end());
  step->mutable_rewards()->Assign(rewards.begin(), rewards.end());
  for (int i = 0; i < num_envs; ++i) {
    step->add_terminated(terminated[i]);
    step->add_truncated(truncated[i]);
  }

  std::vector<const std::string*> part_ptrs;
  for (const std::string& part : parts) part_ptrs.push_back(&part);
  StepReplyParts p;
  p.request_id = request_id;
  p.num_envs = num_envs;
  p.obs_dim = obs_dim;
  p.obs = obs.data();
  p.rewards = rewards.data();
  p.terminated = terminated.get();
  p.truncated = truncated.get();
  p.info_parts = part_ptrs.data();
  p.num_parts = num_parts;
  std::string written(StepReplySize(p), '\0');
  WriteStepReply(p, reinterpret_cast<uint8_t*>(written.data()));
  EXPECT_EQ(written, reply.SerializeAsString())
      << num_envs << " envs, " << obs_dim << " obs, " << num_parts << " parts";
}

TEST(StepReplyWriterTest, MatchesProtobufSerialization) {
  Rng rng(7);
  ExpectSameBytes(1, 1, 4, 1, &rng);
  ExpectSameBytes(0, 1, 6, 1, &rng);  // request_id 0 is left out
  ExpectSameBytes(300, 3, 2, 2, &rng);
  ExpectSameBytes(uint64_t{1} << 63, 17, 5, 3, &rng);
  // 256 envs: lengths of several varint bytes, two shards
  ExpectSameBytes(123456789, 256, 4, 2, &rng);
  ExpectSameBytes(99, 2000, 6, 4, &rng);
}

TEST(StepReplyWriterTest, EveryInfoPatternMatches) {
  // each of the 1024 default/non-default combinations on its own
  Rng rng(11);
  for (int pattern = 0; pattern < 1024; ++pattern) {
    const StepInfo info = MakeInfo(pattern, &rng);
    v1::StepReply wrapper;
    InfoToWire(info, wrapper.add_infos());
    std::string record;
    AppendInfoRecord(info, &record);
    ASSERT_EQ(record, wrapper.SerializeAsString()) << "pattern " << pattern;
  }
}

}  // namespace
}  // namespace server_internal
}  // namespace demogym
