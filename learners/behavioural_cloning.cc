#include "learners/behavioural_cloning.h"

#include <algorithm>
#include <chrono>
#include <optional>

#include "core/status.h"
#include "learners/features.h"
#include "learners/linear_start.h"

namespace demogym {

BcResult TrainBehaviouralCloning(const Dataset& dataset, const BcOptions& options) {
  // the inputs: named observation components
  const std::vector<std::string> names =
      dataset.provenance.value("observation_names", std::vector<std::string>());
  std::vector<std::string> inputs = options.inputs.empty() ? names : options.inputs;
  const ObservationFeatures features(inputs, names);
  if (features.size() == 0) throw InvalidArgument("the dataset names no observation components");
  for (int h : options.hidden) {
    if (h < 1) throw InvalidArgument("hidden layer sizes must be >= 1, got " + std::to_string(h));
  }
  if (dataset.total_steps() == 0) throw InvalidArgument("the dataset holds no steps to learn from");

  // samples as columns: observation t -> applied (or teacher) action t
  if (options.target != "applied" && options.target != "teacher") {
    throw InvalidArgument("target must be applied or teacher, got '" + options.target + "'");
  }
  const bool teacher_targets = options.target == "teacher";
  for (const Trajectory& t : dataset.episodes) {
    if (teacher_targets && t.controller_actions.rows() != t.steps() + 1) {
      throw InvalidArgument("target teacher needs infos/teacher_action in every episode");
    }
  }
  const int n_in = features.size();
  const int n_out = dataset.action_space.dim();
  const int n = dataset.total_steps();
  Eigen::MatrixXd x(n_in, n), y(n_out, n);
  int col = 0;
  for (const Trajectory& t : dataset.episodes) {
    for (int s = 0; s < t.steps(); ++s, ++col) {
      features.ComputeAt(t.observations, s, x.col(col));  // lags read the episode's past rows
      y.col(col) =
          teacher_targets ? t.controller_actions.row(s).transpose() : t.actions.row(s).transpose();
    }
  }

  // the net: tansig hidden layers, purelin output, mapminmax scaling
  std::vector<int> sizes = {n_in};
  std::vector<Activation> activations;
  for (int h : options.hidden) {
    sizes.push_back(h);
    activations.push_back(Activation::kTansig);
  }
  sizes.push_back(n_out);
  activations.push_back(Activation::kPurelin);
  if (options.restarts < 1) throw InvalidArgument("restarts must be >= 1");
  if (options.net_init != "nguyen-widrow" && options.net_init != "linear") {
    throw InvalidArgument("net_init must be nguyen-widrow or linear, got '" + options.net_init +
                          "'");
  }
  Mlp prototype(sizes, activations);
  prototype.set_input_scaling(FitScaling(ScalingKind::kMapMinMax, x));
  prototype.set_output_scaling(FitScaling(ScalingKind::kMapMinMax, y));
  if (options.warm_start != nullptr && (options.warm_start->layer_sizes() != sizes ||
                                        options.warm_start->activations() != activations)) {
    throw InvalidArgument(
        "the warm-start net's layers do not match the inputs, hidden "
        "layers and action of this training");
  }

  // train from each start; keep the lowest training MSE
  LmOptions lm;
  lm.epochs = options.epochs;
  lm.goal = options.goal;
  lm.validation_fraction = options.validation_fraction;
  lm.split_seed = options.seed;
  lm.weight_decay = options.weight_decay;
  lm.on_epoch = options.on_epoch;
  // the linear start's samples, scaled as every fresh start scales them
  Eigen::MatrixXd x_scaled, y_scaled;
  if (options.net_init == "linear") {
    x_scaled = prototype.input_scaling().Apply(x);
    y_scaled = prototype.output_scaling().Apply(y);
  }
  const auto start = std::chrono::steady_clock::now();
  std::optional<Mlp> best;
  LmResult training;
  std::vector<double> restart_mse;
  int best_restart = 0;
  for (int r = 0; r < options.restarts; ++r) {
    Mlp net = prototype;
    if (r == 0 && options.warm_start != nullptr) {
      net = *options.warm_start;
    } else {
      net.InitializeNguyenWidrow(options.seed + static_cast<uint64_t>(r));
      if (options.net_init == "linear") StartAtLinearFit(x_scaled, y_scaled, &net);
    }
    LmResult result = TrainLevenbergMarquardt(&net, x, y, lm);
    restart_mse.push_back(result.mse_final);
    if (!best.has_value() || result.mse_final < training.mse_final) {
      best = std::move(net);
      training = std::move(result);
      best_restart = r;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Mlp net = std::move(*best);

  Policy policy(std::move(net));
  policy.env_id = dataset.env_id;
  policy.observation_layout = inputs;
  policy.action_layout = dataset.provenance.value("action_names", std::vector<std::string>());
  if (policy.action_layout.size() != static_cast<size_t>(n_out)) {
    policy.action_layout.clear();
    for (int k = 0; k < n_out; ++k) policy.action_layout.push_back("action_" + std::to_string(k));
  }
  policy.training = {{"method", "behavioural cloning, Levenberg-Marquardt (trainlm)"},
                     {"dataset_id", dataset.dataset_id},
                     {"samples", n},
                     {"hidden", options.hidden},
                     {"epochs", training.epochs},
                     {"goal", options.goal},
                     {"target", options.target},
                     {"seed", options.seed},
                     {"restarts", options.restarts},
                     {"net_init", options.net_init},
                     {"warm_start", options.warm_start != nullptr},
                     {"best_restart", best_restart},
                     {"restart_mse", restart_mse},
                     {"stop_reason", training.stop_reason},
                     {"mse_final", training.mse_final},
                     {"mse_history", training.mse},
                     {"train_seconds", seconds}};
  return BcResult{std::move(policy), std::move(training), seconds, n, best_restart, restart_mse};
}

}  // namespace demogym
