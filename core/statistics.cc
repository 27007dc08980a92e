#include "core/statistics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

void CheckNotEmpty(const std::vector<double>& x, const char* what) {
  if (x.empty()) throw InvalidArgument(std::string(what) + " of an empty sample is undefined");
}

}  // namespace

Interval WilsonInterval(int successes, int trials, double z) {
  if (trials < 1 || successes < 0 || successes > trials) {
    throw InvalidArgument(
        "the Wilson interval needs trials >= 1 and 0 <= successes <= trials, got " +
        std::to_string(successes) + " of " + std::to_string(trials));
  }
  if (!(z > 0) || !std::isfinite(z)) {
    throw InvalidArgument("the Wilson interval needs a positive finite z, got " +
                          std::to_string(z));
  }
  const double n = trials, p = successes / n, z2 = z * z;
  const double denominator = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denominator;
  const double half = z / denominator * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  // k = 0 and k = n touch the bounds exactly (up to rounding)
  return {successes == 0 ? 0.0 : std::max(0.0, centre - half),
          successes == trials ? 1.0 : std::min(1.0, centre + half)};
}

double Median(std::vector<double> x) {
  CheckNotEmpty(x, "the median");
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

double Min(const std::vector<double>& x) {
  CheckNotEmpty(x, "the minimum");
  return *std::min_element(x.begin(), x.end());
}

double Max(const std::vector<double>& x) {
  CheckNotEmpty(x, "the maximum");
  return *std::max_element(x.begin(), x.end());
}

double InterquartileMean(std::vector<double> x) {
  CheckNotEmpty(x, "the interquartile mean");
  // scipy.stats.trim_mean(x, 0.25): drop floor(n / 4) at each end
  std::sort(x.begin(), x.end());
  const size_t cut = x.size() / 4;
  const auto first = x.begin() + cut, last = x.end() - cut;
  return std::accumulate(first, last, 0.0) / static_cast<double>(last - first);
}

namespace {

constexpr double kPi = 3.14159265358979323846;

void CheckScores(const Scores& scores, const char* what) {
  if (scores.rows() < 1 || scores.cols() < 1) {
    throw InvalidArgument(std::string(what) +
                          " needs a (runs, tasks) matrix with at least one run and one task, got " +
                          std::to_string(scores.rows()) + " x " + std::to_string(scores.cols()));
  }
  if (!scores.allFinite()) {
    throw InvalidArgument(std::string(what) + " needs finite scores, got NaN or infinity");
  }
}

void CheckPair(const Scores& x, const Scores& y) {
  CheckScores(x, "the probability of improvement (x)");
  CheckScores(y, "the probability of improvement (y)");
  if (x.cols() != y.cols()) {
    throw InvalidArgument("the probability of improvement compares the same tasks: x has " +
                          std::to_string(x.cols()) + " tasks, y has " + std::to_string(y.cols()));
  }
}

// m_t = (1/R) sum_i s(i, t), summed i ascending from s(0, t)
void TaskMeans(const Eigen::MatrixXd& s, std::vector<double>* means) {
  means->resize(s.cols());
  for (Eigen::Index t = 0; t < s.cols(); ++t) {
    double sum = s(0, t);
    for (Eigen::Index i = 1; i < s.rows(); ++i) sum += s(i, t);
    (*means)[t] = sum / static_cast<double>(s.rows());
  }
}

double OrderedSum(const double* first, const double* last) {
  double sum = *first;
  for (const double* p = first + 1; p < last; ++p) sum += *p;
  return sum;
}

// One replicate's (or the data's) aggregates, with scratch buffers reused.
class AggregateEvaluator {
 public:
  AggregateEvaluator(const std::vector<Aggregate>& aggregates, double gamma)
      : aggregates_(aggregates), gamma_(gamma) {}

  void Evaluate(const Eigen::MatrixXd& s, double* out) {
    bool have_means = false;
    for (size_t a = 0; a < aggregates_.size(); ++a) {
      switch (aggregates_[a]) {
        case Aggregate::kMean:
        case Aggregate::kMedian:
          if (!have_means) TaskMeans(s, &means_);
          have_means = true;
          out[a] = aggregates_[a] == Aggregate::kMean ? MeanOfMeans() : MedianOfMeans();
          break;
        case Aggregate::kIqm:
          out[a] = Iqm(s);
          break;
        case Aggregate::kOptimalityGap:
          out[a] = OptimalityGap(s);
          break;
      }
    }
  }

 private:
  double MeanOfMeans() const {
    return OrderedSum(means_.data(), means_.data() + means_.size()) /
           static_cast<double>(means_.size());
  }
  double MedianOfMeans() {
    sorted_ = means_;
    std::sort(sorted_.begin(), sorted_.end());
    const size_t n = sorted_.size();
    return n % 2 == 1 ? sorted_[n / 2] : (sorted_[n / 2 - 1] + sorted_[n / 2]) / 2;
  }
  double Iqm(const Eigen::MatrixXd& s) {
    sorted_.assign(s.data(), s.data() + s.size());
    std::sort(sorted_.begin(), sorted_.end());
    const size_t n = sorted_.size(), cut = n / 4;
    return OrderedSum(sorted_.data() + cut, sorted_.data() + n - cut) /
           static_cast<double>(n - 2 * cut);
  }
  double OptimalityGap(const Eigen::MatrixXd& s) const {
    // task by task (column-major order), i ascending within a task
    double sum = std::min(s.data()[0], gamma_);
    for (Eigen::Index k = 1; k < s.size(); ++k) sum += std::min(s.data()[k], gamma_);
    return gamma_ - sum / static_cast<double>(s.size());
  }

  std::vector<Aggregate> aggregates_;
  double gamma_;
  std::vector<double> means_, sorted_;
};

// Fills `sample` with replicate `rep` of `scores` (draws from `offset`).
void Resample(const Scores& scores, uint64_t seed, uint64_t offset, uint64_t rep,
              Eigen::MatrixXd* sample, std::vector<Eigen::Index>* indices = nullptr) {
  const Eigen::Index runs = scores.rows(), tasks = scores.cols();
  sample->resize(runs, tasks);
  if (indices) indices->resize(runs * tasks);
  uint64_t counter = offset + rep * static_cast<uint64_t>(tasks * runs);
  for (Eigen::Index t = 0; t < tasks; ++t) {
    for (Eigen::Index i = 0; i < runs; ++i, ++counter) {
      const auto run =
          static_cast<Eigen::Index>(BootstrapDraw(seed, counter) % static_cast<uint64_t>(runs));
      (*sample)(i, t) = scores(run, t);
      if (indices) (*indices)[t * runs + i] = run;
    }
  }
}

void CheckOptions(const BootstrapOptions& options) {
  if (options.reps < 1) {
    throw InvalidArgument("the bootstrap needs reps >= 1, got " + std::to_string(options.reps));
  }
}

// cmp[t](i, j) = 1 if x(i,t) > y(j,t), 0.5 if equal, else 0
std::vector<Eigen::MatrixXd> Comparisons(const Scores& x, const Scores& y) {
  std::vector<Eigen::MatrixXd> cmp(x.cols(), Eigen::MatrixXd(x.rows(), y.rows()));
  for (Eigen::Index t = 0; t < x.cols(); ++t) {
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      for (Eigen::Index j = 0; j < y.rows(); ++j) {
        cmp[t](i, j) = x(i, t) > y(j, t) ? 1.0 : x(i, t) == y(j, t) ? 0.5 : 0.0;
      }
    }
  }
  return cmp;
}

double Improvement(const std::vector<Eigen::MatrixXd>& cmp, const Eigen::Index* ix,
                   const Eigen::Index* iy) {
  const Eigen::Index rx = cmp[0].rows(), ry = cmp[0].cols();
  double total = 0;
  for (size_t t = 0; t < cmp.size(); ++t) {
    double u = 0;  // multiples of 1/2: exact in any order
    for (Eigen::Index i = 0; i < rx; ++i) {
      for (Eigen::Index j = 0; j < ry; ++j) u += cmp[t](ix[t * rx + i], iy[t * ry + j]);
    }
    const double p = u / static_cast<double>(rx * ry);
    total = t == 0 ? p : total + p;
  }
  return total / static_cast<double>(cmp.size());
}

void Profile(const Eigen::MatrixXd& s, const Eigen::VectorXd& taus, ProfileKind kind,
             std::vector<double>* values, double* out) {
  if (kind == ProfileKind::kTaskMeans) {
    TaskMeans(s, values);
  } else {
    values->assign(s.data(), s.data() + s.size());
  }
  std::sort(values->begin(), values->end());
  const double n = static_cast<double>(values->size());
  for (Eigen::Index k = 0; k < taus.size(); ++k) {
    const auto above = values->end() - std::upper_bound(values->begin(), values->end(), taus[k]);
    out[k] = static_cast<double>(above) / n;
  }
}

}  // namespace

double AggregateValue(const Scores& scores, Aggregate aggregate, double gamma) {
  CheckScores(scores, "an aggregate");
  double value = 0;
  AggregateEvaluator({aggregate}, gamma).Evaluate(scores, &value);
  return value;
}

double AggregateMean(const Scores& scores) { return AggregateValue(scores, Aggregate::kMean); }
double AggregateMedian(const Scores& scores) { return AggregateValue(scores, Aggregate::kMedian); }
double AggregateIqm(const Scores& scores) { return AggregateValue(scores, Aggregate::kIqm); }
double AggregateOptimalityGap(const Scores& scores, double gamma) {
  return AggregateValue(scores, Aggregate::kOptimalityGap, gamma);
}

double ProbabilityOfImprovement(const Scores& x, const Scores& y) {
  CheckPair(x, y);
  std::vector<Eigen::Index> ix(x.size()), iy(y.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) ix[k] = k % x.rows();
  for (Eigen::Index k = 0; k < y.size(); ++k) iy[k] = k % y.rows();
  return Improvement(Comparisons(x, y), ix.data(), iy.data());
}

Eigen::VectorXd PerformanceProfile(const Scores& scores, const Eigen::VectorXd& taus,
                                   ProfileKind kind) {
  CheckScores(scores, "a performance profile");
  Eigen::VectorXd out(taus.size());
  std::vector<double> values;
  Profile(scores, taus, kind, &values, out.data());
  return out;
}

uint64_t BootstrapDraw(uint64_t seed, uint64_t counter) {
  uint64_t state = seed + counter * 0x9E3779B97F4A7C15ull;
  return SplitMix64(&state);  // adds the (counter+1)-th increment, then mixes
}

double StudentTTwoSided(double t, int df) {
  const double theta = std::atan(t / std::sqrt(static_cast<double>(df)));
  const double s = std::sin(theta), c = std::cos(theta), c2 = c * c;
  if (df % 2 == 1) {
    if (df == 1) return 2.0 * theta / kPi;
    double term = c, total = c;
    for (int k = 3; k < df - 1; k += 2) {
      term = term * c2 * (k - 1) / k;
      total += term;
    }
    return 2.0 * (theta + s * total) / kPi;
  }
  double term = 1.0, total = 1.0;
  for (int k = 2; k < df - 1; k += 2) {
    term = term * c2 * (k - 1) / k;
    total += term;
  }
  return s * total;
}

double StudentTQuantile(double p, int df) {
  if (!(p >= 0.5 && p < 1) || df < 1) {
    throw InvalidArgument("StudentTQuantile needs 0.5 <= p < 1 and df >= 1, got " +
                          std::to_string(p) + ", " + std::to_string(df));
  }
  const double target = 2.0 * p - 1.0;
  double low = 0.0, high = 1.0;
  while (StudentTTwoSided(high, df) < target) high *= 2.0;
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double middle = 0.5 * (low + high);
    if (middle == low || middle == high) break;
    if (StudentTTwoSided(middle, df) < target) {
      low = middle;
    } else {
      high = middle;
    }
  }
  return high;
}

Interval IntervalLevels(const BootstrapOptions& options, int runs, int tasks) {
  const double c = options.confidence;
  if (!(c > 0 && c < 1)) {
    throw InvalidArgument("the confidence must be in (0, 1), got " + std::to_string(c));
  }
  if (options.method == IntervalMethod::kPercentile) return {(1.0 - c) / 2.0, (1.0 + c) / 2.0};
  if (runs < 2) {
    throw InvalidArgument(
        "the expanded interval needs at least 2 runs per task; with one run use "
        "IntervalMethod::kPercentile");
  }
  const double t = StudentTQuantile((1.0 + c) / 2.0, tasks * (runs - 1));
  const double x = -std::sqrt(static_cast<double>(runs) / (runs - 1)) * t;
  const double tail = 0.5 * std::erfc(-x / std::sqrt(2.0));
  return {tail, 1.0 - tail};
}

Interval ReadInterval(std::vector<double> replicates, const Interval& levels) {
  if (replicates.empty()) throw InvalidArgument("an interval of no replicates is undefined");
  std::sort(replicates.begin(), replicates.end());
  const size_t n = replicates.size();
  const auto read = [&](double q) {
    const double h = static_cast<double>(n - 1) * q;
    const double j = std::floor(h);
    const auto k = static_cast<size_t>(j);
    if (k >= n - 1) return replicates[n - 1];
    return replicates[k] + (h - j) * (replicates[k + 1] - replicates[k]);
  };
  return {read(levels.low), read(levels.high)};
}

std::vector<Estimate> AggregateEstimates(const Scores& scores,
                                         const std::vector<Aggregate>& aggregates,
                                         const BootstrapOptions& options) {
  CheckScores(scores, "an aggregate");
  CheckOptions(options);
  if (aggregates.empty()) throw InvalidArgument("AggregateEstimates needs at least one aggregate");
  const Interval levels = IntervalLevels(options, scores.rows(), scores.cols());
  const size_t k = aggregates.size();
  AggregateEvaluator evaluator(aggregates, options.gamma);
  std::vector<double> points(k), values(k);
  evaluator.Evaluate(scores, points.data());
  std::vector<std::vector<double>> replicates(k, std::vector<double>(options.reps));
  Eigen::MatrixXd sample;
  for (int b = 0; b < options.reps; ++b) {
    Resample(scores, options.seed, 0, b, &sample);
    evaluator.Evaluate(sample, values.data());
    for (size_t a = 0; a < k; ++a) replicates[a][b] = values[a];
  }
  std::vector<Estimate> out(k);
  for (size_t a = 0; a < k; ++a) {
    out[a] = {points[a], ReadInterval(std::move(replicates[a]), levels)};
  }
  return out;
}

Estimate AggregateEstimate(const Scores& scores, Aggregate aggregate,
                           const BootstrapOptions& options) {
  return AggregateEstimates(scores, {aggregate}, options)[0];
}

Estimate ProbabilityOfImprovementEstimate(const Scores& x, const Scores& y,
                                          const BootstrapOptions& options) {
  CheckPair(x, y);
  CheckOptions(options);
  const Interval levels =
      IntervalLevels(options, std::min(x.rows(), y.rows()), static_cast<int>(x.cols()));
  const std::vector<Eigen::MatrixXd> cmp = Comparisons(x, y);
  const uint64_t y_offset = static_cast<uint64_t>(options.reps) * x.size();
  std::vector<double> replicates(options.reps);
  std::vector<Eigen::Index> ix, iy;
  Eigen::MatrixXd sample;
  for (int b = 0; b < options.reps; ++b) {
    Resample(x, options.seed, 0, b, &sample, &ix);
    Resample(y, options.seed, y_offset, b, &sample, &iy);
    replicates[b] = Improvement(cmp, ix.data(), iy.data());
  }
  return {ProbabilityOfImprovement(x, y), ReadInterval(std::move(replicates), levels)};
}

std::vector<Estimate> PerformanceProfileEstimates(const Scores& scores, const Eigen::VectorXd& taus,
                                                  ProfileKind kind,
                                                  const BootstrapOptions& options) {
  CheckScores(scores, "a performance profile");
  CheckOptions(options);
  const Interval levels = IntervalLevels(options, scores.rows(), scores.cols());
  const Eigen::VectorXd points = PerformanceProfile(scores, taus, kind);
  const Eigen::Index n = taus.size();
  Eigen::MatrixXd replicates(options.reps, n);  // column k: tau k
  Eigen::MatrixXd sample;
  std::vector<double> values, row(n);
  for (int b = 0; b < options.reps; ++b) {
    Resample(scores, options.seed, 0, b, &sample);
    Profile(sample, taus, kind, &values, row.data());
    for (Eigen::Index k = 0; k < n; ++k) replicates(b, k) = row[k];
  }
  std::vector<Estimate> out(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double* column = replicates.col(k).data();
    out[k] = {points[k], ReadInterval({column, column + options.reps}, levels)};
  }
  return out;
}

std::vector<Estimate> SampleEfficiencyCurve(const std::vector<Eigen::MatrixXd>& per_budget,
                                            Aggregate aggregate, const BootstrapOptions& options) {
  if (per_budget.empty()) throw InvalidArgument("a sample-efficiency curve needs a budget");
  std::vector<Estimate> out;
  for (const Eigen::MatrixXd& scores : per_budget) {
    out.push_back(AggregateEstimate(scores, aggregate, options));
  }
  return out;
}

CellSummary SummarizeCell(const std::vector<int>& successes, const std::vector<int>& episodes,
                          const BootstrapOptions& options) {
  if (successes.empty() || successes.size() != episodes.size()) {
    throw InvalidArgument("a cell needs one success count and one episode count per seed, got " +
                          std::to_string(successes.size()) + " and " +
                          std::to_string(episodes.size()));
  }
  CellSummary cell;
  Eigen::MatrixXd rates(successes.size(), 1);
  for (size_t s = 0; s < successes.size(); ++s) {
    if (episodes[s] < 1 || successes[s] < 0 || successes[s] > episodes[s]) {
      throw InvalidArgument("a cell needs 0 <= successes <= episodes >= 1 per seed, got " +
                            std::to_string(successes[s]) + " of " + std::to_string(episodes[s]) +
                            " at seed index " + std::to_string(s));
    }
    rates(s, 0) = static_cast<double>(successes[s]) / episodes[s];
    cell.successes += successes[s];
    cell.episodes += episodes[s];
  }
  cell.rates.assign(rates.data(), rates.data() + rates.size());
  const std::vector<Estimate> e =
      AggregateEstimates(rates, {Aggregate::kMean, Aggregate::kIqm}, options);
  cell.mean = e[0].point;
  cell.mean_ci = e[0].ci;
  cell.iqm = e[1].point;
  cell.iqm_ci = e[1].ci;
  cell.median = Median(cell.rates);
  cell.wilson95 = WilsonInterval(cell.successes, cell.episodes);
  return cell;
}

}  // namespace demogym
