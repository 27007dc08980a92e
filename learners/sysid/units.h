// The static maps g(φ, w) that the identification models put on a regressor
// φ ∈ R^n (seeds 000, 002, 003), each with ONE flat weight vector w:
//   MLP  ŷ = g_MLP(φ)                tansig hidden layers, purelin output,
//                                    weights as in learners/mlp.h; no hidden
//                                    layer = a linear network ŷ = Wφ + b
//   LNU  ŷ = w·x,        x = [1; φ]               (seed 003 eq. (3)),  P = n + 1
//   QNU  ŷ = xᵀ W x = Σ_{i ≤ j} w_ij x_i x_j      (seed 003 eq. (6), (16)),
//        W upper triangular, w = [w_00, w_01, …, w_0n, w_11, …, w_nn] (row by
//        row), P = (n + 1)(n + 2)/2
// LNU and QNU keep a purelin output (seed 003 wraps them in a sigmoid): they
// are then linear in w, so Levenberg–Marquardt on noise-free data reaches the
// exact weights in one Gauss–Newton step (up to the damping μ).
#ifndef DEMOGYM_LEARNERS_SYSID_UNITS_H_
#define DEMOGYM_LEARNERS_SYSID_UNITS_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "learners/mlp.h"

namespace demogym {
namespace sysid {

enum class UnitKind { kMlp, kLnu, kQnu, kElman };

// "mlp", "lnu", "qnu", "elman".
const char* UnitKindName(UnitKind kind);
// Inverse of UnitKindName; InvalidArgument otherwise.
UnitKind ParseUnitKind(const std::string& name);

// A MISO map of kind kMlp, kLnu or kQnu (the Elman network is recurrent and
// lives in elman.h). Evaluate keeps scratch space: one object must not be
// evaluated from two threads at once.
class MisoUnit {
 public:
  // `hidden` = tansig hidden layer sizes (kMlp only; empty = linear network).
  MisoUnit(UnitKind kind, int num_regressors, std::vector<int> hidden = {});

  UnitKind kind() const { return kind_; }
  int num_regressors() const { return num_regressors_; }
  int num_weights() const;
  const std::vector<int>& hidden() const { return hidden_; }
  const Eigen::VectorXd& weights() const;
  void set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights);
  // The network of a kMlp unit (its scalings stay the identity: the model
  // scales the signals, seed 000's zero mean / unit variance).
  const Mlp& mlp() const { return mlp_; }
  Mlp* mutable_mlp() { return &mlp_; }

  // Seeded start: MLP by Nguyen–Widrow for inputs in `input_range`
  // (n x 2, [min max] rows); LNU/QNU start at w = 0.
  void Initialize(uint64_t seed, const Eigen::Ref<const Eigen::MatrixXd>& input_range);

  // ŷ = g(φ, w); *dw = ∂ŷ/∂w (P) and *dphi = ∂ŷ/∂φ (n) when not null.
  double Evaluate(const Eigen::Ref<const Eigen::VectorXd>& phi, Eigen::VectorXd* dw = nullptr,
                  Eigen::VectorXd* dphi = nullptr) const;
  // ŷ for regressors as columns (n x M → M).
  Eigen::VectorXd EvaluateBatch(const Eigen::Ref<const Eigen::MatrixXd>& phi) const;
  // LNU/QNU: the feature matrix F (M x P) with ŷ = F w, i.e. row m = x(φ_m)
  // (LNU) or the monomials x_i x_j, i ≤ j (QNU).
  Eigen::MatrixXd Features(const Eigen::Ref<const Eigen::MatrixXd>& phi) const;
  // Whether weight k multiplies regressor entry j (∂²ŷ/∂w_k∂φ_j ≠ 0 in
  // general): used to zero the residual weights of an ARX start.
  bool WeightTouchesRegressor(int k, int j) const;

 private:
  UnitKind kind_;
  int num_regressors_;
  std::vector<int> hidden_;
  Mlp mlp_;
  Eigen::VectorXd weights_;  // LNU/QNU
  mutable MlpTape tape_;
  mutable Eigen::MatrixXd jacobian_row_;
};

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_UNITS_H_
