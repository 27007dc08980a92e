#include "learners/sysid/validation.h"

#include <cmath>
#include <limits>
#include <string>

#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

Eigen::VectorXd Centered(const Eigen::Ref<const Eigen::VectorXd>& a) {
  return a.array() - a.mean();
}

// r_ab(τ) of already centred a, b with their norms.
double Correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int tau, double norm) {
  const Eigen::Index n = a.size();
  const Eigen::Index lo = std::max<Eigen::Index>(0, tau);
  const Eigen::Index hi = std::min<Eigen::Index>(n, n + tau);  // t < hi, t − τ < n
  if (hi <= lo) return 0.0;
  // Σ_t a(t − τ) b(t), t = lo..hi−1
  return a.segment(lo - tau, hi - lo).dot(b.segment(lo, hi - lo)) / norm;
}

CorrelationTest Run(const std::string& name, int input, const Eigen::VectorXd& a,
                    const Eigen::VectorXd& b, int lag_lo, int lag_hi, double band, int shift = 0) {
  CorrelationTest test;
  test.name = name;
  test.input = input;
  test.band = band;
  const Eigen::VectorXd ac = Centered(a), bc = Centered(b);
  const double norm = std::sqrt(ac.squaredNorm() * bc.squaredNorm());
  for (int tau = lag_lo; tau <= lag_hi; ++tau) {
    const double r = norm > 0.0 ? Correlation(ac, bc, tau + shift, norm) : 0.0;
    test.lags.push_back(tau);
    test.values.push_back(r);
    test.max_abs = std::max(test.max_abs, std::abs(r));
    if (std::abs(r) > band) ++test.outside;
  }
  return test;
}

}  // namespace

Eigen::MatrixXd PredictOneStep(const SysidModel& model, const IoSequence& sequence) {
  return model.Predict(sequence, 1);
}

Eigen::MatrixXd PredictKStep(const SysidModel& model, const IoSequence& sequence, int k) {
  if (k < 1) throw InvalidArgument("k-step prediction needs k >= 1, got " + std::to_string(k));
  return model.Predict(sequence, k);
}

Eigen::MatrixXd Simulate(const SysidModel& model, const IoSequence& sequence) {
  return model.Predict(sequence, 0);
}

FitMetrics ComputeMetrics(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                          const Eigen::Ref<const Eigen::MatrixXd>& predicted) {
  if (measured.rows() != predicted.rows() || measured.cols() != predicted.cols()) {
    throw InvalidArgument("metrics need measured and predicted values of the same shape");
  }
  if (measured.cols() == 0) throw InvalidArgument("metrics need at least one sample");
  FitMetrics m;
  m.samples = static_cast<int>(measured.cols());
  const Eigen::Index p = measured.rows();
  m.mse.resize(p);
  m.sse.resize(p);
  m.r2.resize(p);
  for (Eigen::Index i = 0; i < p; ++i) {
    const double sse = (measured.row(i) - predicted.row(i)).squaredNorm();
    const double sst = (measured.row(i).array() - measured.row(i).mean()).square().sum();
    m.sse(i) = sse;
    m.mse(i) = sse / static_cast<double>(measured.cols());
    m.r2(i) = sst > 0.0 ? 1.0 - sse / sst : std::numeric_limits<double>::quiet_NaN();
  }
  return m;
}

Eigen::MatrixXd StackFrom(const std::vector<Eigen::MatrixXd>& parts, int first) {
  Eigen::Index n = 0, rows = parts.empty() ? 0 : parts[0].rows();
  for (const Eigen::MatrixXd& p : parts) n += std::max<Eigen::Index>(0, p.cols() - first);
  Eigen::MatrixXd out(rows, n);
  Eigen::Index c = 0;
  for (const Eigen::MatrixXd& p : parts) {
    const Eigen::Index len = std::max<Eigen::Index>(0, p.cols() - first);
    if (len > 0) out.middleCols(c, len) = p.rightCols(len);
    c += len;
  }
  return out;
}

double NormalisedCorrelation(const Eigen::Ref<const Eigen::VectorXd>& a,
                             const Eigen::Ref<const Eigen::VectorXd>& b, int tau) {
  if (a.size() != b.size() || a.size() <= std::abs(tau)) {
    throw InvalidArgument("correlation needs equal lengths longer than the lag");
  }
  const Eigen::VectorXd ac = Centered(a), bc = Centered(b);
  const double norm = std::sqrt(ac.squaredNorm() * bc.squaredNorm());
  return norm > 0.0 ? Correlation(ac, bc, tau, norm) : 0.0;
}

CorrelationReport CorrelationTests(const Eigen::Ref<const Eigen::VectorXd>& residual,
                                   const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                   const CorrelationOptions& options) {
  const Eigen::Index n = residual.size();
  const int lag = options.max_lag;
  if (lag < 1) throw InvalidArgument("max_lag must be >= 1, got " + std::to_string(lag));
  if (!(options.max_outside_fraction >= 0.0 && options.max_outside_fraction < 1.0)) {
    throw InvalidArgument("max_outside_fraction must be in [0, 1)");
  }
  if (n <= lag + 1) {
    throw InvalidArgument("correlation tests over " + std::to_string(lag) +
                          " lags need more than " + std::to_string(lag + 1) + " residuals, got " +
                          std::to_string(n));
  }
  if (inputs.cols() != n) {
    throw InvalidArgument("the inputs have " + std::to_string(inputs.cols()) +
                          " samples but the residual has " + std::to_string(n));
  }
  if (!residual.allFinite() || !inputs.allFinite()) {
    throw InvalidArgument("correlation tests need finite residuals and inputs");
  }
  const Eigen::VectorXd e = residual;
  if ((e.array() - e.mean()).matrix().squaredNorm() == 0.0) {
    throw InvalidArgument("the residual is constant; correlation tests are undefined");
  }
  CorrelationReport report;
  report.samples = static_cast<int>(n);
  const double band = 1.96 / std::sqrt(static_cast<double>(n));
  const Eigen::VectorXd e2 = e.array().square();
  report.tests.push_back(Run("ee", -1, e, e, 1, lag, band));
  for (Eigen::Index j = 0; j < inputs.rows(); ++j) {
    const Eigen::VectorXd u = inputs.row(j).transpose();
    const Eigen::VectorXd u2 = u.array().square();
    const Eigen::VectorXd eu = e.array() * u.array();
    const int ji = static_cast<int>(j);
    report.tests.push_back(Run("ue", ji, u, e, -lag, lag, band));
    report.tests.push_back(Run("u2e", ji, u2, e, -lag, lag, band));
    report.tests.push_back(Run("u2e2", ji, u2, e2, -lag, lag, band));
    // E[ε(t) (εu)(t − 1 − τ)]: a = εu at lag τ + 1, b = ε
    report.tests.push_back(Run("e_eu", ji, eu, e, 0, lag, band, 1));
  }
  report.pass = true;
  for (const char* name : {"ee", "ue", "u2e", "u2e2", "e_eu"}) {
    int outside = 0, count = 0;
    for (const CorrelationTest& t : report.tests) {
      if (t.name != name) continue;
      outside += t.outside;
      count += static_cast<int>(t.lags.size());
    }
    if (count == 0) continue;  // no inputs: only "ee"
    const bool pass = outside <= options.max_outside_fraction * count;
    for (CorrelationTest& t : report.tests) {
      if (t.name == name) t.pass = pass;
    }
    report.names.push_back(name);
    report.verdicts.push_back(pass);
    report.pass = report.pass && pass;
  }
  return report;
}

}  // namespace sysid
}  // namespace demogym
