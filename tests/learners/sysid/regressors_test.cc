#include "learners/sysid/regressors.h"

#include <gtest/gtest.h>

#include <string>

#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

IoSequence Ramp(int n, int m = 1, int p = 1) {
  IoSequence s;
  s.u.resize(m, n);
  s.y.resize(p, n);
  for (int t = 0; t < n; ++t) {
    for (int j = 0; j < m; ++j) s.u(j, t) = 100.0 * (j + 1) + t;
    for (int i = 0; i < p; ++i) s.y(i, t) = 1000.0 * (i + 1) + t;
  }
  return s;
}

std::string ErrorOf(const std::vector<IoSequence>& data, const ModelOrders& o, int skip) {
  try {
    ValidateSequences(data, o, skip);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

TEST(RegressorsTest, LayoutFollowsSeed002Eq4WithResidualsLast) {
  ModelOrders o{2, 3, 1, 1};
  const IoSequence s = Ramp(10, 2, 2);
  EXPECT_EQ(o.first_sample(), 3);
  EXPECT_EQ(o.regressor_size(2, 2), 2 * 2 + 2 * 3 + 1);
  Eigen::MatrixXd e = Eigen::MatrixXd::Constant(2, 10, 0.0);
  e(1, 4) = -7.0;
  Eigen::VectorXd phi(11);
  FillRegressor(o, s.u, s.y, e, 1, 5, phi);
  Eigen::VectorXd expected(11);
  // y_1(4), y_1(3), y_2(4), y_2(3), u_1(4..2), u_2(4..2), ε_2(4)
  expected << 1004, 1003, 2004, 2003, 104, 103, 102, 204, 203, 202, -7;
  EXPECT_EQ(phi, expected);
  EXPECT_EQ(o.output_index(1, 2), 3);
  EXPECT_EQ(o.input_index(2, 1, 0), 7);
  EXPECT_EQ(o.residual_index(2, 2, 1), 10);
}

TEST(RegressorsTest, DelayZeroUsesTheCurrentInput) {
  ModelOrders o{1, 2, 0, 0};
  EXPECT_EQ(o.first_sample(), 1);
  const IoSequence s = Ramp(5);
  Eigen::VectorXd phi(3);
  FillRegressor(o, s.u, s.y, s.y, 0, 1, phi);
  EXPECT_EQ(phi, Eigen::Vector3d(1000, 101, 100));
}

TEST(RegressorsTest, BuildStacksSequencesAndSkips) {
  ModelOrders o{2, 2, 1, 0};
  Eigen::MatrixXd phi, target;
  BuildRegressors(o, {Ramp(6), Ramp(8)}, 3, 0, nullptr, &phi, &target);
  // t ≥ max(t0 = 2, skip = 3): 3 + 5 columns
  ASSERT_EQ(phi.cols(), 8);
  EXPECT_EQ(phi.rows(), 4);
  EXPECT_EQ(target(0, 0), 1003);
  EXPECT_EQ(phi.col(0), Eigen::Vector4d(1002, 1001, 102, 101));
  EXPECT_EQ(target(0, 3), 1003);  // the second sequence starts again at t = 3
}

TEST(RegressorsTest, BadDataGiveClearErrors) {
  const ModelOrders o{4, 4, 1, 0};
  EXPECT_NE(ErrorOf({}, o, 0).find("no data"), std::string::npos);
  IoSequence empty;
  empty.u.resize(1, 0);
  empty.y.resize(1, 0);
  EXPECT_NE(ErrorOf({empty}, o, 0).find("empty"), std::string::npos);
  IoSequence mismatched = Ramp(20);
  mismatched.u.conservativeResize(1, 19);
  EXPECT_NE(ErrorOf({mismatched}, o, 0).find("19 input samples but 20 output"), std::string::npos);
  EXPECT_NE(ErrorOf({Ramp(4)}, o, 0).find("lags"), std::string::npos);
  EXPECT_NE(ErrorOf({Ramp(4)}, o, 0).find("need more than 4"), std::string::npos);
  EXPECT_NE(ErrorOf({Ramp(20)}, o, 20).find("skip = 20 leaves no sample"), std::string::npos);
  EXPECT_NE(ErrorOf({Ramp(20)}, ModelOrders{-1, 2, 1, 0}, 0).find(">= 0"), std::string::npos);
  EXPECT_NE(ErrorOf({Ramp(20)}, ModelOrders{0, 0, 1, 0}, 0).find("empty"), std::string::npos);
  IoSequence nan = Ramp(20);
  nan.y(0, 3) = std::nan("");
  EXPECT_NE(ErrorOf({nan}, o, 0).find("non-finite"), std::string::npos);
  EXPECT_NE(ErrorOf({Ramp(20), Ramp(20, 2)}, o, 0).find("expected 1 and 1"), std::string::npos);
  EXPECT_EQ(ErrorOf({Ramp(20)}, o, 19), "");
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
