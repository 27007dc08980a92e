// A policy on the wire: demogym.v1.Mlp <-> Policy (learners/policy_file.h).
#ifndef DEMOGYM_PROTO_POLICY_CONVERSION_H_
#define DEMOGYM_PROTO_POLICY_CONVERSION_H_

#include <cstdint>

#include "learners/policy_file.h"
#include "proto/demogym.pb.h"

namespace demogym {

void PolicyToWire(const Policy& policy, v1::Mlp* out);
// The number of weights the layer sizes {n_0, ..., n_L} of `mlp` declare,
//   W = Σ_{l=1..L} n_l·(n_{l−1} + 1),
// from the sizes alone (nothing is allocated), or `cap` + 1 as soon as the
// sum exceeds `cap` (no overflow for any uint32 sizes). Throws
// InvalidArgument for fewer than two layers.
int64_t DeclaredPolicyWeights(const v1::Mlp& mlp, int64_t cap);
// Throws InvalidArgument naming the field for sizes that do not fit (the
// weights must number what the layer sizes declare, checked before the
// network is built) or non-finite numbers.
Policy PolicyFromWire(const v1::Mlp& mlp);

}  // namespace demogym

#endif  // DEMOGYM_PROTO_POLICY_CONVERSION_H_
