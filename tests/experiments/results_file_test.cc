// results.json's writer: the same document back, plain arrays on one line.
#include "experiments/results_file.h"

#include <gtest/gtest.h>

#include <limits>

namespace demogym {
namespace {

using nlohmann::json;

TEST(ResultsFileTest, FormatsTheSameDocumentWithPlainArraysOnOneLine) {
  const json doc = {{"kind", "imitation"},
                    {"row", {{"grid36", "36/36"}, {"hidden", {5}}}},
                    {"empty", json::object()},
                    {"none", json::array()},
                    {"trajectory", {{"states", {{0.5, 1.0}, {2.0, -3.25}}}}},
                    {"mixed", {1, {{"a", 2}}}}};
  const std::string text = FormatResults(doc);
  EXPECT_EQ(json::parse(text), doc);
  EXPECT_NE(text.find("\n   [0.5,1.0],\n   [2.0,-3.25]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\"hidden\": [5]"), std::string::npos) << text;
  EXPECT_NE(text.find("\"empty\": {}"), std::string::npos) << text;
  EXPECT_NE(text.find("\"none\": []"), std::string::npos) << text;
  EXPECT_EQ(text.substr(0, 2), "{\n");
}

TEST(ResultsFileTest, RowsAreRoundedToSevenDigits) {
  const double m[] = {0.123456789, -1e-9 / 3, 6283.18530718, 2.0, 1e300, 0.0};
  const json rows = RoundedRows(m, 2, 3);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].dump(), "[0.1234568,-3.333333e-10,6283.185]");
  EXPECT_EQ(rows[1].dump(), "[2.0,1e+300,0.0]");
}

TEST(ResultsFileTest, NonFiniteNumbersAreNull) {
  Eigen::VectorXd v(3);
  v << 1.5, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(FiniteOrNull(v).dump(), "[1.5,null,null]");
}

TEST(ResultsFileTest, OptionsOfEveryType) {
  const Options options = {{"noise", 0.5},
                           {"mode", std::string("mixed")},
                           {"std", std::vector<double>{1, 2}},
                           {"on", true}};
  EXPECT_EQ(OptionsToJson(options),
            json({{"noise", 0.5}, {"mode", "mixed"}, {"std", {1.0, 2.0}}, {"on", true}}));
}

}  // namespace
}  // namespace demogym
