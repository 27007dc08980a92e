#include "learners/sysid/elman.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

// Views of the flat weights.
struct ElmanWeights {
  Eigen::Map<const Eigen::MatrixXd> wx, wh;
  Eigen::Map<const Eigen::VectorXd> bh;
  Eigen::Map<const Eigen::RowVectorXd> wo;
  double bo;
  ElmanWeights(const Eigen::VectorXd& w, int n, int h)
      : wx(w.data(), h, n),
        wh(w.data() + h * n, h, h),
        bh(w.data() + h * n + h * h, h),
        wo(w.data() + h * n + h * h + h, h),
        bo(w(h * n + h * h + 2 * h)) {}
};

}  // namespace

ElmanNetwork::ElmanNetwork(int num_regressors, int hidden) : n_(num_regressors), h_(hidden) {
  if (num_regressors < 1 || hidden < 1) {
    throw InvalidArgument("an Elman network needs >= 1 regressor and >= 1 hidden neuron, got " +
                          std::to_string(num_regressors) + " and " + std::to_string(hidden));
  }
  w_.setZero(num_weights());
  Initialize(0);
}

void ElmanNetwork::set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights) {
  if (weights.size() != num_weights() || !weights.allFinite()) {
    throw InvalidArgument("Elman network needs " + std::to_string(num_weights()) +
                          " finite weights, got " + std::to_string(weights.size()));
  }
  w_ = weights;
}

void ElmanNetwork::Initialize(uint64_t seed) {
  Rng rng(seed);
  const double sx = 1.0 / std::sqrt(static_cast<double>(n_));
  const double sh = 1.0 / std::sqrt(static_cast<double>(h_));
  int k = 0;
  for (int i = 0; i < h_ * n_; ++i) w_(k++) = rng.Uniform(-sx, sx);
  for (int i = 0; i < h_ * h_; ++i) w_(k++) = rng.Uniform(-0.5 * sh, 0.5 * sh);
  for (int i = 0; i < h_; ++i) w_(k++) = rng.Uniform(-sx, sx);
  for (int i = 0; i < h_; ++i) w_(k++) = rng.Uniform(-sh, sh);
  w_(k) = 0.0;
}

double ElmanNetwork::Step(const Eigen::Ref<const Eigen::VectorXd>& phi,
                          const Eigen::Ref<const Eigen::VectorXd>& h_prev,
                          Eigen::VectorXd* h) const {
  const ElmanWeights v(w_, n_, h_);
  Eigen::VectorXd a = v.bh;
  a.noalias() += v.wx * phi;
  a.noalias() += v.wh * h_prev;
  *h = a.array().tanh();
  return v.wo.dot(*h) + v.bo;
}

double ElmanNetwork::Gradient(const std::vector<Eigen::MatrixXd>& phis,
                              const std::vector<Eigen::VectorXd>& targets,
                              const std::vector<int>& first_used, Eigen::VectorXd* gradient) const {
  if (phis.size() != targets.size() || phis.size() != first_used.size() || phis.empty()) {
    throw InvalidArgument("Elman gradient: give regressors, targets and first_used per sequence");
  }
  double count = 0.0;
  for (size_t s = 0; s < phis.size(); ++s) {
    if (phis[s].rows() != n_ || phis[s].cols() != targets[s].size()) {
      throw InvalidArgument("Elman gradient: sequence " + std::to_string(s) +
                            " needs n x T regressors and T targets");
    }
    count += static_cast<double>(std::max<Eigen::Index>(0, phis[s].cols() - first_used[s]));
  }
  if (count == 0.0) throw InvalidArgument("Elman gradient: no sample in the criterion");
  const ElmanWeights v(w_, n_, h_);
  if (gradient != nullptr) gradient->setZero(num_weights());
  double sse = 0.0;
  Eigen::MatrixXd hs;
  Eigen::VectorXd dy, a, g_h, d_a, d_next;
  for (size_t s = 0; s < phis.size(); ++s) {
    const Eigen::Index len = phis[s].cols();
    hs.setZero(h_, len);
    dy.setZero(len);
    Eigen::VectorXd h_prev = Eigen::VectorXd::Zero(h_);
    for (Eigen::Index t = 0; t < len; ++t) {
      a = v.bh;
      a.noalias() += v.wx * phis[s].col(t);
      a.noalias() += v.wh * h_prev;
      hs.col(t) = a.array().tanh();
      h_prev = hs.col(t);
      const double e = v.wo.dot(hs.col(t)) + v.bo - targets[s](t);
      if (t >= first_used[s]) {
        sse += e * e;
        dy(t) = 2.0 * e / count;
      }
    }
    if (gradient == nullptr) continue;
    Eigen::Map<Eigen::MatrixXd> gwx(gradient->data(), h_, n_);
    Eigen::Map<Eigen::MatrixXd> gwh(gradient->data() + h_ * n_, h_, h_);
    Eigen::Map<Eigen::VectorXd> gbh(gradient->data() + h_ * n_ + h_ * h_, h_);
    Eigen::Map<Eigen::VectorXd> gwo(gradient->data() + h_ * n_ + h_ * h_ + h_, h_);
    double& gbo = (*gradient)(h_ * n_ + h_ * h_ + 2 * h_);
    d_next.setZero(h_);
    for (Eigen::Index t = len - 1; t >= 0; --t) {
      // g_h(t) = W_oᵀ δ_y(t) + W_hᵀ δ_a(t+1)
      g_h = v.wo.transpose() * dy(t);
      g_h.noalias() += v.wh.transpose() * d_next;
      d_a = g_h.array() * (1.0 - hs.col(t).array().square());
      gwx.noalias() += d_a * phis[s].col(t).transpose();
      if (t > 0) gwh.noalias() += d_a * hs.col(t - 1).transpose();
      gbh += d_a;
      gwo += dy(t) * hs.col(t);
      gbo += dy(t);
      d_next = d_a;
    }
  }
  return sse / count;
}

GdxResult TrainElmanGdx(ElmanNetwork* net, const std::vector<Eigen::MatrixXd>& phis,
                        const std::vector<Eigen::VectorXd>& targets,
                        const std::vector<int>& first_used, const GdxOptions& o) {
  if (net == nullptr) throw InvalidArgument("TrainElmanGdx: net is null");
  if (o.epochs < 0 || !(o.lr > 0.0) || !(o.lr_inc >= 1.0) || !(o.lr_dec > 0.0 && o.lr_dec < 1.0) ||
      !(o.max_perf_inc >= 1.0) || !(o.mc >= 0.0 && o.mc < 1.0) || !(o.goal >= 0.0)) {
    throw InvalidArgument(
        "GdxOptions: need epochs >= 0, lr > 0, lr_inc >= 1, lr_dec in (0, 1), "
        "max_perf_inc >= 1, mc in [0, 1), goal >= 0");
  }
  GdxResult result;
  Eigen::VectorXd grad, g, dw, w2;
  double perf = net->Gradient(phis, targets, first_used, &grad);
  double lr = o.lr;
  dw.setZero(net->num_weights());
  ElmanNetwork trial = *net;
  for (int epoch = 0;; ++epoch) {
    g = -grad;
    result.mse.push_back(perf);
    if (o.on_epoch) o.on_epoch(epoch, perf, lr);
    if (perf <= o.goal) {
      result.stop_reason = "goal";
    } else if (epoch >= o.epochs) {
      result.stop_reason = "epochs";
    } else if (g.norm() < o.min_grad) {
      result.stop_reason = "min_grad";
    }
    if (!result.stop_reason.empty()) break;
    dw = o.mc * dw + (1.0 - o.mc) * lr * g;
    w2 = net->weights() + dw;
    double perf2 = std::numeric_limits<double>::infinity();
    if (w2.allFinite()) {
      trial.set_weights(w2);
      perf2 = trial.Gradient(phis, targets, first_used, nullptr);
    }
    if (!(perf2 / perf <= o.max_perf_inc)) {
      lr *= o.lr_dec;
      dw = lr * g;
      ++result.rejected;
    } else {
      if (perf2 < perf) lr *= o.lr_inc;
      net->set_weights(w2);
      perf = net->Gradient(phis, targets, first_used, &grad);
    }
    result.epochs = epoch + 1;
  }
  result.mse_final = perf;
  return result;
}

}  // namespace sysid
}  // namespace demogym
