#include "learners/mlp_ensemble.h"

#include "core/status.h"

namespace demogym {

Mlp AverageEnsemble(const std::vector<Mlp>& members) {
  if (members.empty()) throw InvalidArgument("an ensemble needs at least one member");
  const Mlp& first = members.front();
  for (const Mlp& m : members) {
    if (m.layer_sizes() != first.layer_sizes() || m.activations() != first.activations()) {
      throw InvalidArgument("the ensemble's members differ in layer sizes or activations");
    }
  }
  if (first.activations().back() != Activation::kPurelin) {
    throw InvalidArgument("an averaged ensemble needs a purelin output layer");
  }
  const int k_count = static_cast<int>(members.size());
  const int layers = first.num_layers();
  const std::vector<int>& sizes = first.layer_sizes();
  std::vector<int> out_sizes = sizes;
  for (int l = 1; l < layers; ++l) out_sizes[l] = sizes[l] * k_count;
  Mlp out(out_sizes, first.activations());
  out.set_input_scaling(Scaling::Identity(sizes.front()));
  out.set_output_scaling(Scaling::Identity(sizes.back()));
  Eigen::VectorXd w = Eigen::VectorXd::Zero(out.num_weights());

  for (int k = 0; k < k_count; ++k) {
    const Mlp& m = members[k];
    const Eigen::VectorXd& mw = m.weights();
    for (int l = 1; l <= layers; ++l) {
      const int rows = sizes[l], cols = sizes[l - 1];
      const int out_rows = out_sizes[l], out_cols = out_sizes[l - 1];
      Eigen::Map<const Eigen::MatrixXd> W(mw.data() + m.weight_offset(l), rows, cols);
      Eigen::Map<const Eigen::VectorXd> b(mw.data() + m.weight_offset(l) + rows * cols, rows);
      Eigen::Map<Eigen::MatrixXd> OW(w.data() + out.weight_offset(l), out_rows, out_cols);
      Eigen::Map<Eigen::VectorXd> ob(w.data() + out.weight_offset(l) + out_rows * out_cols,
                                     out_rows);
      Eigen::MatrixXd Wk = W;
      Eigen::VectorXd bk = b;
      if (l == 1) {  // the input scaling folded in: W (x - o) * s
        const Scaling& in = m.input_scaling();
        Wk = W * in.scale.asDiagonal();
        bk = b - Wk * in.offset;
      }
      if (l == layers) {  // the output scaling inverted, averaged: y / s + o
        const Scaling& o = m.output_scaling();
        Wk = (o.scale.cwiseInverse().asDiagonal() * Wk) / k_count;
        bk = (bk.cwiseQuotient(o.scale) + o.offset) / k_count;
        const int col0 = layers == 1 ? 0 : k * cols;
        OW.block(0, col0, rows, cols) = Wk;
        ob += bk;
      } else {
        const int col0 = l == 1 ? 0 : k * cols;
        OW.block(k * rows, col0, rows, cols) = Wk;
        ob.segment(k * rows, rows) = bk;
      }
    }
  }
  out.set_weights(w);
  return out;
}

}  // namespace demogym
