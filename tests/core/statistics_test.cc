#include "core/statistics.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

// By hand, n = 36, z = 1.959964: z^2 = 3.841459, 1 + z^2/n = 1.106707,
// z / (1 + z^2/n) = 1.770990, z^2/2n = 0.053354, z^2/4n^2 = 0.000741.
//   0/36:  centre = 0.053354 / 1.106707 = 0.048209,
//          half = 1.770990 * sqrt(0.000741) = 0.048209    -> [0, 0.096419]
//   35/36: p = 0.972222, centre = 1.025576 / 1.106707 = 0.926691,
//          half = 1.770990 * sqrt(0.972222 * 0.027778 / 36 + 0.000741)
//               = 1.770990 * 0.038616 = 0.068388          -> [0.858303, 0.995080]
//   36/36: centre = 1.053354 / 1.106707 = 0.951791, half = 0.048209
//                                                          -> [0.903581, 1]
TEST(StatisticsTest, WilsonIntervalMatchesHandValues) {
  const Interval none = WilsonInterval(0, 36);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.096419, 5e-6);
  const Interval most = WilsonInterval(35, 36);
  EXPECT_NEAR(most.low, 0.858303, 5e-6);
  EXPECT_NEAR(most.high, 0.995080, 5e-6);
  const Interval all = WilsonInterval(36, 36);
  EXPECT_NEAR(all.low, 0.903581, 5e-6);
  EXPECT_EQ(all.high, 1.0);
  // symmetric: k of n mirrors n - k of n
  EXPECT_NEAR(WilsonInterval(1, 36).low, 1.0 - WilsonInterval(35, 36).high, 1e-12);
  // a wider z widens the interval
  EXPECT_GT(WilsonInterval(18, 36, 2.575829).high, WilsonInterval(18, 36).high);
}

TEST(StatisticsTest, WilsonIntervalRejectsBadCounts) {
  EXPECT_THROW(WilsonInterval(0, 0), Error);
  EXPECT_THROW(WilsonInterval(-1, 36), Error);
  EXPECT_THROW(WilsonInterval(37, 36), Error);
  EXPECT_THROW(WilsonInterval(1, 36, 0.0), Error);
}

// sorted: 1 2 3 4 | 5 7 8 9; median (4 + 5) / 2 = 4.5; IQM drops 2 at each
// end: (3 + 4 + 5 + 7) / 4 = 4.75
TEST(StatisticsTest, MedianMinMaxAndInterquartileMean) {
  const std::vector<double> x = {7, 1, 3, 9, 5, 2, 8, 4};
  EXPECT_EQ(Median(x), 4.5);
  EXPECT_EQ(Min(x), 1.0);
  EXPECT_EQ(Max(x), 9.0);
  EXPECT_EQ(InterquartileMean(x), 4.75);
  // n = 5 (not divisible by 4), as scipy.stats.trim_mean(x, 0.25): drop
  // floor(5/4) = 1 at each end, 0 4 [6 10] 100 -> (4 + 6 + 10) / 3
  const std::vector<double> y = {10, 0, 4, 6, 100};
  EXPECT_EQ(Median(y), 6.0);
  EXPECT_DOUBLE_EQ(InterquartileMean(y), 20.0 / 3.0);
  // n < 4 drops nothing: the plain mean
  EXPECT_EQ(InterquartileMean({1, 2, 6}), 3.0);
  EXPECT_EQ(Median({2.5}), 2.5);
  // the outlier does not move the IQM of 36 successes flags
  std::vector<double> flags(36, 1.0);
  flags[0] = -1000;
  EXPECT_EQ(InterquartileMean(flags), 1.0);
}

TEST(StatisticsTest, EmptySamplesAreErrors) {
  EXPECT_THROW(Median({}), Error);
  EXPECT_THROW(Min({}), Error);
  EXPECT_THROW(Max({}), Error);
  EXPECT_THROW(InterquartileMean({}), Error);
}

// ------------------------------------------------------------- score matrices

Eigen::MatrixXd FromRows(const nlohmann::json& rows) {
  Eigen::MatrixXd m(rows.size(), rows[0].size());
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t t = 0; t < rows[i].size(); ++t) {
      m(i, t) = std::strtod(rows[i][t].get<std::string>().c_str(), nullptr);
    }
  }
  return m;
}

double Hex(const nlohmann::json& value) {
  return std::strtod(value.get<std::string>().c_str(), nullptr);
}

std::string HexOf(double x) {
  char text[64];
  std::snprintf(text, sizeof(text), "%a", x);
  return text;
}

// bit for bit; on failure both are printed as hex
#define EXPECT_SAME_BITS(actual, expected_json) \
  EXPECT_EQ(HexOf(actual), HexOf(Hex(expected_json))) << "expected " << (expected_json)

IntervalMethod MethodOf(const nlohmann::json& name) {
  return name == "percentile" ? IntervalMethod::kPercentile : IntervalMethod::kExpandedPercentile;
}

Aggregate AggregateOf(const std::string& name) {
  if (name == "mean") return Aggregate::kMean;
  if (name == "median") return Aggregate::kMedian;
  if (name == "iqm") return Aggregate::kIqm;
  return Aggregate::kOptimalityGap;
}

// tests/core/statistics_golden.json was written by the Python twin
// (scripts/statistics_golden.py): the C++ results have the same bytes.
TEST(StatisticsTest, GoldenFileOfThePythonTwinMatchesBitForBit) {
  std::ifstream file(DEMOGYM_STATISTICS_GOLDEN);
  ASSERT_TRUE(file) << "missing " << DEMOGYM_STATISTICS_GOLDEN;
  const nlohmann::json golden = nlohmann::json::parse(file);
  int checked = 0;
  for (const nlohmann::json& c : golden["cases"]) {
    SCOPED_TRACE(c.dump().substr(0, 120));
    const std::string kind = c["kind"];
    BootstrapOptions options;
    if (c.contains("reps")) {
      options.reps = c["reps"];
      options.seed = std::stoull(c["seed"].get<std::string>());
      if (c.contains("method")) options.method = MethodOf(c["method"]);
    }
    if (kind == "aggregate") {
      options.gamma = Hex(c["gamma"]);
      std::vector<Aggregate> aggregates;
      for (const auto& name : c["metrics"]) aggregates.push_back(AggregateOf(name));
      const Eigen::MatrixXd scores = FromRows(c["scores"]);
      const std::vector<Estimate> e = AggregateEstimates(scores, aggregates, options);
      for (size_t a = 0; a < e.size(); ++a) {
        EXPECT_SAME_BITS(e[a].point, c["points"][a]);
        EXPECT_SAME_BITS(AggregateValue(scores, aggregates[a], options.gamma), c["points"][a]);
        EXPECT_SAME_BITS(e[a].ci.low, c["intervals"][0][a]);
        EXPECT_SAME_BITS(e[a].ci.high, c["intervals"][1][a]);
      }
    } else if (kind == "improvement") {
      const Estimate e =
          ProbabilityOfImprovementEstimate(FromRows(c["x"]), FromRows(c["y"]), options);
      EXPECT_SAME_BITS(e.point, c["point"]);
      EXPECT_SAME_BITS(e.ci.low, c["interval"][0]);
      EXPECT_SAME_BITS(e.ci.high, c["interval"][1]);
    } else if (kind == "profile") {
      Eigen::VectorXd taus(c["taus"].size());
      for (Eigen::Index k = 0; k < taus.size(); ++k) taus[k] = Hex(c["taus"][k]);
      const ProfileKind profile =
          c["average_over_tasks"] ? ProfileKind::kTaskMeans : ProfileKind::kRuns;
      const std::vector<Estimate> e =
          PerformanceProfileEstimates(FromRows(c["scores"]), taus, profile, options);
      for (Eigen::Index k = 0; k < taus.size(); ++k) {
        EXPECT_SAME_BITS(e[k].point, c["points"][k]);
        EXPECT_SAME_BITS(e[k].ci.low, c["intervals"][0][k]);
        EXPECT_SAME_BITS(e[k].ci.high, c["intervals"][1][k]);
      }
    } else if (kind == "cell") {
      const CellSummary cell = SummarizeCell(c["successes"], c["episodes"], options);
      for (size_t s = 0; s < cell.rates.size(); ++s) EXPECT_SAME_BITS(cell.rates[s], c["rates"][s]);
      EXPECT_SAME_BITS(cell.mean, c["mean"]);
      EXPECT_SAME_BITS(cell.median, c["median"]);
      EXPECT_SAME_BITS(cell.iqm, c["iqm"]);
      EXPECT_SAME_BITS(cell.wilson95.low, c["wilson95"][0]);
      EXPECT_SAME_BITS(cell.wilson95.high, c["wilson95"][1]);
      EXPECT_SAME_BITS(cell.mean_ci.low, c["mean_ci"][0]);
      EXPECT_SAME_BITS(cell.mean_ci.high, c["mean_ci"][1]);
      EXPECT_SAME_BITS(cell.iqm_ci.low, c["iqm_ci"][0]);
      EXPECT_SAME_BITS(cell.iqm_ci.high, c["iqm_ci"][1]);
    } else if (kind == "draws") {
      const uint64_t seed = std::stoull(c["seed"].get<std::string>());
      const uint64_t start = std::stoull(c["start"].get<std::string>());
      for (size_t k = 0; k < c["draws"].size(); ++k) {
        EXPECT_EQ(std::to_string(BootstrapDraw(seed, start + k)), c["draws"][k]);
      }
    } else if (kind == "levels") {
      options.confidence = Hex(c["confidence"]);
      const Interval levels = IntervalLevels(options, c["runs"], c["tasks"]);
      EXPECT_SAME_BITS(levels.low, c["levels"][0]);
      EXPECT_SAME_BITS(levels.high, c["levels"][1]);
    } else {
      ADD_FAILURE() << "unknown case kind " << kind;
    }
    ++checked;
  }
  EXPECT_GE(checked, 13);
}

// By hand, x = (1, 2), y = (2, 0) on one task: 1 > 0, 2 = 2 (1/2), 2 > 0, 1 < 2
// -> U = 2.5 of 4 pairs; with a second task where x = y throughout: 1/2.
TEST(StatisticsTest, AggregatesMatchHandValues) {
  Eigen::MatrixXd x(2, 2), y(2, 2);
  x << 1, 5, 2, 7;
  y << 2, 5, 0, 7;
  EXPECT_EQ(ProbabilityOfImprovement(x.col(0), y.col(0)), 0.625);
  EXPECT_EQ(ProbabilityOfImprovement(x, y), (0.625 + 0.5) / 2);
  EXPECT_EQ(ProbabilityOfImprovement(y, x), (0.375 + 0.5) / 2);
  // task means 1.5 and 6: mean 3.75, median 3.75; IQM of 1 2 5 7 drops one
  // each end: (2 + 5) / 2; optimality gap at 1: 1 - mean(1, 1, 1, 1) = 0,
  // at 4: 4 - (1 + 2 + 4 + 4) / 4 = 1.25
  EXPECT_EQ(AggregateMean(x), 3.75);
  EXPECT_EQ(AggregateMedian(x), 3.75);
  EXPECT_EQ(AggregateIqm(x), 3.5);
  EXPECT_EQ(AggregateOptimalityGap(x), 0.0);
  EXPECT_EQ(AggregateOptimalityGap(x, 4.0), 1.25);
  Eigen::MatrixXd three(1, 3);
  three << 0.2, 0.9, 0.4;
  EXPECT_EQ(AggregateMedian(three), 0.4);
  // profile: scores 1 2 5 7 > tau; task means 1.5, 6 > tau
  Eigen::VectorXd taus(4);
  taus << 0, 1, 5, 7;
  EXPECT_EQ(PerformanceProfile(x, taus), Eigen::Vector4d(1.0, 0.75, 0.25, 0.0));
  EXPECT_EQ(PerformanceProfile(x, taus, ProfileKind::kTaskMeans),
            Eigen::Vector4d(1.0, 1.0, 0.5, 0.0));
}

TEST(StatisticsTest, StudentQuantilesAndLevels) {
  // t tables: t_{0.975} at df 1, 4, 20; t_{0.95} at 10
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.706204736174707, 1e-9);
  EXPECT_NEAR(StudentTQuantile(0.975, 4), 2.7764451051977987, 1e-12);
  EXPECT_NEAR(StudentTQuantile(0.975, 20), 2.0859634472658644, 1e-12);
  EXPECT_NEAR(StudentTQuantile(0.95, 10), 1.8124611228107335, 1e-12);
  const Interval percentile = IntervalLevels({1, 0.95, 0, IntervalMethod::kPercentile}, 5, 5);
  EXPECT_NEAR(percentile.low, 0.025, 1e-15);
  EXPECT_NEAR(percentile.high, 0.975, 1e-15);
  // expanded, 5 runs x 5 tasks: Phi(-sqrt(5/4) t_{0.975,20}) = Phi(-2.332)
  const Interval expanded = IntervalLevels({}, 5, 5);
  EXPECT_NEAR(expanded.low, 0.009846, 1e-6);
  EXPECT_EQ(expanded.high, 1.0 - expanded.low);
  EXPECT_THROW(IntervalLevels({}, 1, 5), Error);
  EXPECT_THROW(IntervalLevels({1, 1.0}, 5, 5), Error);
}

TEST(StatisticsTest, BootstrapIsReproducibleAndSeeded) {
  Rng rng(5);
  Eigen::MatrixXd scores(5, 5);
  for (Eigen::Index k = 0; k < scores.size(); ++k) scores.data()[k] = rng.Uniform();
  BootstrapOptions options;
  options.reps = 5000;
  options.seed = 42;
  const auto first = AggregateEstimates(scores, {Aggregate::kMean, Aggregate::kIqm}, options);
  const auto again = AggregateEstimates(scores, {Aggregate::kMean, Aggregate::kIqm}, options);
  ASSERT_EQ(std::memcmp(first.data(), again.data(), sizeof(Estimate) * first.size()), 0);
  // one aggregate alone gets the same interval as alongside another
  const Estimate iqm = AggregateEstimate(scores, Aggregate::kIqm, options);
  EXPECT_EQ(HexOf(iqm.ci.low), HexOf(first[1].ci.low));
  options.seed = 43;
  const auto other = AggregateEstimates(scores, {Aggregate::kMean, Aggregate::kIqm}, options);
  EXPECT_EQ(other[0].point, first[0].point);
  EXPECT_NE(other[0].ci.low, first[0].ci.low);
  EXPECT_NE(other[1].ci.high, first[1].ci.high);
  // the interval brackets the point and narrows as the confidence drops
  EXPECT_LT(first[0].ci.low, first[0].point);
  EXPECT_GT(first[0].ci.high, first[0].point);
  options.confidence = 0.5;
  const Estimate narrow = AggregateEstimate(scores, Aggregate::kMean, options);
  EXPECT_GT(narrow.ci.low, other[0].ci.low);
  EXPECT_LT(narrow.ci.high, other[0].ci.high);
}

TEST(StatisticsTest, BadInputIsRefusedWithTheReason) {
  const Eigen::MatrixXd empty(0, 3);
  EXPECT_THROW(AggregateMean(empty), Error);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Constant(2, 2, 0.5);
  nan(1, 1) = std::nan("");
  EXPECT_THROW(AggregateIqm(nan), Error);
  try {
    ProbabilityOfImprovement(Eigen::MatrixXd::Zero(3, 2), Eigen::MatrixXd::Zero(3, 4));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x has 2 tasks, y has 4"), std::string::npos);
  }
  EXPECT_THROW(AggregateEstimate(Eigen::MatrixXd::Zero(3, 2), Aggregate::kMean, {0}), Error);
  EXPECT_THROW(SummarizeCell({3, 40}, {36, 36}), Error);
  EXPECT_THROW(SummarizeCell({3}, {36, 36}), Error);
  EXPECT_THROW(SampleEfficiencyCurve({}, Aggregate::kIqm), Error);
}

// The default 50,000 replicates over 5 tasks x 5 seeds; the time is printed
// (speed targets live in benchmarks, docs/design.md §10, not in unit tests).
TEST(StatisticsTest, FiftyThousandRepsOverFiveTasksAndFiveSeedsGiveOrderedIntervals) {
  Rng rng(9);
  Eigen::MatrixXd x(5, 5), y(5, 5);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = rng.Uniform();
  for (Eigen::Index k = 0; k < y.size(); ++k) y.data()[k] = rng.Uniform();
  const auto start = std::chrono::steady_clock::now();
  const auto all = AggregateEstimates(
      x, {Aggregate::kMean, Aggregate::kMedian, Aggregate::kIqm, Aggregate::kOptimalityGap});
  const double aggregates_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Estimate improvement = ProbabilityOfImprovementEstimate(x, y);
  const double total_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("50000 reps, 5 x 5: four aggregates %.3f s, probability of improvement %.3f s\n",
              aggregates_s, total_s - aggregates_s);
  EXPECT_LT(all[2].ci.low, all[2].ci.high);
  EXPECT_LT(improvement.ci.low, improvement.ci.high);
}

// ------------------------------------------------------------------ coverage
// Synthetic runs of known rate: 5 seeds x 36 Bernoulli(p) episodes per task;
// the 95 % interval of the mean (true value p) and of the IQM (true value the
// 25 %-trimmed mean of Binomial(36, p) / 36) over T tasks is computed for
// many independent data sets, and the fraction that covers the truth counted.

// 2 * integral over u in [1/4, 3/4] of the quantile function of k / n
double BinomialIqm(int n, double p) {
  double pmf = std::pow(1.0 - p, n), cdf = 0, integral = 0;
  for (int k = 0; k <= n; ++k) {
    const double below = cdf;
    cdf += pmf;
    integral += std::max(0.0, std::min(cdf, 0.75) - std::max(below, 0.25)) * k / n;
    pmf *= (n - k) / (k + 1.0) * p / (1.0 - p);
  }
  return 2.0 * integral;
}

struct Coverage {
  double mean = 0, iqm = 0;
};

Coverage MeasureCoverage(double p, int tasks, IntervalMethod method, int trials, int reps) {
  constexpr int kSeeds = 5, kEpisodes = 36;
  const double true_iqm = BinomialIqm(kEpisodes, p);
  Rng rng(static_cast<uint64_t>(p * 1000) * 7919 + tasks, Stream::kTask);
  BootstrapOptions options;
  options.reps = reps;
  options.method = method;
  Eigen::MatrixXd scores(kSeeds, tasks);
  int mean_covered = 0, iqm_covered = 0;
  for (int trial = 0; trial < trials; ++trial) {
    for (Eigen::Index k = 0; k < scores.size(); ++k) {
      int successes = 0;
      for (int e = 0; e < kEpisodes; ++e) successes += rng.Uniform() < p;
      scores.data()[k] = successes / static_cast<double>(kEpisodes);
    }
    options.seed = trial;
    const auto e = AggregateEstimates(scores, {Aggregate::kMean, Aggregate::kIqm}, options);
    mean_covered += e[0].ci.low <= p && p <= e[0].ci.high;
    iqm_covered += e[1].ci.low <= true_iqm && true_iqm <= e[1].ci.high;
  }
  return {mean_covered / static_cast<double>(trials), iqm_covered / static_cast<double>(trials)};
}

// P(one seed's rate < p) for Binomial(36, p) / 36
double BinomialBelow(int n, double p) {
  double pmf = std::pow(1.0 - p, n), cdf = 0;
  for (int k = 0; k < n && k < p * n; ++k) {
    cdf += pmf;
    pmf *= (n - k) / (k + 1.0) * p / (1.0 - p);
  }
  return cdf;
}

void CheckFiveTasks(int trials, int percentile_trials) {
  double percentile_sum = 0;
  for (const double p : {0.3, 0.7, 0.9}) {
    const Coverage expanded =
        MeasureCoverage(p, 5, IntervalMethod::kExpandedPercentile, trials, 2000);
    const Coverage percentile =
        MeasureCoverage(p, 5, IntervalMethod::kPercentile, percentile_trials, 2000);
    std::printf(
        "p %.1f, 5 tasks x 5 seeds x 36 episodes: expanded mean %.4f IQM %.4f (%d data "
        "sets); percentile mean %.4f IQM %.4f (%d)\n",
        p, expanded.mean, expanded.iqm, trials, percentile.mean, percentile.iqm, percentile_trials);
    EXPECT_GE(expanded.mean, 0.93);
    EXPECT_LE(expanded.mean, 0.97);
    EXPECT_GE(expanded.iqm, 0.93);
    EXPECT_LE(expanded.iqm, 0.97);
    EXPECT_LT(percentile.mean, expanded.mean);
    percentile_sum += percentile.mean;
  }
  // the plain percentile interval (rliable's default) under-covers here
  EXPECT_LT(percentile_sum / 3, 0.93);
}

// One task (one cell's seeds): an interval read off resampled means never
// leaves [min, max] of the 5 seeds, which misses p when all 5 fall on one
// side: probability F^5 + (1 - F)^5, F = P(rate < p); no percentile-type
// interval can cover more than 1 minus that (about 0.93 here).
void CheckOneTask(int trials) {
  for (const double p : {0.3, 0.7, 0.9}) {
    const double below = BinomialBelow(36, p);
    const double bound = 1.0 - std::pow(below, 5) - std::pow(1.0 - below, 5);
    const Coverage expanded =
        MeasureCoverage(p, 1, IntervalMethod::kExpandedPercentile, trials, 2000);
    const Coverage percentile = MeasureCoverage(p, 1, IntervalMethod::kPercentile, trials, 2000);
    std::printf(
        "p %.1f, 1 task x 5 seeds x 36 episodes, %d data sets: expanded mean %.4f IQM "
        "%.4f; percentile mean %.4f IQM %.4f; bound %.4f\n",
        p, trials, expanded.mean, expanded.iqm, percentile.mean, percentile.iqm, bound);
    EXPECT_GE(expanded.mean, bound - 0.04);
    EXPECT_LE(expanded.mean, bound + 0.02);
    EXPECT_LT(percentile.mean, expanded.mean);
  }
}

TEST(StatisticsTest, ExpandedIntervalCoversAcrossFiveTasksWithinTheTarget) {
  CheckFiveTasks(1000, 300);
}

TEST(StatisticsTest, OneCellOverFiveSeedsIsBoundedByTheSeedsRange) { CheckOneTask(300); }

// The full measurement (docs/decisions.md "Bootstrap intervals"), about 30 s:
//   build/bin/core_test --gtest_also_run_disabled_tests --gtest_filter='*DISABLED_Full*'
TEST(StatisticsTest, DISABLED_FullCoverageMeasurement) {
  CheckFiveTasks(2000, 2000);
  CheckOneTask(2000);
}

}  // namespace
}  // namespace demogym
