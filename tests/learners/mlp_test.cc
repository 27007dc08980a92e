#include "learners/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

Eigen::MatrixXd RandomMatrix(int rows, int cols, Rng* rng, double std = 1.0) {
  return Eigen::MatrixXd::NullaryExpr(rows, cols, [&] { return std * rng->Normal(); });
}

// Expects `fn` to throw an Error with code kInvalidArgument.
template <typename Fn>
void ExpectInvalid(const Fn& fn) {
  try {
    fn();
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
  }
}

TEST(MlpTest, ActivationsMatchMatlab) {
  Mlp tan({1, 1}, {Activation::kTansig});
  Mlp log({1, 1}, {Activation::kLogsig});
  Mlp lin({1, 1}, {Activation::kPurelin});
  for (Mlp* net : {&tan, &log, &lin}) net->set_weights(Eigen::Vector2d(1.0, 0.0));
  for (double n : {-30.0, -2.0, -1e-9, 0.0, 0.5, 3.0, 800.0}) {
    Eigen::MatrixXd x(1, 1), y;
    x << n;
    tan.Forward(x, &y);
    EXPECT_NEAR(y(0, 0), std::tanh(n), 1e-15);
    log.Forward(x, &y);
    EXPECT_NEAR(y(0, 0), 1.0 / (1.0 + std::exp(-n)), 1e-15);
    lin.Forward(x, &y);
    EXPECT_EQ(y(0, 0), n);
  }
  EXPECT_EQ(ParseActivation("logsig"), Activation::kLogsig);
  EXPECT_STREQ(ActivationName(Activation::kTansig), "tansig");
  ExpectInvalid([] { ParseActivation("relu"); });
}

TEST(MlpTest, WeightLayoutIsColumnMajorWThenB) {
  // 2-2-1: W1 = [1 2; 3 4], b1 = [5; 6], W2 = [7 8], b2 = 9
  Mlp net({2, 2, 1}, {Activation::kPurelin, Activation::kPurelin});
  ASSERT_EQ(net.num_weights(), 9);
  Eigen::VectorXd w(9);
  w << 1, 3, 2, 4, 5, 6, 7, 8, 9;
  net.set_weights(w);
  EXPECT_EQ(net.weight_offset(1), 0);
  EXPECT_EQ(net.weight_offset(2), 6);
  Eigen::MatrixXd x(2, 1), y;
  x << 0.5, -1.0;
  net.Forward(x, &y);
  Eigen::Matrix2d w1;
  w1 << 1, 2, 3, 4;
  const Eigen::Vector2d a1 = w1 * x.col(0) + Eigen::Vector2d(5, 6);
  EXPECT_DOUBLE_EQ(y(0, 0), 7 * a1[0] + 8 * a1[1] + 9);
}

TEST(MlpTest, ForwardIsBatched) {
  Rng rng(3);
  Mlp net({3, 6, 4, 2}, {Activation::kTansig, Activation::kLogsig, Activation::kPurelin});
  net.InitializeNguyenWidrow(11);
  const Eigen::MatrixXd x = RandomMatrix(3, 50, &rng);
  Eigen::MatrixXd y, yi;
  net.Forward(x, &y);
  ASSERT_EQ(y.rows(), 2);
  ASSERT_EQ(y.cols(), 50);
  for (int n = 0; n < 50; ++n) {
    net.Forward(x.col(n), &yi);
    EXPECT_NEAR((yi - y.col(n)).norm(), 0.0, 1e-14);
  }
}

// Central differences: J_fd(:, i) = (y(w + h e_i) − y(w − h e_i))/(2h).
Eigen::MatrixXd FiniteDifferenceJacobian(Mlp net, const Eigen::MatrixXd& x) {
  const Eigen::VectorXd w0 = net.weights();
  const int n_out = net.num_outputs();
  Eigen::MatrixXd jfd(x.cols() * n_out, net.num_weights());
  Eigen::MatrixXd yp, ym;
  for (int i = 0; i < net.num_weights(); ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(w0[i]));
    Eigen::VectorXd w = w0;
    w[i] = w0[i] + h;
    net.set_weights(w);
    net.Forward(x, &yp);
    w[i] = w0[i] - h;
    net.set_weights(w);
    net.Forward(x, &ym);
    const Eigen::MatrixXd d = (yp - ym) / (2 * h);
    // rows n·n_out + k: the column-major flattening of d (n_out x N)
    jfd.col(i) = Eigen::Map<const Eigen::VectorXd>(d.data(), d.size());
  }
  return jfd;
}

TEST(MlpTest, JacobianMatchesFiniteDifferences) {
  const std::vector<Activation> all = {Activation::kTansig, Activation::kLogsig,
                                       Activation::kPurelin};
  Rng rng(42);
  for (int hidden_layers = 1; hidden_layers <= 3; ++hidden_layers) {
    for (Activation hidden : all) {
      for (Activation output : all) {
        std::vector<int> sizes = {3};
        std::vector<Activation> acts;
        for (int h = 0; h < hidden_layers; ++h) {
          sizes.push_back(5 - h);
          acts.push_back(hidden);
        }
        sizes.push_back(2);
        acts.push_back(output);
        Mlp net(sizes, acts);
        net.set_weights(RandomMatrix(net.num_weights(), 1, &rng, 0.8));
        const Eigen::MatrixXd x = RandomMatrix(3, 7, &rng);
        Eigen::MatrixXd j, y, y_forward;
        net.Jacobian(x, &j, &y);
        net.Forward(x, &y_forward);
        EXPECT_LT((y - y_forward).cwiseAbs().maxCoeff(), 1e-14);
        const Eigen::MatrixXd jfd = FiniteDifferenceJacobian(net, x);
        ASSERT_EQ(j.rows(), jfd.rows());
        ASSERT_EQ(j.cols(), jfd.cols());
        const double rel = (j - jfd).cwiseAbs().maxCoeff() / j.cwiseAbs().maxCoeff();
        EXPECT_LE(rel, 1e-6) << "hidden layers " << hidden_layers << ", " << ActivationName(hidden)
                             << "/" << ActivationName(output);
      }
    }
  }
}

TEST(MlpTest, BadSizesAreInvalidArgument) {
  ExpectInvalid([] { Mlp({4, 0, 1}, {Activation::kTansig, Activation::kPurelin}); });
  ExpectInvalid([] { Mlp({}, {}); });
  ExpectInvalid([] { Mlp({4}, {}); });
  ExpectInvalid([] { Mlp({0, 3, 1}, {Activation::kTansig, Activation::kPurelin}); });
  ExpectInvalid([] { Mlp({4, 5, 1}, {Activation::kTansig}); });
  ExpectInvalid([] {
    Mlp({4, 5, 1}, {Activation::kTansig, Activation::kPurelin, Activation::kPurelin});
  });
  try {
    Mlp({4, 0, 1}, {Activation::kTansig, Activation::kPurelin});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("hidden"), std::string::npos) << e.what();
  }
  Mlp net({2, 3, 1}, {Activation::kTansig, Activation::kPurelin});
  ExpectInvalid([&] { net.set_weights(Eigen::VectorXd::Zero(net.num_weights() - 1)); });
  Eigen::VectorXd w = Eigen::VectorXd::Zero(net.num_weights());
  w[2] = NAN;
  ExpectInvalid([&] { net.set_weights(w); });
  ExpectInvalid([&] { net.Predict(Eigen::Vector3d(1, 2, 3)); });
  ExpectInvalid([&] { net.set_input_scaling(Scaling::Identity(3)); });
}

TEST(MlpTest, MapMinMaxScaling) {
  Eigen::MatrixXd x(3, 4);
  x << 0, 10, 5, 2,    //
      -3, -1, -2, -3,  //
      7, 7, 7, 7;      // constant row
  const Scaling s = FitScaling(ScalingKind::kMapMinMax, x);
  EXPECT_EQ(s.kind, ScalingKind::kMapMinMax);
  const Eigen::MatrixXd y = s.Apply(x);
  EXPECT_DOUBLE_EQ(y(0, 0), -1.0);
  EXPECT_DOUBLE_EQ(y(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(y(0, 2), 0.0);
  EXPECT_DOUBLE_EQ(y(0, 3), 2.0 * 2.0 / 10.0 - 1.0);
  EXPECT_DOUBLE_EQ(y(1, 0), -1.0);
  EXPECT_DOUBLE_EQ(y(1, 1), 1.0);
  // a constant row passes through unchanged
  EXPECT_EQ(y.row(2), x.row(2));
  EXPECT_LT((s.Invert(y) - x).cwiseAbs().maxCoeff(), 1e-14);
  // a row whose gain would exceed 1e14 counts as constant, as in MATLAB
  Eigen::MatrixXd near(1, 3);
  near << 1.0, std::nextafter(1.0, 2.0), 1.0;
  const Scaling sn = FitScaling(ScalingKind::kMapMinMax, near);
  EXPECT_EQ(sn.offset[0], 0.0);
  EXPECT_EQ(sn.scale[0], 1.0);
}

TEST(MlpTest, ZScoreScaling) {
  Rng rng(5);
  Eigen::MatrixXd x = RandomMatrix(2, 200, &rng, 3.0);
  x.row(0).array() += 4.0;
  x.row(1).setConstant(-2.5);
  const Scaling s = FitScaling(ScalingKind::kZScore, x);
  const Eigen::MatrixXd y = s.Apply(x);
  EXPECT_NEAR(y.row(0).mean(), 0.0, 1e-13);
  const double var = y.row(0).array().square().sum() / (y.cols() - 1);  // N − 1 as MATLAB std
  EXPECT_NEAR(var, 1.0, 1e-13);
  EXPECT_EQ(y.row(1), x.row(1));
  EXPECT_LT((s.Invert(y) - x).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_EQ(ParseScalingKind("zscore"), ScalingKind::kZScore);
  ExpectInvalid([] { ParseScalingKind("minmax"); });
}

TEST(MlpTest, FitScalingRejectsBadData) {
  ExpectInvalid([] { FitScaling(ScalingKind::kMapMinMax, Eigen::MatrixXd(2, 0)); });
  Eigen::MatrixXd x = Eigen::MatrixXd::Ones(2, 3);
  x(1, 2) = INFINITY;
  ExpectInvalid([&] { FitScaling(ScalingKind::kZScore, x); });
}

TEST(MlpTest, PredictAppliesScalings) {
  Rng rng(8);
  Mlp net({2, 4, 1}, {Activation::kTansig, Activation::kPurelin});
  const Eigen::MatrixXd x = RandomMatrix(2, 30, &rng, 10.0);
  const Eigen::MatrixXd t = RandomMatrix(1, 30, &rng, 50.0);
  net.set_input_scaling(FitScaling(ScalingKind::kMapMinMax, x));
  net.set_output_scaling(FitScaling(ScalingKind::kZScore, t));
  Eigen::MatrixXd y;
  net.Forward(net.input_scaling().Apply(x), &y);
  const Eigen::MatrixXd expected = net.output_scaling().Invert(y);
  const Eigen::MatrixXd batch = net.PredictBatch(x);
  for (int n = 0; n < 30; ++n) {
    const Eigen::VectorXd p = net.Predict(x.col(n));
    EXPECT_NEAR(p[0], batch(0, n), 1e-12);
    EXPECT_NEAR(p[0], expected(0, n), 1e-12);
  }
}

TEST(MlpTest, NguyenWidrowIsSeededAndScaled) {
  Mlp a({4, 5, 1}, {Activation::kTansig, Activation::kPurelin});
  Mlp b = a;
  a.InitializeNguyenWidrow(7);
  b.InitializeNguyenWidrow(7);
  EXPECT_EQ(a.weights(), b.weights());
  b.InitializeNguyenWidrow(8);
  EXPECT_NE(a.weights(), b.weights());
  // tansig layer on inputs in [−1, 1]: ‖W row‖ = 0.7·s^{1/r}·2 (active range [−2, 2])
  Eigen::Map<const Eigen::MatrixXd> w1(a.weights().data(), 5, 4);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w1.row(i).norm(), 1.4 * std::pow(5.0, 0.25), 1e-12);
  // biases spread over linspace(−1, 1)·magnitude
  Eigen::Map<const Eigen::VectorXd> b1(a.weights().data() + 20, 5);
  EXPECT_NEAR(std::abs(b1[0]), 1.4 * std::pow(5.0, 0.25), 1e-12);
  EXPECT_NEAR(b1[2], 0.0, 1e-15);
  // purelin output layer: rands in [−1, 1]
  const Eigen::VectorXd w2 = a.weights().tail(6);
  EXPECT_LE(w2.cwiseAbs().maxCoeff(), 1.0);
  // a constant input range gets zero weights
  Eigen::MatrixXd range(4, 2);
  range << -1, 1, 0, 10, 3, 3, -5, 5;
  a.InitializeNguyenWidrow(7, range);
  Eigen::Map<const Eigen::MatrixXd> w1c(a.weights().data(), 5, 4);
  EXPECT_EQ(w1c.col(2).norm(), 0.0);
  // the range must be n_in x 2
  ExpectInvalid([&] { a.InitializeNguyenWidrow(1, Eigen::MatrixXd::Zero(3, 2)); });
}

}  // namespace
}  // namespace demogym
