// Multilayer perceptron as MATLAB's newff builds it (docs/design.md §7): any layer sizes
// {n_0 = n_in, n_1, ..., n_L = n_out}, one activation per non-input layer, and
// input/output scaling stored with the model.
//
// Layer l = 1..L computes
//   a_l = f_l(W_l a_{l-1} + b_l),   W_l ∈ R^{n_l x n_{l-1}}, b_l ∈ R^{n_l},
// with a_0 the scaled input and a_L the scaled output. The raw model is
//   y = S_out⁻¹(a_L(S_in(x))).
//
// All weights live in ONE flat vector w (as Drake's MultilayerPerceptron):
// for l = 1..L in order, W_l in COLUMN-MAJOR order followed by b_l, i.e.
//   w[off_l + i + j·n_l]         = W_l(i, j)
//   w[off_l + n_l·n_{l-1} + i]   = b_l(i)
//   off_1 = 0, off_{l+1} = off_l + n_l·(n_{l-1} + 1).
// (Column-major so that each W_l is an Eigen::Map of the flat vector.)
#ifndef DEMOGYM_LEARNERS_MLP_H_
#define DEMOGYM_LEARNERS_MLP_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace demogym {

// Transfer functions, named as in MATLAB:
//   tansig(n) = 2/(1 + e^{-2n}) − 1 (= tanh n, computed as MATLAB does),
//   logsig(n) = 1/(1 + e^{-n}),   purelin(n) = n.
enum class Activation { kTansig, kLogsig, kPurelin };

// "tansig", "logsig", "purelin".
const char* ActivationName(Activation activation);
// Inverse of ActivationName; throws InvalidArgument for any other name.
Activation ParseActivation(const std::string& name);

enum class ScalingKind { kNone, kMapMinMax, kZScore };

// "none", "mapminmax", "zscore".
const char* ScalingKindName(ScalingKind kind);
// Inverse of ScalingKindName; throws InvalidArgument for any other name.
ScalingKind ParseScalingKind(const std::string& name);

// Per-row affine scaling y = (x − offset) ⊙ scale, x = y ⊘ scale + offset.
//   mapminmax (MATLAB): y = 2(x − x_min)/(x_max − x_min) − 1, stored as
//                       offset = (x_min + x_max)/2, scale = 2/(x_max − x_min);
//   zscore (NNSYSID dscale): y = (x − mean)/std, std with N − 1 (as MATLAB's
//                       std), stored as offset = mean, scale = 1/std;
//   none:               offset = 0, scale = 1.
// Rows that are constant over the data (x_max == x_min, std == 0, or a gain
// 2/(x_max − x_min) resp. 1/std above 1e14) pass through unchanged
// (offset = 0, scale = 1), as MATLAB's mapminmax and mapstd do.
struct Scaling {
  ScalingKind kind = ScalingKind::kNone;
  Eigen::VectorXd offset;
  Eigen::VectorXd scale;

  // The identity scaling of dimension `dim`.
  static Scaling Identity(int dim);

  int dim() const { return static_cast<int>(offset.size()); }
  // Applies the scaling to each column of x (dim x N).
  Eigen::MatrixXd Apply(const Eigen::Ref<const Eigen::MatrixXd>& x) const;
  // Inverts the scaling on each column of y (dim x N).
  Eigen::MatrixXd Invert(const Eigen::Ref<const Eigen::MatrixXd>& y) const;
  // Throws InvalidArgument unless offset and scale have size `dim`, are
  // finite and scale has no zeros; `what` names the scaling in the message.
  void Validate(int dim, const std::string& what) const;
};

// Fits a scaling of `kind` to data (dim x N, samples as columns). Throws
// InvalidArgument for empty or non-finite data.
Scaling FitScaling(ScalingKind kind, const Eigen::Ref<const Eigen::MatrixXd>& data);

// Per-layer values of one forward pass with samples as ROWS, kept for the
// backward pass: activations[0] = Xᵀ (N x n_in), activations[l] = a_lᵀ
// (N x n_l). Reusing one tape across calls avoids re-allocations.
struct MlpTape {
  std::vector<Eigen::MatrixXd> activations;
  std::vector<Eigen::MatrixXd> derivatives;    // f_l'(·) as N x n_l, l = 1..L
  std::vector<Eigen::MatrixXd> sensitivities;  // ∂y_k/∂(W_l a_{l-1} + b_l), N x n_l
};

class Mlp {
 public:
  // `layer_sizes` = {n_in, n_1, ..., n_out} (at least two entries, all > 0);
  // `activations` has one entry per non-input layer. Scalings start as the
  // identity and the weights are initialised by InitializeNguyenWidrow(0), as
  // newff initialises at creation. Throws InvalidArgument for bad sizes.
  Mlp(std::vector<int> layer_sizes, std::vector<Activation> activations);

  int num_inputs() const { return layer_sizes_.front(); }
  int num_outputs() const { return layer_sizes_.back(); }
  // Number of non-input layers L.
  int num_layers() const { return static_cast<int>(activations_.size()); }
  const std::vector<int>& layer_sizes() const { return layer_sizes_; }
  const std::vector<Activation>& activations() const { return activations_; }

  int num_weights() const { return static_cast<int>(weights_.size()); }
  const Eigen::VectorXd& weights() const { return weights_; }
  // Throws InvalidArgument on a wrong length or non-finite entries.
  void set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights);
  // Offset of layer l's (1-based) W_l in the flat vector; b_l follows W_l.
  int weight_offset(int layer) const { return offsets_[layer - 1]; }

  const Scaling& input_scaling() const { return input_scaling_; }
  const Scaling& output_scaling() const { return output_scaling_; }
  // Throw InvalidArgument when the scaling does not fit (see Scaling::Validate).
  void set_input_scaling(Scaling scaling);
  void set_output_scaling(Scaling scaling);

  // MATLAB's initnw, seeded: for a tansig/logsig layer with s neurons and r
  // non-constant inputs of range [p_min, p_max] (scaled inputs assumed in
  // [−1, 1]; a hidden layer's inputs span its predecessor's output range,
  // [0, 1] for logsig, [−1, 1] otherwise),
  //   W = 0.7·s^{1/r}·D (D with random unit rows),
  //   b = 0.7·s^{1/r}·linspace(−1, 1, s)·sign(W(:, 1)),
  // mapped from net inputs in [−1, 1] to the active range ([−2, 2] tansig,
  // [−4, 4] logsig) and from inputs in [p_min, p_max] to [−1, 1]. Purelin
  // layers get W, b ~ U(−1, 1) (MATLAB's rands).
  void InitializeNguyenWidrow(uint64_t seed);
  // As above with the scaled inputs' ranges given (n_in x 2, [min max] rows);
  // rows with min == max get zero weights.
  void InitializeNguyenWidrow(uint64_t seed, const Eigen::Ref<const Eigen::MatrixXd>& input_range);

  // Network on already-scaled inputs, samples as columns: x (n_in x N) →
  // *y (n_out x N).
  void Forward(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::MatrixXd* y) const;
  // y = S_out⁻¹(net(S_in(x))) for one raw input.
  Eigen::VectorXd Predict(const Eigen::Ref<const Eigen::VectorXd>& raw_input) const;
  // Predict for raw inputs as columns (n_in x N → n_out x N).
  Eigen::MatrixXd PredictBatch(const Eigen::Ref<const Eigen::MatrixXd>& raw_inputs) const;

  // Jacobian of the scaled-space outputs w.r.t. the flat weights for the
  // samples x (n_in x N, scaled): *jacobian is (N·n_out) x num_weights with
  //   row n·n_out + k = ∂y_k(x_n)/∂w,
  // by backpropagation. *y (optional) receives the outputs (n_out x N).
  void Jacobian(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::MatrixXd* jacobian,
                Eigen::MatrixXd* y = nullptr) const;

  // The two halves of Jacobian, for callers that accumulate JᵀJ blockwise:
  // Record runs the forward pass on x (n_in x N, scaled) into *tape; the
  // outputs are tape->activations.back() (N x n_out).
  void Record(const Eigen::Ref<const Eigen::MatrixXd>& x, MlpTape* tape) const;
  // *jacobian (N x num_weights) gets row n = ∂y_k(x_n)/∂w for output k of the
  // samples recorded in *tape:
  //   δ_L = f_L' ⊙ e_k,  δ_{l-1} = f_{l-1}' ⊙ (W_lᵀ δ_l),
  //   ∂y_k/∂W_l(i, j) = δ_l(i)·a_{l-1}(j),  ∂y_k/∂b_l(i) = δ_l(i).
  void OutputJacobian(int k, MlpTape* tape, Eigen::MatrixXd* jacobian) const;

 private:
  std::vector<int> layer_sizes_;
  std::vector<Activation> activations_;
  std::vector<int> offsets_;  // offsets_[l-1] = off_l
  Eigen::VectorXd weights_;
  Scaling input_scaling_;
  Scaling output_scaling_;
};

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_MLP_H_
