#include "core/options.h"

#include <gtest/gtest.h>

#include "core/spaces.h"
#include "core/status.h"

namespace demogym {
namespace {

const std::vector<OptionSpec>& Specs() {
  static const std::vector<OptionSpec> specs = {
      {"gain", 2.0, "a number"},
      {"mode", std::string("a"), "a choice"},
      {"weights", std::vector<double>{}, "a list"},
      {"verbose", false, "a flag"},
  };
  return specs;
}

TEST(OptionReaderTest, DefaultsTypesAndErrors) {
  const Options given = {{"gain", 3.0}, {"weights", 1.5}};
  OptionReader reader("Test-v0", Specs(), given);
  EXPECT_EQ(reader.GetNumber("gain"), 3.0);
  EXPECT_EQ(reader.GetText("mode"), "a");
  EXPECT_EQ(reader.GetList("weights"), std::vector<double>{1.5});
  EXPECT_FALSE(reader.GetFlag("verbose"));
  EXPECT_TRUE(reader.IsSet("gain"));
  EXPECT_FALSE(reader.IsSet("mode"));
  EXPECT_THROW(reader.GetNumberIn("gain", 0, 1), Error);
  EXPECT_THROW(reader.GetChoice("mode", {"b", "c"}), Error);

  const Options unknown = {{"gian", 1.0}};
  try {
    OptionReader bad("Test-v0", Specs(), unknown);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("known options: gain, mode, weights, verbose"),
              std::string::npos);
  }
  const Options wrong_type = {{"verbose", 1.0}};
  EXPECT_THROW(OptionReader("Test-v0", Specs(), wrong_type), Error);
  const Options nan = {{"gain", std::nan("")}};
  EXPECT_THROW(OptionReader("Test-v0", Specs(), nan), Error);
}

TEST(BoxSpaceTest, ClipContainsAndMinariJson) {
  BoxSpace box;
  box.low = Eigen::Vector2d(-1, -INFINITY);
  box.high = Eigen::Vector2d(1, INFINITY);
  Eigen::VectorXd x = Eigen::Vector2d(3, 5);
  EXPECT_FALSE(box.Contains(x));
  EXPECT_TRUE(box.Clip(x));
  EXPECT_EQ(x, Eigen::Vector2d(1, 5));
  EXPECT_TRUE(box.Contains(x));
  EXPECT_EQ(box.ToMinariJson(),
            "{\"type\": \"Box\", \"dtype\": \"float64\", \"shape\": [2], \"low\": [-1, \"-inf\"], "
            "\"high\": [1, \"inf\"]}");
}

}  // namespace
}  // namespace demogym
