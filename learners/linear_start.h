// A start for Levenberg-Marquardt at the least-squares linear map of the data
// (docs/decisions.md "FlexArm imitation: a linear start"). For a teacher
// whose law is nearly linear in the inputs (an LQG on its observer's
// estimate), a Nguyen-Widrow start lets LM spend the hidden units on the
// saturated transients and leaves offsets near the goal, where the linear
// fit alone is exact enough; starting at the linear fit keeps it.
//
// For a net {n_in, h, n_out} (tansig hidden layer, purelin output, h >=
// n_out) on scaled samples x (n_in x N) and targets y (n_out x N):
//   [A c] = argmin_{A,c} Σ_n ||y_n − A x_n − c||²   (the normal equations,
//           a ridge of 1e-12 of their trace against constant rows),
//   hidden unit k < n_out:  W1(k,:) = ε_k A_k,  b1(k) = ε_k c_k,
//   W2(k,k) = 1/ε_k, W2(j,k) = 0 for j != k,  b2 = 0,
// with ε_k = 0.1 / max_n |A_k x_n + c_k|, so that
//   y_k = tanh(ε_k z_k)/ε_k = z_k (1 − (ε_k z_k)²/3 + …)
// is within 0.34 % of the linear fit z_k = A_k x + c_k on every sample. The
// other hidden units keep their input weights (the caller's Nguyen-Widrow
// draw) with zero output weights, so the start's outputs are the linear
// fit's and LM grows the nonlinear part from there.
#ifndef DEMOGYM_LEARNERS_LINEAR_START_H_
#define DEMOGYM_LEARNERS_LINEAR_START_H_

#include <Eigen/Core>

#include "learners/mlp.h"

namespace demogym {

// Sets *net's weights as above. Throws InvalidArgument unless *net has one
// tansig hidden layer of at least n_out units and a purelin output, and x, y
// have its input and output sizes and the same number (>= 1) of samples.
void StartAtLinearFit(const Eigen::Ref<const Eigen::MatrixXd>& x,
                      const Eigen::Ref<const Eigen::MatrixXd>& y, Mlp* net);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_LINEAR_START_H_
