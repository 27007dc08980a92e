#include "learners/linear_start.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "core/status.h"

namespace demogym {
namespace {

// Samples of y = A x + c + noise, x ~ U(-1, 1)^5, two outputs.
struct LinearData {
  Eigen::MatrixXd x, y, a;
  Eigen::VectorXd c;
};

LinearData Draw(int n, double noise) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, noise);
  LinearData d;
  d.a = Eigen::MatrixXd(2, 5);
  d.a << 0.3, -0.2, 0.05, 0.4, 0.0, -0.1, 0.25, 0.3, -0.05, 0.15;
  d.c = Eigen::Vector2d(0.1, -0.2);
  d.x = Eigen::MatrixXd(5, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 5; ++i) d.x(i, j) = u(rng);
  d.y = (d.a * d.x).colwise() + d.c;
  for (int j = 0; j < n; ++j)
    for (int k = 0; k < 2; ++k) d.y(k, j) += g(rng);
  return d;
}

TEST(LinearStartTest, TheNetStartsAtTheLeastSquaresLinearFit) {
  const LinearData d = Draw(400, 0.05);
  Mlp net({5, 6, 2}, {Activation::kTansig, Activation::kPurelin});
  net.InitializeNguyenWidrow(3);
  StartAtLinearFit(d.x, d.y, &net);

  // the reference fit, by QR on [x; 1]ᵀ
  Eigen::MatrixXd xt(400, 6);
  xt.leftCols(5) = d.x.transpose();
  xt.col(5).setOnes();
  const Eigen::MatrixXd theta = xt.colPivHouseholderQr().solve(d.y.transpose());
  Eigen::MatrixXd z(400, 2);
  z.noalias() = xt * theta;
  Eigen::MatrixXd out;
  net.Forward(d.x, &out);
  const double peak = z.cwiseAbs().maxCoeff();
  // tanh(ε z)/ε with |ε z| <= 0.1 stays within 0.34 % of z
  EXPECT_LT((out.transpose() - z).cwiseAbs().maxCoeff(), 0.0034 * peak);
  EXPECT_GT((out.transpose() - z).cwiseAbs().maxCoeff(), 1e-6 * peak);  // it is a tanh, not z
  // and the fit is the least-squares one: it recovers A within the noise
  EXPECT_LT((theta.topRows(5).transpose() - d.a).cwiseAbs().maxCoeff(), 0.02);

  // units beyond the outputs contribute nothing yet
  const Eigen::VectorXd& w = net.weights();
  const int w2 = net.weight_offset(2);
  for (int j = 2; j < 6; ++j) {
    EXPECT_EQ(w[w2 + 0 + j * 2], 0.0);
    EXPECT_EQ(w[w2 + 1 + j * 2], 0.0);
  }
}

TEST(LinearStartTest, RefusesNetsItCannotStart) {
  const LinearData d = Draw(50, 0.0);
  Mlp two_layers({5, 4, 3, 2}, {Activation::kTansig, Activation::kTansig, Activation::kPurelin});
  EXPECT_THROW(StartAtLinearFit(d.x, d.y, &two_layers), Error);
  Mlp narrow({5, 1, 2}, {Activation::kTansig, Activation::kPurelin});
  EXPECT_THROW(StartAtLinearFit(d.x, d.y, &narrow), Error);
  Mlp net({5, 2, 2}, {Activation::kTansig, Activation::kPurelin});
  EXPECT_THROW(StartAtLinearFit(d.x.topRows(4), d.y, &net), Error);
}

}  // namespace
}  // namespace demogym
