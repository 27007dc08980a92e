#include "proto/policy_wire.h"

#include <algorithm>
#include <string>

#include "core/status.h"
#include "proto/wire.h"

namespace demogym {
namespace {

void ScalingToWire(const Scaling& s, v1::Scaling* out) {
  out->set_kind(ScalingKindName(s.kind));
  out->mutable_offset()->Assign(s.offset.data(), s.offset.data() + s.offset.size());
  out->mutable_scale()->Assign(s.scale.data(), s.scale.data() + s.scale.size());
}

Scaling ScalingFromWire(const v1::Scaling& s, int dim, const std::string& what) {
  Scaling out;
  out.kind = ParseScalingKind(s.kind().empty() ? "none" : s.kind());
  if (s.offset_size() == 0 && s.scale_size() == 0) return Scaling::Identity(dim);
  out.offset = Eigen::Map<const Eigen::VectorXd>(s.offset().data(), s.offset_size());
  out.scale = Eigen::Map<const Eigen::VectorXd>(s.scale().data(), s.scale_size());
  out.Validate(dim, what);
  return out;
}

// the most weights the Mlp implementation takes (learners/mlp.cc)
constexpr int64_t kMlpMaxWeights = int64_t{1} << 28;

}  // namespace

int64_t DeclaredPolicyWeights(const v1::Mlp& mlp, int64_t cap) {
  // each term n_l·(n_{l−1} + 1) < 2^32·(2^32 + 1) fits in uint64; the sum saturates at cap + 1
  const auto& sizes = mlp.layer_sizes();
  if (sizes.size() < 2) {
    throw InvalidArgument("Mlp.layer_sizes needs an input and an output layer at least, got " +
                          std::to_string(sizes.size()) + " sizes");
  }
  const uint64_t limit = static_cast<uint64_t>(std::max<int64_t>(cap, 0));
  uint64_t total = 0;
  for (int l = 1; l < sizes.size(); ++l) {
    const uint64_t term =
        static_cast<uint64_t>(sizes[l]) * (static_cast<uint64_t>(sizes[l - 1]) + 1);
    if (term > limit - total) return static_cast<int64_t>(limit) + 1;
    total += term;
  }
  return static_cast<int64_t>(total);
}

void PolicyToWire(const Policy& policy, v1::Mlp* out) {
  const Mlp& net = policy.net;
  out->Clear();
  for (int n : net.layer_sizes()) out->add_layer_sizes(static_cast<uint32_t>(n));
  for (Activation a : net.activations()) out->add_activations(ActivationName(a));
  out->mutable_weights()->Assign(net.weights().data(), net.weights().data() + net.num_weights());
  ScalingToWire(net.input_scaling(), out->mutable_input_scaling());
  ScalingToWire(net.output_scaling(), out->mutable_output_scaling());
  out->set_env_id(policy.env_id);
  for (const std::string& n : policy.observation_layout) out->add_observation_layout(n);
  for (const std::string& n : policy.action_layout) out->add_action_layout(n);
  OptionsToWire(policy.observation_options, out->mutable_observation_options());
}

Policy PolicyFromWire(const v1::Mlp& mlp) {
  // the declared size first: no network is built for weights the message does not carry
  const int64_t declared = DeclaredPolicyWeights(mlp, kMlpMaxWeights);
  if (declared > kMlpMaxWeights) {
    throw InvalidArgument("Mlp.layer_sizes declare more than " + std::to_string(kMlpMaxWeights) +
                          " weights, too many for this implementation");
  }
  if (mlp.weights_size() != declared) {
    throw InvalidArgument("Mlp.weights has " + std::to_string(mlp.weights_size()) +
                          " values; its layer_sizes need " + std::to_string(declared) +
                          " (n_l·(n_{l-1} + 1) per layer)");
  }
  std::vector<int> sizes(mlp.layer_sizes().begin(), mlp.layer_sizes().end());
  std::vector<Activation> activations;
  for (const std::string& a : mlp.activations()) activations.push_back(ParseActivation(a));
  Mlp net(sizes, activations);  // validates the sizes
  net.set_weights(Eigen::Map<const Eigen::VectorXd>(mlp.weights().data(), mlp.weights_size()));
  net.set_input_scaling(ScalingFromWire(mlp.input_scaling(), net.num_inputs(), "input_scaling"));
  net.set_output_scaling(
      ScalingFromWire(mlp.output_scaling(), net.num_outputs(), "output_scaling"));
  Policy policy(std::move(net));
  policy.env_id = mlp.env_id();
  policy.observation_layout.assign(mlp.observation_layout().begin(),
                                   mlp.observation_layout().end());
  policy.action_layout.assign(mlp.action_layout().begin(), mlp.action_layout().end());
  policy.observation_options = OptionsFromWire(mlp.observation_options());
  PolicyToJson(policy);  // checks the layouts against the sizes
  return policy;
}

PolicyController::PolicyController(Policy policy, const EnvSpec& env)
    : policy_(std::move(policy)),
      features_(policy_.observation_layout, env.observation_space.names),
      history_(features_.history_steps(), env.observation_space.dim()) {
  if (!policy_.env_id.empty() && policy_.env_id != env.id) {
    throw InvalidArgument("the policy was trained on " + policy_.env_id + ", not " + env.id +
                          "; evaluate it on " + policy_.env_id);
  }
  if (features_.size() != policy_.net.num_inputs()) {
    throw InvalidArgument("policy input size " + std::to_string(policy_.net.num_inputs()) +
                          " differs from its observation layout (" +
                          std::to_string(features_.size()) + " names)");
  }
  if (policy_.net.num_outputs() != env.action_space.dim()) {
    throw InvalidArgument("policy output size " + std::to_string(policy_.net.num_outputs()) +
                          " differs from " + env.id + "'s action size " +
                          std::to_string(env.action_space.dim()));
  }
  x_.resize(features_.size());
}

void PolicyController::Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
                           Eigen::Ref<Eigen::VectorXd> action) {
  if (features_.history_steps() == 1) {
    features_.Compute(obs, x_);
  } else {
    history_.Push(obs);
    features_.ComputeAt(history_.rows(), history_.current(), x_);
  }
  action = policy_.net.Predict(x_);
}

void PolicyController::Reset(uint64_t episode_seed) {
  (void)episode_seed;
  history_.Clear();
}

}  // namespace demogym
