// Levenberg–Marquardt training of an Mlp with MATLAB trainlm semantics
// (docs/design.md §7), optionally with NNSYSID's weight decay (seed 000 eq. (35)).
//
// Criterion minimised, on the network's SCALED outputs y (targets t scaled by
// the net's output scaling), over N samples and n_out outputs:
//   W_N(w) = 1/(2N) [ Σ_{n,k} e_{nk}² + D‖w‖² ],   e = y(w) − t.
// Each epoch, with J = ∂e/∂w (N·n_out x num_weights) at the current w:
//   (JᵀJ + D I + μ I) Δw = −(Jᵀe + D w)
// (D = 0 gives trainlm's Δw = −(JᵀJ + μI)⁻¹Jᵀe). The step is tried with the
// current μ; if W_N(w + Δw) < W_N(w) it is taken and μ ← max(μ·μ_dec, 1e-20),
// otherwise μ ← μ·μ_inc and the same epoch retries, until a step succeeds or
// μ > μ_max (which stops training at the next epoch check, "mu_max").
//
// Stopping checks at the start of every epoch, in trainlm's order:
//   "goal"     mse ≤ goal, where mse is the training MSE in the TARGETS' OWN
//              units (after inverting the output scaling),
//                mse = 1/(N·n_out) Σ_{n,k} (e_{nk}/scale_k)²,
//              so that seed 001's goal = actuator noise power [N²] means what
//              it says (the weight-decay term is not part of it);
//   "epochs"   the epoch limit is reached;
//   "min_grad" ‖Jᵀe + D w‖ < min_grad (sum form, scaled outputs, as trainlm's
//              normgX = ‖je‖);
//   "mu_max"   μ > μ_max;
//   "max_fail" with validation data: the validation MSE (target units) has
//              been above its best value for max_fail consecutive epochs
//              (the current MATLAB form; trainlm of 2002 used > max_fail).
// With validation data the weights of the best validation epoch are
// returned, whatever the stop reason (as MATLAB does).
//
// JᵀJ and Jᵀe are accumulated over blocks of samples, never materialising the
// full Jacobian. The samples are cut into a fixed set of chunks that depends
// only on N and num_weights (not on the thread count); each chunk has its own
// accumulator and the chunk sums are added in chunk order, so results are
// bit-identical for any num_threads. A try whose damped matrix is not
// positive definite (Cholesky fails) or whose step is not finite counts as a
// failed try.
#ifndef DEMOGYM_LEARNERS_LEVENBERG_MARQUARDT_H_
#define DEMOGYM_LEARNERS_LEVENBERG_MARQUARDT_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "learners/mlp.h"

namespace demogym {

struct LmOptions {
  int epochs = 500;        // maximum number of steps (MATLAB epochs)
  double goal = 0.0;       // training MSE in target units
  double mu = 1e-3;        // μ0
  double mu_dec = 0.1;     // μ factor after a successful step, in (0, 1)
  double mu_inc = 10.0;    // μ factor after a failed try, > 1
  double mu_max = 1e10;    // stop when μ exceeds this
  double min_grad = 1e-7;  // stop when ‖Jᵀe + D w‖ falls below this
  int max_fail = 6;        // validation failures in a row before stopping
  // Fraction of the samples held out for validation by a seeded random split
  // (0 = none). Must be 0 when explicit validation data is given.
  double validation_fraction = 0.0;
  uint64_t split_seed = 0;
  double weight_decay = 0.0;  // D ≥ 0
  int num_threads = 0;        // 0 = std::thread::hardware_concurrency()
  // Memory for keeping the accepted step's forward passes for the next
  // Jacobian (saves one forward pass per epoch; results are the same either
  // way). 0 disables it.
  double max_cache_bytes = 512e6;
  // Called for epoch 0 (initial weights) and after every step with the
  // training MSE, validation MSE (NaN without validation, both in target
  // units), the μ the next step starts from and ‖Jᵀe + D w‖.
  std::function<void(int epoch, double mse, double val_mse, double mu, double grad_norm)> on_epoch;
};

struct LmResult {
  // Histories indexed by epoch 0..epochs (epoch 0 = initial weights); mu[e]
  // is the μ epoch e's step starts from.
  std::vector<double> mse;      // training MSE, target units
  std::vector<double> val_mse;  // validation MSE, target units (empty without validation)
  std::vector<double> mu;
  std::vector<double> grad_norm;  // ‖Jᵀe + D w‖
  // failed_tries[e] = rejected tries (μ increases) in epoch e's step; the
  // step from e to e + 1 was taken iff mu[e]·μ_inc^{failed_tries[e]} ≤ μ_max.
  std::vector<int> failed_tries;
  int epochs = 0;              // steps attempted
  std::string stop_reason;     // "goal", "epochs", "min_grad", "mu_max", "max_fail"
  int best_epoch = 0;          // epoch whose weights are returned
  double mse_final = 0.0;      // training MSE of the returned weights, target units
  double val_mse_final = 0.0;  // validation MSE of the returned weights (NaN without)
  int num_train = 0;           // samples used for training
  int num_validation = 0;      // samples used for validation
};

// Trains *net in place on raw inputs (n_in x N) and raw targets (n_out x N),
// samples as columns, using the net's stored input/output scalings (fit them
// with FitScaling first) and its current weights as the starting point (call
// InitializeNguyenWidrow for a seeded start). Throws InvalidArgument for
// mismatched sizes, non-finite data or bad options.
LmResult TrainLevenbergMarquardt(Mlp* net, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                 const Eigen::Ref<const Eigen::MatrixXd>& targets,
                                 const LmOptions& options);

// As above with explicit validation data (n_in x V, n_out x V; V = 0 means no
// validation); options.validation_fraction must then be 0.
LmResult TrainLevenbergMarquardt(Mlp* net, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                 const Eigen::Ref<const Eigen::MatrixXd>& targets,
                                 const Eigen::Ref<const Eigen::MatrixXd>& validation_inputs,
                                 const Eigen::Ref<const Eigen::MatrixXd>& validation_targets,
                                 const LmOptions& options);

// Levenberg–Marquardt on any residual vector e(w) ∈ R^M of flat parameters
// w ∈ R^P, for models the Mlp path cannot express (recurrent predictors of
// NNARMAX/NNOE, LNU/QNU; learners/sysid/). Same step, μ schedule, weight
// decay and stopping checks as above ("goal" compares mse = ‖e‖²/M in the
// residuals' own units; no validation split, so no "max_fail"):
//   (JᵀJ + (D + μ)I) Δw = −(Jᵀe + D w),  J = ∂e/∂w (M x P),
// accepted iff ‖e(w + Δw)‖² + D‖w + Δw‖² < ‖e(w)‖² + D‖w‖².
// The callback fills *residuals (M) and, when `jacobian` is not null,
// *jacobian (M x P); it is called with jacobian == nullptr for trial steps.
using ResidualFunction = std::function<void(const Eigen::VectorXd& weights,
                                            Eigen::VectorXd* residuals, Eigen::MatrixXd* jacobian)>;

// Trains *weights in place. options.validation_fraction must be 0 and
// options.num_threads / max_cache_bytes are ignored (the callback owns the
// work). Throws InvalidArgument for bad options, an empty weight vector or a
// callback whose output sizes are inconsistent or not finite at the start.
LmResult TrainLevenbergMarquardtResiduals(Eigen::VectorXd* weights,
                                          const ResidualFunction& residuals,
                                          const LmOptions& options);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_LEVENBERG_MARQUARDT_H_
