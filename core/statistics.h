// Small-sample statistics for success rates and scores across seeds and
// tasks. clients/python/demogym/learning/statistics.py is the twin: the same
// definitions, generator, resampling order and order of floating-point
// operations, so its bootstrap intervals have the same bytes
// (tests/core/statistics_golden.json checks both; docs/design.md §8.4).
//
// Single samples
//   WilsonInterval(k, n, z): the Wilson score interval of a binomial
//     proportion p^ = k / n (Wilson 1927),
//       centre    = (p^ + z^2 / 2n) / (1 + z^2 / n),
//       halfwidth = z / (1 + z^2 / n) * sqrt(p^ (1 - p^) / n + z^2 / 4n^2),
//     clamped to [0, 1]; z = 1.959964 gives the 95 % interval. Unlike the
//     normal (Wald) interval it is never empty at k = 0 or k = n: 0/36 gives
//     [0, 0.0964].
//   Median, Min, Max of a sample.
//   InterquartileMean(x): the mean of the middle 50 %, as rliable
//     (Agarwal et al. 2021, metrics.aggregate_iqm) computes it, i.e.
//     scipy.stats.trim_mean(x, 0.25): sort x, drop g = floor(n / 4) values
//     at each end, mean the n - 2g left (n = 5: the middle 3; n < 4: the mean).
//
// Score matrices (rliable's shape): Scores is (runs, tasks), scores(i, t) is
// run i (a seed) on task t.
//   AggregateMean    = (1/T) sum_t m_t, m_t = (1/R) sum_i scores(i, t)
//   AggregateMedian  = median over t of m_t
//   AggregateIqm     = InterquartileMean of all R T scores pooled
//   AggregateOptimalityGap(gamma) = gamma - (1/RT) sum min(scores, gamma)
//   ProbabilityOfImprovement(x, y) = (1/T) sum_t U_t / (R_x R_y),
//     U_t = sum_ij [x(i,t) > y(j,t)] + [x(i,t) = y(j,t)] / 2 (Mann-Whitney)
//   PerformanceProfile(scores, taus): per tau the fraction of the R T scores
//     > tau (kRuns), or of the T task means m_t > tau (kTaskMeans).
// Sums run over runs first (i ascending), then over tasks (t ascending); the
// optimality gap sums task by task; the IQM sums its kept values ascending.
//
// Stratified bootstrap (rliable's library.StratifiedBootstrap: runs are
// resampled with replacement within each task, tasks are kept). Replicate b
// of an R x T matrix takes, for task t and slot i, run
//     BootstrapDraw(seed, offset + (b T + t) R + i) mod R,
// BootstrapDraw(seed, k) being SplitMix64's (k+1)-th output from state seed
// (core/random.h; the modulo's bias is below R / 2^64). offset = 0, except
// for y of a probability of improvement, whose draws follow all of x's
// (offset = reps T R_x). Each call uses options.seed afresh, so one
// learner's interval does not depend on which others are computed.
// The interval is read off the sorted replicates v_0 <= ... <= v_{B-1} at
// level q as h = (B - 1) q, j = floor(h), v_j + (h - j)(v_{j+1} - v_j)
// (numpy's linear percentile), with
//   kPercentile (rliable's default): q = (1 -+ confidence) / 2;
//   kExpandedPercentile (the default; Hesterberg 2015, docs/decisions.md
//     "Bootstrap intervals"): q_lo = Phi(-sqrt(R / (R - 1)) t_{(1+c)/2,
//     T (R - 1)}), q_hi = 1 - q_lo, which undoes the bootstrap's (R - 1)/R
//     shrinkage of each task's variance and its normal tails; R is the
//     smallest run count of the inputs and must be >= 2.
// Each function throws InvalidArgument for empty or non-finite input.
#ifndef DEMOGYM_CORE_STATISTICS_H_
#define DEMOGYM_CORE_STATISTICS_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace demogym {

constexpr double kZ95 = 1.959964;  // two-sided 95 % normal quantile

struct Interval {
  double low = 0;
  double high = 0;
};

Interval WilsonInterval(int successes, int trials, double z = kZ95);

double Median(std::vector<double> x);
double Min(const std::vector<double>& x);
double Max(const std::vector<double>& x);
double InterquartileMean(std::vector<double> x);

// (runs, tasks)
using Scores = Eigen::Ref<const Eigen::MatrixXd>;

enum class Aggregate { kMean, kMedian, kIqm, kOptimalityGap };
enum class ProfileKind { kRuns, kTaskMeans };
enum class IntervalMethod { kExpandedPercentile, kPercentile };

double AggregateMean(const Scores& scores);
double AggregateMedian(const Scores& scores);
double AggregateIqm(const Scores& scores);
double AggregateOptimalityGap(const Scores& scores, double gamma = 1.0);
double AggregateValue(const Scores& scores, Aggregate aggregate, double gamma = 1.0);
double ProbabilityOfImprovement(const Scores& x, const Scores& y);
Eigen::VectorXd PerformanceProfile(const Scores& scores, const Eigen::VectorXd& taus,
                                   ProfileKind kind = ProfileKind::kRuns);

struct BootstrapOptions {
  int reps = 50000;  // rliable's default (2000 for its profiles)
  double confidence = 0.95;
  uint64_t seed = 0;
  IntervalMethod method = IntervalMethod::kExpandedPercentile;
  double gamma = 1.0;  // the optimality gap's threshold
};

struct Estimate {
  double point = 0;
  Interval ci;
};

uint64_t BootstrapDraw(uint64_t seed, uint64_t counter);
// P(|T| <= t) and the p-quantile (p >= 0.5, by bisection) of Student's t with
// integer df (Abramowitz & Stegun 26.7.3-4).
double StudentTTwoSided(double t, int df);
double StudentTQuantile(double p, int df);
// The levels (q_lo, q_hi) at which the sorted replicates are read.
Interval IntervalLevels(const BootstrapOptions& options, int runs, int tasks);
// The interval of replicates read at levels (sorts them).
Interval ReadInterval(std::vector<double> replicates, const Interval& levels);

// One estimate per aggregate, all from the same replicates.
std::vector<Estimate> AggregateEstimates(const Scores& scores,
                                         const std::vector<Aggregate>& aggregates,
                                         const BootstrapOptions& options = {});
Estimate AggregateEstimate(const Scores& scores, Aggregate aggregate,
                           const BootstrapOptions& options = {});
// x and y resampled independently within each task.
Estimate ProbabilityOfImprovementEstimate(const Scores& x, const Scores& y,
                                          const BootstrapOptions& options = {});
// One estimate per tau.
std::vector<Estimate> PerformanceProfileEstimates(const Scores& scores, const Eigen::VectorXd& taus,
                                                  ProfileKind kind = ProfileKind::kRuns,
                                                  const BootstrapOptions& options = {});
// One (runs, tasks) matrix per budget: the aggregate per budget, each
// bootstrapped as AggregateEstimate does (same seed).
std::vector<Estimate> SampleEfficiencyCurve(const std::vector<Eigen::MatrixXd>& per_budget,
                                            Aggregate aggregate,
                                            const BootstrapOptions& options = {});

// One (task, learner, budget): successes[s] of episodes[s] per seed s.
struct CellSummary {
  std::vector<double> rates;  // per seed
  double mean = 0, median = 0, iqm = 0;
  int successes = 0, episodes = 0;  // pooled
  Interval wilson95;                // of the pooled episodes
  Interval mean_ci, iqm_ci;         // stratified bootstrap over seeds
};
CellSummary SummarizeCell(const std::vector<int>& successes, const std::vector<int>& episodes,
                          const BootstrapOptions& options = {});

}  // namespace demogym

#endif  // DEMOGYM_CORE_STATISTICS_H_
