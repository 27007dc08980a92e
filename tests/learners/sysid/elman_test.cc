#include "learners/sysid/elman.h"

#include <gtest/gtest.h>

#include <vector>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

// Regressors [y(t−1), u(t−1)] and targets of y(t) = 0.8 y(t−1) + 0.5 tanh(2u(t−1)).
void SimpleSequence(int n, uint64_t seed, Eigen::MatrixXd* phi, Eigen::VectorXd* target) {
  Rng rng(seed);
  double y = 0.0, u = 0.0;
  phi->resize(2, n);
  target->resize(n);
  for (int t = 0; t < n; ++t) {
    phi->col(t) << y, u;
    y = 0.8 * y + 0.5 * std::tanh(2.0 * u);
    (*target)(t) = y;
    u = rng.Uniform(-1.0, 1.0);
  }
}

// The BPTT gradient of `net` against central differences of perf.
void ExpectGradientMatchesFiniteDifferences(ElmanNetwork* net) {
  std::vector<Eigen::MatrixXd> phis(2);
  std::vector<Eigen::VectorXd> targets(2);
  SimpleSequence(30, 1, &phis[0], &targets[0]);
  SimpleSequence(20, 2, &phis[1], &targets[1]);
  const std::vector<int> first{3, 0};
  Eigen::VectorXd g;
  net->Gradient(phis, targets, first, &g);
  const Eigen::VectorXd w0 = net->weights();
  const double h = 1e-6;
  for (int k = 0; k < net->num_weights(); ++k) {
    Eigen::VectorXd w = w0;
    w(k) += h;
    net->set_weights(w);
    const double up = net->Gradient(phis, targets, first, nullptr);
    w(k) -= 2 * h;
    net->set_weights(w);
    const double down = net->Gradient(phis, targets, first, nullptr);
    EXPECT_NEAR(g(k), (up - down) / (2 * h), 1e-7) << "weight " << k;
  }
  net->set_weights(w0);
}

TEST(ElmanTest, BpttGradientMatchesFiniteDifferences) {
  ElmanNetwork net(2, 3);
  net.Initialize(7);
  EXPECT_EQ(net.num_weights(), 3 * 2 + 3 * 3 + 3 + 3 + 1);
  ExpectGradientMatchesFiniteDifferences(&net);
}

// seed 002's [2 2 1] ENN: context on hidden layer 1, a second tansig layer.
TEST(ElmanTest, TwoHiddenLayersGradientMatchesFiniteDifferences) {
  ElmanNetwork net(2, std::vector<int>{3, 2});
  net.Initialize(7);
  EXPECT_EQ(net.hidden(), 3);  // the state is hidden layer 1
  EXPECT_EQ(net.num_weights(), 3 * 2 + 3 * 3 + 3 + 2 * 3 + 2 + 2 + 1);
  ExpectGradientMatchesFiniteDifferences(&net);
  // Step agrees with the forward pass of Gradient: perf of a one-sample sequence
  const Eigen::Vector2d phi(0.3, -0.7);
  Eigen::VectorXd h;
  const double y = net.Step(phi, Eigen::VectorXd::Zero(3), &h);
  const double perf = net.Gradient({phi}, {Eigen::VectorXd::Constant(1, y + 0.5)}, {0}, nullptr);
  EXPECT_NEAR(perf, 0.25, 1e-12);
  EXPECT_THROW(ElmanNetwork(2, std::vector<int>{2, 2, 2}), Error);
  EXPECT_THROW(ElmanNetwork(2, std::vector<int>{}), Error);
}

TEST(ElmanTest, TraingdxReducesTheMse) {
  std::vector<Eigen::MatrixXd> phis(1);
  std::vector<Eigen::VectorXd> targets(1);
  SimpleSequence(300, 5, &phis[0], &targets[0]);
  ElmanNetwork net(2, 5);
  net.Initialize(0);
  GdxOptions o;
  o.epochs = 500;
  const GdxResult r = TrainElmanGdx(&net, phis, targets, {0}, o);
  EXPECT_EQ(r.stop_reason, "epochs");
  EXPECT_EQ(r.epochs, 500);
  ASSERT_EQ(r.mse.size(), 501u);
  // measured: 0.154 → 0.0037
  EXPECT_LT(r.mse_final, 0.1 * r.mse.front()) << r.mse.front() << " -> " << r.mse_final;
  // accepted steps never raise perf by more than max_perf_inc
  for (size_t e = 1; e < r.mse.size(); ++e) EXPECT_LE(r.mse[e], 1.04 * r.mse[e - 1] + 1e-15);
  GdxOptions bad = o;
  bad.lr_dec = 1.5;
  EXPECT_THROW(TrainElmanGdx(&net, phis, targets, {0}, bad), Error);
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
