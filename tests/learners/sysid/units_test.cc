#include "learners/sysid/units.h"

#include <gtest/gtest.h>

#include "core/random.h"

namespace demogym {
namespace sysid {
namespace {

Eigen::VectorXd RandomVector(int n, uint64_t seed) {
  Rng rng(seed);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = rng.Uniform(-1.0, 1.0);
  return v;
}

// ∂ŷ/∂w and ∂ŷ/∂φ against central differences.
void CheckDerivatives(MisoUnit unit) {
  const int n = unit.num_regressors();
  unit.set_weights(RandomVector(unit.num_weights(), 3));
  const Eigen::VectorXd phi = RandomVector(n, 4);
  Eigen::VectorXd dw, dphi;
  unit.Evaluate(phi, &dw, &dphi);
  ASSERT_EQ(dw.size(), unit.num_weights());
  ASSERT_EQ(dphi.size(), n);
  const double h = 1e-6;
  const Eigen::VectorXd w0 = unit.weights();
  for (int k = 0; k < unit.num_weights(); ++k) {
    Eigen::VectorXd w = w0;
    w(k) += h;
    unit.set_weights(w);
    const double up = unit.Evaluate(phi);
    w(k) -= 2 * h;
    unit.set_weights(w);
    const double down = unit.Evaluate(phi);
    EXPECT_NEAR(dw(k), (up - down) / (2 * h), 1e-7) << UnitKindName(unit.kind()) << " w" << k;
  }
  unit.set_weights(w0);
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd x = phi;
    x(j) += h;
    const double up = unit.Evaluate(x);
    x(j) -= 2 * h;
    const double down = unit.Evaluate(x);
    EXPECT_NEAR(dphi(j), (up - down) / (2 * h), 1e-7) << UnitKindName(unit.kind()) << " phi" << j;
  }
  // batch = one by one
  Eigen::MatrixXd many(n, 3);
  for (int c = 0; c < 3; ++c) many.col(c) = RandomVector(n, 10 + c);
  const Eigen::VectorXd batch = unit.EvaluateBatch(many);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(batch(c), unit.Evaluate(many.col(c)), 1e-12);
}

TEST(UnitsTest, DerivativesMatchFiniteDifferences) {
  CheckDerivatives(MisoUnit(UnitKind::kMlp, 5, {4, 3}));
  CheckDerivatives(MisoUnit(UnitKind::kMlp, 5, {4}));
  CheckDerivatives(MisoUnit(UnitKind::kMlp, 5));
  CheckDerivatives(MisoUnit(UnitKind::kLnu, 5));
  CheckDerivatives(MisoUnit(UnitKind::kQnu, 5));
}

TEST(UnitsTest, QnuIsTheUpperTriangularQuadraticForm) {
  MisoUnit qnu(UnitKind::kQnu, 2);
  ASSERT_EQ(qnu.num_weights(), 6);
  // w = [w00 w01 w02 w11 w12 w22] (seed 003 eq. (16))
  Eigen::VectorXd w(6);
  w << 1, 2, 3, 4, 5, 6;
  qnu.set_weights(w);
  const double x1 = 0.5, x2 = -2.0;
  EXPECT_DOUBLE_EQ(qnu.Evaluate(Eigen::Vector2d(x1, x2)),
                   1 + 2 * x1 + 3 * x2 + 4 * x1 * x1 + 5 * x1 * x2 + 6 * x2 * x2);
  EXPECT_TRUE(qnu.WeightTouchesRegressor(4, 1));   // w12 touches x2
  EXPECT_FALSE(qnu.WeightTouchesRegressor(3, 1));  // w11 does not
  MisoUnit lnu(UnitKind::kLnu, 2);
  EXPECT_EQ(lnu.num_weights(), 3);
  EXPECT_TRUE(lnu.WeightTouchesRegressor(2, 1));
}

}  // namespace
}  // namespace sysid
}  // namespace demogym
