#include "learners/sysid/regressors.h"

#include <algorithm>
#include <string>

#include "core/status.h"

namespace demogym {
namespace sysid {

int ModelOrders::first_sample() const { return std::max({na, nk + nb - 1, nc, 0}); }

int ModelOrders::regressor_size(int num_inputs, int num_outputs) const {
  return num_outputs * na + num_inputs * nb + nc;
}

void ValidateOrders(const ModelOrders& orders, int num_inputs, int num_outputs) {
  if (orders.na < 0 || orders.nb < 0 || orders.nk < 0 || orders.nc < 0) {
    throw InvalidArgument("model orders must be >= 0, got na = " + std::to_string(orders.na) +
                          ", nb = " + std::to_string(orders.nb) + ", nk = " +
                          std::to_string(orders.nk) + ", nc = " + std::to_string(orders.nc));
  }
  if (num_outputs < 1) throw InvalidArgument("identification needs at least one output");
  if (orders.nb > 0 && num_inputs < 1) {
    throw InvalidArgument("nb = " + std::to_string(orders.nb) +
                          " input lags but the data have no inputs; set nb = 0 for a time series");
  }
  if (orders.regressor_size(num_inputs, num_outputs) == 0) {
    throw InvalidArgument("the regressor is empty (na = nb = nc = 0); give na or nb > 0");
  }
}

void ValidateSequences(const std::vector<IoSequence>& sequences, const ModelOrders& orders,
                       int skip, int num_inputs, int num_outputs) {
  if (sequences.empty()) throw InvalidArgument("no data: give at least one input/output sequence");
  if (num_inputs < 0) num_inputs = static_cast<int>(sequences[0].u.rows());
  if (num_outputs < 0) num_outputs = static_cast<int>(sequences[0].y.rows());
  ValidateOrders(orders, num_inputs, num_outputs);
  if (skip < 0) throw InvalidArgument("skip must be >= 0, got " + std::to_string(skip));
  const int t0 = orders.first_sample();
  for (size_t s = 0; s < sequences.size(); ++s) {
    const IoSequence& q = sequences[s];
    const std::string name = "sequence " + std::to_string(s);
    if (q.y.cols() == 0) throw InvalidArgument(name + " is empty (no samples)");
    if (q.u.cols() != q.y.cols()) {
      throw InvalidArgument(name + " has " + std::to_string(q.u.cols()) + " input samples but " +
                            std::to_string(q.y.cols()) +
                            " output samples; give one input column per output column");
    }
    if (q.u.rows() != num_inputs || q.y.rows() != num_outputs) {
      throw InvalidArgument(name + " has " + std::to_string(q.u.rows()) + " inputs and " +
                            std::to_string(q.y.rows()) + " outputs, expected " +
                            std::to_string(num_inputs) + " and " + std::to_string(num_outputs));
    }
    if (!q.u.allFinite() || !q.y.allFinite()) {
      throw InvalidArgument(name + " has non-finite values; drop or fix such samples");
    }
    if (q.size() <= t0) {
      throw InvalidArgument(name + " has " + std::to_string(q.size()) +
                            " samples but the lags (na = " + std::to_string(orders.na) + ", nb = " +
                            std::to_string(orders.nb) + ", nk = " + std::to_string(orders.nk) +
                            ", nc = " + std::to_string(orders.nc) + ") need more than " +
                            std::to_string(t0) + "; use smaller lags or longer data");
    }
    if (skip >= q.size()) {
      throw InvalidArgument("skip = " + std::to_string(skip) + " leaves no sample of " + name +
                            " (" + std::to_string(q.size()) + " samples); use a smaller skip");
    }
  }
}

void FillRegressor(const ModelOrders& orders, const Eigen::Ref<const Eigen::MatrixXd>& u,
                   const Eigen::Ref<const Eigen::MatrixXd>& y,
                   const Eigen::Ref<const Eigen::MatrixXd>& e, int output, int t,
                   Eigen::Ref<Eigen::VectorXd> phi) {
  const int p = static_cast<int>(y.rows());
  const int m = static_cast<int>(u.rows());
  int k = 0;
  for (int l = 0; l < p; ++l) {
    for (int tau = 1; tau <= orders.na; ++tau) phi(k++) = y(l, t - tau);
  }
  for (int j = 0; j < m; ++j) {
    for (int tau = 0; tau < orders.nb; ++tau) phi(k++) = u(j, t - orders.nk - tau);
  }
  for (int tau = 1; tau <= orders.nc; ++tau) phi(k++) = e(output, t - tau);
}

void BuildRegressors(const ModelOrders& orders, const std::vector<IoSequence>& sequences, int skip,
                     int output, const std::vector<Eigen::MatrixXd>* residuals,
                     Eigen::MatrixXd* phi, Eigen::MatrixXd* targets) {
  ValidateSequences(sequences, orders, skip);
  const int p = static_cast<int>(sequences[0].y.rows());
  const int m = static_cast<int>(sequences[0].u.rows());
  if (output < 0 || output >= p) {
    throw InvalidArgument("output index " + std::to_string(output) + " out of range [0, " +
                          std::to_string(p) + ")");
  }
  if (residuals != nullptr && residuals->size() != sequences.size()) {
    throw InvalidArgument("give one residual matrix per sequence");
  }
  const int t0 = orders.first_sample();
  const int start = std::max(t0, skip);
  Eigen::Index count = 0;
  for (const IoSequence& q : sequences) count += q.size() - start;
  phi->resize(orders.regressor_size(m, p), count);
  targets->resize(1, count);
  Eigen::Index c = 0;
  for (size_t s = 0; s < sequences.size(); ++s) {
    const IoSequence& q = sequences[s];
    Eigen::MatrixXd zero;
    if (orders.nc > 0 && residuals == nullptr) zero.setZero(p, q.size());
    const Eigen::MatrixXd& e = residuals != nullptr ? (*residuals)[s] : zero;
    if (orders.nc > 0 && (e.rows() != p || e.cols() != q.size())) {
      throw InvalidArgument("residuals of sequence " + std::to_string(s) +
                            " must be n_y x N like its outputs");
    }
    for (int t = start; t < q.size(); ++t, ++c) {
      FillRegressor(orders, q.u, q.y, orders.nc > 0 ? e : q.y, output, t, phi->col(c));
      (*targets)(0, c) = q.y(output, t);
    }
  }
}

}  // namespace sysid
}  // namespace demogym
