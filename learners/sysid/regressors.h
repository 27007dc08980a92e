// Regressors of the NNARX / NNARMAX / NNOE model structures (seeds 000, 002).
//
// Data are input/output sequences with samples as COLUMNS: u (n_u x N) and
// y (n_y x N). For output i the regressor at time t is
//   φ_i(t) = [ y_1(t−1) … y_1(t−na), …, y_p(t−1) … y_p(t−na),
//              u_1(t−nk) … u_1(t−nk−nb+1), …, u_m(t−nk) … u_m(t−nk−nb+1),
//              ε_i(t−1) … ε_i(t−nc) ]ᵀ                          (seed 002 eq. (4))
// (n_φ = p·na + m·nb + nc). Every output's past enters every network, so the
// SIMO model is p MISO networks in parallel with seed 000's regressors: its
// α network sees α, T_m and β lags, i.e. [α; β] as outputs, T_m as input.
// The residual lags ε_i(t−τ) = y_i(t−τ) − ŷ_i(t−τ) are network i's own
// (seed 000 eq. (36)–(37)); nc = 0 for NNARX and NNOE.
//
// The first time with a complete regressor is t0 = max(na, nk + nb − 1, nc);
// a sequence of N samples gives N − t0 regressors. "skip" (seed 000's
// settrain 'skip') leaves the samples t < skip of every sequence out of the
// training criterion as well, so the criterion runs over t ≥ max(t0, skip).
#ifndef DEMOGYM_LEARNERS_SYSID_REGRESSORS_H_
#define DEMOGYM_LEARNERS_SYSID_REGRESSORS_H_

#include <Eigen/Core>
#include <vector>

namespace demogym {
namespace sysid {

// One contiguous record (an episode or part of one).
struct IoSequence {
  Eigen::MatrixXd u;  // n_u x N, inputs
  Eigen::MatrixXd y;  // n_y x N, outputs
  int size() const { return static_cast<int>(y.cols()); }
};

struct ModelOrders {
  int na = 2;  // output lags
  int nb = 2;  // input lags (per input)
  int nk = 1;  // input delay, ≥ 0
  int nc = 0;  // residual lags (NNARMAX)

  // t0 = max(na, nk + nb − 1, nc).
  int first_sample() const;
  // n_φ = p·na + m·nb + nc.
  int regressor_size(int num_inputs, int num_outputs) const;
  // Index of y_l(t−τ), u_j(t−nk−τ'), ε(t−τ) in φ (τ ≥ 1, τ' ≥ 0).
  int output_index(int l, int tau) const { return l * na + tau - 1; }
  int input_index(int num_outputs, int j, int tau_prime) const {
    return num_outputs * na + j * nb + tau_prime;
  }
  int residual_index(int num_inputs, int num_outputs, int tau) const {
    return num_outputs * na + num_inputs * nb + tau - 1;
  }
};

// Throws InvalidArgument for negative orders or an empty regressor.
void ValidateOrders(const ModelOrders& orders, int num_inputs, int num_outputs);

// Throws InvalidArgument (the message says which sequence and what to do) for
// no sequences, an empty sequence, u and y of different lengths, different
// channel counts across sequences, non-finite values, a sequence no longer
// than t0 (lags larger than the data) or skip ≥ N (no sample left for the
// criterion). num_inputs/num_outputs < 0 take the first sequence's counts.
void ValidateSequences(const std::vector<IoSequence>& sequences, const ModelOrders& orders,
                       int skip, int num_inputs = -1, int num_outputs = -1);

// Fills phi = φ_i(t) from the outputs `y` (n_y x N; measured or predicted,
// whatever the caller feeds back), the inputs `u` and the residuals `e`
// (n_y x N; ignored when nc = 0). Requires t ≥ t0.
void FillRegressor(const ModelOrders& orders, const Eigen::Ref<const Eigen::MatrixXd>& u,
                   const Eigen::Ref<const Eigen::MatrixXd>& y,
                   const Eigen::Ref<const Eigen::MatrixXd>& e, int output, int t,
                   Eigen::Ref<Eigen::VectorXd> phi);

// Regressors of output `output` with measured outputs, stacked over the
// sequences for t ≥ max(t0, skip): *phi (n_φ x M) and *targets (1 x M,
// y_output(t)). `residuals` (one n_y x N matrix per sequence) fills the
// ε lags; null means ε = 0. Validates as ValidateSequences.
void BuildRegressors(const ModelOrders& orders, const std::vector<IoSequence>& sequences, int skip,
                     int output, const std::vector<Eigen::MatrixXd>* residuals,
                     Eigen::MatrixXd* phi, Eigen::MatrixXd* targets);

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_REGRESSORS_H_
