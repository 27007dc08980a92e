#include "learners/sysid/units.h"

#include <string>
#include <utility>

#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

std::vector<int> MlpSizes(int n, const std::vector<int>& hidden) {
  std::vector<int> sizes{n};
  for (int h : hidden) sizes.push_back(h);
  sizes.push_back(1);
  return sizes;
}

std::vector<Activation> MlpActivations(const std::vector<int>& hidden) {
  std::vector<Activation> a(hidden.size(), Activation::kTansig);
  a.push_back(Activation::kPurelin);
  return a;
}

}  // namespace

const char* UnitKindName(UnitKind kind) {
  switch (kind) {
    case UnitKind::kMlp:
      return "mlp";
    case UnitKind::kLnu:
      return "lnu";
    case UnitKind::kQnu:
      return "qnu";
    case UnitKind::kElman:
      return "elman";
  }
  return "?";
}

UnitKind ParseUnitKind(const std::string& name) {
  for (UnitKind k : {UnitKind::kMlp, UnitKind::kLnu, UnitKind::kQnu, UnitKind::kElman}) {
    if (name == UnitKindName(k)) return k;
  }
  throw InvalidArgument("unknown unit '" + name + "'; use mlp, lnu, qnu or elman");
}

MisoUnit::MisoUnit(UnitKind kind, int num_regressors, std::vector<int> hidden)
    : kind_(kind),
      num_regressors_(num_regressors),
      hidden_(std::move(hidden)),
      mlp_(MlpSizes(std::max(num_regressors, 1), hidden_), MlpActivations(hidden_)) {
  if (num_regressors < 1) throw InvalidArgument("a unit needs at least one regressor");
  if (kind == UnitKind::kElman) {
    throw InvalidArgument("the Elman network is not a MisoUnit; use ElmanNetwork");
  }
  if (kind != UnitKind::kMlp && !hidden_.empty()) {
    throw InvalidArgument(std::string(UnitKindName(kind)) + " units have no hidden layers");
  }
  if (kind != UnitKind::kMlp) weights_.setZero(num_weights());
}

int MisoUnit::num_weights() const {
  const int n = num_regressors_;
  switch (kind_) {
    case UnitKind::kLnu:
      return n + 1;
    case UnitKind::kQnu:
      return (n + 1) * (n + 2) / 2;
    default:
      return mlp_.num_weights();
  }
}

const Eigen::VectorXd& MisoUnit::weights() const {
  return kind_ == UnitKind::kMlp ? mlp_.weights() : weights_;
}

void MisoUnit::set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights) {
  if (kind_ == UnitKind::kMlp) {
    mlp_.set_weights(weights);
    return;
  }
  if (weights.size() != num_weights() || !weights.allFinite()) {
    throw InvalidArgument(std::string(UnitKindName(kind_)) + " unit needs " +
                          std::to_string(num_weights()) + " finite weights, got " +
                          std::to_string(weights.size()));
  }
  weights_ = weights;
}

void MisoUnit::Initialize(uint64_t seed, const Eigen::Ref<const Eigen::MatrixXd>& input_range) {
  if (kind_ == UnitKind::kMlp) {
    mlp_.InitializeNguyenWidrow(seed, input_range);
  } else {
    weights_.setZero(num_weights());
  }
}

double MisoUnit::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& phi, Eigen::VectorXd* dw,
                          Eigen::VectorXd* dphi) const {
  const int n = num_regressors_;
  if (kind_ == UnitKind::kMlp) {
    mlp_.Record(phi, &tape_);
    const double y = tape_.activations.back()(0, 0);
    if (dw != nullptr || dphi != nullptr) {
      mlp_.OutputJacobian(0, &tape_, &jacobian_row_);
      if (dw != nullptr) *dw = jacobian_row_.row(0).transpose();
      if (dphi != nullptr) {
        // ∂ŷ/∂φ = W_1ᵀ δ_1
        const int n1 = mlp_.layer_sizes()[1];
        Eigen::Map<const Eigen::MatrixXd> w1(mlp_.weights().data(), n1, n);
        dphi->noalias() = w1.transpose() * tape_.sensitivities[1].row(0).transpose();
      }
    }
    return y;
  }
  if (kind_ == UnitKind::kLnu) {
    const double y = weights_(0) + weights_.tail(n).dot(phi);
    if (dw != nullptr) {
      dw->resize(n + 1);
      (*dw)(0) = 1.0;
      dw->tail(n) = phi;
    }
    if (dphi != nullptr) *dphi = weights_.tail(n);
    return y;
  }
  // QNU: x = [1; φ], ŷ = Σ_{i ≤ j} w_ij x_i x_j
  double y = 0.0;
  if (dw != nullptr) dw->resize(num_weights());
  if (dphi != nullptr) dphi->setZero(n);
  int k = 0;
  for (int i = 0; i <= n; ++i) {
    const double xi = i == 0 ? 1.0 : phi(i - 1);
    for (int j = i; j <= n; ++j, ++k) {
      const double xj = j == 0 ? 1.0 : phi(j - 1);
      y += weights_(k) * xi * xj;
      if (dw != nullptr) (*dw)(k) = xi * xj;
      if (dphi != nullptr) {
        if (i > 0) (*dphi)(i - 1) += weights_(k) * xj;
        if (j > 0) (*dphi)(j - 1) += weights_(k) * xi;
      }
    }
  }
  return y;
}

Eigen::VectorXd MisoUnit::EvaluateBatch(const Eigen::Ref<const Eigen::MatrixXd>& phi) const {
  if (kind_ == UnitKind::kMlp) {
    Eigen::MatrixXd y;
    mlp_.Forward(phi, &y);
    return y.row(0).transpose();
  }
  Eigen::VectorXd y;
  y.noalias() = Features(phi) * weights_;
  return y;
}

Eigen::MatrixXd MisoUnit::Features(const Eigen::Ref<const Eigen::MatrixXd>& phi) const {
  if (kind_ == UnitKind::kMlp) throw InvalidArgument("an MLP unit has no linear features");
  const int n = num_regressors_;
  Eigen::MatrixXd f(phi.cols(), num_weights());
  for (Eigen::Index m = 0; m < phi.cols(); ++m) {
    if (kind_ == UnitKind::kLnu) {
      f(m, 0) = 1.0;
      f.row(m).tail(n) = phi.col(m).transpose();
      continue;
    }
    int k = 0;
    for (int i = 0; i <= n; ++i) {
      const double xi = i == 0 ? 1.0 : phi(i - 1, m);
      for (int j = i; j <= n; ++j, ++k) f(m, k) = xi * (j == 0 ? 1.0 : phi(j - 1, m));
    }
  }
  return f;
}

bool MisoUnit::WeightTouchesRegressor(int k, int j) const {
  const int n = num_regressors_;
  if (kind_ == UnitKind::kMlp) {
    // W_1(:, j) sits at [j·n_1, (j + 1)·n_1)
    const int n1 = mlp_.layer_sizes()[1];
    return k >= j * n1 && k < (j + 1) * n1;
  }
  if (kind_ == UnitKind::kLnu) return k == j + 1;
  int q = 0;
  for (int i = 0; i <= n; ++i) {
    for (int jj = i; jj <= n; ++jj, ++q) {
      if (q == k) return i == j + 1 || jj == j + 1;
    }
  }
  return false;
}

}  // namespace sysid
}  // namespace demogym
