#include "learners/sysid/elman.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

// Offsets of the blocks in the flat weights (elman.h's order); h2 = 0 for
// one hidden layer.
struct ElmanLayout {
  int n, h1, h2;
  int wx() const { return 0; }
  int wc() const { return h1 * n; }
  int b1() const { return wc() + h1 * h1; }
  int w2() const { return b1() + h1; }
  int b2() const { return w2() + h2 * h1; }
  int wo() const { return b2() + h2; }
  int last() const { return h2 > 0 ? h2 : h1; }
  int bo() const { return wo() + last(); }
  int size() const { return bo() + 1; }
};

// Views of the flat weights.
struct ElmanWeights {
  Eigen::Map<const Eigen::MatrixXd> wx, wc;
  Eigen::Map<const Eigen::VectorXd> b1;
  Eigen::Map<const Eigen::MatrixXd> w2;
  Eigen::Map<const Eigen::VectorXd> b2;
  Eigen::Map<const Eigen::RowVectorXd> wo;
  double bo;
  ElmanWeights(const Eigen::VectorXd& w, const ElmanLayout& l)
      : wx(w.data() + l.wx(), l.h1, l.n),
        wc(w.data() + l.wc(), l.h1, l.h1),
        b1(w.data() + l.b1(), l.h1),
        w2(w.data() + l.w2(), l.h2, l.h1),
        b2(w.data() + l.b2(), l.h2),
        wo(w.data() + l.wo(), l.last()),
        bo(w(l.bo())) {}
};

ElmanLayout LayoutOf(int n, const std::vector<int>& layers) {
  return {n, layers[0], layers.size() > 1 ? layers[1] : 0};
}

}  // namespace

ElmanNetwork::ElmanNetwork(int num_regressors, std::vector<int> hidden)
    : n_(num_regressors), h_(hidden.empty() ? 0 : hidden[0]), layers_(std::move(hidden)) {
  const bool sizes_ok = std::all_of(layers_.begin(), layers_.end(), [](int h) { return h >= 1; });
  if (num_regressors < 1 || layers_.empty() || layers_.size() > 2 || !sizes_ok) {
    throw InvalidArgument(
        "an Elman network needs >= 1 regressor and one or two hidden layers of >= 1 neuron, got " +
        std::to_string(num_regressors) + " regressors and " + std::to_string(layers_.size()) +
        " layers");
  }
  w_.setZero(num_weights());
  Initialize(0);
}

int ElmanNetwork::num_weights() const { return LayoutOf(n_, layers_).size(); }

void ElmanNetwork::set_weights(const Eigen::Ref<const Eigen::VectorXd>& weights) {
  if (weights.size() != num_weights() || !weights.allFinite()) {
    throw InvalidArgument("Elman network needs " + std::to_string(num_weights()) +
                          " finite weights, got " + std::to_string(weights.size()));
  }
  w_ = weights;
}

void ElmanNetwork::Initialize(uint64_t seed) {
  const ElmanLayout l = LayoutOf(n_, layers_);
  Rng rng(seed);
  const double sx = 1.0 / std::sqrt(static_cast<double>(n_));
  const double sh = 1.0 / std::sqrt(static_cast<double>(l.h1));
  const double sl = 1.0 / std::sqrt(static_cast<double>(l.last()));
  int k = 0;
  for (int i = 0; i < l.h1 * n_; ++i) w_(k++) = rng.Uniform(-sx, sx);
  for (int i = 0; i < l.h1 * l.h1; ++i) w_(k++) = rng.Uniform(-0.5 * sh, 0.5 * sh);
  for (int i = 0; i < l.h1; ++i) w_(k++) = rng.Uniform(-sx, sx);
  for (int i = 0; i < l.h2 * l.h1 + l.h2; ++i) w_(k++) = rng.Uniform(-sh, sh);
  for (int i = 0; i < l.last(); ++i) w_(k++) = rng.Uniform(-sl, sl);
  w_(k) = 0.0;
}

double ElmanNetwork::Step(const Eigen::Ref<const Eigen::VectorXd>& phi,
                          const Eigen::Ref<const Eigen::VectorXd>& h_prev,
                          Eigen::VectorXd* h) const {
  const ElmanLayout l = LayoutOf(n_, layers_);
  const ElmanWeights v(w_, l);
  Eigen::VectorXd a = v.b1;
  a.noalias() += v.wx * phi;
  a.noalias() += v.wc * h_prev;
  *h = a.array().tanh();
  if (l.h2 == 0) return v.wo.dot(*h) + v.bo;
  Eigen::VectorXd a2 = v.b2;
  a2.noalias() += v.w2 * (*h);
  return v.wo.dot(a2.array().tanh().matrix()) + v.bo;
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
  const ElmanLayout l = LayoutOf(n_, layers_);
  const ElmanWeights v(w_, l);
  if (gradient != nullptr) gradient->setZero(num_weights());
  double sse = 0.0;
  Eigen::MatrixXd h1s, h2s;
  Eigen::VectorXd dy, a, g_1, d_1, d_2, d_next;
  for (size_t s = 0; s < phis.size(); ++s) {
    // forward: h1(t), h2(t), δ_y(t)
    const Eigen::Index len = phis[s].cols();
    h1s.setZero(l.h1, len);
    h2s.setZero(l.h2, len);
    dy.setZero(len);
    for (Eigen::Index t = 0; t < len; ++t) {
      a = v.b1;
      a.noalias() += v.wx * phis[s].col(t);
      if (t > 0) a.noalias() += v.wc * h1s.col(t - 1);
      h1s.col(t) = a.array().tanh();
      if (l.h2 > 0) {
        a = v.b2;
        a.noalias() += v.w2 * h1s.col(t);
        h2s.col(t) = a.array().tanh();
      }
      const double y = l.h2 > 0 ? v.wo.dot(h2s.col(t)) : v.wo.dot(h1s.col(t));
      const double e = y + v.bo - targets[s](t);
      if (t >= first_used[s]) {
        sse += e * e;
        dy(t) = 2.0 * e / count;
      }
    }
    if (gradient == nullptr) continue;
    // backward through time
    Eigen::Map<Eigen::MatrixXd> gwx(gradient->data() + l.wx(), l.h1, l.n);
    Eigen::Map<Eigen::MatrixXd> gwc(gradient->data() + l.wc(), l.h1, l.h1);
    Eigen::Map<Eigen::VectorXd> gb1(gradient->data() + l.b1(), l.h1);
    Eigen::Map<Eigen::MatrixXd> gw2(gradient->data() + l.w2(), l.h2, l.h1);
    Eigen::Map<Eigen::VectorXd> gb2(gradient->data() + l.b2(), l.h2);
    Eigen::Map<Eigen::VectorXd> gwo(gradient->data() + l.wo(), l.last());
    double& gbo = (*gradient)(l.bo());
    d_next.setZero(l.h1);
    for (Eigen::Index t = len - 1; t >= 0; --t) {
      if (l.h2 > 0) {
        // δ_2(t) = (W_oᵀ δ_y) ⊙ (1 − h2²),  g_1(t) = W_2ᵀ δ_2 + W_cᵀ δ_1(t+1)
        d_2 = (v.wo.transpose() * dy(t)).array() * (1.0 - h2s.col(t).array().square());
        g_1.noalias() = v.w2.transpose() * d_2;
        gw2.noalias() += d_2 * h1s.col(t).transpose();
        gb2 += d_2;
        gwo += dy(t) * h2s.col(t);
      } else {
        g_1 = v.wo.transpose() * dy(t);
        gwo += dy(t) * h1s.col(t);
      }
      g_1.noalias() += v.wc.transpose() * d_next;
      d_1 = g_1.array() * (1.0 - h1s.col(t).array().square());
      gwx.noalias() += d_1 * phis[s].col(t).transpose();
      if (t > 0) gwc.noalias() += d_1 * h1s.col(t - 1).transpose();
      gb1 += d_1;
      gbo += dy(t);
      d_next = d_1;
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
