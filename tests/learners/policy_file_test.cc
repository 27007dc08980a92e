#include "learners/policy_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class PolicyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demogym_policy_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  static Policy MakePolicy() {
    Rng rng(17);
    Mlp net({4, 5, 1}, {Activation::kTansig, Activation::kPurelin});
    Eigen::MatrixXd x = Eigen::MatrixXd::NullaryExpr(4, 200, [&] { return 3 * rng.Normal(); });
    Eigen::MatrixXd t = Eigen::MatrixXd::NullaryExpr(1, 200, [&] { return 20 * rng.Normal(); });
    net.set_input_scaling(FitScaling(ScalingKind::kMapMinMax, x));
    net.set_output_scaling(FitScaling(ScalingKind::kZScore, t));
    Eigen::VectorXd w =
        Eigen::VectorXd::NullaryExpr(net.num_weights(), [&] { return rng.Normal(); });
    // values whose decimal forms are awkward
    w[0] = 1.0 / 3.0;
    w[1] = std::numeric_limits<double>::denorm_min();
    w[2] = -0.0;
    w[3] = 1e-300;
    w[4] = std::nextafter(1.0, 2.0);
    w[5] = 123456789.123456789;
    net.set_weights(w);
    Policy p(net);
    p.env_id = "CartPoleSwingUp-v0";
    p.observation_layout = {"theta", "thetadot", "x", "xdot"};
    p.action_layout = {"force"};
    p.training = {{"algorithm", "trainlm"}, {"epochs", 500}, {"goal", 0.1}};
    return p;
  }

  // Writes `j` to a file and expects LoadPolicy to fail with InvalidArgument
  // naming `field`.
  void ExpectBadField(const json& j, const std::string& field) {
    const std::string path = Path("bad.json");
    std::ofstream(path) << j.dump();
    try {
      LoadPolicy(path);
      ADD_FAILURE() << "no exception for bad " << field;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }

  fs::path dir_;
};

json ReadJsonFileForTest(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

TEST_F(PolicyFileTest, RoundTripIsBitExact) {
  const Policy p = MakePolicy();
  const std::string path = Path("policy.json");
  SavePolicy(path, p);
  const Policy q = LoadPolicy(path);
  EXPECT_EQ(q.env_id, p.env_id);
  EXPECT_EQ(q.observation_layout, p.observation_layout);
  EXPECT_EQ(q.action_layout, p.action_layout);
  EXPECT_EQ(q.training, p.training);
  EXPECT_EQ(q.net.layer_sizes(), p.net.layer_sizes());
  EXPECT_EQ(q.net.activations(), p.net.activations());
  ASSERT_EQ(q.net.num_weights(), p.net.num_weights());
  for (int i = 0; i < p.net.num_weights(); ++i) {
    EXPECT_TRUE(SameBits(q.net.weights()[i], p.net.weights()[i])) << "weight " << i;
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(SameBits(q.net.input_scaling().offset[i], p.net.input_scaling().offset[i]));
    EXPECT_TRUE(SameBits(q.net.input_scaling().scale[i], p.net.input_scaling().scale[i]));
  }
  EXPECT_EQ(q.net.input_scaling().kind, ScalingKind::kMapMinMax);
  EXPECT_EQ(q.net.output_scaling().kind, ScalingKind::kZScore);
  EXPECT_TRUE(SameBits(q.net.output_scaling().scale[0], p.net.output_scaling().scale[0]));
  // identical outputs on random inputs
  Rng rng(99);
  for (int n = 0; n < 200; ++n) {
    const Eigen::VectorXd x = Eigen::VectorXd::NullaryExpr(4, [&] { return 5 * rng.Normal(); });
    EXPECT_TRUE(SameBits(q.net.Predict(x)[0], p.net.Predict(x)[0]));
  }
  // no temp file is left behind
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  // saving again replaces the file
  SavePolicy(path, q);
  EXPECT_EQ(LoadPolicy(path).net.weights(), p.net.weights());
}

TEST_F(PolicyFileTest, DocumentHasTheSpecFields) {
  const json j = PolicyToJson(MakePolicy());
  EXPECT_EQ(j["format"], "demogym-mlp-policy");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["layer_sizes"], json({4, 5, 1}));
  EXPECT_EQ(j["activations"], json({"tansig", "purelin"}));
  EXPECT_EQ(j["weights"].size(), 31u);
  EXPECT_EQ(j["input_scaling"]["kind"], "mapminmax");
  EXPECT_EQ(j["input_scaling"]["offset"].size(), 4u);
  EXPECT_EQ(j["output_scaling"]["kind"], "zscore");
  EXPECT_TRUE(j["training"].is_object());
}

TEST_F(PolicyFileTest, MissingFileIsNotFound) {
  try {
    LoadPolicy(Path("nope.json"));
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound) << e.what();
  }
}

TEST_F(PolicyFileTest, BadFilesAreInvalidArgument) {
  const std::string path = Path("broken.json");
  std::ofstream(path) << "{\"format\": \"demogym-mlp-policy\", ";
  try {
    LoadPolicy(path);
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
  }
  const json good = PolicyToJson(MakePolicy());
  for (const char* field :
       {"format", "version", "env_id", "observation_layout", "action_layout", "layer_sizes",
        "activations", "weights", "input_scaling", "output_scaling"}) {
    json j = good;
    j.erase(field);
    ExpectBadField(j, field);
  }
  json j = good;
  j["format"] = "something-else";
  ExpectBadField(j, "format");
  j = good;
  j["version"] = 3;  // 1 and 2 (history, learners/features.h) are read
  ExpectBadField(j, "version");
  j = good;
  j["weights"].erase(0);
  ExpectBadField(j, "weights");
  j = good;
  j["weights"][3] = nullptr;  // how a NaN would appear
  ExpectBadField(j, "weights");
  j = good;
  j["weights"][3] = "1.0";
  ExpectBadField(j, "weights");
  j = good;
  j["layer_sizes"] = {4, 0, 1};
  ExpectBadField(j, "layer_sizes");
  j = good;
  j["activations"] = {"tansig", "relu"};
  ExpectBadField(j, "activations");
  j = good;
  j["activations"] = {"tansig"};
  ExpectBadField(j, "layer_sizes");
  j = good;
  j["observation_layout"] = {"theta"};
  ExpectBadField(j, "observation_layout");
  j = good;
  j["input_scaling"]["offset"] = {1.0};
  ExpectBadField(j, "input_scaling.offset");
  j = good;
  j["output_scaling"]["scale"] = {0.0};
  ExpectBadField(j, "output_scaling.scale");
  j = good;
  j["output_scaling"]["kind"] = "minmax";
  ExpectBadField(j, "output_scaling.kind");
  j = good;
  j["training"] = 3;
  ExpectBadField(j, "training");
  ExpectBadField(json::array(), "object");
}

TEST_F(PolicyFileTest, SaveRejectsBadPolicyAndPath) {
  Policy p = MakePolicy();
  try {
    SavePolicy(Path("no/such/dir/policy.json"), p);
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
    EXPECT_NE(std::string(e.what()).find("no/such/dir"), std::string::npos) << e.what();
  }
  p.action_layout.push_back("torque");
  EXPECT_THROW(SavePolicy(Path("p.json"), p), Error);
  p = MakePolicy();
  p.env_id.clear();
  EXPECT_THROW(SavePolicy(Path("p.json"), p), Error);
  EXPECT_FALSE(fs::exists(Path("p.json")));
}

TEST_F(PolicyFileTest, ObservationOptionsRoundTrip) {
  Policy p = MakePolicy();
  p.observation_options = {{"angle_wrap", std::string("pi")},
                           {"observe_deflection", true},
                           {"encoder_cpr", 2000.0},
                           {"a_list", std::vector<double>{1.5, -2}}};
  const std::string path = Path("with_record.json");
  SavePolicy(path, p);
  const json j = ReadJsonFileForTest(path);
  EXPECT_EQ(j["observation_options"], json({{"angle_wrap", "pi"},
                                            {"observe_deflection", true},
                                            {"encoder_cpr", 2000.0},
                                            {"a_list", {1.5, -2.0}}}));
  const Policy q = LoadPolicy(path);
  EXPECT_EQ(q.observation_options, p.observation_options);
  // saving the loaded policy writes the same document
  const std::string again = Path("again.json");
  SavePolicy(again, q);
  EXPECT_EQ(ReadJsonFileForTest(again), j);
}

TEST_F(PolicyFileTest, NoRecordWritesNoFieldAndReadsEmpty) {
  const Policy p = MakePolicy();  // no observation_options
  const json j = PolicyToJson(p);
  EXPECT_FALSE(j.contains("observation_options"));
  const std::string path = Path("no_record.json");
  SavePolicy(path, p);
  EXPECT_TRUE(LoadPolicy(path).observation_options.empty());
}

TEST_F(PolicyFileTest, OldFormatFileLoadsWithoutRecord) {
  // a policy file as builds before the record wrote it (written by hand here)
  const json old = {{"format", "demogym-mlp-policy"},      {"version", 1},
                    {"env_id", "CartPoleSwingUp-v0"},      {"observation_layout", {"theta"}},
                    {"action_layout", {"force"}},          {"layer_sizes", {1, 1}},
                    {"activations", {"purelin"}},          {"weights", {2.0, 0.5}},
                    {"input_scaling", {{"kind", "none"}}}, {"output_scaling", {{"kind", "none"}}},
                    {"training", json::object()}};
  const std::string path = Path("old.json");
  std::ofstream(path) << old.dump(2);
  const Policy q = LoadPolicy(path);
  EXPECT_TRUE(q.observation_options.empty());
  EXPECT_DOUBLE_EQ(q.net.Predict(Eigen::VectorXd::Constant(1, 3.0))[0], 6.5);
  // and it changes no options
  const Options given = {{"angle_wrap", std::string("two_pi")}, {"sensor_noise_deg", 1.0}};
  EXPECT_EQ(WithObservationConvention(q.observation_options, given, "policy file"), given);
}

TEST_F(PolicyFileTest, BadObservationOptionsAreNamed) {
  json j = PolicyToJson(MakePolicy());
  j["observation_options"] = {{"angle_wrap", {{"nested", 1}}}};
  ExpectBadField(j, "observation_options");
  j["observation_options"] = "pi";
  ExpectBadField(j, "observation_options");
}

TEST(ObservationConventionTest, RecordIsAppliedAndConflictsNamed) {
  const Options recorded = {{"angle_wrap", std::string("pi")}};
  // missing: added; the same value: kept; other options untouched
  Options applied = WithObservationConvention(recorded, {{"sensor_noise_deg", 1.0}}, "p");
  EXPECT_EQ(applied, (Options{{"angle_wrap", std::string("pi")}, {"sensor_noise_deg", 1.0}}));
  applied = WithObservationConvention(recorded, {{"angle_wrap", std::string("pi")}}, "p");
  EXPECT_EQ(applied, recorded);
  // another value: refused, naming both values and the source
  try {
    WithObservationConvention(recorded, {{"angle_wrap", std::string("two_pi")}},
                              "policy file 'x.json'");
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(m.find("policy file 'x.json'"), std::string::npos) << m;
    EXPECT_NE(m.find("angle_wrap = \"pi\""), std::string::npos) << m;
    EXPECT_NE(m.find("angle_wrap = \"two_pi\""), std::string::npos) << m;
  }
  // a flag against a number is another value too
  EXPECT_THROW(
      WithObservationConvention({{"observe_deflection", true}}, {{"observe_deflection", 1.0}}, "p"),
      Error);
}

}  // namespace
}  // namespace demogym
