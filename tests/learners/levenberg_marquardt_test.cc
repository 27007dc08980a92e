#include "learners/levenberg_marquardt.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

template <typename Fn>
void ExpectInvalid(const Fn& fn) {
  try {
    fn();
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
  }
}

// y = sin(x) on [−π, π].
struct SinData {
  explicit SinData(int n, double noise = 0.0, uint64_t seed = 1) : x(1, n), t(1, n) {
    Rng rng(seed);
    for (int i = 0; i < n; ++i) {
      x(0, i) = -M_PI + 2.0 * M_PI * i / (n - 1);
      t(0, i) = std::sin(x(0, i)) + noise * rng.Normal();
    }
  }
  Eigen::MatrixXd x, t;
};

Mlp MakeNet(std::vector<int> sizes, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
            uint64_t seed, ScalingKind output_scaling = ScalingKind::kNone) {
  std::vector<Activation> acts(sizes.size() - 2, Activation::kTansig);
  acts.push_back(Activation::kPurelin);
  Mlp net(std::move(sizes), acts);
  net.set_input_scaling(FitScaling(ScalingKind::kMapMinMax, x));
  net.set_output_scaling(FitScaling(output_scaling, t));
  net.InitializeNguyenWidrow(seed);
  return net;
}

double Mse(const Mlp& net, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t) {
  return (net.PredictBatch(x) - t).array().square().mean();
}

TEST(LevenbergMarquardtTest, FitsSine) {
  const SinData d(100);
  Mlp net = MakeNet({1, 5, 1}, d.x, d.t, 1);
  LmOptions o;
  o.epochs = 200;
  const LmResult r = TrainLevenbergMarquardt(&net, d.x, d.t, o);
  EXPECT_LE(r.mse_final, 1e-5) << "stop " << r.stop_reason << " after " << r.epochs;
  EXPECT_LE(r.epochs, 200);
  EXPECT_NEAR(Mse(net, d.x, d.t), r.mse_final, 1e-12 + 1e-9 * r.mse_final);
  ASSERT_EQ(r.mse.size(), static_cast<size_t>(r.epochs + 1));
  ASSERT_EQ(r.mu.size(), r.mse.size());
  ASSERT_EQ(r.grad_norm.size(), r.mse.size());
  ASSERT_EQ(r.failed_tries.size(), static_cast<size_t>(r.epochs));
  EXPECT_TRUE(r.val_mse.empty());
  // the training MSE never rises
  for (size_t e = 1; e < r.mse.size(); ++e) EXPECT_LE(r.mse[e], r.mse[e - 1]);
}

TEST(LevenbergMarquardtTest, GoalStopsTraining) {
  const SinData d(100);
  Mlp net = MakeNet({1, 5, 1}, d.x, d.t, 1);
  LmOptions o;
  o.goal = 1e-3;
  const LmResult r = TrainLevenbergMarquardt(&net, d.x, d.t, o);
  EXPECT_EQ(r.stop_reason, "goal");
  EXPECT_LE(r.mse_final, o.goal);
  ASSERT_GE(r.mse.size(), 2u);
  EXPECT_GT(r.mse[r.mse.size() - 2], o.goal);
}

TEST(LevenbergMarquardtTest, GoalIsInTargetUnits) {
  // targets in "newtons" of range ±40, output scaled by mapminmax: the
  // reported MSE and the goal are in N², not in the scaled space
  SinData d(100);
  d.t *= 40.0;
  Mlp net = MakeNet({1, 5, 1}, d.x, d.t, 1, ScalingKind::kMapMinMax);
  LmOptions o;
  o.goal = 0.05;
  const LmResult r = TrainLevenbergMarquardt(&net, d.x, d.t, o);
  EXPECT_EQ(r.stop_reason, "goal");
  const double mse = Mse(net, d.x, d.t);
  EXPECT_NEAR(mse, r.mse_final, 1e-9 * mse);
  EXPECT_LE(mse, 0.05);
  // in the scaled space the MSE is (2/80)² = 1/1600 of that
  Eigen::MatrixXd y;
  net.Forward(net.input_scaling().Apply(d.x), &y);
  const double scaled = (y - net.output_scaling().Apply(d.t)).array().square().mean();
  EXPECT_NEAR(scaled * std::pow(1.0 / net.output_scaling().scale[0], 2), mse, 1e-9 * mse);
}

TEST(LevenbergMarquardtTest, ValidationStopReturnsBestWeights) {
  // a big net on few noisy samples overfits
  const SinData d(40, 0.3, 2);
  const SinData v(60, 0.3, 3);
  Mlp net = MakeNet({1, 15, 1}, d.x, d.t, 1);
  LmOptions o;
  const LmResult r = TrainLevenbergMarquardt(&net, d.x, d.t, v.x, v.t, o);
  EXPECT_EQ(r.stop_reason, "max_fail");
  ASSERT_EQ(r.val_mse.size(), r.mse.size());
  const double best = *std::min_element(r.val_mse.begin(), r.val_mse.end());
  EXPECT_EQ(r.val_mse[r.best_epoch], best);
  EXPECT_EQ(r.val_mse_final, best);
  EXPECT_NEAR(Mse(net, v.x, v.t), best, 1e-12 * best);
  EXPECT_NEAR(Mse(net, d.x, d.t), r.mse_final, 1e-9 * r.mse_final);
  // the last max_fail epochs were all worse than the best
  EXPECT_GE(r.epochs - r.best_epoch, o.max_fail);
  for (int e = r.epochs - o.max_fail + 1; e <= r.epochs; ++e) EXPECT_GT(r.val_mse[e], best);
  EXPECT_LT(r.epochs, o.epochs);
}

TEST(LevenbergMarquardtTest, ValidationFractionSplitsSeeded) {
  const SinData d(80, 0.3, 5);
  LmOptions o;
  o.validation_fraction = 0.25;
  o.split_seed = 9;
  Mlp a = MakeNet({1, 30, 1}, d.x, d.t, 4);
  Mlp b = a;
  const LmResult ra = TrainLevenbergMarquardt(&a, d.x, d.t, o);
  const LmResult rb = TrainLevenbergMarquardt(&b, d.x, d.t, o);
  EXPECT_EQ(ra.num_validation, 20);
  EXPECT_EQ(ra.num_train, 60);
  EXPECT_EQ(ra.stop_reason, "max_fail");
  EXPECT_EQ(ra.val_mse, rb.val_mse);
  EXPECT_EQ(a.weights(), b.weights());
  EXPECT_EQ(ra.val_mse[ra.best_epoch], *std::min_element(ra.val_mse.begin(), ra.val_mse.end()));
  // explicit validation data and a fraction together are refused
  ExpectInvalid([&] { TrainLevenbergMarquardt(&a, d.x, d.t, d.x, d.t, o); });
}

TEST(LevenbergMarquardtTest, MuFollowsTrainlm) {
  // a badly started net (saturated hidden units) and a tiny μ0 need μ to grow
  const SinData d(100);
  Mlp net = MakeNet({1, 8, 1}, d.x, d.t, 3);
  net.set_weights(6.0 * net.weights());
  LmOptions o;
  o.epochs = 100;
  o.mu = 1e-8;
  const LmResult r = TrainLevenbergMarquardt(&net, d.x, d.t, o);
  ASSERT_EQ(r.mu.size(), static_cast<size_t>(r.epochs + 1));
  EXPECT_EQ(r.mu[0], o.mu);
  bool increased = false, decreased = false;
  for (int e = 0; e < r.epochs; ++e) {
    // μ_{e+1} = μ_e·10^{failed}·0.1 for a taken step, evaluated as trainlm does
    double expected = r.mu[e];
    for (int f = 0; f < r.failed_tries[e]; ++f) expected *= 10.0;
    if (expected <= o.mu_max) expected = std::max(expected * 0.1, 1e-20);
    EXPECT_EQ(r.mu[e + 1], expected) << "epoch " << e;
    increased |= r.mu[e + 1] > r.mu[e];
    decreased |= r.mu[e + 1] < r.mu[e];
    if (r.failed_tries[e] == 0) {
      EXPECT_EQ(r.mu[e + 1], r.mu[e] * 0.1);
    }
  }
  EXPECT_TRUE(increased);
  EXPECT_TRUE(decreased);
}

TEST(LevenbergMarquardtTest, MuMaxStops) {
  // a linear least-squares problem is solved in a few steps; afterwards no
  // step lowers the SSE, μ climbs past μ_max
  Rng rng(6);
  Eigen::MatrixXd x(2, 50), t(1, 50);
  for (int i = 0; i < 50; ++i) {
    x(0, i) = rng.Normal();
    x(1, i) = rng.Normal();
    t(0, i) = 2 * x(0, i) - x(1, i) + 0.5 + 0.1 * rng.Normal();
  }
  Mlp net({2, 1}, {Activation::kPurelin});
  LmOptions o;
  o.min_grad = 0.0;
  o.mu_max = 1e3;
  const LmResult r = TrainLevenbergMarquardt(&net, x, t, o);
  EXPECT_EQ(r.stop_reason, "mu_max");
  EXPECT_GT(r.mu.back(), o.mu_max);
  EXPECT_LT(r.epochs, 100);
}

TEST(LevenbergMarquardtTest, MinGradStops) {
  Rng rng(6);
  Eigen::MatrixXd x(1, 30), t(1, 30);
  for (int i = 0; i < 30; ++i) {
    x(0, i) = rng.Normal();
    t(0, i) = 3 * x(0, i) + 0.1 * rng.Normal();
  }
  Mlp net({1, 1}, {Activation::kPurelin});
  const LmResult r = TrainLevenbergMarquardt(&net, x, t, LmOptions());
  EXPECT_EQ(r.stop_reason, "min_grad");
  EXPECT_LT(r.grad_norm.back(), 1e-7);
}

TEST(LevenbergMarquardtTest, WeightDecayShrinksWeights) {
  const SinData d(100, 0.1, 7);
  Mlp plain = MakeNet({1, 10, 1}, d.x, d.t, 5);
  Mlp decayed = plain;
  LmOptions o;
  o.epochs = 100;
  TrainLevenbergMarquardt(&plain, d.x, d.t, o);
  o.weight_decay = 0.1;
  const LmResult r = TrainLevenbergMarquardt(&decayed, d.x, d.t, o);
  EXPECT_LT(decayed.weights().norm(), 0.5 * plain.weights().norm());
  EXPECT_LT(r.mse_final, 0.05);  // still fits
}

TEST(LevenbergMarquardtTest, FitsTwoOutputs) {
  const int n = 400;
  Rng rng(10);
  Eigen::MatrixXd x(2, n), t(2, n);
  for (int i = 0; i < n; ++i) {
    x(0, i) = rng.Uniform(-2, 2);
    x(1, i) = rng.Uniform(-2, 2);
    t(0, i) = std::sin(x(0, i)) * std::cos(x(1, i));
    t(1, i) = 10.0 * (x(0, i) * x(0, i) - x(1, i));
  }
  Mlp net = MakeNet({2, 10, 2}, x, t, 2, ScalingKind::kMapMinMax);
  LmOptions o;
  o.epochs = 300;
  const LmResult r = TrainLevenbergMarquardt(&net, x, t, o);
  const Eigen::MatrixXd err = net.PredictBatch(x) - t;
  const double mse0 = err.row(0).array().square().mean();
  const double mse1 = err.row(1).array().square().mean();
  EXPECT_LT(mse0, 1e-3);  // target variance ≈ 0.2
  EXPECT_LT(mse1, 1e-1);  // target variance ≈ 150
  EXPECT_NEAR(0.5 * (mse0 + mse1), r.mse_final, 1e-9 * r.mse_final);
}

TEST(LevenbergMarquardtTest, ResultDoesNotDependOnThreadCount) {
  const int n = 9000;  // five chunks
  Rng rng(12);
  Eigen::MatrixXd x(4, n), t(1, n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) x(k, i) = rng.Normal();
    t(0, i) = std::tanh(x(0, i) - x(1, i)) + 0.3 * x(2, i) * x(3, i);
  }
  Mlp one = MakeNet({4, 5, 1}, x, t, 1);
  Mlp two = one;
  LmOptions o;
  o.epochs = 20;
  o.num_threads = 1;
  const LmResult r1 = TrainLevenbergMarquardt(&one, x, t, o);
  o.num_threads = 2;
  const LmResult r2 = TrainLevenbergMarquardt(&two, x, t, o);
  EXPECT_EQ(one.weights(), two.weights());
  EXPECT_EQ(r1.mse, r2.mse);
  EXPECT_EQ(r1.mu, r2.mu);
}

TEST(LevenbergMarquardtTest, ForwardCacheDoesNotChangeResults) {
  const SinData d(3000, 0.05, 4);
  Mlp cached = MakeNet({1, 6, 1}, d.x, d.t, 2);
  Mlp uncached = cached;
  LmOptions o;
  o.epochs = 30;
  const LmResult r1 = TrainLevenbergMarquardt(&cached, d.x, d.t, o);
  o.max_cache_bytes = 0;
  const LmResult r2 = TrainLevenbergMarquardt(&uncached, d.x, d.t, o);
  EXPECT_EQ(cached.weights(), uncached.weights());
  EXPECT_EQ(r1.mse, r2.mse);
  EXPECT_EQ(r1.grad_norm, r2.grad_norm);
}

TEST(LevenbergMarquardtTest, CallbackSeesEveryEpoch) {
  const SinData d(50);
  Mlp net = MakeNet({1, 4, 1}, d.x, d.t, 1);
  LmOptions o;
  o.epochs = 15;
  std::vector<int> epochs;
  std::vector<double> mses;
  o.on_epoch = [&](int epoch, double mse, double val_mse, double mu, double grad_norm) {
    epochs.push_back(epoch);
    mses.push_back(mse);
    EXPECT_TRUE(std::isnan(val_mse));
    EXPECT_GT(mu, 0.0);
    EXPECT_GE(grad_norm, 0.0);
  };
  const LmResult r = TrainLevenbergMarquardt(&net, d.x, d.t, o);
  ASSERT_EQ(epochs.size(), r.mse.size());
  for (size_t i = 0; i < epochs.size(); ++i) EXPECT_EQ(epochs[i], static_cast<int>(i));
  EXPECT_EQ(mses, r.mse);
  EXPECT_EQ(r.stop_reason, "epochs");
  EXPECT_EQ(r.epochs, 15);
}

TEST(LevenbergMarquardtTest, BadInputIsInvalidArgument) {
  const SinData d(20);
  Mlp net = MakeNet({1, 3, 1}, d.x, d.t, 1);
  const LmOptions o;
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, d.x, d.t.leftCols(19), o); });
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, Eigen::MatrixXd::Zero(2, 20), d.t, o); });
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, d.x, Eigen::MatrixXd::Zero(2, 20), o); });
  ExpectInvalid(
      [&] { TrainLevenbergMarquardt(&net, Eigen::MatrixXd(1, 0), Eigen::MatrixXd(1, 0), o); });
  ExpectInvalid([&] { TrainLevenbergMarquardt(nullptr, d.x, d.t, o); });
  Eigen::MatrixXd bad = d.x;
  bad(0, 7) = NAN;
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, bad, d.t, o); });
  bad = d.t;
  bad(0, 3) = -INFINITY;
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, d.x, bad, o); });
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, d.x, d.t, d.x, bad, o); });
  ExpectInvalid([&] { TrainLevenbergMarquardt(&net, d.x, d.t, d.x.leftCols(5), d.t, o); });
  const std::vector<void (*)(LmOptions*)> breakers = {
      [](LmOptions* b) { b->epochs = -1; },
      [](LmOptions* b) { b->goal = -1; },
      [](LmOptions* b) { b->mu = 0; },
      [](LmOptions* b) { b->mu_dec = 1.5; },
      [](LmOptions* b) { b->mu_inc = 0.5; },
      [](LmOptions* b) { b->mu_max = 1e-9; },
      [](LmOptions* b) { b->max_fail = 0; },
      [](LmOptions* b) { b->validation_fraction = 1; },
      [](LmOptions* b) { b->weight_decay = -1; },
      [](LmOptions* b) { b->num_threads = -2; },
      [](LmOptions* b) { b->min_grad = NAN; },
      [](LmOptions* b) { b->max_cache_bytes = -1; },
  };
  for (auto breaker : breakers) {
    LmOptions b;
    breaker(&b);
    ExpectInvalid([&] { TrainLevenbergMarquardt(&net, d.x, d.t, b); });
  }
}

// Seed 001's scale: a 4-5-1 tansig/purelin net, 50,000 samples, 500 epochs.
// Run with --gtest_also_run_disabled_tests --gtest_filter='*Timing*'.
TEST(LevenbergMarquardtTest, DISABLED_Timing50kSamples500Epochs) {
  const int n = 50000;
  Rng rng(1);
  Eigen::MatrixXd x(4, n), t(1, n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) x(k, i) = rng.Uniform(-3, 3);
    t(0, i) = 20.0 * std::tanh(2 * x(0, i) + x(1, i) - 0.5 * x(2, i) * x(3, i)) +
              std::sqrt(0.1) * rng.Normal();
  }
  Mlp net = MakeNet({4, 5, 1}, x, t, 1, ScalingKind::kMapMinMax);
  LmOptions o;
  o.epochs = 500;
  o.min_grad = 0.0;  // run all 500 epochs
  int tries = 0;
  const auto start = std::chrono::steady_clock::now();
  const LmResult r = TrainLevenbergMarquardt(&net, x, t, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (int f : r.failed_tries) tries += f + 1;
  std::printf("4-5-1, %d samples: %d epochs (%d step tries) in %.3f s, mse %.4g, stop %s\n", n,
              r.epochs, tries, s, r.mse_final, r.stop_reason.c_str());
}

// The residual interface: y = a·exp(b·t) fitted from (1, 0) to (2, −0.5).
TEST(LevenbergMarquardtResidualsTest, FitsANonlinearCurveAndChecksSizes) {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(20, 0.0, 2.0);
  const Eigen::VectorXd y = 2.0 * (-0.5 * t.array()).exp();
  auto residuals = [&](const Eigen::VectorXd& w, Eigen::VectorXd* e, Eigen::MatrixXd* j) {
    const Eigen::ArrayXd ex = (w(1) * t.array()).exp();
    *e = w(0) * ex.matrix() - y;
    if (j != nullptr) {
      j->resize(t.size(), 2);
      j->col(0) = ex.matrix();
      j->col(1) = (w(0) * t.array() * ex).matrix();
    }
  };
  Eigen::VectorXd w(2);
  w << 1.0, 0.0;
  LmOptions o;
  o.epochs = 100;
  const LmResult r = TrainLevenbergMarquardtResiduals(&w, residuals, o);
  EXPECT_NEAR(w(0), 2.0, 1e-9);
  EXPECT_NEAR(w(1), -0.5, 1e-9);
  EXPECT_EQ(r.stop_reason, "min_grad");
  for (size_t e = 1; e < r.mse.size(); ++e) EXPECT_LE(r.mse[e], r.mse[e - 1]);
  auto bad = [](const Eigen::VectorXd&, Eigen::VectorXd* e, Eigen::MatrixXd* j) {
    *e = Eigen::VectorXd::Zero(3);
    if (j != nullptr) *j = Eigen::MatrixXd::Zero(3, 5);
  };
  EXPECT_THROW(TrainLevenbergMarquardtResiduals(&w, bad, o), Error);
  o.validation_fraction = 0.2;
  EXPECT_THROW(TrainLevenbergMarquardtResiduals(&w, residuals, o), Error);
}

}  // namespace
}  // namespace demogym
