// Simulated systems for the identification tests, seeded and deterministic.
#ifndef DEMOGYM_TESTS_LEARNERS_SYSID_TEST_SYSTEMS_H_
#define DEMOGYM_TESTS_LEARNERS_SYSID_TEST_SYSTEMS_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>

#include "core/random.h"
#include "learners/sysid/regressors.h"

namespace demogym {
namespace sysid {
namespace testing {

// u ~ U(−1, 1) white, one input.
inline Eigen::MatrixXd WhiteInput(int n, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd u(1, n);
  for (int t = 0; t < n; ++t) u(0, t) = rng.Uniform(-1.0, 1.0);
  return u;
}

// y(t) = f(y, u, e, t) for t ≥ first with y(t) = 0 before and e ~ N(0, σ²).
inline IoSequence SimulateSystem(
    int n, uint64_t seed, double noise_std,
    const std::function<double(const Eigen::VectorXd& y, const Eigen::MatrixXd& u,
                               const Eigen::VectorXd& e, int t)>& f,
    int first = 2) {
  IoSequence s;
  s.u = WhiteInput(n, seed);
  Rng rng(seed + 1000);
  Eigen::VectorXd e(n), y = Eigen::VectorXd::Zero(n);
  for (int t = 0; t < n; ++t) e(t) = noise_std * rng.Normal();
  for (int t = first; t < n; ++t) y(t) = f(y, s.u, e, t);
  s.y = y.transpose();
  return s;
}

// ARX: y(t) = 1.5 y(t−1) − 0.7 y(t−2) + u(t−1) + 0.5 u(t−2) + e(t).
inline IoSequence Arx(int n, uint64_t seed, double noise_std = 0.0) {
  return SimulateSystem(
      n, seed, noise_std,
      [](const Eigen::VectorXd& y, const Eigen::MatrixXd& u, const Eigen::VectorXd& e, int t) {
        return 1.5 * y(t - 1) - 0.7 * y(t - 2) + u(0, t - 1) + 0.5 * u(0, t - 2) + e(t);
      });
}

// ARMAX: the ARX above with C(q) = 1 + c1 q⁻¹ on the noise.
inline IoSequence Armax(int n, uint64_t seed, double c1, double noise_std) {
  return SimulateSystem(
      n, seed, noise_std,
      [c1](const Eigen::VectorXd& y, const Eigen::MatrixXd& u, const Eigen::VectorXd& e, int t) {
        return 1.5 * y(t - 1) - 0.7 * y(t - 2) + u(0, t - 1) + 0.5 * u(0, t - 2) + e(t) +
               c1 * e(t - 1);
      });
}

// Nonlinear NARX (Narendra & Parthasarathy): y(t) = y(t−1)/(1 + y(t−1)²) + u(t−1)³.
inline IoSequence Narx(int n, uint64_t seed) {
  return SimulateSystem(
      n, seed, 0.0,
      [](const Eigen::VectorXd& y, const Eigen::MatrixXd& u, const Eigen::VectorXd&, int t) {
        return y(t - 1) / (1.0 + y(t - 1) * y(t - 1)) + u(0, t - 1) * u(0, t - 1) * u(0, t - 1);
      },
      1);
}

// Quadratic: y(t) = 0.5 y − 0.2 y² + 0.3 u y + 0.4 u + 0.1 u² (all at t − 1).
inline IoSequence Quadratic(int n, uint64_t seed) {
  return SimulateSystem(
      n, seed, 0.0,
      [](const Eigen::VectorXd& y, const Eigen::MatrixXd& u, const Eigen::VectorXd&, int t) {
        const double a = y(t - 1), b = u(0, t - 1);
        return 0.5 * a - 0.2 * a * a + 0.3 * a * b + 0.4 * b + 0.1 * b * b;
      },
      1);
}

// Output error: x(t) = 1.5 x(t−1) − 0.7 x(t−2) + u(t−1) + 0.5 u(t−2), y = x + v,
// v ~ N(0, σ²) white. *clean (optional) receives x.
inline IoSequence OutputError(int n, uint64_t seed, double noise_std, IoSequence* clean) {
  IoSequence x = Arx(n, seed, 0.0);
  if (clean != nullptr) *clean = x;
  Rng rng(seed + 2000);
  for (int t = 0; t < n; ++t) x.y(0, t) += noise_std * rng.Normal();
  return x;
}

}  // namespace testing
}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_TESTS_LEARNERS_SYSID_TEST_SYSTEMS_H_
