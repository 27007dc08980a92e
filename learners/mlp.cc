#include "learners/mlp.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

constexpr double kMaxGain = 1e14;  // MATLAB mapminmax/mapstd treat larger gains as constant rows

// Applies f in place to every entry of z.
void Activate(Activation activation, Eigen::MatrixXd* z) {
  switch (activation) {
    case Activation::kTansig:
      // MATLAB's tansig: 2/(1 + e^{-2n}) − 1, vectorised through exp
      z->array() = 2.0 / (1.0 + (-2.0 * z->array()).exp()) - 1.0;
      break;
    case Activation::kLogsig:
      z->array() = 1.0 / (1.0 + (-z->array()).exp());
      break;
    case Activation::kPurelin:
      break;
  }
}

// f'(n) expressed through a = f(n).
void Derivative(Activation activation, const Eigen::MatrixXd& a, Eigen::MatrixXd* d) {
  switch (activation) {
    case Activation::kTansig:
      d->array() = 1.0 - a.array().square();
      break;
    case Activation::kLogsig:
      d->array() = a.array() * (1.0 - a.array());
      break;
    case Activation::kPurelin:
      d->setOnes(a.rows(), a.cols());
      break;
  }
}

std::string SizesString(const std::vector<int>& sizes) {
  std::string s = "{";
  for (size_t i = 0; i < sizes.size(); ++i) s += (i ? ", " : "") + std::to_string(sizes[i]);
  return s + "}";
}

void CheckFinite(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& what) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(m(i, j))) {
        throw InvalidArgument(what + " has a non-finite entry at (" + std::to_string(i) + ", " +
                              std::to_string(j) + "); remove or fix NaN/Inf samples first");
      }
    }
  }
}

}  // namespace

const char* ActivationName(Activation activation) {
  switch (activation) {
    case Activation::kTansig:
      return "tansig";
    case Activation::kLogsig:
      return "logsig";
    case Activation::kPurelin:
      return "purelin";
  }
  return "?";
}

Activation ParseActivation(const std::string& name) {
  if (name == "tansig") return Activation::kTansig;
  if (name == "logsig") return Activation::kLogsig;
  if (name == "purelin") return Activation::kPurelin;
  throw InvalidArgument("unknown activation '" + name + "'; use tansig, logsig or purelin");
}

const char* ScalingKindName(ScalingKind kind) {
  switch (kind) {
    case ScalingKind::kNone:
      return "none";
    case ScalingKind::kMapMinMax:
      return "mapminmax";
    case ScalingKind::kZScore:
      return "zscore";
  }
  return "?";
}

ScalingKind ParseScalingKind(const std::string& name) {
  if (name == "none") return ScalingKind::kNone;
  if (name == "mapminmax") return ScalingKind::kMapMinMax;
  if (name == "zscore") return ScalingKind::kZScore;
  throw InvalidArgument("unknown scaling kind '" + name + "'; use none, mapminmax or zscore");
}

Scaling Scaling::Identity(int dim) {
  Scaling s;
  s.offset = Eigen::VectorXd::Zero(dim);
  s.scale = Eigen::VectorXd::Ones(dim);
  return s;
}

Eigen::MatrixXd Scaling::Apply(const Eigen::Ref<const Eigen::MatrixXd>& x) const {
  if (x.rows() != dim()) {
    throw InvalidArgument("scaling of dimension " + std::to_string(dim()) + " applied to " +
                          std::to_string(x.rows()) + " rows");
  }
  Eigen::MatrixXd y = x.colwise() - offset;
  y.array().colwise() *= scale.array();
  return y;
}

Eigen::MatrixXd Scaling::Invert(const Eigen::Ref<const Eigen::MatrixXd>& y) const {
  if (y.rows() != dim()) {
    throw InvalidArgument("scaling of dimension " + std::to_string(dim()) + " inverted on " +
                          std::to_string(y.rows()) + " rows");
  }
  Eigen::MatrixXd x = y;
  x.array().colwise() /= scale.array();
  x.colwise() += offset;
  return x;
}

void Scaling::Validate(int expected_dim, const std::string& what) const {
  if (offset.size() != expected_dim || scale.size() != expected_dim) {
    throw InvalidArgument(what + " must have offset and scale of size " +
                          std::to_string(expected_dim) + ", got " + std::to_string(offset.size()) +
                          " and " + std::to_string(scale.size()));
  }
  if (!offset.allFinite() || !scale.allFinite()) {
    throw InvalidArgument(what + " has non-finite offset or scale entries");
  }
  for (int i = 0; i < expected_dim; ++i) {
    if (scale[i] == 0.0) {
      throw InvalidArgument(what + " has scale[" + std::to_string(i) + "] = 0 (not invertible)");
    }
  }
}

Scaling FitScaling(ScalingKind kind, const Eigen::Ref<const Eigen::MatrixXd>& data) {
  const int dim = static_cast<int>(data.rows());
  const Eigen::Index n = data.cols();
  if (n == 0) throw InvalidArgument("cannot fit a scaling to data with no samples (0 columns)");
  CheckFinite(data, "scaling data");
  Scaling s = Scaling::Identity(dim);
  s.kind = kind;
  for (int i = 0; i < dim; ++i) {
    double offset = 0.0, scale = 1.0;
    bool constant = false;
    if (kind == ScalingKind::kMapMinMax) {
      // y = 2(x − x_min)/(x_max − x_min) − 1 = (x − mid)·2/(x_max − x_min)
      const double lo = data.row(i).minCoeff();
      const double hi = data.row(i).maxCoeff();
      constant = !(hi > lo);
      offset = 0.5 * lo + 0.5 * hi;
      scale = 2.0 / (hi - lo);
    } else if (kind == ScalingKind::kZScore) {
      const double mean = data.row(i).mean();
      const double ss = (data.row(i).array() - mean).square().sum();
      const double std = n > 1 ? std::sqrt(ss / static_cast<double>(n - 1)) : 0.0;
      constant = !(std > 0.0);
      offset = mean;
      scale = 1.0 / std;
    } else {
      continue;
    }
    // constant rows, and rows MATLAB would blow up by a gain > 1e14, pass
    // through unchanged (mapminmax/mapstd's "fix")
    if (constant || std::abs(scale) > kMaxGain) continue;
    if (!std::isfinite(scale) || scale == 0.0 || !std::isfinite(offset)) {
      throw InvalidArgument("row " + std::to_string(i) +
                            " of the scaling data spans a range that " +
                            "cannot be scaled in double precision; rescale it first");
    }
    s.offset[i] = offset;
    s.scale[i] = scale;
  }
  return s;
}

Mlp::Mlp(std::vector<int> layer_sizes, std::vector<Activation> activations)
    : layer_sizes_(std::move(layer_sizes)), activations_(std::move(activations)) {
  if (layer_sizes_.size() < 2) {
    throw InvalidArgument("an MLP needs at least an input and an output layer, got layer sizes " +
                          SizesString(layer_sizes_));
  }
  for (size_t l = 0; l < layer_sizes_.size(); ++l) {
    if (layer_sizes_[l] <= 0) {
      const std::string which = l == 0                         ? "input"
                                : l + 1 == layer_sizes_.size() ? "output"
                                                               : "hidden";
      throw InvalidArgument("layer sizes " + SizesString(layer_sizes_) + ": the " + which +
                            " layer " + std::to_string(l) + " has size " +
                            std::to_string(layer_sizes_[l]) +
                            "; every layer needs at least one neuron");
    }
  }
  if (activations_.size() + 1 != layer_sizes_.size()) {
    throw InvalidArgument("layer sizes " + SizesString(layer_sizes_) + " need " +
                          std::to_string(layer_sizes_.size() - 1) + " activations (one per " +
                          "non-input layer), got " + std::to_string(activations_.size()));
  }
  // offsets of each layer's W_l; b_l follows
  int64_t total = 0;
  for (size_t l = 1; l < layer_sizes_.size(); ++l) {
    offsets_.push_back(static_cast<int>(total));
    total += static_cast<int64_t>(layer_sizes_[l]) * (layer_sizes_[l - 1] + 1);
    if (total > (int64_t{1} << 28)) {
      throw InvalidArgument("layer sizes " + SizesString(layer_sizes_) +
                            " give too many weights for this implementation");
    }
  }
  weights_ = Eigen::VectorXd::Zero(total);
  input_scaling_ = Scaling::Identity(num_inputs());
  output_scaling_ = Scaling::Identity(num_outputs());
  InitializeNguyenWidrow(0);
}

void Mlp::set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights) {
  if (weights.size() != weights_.size()) {
    throw InvalidArgument("layer sizes " + SizesString(layer_sizes_) + " need " +
                          std::to_string(weights_.size()) + " weights, got " +
                          std::to_string(weights.size()));
  }
  for (Eigen::Index i = 0; i < weights.size(); ++i) {
    if (!std::isfinite(weights[i])) {
      throw InvalidArgument("weight " + std::to_string(i) + " is not finite");
    }
  }
  weights_ = weights;
}

void Mlp::set_input_scaling(Scaling scaling) {
  scaling.Validate(num_inputs(), "input scaling");
  input_scaling_ = std::move(scaling);
}

void Mlp::set_output_scaling(Scaling scaling) {
  scaling.Validate(num_outputs(), "output scaling");
  output_scaling_ = std::move(scaling);
}

void Mlp::InitializeNguyenWidrow(uint64_t seed) {
  Eigen::MatrixXd range(num_inputs(), 2);
  range.col(0).setConstant(-1.0);
  range.col(1).setConstant(1.0);
  InitializeNguyenWidrow(seed, range);
}

void Mlp::InitializeNguyenWidrow(uint64_t seed,
                                 const Eigen::Ref<const Eigen::MatrixXd>& input_range) {
  if (input_range.rows() != num_inputs() || input_range.cols() != 2) {
    throw InvalidArgument("input_range must be n_in x 2 = " + std::to_string(num_inputs()) +
                          " x 2 ([min max] rows), got " + std::to_string(input_range.rows()) +
                          " x " + std::to_string(input_range.cols()));
  }
  CheckFinite(input_range, "input_range");
  Rng rng(seed);
  Eigen::MatrixXd range = input_range;
  for (int l = 1; l <= num_layers(); ++l) {
    const int s = layer_sizes_[l];
    const int r_all = layer_sizes_[l - 1];
    Eigen::Map<Eigen::MatrixXd> w(weights_.data() + offsets_[l - 1], s, r_all);
    Eigen::Map<Eigen::VectorXd> b(weights_.data() + offsets_[l - 1] + s * r_all, s);
    const Activation f = activations_[l - 1];
    if (f == Activation::kPurelin) {
      // unbounded active range: rands
      for (int i = 0; i < s; ++i) {
        for (int j = 0; j < r_all; ++j) w(i, j) = rng.Uniform(-1.0, 1.0);
      }
      for (int i = 0; i < s; ++i) b[i] = rng.Uniform(-1.0, 1.0);
    } else {
      // inputs with a non-degenerate range
      std::vector<int> ind;
      for (int j = 0; j < r_all; ++j) {
        if (range(j, 0) != range(j, 1)) ind.push_back(j);
      }
      const int r = static_cast<int>(ind.size());
      w.setZero();
      b.setZero();
      if (r > 0) {
        // random unit directions, magnitude 0.7·s^{1/r}
        const double mag = 0.7 * std::pow(static_cast<double>(s), 1.0 / r);
        Eigen::MatrixXd wr(s, r);
        Eigen::VectorXd br(s);
        for (int i = 0; i < s; ++i) {
          double norm = 0.0;
          do {
            for (int j = 0; j < r; ++j) wr(i, j) = rng.Uniform(-1.0, 1.0);
            norm = wr.row(i).norm();
          } while (norm == 0.0);
          wr.row(i) *= mag / norm;
        }
        for (int i = 0; i < s; ++i) {
          const double lin = s == 1 ? 0.0 : -1.0 + 2.0 * i / (s - 1);
          const double sign = (wr(i, 0) > 0.0) - (wr(i, 0) < 0.0);
          br[i] = mag * lin * sign;
        }
        // net inputs [−1, 1] → active range [n_min, n_max]
        const double n_min = f == Activation::kTansig ? -2.0 : -4.0;
        const double n_max = -n_min;
        const double gx = 0.5 * (n_max - n_min);
        const double gy = 0.5 * (n_max + n_min);
        wr *= gx;
        br = gx * br.array() + gy;
        // inputs [p_min, p_max] → [−1, 1]
        Eigen::VectorXd px(r), py(r);
        for (int c = 0; c < r; ++c) {
          px[c] = 2.0 / (range(ind[c], 1) - range(ind[c], 0));
          py[c] = 1.0 - range(ind[c], 1) * px[c];
        }
        br.noalias() += wr * py;
        for (int c = 0; c < r; ++c) w.col(ind[c]) = wr.col(c) * px[c];
        b = br;
      }
    }
    // the next layer's inputs span this layer's output range
    range.resize(s, 2);
    range.col(0).setConstant(f == Activation::kLogsig ? 0.0 : -1.0);
    range.col(1).setConstant(1.0);
  }
}

void Mlp::Forward(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::MatrixXd* y) const {
  if (x.rows() != num_inputs()) {
    throw InvalidArgument("MLP with " + std::to_string(num_inputs()) + " inputs given " +
                          std::to_string(x.rows()) + " input rows");
  }
  Eigen::MatrixXd a, z;
  for (int l = 1; l <= num_layers(); ++l) {
    const int n = layer_sizes_[l], m = layer_sizes_[l - 1];
    Eigen::Map<const Eigen::MatrixXd> w(weights_.data() + offsets_[l - 1], n, m);
    Eigen::Map<const Eigen::VectorXd> b(weights_.data() + offsets_[l - 1] + n * m, n);
    // z = W a + b
    if (l == 1) {
      z.noalias() = w * x;
    } else {
      z.noalias() = w * a;
    }
    z.colwise() += b;
    Activate(activations_[l - 1], &z);
    std::swap(a, z);
  }
  *y = std::move(a);
}

Eigen::VectorXd Mlp::Predict(const Eigen::Ref<const Eigen::VectorXd>& raw_input) const {
  return PredictBatch(raw_input);
}

Eigen::MatrixXd Mlp::PredictBatch(const Eigen::Ref<const Eigen::MatrixXd>& raw_inputs) const {
  if (raw_inputs.rows() != num_inputs()) {
    throw InvalidArgument("MLP with " + std::to_string(num_inputs()) + " inputs given " +
                          std::to_string(raw_inputs.rows()) + " input rows");
  }
  Eigen::MatrixXd y;
  Forward(input_scaling_.Apply(raw_inputs), &y);
  return output_scaling_.Invert(y);
}

void Mlp::Record(const Eigen::Ref<const Eigen::MatrixXd>& x, MlpTape* tape) const {
  if (x.rows() != num_inputs()) {
    throw InvalidArgument("MLP with " + std::to_string(num_inputs()) + " inputs given " +
                          std::to_string(x.rows()) + " input rows");
  }
  const int num_l = num_layers();
  tape->activations.resize(num_l + 1);
  tape->derivatives.resize(num_l + 1);
  tape->sensitivities.resize(num_l + 1);
  tape->activations[0] = x.transpose();
  for (int l = 1; l <= num_l; ++l) {
    const int n = layer_sizes_[l], m = layer_sizes_[l - 1];
    Eigen::Map<const Eigen::MatrixXd> w(weights_.data() + offsets_[l - 1], n, m);
    Eigen::Map<const Eigen::VectorXd> b(weights_.data() + offsets_[l - 1] + n * m, n);
    // samples as rows: A_l = f(A_{l-1} W_lᵀ + 1 b_lᵀ)
    Eigen::MatrixXd& a = tape->activations[l];
    a.noalias() = tape->activations[l - 1] * w.transpose();
    a.rowwise() += b.transpose();
    Activate(activations_[l - 1], &a);
    Derivative(activations_[l - 1], a, &tape->derivatives[l]);
  }
}

void Mlp::OutputJacobian(int k, MlpTape* tape, Eigen::MatrixXd* jacobian) const {
  const int num_l = num_layers();
  if (k < 0 || k >= num_outputs()) {
    throw InvalidArgument("output index " + std::to_string(k) + " out of range [0, " +
                          std::to_string(num_outputs()) + ")");
  }
  if (static_cast<int>(tape->activations.size()) != num_l + 1) {
    throw InvalidArgument("OutputJacobian needs a tape filled by Record on this network");
  }
  const Eigen::Index num_samples = tape->activations[0].rows();
  jacobian->resize(num_samples, num_weights());
  // output layer: δ_L = f_L' ⊙ e_k
  Eigen::MatrixXd& s_out = tape->sensitivities[num_l];
  s_out.setZero(num_samples, num_outputs());
  s_out.col(k) = tape->derivatives[num_l].col(k);
  for (int l = num_l; l >= 1; --l) {
    const int n = layer_sizes_[l], m = layer_sizes_[l - 1];
    const int off = offsets_[l - 1];
    const Eigen::MatrixXd& s = tape->sensitivities[l];
    const Eigen::MatrixXd& a_prev = tape->activations[l - 1];
    // ∂y_k/∂W_l(i, j) = δ_l(i) a_{l-1}(j), ∂y_k/∂b_l(i) = δ_l(i)
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) {
        if (l == num_l && i != k) {
          jacobian->col(off + i + j * n).setZero();
        } else {
          jacobian->col(off + i + j * n) = s.col(i).cwiseProduct(a_prev.col(j));
        }
      }
    }
    jacobian->middleCols(off + n * m, n) = s;
    // δ_{l-1} = f_{l-1}' ⊙ (W_lᵀ δ_l), samples as rows
    if (l > 1) {
      Eigen::Map<const Eigen::MatrixXd> w(weights_.data() + off, n, m);
      Eigen::MatrixXd& s_prev = tape->sensitivities[l - 1];
      if (l == num_l) {
        s_prev.noalias() = s.col(k) * w.row(k);
      } else {
        s_prev.noalias() = s * w;
      }
      s_prev.array() *= tape->derivatives[l - 1].array();
    }
  }
}

void Mlp::Jacobian(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::MatrixXd* jacobian,
                   Eigen::MatrixXd* y) const {
  MlpTape tape;
  Record(x, &tape);
  const Eigen::Index num_samples = x.cols();
  const int n_out = num_outputs();
  jacobian->resize(num_samples * n_out, num_weights());
  Eigen::MatrixXd jk;
  for (int k = 0; k < n_out; ++k) {
    OutputJacobian(k, &tape, &jk);
    // interleave: row n·n_out + k
    for (Eigen::Index n = 0; n < num_samples; ++n) jacobian->row(n * n_out + k) = jk.row(n);
  }
  if (y != nullptr) *y = tape.activations.back().transpose();
}

}  // namespace demogym
