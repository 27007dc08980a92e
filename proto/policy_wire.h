// A policy on the wire (demogym.v1.Mlp) and as a controller of an env.
#ifndef DEMOGYM_PROTO_POLICY_WIRE_H_
#define DEMOGYM_PROTO_POLICY_WIRE_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "envs/common/env.h"
#include "learners/features.h"
#include "learners/policy_file.h"
#include "proto/demogym.pb.h"
#include "teachers/common/teacher.h"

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

// Runs a policy on an env's observations: computes the features named in
// observation_layout (components, or sin/cos of one, optionally k steps
// back), applies the net with its scalings. A policy with lagged inputs keeps
// the episode's last history_steps observations; Reset forgets them, and the
// first observation fills the history (learners/features.h).
class PolicyController : public Controller {
 public:
  // Throws InvalidArgument when the policy was trained for another env, an
  // input name is not in the env's observation, or the output size differs
  // from the env's action size.
  PolicyController(Policy policy, const EnvSpec& env);
  void Reset(uint64_t episode_seed) override;
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override;

 private:
  Policy policy_;
  ObservationFeatures features_;
  ObservationHistory history_;
  Eigen::VectorXd x_;
};

}  // namespace demogym

#endif  // DEMOGYM_PROTO_POLICY_WIRE_H_
