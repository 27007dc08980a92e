// Identification models (docs/design.md §7; seeds 000, 002, 003): a static unit g
// (learners/sysid/units.h: MLP, LNU, QNU) or an Elman network on the
// regressors of learners/sysid/regressors.h, one MISO model per output, in
// one of three structures:
//   ARX    (series-parallel; NNARX, static/dynamic LNU and QNU)
//            ŷ_i(t) = g_i(φ_i(t)),  φ from measured y and u;
//   ARMAX  (NNARMAX, seed 000)  φ adds the residuals ε_i(t−1..t−nc),
//            ε_i(t) = y_i(t) − ŷ_i(t), ε(t) = 0 before t0;
//   OE     (parallel / recurrent; NNOE, the "dynamic" recurrent units of
//            seed 003)  φ holds the model's own past outputs ŷ(t−τ) in place
//            of y(t−τ); measured values only before t0.
// "Static" units are na = 0 (ŷ from input lags alone), "dynamic" ones have
// na > 0 (seed 003's §3).
//
// Signals are scaled to zero mean / unit variance (seed 000, NNSYSID's
// dscale; std with N − 1) with the scalings fitted on the estimation data and
// stored with the model; every network works in the scaled space and the
// predictions are scaled back. The residual lags are scaled residuals.
//
// Training (FitModel), criterion as seed 000 eq. (35),
//   W_N = 1/(2M) [ Σ ε² + D‖w‖² ]   over t ≥ max(t0, skip):
//   ARX + MLP     learners/levenberg_marquardt.h per output (trainlm);
//   ARX + LNU/QNU LM on ŷ = F w (F = the unit's features): linear in w;
//   ARMAX, OE     an ARX fit first (residual inputs 0) as the start, its
//                 residual weights then set to 0, then LM on the prediction
//                 errors of the recursive predictor over all outputs jointly,
//                 with the recurrent Jacobian (real-time recurrent learning):
//                   dŷ_i(t)/dw = ∂g_i/∂w + Σ_j ∂g_i/∂φ_j · dφ_j/dw,
//                   OE:    dφ/dw = dŷ_l(t−τ)/dw    for φ_j = ŷ_l(t−τ), t−τ ≥ t0,
//                   ARMAX: dφ/dw = −dŷ_i(t−τ)/dw   for φ_j = ε_i(t−τ), t−τ ≥ t0.
//                 The residuals are thus recomputed from the current model at
//                 every LM evaluation (stronger than seed 000's "recompute
//                 once per epoch"); truncated_jacobian = true drops the Σ
//                 term, seed 003's BPTT variant ("recurrent derivatives
//                 neglected"). ARMAX weights are kept with
//                 ResidualGainBound ≤ residual_gain_limit (default 0.9): the
//                 residual-lag weights are scaled down when it is exceeded;
//   Elman         traingdx with BPTT (learners/sysid/elman.h), per output.
#ifndef DEMOGYM_LEARNERS_SYSID_MODEL_H_
#define DEMOGYM_LEARNERS_SYSID_MODEL_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "learners/levenberg_marquardt.h"
#include "learners/mlp.h"
#include "learners/sysid/elman.h"
#include "learners/sysid/regressors.h"
#include "learners/sysid/units.h"

namespace demogym {
namespace sysid {

enum class Structure { kArx, kArmax, kOe };

// "arx", "armax", "oe".
const char* StructureName(Structure structure);
Structure ParseStructure(const std::string& name);

// The CLI's model names: nnarx = (mlp, arx), nnarmax = (mlp, armax),
// nnoe = (mlp, oe), lnu = (lnu, arx), qnu = (qnu, arx), elman = (elman, arx).
struct ModelType {
  UnitKind unit = UnitKind::kMlp;
  Structure structure = Structure::kArx;
};
ModelType ParseModelName(const std::string& name);
// "nnarx", ..., or "lnu-oe" etc. for combinations without a short name.
std::string ModelName(const ModelType& type);

class SysidModel {
 public:
  // Units start at their seed-0 initialisation; scalings are the identity.
  SysidModel(ModelType type, ModelOrders orders, int num_inputs, int num_outputs,
             std::vector<int> hidden);

  const ModelType& type() const { return type_; }
  const ModelOrders& orders() const { return orders_; }
  int num_inputs() const { return num_inputs_; }
  int num_outputs() const { return num_outputs_; }
  int num_regressors() const { return orders_.regressor_size(num_inputs_, num_outputs_); }
  const std::vector<int>& hidden() const { return hidden_; }

  // One unit (or Elman network) per output.
  const std::vector<MisoUnit>& units() const { return units_; }
  std::vector<MisoUnit>* mutable_units() { return &units_; }
  const std::vector<ElmanNetwork>& elman() const { return elman_; }
  std::vector<ElmanNetwork>* mutable_elman() { return &elman_; }
  int num_weights() const;

  const Scaling& input_scaling() const { return input_scaling_; }
  const Scaling& output_scaling() const { return output_scaling_; }
  void set_scalings(Scaling input, Scaling output);

  std::vector<std::string> input_names;  // optional, for the model file
  std::vector<std::string> output_names;

  // Predictions in raw units (n_y x N) for one sequence; columns t < t0 are
  // the measured outputs (initial conditions).
  //   horizon = 1: one-step-ahead ŷ(t|t−1): measured y in φ (ARX, ARMAX,
  //                with the predictor's own residual recursion; Elman with
  //                its hidden recursion); for OE the simulation itself (an
  //                output-error model has no noise model to predict with);
  //   horizon = k: ŷ(t|t−k): measured data up to o = max(t − k, t0 − 1), the
  //                model's predictions for o < τ < t, residuals after o set to
  //                0 (their expectation), the Elman state taken at o from the
  //                one-step run. k = 1 runs the same code as k > 1 and gives
  //                the one-step predictions;
  //   horizon = 0: free-run simulation: predictions fed back from t0 on,
  //                residuals 0.
  Eigen::MatrixXd Predict(const IoSequence& sequence, int horizon) const;

  // g_i on a RAW regressor (the layout of regressors.h, residual lags in the
  // output's units), in the output's units: for reading linear coefficients
  // off a model by differences. Not for Elman models.
  double EvaluateRegressor(int output, const Eigen::Ref<const Eigen::VectorXd>& raw_phi) const;

  // Scaled-space sequence.
  IoSequence Scale(const IoSequence& raw) const;

 private:
  ModelType type_;
  ModelOrders orders_;
  int num_inputs_;
  int num_outputs_;
  std::vector<int> hidden_;
  std::vector<MisoUnit> units_;
  std::vector<ElmanNetwork> elman_;
  Scaling input_scaling_;
  Scaling output_scaling_;
};

struct SysidOptions {
  ModelType type;
  ModelOrders orders;
  std::vector<int> hidden = {5};  // MLP tansig hidden layers (empty = linear); Elman: {H}
  int epochs = 300;               // LM epochs (each stage) or traingdx epochs
  double weight_decay = 0.0;      // D of eq. (35); seed 000 used 1e-3
  int skip = 0;                   // first samples of every sequence out of the criterion
  uint64_t seed = 0;              // initial weights of output i use seed + i
  bool truncated_jacobian = false;
  // NNARX MLP (series-parallel LM): this fraction of the estimation
  // regressors is held out by a seeded random split (seed) for trainlm's
  // early stopping (max_fail = 6, the best held-out epoch's weights kept);
  // 0 = none. The other models and stages ignore it.
  double validation_fraction = 0.0;
  // ARMAX: the bound of ResidualGainBound is kept at most this (> 0) during
  // and after the recurrent training, so that the predictor's residual
  // recursion is a contraction; 0 = unconstrained. Not applied to QNU units.
  double residual_gain_limit = 0.9;
  double goal = 0.0;       // MSE goal in scaled units (LM and traingdx)
  double min_grad = 1e-7;  // LM
  GdxOptions gdx;          // Elman; its epochs and goal are taken from above
  // Progress: stage ("arx y0", "recurrent", "elman y1", ...), epoch, mse.
  std::function<void(const std::string& stage, int epoch, double mse)> on_epoch;
};

struct FitReport {
  std::vector<std::string> stages;  // one entry per training run
  std::vector<int> epochs;
  std::vector<std::string> stop_reasons;
  std::vector<double> mse_final;  // scaled units, per stage
  int num_samples = 0;            // samples in the criterion (per output)
  double seconds = 0.0;
};

// A bound on the gain of output i's residual recursion, valid for every
// regressor: Σ_τ sup |∂g_i/∂ε_i(t−τ)| ≥ the Lipschitz constant of
// ε_i(t) = y_i(t) − g_i(φ(t), ε_i(t−1..t−nc)) in the residual lags (scaled
// units). MLP: |W_L|·…·|W_2|·|W_1(:, j)| summed over the residual columns j
// (tansig, logsig and purelin slopes are at most 1); LNU: Σ|w_j|; QNU: +inf
// (quadratic in ε); 0 without residual lags. Below 1 the recursion forgets its
// start exponentially and |ε(t)| ≤ max|y − g(φ, 0)| / (1 − bound): the
// one-step predictor cannot run away or lock onto a second fixed point.
double ResidualGainBound(const SysidModel& model, int output);

// The residuals ŷ − y (scaled, t ≥ max(t0, skip), outputs interleaved) of
// an ARMAX or OE model's recursive predictor on SCALED data at the flat
// weights w (the units' weights concatenated in output order), and, when
// jacobian is not null, the recurrent Jacobian FitModel trains with. For
// checks against finite differences.
void RecurrentResiduals(const SysidModel& model, const std::vector<IoSequence>& scaled, int skip,
                        bool truncated, const Eigen::VectorXd& weights, Eigen::VectorXd* residuals,
                        Eigen::MatrixXd* jacobian);

// Scales, initialises (seeded) and trains a model on the estimation data.
// Throws InvalidArgument for bad data (ValidateSequences) or options.
SysidModel FitModel(const std::vector<IoSequence>& data, const SysidOptions& options,
                    FitReport* report = nullptr);

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_MODEL_H_
