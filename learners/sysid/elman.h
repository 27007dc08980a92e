// Elman network (seed 002 §5.2): a two-layer network whose hidden layer is
// fed back to its own input through a context of the previous hidden state,
//   h(t) = tansig(W_x φ(t) + W_h h(t−1) + b_h),   h(t0 − 1) = 0,
//   ŷ(t) = W_o h(t) + b_o,
// on the NNARX regressor φ(t) (seed 002 eq. (4)). One output (MISO); a SIMO
// model uses one network per output. Flat weights, in this order:
//   W_x (H x n, column-major), W_h (H x H, column-major), b_h (H), W_o (1 x H), b_o.
//
// Training (TrainElmanGdx) is MATLAB's traingdx on perf = MSE over the
// training samples, with the exact gradient by backpropagation through time
// over each whole sequence:
//   δ_y(t) = 2/M (ŷ(t) − y(t)),  g_h(t) = W_oᵀ δ_y(t) + W_hᵀ δ_a(t+1),
//   δ_a(t) = g_h(t) ⊙ (1 − h(t)²),
//   ∂perf/∂W_x = Σ δ_a φᵀ, ∂perf/∂W_h = Σ δ_a h(t−1)ᵀ, ∂perf/∂b_h = Σ δ_a,
//   ∂perf/∂W_o = Σ δ_y hᵀ,  ∂perf/∂b_o = Σ δ_y.
// Each epoch, with g = −∂perf/∂w:
//   dw ← mc·dw + (1 − mc)·lr·g;  w₂ = w + dw;
//   perf₂/perf > max_perf_inc  → reject, lr ← lr·lr_dec, dw ← lr·g;
//   otherwise accept (w ← w₂), and lr ← lr·lr_inc if perf₂ < perf.
// Stops at "goal" (perf ≤ goal), "epochs", "min_grad" (‖g‖ < min_grad).
#ifndef DEMOGYM_LEARNERS_SYSID_ELMAN_H_
#define DEMOGYM_LEARNERS_SYSID_ELMAN_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace demogym {
namespace sysid {

class ElmanNetwork {
 public:
  ElmanNetwork(int num_regressors, int hidden);

  int num_regressors() const { return n_; }
  int hidden() const { return h_; }
  int num_weights() const { return h_ * n_ + h_ * h_ + h_ + h_ + 1; }
  const Eigen::VectorXd& weights() const { return w_; }
  // Throws InvalidArgument on a wrong length or non-finite entries.
  void set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights);

  // Seeded start: W_x, b_h ~ U(−1, 1)/√n, W_h ~ U(−0.5, 0.5)/√H (a stable
  // context), W_o ~ U(−1, 1)/√H, b_o = 0.
  void Initialize(uint64_t seed);

  // One step: *h = h(t) from φ(t) and h_prev = h(t−1); returns ŷ(t).
  double Step(const Eigen::Ref<const Eigen::VectorXd>& phi,
              const Eigen::Ref<const Eigen::VectorXd>& h_prev, Eigen::VectorXd* h) const;

  // perf = MSE over the used samples and *gradient = ∂perf/∂w (BPTT). Each
  // sequence s gives phis[s] (n x T_s, the regressors from t0 on), targets[s]
  // (T_s) and first_used[s]: the columns before it run the recurrence but stay
  // out of the criterion (skip).
  double Gradient(const std::vector<Eigen::MatrixXd>& phis,
                  const std::vector<Eigen::VectorXd>& targets, const std::vector<int>& first_used,
                  Eigen::VectorXd* gradient) const;

 private:
  int n_;
  int h_;
  Eigen::VectorXd w_;
};

struct GdxOptions {
  int epochs = 1000;
  double goal = 0.0;
  double lr = 0.01;  // MATLAB's defaults
  double lr_inc = 1.05;
  double lr_dec = 0.7;
  double max_perf_inc = 1.04;
  double mc = 0.9;  // momentum
  double min_grad = 1e-6;
  std::function<void(int epoch, double mse, double lr)> on_epoch;
};

struct GdxResult {
  std::vector<double> mse;  // perf at epochs 0..epochs (the accepted weights)
  int epochs = 0;
  std::string stop_reason;  // "goal", "epochs", "min_grad"
  double mse_final = 0.0;
  int rejected = 0;  // steps rejected by max_perf_inc
};

// traingdx on the sequences (see Gradient). Throws InvalidArgument for bad
// options or data.
GdxResult TrainElmanGdx(ElmanNetwork* net, const std::vector<Eigen::MatrixXd>& phis,
                        const std::vector<Eigen::VectorXd>& targets,
                        const std::vector<int>& first_used, const GdxOptions& options);

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_ELMAN_H_
