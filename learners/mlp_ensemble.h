// An ensemble of MLPs as one MLP (the benchmark's bc-ensemble learner,
// docs/design.md §8.8): K nets of the same layer sizes and activations, each
// with its own input and output scalings, whose outputs are averaged,
//   y(x) = (1/K) sum_k S_out,k^-1(net_k(S_in,k(x))),
// are exactly one net with K times the hidden units, provided the output
// layer is purelin: the input scalings fold into the first layer
// (W_k diag(s_k), b_k - W_k (s_k o_k)), the hidden layers sit side by side
// (block diagonal), and the output layer holds W_L,k / (K s_out,k) with the
// bias sum_k (b_L,k / s_out,k + o_out,k) / K; both scalings of the result
// are the identity. The server runs it as any policy; its actions equal the
// average of the members' to rounding.
#ifndef DEMOGYM_LEARNERS_MLP_ENSEMBLE_H_
#define DEMOGYM_LEARNERS_MLP_ENSEMBLE_H_

#include <vector>

#include "learners/mlp.h"

namespace demogym {

// InvalidArgument for no members, members of different layer sizes or
// activations, or an output layer that is not purelin.
Mlp AverageEnsemble(const std::vector<Mlp>& members);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_MLP_ENSEMBLE_H_
