// Elman network (seed 002 §5.2): a network whose first hidden layer is fed
// back to its own input through a context of its previous state, with an
// optional second (feed-forward) hidden layer, as seed 002's [2 2 1] ENN:
//   h1(t) = tansig(W_x φ(t) + W_c h1(t−1) + b_1),   h1(t0 − 1) = 0,
//   h2(t) = tansig(W_2 h1(t) + b_2)                 (two hidden layers only),
//   ŷ(t)  = W_o h_L(t) + b_o,                        h_L the last hidden layer,
// on the NNARX regressor φ(t) (seed 002 eq. (4)). One output (MISO); a SIMO
// model uses one network per output. The state is h1 (H1 values). Flat
// weights, matrices column-major, in this order:
//   W_x (H1 x n), W_c (H1 x H1), b_1 (H1), [W_2 (H2 x H1), b_2 (H2)], W_o (1 x H_L), b_o
// (one layer: the layout of the one-layer network before the second was added).
//
// Training (TrainElmanGdx) is MATLAB's traingdx on perf = MSE over the
// training samples, with the exact gradient by backpropagation through time
// over each whole sequence:
//   δ_y(t) = 2/M (ŷ(t) − y(t)),
//   two layers: δ_2(t) = (W_oᵀ δ_y(t)) ⊙ (1 − h2(t)²), g_1(t) = W_2ᵀ δ_2(t) + W_cᵀ δ_1(t+1);
//   one layer:  g_1(t) = W_oᵀ δ_y(t) + W_cᵀ δ_1(t+1);
//   δ_1(t) = g_1(t) ⊙ (1 − h1(t)²),
//   ∂perf/∂W_x = Σ δ_1 φᵀ, ∂perf/∂W_c = Σ δ_1 h1(t−1)ᵀ, ∂perf/∂b_1 = Σ δ_1,
//   ∂perf/∂W_2 = Σ δ_2 h1ᵀ, ∂perf/∂b_2 = Σ δ_2, ∂perf/∂W_o = Σ δ_y h_Lᵀ, ∂perf/∂b_o = Σ δ_y.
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
  // hidden = {H1} or {H1, H2}.
  ElmanNetwork(int num_regressors, std::vector<int> hidden);
  ElmanNetwork(int num_regressors, int hidden)
      : ElmanNetwork(num_regressors, std::vector<int>{hidden}) {}

  int num_regressors() const { return n_; }
  int hidden() const { return h_; }  // H1, the size of the state
  const std::vector<int>& layers() const { return layers_; }
  int num_weights() const;
  const Eigen::VectorXd& weights() const { return w_; }
  // Throws InvalidArgument on a wrong length or non-finite entries.
  void set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights);

  // Seeded start, drawn in this order: W_x ~ U(−1, 1)/√n, W_c ~
  // U(−0.5, 0.5)/√H1 (a stable context), b_1 ~ U(−1, 1)/√n, [W_2, b_2 ~
  // U(−1, 1)/√H1], W_o ~ U(−1, 1)/√H_L, b_o = 0.
  void Initialize(uint64_t seed);

  // One step: *h = h1(t) from φ(t) and h_prev = h1(t−1); returns ŷ(t).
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
  std::vector<int> layers_;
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
