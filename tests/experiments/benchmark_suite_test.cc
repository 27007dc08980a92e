// The benchmark's suite files (experiments/benchmark/suite.h): the built-in
// imitation-v1's tasks, budgets, learners and axes, the parse errors that name
// the field, and the averaged ensemble folded into one net.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/status.h"
#include "experiments/benchmark/suite.h"
#include "learners/mlp_ensemble.h"
#include "tests/experiments/tiny_suite.h"

namespace demogym {
namespace {

using nlohmann::json;

TEST(BenchmarkSuiteTest, TheBuiltinSuiteHasItsTasksBudgetsAndLearners) {
  const BenchmarkSuite s = BuiltinSuite("imitation-v1");
  EXPECT_EQ(s.name, "imitation-v1");
  EXPECT_FALSE(s.version.empty());
  ASSERT_EQ(s.tasks.size(), 5u);
  const std::vector<std::string> tasks = {"cartpole-swingup", "cartpole-home", "furuta", "muscle",
                                          "flexarm"};
  for (size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_EQ(s.tasks[i].name, tasks[i]);
    EXPECT_EQ(s.tasks[i].budgets.size(), 3u);
    EXPECT_LT(s.tasks[i].budgets.front(), s.tasks[i].budgets.back());
  }
  EXPECT_EQ(s.Task("cartpole-home").env_options.at("angle_wrap"), OptionValue(std::string("pi")));
  EXPECT_EQ(s.Task("cartpole-home").ExecutionOptions().count("actuator_noise_power"), 0u);
  // flexarm: reach with the env's observer, one filter, the linear start
  const BenchmarkTask& flex = s.Task("flexarm");
  EXPECT_EQ(flex.env_options.at("task"), OptionValue(std::string("reach")));
  EXPECT_EQ(flex.teacher_options.at("settle_error_deg"), OptionValue(0.0));
  EXPECT_EQ(flex.train.net_init, "linear");
  EXPECT_EQ(flex.train.inputs.size(), 30u);
  ASSERT_EQ(s.learners.size(), 4u);
  EXPECT_EQ(s.learners[2].name, "dagger");
  // a task's override wins over the learner's parameter
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("cartpole-home"))["rounds"], 7);
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("furuta"))["rounds"], 6);
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("muscle"))["rounds"], 2);
  // and a parameter no task overrides is the learner's
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("cartpole-swingup"))["rounds"], 3);
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("muscle"))["round_epochs"], 100);
  // cartpole-home at 45,000 labels is cartpole-t2-dagger's split: 10,000
  // demonstration labels (2 x 5,000 steps), then 7 rounds of 5,000
  const json home = s.Parameters(s.Learner("dagger"), s.Task("cartpole-home"));
  const int demonstrations =
      static_cast<int>(std::floor(home["init_fraction"].get<double>() * 45000));
  EXPECT_EQ(demonstrations, 10000);
  EXPECT_EQ((45000 - demonstrations) / home["rounds"].get<int>(), 5000);
  // a quick run caps DAgger's validation and candidates, not its split
  const json quick = s.CellParameters(s.Learner("dagger"), s.Task("cartpole-home"), true);
  EXPECT_EQ(quick["validation_episodes"], 20);
  EXPECT_EQ(quick["round_restarts"], 1);
  EXPECT_EQ(quick["rounds"], 7);
  EXPECT_EQ(s.CellParameters(s.Learner("dagger"), s.Task("cartpole-home"), false), home);
  EXPECT_EQ(s.CellParameters(s.Learner("dagger"), s.Task("cartpole-swingup"), true),
            s.Parameters(s.Learner("dagger"), s.Task("cartpole-swingup")));
}

TEST(BenchmarkSuiteTest, BadSuitesNameTheField) {
  const auto expect = [](json doc, const std::string& field) {
    try {
      ParseSuite(doc, "tiny.json");
      ADD_FAILURE() << "parsed without " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  json doc = TinySuite();
  doc["tasks"][0]["budgets"] = {500, 200};
  expect(doc, "tasks.cartpole-swingup.budgets");
  doc = TinySuite();
  doc["learners"][0]["kind"] = "gail";
  expect(doc, "learners.bc.kind");
  doc = TinySuite();
  doc["tasks"][0]["protocols"] = {"random:10,1"};
  expect(doc, "primary protocol grid36");
  doc = TinySuite();
  doc["quick"]["learner_caps"] = {{"validation_episodes", "few"}};
  expect(doc, "quick.learner_caps.validation_episodes");
  try {
    BuiltinSuite("imitation-v9");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("imitation-v1"), std::string::npos);
  }
}

TEST(BenchmarkSuiteTest, TheBuiltinSuiteHasRobustnessAxesAtTheLargestBudget) {
  const BenchmarkSuite s = BuiltinSuite("imitation-v1");
  for (const BenchmarkTask& t : s.tasks) {
    SCOPED_TRACE(t.name);
    ASSERT_TRUE(t.robustness.enabled());
    EXPECT_EQ(t.robustness.budget_index, 2);
    EXPECT_EQ(t.robustness.protocol, "grid36");
    EXPECT_GE(t.robustness.axes.size(), 3u);
    EXPECT_LE(t.robustness.axes.size(), 4u);
    bool sensor = false, delay = false;
    for (const BenchmarkAxis& a : t.robustness.axes) {
      EXPECT_EQ(a.values.size(), 5u) << a.name;
      sensor = sensor || a.option == "sensor_noise_deg";
      delay = delay || a.option == "action_delay_steps";
    }
    EXPECT_TRUE(sensor);
    // the teacher fails at one period of delay on furuta and muscle: no delay axis
    EXPECT_EQ(delay, t.name == "cartpole-swingup" || t.name == "cartpole-home");
  }
  // a step replaces that one option of the execution options
  const BenchmarkTask& home = s.Task("cartpole-home");
  const Options step = home.AxisStepOptions(home.robustness.axes.back(), 4);
  EXPECT_EQ(step.at("action_delay_steps"), OptionValue(4.0));
  EXPECT_EQ(step.at("angle_wrap"), OptionValue(std::string("pi")));
  EXPECT_EQ(step.count("actuator_noise_power"), 0u);
}

TEST(BenchmarkSuiteTest, BadRobustnessAxesNameTheProblem) {
  const auto message = [](const json& doc) -> std::string {
    try {
      ParseSuite(doc, "tiny.json");
    } catch (const Error& e) {
      return e.what();
    }
    return "(parsed)";
  };
  const auto axis = [](json doc, const json& a) {
    doc["tasks"][0]["robustness"]["axes"][0] = a;
    return doc;
  };
  EXPECT_EQ(ParseSuite(TinyRobustSuite(), "tiny").tasks[0].robustness.axes.size(), 2u);
  // an unknown option: named, with the env's numeric options listed
  std::string m = message(
      axis(TinyRobustSuite(), {{"name", "mass"}, {"option", "pole_mas"}, {"values", {0.1}}}));
  EXPECT_NE(m.find("tasks.cartpole-swingup.robustness.axes.mass.option"), std::string::npos) << m;
  EXPECT_NE(m.find("'pole_mas' is not a numeric option of CartPoleSwingUp-v0"), std::string::npos)
      << m;
  EXPECT_NE(m.find("pole_mass"), std::string::npos) << m;
  EXPECT_NE(m.find("action_delay_steps"), std::string::npos) << m;
  // a text option is no axis
  m = message(
      axis(TinyRobustSuite(), {{"name", "wrap"}, {"option", "angle_wrap"}, {"values", {1}}}));
  EXPECT_NE(m.find("'angle_wrap' is not a numeric option"), std::string::npos) << m;
  // a value the env refuses: the env's range error
  m = message(
      axis(TinyRobustSuite(), {{"name", "len"}, {"option", "pole_length"}, {"values", {1, -2}}}));
  EXPECT_NE(m.find("axes.len.values: value -2"), std::string::npos) << m;
  EXPECT_NE(m.find("pole_length"), std::string::npos) << m;
  m = message(axis(TinyRobustSuite(),
                   {{"name", "delay"}, {"option", "action_delay_steps"}, {"values", {0, 1.5}}}));
  EXPECT_NE(m.find("value 1.5"), std::string::npos) << m;
  m = message(
      axis(TinyRobustSuite(), {{"name", "len"}, {"option", "pole_length"}, {"values", {"long"}}}));
  EXPECT_NE(m.find("axes.len.values: must be a list of numbers"), std::string::npos) << m;
  // the same axis name or option twice
  m = message(
      axis(TinyRobustSuite(), {{"name", "delay"}, {"option", "cart_mass"}, {"values", {1.0}}}));
  EXPECT_NE(m.find("axis 'delay' twice"), std::string::npos) << m;
  m = message(axis(TinyRobustSuite(),
                   {{"name", "delay2"}, {"option", "action_delay_steps"}, {"values", {1}}}));
  EXPECT_NE(m.find("swept by two axes"), std::string::npos) << m;
  // budget index, unknown field, empty axes
  json doc = TinyRobustSuite();
  doc["tasks"][0]["robustness"]["budget_index"] = 1;
  m = message(doc);
  EXPECT_NE(m.find("robustness.budget_index: the task has 1 budgets"), std::string::npos) << m;
  doc = TinyRobustSuite();
  doc["tasks"][0]["robustness"]["steps"] = 21;
  EXPECT_NE(message(doc).find("robustness.steps: unknown field"), std::string::npos);
  doc = TinyRobustSuite();
  doc["tasks"][0]["robustness"]["axes"] = json::array();
  EXPECT_NE(message(doc).find("robustness.axes: give a list"), std::string::npos);
}

TEST(MlpEnsembleTest, TheFoldedNetIsTheMembersAverage) {
  std::vector<Mlp> members;
  for (int k = 0; k < 3; ++k) {
    Mlp m({2, 4, 3, 1}, {Activation::kTansig, Activation::kTansig, Activation::kPurelin});
    m.InitializeNguyenWidrow(11 + k);
    Scaling in;
    in.kind = ScalingKind::kMapMinMax;
    in.offset = Eigen::Vector2d(0.3 * k, -1.0);
    in.scale = Eigen::Vector2d(0.5 + k, 2.0);
    m.set_input_scaling(in);
    Scaling out;
    out.kind = ScalingKind::kMapMinMax;
    out.offset = Eigen::VectorXd::Constant(1, 0.1 * k);
    out.scale = Eigen::VectorXd::Constant(1, 0.25 * (k + 1));
    m.set_output_scaling(out);
    members.push_back(m);
  }
  const Mlp ensemble = AverageEnsemble(members);
  EXPECT_EQ(ensemble.layer_sizes(), (std::vector<int>{2, 12, 9, 1}));
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(-2.0, 3.5), Eigen::Vector2d(5.0, -0.7)}) {
    double mean = 0;
    for (const Mlp& m : members) mean += m.Predict(x)[0] / 3;
    EXPECT_NEAR(ensemble.Predict(x)[0], mean, 1e-12);
  }
  members[1] = Mlp({2, 5, 1}, {Activation::kTansig, Activation::kPurelin});
  EXPECT_THROW(AverageEnsemble(members), Error);
}

}  // namespace
}  // namespace demogym
