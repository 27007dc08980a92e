// Observation features with history (learners/features.h, docs/design.md
// §7.3–§7.4): a hand-computed small case through the training path
// (ComputeAt) and the controller path (PolicyController, as the server's
// Evaluate runs it), the policy file's record of the history, refusals.
// tests/clients/python/test_policy_history.py checks the same case in Python.
#include "learners/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/status.h"
#include "learners/policy_controller.h"
#include "learners/policy_file.h"
#include "proto/policy_conversion.h"

namespace demogym {
namespace {

using nlohmann::json;

const std::vector<std::string> kNames = {"a", "b"};
const std::vector<std::string> kInputs = {"a", "b[-1]", "sin(a)[-2]"};

// observations o_t = (t + 0.5, t + 1), t = 0..3, one per row
Eigen::MatrixXd Episode() {
  Eigen::MatrixXd o(4, 2);
  o << 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4;
  return o;
}

// by hand: a_t, b_{max(t-1,0)}, sin(a_{max(t-2,0)})
Eigen::MatrixXd Expected() {
  Eigen::MatrixXd f(4, 3);
  f << 0.5, 1, std::sin(0.5), 1.5, 1, std::sin(0.5), 2.5, 2, std::sin(0.5), 3.5, 3, std::sin(1.5);
  return f;
}

// a purelin net [3 -> 3] with W = I, b = 0 and no scaling: action = features
Policy IdentityPolicy(const std::vector<std::string>& inputs) {
  Mlp net({3, 3}, {Activation::kPurelin});
  Eigen::VectorXd w = Eigen::VectorXd::Zero(net.num_weights());
  for (int i = 0; i < 3; ++i) w[i * 3 + i] = 1;  // W column-major, then b
  net.set_weights(w);
  Policy policy(std::move(net));
  policy.env_id = "Toy-v0";
  policy.observation_layout = inputs;
  policy.action_layout = {"u", "v", "w"};
  return policy;
}

EnvSpec ToySpec() {
  EnvSpec spec;
  spec.id = "Toy-v0";
  spec.observation_space.low = Eigen::VectorXd::Constant(2, -10);
  spec.observation_space.high = Eigen::VectorXd::Constant(2, 10);
  spec.observation_space.names = kNames;
  spec.action_space.low = Eigen::VectorXd::Constant(3, -10);
  spec.action_space.high = Eigen::VectorXd::Constant(3, 10);
  return spec;
}

TEST(FeatureHistoryTest, TrainingPathReadsPastRowsAndRepeatsTheFirst) {
  const ObservationFeatures features(kInputs, kNames);
  EXPECT_EQ(features.size(), 3);
  EXPECT_EQ(features.history_steps(), 3);
  EXPECT_EQ(FeatureHistorySteps(kInputs), 3);
  EXPECT_EQ(FeatureHistorySteps({"a", "sin(b)"}), 1);
  const Eigen::MatrixXd o = Episode(), expected = Expected();
  Eigen::VectorXd x(3);
  for (int t = 0; t < 4; ++t) {
    features.ComputeAt(o, t, x);
    EXPECT_EQ(x, expected.row(t).transpose()) << "t = " << t;  // bit for bit
  }
  // one observation alone cannot give a lagged feature
  EXPECT_THROW(features.Compute(o.row(0).transpose(), x), Error);
}

TEST(FeatureHistoryTest, ControllerPathEqualsTheTrainingPathAndResetForgets) {
  PolicyController controller(IdentityPolicy(kInputs), ToySpec());
  const Eigen::MatrixXd o = Episode(), expected = Expected();
  Eigen::VectorXd action(3);
  for (int pass = 0; pass < 2; ++pass) {  // the second episode starts afresh after Reset
    controller.Reset(pass);
    for (int t = 0; t < 4; ++t) {
      controller.Act(o.row(t).transpose(), action);
      EXPECT_EQ(action, expected.row(t).transpose()) << "pass " << pass << ", t = " << t;
    }
  }
  controller.Reset(2);
  controller.Act(Eigen::Vector2d(9, 8), action);  // the first observation fills the history
  EXPECT_EQ(action, Eigen::Vector3d(9, 8, std::sin(9.0)));
}

TEST(FeatureHistoryTest, BadLagsAreRefusedWithTheSyntax) {
  for (const std::string bad : {"a[-0]", "a[-65]", "a[-x]", "a[-]", "[-1]", "a[-1000]"}) {
    try {
      ObservationFeatures({bad}, kNames);
      ADD_FAILURE() << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("NAME[-k]"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ObservationFeatures({"c[-1]"}, kNames), Error);
  EXPECT_NO_THROW(ObservationFeatures({"a[-64]"}, kNames));
}

TEST(FeatureHistoryTest, PolicyFileNamesItsHistoryAndRoundTrips) {
  const Policy policy = IdentityPolicy(kInputs);
  const json j = PolicyToJson(policy);
  EXPECT_EQ(j["version"], 2);
  EXPECT_EQ(j["history_steps"], 3);
  const Policy back = PolicyFromJson(j, "p");
  EXPECT_EQ(back.observation_layout, kInputs);
  EXPECT_EQ(back.net.weights(), policy.net.weights());
  EXPECT_EQ(PolicyToJson(back), j);
  // over the wire as well (the server's Evaluate)
  v1::Mlp wire;
  PolicyToWire(policy, &wire);
  EXPECT_EQ(PolicyToJson(PolicyFromWire(wire)), j);
  // a policy without history stays version 1, with no history_steps
  const json plain = PolicyToJson(IdentityPolicy({"a", "b", "sin(a)"}));
  EXPECT_EQ(plain["version"], 1);
  EXPECT_FALSE(plain.contains("history_steps"));
}

TEST(FeatureHistoryTest, InconsistentHistoryRecordsAreRefused) {
  const json good = PolicyToJson(IdentityPolicy(kInputs));
  auto expect_refused = [](const json& j, const std::string& needle) {
    try {
      PolicyFromJson(j, "policy file 'p.json'");
      ADD_FAILURE() << "accepted: " << j.dump();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("p.json"), std::string::npos) << e.what();
    }
  };
  json v1 = good;  // a version-1 file must not read past observations
  v1["version"] = 1;
  v1.erase("history_steps");
  expect_refused(v1, "only a version 2 file");
  json missing = good;
  missing.erase("history_steps");
  expect_refused(missing, "'history_steps' is missing");
  json wrong = good;
  wrong["history_steps"] = 5;
  expect_refused(wrong, "the inputs read 3 observations");
  json v3 = good;
  v3["version"] = 3;
  expect_refused(v3, "reads versions 1 and 2");
}

}  // namespace
}  // namespace demogym
