// The benchmark's statistics (summaries, Wilcoxon, t test, Bonferroni) against analytic values and
// each other, and its reports (relative improvement, group summaries, comparisons, compute checks,
// JSON, CSV, Markdown, box plots) on hand-made rows whose expected numbers are worked out here.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <regex>
#include <sstream>
#include <vector>

#include "graspflow/bench/report.h"
#include "graspflow/bench/stats.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "test_support.h"

namespace graspflow::bench {
namespace {

using graspflow::testing::read_bytes;
using graspflow::testing::TempDir;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Summaries

TEST(BenchStats, SummaryQuartilesByLinearInterpolation) {
  // Sorted 1, 1.5, 2, 4. numpy linear: position q (n-1) = 3q.
  //   q1: position 0.75 -> 1 + 0.75 (1.5 - 1) = 1.375; median: 1.5 -> 1.75; q3: 2.25 -> 2.5.
  //   mean 8.5 / 4 = 2.125; squared deviations 1.265625 + 0.390625 + 0.015625 + 3.515625 =
  //   5.1875, sd = sqrt(5.1875 / 3).
  const std::vector<double> v = {2.0, 4.0, 1.0, 1.5};
  const Summary s = summarize(v);
  EXPECT_EQ(s.n, 4u);
  EXPECT_DOUBLE_EQ(s.q1, 1.375);
  EXPECT_DOUBLE_EQ(s.median, 1.75);
  EXPECT_DOUBLE_EQ(s.q3, 2.5);
  EXPECT_DOUBLE_EQ(s.mean, 2.125);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(5.1875 / 3));
  // Odd count: the median is the middle value; 5 values, q1 at position 1, q3 at position 3.
  const std::vector<double> odd = {9, 1, 5, 3, 7};
  const Summary o = summarize(odd);
  EXPECT_DOUBLE_EQ(o.median, 5);
  EXPECT_DOUBLE_EQ(o.q1, 3);
  EXPECT_DOUBLE_EQ(o.q3, 7);
}

TEST(BenchStats, SummaryOfNoneAndOneValue) {
  const Summary none = summarize({});
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(std::isnan(none.median) && std::isnan(none.q1) && std::isnan(none.q3) &&
              std::isnan(none.mean) && std::isnan(none.sd));
  const std::vector<double> v = {3.5};
  const Summary one = summarize(v);
  EXPECT_EQ(one.n, 1u);
  EXPECT_EQ(one.median, 3.5);
  EXPECT_EQ(one.q1, 3.5);
  EXPECT_EQ(one.q3, 3.5);
  EXPECT_EQ(one.mean, 3.5);
  EXPECT_TRUE(std::isnan(one.sd));
}

TEST(BenchStats, Bonferroni) {
  EXPECT_DOUBLE_EQ(bonferroni(0.01, 3), 0.03);
  EXPECT_EQ(bonferroni(0.4, 3), 1.0);
  EXPECT_EQ(bonferroni(0.2, 1), 0.2);
  EXPECT_TRUE(std::isnan(bonferroni(std::numeric_limits<double>::quiet_NaN(), 3)));
}

// ---------------------------------------------------------------------------------------------
// Student t and the incomplete beta function

TEST(BenchTTest, IncompleteBetaClosedForms) {
  for (double x : {0.0, 0.05, 0.3, 0.5, 0.77, 0.999, 1.0}) {
    EXPECT_NEAR(regularized_incomplete_beta(1, 1, x), x, 1e-13);                   // uniform
    EXPECT_NEAR(regularized_incomplete_beta(3.5, 1, x), std::pow(x, 3.5), 1e-13);  // x^a
    EXPECT_NEAR(regularized_incomplete_beta(1, 2.5, x), 1 - std::pow(1 - x, 2.5), 1e-13);
    EXPECT_NEAR(regularized_incomplete_beta(2.5, 7, x),
                1 - regularized_incomplete_beta(7, 2.5, 1 - x), 1e-13);
  }
  EXPECT_NEAR(regularized_incomplete_beta(40, 40, 0.5), 0.5, 1e-13);  // symmetric
  EXPECT_THROW_MESSAGE(regularized_incomplete_beta(0, 1, 0.5), "needs a, b > 0", "a=0");
  EXPECT_THROW_MESSAGE(regularized_incomplete_beta(1, 1, 1.5), "0 <= x <= 1", "x=1.5");
}

TEST(BenchTTest, CdfMatchesClosedFormsForOneAndTwoDegreesOfFreedom) {
  for (double t : {-30.0, -2.0, -0.3, 0.0, 0.7, 1.0, 4.0, 100.0}) {
    // df = 1 is the Cauchy distribution; df = 2 has F(t) = 1/2 + t / (2 sqrt(2 + t^2)).
    EXPECT_NEAR(student_t_cdf(t, 1), 0.5 + std::atan(t) / std::numbers::pi, 1e-13) << t;
    EXPECT_NEAR(student_t_cdf(t, 2), 0.5 + t / (2 * std::sqrt(2 + t * t)), 1e-13) << t;
  }
}

TEST(BenchTTest, CdfMatchesTableValues) {
  // Two-sided 5 % critical values from a t table: df 1 -> 12.706, 10 -> 2.228, 20 -> 2.086;
  // the normal's 1.96 for a very large df. The table rounds to 3 decimals, hence the tolerance.
  const auto two_sided = [](double t, double df) { return 2 * (1 - student_t_cdf(t, df)); };
  EXPECT_NEAR(two_sided(12.706, 1), 0.05, 1e-4);
  EXPECT_NEAR(two_sided(2.228, 10), 0.05, 2e-4);
  EXPECT_NEAR(two_sided(2.086, 20), 0.05, 2e-4);
  EXPECT_NEAR(two_sided(1.96, 1e6), 0.05, 1e-4);
  // 1 % critical value at df = 10: 3.169.
  EXPECT_NEAR(two_sided(3.169, 10), 0.01, 1e-4);
  EXPECT_THROW_MESSAGE(student_t_cdf(1, 0), "degrees of freedom must be positive", "got 0");
}

TEST(BenchTTest, PairedTestOnHandExample) {
  // d = x - y = 1, 2, 6: mean 3, variance (4 + 1 + 9) / 2 = 7, t = 3 / sqrt(7 / 3), df = 2,
  // two-sided p = 2 (1 - F2(t)) with F2 closed form (previous test).
  const std::vector<double> x = {2, 5, 10}, y = {1, 3, 4};
  const PairedTest r = paired_t_test(x, y);
  const double t = 3 / std::sqrt(7.0 / 3);
  EXPECT_EQ(r.n, 3u);
  EXPECT_NEAR(r.statistic, t, 1e-12);
  EXPECT_NEAR(r.p_value, 2 * (0.5 - t / (2 * std::sqrt(2 + t * t))), 1e-12);
  // Swapping x and y flips t and keeps p.
  const PairedTest swapped = paired_t_test(y, x);
  EXPECT_NEAR(swapped.statistic, -t, 1e-12);
  EXPECT_NEAR(swapped.p_value, r.p_value, 1e-14);
}

TEST(BenchTTest, DegenerateInputs) {
  // All pairs equal: no evidence of a difference, p = 1 by our convention (scipy: NaN).
  const std::vector<double> a = {1, 2, 3};
  EXPECT_EQ(paired_t_test(a, a).p_value, 1.0);
  const std::vector<double> one = {1};
  EXPECT_TRUE(std::isnan(paired_t_test(one, one).p_value));
  const std::vector<double> b = {1, 2};
  EXPECT_THROW_MESSAGE(paired_t_test(a, b), "3 values", "paired with 2");
}

// ---------------------------------------------------------------------------------------------
// Wilcoxon signed-rank

TEST(BenchWilcoxon, TextbookExample) {
  // Hollander & Wolfe (1973, p. 29), Hamilton depression scale before (x) and after (y) a
  // tranquilizer; R's wilcox.test example. d: 0.952, -0.147, 1.022, 0.43, 0.62, 0.59, 0.49,
  // -0.08, 0.01; the negatives have ranks 3 and 2, so W- = 5, W+ = 40 (R's V = 40). Under the
  // null, P(W- <= 5) counts the subsets of ranks 1..9 summing to at most 5: {}, 1, 2, 3, 4, 5,
  // 12, 13, 14, 23 -> 10 / 2^9; R's one-sided p = 0.01953, two-sided 20 / 512.
  const std::vector<double> x = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  const PairedTest r = wilcoxon_signed_rank(x, y);
  EXPECT_EQ(r.n, 9u);
  EXPECT_EQ(r.statistic, 5);
  EXPECT_EQ(r.method, "exact");
  EXPECT_NEAR(r.p_value, 20.0 / 512, 1e-15);
}

TEST(BenchWilcoxon, SmallExampleEnumeratedByHand) {
  // d = 1, 2, -3, 4, 5: W- = 3. Subsets of 1..5 with sum <= 3: {}, 1, 2, 3, 12 -> 5 / 32;
  // two-sided p = 10 / 32.
  const std::vector<double> d = {1, 2, -3, 4, 5}, zero(5, 0.0);
  const PairedTest r = wilcoxon_signed_rank(d, zero);
  EXPECT_EQ(r.statistic, 3);
  EXPECT_NEAR(r.p_value, 10.0 / 32, 1e-15);
  // All positive, n = 10: only the empty subset reaches W- = 0, p = 2 / 1024.
  const std::vector<double> pos = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, zero10(10, 0.0);
  EXPECT_NEAR(wilcoxon_signed_rank(pos, zero10).p_value, 2.0 / 1024, 1e-15);
}

// Brute force over all 2^n sign patterns with average ranks computed independently here.
double brute_force_p(const std::vector<double>& d_in) {
  std::vector<double> d;
  for (double v : d_in)
    if (v != 0) d.push_back(v);
  const std::size_t n = d.size();
  std::vector<double> rank(n);
  for (std::size_t i = 0; i < n; ++i) {
    double below = 0, equal = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (std::abs(d[j]) < std::abs(d[i])) ++below;
      if (std::abs(d[j]) == std::abs(d[i])) ++equal;
    }
    rank[i] = below + (equal + 1) / 2;
  }
  double plus = 0, total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total += rank[i];
    if (d[i] > 0) plus += rank[i];
  }
  const double observed = std::min(plus, total - plus);
  std::size_t as_extreme = 0;
  for (std::size_t mask = 0; mask < (std::size_t{1} << n); ++mask) {
    double s = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (mask >> i & 1) s += rank[i];
    if (std::min(s, total - s) <= observed + 1e-9) ++as_extreme;
  }
  return std::min(1.0, static_cast<double>(as_extreme) / static_cast<double>(std::size_t{1} << n));
}

TEST(BenchWilcoxon, ExactWithTiesAndZerosMatchesBruteForce) {
  const std::vector<std::vector<double>> cases = {
      {0.5, -0.5, 1, 1, -1, 2, 0, 3, -3, 3, 0.25, 4},  // ties, a zero
      {1, 1, 1, 1, -1, 2, 2, -2, 0, 0, 5, 6, 7},       // many ties, two zeros
      {-0.1, 0.2, -0.3, 0.4, 0.5, 0.6, -0.7, 0.8, 0.9, 1.0, 1.1, -1.2, 1.3, 1.4}};
  for (const auto& d : cases) {
    const std::vector<double> zero(d.size(), 0.0);
    const PairedTest r = wilcoxon_signed_rank(d, zero);
    EXPECT_EQ(r.method, "exact");
    EXPECT_NEAR(r.p_value, brute_force_p(d), 1e-12);
    std::size_t nonzero = 0;
    for (double v : d) nonzero += v != 0;
    EXPECT_EQ(r.n, nonzero);
  }
}

TEST(BenchWilcoxon, ExactAndNormalApproximationAgreeAtN25) {
  // d_i = +-i for i = 1..25 with the negative ranks listed; p from about 1e-3 to 0.9.
  const std::vector<std::vector<int>> negatives = {{1, 4, 7, 10, 13, 16, 19, 22, 25},
                                                   {1, 2, 3, 4, 5, 6, 7, 8, 9, 10},
                                                   {2, 3, 5, 8, 11, 20},
                                                   {3, 6, 9, 12, 15, 18, 21, 24, 1, 2, 5}};
  for (const auto& neg : negatives) {
    std::vector<double> d(25), zero(25, 0.0);
    for (int i = 1; i <= 25; ++i)
      d[i - 1] = std::find(neg.begin(), neg.end(), i) != neg.end() ? -i : i;
    const PairedTest exact = wilcoxon_signed_rank(d, zero, WilcoxonMethod::kExact);
    const PairedTest normal = wilcoxon_signed_rank(d, zero, WilcoxonMethod::kNormal);
    EXPECT_EQ(wilcoxon_signed_rank(d, zero).method, "exact");  // automatic at n = 25
    EXPECT_NEAR(exact.p_value, normal.p_value, 0.01) << exact.statistic;
    EXPECT_EQ(exact.statistic, normal.statistic);
  }
}

TEST(BenchWilcoxon, NormalApproximationWithTiesAboveN25) {
  // n = 40 with tie groups of four: automatic switches to the normal approximation, whose tie
  // correction keeps it within 0.01 of the exact distribution computed by the same ranks.
  std::vector<double> d, zero(40, 0.0);
  for (int i = 0; i < 40; ++i) d.push_back((i % 7 == 3 ? -1 : 1) * (1 + i / 4));
  const PairedTest automatic = wilcoxon_signed_rank(d, zero);
  EXPECT_EQ(automatic.method, "normal");
  const PairedTest exact = wilcoxon_signed_rank(d, zero, WilcoxonMethod::kExact);
  EXPECT_NEAR(automatic.p_value, exact.p_value, 0.01);
  EXPECT_GT(automatic.p_value, 0);
  EXPECT_LT(automatic.p_value, 1);
}

TEST(BenchWilcoxon, AllTiedReducesToTheSignTest) {
  // n = 30 differences of size 1, k = 10 positive: every rank is 15.5 and W+ = 15.5 K with
  // K ~ Binomial(30, 1/2) under the null, so the exact test is the two-sided sign test and the
  // tie-corrected variance is 15.5^2 * 30 / 4 (without the correction it would be 2363.75 instead
  // of 1801.875): z = (10 - 15) / sqrt(7.5).
  std::vector<double> d(30, -1.0), zero(30, 0.0);
  std::fill(d.begin(), d.begin() + 10, 1.0);
  const PairedTest normal = wilcoxon_signed_rank(d, zero);
  EXPECT_EQ(normal.method, "normal");
  EXPECT_DOUBLE_EQ(normal.statistic, 155);
  EXPECT_NEAR(normal.p_value, std::erfc(5 / std::sqrt(7.5) / std::sqrt(2.0)), 1e-12);
  double below = 0, choose = 1;  // P(K <= 10) = sum C(30, k) / 2^30
  for (int k = 0; k <= 10; ++k) {
    below += choose;
    choose = choose * (30 - k) / (k + 1);
  }
  EXPECT_NEAR(wilcoxon_signed_rank(d, zero, WilcoxonMethod::kExact).p_value,
              2 * below / std::ldexp(1.0, 30), 1e-12);
}

TEST(BenchWilcoxon, SwappingSamplesKeepsP) {
  const std::vector<double> x = {1.2, 0.8, 2.5, 1.9, 1.1, 0.4, 3.0, 1.5};
  const std::vector<double> y = {1.0, 1.0, 1.0, 1.2, 1.3, 0.5, 1.0, 1.4};
  for (auto method : {WilcoxonMethod::kExact, WilcoxonMethod::kNormal}) {
    const PairedTest a = wilcoxon_signed_rank(x, y, method), b = wilcoxon_signed_rank(y, x, method);
    EXPECT_EQ(a.statistic, b.statistic);
    EXPECT_DOUBLE_EQ(a.p_value, b.p_value);
  }
}

TEST(BenchWilcoxon, AllEqualPairsGivePOne) {
  // Every difference is zero and dropped: nothing suggests a difference, p = 1 (documented).
  const std::vector<double> x = {1, 2, 3, 4};
  const PairedTest r = wilcoxon_signed_rank(x, x);
  EXPECT_EQ(r.n, 0u);
  EXPECT_EQ(r.p_value, 1.0);
  EXPECT_TRUE(std::isnan(wilcoxon_signed_rank({}, {}).p_value));
  const std::vector<double> shorter = {1, 2};
  EXPECT_THROW_MESSAGE(wilcoxon_signed_rank(x, shorter), "4 values", "paired with 2");
}

// ---------------------------------------------------------------------------------------------
// Reports

TEST(BenchReport, RelativeImprovementArithmetic) {
  EXPECT_DOUBLE_EQ(*relative_improvement(10, 25, ZeroBefore::kExclude), 2.5);
  EXPECT_DOUBLE_EQ(*relative_improvement(8, 2, ZeroBefore::kAddOne), 0.25);  // before > 0: a/b
  EXPECT_DOUBLE_EQ(*relative_improvement(5, 0, ZeroBefore::kExclude), 0.0);
  EXPECT_FALSE(relative_improvement(0, 3, ZeroBefore::kExclude).has_value());
  EXPECT_DOUBLE_EQ(*relative_improvement(0, 3, ZeroBefore::kAddOne), 4.0);  // (3 + 1) / (0 + 1)
  EXPECT_DOUBLE_EQ(*relative_improvement(0, 0, ZeroBefore::kAddOne), 1.0);
  EXPECT_THROW_MESSAGE(relative_improvement(-1, 3, ZeroBefore::kExclude), "negative success count",
                       "before -1");
}

BenchRow row(const std::string& object, const std::string& classifiers, const std::string& method,
             std::int64_t before, std::int64_t after) {
  BenchRow r;
  r.object = object;
  r.category = "mug";
  r.sampler = "vae";
  r.classifiers = classifiers;
  r.method = method;
  r.grasps = 100;
  r.success_before = r.stable_before = before;
  r.success_after = r.stable_after = after;
  r.relative_improvement = relative_improvement(before, after, ZeroBefore::kExclude);
  r.cost_units = method == "kl" || method == "logd" ? 100 : method == "mh" ? 110 : 50;
  r.budget_cost_units = method == "mh" ? 100 : 0;
  r.wall_s = method == "mh" ? 3.0 : method == "gradient" ? 1.0 : 2.0;
  return r;
}

// Relative improvements (after / before) of the hand-made benchmark:
//   S    kl        o1 20/10=2.0  o2 15/10=1.5  o3 4/4=1.0  o4 20/5=4.0  o5 0 before: excluded
//   S    logd      o1 1.8        o2 1.6        o3 0.5      o4 2.0       o5 excluded
//   S    mh        o1 1.2        o2 1.0        o3 1.5      o4 1.0       o5 1.0
//   S    gradient  o1 skipped    o2 1.1        o3 1.0      o4 1.2       o5 0.5
//   S+E  kl        o1 3.0        o2 2.0        o3 2.0
//   S+E  mh        o1 2.0        o2 2.0        o3 1.0
std::vector<BenchRow> hand_made_rows() {
  std::vector<BenchRow> rows = {
      row("o1", "S", "kl", 10, 20),       row("o2", "S", "kl", 10, 15),
      row("o3", "S", "kl", 4, 4),         row("o4", "S", "kl", 5, 20),
      row("o5", "S", "kl", 0, 3),         row("o1", "S", "logd", 10, 18),
      row("o2", "S", "logd", 10, 16),     row("o3", "S", "logd", 4, 2),
      row("o4", "S", "logd", 5, 10),      row("o5", "S", "logd", 0, 1),
      row("o1", "S", "mh", 10, 12),       row("o2", "S", "mh", 10, 10),
      row("o3", "S", "mh", 4, 6),         row("o4", "S", "mh", 5, 5),
      row("o5", "S", "mh", 2, 2),         row("o1", "S", "gradient", 10, 10),
      row("o2", "S", "gradient", 10, 11), row("o3", "S", "gradient", 4, 4),
      row("o4", "S", "gradient", 5, 6),   row("o5", "S", "gradient", 2, 1),
      row("o1", "S+E", "kl", 10, 30),     row("o2", "S+E", "kl", 10, 20),
      row("o3", "S+E", "kl", 4, 8),       row("o1", "S+E", "mh", 10, 20),
      row("o2", "S+E", "mh", 10, 20),     row("o3", "S+E", "mh", 4, 4)};
  BenchRow& skipped = rows[15];
  skipped.skipped = true;
  skipped.relative_improvement.reset();
  skipped.note = "skipped: no handle part";
  rows[0].executable_after = 7;
  rows[1].note = "has, comma and \"quote\"";
  return rows;
}

TEST(BenchReport, FillRelativeImprovementsLeavesSkippedRowsOut) {
  std::vector<BenchRow> rows = hand_made_rows();
  fill_relative_improvements(rows, ZeroBefore::kAddOne);
  EXPECT_DOUBLE_EQ(*rows[4].relative_improvement, 4.0);  // o5 kl: (3 + 1) / (0 + 1)
  EXPECT_DOUBLE_EQ(*rows[0].relative_improvement, 2.0);
  EXPECT_FALSE(rows[15].relative_improvement.has_value());
}

TEST(BenchReport, GroupSummariesOnHandMadeRows) {
  const auto groups = summarize_groups(hand_made_rows());
  ASSERT_EQ(groups.size(), 6u);
  const GroupSummary& kl = groups[0];
  EXPECT_EQ(kl.method, "kl");
  EXPECT_EQ(kl.classifiers, "S");
  // S kl: 1.0, 1.5, 2.0, 4.0 (o5 excluded) -> as in SummaryQuartilesByLinearInterpolation.
  EXPECT_EQ(kl.objects_used, 4u);
  EXPECT_EQ(kl.objects_excluded, 1u);
  EXPECT_EQ(kl.excluded_objects, std::vector<std::string>{"o5"});
  EXPECT_DOUBLE_EQ(kl.relative_improvement.median, 1.75);
  EXPECT_DOUBLE_EQ(kl.relative_improvement.q1, 1.375);
  EXPECT_DOUBLE_EQ(kl.relative_improvement.q3, 2.5);
  EXPECT_DOUBLE_EQ(kl.relative_improvement.mean, 2.125);
  // Pooled over all five objects run: (10+10+4+5+0)/500 before, (20+15+4+20+3)/500 after.
  EXPECT_DOUBLE_EQ(kl.success_rate_before, 29.0 / 500);
  EXPECT_DOUBLE_EQ(kl.success_rate_after, 62.0 / 500);
  // S gradient: o1 skipped; 0.5, 1.0, 1.1, 1.2 -> median (1.0 + 1.1) / 2; 400 grasps pooled.
  const GroupSummary& gradient = groups[3];
  EXPECT_EQ(gradient.method, "gradient");
  EXPECT_EQ(gradient.objects_used, 4u);
  EXPECT_EQ(gradient.objects_skipped, 1u);
  EXPECT_EQ(gradient.objects_excluded, 0u);
  EXPECT_DOUBLE_EQ(gradient.relative_improvement.median, 1.05);
  EXPECT_EQ(gradient.grasps, 400);
  EXPECT_DOUBLE_EQ(gradient.success_rate_after, 22.0 / 400);
  EXPECT_EQ(groups[4].classifiers, "S+E");
}

TEST(BenchReport, DuplicateRowsAreRefused) {
  std::vector<BenchRow> rows = hand_made_rows();
  rows.push_back(rows[2]);
  // The message names the repeated row: its object, sampler, classifiers and method.
  const BenchRow& twice = rows[2];
  const std::string object = "two rows for object '" + twice.object + "'",
                    sampler = "sampler " + twice.sampler,
                    classifiers = "classifiers " + twice.classifiers,
                    method = "method " + twice.method;
  EXPECT_THROW_MESSAGE(summarize_groups(rows), object, sampler, classifiers, method);
  EXPECT_THROW_MESSAGE(compare_methods(rows), object, sampler, classifiers, method);
  EXPECT_THROW_MESSAGE(compute_checks(rows), object, sampler, classifiers, method);
}

TEST(BenchReport, ComparisonsPickPairsAndBonferroni) {
  const auto comparisons = compare_methods(hand_made_rows());
  // S: kl-logd, kl-mh, kl-gradient, logd-mh; S+E has only kl and mh: kl-mh. m = 5.
  ASSERT_EQ(comparisons.size(), 5u);
  const std::vector<std::array<std::string, 3>> expected = {{"S", "kl", "logd"},
                                                            {"S", "kl", "mh"},
                                                            {"S", "kl", "gradient"},
                                                            {"S", "logd", "mh"},
                                                            {"S+E", "kl", "mh"}};
  // Win rates from the table above: kl beats logd on o1, o3, o4 of o1-o4; mh on o1, o2, o4;
  // gradient on o2, o4 of o2-o4 (o3 ties); logd beats mh on o1, o2, o4; S+E kl beats mh on o1, o3.
  const std::vector<double> win = {0.75, 0.75, 2.0 / 3, 0.75, 2.0 / 3};
  const std::vector<std::vector<std::string>> objects = {{"o1", "o2", "o3", "o4"},
                                                         {"o1", "o2", "o3", "o4"},
                                                         {"o2", "o3", "o4"},
                                                         {"o1", "o2", "o3", "o4"},
                                                         {"o1", "o2", "o3"}};
  for (std::size_t i = 0; i < comparisons.size(); ++i) {
    const Comparison& c = comparisons[i];
    EXPECT_EQ(c.classifiers, expected[i][0]);
    EXPECT_EQ(c.reference, expected[i][1]);
    EXPECT_EQ(c.other, expected[i][2]);
    EXPECT_EQ(c.objects, objects[i]) << i;
    EXPECT_DOUBLE_EQ(c.win_rate, win[i]) << i;
    EXPECT_EQ(c.comparisons, 5u);
    EXPECT_DOUBLE_EQ(c.wilcoxon_p_bonferroni, std::min(1.0, 5 * c.wilcoxon.p_value));
    EXPECT_DOUBLE_EQ(c.t_p_bonferroni, std::min(1.0, 5 * c.t_test.p_value));
  }
  // kl vs logd on o1-o4 is the test of these vectors; S+E kl vs mh drops the o2 tie (n = 2).
  const std::vector<double> kl = {2.0, 1.5, 1.0, 4.0}, logd = {1.8, 1.6, 0.5, 2.0};
  EXPECT_DOUBLE_EQ(comparisons[0].wilcoxon.p_value, wilcoxon_signed_rank(kl, logd).p_value);
  EXPECT_DOUBLE_EQ(comparisons[0].t_test.p_value, paired_t_test(kl, logd).p_value);
  EXPECT_EQ(comparisons[4].wilcoxon.n, 2u);
  // A single requested pair gives m = 1 and no other comparison.
  const auto only = compare_methods(hand_made_rows(), {{"mh", "gradient"}});
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0].comparisons, 1u);
  EXPECT_EQ(only[0].objects, (std::vector<std::string>{"o2", "o3", "o4", "o5"}));
}

TEST(BenchReport, ComputeRatiosAgainstTheFlow) {
  const auto checks = compute_checks(hand_made_rows());
  // S: logd x5, mh x5, gradient x4 (o1 skipped); S+E: mh x3.
  ASSERT_EQ(checks.size(), 17u);
  for (const ComputeCheck& c : checks) {
    EXPECT_NE(c.method, "kl");
    EXPECT_EQ(c.reference_cost_units, 100);
    if (c.method == "mh") {
      EXPECT_DOUBLE_EQ(c.cost_ratio, 1.1);  // 110 / 100
      EXPECT_DOUBLE_EQ(c.wall_ratio, 1.5);  // 3 s / 2 s
      EXPECT_DOUBLE_EQ(c.budget_use, 1.1);  // 110 over a budget of 100
    } else if (c.method == "gradient") {
      EXPECT_DOUBLE_EQ(c.cost_ratio, 0.5);
      EXPECT_DOUBLE_EQ(c.wall_ratio, 0.5);
      EXPECT_NE(c.object, "o1");
    } else {
      EXPECT_DOUBLE_EQ(c.cost_ratio, 1.0);
      EXPECT_TRUE(std::isnan(c.budget_use));  // no budget
    }
  }
}

BenchReport hand_made_report() {
  BenchReport report;
  report.title = "Refinement benchmark (test)";
  report.config_yaml = "iterations: 50\n";
  report.seed = 7;
  report.settings = {{"iterations", "50"}, {"objects", "5"}};
  report.rows = hand_made_rows();
  report.images = {"boxplots.png"};
  return report;
}

TEST(BenchReport, JsonHasTheDocumentedKeys) {
  TempDir dir;
  write_results_json(dir / "results.json", hand_made_report());
  const auto j = nlohmann::json::parse(read_bytes(dir / "results.json"));
  EXPECT_EQ(j.at("schema"), "graspflow.bench");
  EXPECT_EQ(j.at("schema_version"), 2);
  EXPECT_EQ(j.at("seed"), 7);
  EXPECT_EQ(j.at("config"), "iterations: 50\n");
  for (const char* key : {"graspflow", "project_revision", "hdf5"})
    EXPECT_TRUE(j.at("versions").at(key).is_string()) << key;
  ASSERT_EQ(j.at("rows").size(), 26u);
  EXPECT_EQ(j["rows"][0].at("executable_after"), 7);
  EXPECT_TRUE(j["rows"][1].at("executable_after").is_null());  // -1: not computed
  EXPECT_TRUE(j["rows"][4].at("relative_improvement").is_null());
  EXPECT_DOUBLE_EQ(j["rows"][0].at("relative_improvement").get<double>(), 2.0);
  EXPECT_EQ(j["rows"][15].at("skipped"), true);
  ASSERT_EQ(j.at("summary").size(), 6u);
  EXPECT_DOUBLE_EQ(j["summary"][0]["relative_improvement"]["median"].get<double>(), 1.75);
  EXPECT_EQ(j["summary"][0]["excluded_objects"], nlohmann::json::array({"o5"}));
  ASSERT_EQ(j.at("comparisons").size(), 5u);
  for (const char* key : {"wilcoxon", "t_test", "wilcoxon_p_bonferroni", "win_rate", "objects"})
    EXPECT_TRUE(j["comparisons"][0].contains(key)) << key;
  ASSERT_EQ(j.at("compute_checks").size(), 17u);
  EXPECT_TRUE(j["compute_checks"][0].at("budget_use").is_null());  // logd: no budget, NaN
  EXPECT_EQ(j.at("images"), nlohmann::json::array({"boxplots.png"}));
  EXPECT_EQ(j.at("settings")[0], nlohmann::json::array({"iterations", "50"}));
}

TEST(BenchReport, CsvHasHeaderOneLinePerRowAndQuotes) {
  TempDir dir;
  const auto rows = hand_made_rows();
  write_results_csv(dir / "results.csv", rows);
  std::istringstream in(read_bytes(dir / "results.csv"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), rows.size() + 1);
  EXPECT_EQ(lines[0],
            "object,category,sampler,method,classifiers,grasps,stable_before,stable_after,"
            "success_before,success_after,executable_after,stable_executable_after,"
            "relative_improvement,value_evaluations,gradient_evaluations,cost_units,budget_cost_"
            "units,wall_s,"
            "budget_wall_s,note,skipped,reference_held,reference_successes,coverage_before,"
            "coverage_after,distinct_before,distinct_after");
  EXPECT_EQ(lines[1].rfind("o1,mug,vae,kl,S,100,10,20,10,20,7,,2,", 0), 0u) << lines[1];
  // -1 and absent relative improvement are empty cells; the note is quoted, quotes doubled.
  EXPECT_CONTAINS(lines[2], ",\"has, comma and \"\"quote\"\"\",false");
  EXPECT_CONTAINS(lines[5], ",0,3,,,");
  EXPECT_CONTAINS(lines[16], "skipped: no handle part,true");
  // A NaN measurement is an empty cell too.
  auto with_nan = rows;
  with_nan[0].wall_s = std::numeric_limits<double>::quiet_NaN();
  write_results_csv(dir / "nan.csv", with_nan);
  const std::string text = read_bytes(dir / "nan.csv");
  EXPECT_CONTAINS(text, "\no1,mug,vae,kl,S,100,10,20,10,20,7,,2,0,0,100,0,,0,,false,,,,,,\n");
}

TEST(BenchReport, MarkdownHasTheTables) {
  TempDir dir;
  write_markdown_report(dir / "report.md", hand_made_report());
  const std::string md = read_bytes(dir / "report.md");
  EXPECT_EQ(md.rfind("# Refinement benchmark (test)\n", 0), 0u);
  EXPECT_CONTAINS(md, "- iterations: 50\n");
  EXPECT_CONTAINS(md, "- seed: 7\n");
  // S kl: 4 objects used, median 1.75, pooled 5.8 % -> 12.4 %, 1 excluded.
  EXPECT_CONTAINS(md, "| vae | S | kl | 4 | 1.75 [");
  EXPECT_CONTAINS(md, "| 5.8 % → 12.4 % | 1 |");
  EXPECT_CONTAINS(md, "| vae | S | kl | logd | 4 | 0.75 (3/4) |");
  EXPECT_CONTAINS(md, "| vae | S+E | kl | mh | 3 | 0.667 (2/3) |");
  EXPECT_CONTAINS(md, "m = 5 comparisons");
  EXPECT_CONTAINS(md, "| vae | S | mh | 5 | 1.1 [1.1, 1.1] | 1.5 [1.5, 1.5] |");
  EXPECT_CONTAINS(md, "- `o5` (vae, S, kl): excluded");
  EXPECT_CONTAINS(md, "- `o1` (vae, S, gradient): skipped: no handle part");
  EXPECT_CONTAINS(md, "![boxplots](boxplots.png)");
  // The report's own list of pairs: one comparison, so m = 1.
  BenchReport one = hand_made_report();
  one.method_pairs = {{"logd", "mh"}};
  write_markdown_report(dir / "one.md", one);
  const std::string one_md = read_bytes(dir / "one.md");
  EXPECT_CONTAINS(one_md, "m = 1 comparisons");
  EXPECT_CONTAINS(one_md, "| vae | S | logd | mh | 4 | 0.75 (3/4) |");
  EXPECT_NOT_CONTAINS(one_md, "| vae | S | kl | logd |");
}

// Coverage on the S kl rows of the hand-made benchmark (the other rows have none):
//   object             o1    o2    o3    o4    o5
//   reference          40    30    20    10     0  (held: 40 each)
//   coverage before   0.1   0.2   0.3   0.4     -  (o5: no reference grasp)
//   coverage after    0.5   0.6   0.7   0.8     -
//   distinct before     5     5     2     2     0  = 14 of 29 successes
//   distinct after      2     2     2     2     2  = 10 of 62
// and the skipped S gradient row of o1 has an empty reference.
std::vector<BenchRow> rows_with_coverage() {
  std::vector<BenchRow> rows = hand_made_rows();
  for (int i = 0; i < 5; ++i) {
    BenchRow& r = rows[static_cast<std::size_t>(i)];
    r.reference_held = 40;
    r.reference_successes = 40 - 10 * i;
    if (i < 4) {
      r.coverage_before = 0.1 * (i + 1);
      r.coverage_after = 0.5 + 0.1 * i;
    }
    r.distinct_before = r.success_before / 2;
    r.distinct_after = 2;
  }
  // A skipped row with an empty reference (as S+E+H without a handle): not reported as one.
  rows[15].reference_held = 40;
  rows[15].reference_successes = 0;
  return rows;
}

TEST(BenchReport, CoverageSummaryLeavesObjectsWithoutReferenceOut) {
  const auto groups = summarize_groups(rows_with_coverage());
  const GroupSummary& kl = groups[0];
  ASSERT_EQ(kl.method, "kl");
  EXPECT_EQ(kl.coverage_before.n, 4u);
  EXPECT_NEAR(kl.coverage_before.median, 0.25, 1e-12);
  EXPECT_NEAR(kl.coverage_before.q1, 0.175, 1e-12);
  EXPECT_NEAR(kl.coverage_after.median, 0.65, 1e-12);
  EXPECT_EQ(kl.objects_without_reference, std::vector<std::string>{"o5"});
  EXPECT_EQ(kl.distinct_before, 14);
  EXPECT_EQ(kl.distinct_after, 10);
  // No coverage computed: -1 and empty summaries.
  EXPECT_EQ(groups[1].distinct_after, -1);
  EXPECT_EQ(groups[1].coverage_after.n, 0u);
  EXPECT_TRUE(groups[1].objects_without_reference.empty());
  EXPECT_TRUE(groups[3].objects_without_reference.empty()) << "o1 gradient is skipped";
}

TEST(BenchReport, CoverageInJsonCsvAndMarkdown) {
  TempDir dir;
  BenchReport report = hand_made_report();
  report.rows = rows_with_coverage();
  write_results_json(dir / "results.json", report);
  const auto j = nlohmann::json::parse(read_bytes(dir / "results.json"));
  EXPECT_EQ(j["rows"][1].at("reference_successes"), 30);
  EXPECT_EQ(j["rows"][0].at("reference_held"), 40);
  EXPECT_DOUBLE_EQ(j["rows"][1].at("coverage_after").get<double>(), 0.6);
  EXPECT_TRUE(j["rows"][4].at("coverage_after").is_null());  // o5: no reference grasp
  EXPECT_TRUE(j["rows"][5].at("distinct_after").is_null());  // not computed
  EXPECT_NEAR(j["summary"][0]["coverage_after"]["median"].get<double>(), 0.65, 1e-12);
  EXPECT_EQ(j["summary"][0]["distinct_before"], 14);
  EXPECT_EQ(j["summary"][0]["objects_without_reference"], nlohmann::json::array({"o5"}));
  EXPECT_TRUE(j["summary"][1]["distinct_after"].is_null());

  write_results_csv(dir / "results.csv", report.rows);
  const std::string csv = read_bytes(dir / "results.csv");
  EXPECT_CONTAINS(csv, ",false,40,30,0.2,0.6,5,2\n");  // o2 kl
  EXPECT_CONTAINS(csv, ",false,40,0,,,0,2\n");         // o5 kl

  write_markdown_report(dir / "report.md", report);
  const std::string md = read_bytes(dir / "report.md");
  EXPECT_CONTAINS(md, "## Coverage");
  EXPECT_CONTAINS(md, "| vae | S | before | 5.8 % | 0.25 [0.175, 0.325] | 4 | 14 / 29 |");
  EXPECT_CONTAINS(md, "| vae | S | kl | 12.4 % | 0.65 [0.575, 0.725] | 4 | 10 / 62 |");
  EXPECT_CONTAINS(md, "| `o2` | 40 | 30 |");
  EXPECT_CONTAINS(md, "left out of the medians: `o5` (S).");
  // Without coverage the section is not there.
  write_markdown_report(dir / "plain.md", hand_made_report());
  EXPECT_NOT_CONTAINS(read_bytes(dir / "plain.md"), "## Coverage");
}

// ---------------------------------------------------------------------------------------------
// Plots

// Runs a shell command; returns its exit status and stdout + stderr.
int run(const std::string& command, std::string* output) {
  TempDir log;
  const int status = std::system((command + " >" + (log / "out").string() + " 2>&1").c_str());
  *output = read_bytes(log / "out");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(BenchReportPlots, BoxPlotIsAPngThatDecodes) {
  TempDir dir;
  write_results_json(dir / "results.json", hand_made_report());
  write_plots(dir / "results.json", dir / "plots");
  const fs::path png = dir / "plots" / "boxplots.png";
  ASSERT_TRUE(fs::exists(png));
  EXPECT_EQ(read_bytes(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  for (const auto& entry : fs::directory_iterator(dir / "plots"))
    EXPECT_NOT_CONTAINS(entry.path().filename().string(), ".tmp.");
  EXPECT_FALSE(fs::exists(dir / "plots" / "coverage.png")) << "no coverage in these rows";
  std::string out;
  ASSERT_EQ(run("/usr/bin/python3 -c \"import matplotlib.image as m; print(m.imread('" +
                    png.string() + "').shape)\"",
                &out),
            0)
      << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(\((\d+), (\d+), (\d+)\))"))) << out;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_GT(std::stoi(m[2]), 0);
}

TEST(BenchReportPlots, CoveragePlotIsAPngWhenTheRowsHoldCoverage) {
  TempDir dir;
  BenchReport report = hand_made_report();
  report.rows = rows_with_coverage();
  write_results_json(dir / "results.json", report);
  write_plots(dir / "results.json", dir / "plots");
  const fs::path png = dir / "plots" / "coverage.png";
  ASSERT_TRUE(fs::exists(png));
  EXPECT_EQ(read_bytes(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::string out;
  EXPECT_EQ(run("/usr/bin/python3 -c \"import matplotlib.image as m; assert m.imread('" +
                    png.string() + "').shape[0] > 100\"",
                &out),
            0)
      << out;
}

TEST(BenchReportPlots, BadJsonFailsAndNamesTheFile) {
  TempDir dir;
  write_file_atomically(dir / "bad.json", "{ not json");
  ASSERT_THROW_MESSAGE(write_plots(dir / "bad.json", dir.path()), "bad.json: not valid JSON",
                       "exit status 2");
  // Valid JSON of another kind, run directly: non-zero exit, the file named.
  write_file_atomically(dir / "other.json", "{\"schema\": \"graspflow.shard\"}");
  std::string out;
  EXPECT_NE(run(fmt::format("/usr/bin/python3 {}/tools/bench_plots.py {} {}", GRASPFLOW_SOURCE_DIR,
                            (dir / "other.json").string(), dir.path().string()),
                &out),
            0);
  EXPECT_CONTAINS(out, "other.json");
  EXPECT_FALSE(fs::exists(dir / "boxplots.png"));
}

TEST(BenchReportPlots, MissingMatplotlibSaysToInstall) {
  // python3 -S skips site-packages, where Debian's matplotlib lives: the script must say so.
  TempDir dir;
  write_results_json(dir / "results.json", hand_made_report());
  std::string out;
  EXPECT_EQ(
      run(fmt::format("/usr/bin/python3 -S {}/tools/bench_plots.py {} {}", GRASPFLOW_SOURCE_DIR,
                      (dir / "results.json").string(), dir.path().string()),
          &out),
      3);
  EXPECT_CONTAINS(out, "matplotlib is missing");
  EXPECT_CONTAINS(out, "tools/install-deps");
}

TEST(BenchReportPlots, MissingScriptIsNamed) {
  TempDir dir;
  write_results_json(dir / "results.json", hand_made_report());
  ::setenv("GRASPFLOW_PLOT_SCRIPT", (dir / "nowhere.py").c_str(), 1);
  EXPECT_THROW_MESSAGE(write_plots(dir / "results.json", dir.path()), "nowhere.py");
  ::unsetenv("GRASPFLOW_PLOT_SCRIPT");
}

}  // namespace
}  // namespace graspflow::bench
