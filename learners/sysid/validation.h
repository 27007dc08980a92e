// Validation of identified models (seeds 000, 002, 003): predictions,
// error measures and the correlation tests of Billings & Zhu (seed 002 eq. (6)).
#ifndef DEMOGYM_LEARNERS_SYSID_VALIDATION_H_
#define DEMOGYM_LEARNERS_SYSID_VALIDATION_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "learners/sysid/model.h"
#include "learners/sysid/regressors.h"

namespace demogym {
namespace sysid {

// Raw-unit predictions of one sequence (n_y x N), see SysidModel::Predict;
// the first t0 columns are the measured initial conditions.
Eigen::MatrixXd PredictOneStep(const SysidModel& model, const IoSequence& sequence);
// ŷ(t|t−k), k ≥ 1; k = 1 equals PredictOneStep.
Eigen::MatrixXd PredictKStep(const SysidModel& model, const IoSequence& sequence, int k);
// Free run from the measured initial conditions.
Eigen::MatrixXd Simulate(const SysidModel& model, const IoSequence& sequence);

// Per output, over the samples given (measured and predicted n_y x M):
//   SSE = Σ (y − ŷ)²  (seed 003 eq. (17)),   MSE = SSE/M,
//   R²  = 1 − SSE / Σ (y − ȳ)²  (seed 003 eq. (18); −inf… 1, NaN if y is constant).
struct FitMetrics {
  Eigen::VectorXd mse;
  Eigen::VectorXd sse;
  Eigen::VectorXd r2;
  int samples = 0;
};
FitMetrics ComputeMetrics(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                          const Eigen::Ref<const Eigen::MatrixXd>& predicted);

// The samples t ≥ first of every sequence, side by side (n x Σ(N − first)).
Eigen::MatrixXd StackFrom(const std::vector<Eigen::MatrixXd>& parts, int first);

// Correlation tests. With a' = a − ā and
//   r_ab(τ) = Σ_t a'(t − τ) b'(t) / √(Σ a'² Σ b'²),
// over the residual ε (one output) and each input u_j:
//   "ee"     r_εε(τ),             τ = 1..L      (δ(τ): τ = 0 excluded)
//   "ue"     r_uε(τ),             τ = −L..L
//   "u2e"    r_{u²'ε}(τ),         τ = −L..L     u²' = u² − mean(u²)
//   "u2e2"   r_{u²'ε²'}(τ),       τ = −L..L     ε²' = ε² − mean(ε²)
//   "e_eu"   r_{ε(εu)}(τ) = r between ε(t) and (εu)(t − 1 − τ), τ = 0..L
// each compared with the 95 % band ±1.96/√N. A test passes when at most
// max_outside_fraction of its lags (over all inputs) lie outside the band
// (default 0.1: a white residual puts 5 % outside on average, and with 20
// lags "none outside" would fail white noise in 64 % of the cases).
struct CorrelationOptions {
  int max_lag = 20;  // L (seed 002: "a range of 20")
  double max_outside_fraction = 0.1;
};

struct CorrelationTest {
  std::string name;  // "ee", "ue", "u2e", "u2e2", "e_eu"
  int input = -1;    // input index for the u tests (-1 for "ee")
  std::vector<int> lags;
  std::vector<double> values;
  double band = 0.0;  // 1.96/√N
  int outside = 0;    // lags with |r| > band
  double max_abs = 0.0;
  bool pass = false;
};

struct CorrelationReport {
  std::vector<CorrelationTest> tests;  // ee, then per input ue, u2e, u2e2, e_eu
  // Verdict per test name over all inputs (the fraction counts every lag).
  std::vector<std::string> names;
  std::vector<bool> verdicts;
  bool pass = false;  // all five
  int samples = 0;
};

// ε (N) and the inputs (n_u x N); N must exceed max_lag + 1. Throws
// InvalidArgument for bad sizes, a constant residual or options.
CorrelationReport CorrelationTests(const Eigen::Ref<const Eigen::VectorXd>& residual,
                                   const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                   const CorrelationOptions& options = {});

// r_ab(τ) as above (a, b of equal length N > |τ|).
double NormalisedCorrelation(const Eigen::Ref<const Eigen::VectorXd>& a,
                             const Eigen::Ref<const Eigen::VectorXd>& b, int tau);

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_VALIDATION_H_
