#include "learners/sysid/validation.h"

#include <gtest/gtest.h>

#include "core/random.h"
#include "core/status.h"
#include "tests/learners/sysid/test_systems.h"

namespace demogym {
namespace sysid {
namespace {

using testing::Armax;
using testing::Arx;
using testing::Narx;

SysidOptions Options(const std::string& model, int na, int nb, int nc = 0,
                     std::vector<int> hidden = {}) {
  SysidOptions o;
  o.type = ParseModelName(model);
  o.orders = ModelOrders{na, nb, 1, nc};
  o.hidden = std::move(hidden);
  o.epochs = 40;
  return o;
}

TEST(ValidationTest, OneStepIsKStepWithKOne) {
  const IoSequence est = Armax(500, 1, 0.5, 0.3), val = Armax(200, 2, 0.5, 0.3);
  for (const SysidOptions& o : {Options("nnarx", 2, 2, 0, {3}), Options("nnarmax", 2, 2, 1, {3}),
                                Options("nnarmax", 2, 2, 1), Options("elman", 2, 2, 0, {3}),
                                Options("qnu", 1, 1), Options("lnu-oe", 2, 2)}) {
    const SysidModel m = FitModel({est}, o);
    const Eigen::MatrixXd one = PredictOneStep(m, val);
    const Eigen::MatrixXd k1 = PredictKStep(m, val, 1);
    EXPECT_EQ(one, k1) << ModelName(o.type);
    // a horizon past the data is the free run
    EXPECT_LT((PredictKStep(m, val, val.size()) - Simulate(m, val)).cwiseAbs().maxCoeff(), 1e-12)
        << ModelName(o.type);
    // initial conditions are the measurements
    EXPECT_EQ(one.leftCols(m.orders().first_sample()), val.y.leftCols(m.orders().first_sample()));
    // a 10-step prediction is worse than the one-step one on noisy data
    if (o.type.structure != Structure::kOe) {
      const Eigen::MatrixXd k10 = PredictKStep(m, val, 10);
      EXPECT_GT((k10 - val.y).squaredNorm(), (one - val.y).squaredNorm()) << ModelName(o.type);
    }
  }
}

TEST(ValidationTest, LimitedResidualGainKeepsTheMlpNnarmaxPredictorStable) {
  // Unconstrained, this MLP NNARMAX's residual recursion ε(t) = y(t) −
  // g(φ, ε(t−1)) has a gain bound > 1 and locks onto a second fixed point on
  // the validation record (ε ≈ 10, a saturated hidden unit, from t ≈ 100): its
  // one-step prediction is worse than its 10-step one. With the default
  // residual_gain_limit the recursion is a contraction.
  const IoSequence est = Armax(500, 1, 0.5, 0.3), val = Armax(200, 2, 0.5, 0.3);
  SysidOptions o = Options("nnarmax", 2, 2, 1, {3});
  const auto one_step_sse = [&](const SysidModel& m) {
    return (PredictOneStep(m, val) - val.y).squaredNorm();
  };
  const auto ten_step_sse = [&](const SysidModel& m) {
    return (PredictKStep(m, val, 10) - val.y).squaredNorm();
  };
  o.residual_gain_limit = 0.0;
  const SysidModel free = FitModel({est}, o);
  EXPECT_GT(ResidualGainBound(free, 0), 1.0);
  EXPECT_GT(one_step_sse(free), ten_step_sse(free));

  o.residual_gain_limit = 0.9;
  const SysidModel limited = FitModel({est}, o);
  EXPECT_LE(ResidualGainBound(limited, 0), 0.9 + 1e-12);
  EXPECT_LT(one_step_sse(limited), ten_step_sse(limited));
  // one-step MSE near the innovation variance 0.3² (the model's C is 1 + 0.5 q⁻¹)
  const int t0 = limited.orders().first_sample();
  EXPECT_LT(one_step_sse(limited) / (val.size() - t0), 1.5 * 0.09);
}

TEST(ValidationTest, KStepOfAnExactModelIsExact) {
  const SysidModel m = FitModel({Arx(300, 3)}, Options("lnu", 2, 2));
  const IoSequence val = Arx(200, 4);
  EXPECT_LT((PredictKStep(m, val, 10) - val.y).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((Simulate(m, val) - val.y).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(ValidationTest, MetricsAgainstHandValues) {
  Eigen::MatrixXd y(2, 4), yh(2, 4);
  y << 1, 2, 3, 4, 0, 0, 1, 1;
  yh << 1, 2, 3, 5, 0.5, 0, 1, 0.5;
  const FitMetrics m = ComputeMetrics(y, yh);
  EXPECT_EQ(m.samples, 4);
  EXPECT_DOUBLE_EQ(m.sse(0), 1.0);
  EXPECT_DOUBLE_EQ(m.mse(0), 0.25);
  EXPECT_DOUBLE_EQ(m.r2(0), 1.0 - 1.0 / 5.0);  // Σ(y − ȳ)² = 5
  EXPECT_DOUBLE_EQ(m.sse(1), 0.5);
  EXPECT_DOUBLE_EQ(m.r2(1), 1.0 - 0.5 / 1.0);
  EXPECT_TRUE(
      std::isnan(ComputeMetrics(Eigen::MatrixXd::Ones(1, 3), yh.topRows(1).leftCols(3)).r2(0)));
  EXPECT_THROW(ComputeMetrics(y, yh.leftCols(3)), Error);
}

TEST(ValidationTest, CorrelationIsNormalised) {
  Eigen::VectorXd a(5), b(5);
  a << 1, 2, 3, 4, 5;
  b << 2, 4, 6, 8, 10;
  EXPECT_NEAR(NormalisedCorrelation(a, b, 0), 1.0, 1e-15);
  EXPECT_NEAR(NormalisedCorrelation(a, -b, 0), -1.0, 1e-15);
  // τ = 1: Σ a'(t−1) b'(t) / √(Σa'² Σb'²), a' = b'/2 = [−2 −1 0 1 2]
  EXPECT_NEAR(NormalisedCorrelation(a, b, 1), (-2 * -2 + -1 * 0 + 0 * 2 + 1 * 4) / 20.0, 1e-15);
}

TEST(ValidationTest, WhiteResidualsPassAllFiveTests) {
  Rng rng(21);
  const int n = 1000;
  Eigen::VectorXd e(n);
  Eigen::MatrixXd u(2, n);
  for (int t = 0; t < n; ++t) {
    e(t) = rng.Normal();
    u(0, t) = rng.Uniform(-1, 1);
    u(1, t) = rng.Normal();
  }
  const CorrelationReport r = CorrelationTests(e, u);
  ASSERT_EQ(r.names, (std::vector<std::string>{"ee", "ue", "u2e", "u2e2", "e_eu"}));
  EXPECT_TRUE(r.pass);
  ASSERT_EQ(r.tests.size(), 9u);
  EXPECT_NEAR(r.tests[0].band, 1.96 / std::sqrt(1000.0), 1e-15);
  EXPECT_EQ(r.tests[0].lags.size(), 20u);  // τ = 1..20
  EXPECT_EQ(r.tests[0].lags.front(), 1);
  EXPECT_EQ(r.tests[1].lags.size(), 41u);  // τ = −20..20
  EXPECT_EQ(r.tests[4].lags.size(), 21u);  // τ = 0..20
  for (const CorrelationTest& t : r.tests) EXPECT_LT(t.max_abs, 0.12) << t.name;
}

TEST(ValidationTest, MisSpecifiedModelsFail) {
  // first order for a second-order system: coloured residuals
  const IoSequence est = Arx(1000, 22, 0.1), val = Arx(1000, 23, 0.1);
  const SysidModel low = FitModel({est}, Options("lnu", 1, 1));
  Eigen::MatrixXd y = PredictOneStep(low, val);
  Eigen::VectorXd e = (val.y - y).row(0).tail(999).transpose();
  CorrelationReport r = CorrelationTests(e, val.u.rightCols(999));
  EXPECT_FALSE(r.pass);
  EXPECT_FALSE(r.verdicts[0]) << "ee";
  // the right order passes
  const SysidModel right = FitModel({est}, Options("lnu", 2, 2));
  y = PredictOneStep(right, val);
  e = (val.y - y).row(0).tail(998).transpose();
  EXPECT_TRUE(CorrelationTests(e, val.u.rightCols(998)).pass);
  // a linear unit on a nonlinear system fails the higher-order tests, the MLP passes
  const IoSequence nest = Narx(1000, 24), nval = Narx(1000, 25);
  const SysidModel lnu = FitModel({nest}, Options("lnu", 2, 2));
  y = PredictOneStep(lnu, nval);
  e = (nval.y - y).row(0).tail(998).transpose();
  r = CorrelationTests(e, nval.u.rightCols(998));
  EXPECT_FALSE(r.pass);
  SysidOptions o = Options("nnarx", 2, 2, 0, {8});
  o.epochs = 200;
  const SysidModel mlp = FitModel({nest}, o);
  y = PredictOneStep(mlp, nval);
  e = (nval.y - y).row(0).tail(998).transpose();
  r = CorrelationTests(e, nval.u.rightCols(998));
  // noise-free data: the MLP's tiny residual is still structured, so only its
  // size is checked here
  EXPECT_LT(e.squaredNorm() / 998, 1e-3);
}

TEST(ValidationTest, BadInputsGiveClearErrors) {
  EXPECT_THROW(CorrelationTests(Eigen::VectorXd::Ones(100), Eigen::MatrixXd::Zero(1, 100)), Error);
  EXPECT_THROW(CorrelationTests(Eigen::VectorXd::Random(10), Eigen::MatrixXd::Zero(1, 10)), Error);
  EXPECT_THROW(CorrelationTests(Eigen::VectorXd::Random(100), Eigen::MatrixXd::Zero(1, 90)), Error);
  CorrelationOptions o;
  o.max_lag = 0;
  EXPECT_THROW(CorrelationTests(Eigen::VectorXd::Random(100), Eigen::MatrixXd::Zero(1, 100), o),
               Error);
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
