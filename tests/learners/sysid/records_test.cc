#include "learners/sysid/records.h"

#include <gtest/gtest.h>

#include "learners/json_file.h"
#include "learners/policy_file.h"
#include "learners/sysid/model_file.h"
#include "tests/learners/sysid/test_systems.h"

namespace demogym {
namespace sysid {
namespace {

// An episode of `steps` steps whose every entry tells where it stands:
// observation (t, i) = base + 10 t + i, action (t, j) = -(base + 10 t + j).
Trajectory Episode(int steps, double base) {
  Trajectory e;
  e.observations.resize(steps + 1, 3);
  e.actions.resize(steps, 2);
  e.rewards = Eigen::VectorXd::Zero(steps);
  for (int t = 0; t <= steps; ++t) {
    for (int i = 0; i < 3; ++i) e.observations(t, i) = base + 10 * t + i;
    for (int j = 0; t < steps && j < 2; ++j) e.actions(t, j) = -(base + 10 * t + j);
  }
  return e;
}

TEST(RecordsTest, EachEpisodeGivesItsColumnsAtEveryStep) {
  Dataset d;
  d.episodes = {Episode(4, 0), Episode(0, 1000), Episode(3, 500)};
  // u = action 1 and observation 2, y = observations 0 and 1
  const std::vector<IoSequence> r =
      EpisodeRecords(d, {{true, 1}, {false, 2}}, {{false, 0}, {false, 1}});
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].size(), 4);
  EXPECT_EQ(r[1].size(), 0);  // an empty episode stays an empty record
  EXPECT_EQ(r[2].size(), 3);
  for (int t = 0; t < 3; ++t) {
    EXPECT_EQ(r[2].u(0, t), -(500 + 10 * t + 1)) << t;
    EXPECT_EQ(r[2].u(1, t), 500 + 10 * t + 2) << t;
    EXPECT_EQ(r[2].y(0, t), 500 + 10 * t) << t;
    EXPECT_EQ(r[2].y(1, t), 500 + 10 * t + 1) << t;
  }
  // observation T (after the last action) is not a sample
  EXPECT_EQ(r[0].y(0, 3), 30);
  EXPECT_EQ(r[0].u.rows(), 2);
  EXPECT_EQ(r[0].y.rows(), 2);
}

TEST(RecordsTest, TheCutSplitsTheRecordItFallsInAndKeepsNoEmptyPart) {
  Dataset d;
  d.episodes = {Episode(4, 0), Episode(0, 1000), Episode(3, 500)};
  const std::vector<IoSequence> all = EpisodeRecords(d, {{true, 0}}, {{false, 0}});
  for (long cut : {0L, 2L, 4L, 5L, 7L, 9L}) {
    SCOPED_TRACE(cut);
    std::vector<IoSequence> est, val;
    SplitRecords(all, cut, &est, &val);
    long n_est = 0, n_val = 0;
    for (const IoSequence& s : est) {
      EXPECT_GT(s.size(), 0);
      n_est += s.size();
    }
    for (const IoSequence& s : val) {
      EXPECT_GT(s.size(), 0);
      n_val += s.size();
    }
    EXPECT_EQ(n_est, std::min(cut, 7L));
    EXPECT_EQ(n_val, 7 - std::min(cut, 7L));
  }
  // a cut inside the second non-empty record: its head estimates, its tail validates
  std::vector<IoSequence> est, val;
  SplitRecords(all, 5, &est, &val);
  ASSERT_EQ(est.size(), 2u);
  ASSERT_EQ(val.size(), 1u);
  EXPECT_EQ(est[1].y(0, 0), 500);
  EXPECT_EQ(val[0].y(0, 0), 510);
  EXPECT_EQ(val[0].u(0, 1), -520);
}

// The policy file and the model file write numbers and scalings with one
// helper: the same scaling gives the same text in both.
TEST(RecordsTest, PolicyAndModelFilesWriteAScalingAlike) {
  const IoSequence est = testing::Armax(200, 1, 0.5, 0.2);
  SysidOptions o;
  o.type = ParseModelName("nnarx");
  o.orders = ModelOrders{2, 2, 1, 0};
  o.hidden = {2};
  o.epochs = 2;
  const SysidModel m = FitModel({est}, o);
  const nlohmann::json model = ModelToJson(m);
  EXPECT_EQ(model["input_scaling"].dump(), ScalingToJson(m.input_scaling()).dump());
  Policy p(Mlp({1, 2, 1}, {Activation::kTansig, Activation::kPurelin}));
  p.net.set_input_scaling(m.input_scaling());
  p.env_id = "CartPoleSwingUp-v0";
  p.observation_layout = {"u"};
  p.action_layout = {"a"};
  EXPECT_EQ(PolicyToJson(p)["input_scaling"].dump(), model["input_scaling"].dump());
  // every double as it is: 0.1 + 0.2 is not written as 0.3
  const Eigen::Vector2d v(0.1 + 0.2, 1e-300);
  EXPECT_EQ(NumbersToJson(v)[0].get<double>(), 0.1 + 0.2);
  EXPECT_EQ(NumbersToJson(v)[1].get<double>(), 1e-300);
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
