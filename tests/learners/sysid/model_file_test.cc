#include "learners/sysid/model_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "core/status.h"
#include "learners/sysid/validation.h"
#include "tests/learners/sysid/test_systems.h"

namespace demogym {
namespace sysid {
namespace {

TEST(ModelFileTest, RoundTripKeepsPredictions) {
  const IoSequence est = testing::Armax(300, 1, 0.5, 0.2), val = testing::Armax(100, 2, 0.5, 0.2);
  for (const char* name : {"nnarx", "nnarmax", "nnoe", "lnu", "qnu", "elman"}) {
    SysidOptions o;
    o.type = ParseModelName(name);
    o.orders = ModelOrders{2, 2, 1, o.type.structure == Structure::kArmax ? 1 : 0};
    o.hidden = {3};
    o.epochs = 5;
    SysidModel m = FitModel({est}, o);
    m.input_names = {"force"};
    m.output_names = {"theta"};
    const std::string path = "/tmp/demogym_sysid_model_" + std::to_string(getpid()) + ".json";
    SaveModel(path, m, {{"dataset", "x"}});
    nlohmann::json training;
    const SysidModel back = LoadModel(path, &training);
    std::remove(path.c_str());
    EXPECT_EQ(training["dataset"], "x");
    EXPECT_EQ(ModelName(back.type()), name);
    EXPECT_EQ(back.output_names, m.output_names);
    EXPECT_EQ(PredictKStep(back, val, 3), PredictKStep(m, val, 3)) << name;
  }
}

TEST(ModelFileTest, MalformedFilesNameTheField) {
  EXPECT_THROW(LoadModel("/nonexistent/model.json"), Error);
  SysidModel m(ParseModelName("lnu"), ModelOrders{1, 1, 1, 0}, 1, 1, {});
  nlohmann::json j = ModelToJson(m);
  j["networks"][0]["weights"] = {1.0};
  try {
    ModelFromJson(j, "m.json");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("m.json"), std::string::npos) << e.what();
  }
  j = ModelToJson(m);
  j.erase("orders");
  try {
    ModelFromJson(j, "m.json");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'orders' is missing"), std::string::npos) << e.what();
  }
  j = ModelToJson(m);
  j["format"] = "demogym-mlp-policy";
  EXPECT_THROW(ModelFromJson(j), Error);
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
