// DAgger (experiments/dagger.h): the beta schedules, and a short run against
// an in-process server that beats its round 0 and writes rounds.json with
// its schema and every round's files.
#include "experiments/dagger.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "core/status.h"
#include "envs/common/registry.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"
#include "tests/experiments/experiment_fixture.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(BetaScheduleTest, LinearExpAndConstant) {
  const BetaSchedule linear = ParseBetaSchedule("linear:3");
  EXPECT_DOUBLE_EQ(linear.Beta(0), 1.0);
  EXPECT_DOUBLE_EQ(linear.Beta(1), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(linear.Beta(3), 0.0);
  EXPECT_DOUBLE_EQ(linear.Beta(5), 0.0);
  const BetaSchedule exp = ParseBetaSchedule("exp:0.5");
  EXPECT_DOUBLE_EQ(exp.Beta(1), 0.5);
  EXPECT_DOUBLE_EQ(exp.Beta(3), 0.125);
  const BetaSchedule constant = ParseBetaSchedule("0.25");
  EXPECT_DOUBLE_EQ(constant.Beta(0), 1.0);  // round 0: the teacher alone
  EXPECT_DOUBLE_EQ(constant.Beta(1), 0.25);
  EXPECT_DOUBLE_EQ(constant.Beta(7), 0.25);
  EXPECT_EQ(constant.text, "0.25");
  EXPECT_DOUBLE_EQ(ParseBetaSchedule("0").Beta(2), 0.0);
  EXPECT_DOUBLE_EQ(ParseBetaSchedule("1").Beta(2), 1.0);
}

TEST(BetaScheduleTest, BadSchedulesNameTheTextAndTheForms) {
  for (const char* bad : {"1.5", "-0.1", "linear:0", "linear:-2", "linear:", "linear:x", "exp:1.5",
                          "exp:-1", "exp:", "cosine:3", "", "0.5x", "nan"}) {
    try {
      ParseBetaSchedule(bad);
      ADD_FAILURE() << "'" << bad << "' parsed";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << bad;
      const std::string message = e.what();
      EXPECT_NE(message.find(std::string("'") + bad + "'"), std::string::npos) << message;
      EXPECT_NE(message.find("linear:R0"), std::string::npos) << message;
    }
  }
}

class DaggerTest : public ExperimentFixture {
 protected:
  void SetUp() override {
    ExperimentFixture::SetUp();
    out_ =
        (fs::temp_directory_path() / ("demogym_dagger_test_" + std::to_string(getpid()))).string();
    fs::remove_all(out_);
  }
  void TearDown() override {
    ExperimentFixture::TearDown();
    fs::remove_all(out_);
  }

  // Teacher 1 on the cart-pole with half a second of demonstration: round 0
  // cannot balance (0/10 for seeds 0-5); two rounds of the pupil in the loop
  // at beta 0.5 reach 10/10 (seed 3; 5 of the 6 seeds improve).
  static DaggerSpec ShortSpec() {
    DaggerSpec s;
    s.env_id = "CartPoleSwingUp-v0";
    s.teacher = "bangbang-pd";
    s.env_options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
    s.init_episodes = 1;
    s.init_duration_s = 0.5;
    s.rounds = 2;
    s.episodes_per_round = 4;
    s.duration_s = 15;
    s.beta_schedule = "0.5";
    s.inputs = {"theta", "theta_dot"};
    s.epochs = 100;
    s.restarts = 1;
    s.validation_episodes = 10;
    s.grid36 = false;
    s.seed = 3;
    s.progress = false;
    return s;
  }

  std::string out_;
};

TEST_F(DaggerTest, ShortRunBeatsRoundZeroAndWritesEveryRound) {
  const DaggerResult d = RunDagger(client_.get(), ShortSpec(), out_);
  const json& rounds = d.rounds["rounds"];
  ASSERT_EQ(rounds.size(), 3u);
  const int round0 = rounds[0]["validation"]["successes"];
  EXPECT_EQ(round0, 0);
  EXPECT_GE(d.chosen_round, 1);
  EXPECT_GE(rounds[d.chosen_round]["validation"]["successes"].get<int>(), 8);
  EXPECT_EQ(d.policy->observation_layout, (std::vector<std::string>{"theta", "theta_dot"}));

  // rounds.json: the schema the picture reads
  std::ifstream file(fs::path(out_) / "rounds.json");
  const json doc = json::parse(file);
  EXPECT_EQ(doc, d.rounds);
  for (const char* key :
       {"kind", "env_id", "teacher", "beta_schedule", "inputs", "hidden", "target",
        "validation_protocol_first_seed", "rounds", "chosen_round", "chosen_by"}) {
    EXPECT_TRUE(doc.contains(key)) << key;
  }
  EXPECT_EQ(doc["kind"], "dagger");
  EXPECT_EQ(doc["chosen_by"], "validation");
  EXPECT_EQ(doc["target"], "teacher");
  EXPECT_EQ(doc["validation_protocol_first_seed"], kDaggerValidationSeed);
  int labelled = 0;
  for (const json& r : rounds) {
    for (const char* key : {"round", "beta", "episodes", "samples", "teacher_labelled_samples",
                            "train_mse", "validation", "seconds", "policy", "dataset"}) {
      EXPECT_TRUE(r.contains(key)) << key;
    }
    EXPECT_FALSE(r.contains("grid36"));  // grid36 = false
    EXPECT_EQ(r["validation"]["protocol"], "random:10,500000");
    EXPECT_EQ(r["validation"]["episodes"], 10);
    labelled += r["samples"].get<int>();
    EXPECT_EQ(r["teacher_labelled_samples"], labelled);
    // rounds >= 1 retrain from the previous round's weights
    const Policy policy = LoadPolicy((fs::path(out_) / r["policy"].get<std::string>()).string());
    EXPECT_EQ(policy.training["warm_start"], r["round"] != 0);
    const Dataset data = ReadDataset((fs::path(out_) / r["dataset"].get<std::string>()).string());
    EXPECT_EQ(data.total_steps(), r["samples"].get<int>());
    EXPECT_EQ(static_cast<int>(data.episodes.size()), r["episodes"].get<int>());
    // the pupil's rounds say who acted; round 0 is the teacher's alone
    EXPECT_EQ(data.episodes[0].acted_by.empty(), r["round"] == 0);
  }
  EXPECT_DOUBLE_EQ(rounds[1]["beta"].get<double>(), 0.5);
  EXPECT_TRUE(fs::exists(fs::path(out_) / "policy.json"));
}

TEST_F(DaggerTest, BadSpecsNameTheirField) {
  const auto field_of = [&](const DaggerSpec& s) -> std::string {
    try {
      CheckDaggerSpec(client_.get(), s);
    } catch (const Error& e) {
      const std::string message = e.what();
      return message.substr(0, message.find(':'));
    }
    return "";
  };
  DaggerSpec s = ShortSpec();
  EXPECT_EQ(field_of(s), "");
  s.rounds = 0;
  EXPECT_EQ(field_of(s), "rounds");
  s = ShortSpec();
  s.beta_schedule = "2";
  EXPECT_EQ(field_of(s), "beta_schedule");
  s = ShortSpec();
  s.teacher = "no-such-teacher";
  EXPECT_EQ(field_of(s), "teacher");
  s = ShortSpec();
  s.target = "applied";
  EXPECT_EQ(field_of(s), "target");
  s = ShortSpec();
  s.init_data_dir = out_ + "_missing";
  EXPECT_EQ(field_of(s), "init_data_dir");
}

}  // namespace
}  // namespace demogym
