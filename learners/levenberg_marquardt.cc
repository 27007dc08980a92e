#include "learners/levenberg_marquardt.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <thread>
#include <utility>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

constexpr Eigen::Index kJacobianBlock = 512;  // samples per Jacobian block
constexpr Eigen::Index kForwardBlock = 2048;  // samples per forward block
constexpr Eigen::Index kMinChunk = 2048;      // samples per chunk, at least
constexpr int kMaxChunks = 8;
constexpr double kAccumulatorBytes = 256e6;  // all chunks' JᵀJ together
constexpr double kMuMin = 1e-20;             // trainlm's floor on μ

struct Range {
  Eigen::Index begin;
  Eigen::Index end;
};

// A fixed partition of n samples that depends on n and the weight count
// only (never on the thread count). Each chunk holds a num_weights² JᵀJ
// accumulator, so big networks get fewer chunks.
std::vector<Range> MakeChunks(Eigen::Index n, int num_weights) {
  const Eigen::Index wanted = (n + kMinChunk - 1) / kMinChunk;
  const double bytes = 8.0 * num_weights * num_weights;
  const Eigen::Index affordable =
      std::max<Eigen::Index>(1, static_cast<Eigen::Index>(kAccumulatorBytes / bytes));
  const int num =
      static_cast<int>(std::clamp<Eigen::Index>(std::min(wanted, affordable), 1, kMaxChunks));
  std::vector<Range> chunks(num);
  for (int c = 0; c < num; ++c) chunks[c] = {n * c / num, n * (c + 1) / num};
  return chunks;
}

// Runs fn(0..num_tasks-1) on up to num_threads threads; task i goes to
// thread i mod T. Rethrows the first exception of any task.
template <typename Fn>
void ParallelFor(int num_tasks, int num_threads, const Fn& fn) {
  const int t = std::min(num_threads, num_tasks);
  if (t <= 1) {
    for (int i = 0; i < num_tasks; ++i) fn(i);
    return;
  }
  std::vector<std::exception_ptr> errors(t);
  auto run = [&](int worker) {
    try {
      for (int i = worker; i < num_tasks; i += t) fn(i);
    } catch (...) {
      errors[worker] = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(t - 1);
  for (int w = 1; w < t; ++w) threads.emplace_back(run, w);
  run(0);
  for (std::thread& th : threads) th.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

// One data set in the network's scaled space.
struct Problem {
  Eigen::MatrixXd x;          // scaled inputs, n_in x N
  Eigen::MatrixXd t;          // scaled targets, n_out x N
  Eigen::MatrixXd t_rows;     // tᵀ, N x n_out (for the Jacobian pass)
  Eigen::VectorXd unit_gain;  // 1/scale_k²: scaled squared error → target units
  std::vector<Range> chunks;

  Eigen::Index size() const { return x.cols(); }
};

Problem MakeProblem(const Mlp& net, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                    const Eigen::Ref<const Eigen::MatrixXd>& targets) {
  Problem p;
  p.x = net.input_scaling().Apply(inputs);
  p.t = net.output_scaling().Apply(targets);
  p.t_rows = p.t.transpose();
  p.unit_gain = net.output_scaling().scale.array().square().inverse();
  p.chunks = MakeChunks(p.size(), net.num_weights());
  return p;
}

struct Errors {
  double sse_scaled = 0.0;  // Σ e² on scaled outputs
  double sse_units = 0.0;   // Σ (e/scale)² in target units
};

Errors SumInOrder(const std::vector<Errors>& parts) {
  Errors total;
  for (const Errors& part : parts) {
    total.sse_scaled += part.sse_scaled;
    total.sse_units += part.sse_units;
  }
  return total;
}

// Forward passes kept per chunk and per block of kJacobianBlock samples, so
// that the Jacobian pass after an accepted step need not repeat them.
using Tapes = std::vector<std::vector<MlpTape>>;

// Whether the tapes of two full passes over p fit in max_bytes.
bool CanCacheTapes(const Mlp& net, const Problem& p, double max_bytes) {
  double per_sample = net.num_inputs();
  for (int l = 1; l <= net.num_layers(); ++l) per_sample += 3.0 * net.layer_sizes()[l];
  return 2.0 * 8.0 * per_sample * static_cast<double>(p.size()) <= max_bytes;
}

// Sum of squared errors of `net` on the training problem, by blocks of
// kJacobianBlock samples; the forward passes go to *tapes when given.
Errors EvaluateTraining(const Mlp& net, const Problem& p, int num_threads, Tapes* tapes) {
  std::vector<Errors> parts(p.chunks.size());
  if (tapes != nullptr) tapes->resize(p.chunks.size());
  ParallelFor(static_cast<int>(p.chunks.size()), num_threads, [&](int c) {
    MlpTape scratch;
    Eigen::MatrixXd e;
    Errors sum;
    int block = 0;
    for (Eigen::Index b = p.chunks[c].begin; b < p.chunks[c].end; b += kJacobianBlock, ++block) {
      const Eigen::Index len = std::min(kJacobianBlock, p.chunks[c].end - b);
      MlpTape* tape = &scratch;
      if (tapes != nullptr) {
        if (static_cast<int>((*tapes)[c].size()) <= block) (*tapes)[c].resize(block + 1);
        tape = &(*tapes)[c][block];
      }
      net.Record(p.x.middleCols(b, len), tape);
      e = tape->activations.back() - p.t_rows.middleRows(b, len);
      sum.sse_scaled += e.squaredNorm();
      sum.sse_units += (e.array().square().rowwise() * p.unit_gain.transpose().array()).sum();
    }
    parts[c] = sum;
  });
  return SumInOrder(parts);
}

// Sum of squared errors of `net` on `p` (validation), by forward blocks.
Errors Evaluate(const Mlp& net, const Problem& p, int num_threads) {
  std::vector<Errors> parts(p.chunks.size());
  ParallelFor(static_cast<int>(p.chunks.size()), num_threads, [&](int c) {
    Eigen::MatrixXd y, e;
    Errors sum;
    for (Eigen::Index b = p.chunks[c].begin; b < p.chunks[c].end; b += kForwardBlock) {
      const Eigen::Index len = std::min(kForwardBlock, p.chunks[c].end - b);
      net.Forward(p.x.middleCols(b, len), &y);
      e = y - p.t.middleCols(b, len);
      sum.sse_scaled += e.squaredNorm();
      sum.sse_units += (e.array().square().colwise() * p.unit_gain.array()).sum();
    }
    parts[c] = sum;
  });
  return SumInOrder(parts);
}

// JᵀJ (lower triangle) and Jᵀe over all samples, never forming the full J.
class NormalEquations {
 public:
  NormalEquations(int num_chunks, int num_weights)
      : jtj_parts_(num_chunks), jte_parts_(num_chunks) {
    for (int c = 0; c < num_chunks; ++c) {
      jtj_parts_[c].resize(num_weights, num_weights);
      jte_parts_[c].resize(num_weights);
    }
  }

  // Uses the forward passes in *tapes (filled by EvaluateTraining at the
  // same weights) when given, else recomputes them.
  void Accumulate(const Mlp& net, const Problem& p, int num_threads, Tapes* tapes,
                  Eigen::MatrixXd* jtj, Eigen::VectorXd* jte) {
    ParallelFor(static_cast<int>(p.chunks.size()), num_threads, [&](int c) {
      Eigen::MatrixXd& h = jtj_parts_[c];
      Eigen::VectorXd& g = jte_parts_[c];
      h.setZero();
      g.setZero();
      MlpTape scratch;
      Eigen::MatrixXd jk;
      Eigen::VectorXd e;
      int block = 0;
      for (Eigen::Index b = p.chunks[c].begin; b < p.chunks[c].end; b += kJacobianBlock, ++block) {
        const Eigen::Index len = std::min(kJacobianBlock, p.chunks[c].end - b);
        MlpTape* tape = &scratch;
        if (tapes != nullptr) {
          tape = &(*tapes)[c][block];
        } else {
          net.Record(p.x.middleCols(b, len), tape);
        }
        for (int k = 0; k < net.num_outputs(); ++k) {
          // J_k of this block; H += J_kᵀ J_k, g += J_kᵀ e_k
          net.OutputJacobian(k, tape, &jk);
          e = tape->activations.back().col(k) - p.t_rows.col(k).segment(b, len);
          h.selfadjointView<Eigen::Lower>().rankUpdate(jk.transpose());
          g.noalias() += jk.transpose() * e;
        }
      }
    });
    // fixed reduction order
    *jtj = jtj_parts_[0];
    *jte = jte_parts_[0];
    for (size_t c = 1; c < jtj_parts_.size(); ++c) {
      *jtj += jtj_parts_[c];
      *jte += jte_parts_[c];
    }
  }

 private:
  std::vector<Eigen::MatrixXd> jtj_parts_;
  std::vector<Eigen::VectorXd> jte_parts_;
};

void CheckData(const Mlp& net, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
               const Eigen::Ref<const Eigen::MatrixXd>& targets, const std::string& what) {
  if (inputs.rows() != net.num_inputs()) {
    throw InvalidArgument(what + " inputs have " + std::to_string(inputs.rows()) +
                          " rows but the network has " + std::to_string(net.num_inputs()) +
                          " inputs (samples must be columns)");
  }
  if (targets.rows() != net.num_outputs()) {
    throw InvalidArgument(what + " targets have " + std::to_string(targets.rows()) +
                          " rows but the network has " + std::to_string(net.num_outputs()) +
                          " outputs (samples must be columns)");
  }
  if (inputs.cols() != targets.cols()) {
    throw InvalidArgument(what + " inputs have " + std::to_string(inputs.cols()) +
                          " samples but the targets have " + std::to_string(targets.cols()) +
                          "; give one target column per input column");
  }
  for (int m = 0; m < 2; ++m) {
    const Eigen::Ref<const Eigen::MatrixXd>& d = m == 0 ? inputs : targets;
    for (Eigen::Index j = 0; j < d.cols(); ++j) {
      for (Eigen::Index i = 0; i < d.rows(); ++i) {
        if (!std::isfinite(d(i, j))) {
          throw InvalidArgument(what + (m == 0 ? " inputs" : " targets") +
                                " have a non-finite value at row " + std::to_string(i) +
                                ", sample " + std::to_string(j) + "; drop or fix such samples");
        }
      }
    }
  }
}

void CheckOptions(const LmOptions& o) {
  auto fail = [](const std::string& m) { throw InvalidArgument("LmOptions: " + m); };
  if (o.epochs < 0) fail("epochs must be >= 0, got " + std::to_string(o.epochs));
  if (!(o.goal >= 0.0)) fail("goal must be >= 0 (an MSE), got " + std::to_string(o.goal));
  if (!(o.mu > 0.0) || !std::isfinite(o.mu)) fail("mu must be > 0, got " + std::to_string(o.mu));
  if (!(o.mu_dec > 0.0 && o.mu_dec < 1.0)) {
    fail("mu_dec must be in (0, 1), got " + std::to_string(o.mu_dec));
  }
  if (!(o.mu_inc > 1.0) || !std::isfinite(o.mu_inc)) {
    fail("mu_inc must be > 1, got " + std::to_string(o.mu_inc));
  }
  if (!(o.mu_max >= o.mu)) fail("mu_max must be >= mu, got " + std::to_string(o.mu_max));
  if (!(o.min_grad >= 0.0)) fail("min_grad must be >= 0, got " + std::to_string(o.min_grad));
  if (o.max_fail < 1) fail("max_fail must be >= 1, got " + std::to_string(o.max_fail));
  if (!(o.validation_fraction >= 0.0 && o.validation_fraction < 1.0)) {
    fail("validation_fraction must be in [0, 1), got " + std::to_string(o.validation_fraction));
  }
  if (!(o.weight_decay >= 0.0) || !std::isfinite(o.weight_decay)) {
    fail("weight_decay must be >= 0, got " + std::to_string(o.weight_decay));
  }
  if (o.num_threads < 0) fail("num_threads must be >= 0, got " + std::to_string(o.num_threads));
  if (!(o.max_cache_bytes >= 0.0)) {
    fail("max_cache_bytes must be >= 0, got " + std::to_string(o.max_cache_bytes));
  }
}

Eigen::MatrixXd SelectColumns(const Eigen::Ref<const Eigen::MatrixXd>& m,
                              const std::vector<Eigen::Index>& cols) {
  Eigen::MatrixXd out(m.rows(), static_cast<Eigen::Index>(cols.size()));
  for (size_t i = 0; i < cols.size(); ++i) out.col(i) = m.col(cols[i]);
  return out;
}

// The buffers of LmStep, kept across epochs.
struct StepBuffers {
  explicit StepBuffers(Eigen::Index p) : llt(p) {}
  Eigen::MatrixXd damped;
  Eigen::VectorXd dw, trial;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt;
};

// One Levenberg–Marquardt step from `weights` (trainlm's): solves
// (JᵀJ + (D + μ)I) Δw = −(Jᵀe + D w) for the trial w − Δw and hands a finite
// trial to `accept`, which keeps it and returns true when it lowers the
// performance; μ then falls by mu_dec (not below kMuMin). A failed try raises
// μ by mu_inc and solves again, until μ passes mu_max. Returns the failed tries.
template <typename Accept>
int LmStep(const Eigen::MatrixXd& jtj, const Eigen::VectorXd& g, const Eigen::VectorXd& weights,
           double d, const LmOptions& options, double* mu, StepBuffers* b, Accept accept) {
  int failed = 0;
  while (*mu <= options.mu_max) {
    b->damped = jtj;
    b->damped.diagonal().array() += d + *mu;
    b->llt.compute(b->damped);
    if (b->llt.info() == Eigen::Success) {
      b->dw.noalias() = b->llt.solve(g);
      b->trial = weights - b->dw;
      if (b->trial.allFinite() && accept(b->trial)) {
        *mu = std::max(*mu * options.mu_dec, kMuMin);
        return failed;
      }
    }
    *mu *= options.mu_inc;
    ++failed;
  }
  return failed;
}

// Why training stops at this epoch, in trainlm's order ("" = go on);
// `validation_failed`: max_fail validation rises in a row.
const char* StopReason(const LmOptions& options, int epoch, double mse, double grad_norm, double mu,
                       bool validation_failed) {
  if (mse <= options.goal) return "goal";
  if (epoch >= options.epochs) return "epochs";
  if (grad_norm < options.min_grad) return "min_grad";
  if (mu > options.mu_max) return "mu_max";
  if (validation_failed) return "max_fail";
  return "";
}

LmResult Train(Mlp* net, const Problem& train, const Problem* val, const LmOptions& options) {
  const int num_threads = options.num_threads > 0
                              ? options.num_threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int p = net->num_weights();
  const double d = options.weight_decay;
  const double train_count = static_cast<double>(train.size()) * net->num_outputs();
  const double val_count = val ? static_cast<double>(val->size()) * net->num_outputs() : 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();

  LmResult result;
  result.num_train = static_cast<int>(train.size());
  result.num_validation = val ? static_cast<int>(val->size()) : 0;

  // performance at the start
  const bool cache = CanCacheTapes(*net, train, options.max_cache_bytes);
  Tapes tapes, trial_tapes;
  Errors err = EvaluateTraining(*net, train, num_threads, cache ? &tapes : nullptr);
  double perf = err.sse_scaled + d * net->weights().squaredNorm();
  double mse = err.sse_units / train_count;
  double val_mse = val ? Evaluate(*net, *val, num_threads).sse_units / val_count : nan;
  double best_val = val_mse;
  Eigen::VectorXd best_weights = net->weights();
  int num_fail = 0;
  double mu = options.mu;

  NormalEquations normal(static_cast<int>(train.chunks.size()), p);
  Eigen::MatrixXd jtj;
  Eigen::VectorXd g;
  StepBuffers step(p);
  Mlp trial = *net;
  for (int epoch = 0;; ++epoch) {
    // gradient and Gauss–Newton matrix at the current weights
    normal.Accumulate(*net, train, num_threads, cache ? &tapes : nullptr, &jtj, &g);
    if (d > 0.0) g.noalias() += d * net->weights();
    const double grad_norm = g.norm();
    result.mse.push_back(mse);
    if (val) result.val_mse.push_back(val_mse);
    result.mu.push_back(mu);
    result.grad_norm.push_back(grad_norm);
    if (options.on_epoch) options.on_epoch(epoch, mse, val_mse, mu, grad_norm);

    result.stop_reason =
        StopReason(options, epoch, mse, grad_norm, mu, val && num_fail >= options.max_fail);
    if (!result.stop_reason.empty()) break;

    const int failed = LmStep(
        jtj, g, net->weights(), d, options, &mu, &step, [&](const Eigen::VectorXd& trial_weights) {
          trial.set_weights(trial_weights);
          const Errors err2 =
              EvaluateTraining(trial, train, num_threads, cache ? &trial_tapes : nullptr);
          const double perf2 = err2.sse_scaled + d * trial_weights.squaredNorm();
          if (!(perf2 < perf)) return false;
          net->set_weights(trial_weights);
          std::swap(tapes, trial_tapes);
          err = err2;
          perf = perf2;
          return true;
        });
    result.failed_tries.push_back(failed);
    result.epochs = epoch + 1;
    mse = err.sse_units / train_count;

    // validation: remember the best weights
    if (val) {
      val_mse = Evaluate(*net, *val, num_threads).sse_units / val_count;
      if (val_mse < best_val) {
        best_val = val_mse;
        best_weights = net->weights();
        result.best_epoch = epoch + 1;
        num_fail = 0;
      } else if (val_mse > best_val) {
        ++num_fail;
      }
    }
  }

  if (val) {
    net->set_weights(best_weights);
    result.mse_final = result.mse[result.best_epoch];
    result.val_mse_final = best_val;
  } else {
    result.best_epoch = result.epochs;
    result.mse_final = mse;
    result.val_mse_final = nan;
  }
  return result;
}

}  // namespace

LmResult TrainLevenbergMarquardt(Mlp* net, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                 const Eigen::Ref<const Eigen::MatrixXd>& targets,
                                 const LmOptions& options) {
  if (net == nullptr) throw InvalidArgument("TrainLevenbergMarquardt: net is null");
  CheckOptions(options);
  CheckData(*net, inputs, targets, "training");
  const Eigen::Index n = inputs.cols();
  if (n == 0) throw InvalidArgument("training data has no samples (0 columns)");
  if (options.validation_fraction == 0.0) {
    const Problem train = MakeProblem(*net, inputs, targets);
    return Train(net, train, nullptr, options);
  }
  // seeded random split (Fisher–Yates), both parts kept in sample order
  if (n < 2) throw InvalidArgument("a validation split needs at least 2 samples, got 1");
  const Eigen::Index n_val = std::clamp<Eigen::Index>(
      std::llround(options.validation_fraction * static_cast<double>(n)), 1, n - 1);
  std::vector<Eigen::Index> perm(n);
  for (Eigen::Index i = 0; i < n; ++i) perm[i] = i;
  Rng rng(options.split_seed);
  for (Eigen::Index i = n - 1; i > 0; --i) {
    const Eigen::Index j = static_cast<Eigen::Index>(rng.NextU64() % static_cast<uint64_t>(i + 1));
    std::swap(perm[i], perm[j]);
  }
  std::vector<Eigen::Index> val_idx(perm.begin(), perm.begin() + n_val);
  std::vector<Eigen::Index> train_idx(perm.begin() + n_val, perm.end());
  std::sort(val_idx.begin(), val_idx.end());
  std::sort(train_idx.begin(), train_idx.end());
  const Problem train =
      MakeProblem(*net, SelectColumns(inputs, train_idx), SelectColumns(targets, train_idx));
  const Problem val =
      MakeProblem(*net, SelectColumns(inputs, val_idx), SelectColumns(targets, val_idx));
  return Train(net, train, &val, options);
}

LmResult TrainLevenbergMarquardt(Mlp* net, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                 const Eigen::Ref<const Eigen::MatrixXd>& targets,
                                 const Eigen::Ref<const Eigen::MatrixXd>& validation_inputs,
                                 const Eigen::Ref<const Eigen::MatrixXd>& validation_targets,
                                 const LmOptions& options) {
  if (net == nullptr) throw InvalidArgument("TrainLevenbergMarquardt: net is null");
  CheckOptions(options);
  if (options.validation_fraction != 0.0 && validation_inputs.cols() > 0) {
    throw InvalidArgument(
        "give either explicit validation data or validation_fraction > 0, not both");
  }
  if (validation_inputs.cols() == 0 && validation_targets.cols() == 0) {
    return TrainLevenbergMarquardt(net, inputs, targets, options);
  }
  CheckData(*net, inputs, targets, "training");
  CheckData(*net, validation_inputs, validation_targets, "validation");
  if (inputs.cols() == 0) throw InvalidArgument("training data has no samples (0 columns)");
  const Problem train = MakeProblem(*net, inputs, targets);
  const Problem val = MakeProblem(*net, validation_inputs, validation_targets);
  return Train(net, train, &val, options);
}

LmResult TrainLevenbergMarquardtResiduals(Eigen::VectorXd* weights,
                                          const ResidualFunction& residuals,
                                          const LmOptions& options) {
  if (weights == nullptr || weights->size() == 0) {
    throw InvalidArgument("TrainLevenbergMarquardtResiduals needs a non-empty weight vector");
  }
  if (!residuals) throw InvalidArgument("TrainLevenbergMarquardtResiduals: no residual function");
  CheckOptions(options);
  if (options.validation_fraction != 0.0) {
    throw InvalidArgument(
        "TrainLevenbergMarquardtResiduals has no validation split; "
        "set validation_fraction = 0");
  }
  const Eigen::Index p = weights->size();
  const double d = options.weight_decay;
  Eigen::VectorXd e, e2, g;
  Eigen::MatrixXd jac, jtj;
  residuals(*weights, &e, &jac);
  const Eigen::Index m = e.size();
  if (m == 0) throw InvalidArgument("the residual function returned no residuals");
  if (jac.rows() != m || jac.cols() != p) {
    throw InvalidArgument("the residual function returned a " + std::to_string(jac.rows()) + " x " +
                          std::to_string(jac.cols()) + " Jacobian for " + std::to_string(m) +
                          " residuals and " + std::to_string(p) + " weights");
  }
  if (!e.allFinite() || !jac.allFinite()) {
    throw InvalidArgument("the residuals or their Jacobian are not finite at the initial weights");
  }
  LmResult result;
  result.num_train = static_cast<int>(m);
  double perf = e.squaredNorm() + d * weights->squaredNorm();
  double mse = e.squaredNorm() / static_cast<double>(m);
  double mu = options.mu;
  StepBuffers step(p);
  for (int epoch = 0;; ++epoch) {
    if (epoch > 0) residuals(*weights, &e, &jac);
    jtj.noalias() = jac.transpose() * jac;
    g.noalias() = jac.transpose() * e;
    if (d > 0.0) g.noalias() += d * *weights;
    const double grad_norm = g.norm();
    result.mse.push_back(mse);
    result.mu.push_back(mu);
    result.grad_norm.push_back(grad_norm);
    if (options.on_epoch) {
      options.on_epoch(epoch, mse, std::numeric_limits<double>::quiet_NaN(), mu, grad_norm);
    }
    result.stop_reason = StopReason(options, epoch, mse, grad_norm, mu, false);
    if (!result.stop_reason.empty()) break;

    const int failed =
        LmStep(jtj, g, *weights, d, options, &mu, &step, [&](const Eigen::VectorXd& trial) {
          residuals(trial, &e2, nullptr);
          const double perf2 = e2.allFinite() && e2.size() == m
                                   ? e2.squaredNorm() + d * trial.squaredNorm()
                                   : std::numeric_limits<double>::infinity();
          if (!(perf2 < perf)) return false;
          *weights = trial;
          perf = perf2;
          mse = e2.squaredNorm() / static_cast<double>(m);
          return true;
        });
    result.failed_tries.push_back(failed);
    result.epochs = epoch + 1;
  }
  result.best_epoch = result.epochs;
  result.mse_final = mse;
  result.val_mse_final = std::numeric_limits<double>::quiet_NaN();
  return result;
}

}  // namespace demogym
