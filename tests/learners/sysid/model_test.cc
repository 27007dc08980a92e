#include "learners/sysid/model.h"

#include <gtest/gtest.h>

#include "core/status.h"
#include "learners/sysid/validation.h"
#include "tests/learners/sysid/test_systems.h"

namespace demogym {
namespace sysid {
namespace {

using testing::Armax;
using testing::Arx;
using testing::Narx;
using testing::OutputError;
using testing::Quadratic;

// Coefficients of a linear model read off by differences on raw regressors:
// θ_j = g(e_j) − g(0).
Eigen::VectorXd LinearCoefficients(const SysidModel& model) {
  const int n = model.num_regressors();
  const double g0 = model.EvaluateRegressor(0, Eigen::VectorXd::Zero(n));
  Eigen::VectorXd theta(n);
  for (int j = 0; j < n; ++j) {
    theta(j) = model.EvaluateRegressor(0, Eigen::VectorXd::Unit(n, j)) - g0;
  }
  return theta;
}

double OneStepMse(const SysidModel& model, const IoSequence& s) {
  const int t0 = model.orders().first_sample();
  const Eigen::MatrixXd y = PredictOneStep(model, s);
  return ComputeMetrics(s.y.rightCols(s.size() - t0), y.rightCols(s.size() - t0)).mse(0);
}

double SimulationMse(const SysidModel& model, const IoSequence& s, const IoSequence& clean) {
  const int t0 = model.orders().first_sample();
  const Eigen::MatrixXd y = Simulate(model, s);
  return ComputeMetrics(clean.y.rightCols(s.size() - t0), y.rightCols(s.size() - t0)).mse(0);
}

SysidOptions Options(const std::string& model, int na, int nb, int nc = 0,
                     std::vector<int> hidden = {}) {
  SysidOptions o;
  o.type = ParseModelName(model);
  o.orders = ModelOrders{na, nb, 1, nc};
  o.hidden = std::move(hidden);
  o.epochs = 100;
  return o;
}

const Eigen::Vector4d kArxTheta(1.5, -0.7, 1.0, 0.5);

TEST(ModelTest, LnuRecoversArxCoefficients) {
  FitReport report;
  const SysidModel m = FitModel({Arx(400, 1)}, Options("lnu", 2, 2), &report);
  const Eigen::VectorXd theta = LinearCoefficients(m);
  EXPECT_LT((theta - kArxTheta).cwiseAbs().maxCoeff(), 1e-6) << theta.transpose();
  EXPECT_NEAR(m.EvaluateRegressor(0, Eigen::VectorXd::Zero(4)), 0.0, 1e-6);  // no offset
  ASSERT_EQ(report.stages.size(), 1u);
  EXPECT_EQ(report.num_samples, 398);
  EXPECT_LT(report.mse_final[0], 1e-20);
  // linear in w: the first Gauss–Newton step lands within μ of the optimum
  EXPECT_LE(report.epochs[0], 10);
}

TEST(ModelTest, LinearNnarxRecoversArxCoefficients) {
  const SysidModel m = FitModel({Arx(400, 2)}, Options("nnarx", 2, 2));
  ASSERT_EQ(m.units()[0].mlp().layer_sizes(), (std::vector<int>{4, 1}));
  const Eigen::VectorXd theta = LinearCoefficients(m);
  EXPECT_LT((theta - kArxTheta).cwiseAbs().maxCoeff(), 1e-6) << theta.transpose();
}

TEST(ModelTest, NnarmaxRecoversTheNoiseModel) {
  // y = B/A u + C/A e, C(q) = 1 + 0.5 q⁻¹, σ_e = 0.5; tolerance ±0.15 on c1
  const SysidModel m = FitModel({Armax(2000, 3, 0.5, 0.5)}, Options("nnarmax", 2, 2, 1));
  const Eigen::VectorXd theta = LinearCoefficients(m);
  ASSERT_EQ(theta.size(), 5);
  EXPECT_NEAR(theta(4), 0.5, 0.15) << theta.transpose();
  EXPECT_LT((theta.head(4) - kArxTheta).cwiseAbs().maxCoeff(), 0.1) << theta.transpose();
  // NNARX on the same data has coloured residuals; NNARMAX's are white
  const IoSequence val = Armax(1000, 4, 0.5, 0.5);
  const SysidModel arx = FitModel({Armax(2000, 3, 0.5, 0.5)}, Options("nnarx", 2, 2));
  EXPECT_LT(OneStepMse(m, val), OneStepMse(arx, val));
  const Eigen::MatrixXd y = PredictOneStep(m, val);
  const Eigen::VectorXd e = (val.y - y).row(0).tail(val.size() - 2).transpose();
  EXPECT_TRUE(CorrelationTests(e, val.u.rightCols(val.size() - 2)).pass);
  // one-step MSE ≈ σ_e² = 0.25
  EXPECT_NEAR(OneStepMse(m, val), 0.25, 0.03);
}

TEST(ModelTest, MlpNnarmaxTrains) {
  SysidOptions o = Options("nnarmax", 2, 2, 1, {4});
  o.weight_decay = 1e-3;  // seed 000's D
  o.skip = 10;            // and skip
  o.epochs = 50;
  FitReport report;
  const SysidModel m = FitModel({Armax(1000, 5, 0.5, 0.5)}, o, &report);
  ASSERT_EQ(report.stages.size(), 2u);
  EXPECT_EQ(report.stages[1], "armax recurrent");
  EXPECT_LE(report.mse_final[1], report.mse_final[0]);
  EXPECT_EQ(report.num_samples, 990);
}

TEST(ModelTest, RecurrentJacobianMatchesFiniteDifferences) {
  for (const char* name : {"nnarmax", "nnoe", "qnu-oe"}) {
    const bool armax = std::string(name) == "nnarmax";
    SysidModel m(ParseModelName(name), ModelOrders{2, 2, 1, armax ? 2 : 0}, 1, 1,
                 std::string(name) == "qnu-oe" ? std::vector<int>{} : std::vector<int>{3});
    IoSequence s = Armax(60, 6, 0.5, 0.3);
    s.y *= 0.3;
    const int nw = m.num_weights();
    Rng rng(9);
    Eigen::VectorXd w(nw);
    for (int k = 0; k < nw; ++k) w(k) = rng.Uniform(-0.3, 0.3);
    Eigen::VectorXd e, e1, e2;
    Eigen::MatrixXd j;
    RecurrentResiduals(m, {s}, 5, false, w, &e, &j);
    ASSERT_EQ(j.cols(), nw);
    double worst = 0.0;
    for (int k = 0; k < nw; ++k) {
      Eigen::VectorXd wp = w, wm = w;
      wp(k) += 1e-6;
      wm(k) -= 1e-6;
      RecurrentResiduals(m, {s}, 5, false, wp, &e1, nullptr);
      RecurrentResiduals(m, {s}, 5, false, wm, &e2, nullptr);
      worst = std::max(worst, ((e1 - e2) / 2e-6 - j.col(k)).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-6) << name;
    // the truncated (seed 003) Jacobian differs
    Eigen::MatrixXd jt;
    RecurrentResiduals(m, {s}, 5, true, w, &e1, &jt);
    EXPECT_EQ(e1, e);
    EXPECT_GT((jt - j).cwiseAbs().maxCoeff(), 1e-3) << name;
  }
}

TEST(ModelTest, MlpBeatsLnuOnANonlinearSystem) {
  const IoSequence est = Narx(1000, 7), val = Narx(500, 8);
  SysidOptions mlp = Options("nnarx", 2, 2, 0, {8});
  mlp.epochs = 200;
  const SysidModel net = FitModel({est}, mlp);
  const SysidModel lnu = FitModel({est}, Options("lnu", 2, 2));
  const double mse_mlp = OneStepMse(net, val), mse_lnu = OneStepMse(lnu, val);
  // measured: MLP ≈ 1e-5, LNU ≈ 0.03
  EXPECT_LT(mse_mlp, 1e-3);
  EXPECT_LT(mse_mlp, 0.05 * mse_lnu) << mse_mlp << " vs " << mse_lnu;
}

TEST(ModelTest, QnuFitsAQuadraticSystemExactly) {
  const SysidModel qnu = FitModel({Quadratic(500, 9)}, Options("qnu", 1, 1));
  EXPECT_EQ(qnu.units()[0].num_weights(), 6);
  const IoSequence val = Quadratic(300, 10);
  EXPECT_LT(OneStepMse(qnu, val), 1e-20);
  // and its free run follows the system too
  EXPECT_LT(SimulationMse(qnu, val, val), 1e-18);
  const SysidModel lnu = FitModel({Quadratic(500, 9)}, Options("lnu", 1, 1));
  EXPECT_GT(OneStepMse(lnu, val), 1e-4);
}

TEST(ModelTest, NnoeBeatsNnarxInFreeRunOnAnOutputErrorSystem) {
  // y = x + v with white v: the ARX (series-parallel) fit is biased, the OE
  // fit minimises the simulation error itself
  IoSequence clean_val;
  const IoSequence est = OutputError(1000, 11, 1.0, nullptr);
  const IoSequence val = OutputError(500, 12, 1.0, &clean_val);
  const SysidModel oe = FitModel({est}, Options("nnoe", 2, 2));
  const SysidModel arx = FitModel({est}, Options("nnarx", 2, 2));
  const double sim_oe = SimulationMse(oe, val, clean_val);
  const double sim_arx = SimulationMse(arx, val, clean_val);
  EXPECT_LT(sim_oe, 0.5 * sim_arx) << sim_oe << " vs " << sim_arx;
  Eigen::VectorXd theta = LinearCoefficients(oe);
  EXPECT_LT((theta - kArxTheta).cwiseAbs().maxCoeff(), 0.1) << theta.transpose();
  // an MLP NNOE trains from its NNARX start and its free run is no worse
  SysidOptions o = Options("nnoe", 2, 2, 0, {3});
  o.epochs = 30;
  FitReport report;
  const SysidModel mlp_oe = FitModel({est}, o, &report);
  o.type = ParseModelName("nnarx");
  const SysidModel mlp_arx = FitModel({est}, o);
  EXPECT_LT(SimulationMse(mlp_oe, val, clean_val), SimulationMse(mlp_arx, val, clean_val));
}

TEST(ModelTest, ElmanModelTrains) {
  SysidOptions o = Options("elman", 2, 2, 0, {4});
  o.epochs = 300;
  FitReport report;
  const IoSequence est = Narx(400, 13);
  const SysidModel m = FitModel({est}, o, &report);
  ASSERT_EQ(report.stages.size(), 1u);
  EXPECT_EQ(report.stages[0], "elman y0");
  // scaled-space MSE below the variance (1) of the scaled output
  EXPECT_LT(report.mse_final[0], 0.5);
  EXPECT_LT(OneStepMse(m, Narx(300, 14)), 0.5 * 0.3);  // std(y) ≈ 0.55 here
}

TEST(ModelTest, SimoIsOneMisoNetworkPerOutput) {
  // two outputs: y1 = ARX, y2(t) = 0.5 y1(t−1) + 0.2 y2(t−1)
  IoSequence s = Arx(400, 15);
  s.y.conservativeResize(2, s.size());
  s.y.row(1).setZero();
  for (int t = 1; t < s.size(); ++t) s.y(1, t) = 0.5 * s.y(0, t - 1) + 0.2 * s.y(1, t - 1);
  const SysidModel m = FitModel({s}, Options("lnu", 2, 2));
  ASSERT_EQ(m.units().size(), 2u);
  EXPECT_EQ(m.num_regressors(), 2 * 2 + 2);
  const IoSequence val = [] {
    IoSequence v = Arx(200, 16);
    v.y.conservativeResize(2, v.size());
    v.y.row(1).setZero();
    for (int t = 1; t < v.size(); ++t) v.y(1, t) = 0.5 * v.y(0, t - 1) + 0.2 * v.y(1, t - 1);
    return v;
  }();
  const Eigen::MatrixXd sim = Simulate(m, val);
  EXPECT_LT((sim - val.y).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(ModelTest, BadOptionsAndDataGiveClearErrors) {
  EXPECT_THROW(ParseModelName("narmax"), Error);
  EXPECT_THROW(FitModel({Arx(3, 1)}, Options("lnu", 4, 4)), Error);
  EXPECT_THROW(FitModel({Arx(100, 1)}, Options("nnarx", 2, 2, 1)), Error);  // nc without ARMAX
  EXPECT_THROW(FitModel({Arx(100, 1)}, Options("nnarmax", 2, 2, 0)), Error);
  EXPECT_THROW(FitModel({Arx(100, 1)}, Options("nnoe", 0, 2)), Error);
  EXPECT_THROW(FitModel({Arx(100, 1)}, Options("elman", 2, 2, 0, {})), Error);
  SysidOptions o = Options("lnu", 2, 2);
  o.skip = 100;
  try {
    FitModel({Arx(100, 1)}, o);
    ADD_FAILURE() << "no error for skip >= N";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("skip"), std::string::npos);
  }
  const SysidModel m = FitModel({Arx(100, 1)}, Options("lnu", 2, 2));
  IoSequence two_inputs = Arx(50, 2);
  two_inputs.u.conservativeResize(2, 50);
  EXPECT_THROW(Simulate(m, two_inputs), Error);
  EXPECT_THROW(PredictKStep(m, Arx(50, 2), 0), Error);
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
