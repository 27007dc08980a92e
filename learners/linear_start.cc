#include "learners/linear_start.h"

#include <Eigen/Cholesky>
#include <string>

#include "core/status.h"

namespace demogym {

void StartAtLinearFit(const Eigen::Ref<const Eigen::MatrixXd>& x,
                      const Eigen::Ref<const Eigen::MatrixXd>& y, Mlp* net) {
  const std::vector<int>& sizes = net->layer_sizes();
  if (sizes.size() != 3 || net->activations()[0] != Activation::kTansig ||
      net->activations()[1] != Activation::kPurelin) {
    throw InvalidArgument(
        "the linear start needs one tansig hidden layer and a purelin output; "
        "use init nguyen-widrow for other nets");
  }
  const int n_in = sizes[0], h = sizes[1], n_out = sizes[2];
  if (h < n_out) {
    throw InvalidArgument("the linear start needs at least as many hidden units as outputs (" +
                          std::to_string(n_out) + "), got " + std::to_string(h));
  }
  if (x.rows() != n_in || y.rows() != n_out || x.cols() != y.cols() || x.cols() < 1) {
    throw InvalidArgument("the linear start's samples do not fit the net's inputs and outputs");
  }

  // normal equations of [A c] on x̃ = [x; 1]
  const int n = static_cast<int>(x.cols());
  Eigen::MatrixXd xt(n_in + 1, n);
  xt.topRows(n_in) = x;
  xt.row(n_in).setOnes();
  Eigen::MatrixXd gram(n_in + 1, n_in + 1);
  gram.noalias() = xt * xt.transpose();
  gram.diagonal().array() += 1e-12 * gram.trace();
  Eigen::MatrixXd rhs(n_in + 1, n_out);
  rhs.noalias() = xt * y.transpose();
  const Eigen::MatrixXd theta = gram.ldlt().solve(rhs);  // (n_in + 1) x n_out: [Aᵀ; cᵀ]
  Eigen::MatrixXd z(n_out, n);
  z.noalias() = theta.transpose() * xt;

  Eigen::VectorXd w = net->weights();
  const int w1 = net->weight_offset(1), b1 = w1 + h * n_in;
  const int w2 = net->weight_offset(2), b2 = w2 + n_out * h;
  for (int j = 0; j < h; ++j) {
    for (int k = 0; k < n_out; ++k) w[w2 + k + j * n_out] = 0.0;  // W2(k, j)
  }
  for (int k = 0; k < n_out; ++k) {
    const double peak = z.row(k).cwiseAbs().maxCoeff();
    const double eps = peak > 0 ? 0.1 / peak : 1.0;
    for (int i = 0; i < n_in; ++i) w[w1 + k + i * h] = eps * theta(i, k);  // W1(k, i)
    w[b1 + k] = eps * theta(n_in, k);
    w[w2 + k + k * n_out] = 1.0 / eps;
    w[b2 + k] = 0.0;
  }
  net->set_weights(w);
}

}  // namespace demogym
