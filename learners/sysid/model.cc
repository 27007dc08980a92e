#include "learners/sysid/model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/status.h"

namespace demogym {
namespace sysid {
namespace {

Eigen::MatrixXd Concatenate(const std::vector<IoSequence>& data, bool inputs) {
  Eigen::Index n = 0;
  for (const IoSequence& q : data) n += q.size();
  const Eigen::Index rows = inputs ? data[0].u.rows() : data[0].y.rows();
  Eigen::MatrixXd all(rows, n);
  Eigen::Index c = 0;
  for (const IoSequence& q : data) {
    all.middleCols(c, q.size()) = inputs ? q.u : q.y;
    c += q.size();
  }
  return all;
}

// [min max] rows of the regressors, for Nguyen–Widrow.
Eigen::MatrixXd Ranges(const Eigen::Ref<const Eigen::MatrixXd>& phi) {
  Eigen::MatrixXd r(phi.rows(), 2);
  r.col(0) = phi.rowwise().minCoeff();
  r.col(1) = phi.rowwise().maxCoeff();
  return r;
}

// Runs the one-step predictor (ARX, ARMAX, Elman) or the simulation on scaled
// data; see SysidModel::Predict.
class Runner {
 public:
  Runner(const SysidModel& model, const IoSequence& s)
      : model_(model), s_(s), o_(model.orders()), p_(model.num_outputs()) {
    phi_.resize(model.num_regressors());
  }

  // ŷ(:, t) from the feedback buffers; Elman states from hs_prev → *hs.
  void Step(const Eigen::MatrixXd& yw, const Eigen::MatrixXd& ew, int t,
            const std::vector<Eigen::VectorXd>& h_prev, std::vector<Eigen::VectorXd>* h,
            Eigen::Ref<Eigen::VectorXd> out) {
    for (int i = 0; i < p_; ++i) {
      FillRegressor(o_, s_.u, yw, ew, i, t, phi_);
      if (model_.type().unit == UnitKind::kElman) {
        out(i) = model_.elman()[i].Step(phi_, h_prev[i], &(*h)[i]);
      } else {
        out(i) = model_.units()[i].Evaluate(phi_);
      }
    }
  }

  std::vector<Eigen::VectorXd> ZeroState() const {
    std::vector<Eigen::VectorXd> h(p_);
    for (int i = 0; i < p_ && model_.type().unit == UnitKind::kElman; ++i) {
      h[i].setZero(model_.elman()[i].hidden());
    }
    return h;
  }

  // Free run from t0: predictions fed back, residuals 0.
  Eigen::MatrixXd Simulate() {
    Eigen::MatrixXd yw = s_.y;
    const Eigen::MatrixXd ew = Eigen::MatrixXd::Zero(p_, s_.size());
    std::vector<Eigen::VectorXd> h = ZeroState(), h_next = h;
    Eigen::VectorXd out(p_);
    for (int t = o_.first_sample(); t < s_.size(); ++t) {
      Step(yw, ew, t, h, &h_next, out);
      yw.col(t) = out;
      std::swap(h, h_next);
    }
    return yw;
  }

  // One-step run: *yhat, residuals *eps (0 before t0) and Elman states
  // (*states)[i] (H x N, zero before t0).
  void OneStep(Eigen::MatrixXd* yhat, Eigen::MatrixXd* eps, std::vector<Eigen::MatrixXd>* states) {
    const int n = s_.size();
    *yhat = s_.y;
    eps->setZero(p_, n);
    std::vector<Eigen::VectorXd> h = ZeroState(), h_next = h;
    states->assign(p_, Eigen::MatrixXd());
    for (int i = 0; i < p_; ++i) (*states)[i].setZero(h[i].size(), n);
    Eigen::VectorXd out(p_);
    for (int t = o_.first_sample(); t < n; ++t) {
      Step(s_.y, *eps, t, h, &h_next, out);
      yhat->col(t) = out;
      eps->col(t) = s_.y.col(t) - out;
      for (int i = 0; i < p_; ++i) (*states)[i].col(t) = h_next[i];
      std::swap(h, h_next);
    }
  }

  Eigen::MatrixXd KStep(int k) {
    const int n = s_.size();
    const int t0 = o_.first_sample();
    Eigen::MatrixXd yhat1, eps;
    std::vector<Eigen::MatrixXd> states;
    OneStep(&yhat1, &eps, &states);
    Eigen::MatrixXd result = s_.y;
    Eigen::MatrixXd yw = s_.y, ew = eps;
    std::vector<Eigen::VectorXd> h = ZeroState(), h_next = h;
    Eigen::VectorXd out(p_);
    for (int t = t0; t < n; ++t) {
      const int origin = std::max(t - k, t0 - 1);
      for (int i = 0; i < p_; ++i) {
        if (h[i].size() == 0) continue;
        if (origin >= t0) {
          h[i] = states[i].col(origin);
        } else {
          h[i].setZero();
        }
      }
      for (int tau = origin + 1; tau <= t; ++tau) {
        Step(yw, ew, tau, h, &h_next, out);
        std::swap(h, h_next);
        if (tau < t) {
          yw.col(tau) = out;
          ew.col(tau).setZero();
        }
      }
      result.col(t) = out;
      for (int tau = origin + 1; tau < t; ++tau) {
        yw.col(tau) = s_.y.col(tau);
        ew.col(tau) = eps.col(tau);
      }
    }
    return result;
  }

 private:
  const SysidModel& model_;
  const IoSequence& s_;
  const ModelOrders& o_;
  const int p_;
  Eigen::VectorXd phi_;
};

// Σ_τ of bounds on |∂g/∂ε(t−τ)| over all φ (see ResidualGainBound): MLP
// |W_L|·…·|W_2|·|W_1(:, j)| summed over the residual columns j (every
// activation's slope is at most 1), LNU Σ|w_j|, QNU +inf.
double UnitResidualGainBound(const MisoUnit& unit, const ModelOrders& o, int m, int p) {
  if (o.nc == 0) return 0.0;
  if (unit.kind() == UnitKind::kQnu) return std::numeric_limits<double>::infinity();
  const Eigen::VectorXd& w = unit.weights();
  double bound = 0.0;
  for (int tau = 1; tau <= o.nc; ++tau) {
    const int j = o.residual_index(m, p, tau);
    if (unit.kind() == UnitKind::kLnu) {
      bound += std::abs(w(j + 1));
      continue;
    }
    const Mlp& mlp = unit.mlp();
    const std::vector<int>& sizes = mlp.layer_sizes();
    Eigen::VectorXd a =
        w.segment(mlp.weight_offset(1) + j * sizes[1], sizes[1]).cwiseAbs();  // |W_1(:, j)|
    for (size_t l = 2; l < sizes.size(); ++l) {
      const Eigen::Map<const Eigen::MatrixXd> wl(w.data() + mlp.weight_offset(static_cast<int>(l)),
                                                 sizes[l], sizes[l - 1]);
      a = wl.cwiseAbs() * a;
    }
    bound += a.sum();
  }
  return bound;
}

// Scales the weights on the residual lags so that the bound is at most
// `limit` (they enter the bound linearly). QNU units are left as they are.
void LimitResidualGain(MisoUnit* unit, const ModelOrders& o, int m, int p, double limit) {
  const double bound = UnitResidualGainBound(*unit, o, m, p);
  if (!(limit > 0.0) || !std::isfinite(bound) || bound <= limit) return;
  Eigen::VectorXd w = unit->weights();
  for (int tau = 1; tau <= o.nc; ++tau) {
    const int j = o.residual_index(m, p, tau);
    for (int k = 0; k < w.size(); ++k) {
      if (unit->WeightTouchesRegressor(k, j)) w(k) *= limit / bound;
    }
  }
  unit->set_weights(w);
}

// Residuals (ŷ − y over t ≥ max(t0, skip), all outputs) of the recursive
// predictor of an ARMAX or OE model, and the recurrent Jacobian.
class RecurrentProblem {
 public:
  // gain_limit > 0 (ARMAX): the predictor is evaluated at weights whose
  // residual-gain bound is limited to it (LimitResidualGain); the Jacobian is
  // taken there, without the derivative of that projection.
  RecurrentProblem(const SysidModel& model, const std::vector<IoSequence>& scaled, int skip,
                   bool truncated, double gain_limit = 0.0)
      : model_(model),
        data_(scaled),
        skip_(skip),
        truncated_(truncated),
        gain_limit_(gain_limit),
        units_(model.units()) {
    offsets_.push_back(0);
    for (const MisoUnit& u : units_) offsets_.push_back(offsets_.back() + u.num_weights());
  }

  int num_weights() const { return offsets_.back(); }

  Eigen::VectorXd Weights() const {
    Eigen::VectorXd w(num_weights());
    for (size_t i = 0; i < units_.size(); ++i) {
      w.segment(offsets_[i], units_[i].num_weights()) = units_[i].weights();
    }
    return w;
  }

  void Evaluate(const Eigen::VectorXd& w, Eigen::VectorXd* e, Eigen::MatrixXd* jac) {
    const ModelOrders& o = model_.orders();
    const int p = model_.num_outputs(), m = model_.num_inputs();
    const int t0 = o.first_sample(), start = std::max(t0, skip_);
    const int np = num_weights();
    const bool oe = model_.type().structure == Structure::kOe;
    for (size_t i = 0; i < units_.size(); ++i) {
      units_[i].set_weights(w.segment(offsets_[i], units_[i].num_weights()));
      if (!oe) LimitResidualGain(&units_[i], o, m, p, gain_limit_);
    }
    Eigen::Index rows = 0;
    for (const IoSequence& q : data_) rows += static_cast<Eigen::Index>(q.size() - start) * p;
    e->resize(rows);
    if (jac != nullptr) jac->resize(rows, np);
    Eigen::VectorXd phi(model_.num_regressors()), dw, dphi, yh(p);
    Eigen::Index r = 0;
    for (const IoSequence& q : data_) {
      const int n = q.size();
      Eigen::MatrixXd yw = q.y, ew = Eigen::MatrixXd::Zero(p, n);
      // gt_.col((t − t0)·p + i) = dŷ_i(t)/dw
      if (jac != nullptr) gt_.resize(np, static_cast<Eigen::Index>(n - t0) * p);
      for (int t = t0; t < n; ++t) {
        for (int i = 0; i < p; ++i) {
          FillRegressor(o, q.u, yw, ew, i, t, phi);
          if (jac == nullptr) {
            yh(i) = units_[i].Evaluate(phi);
            continue;
          }
          yh(i) = units_[i].Evaluate(phi, &dw, &dphi);
          Eigen::Ref<Eigen::VectorXd> col = gt_.col(static_cast<Eigen::Index>(t - t0) * p + i);
          col.setZero();
          col.segment(offsets_[i], dw.size()) = dw;
          if (truncated_) continue;
          if (oe) {
            for (int l = 0; l < p; ++l) {
              for (int tau = 1; tau <= o.na && t - tau >= t0; ++tau) {
                const double d = dphi(o.output_index(l, tau));
                if (d != 0.0) col += d * gt_.col(static_cast<Eigen::Index>(t - tau - t0) * p + l);
              }
            }
          } else {
            for (int tau = 1; tau <= o.nc && t - tau >= t0; ++tau) {
              const double d = dphi(o.residual_index(m, p, tau));
              if (d != 0.0) col -= d * gt_.col(static_cast<Eigen::Index>(t - tau - t0) * p + i);
            }
          }
        }
        if (oe) {
          yw.col(t) = yh;
        } else {
          ew.col(t) = q.y.col(t) - yh;
        }
        if (t < start) continue;
        e->segment(r, p) = yh - q.y.col(t);
        if (jac != nullptr) {
          jac->middleRows(r, p) =
              gt_.middleCols(static_cast<Eigen::Index>(t - t0) * p, p).transpose();
        }
        r += p;
      }
    }
  }

  // The trained weights back into the model's units (as Evaluate uses them).
  void Store(const Eigen::VectorXd& w, std::vector<MisoUnit>* units) const {
    const ModelOrders& o = model_.orders();
    for (size_t i = 0; i < units->size(); ++i) {
      (*units)[i].set_weights(w.segment(offsets_[i], (*units)[i].num_weights()));
      if (model_.type().structure == Structure::kArmax) {
        LimitResidualGain(&(*units)[i], o, model_.num_inputs(), model_.num_outputs(), gain_limit_);
      }
    }
  }

 private:
  const SysidModel& model_;
  const std::vector<IoSequence>& data_;
  int skip_;
  bool truncated_;
  double gain_limit_;
  std::vector<MisoUnit> units_;  // scratch copies evaluated at trial weights
  std::vector<int> offsets_;
  Eigen::MatrixXd gt_;  // dŷ/dw as columns
};

void Record(FitReport* report, const std::string& stage, const LmResult& r) {
  if (report == nullptr) return;
  report->stages.push_back(stage);
  report->epochs.push_back(r.epochs);
  report->stop_reasons.push_back(r.stop_reason);
  report->mse_final.push_back(r.mse_final);
}

LmOptions MakeLmOptions(const SysidOptions& o, const std::string& stage) {
  LmOptions lm;
  lm.epochs = o.epochs;
  lm.goal = o.goal;
  lm.min_grad = o.min_grad;
  lm.weight_decay = o.weight_decay;
  lm.num_threads = 1;  // results independent of the machine
  if (o.on_epoch) {
    auto cb = o.on_epoch;
    lm.on_epoch = [cb, stage](int epoch, double mse, double, double, double) {
      cb(stage, epoch, mse);
    };
  }
  return lm;
}

// Series-parallel training of every output's unit on measured regressors
// (residual lags 0).
void TrainArx(SysidModel* model, const std::vector<IoSequence>& scaled, const SysidOptions& o,
              FitReport* report) {
  for (int i = 0; i < model->num_outputs(); ++i) {
    Eigen::MatrixXd phi, target;
    BuildRegressors(model->orders(), scaled, o.skip, i, nullptr, &phi, &target);
    MisoUnit& unit = (*model->mutable_units())[i];
    unit.Initialize(o.seed + static_cast<uint64_t>(i), Ranges(phi));
    const std::string stage = "arx y" + std::to_string(i);
    if (unit.kind() == UnitKind::kMlp) {
      LmOptions lm = MakeLmOptions(o, stage);
      lm.validation_fraction = o.validation_fraction;
      lm.split_seed = o.seed + static_cast<uint64_t>(i);
      Record(report, stage, TrainLevenbergMarquardt(unit.mutable_mlp(), phi, target, lm));
      continue;
    }
    // ŷ = F w: e = F w − t, J = F
    const Eigen::MatrixXd f = unit.Features(phi);
    const Eigen::VectorXd t = target.row(0).transpose();
    Eigen::VectorXd w = unit.weights();
    auto residuals = [&](const Eigen::VectorXd& x, Eigen::VectorXd* e, Eigen::MatrixXd* j) {
      e->noalias() = f * x;
      *e -= t;
      if (j != nullptr) *j = f;
    };
    Record(report, stage, TrainLevenbergMarquardtResiduals(&w, residuals, MakeLmOptions(o, stage)));
    unit.set_weights(w);
  }
}

void TrainElman(SysidModel* model, const std::vector<IoSequence>& scaled, const SysidOptions& o,
                FitReport* report) {
  const ModelOrders& ord = model->orders();
  const int t0 = ord.first_sample();
  for (int i = 0; i < model->num_outputs(); ++i) {
    std::vector<Eigen::MatrixXd> phis;
    std::vector<Eigen::VectorXd> targets;
    std::vector<int> first_used;
    for (const IoSequence& q : scaled) {
      Eigen::MatrixXd phi(model->num_regressors(), q.size() - t0);
      Eigen::VectorXd t(q.size() - t0);
      for (int k = t0; k < q.size(); ++k) {
        FillRegressor(ord, q.u, q.y, q.y, i, k, phi.col(k - t0));
        t(k - t0) = q.y(i, k);
      }
      phis.push_back(std::move(phi));
      targets.push_back(std::move(t));
      first_used.push_back(std::max(0, o.skip - t0));
    }
    ElmanNetwork& net = (*model->mutable_elman())[i];
    net.Initialize(o.seed + static_cast<uint64_t>(i));
    GdxOptions g = o.gdx;
    g.epochs = o.epochs;
    g.goal = o.goal;
    const std::string stage = "elman y" + std::to_string(i);
    if (o.on_epoch) {
      auto cb = o.on_epoch;
      g.on_epoch = [cb, stage](int epoch, double mse, double) { cb(stage, epoch, mse); };
    }
    const GdxResult r = TrainElmanGdx(&net, phis, targets, first_used, g);
    if (report != nullptr) {
      report->stages.push_back(stage);
      report->epochs.push_back(r.epochs);
      report->stop_reasons.push_back(r.stop_reason);
      report->mse_final.push_back(r.mse_final);
    }
  }
}

}  // namespace

const char* StructureName(Structure structure) {
  switch (structure) {
    case Structure::kArx:
      return "arx";
    case Structure::kArmax:
      return "armax";
    case Structure::kOe:
      return "oe";
  }
  return "?";
}

Structure ParseStructure(const std::string& name) {
  for (Structure s : {Structure::kArx, Structure::kArmax, Structure::kOe}) {
    if (name == StructureName(s)) return s;
  }
  throw InvalidArgument("unknown model structure '" + name + "'; use arx, armax or oe");
}

ModelType ParseModelName(const std::string& name) {
  if (name == "nnarx") return {UnitKind::kMlp, Structure::kArx};
  if (name == "nnarmax") return {UnitKind::kMlp, Structure::kArmax};
  if (name == "nnoe") return {UnitKind::kMlp, Structure::kOe};
  if (name == "lnu") return {UnitKind::kLnu, Structure::kArx};
  if (name == "qnu") return {UnitKind::kQnu, Structure::kArx};
  if (name == "elman") return {UnitKind::kElman, Structure::kArx};
  const size_t dash = name.find('-');
  if (dash != std::string::npos) {
    ModelType t{ParseUnitKind(name.substr(0, dash)), ParseStructure(name.substr(dash + 1))};
    if (t.unit == UnitKind::kElman && t.structure != Structure::kArx) {
      throw InvalidArgument("the Elman network uses the NNARX regressor only (elman or elman-arx)");
    }
    return t;
  }
  throw InvalidArgument("unknown model '" + name +
                        "'; use nnarx, nnarmax, nnoe, lnu, qnu, elman or UNIT-STRUCTURE "
                        "(e.g. lnu-oe, qnu-armax)");
}

std::string ModelName(const ModelType& type) {
  const char* names[] = {"nnarx", "nnarmax", "nnoe", "lnu", "qnu", "elman"};
  for (const char* n : names) {
    const ModelType t = ParseModelName(n);
    if (t.unit == type.unit && t.structure == type.structure) return n;
  }
  return std::string(UnitKindName(type.unit)) + "-" + StructureName(type.structure);
}

SysidModel::SysidModel(ModelType type, ModelOrders orders, int num_inputs, int num_outputs,
                       std::vector<int> hidden)
    : type_(type),
      orders_(orders),
      num_inputs_(num_inputs),
      num_outputs_(num_outputs),
      hidden_(std::move(hidden)),
      input_scaling_(Scaling::Identity(num_inputs)),
      output_scaling_(Scaling::Identity(num_outputs)) {
  ValidateOrders(orders_, num_inputs_, num_outputs_);
  if (type_.unit == UnitKind::kElman && type_.structure != Structure::kArx) {
    throw InvalidArgument("the Elman network uses the NNARX regressor only");
  }
  if (type_.structure != Structure::kArmax && orders_.nc > 0) {
    throw InvalidArgument("nc = " + std::to_string(orders_.nc) +
                          " residual lags need the ARMAX structure (nnarmax); set nc = 0");
  }
  if (type_.structure == Structure::kArmax && orders_.nc < 1) {
    throw InvalidArgument("an ARMAX model needs nc >= 1 residual lags");
  }
  if (type_.structure == Structure::kOe && orders_.na < 1) {
    throw InvalidArgument("an output-error model feeds back its outputs: give na >= 1");
  }
  for (int h : hidden_) {
    if (h < 1) throw InvalidArgument("hidden layer sizes must be >= 1");
  }
  const int n = num_regressors();
  for (int i = 0; i < num_outputs_; ++i) {
    if (type_.unit == UnitKind::kElman) {
      if (hidden_.size() != 1 && hidden_.size() != 2) {
        throw InvalidArgument("an Elman network has one or two hidden layers: give their sizes");
      }
      elman_.emplace_back(n, hidden_);
    } else {
      units_.emplace_back(type_.unit, n,
                          type_.unit == UnitKind::kMlp ? hidden_ : std::vector<int>{});
    }
  }
}

int SysidModel::num_weights() const {
  int w = 0;
  for (const MisoUnit& u : units_) w += u.num_weights();
  for (const ElmanNetwork& e : elman_) w += e.num_weights();
  return w;
}

void SysidModel::set_scalings(Scaling input, Scaling output) {
  input.Validate(num_inputs_, "sysid input scaling");
  output.Validate(num_outputs_, "sysid output scaling");
  input_scaling_ = std::move(input);
  output_scaling_ = std::move(output);
}

IoSequence SysidModel::Scale(const IoSequence& raw) const {
  if (raw.u.rows() != num_inputs_ || raw.y.rows() != num_outputs_ || raw.u.cols() != raw.y.cols()) {
    throw InvalidArgument("the data have " + std::to_string(raw.u.rows()) + " inputs and " +
                          std::to_string(raw.y.rows()) + " outputs (" +
                          std::to_string(raw.u.cols()) + " and " + std::to_string(raw.y.cols()) +
                          " samples) but the model has " + std::to_string(num_inputs_) + " and " +
                          std::to_string(num_outputs_));
  }
  IoSequence s;
  s.u = num_inputs_ > 0 ? input_scaling_.Apply(raw.u) : raw.u;
  s.y = output_scaling_.Apply(raw.y);
  return s;
}

Eigen::MatrixXd SysidModel::Predict(const IoSequence& sequence, int horizon) const {
  if (horizon < 0) {
    throw InvalidArgument("horizon must be >= 1 (k-step) or 0 (simulation), got " +
                          std::to_string(horizon));
  }
  ValidateSequences({sequence}, orders_, 0, num_inputs_, num_outputs_);
  const IoSequence s = Scale(sequence);
  Runner runner(*this, s);
  Eigen::MatrixXd y;
  if (horizon == 0 || type_.structure == Structure::kOe) {
    y = runner.Simulate();
  } else {
    y = runner.KStep(horizon);
  }
  return output_scaling_.Invert(y);
}

double SysidModel::EvaluateRegressor(int output,
                                     const Eigen::Ref<const Eigen::VectorXd>& raw_phi) const {
  if (type_.unit == UnitKind::kElman) {
    throw InvalidArgument("an Elman network has a state; EvaluateRegressor needs a static unit");
  }
  if (output < 0 || output >= num_outputs_ || raw_phi.size() != num_regressors()) {
    throw InvalidArgument("EvaluateRegressor: bad output index or regressor size");
  }
  Eigen::VectorXd phi = raw_phi;
  const ModelOrders& o = orders_;
  for (int l = 0; l < num_outputs_; ++l) {
    for (int tau = 1; tau <= o.na; ++tau) {
      const int k = o.output_index(l, tau);
      phi(k) = (phi(k) - output_scaling_.offset(l)) * output_scaling_.scale(l);
    }
  }
  for (int j = 0; j < num_inputs_; ++j) {
    for (int tau = 0; tau < o.nb; ++tau) {
      const int k = o.input_index(num_outputs_, j, tau);
      phi(k) = (phi(k) - input_scaling_.offset(j)) * input_scaling_.scale(j);
    }
  }
  for (int tau = 1; tau <= o.nc; ++tau) {
    phi(o.residual_index(num_inputs_, num_outputs_, tau)) *= output_scaling_.scale(output);
  }
  const double y = units_[output].Evaluate(phi);
  return y / output_scaling_.scale(output) + output_scaling_.offset(output);
}

double ResidualGainBound(const SysidModel& model, int output) {
  if (model.type().unit == UnitKind::kElman || output < 0 || output >= model.num_outputs()) {
    throw InvalidArgument("ResidualGainBound: needs an MLP/LNU/QNU model and an output index");
  }
  return UnitResidualGainBound(model.units()[output], model.orders(), model.num_inputs(),
                               model.num_outputs());
}

void RecurrentResiduals(const SysidModel& model, const std::vector<IoSequence>& scaled, int skip,
                        bool truncated, const Eigen::VectorXd& weights, Eigen::VectorXd* residuals,
                        Eigen::MatrixXd* jacobian) {
  if (model.type().structure == Structure::kArx || model.type().unit == UnitKind::kElman) {
    throw InvalidArgument("RecurrentResiduals needs an ARMAX or OE model of MLP/LNU/QNU units");
  }
  ValidateSequences(scaled, model.orders(), skip, model.num_inputs(), model.num_outputs());
  RecurrentProblem problem(model, scaled, skip, truncated);
  if (weights.size() != problem.num_weights()) {
    throw InvalidArgument("RecurrentResiduals: the model has " +
                          std::to_string(problem.num_weights()) + " weights, got " +
                          std::to_string(weights.size()));
  }
  problem.Evaluate(weights, residuals, jacobian);
}

SysidModel FitModel(const std::vector<IoSequence>& data, const SysidOptions& options,
                    FitReport* report) {
  const auto started = std::chrono::steady_clock::now();
  ValidateSequences(data, options.orders, options.skip);
  if (options.epochs < 0) throw InvalidArgument("epochs must be >= 0");
  if (!(options.weight_decay >= 0.0)) throw InvalidArgument("weight decay must be >= 0");
  if (!(options.residual_gain_limit >= 0.0)) {
    throw InvalidArgument("the residual gain limit must be >= 0 (0 = unconstrained)");
  }
  const int m = static_cast<int>(data[0].u.rows());
  const int p = static_cast<int>(data[0].y.rows());
  std::vector<int> hidden = options.hidden;
  if (options.type.unit == UnitKind::kLnu || options.type.unit == UnitKind::kQnu) hidden.clear();
  SysidModel model(options.type, options.orders, m, p, hidden);
  // zero mean, unit variance (seed 000)
  model.set_scalings(
      m > 0 ? FitScaling(ScalingKind::kZScore, Concatenate(data, true)) : Scaling::Identity(0),
      FitScaling(ScalingKind::kZScore, Concatenate(data, false)));
  std::vector<IoSequence> scaled;
  for (const IoSequence& q : data) scaled.push_back(model.Scale(q));
  if (report != nullptr) {
    *report = FitReport();
    for (const IoSequence& q : data) {
      report->num_samples += q.size() - std::max(options.orders.first_sample(), options.skip);
    }
  }

  if (options.type.unit == UnitKind::kElman) {
    TrainElman(&model, scaled, options, report);
  } else {
    TrainArx(&model, scaled, options, report);
    if (options.type.structure != Structure::kArx) {
      // the ARX fit saw residual inputs 0: their weights start at 0
      const ModelOrders& o = model.orders();
      for (MisoUnit& unit : *model.mutable_units()) {
        Eigen::VectorXd w = unit.weights();
        for (int tau = 1; tau <= o.nc; ++tau) {
          const int j = o.residual_index(m, p, tau);
          for (int k = 0; k < w.size(); ++k) {
            if (unit.WeightTouchesRegressor(k, j)) w(k) = 0.0;
          }
        }
        unit.set_weights(w);
      }
      RecurrentProblem problem(model, scaled, options.skip, options.truncated_jacobian,
                               options.residual_gain_limit);
      Eigen::VectorXd w = problem.Weights();
      auto residuals = [&problem](const Eigen::VectorXd& x, Eigen::VectorXd* e,
                                  Eigen::MatrixXd* j) { problem.Evaluate(x, e, j); };
      const std::string stage =
          std::string(options.type.structure == Structure::kOe ? "oe" : "armax") + " recurrent";
      Record(report, stage,
             TrainLevenbergMarquardtResiduals(&w, residuals, MakeLmOptions(options, stage)));
      problem.Store(w, model.mutable_units());
    }
  }
  if (report != nullptr) {
    report->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  return model;
}

}  // namespace sysid
}  // namespace demogym
