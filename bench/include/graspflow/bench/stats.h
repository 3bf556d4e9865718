// Statistics for the refinement benchmark: descriptive summaries and two-sided paired tests
// (Wilcoxon signed-rank, Student's t), hand-written so the harness needs no statistics package.
// Conventions follow numpy / scipy defaults so numbers can be checked against them.
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <string>

namespace graspflow::bench {

// Descriptive summary. Quartiles use linear interpolation between order statistics (numpy's
// default "linear" method: position q (n - 1) in the sorted sample); sd divides by n - 1.
// n = 0 gives NaN everywhere; n = 1 gives median = q1 = q3 = mean = the value, sd = NaN.
struct Summary {
  std::size_t n = 0;
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double median = kNaN, q1 = kNaN, q3 = kNaN, mean = kNaN, sd = kNaN;
};
Summary summarize(std::span<const double> values);

// The q-quantile (0 <= q <= 1) of an ascending `sorted` sample, numpy's linear method.
double quantile_sorted(std::span<const double> sorted, double q);

// Result of a two-sided paired test of x against y.
struct PairedTest {
  std::size_t n = 0;     // pairs used (Wilcoxon: pairs with a non-zero difference)
  double statistic = 0;  // Wilcoxon: min(W+, W-) as scipy; t test: t of x - y
  double p_value = 1;    // two-sided
  std::string method;    // "exact", "normal", "t", or why no test was possible
};

enum class WilcoxonMethod { kAutomatic, kExact, kNormal };

// Wilcoxon signed-rank test on d = x - y. Zero differences are dropped (Wilcoxon's "wilcox"
// zero method, scipy's default); tied |d| get their average rank. `kAutomatic` uses the exact
// null distribution when n <= 25 (enumerated by dynamic programming over doubled ranks, so ties
// stay exact) and otherwise the normal approximation with tie correction and no continuity
// correction (scipy's default). When every pair is equal (n = 0 after dropping zeros) there is
// no evidence of a difference: p = 1, statistic 0, method "all pairs equal". Empty input: p NaN.
// Fails if x and y differ in length or hold a non-finite value.
PairedTest wilcoxon_signed_rank(std::span<const double> x, std::span<const double> y,
                                WilcoxonMethod method = WilcoxonMethod::kAutomatic);

// Paired Student t test on d = x - y, df = n - 1. All differences equal to zero: p = 1, t = 0
// (scipy gives NaN); constant non-zero differences: t = +-inf, p = 0; n < 2: p NaN.
PairedTest paired_t_test(std::span<const double> x, std::span<const double> y);

// Student t cumulative distribution function with `df` > 0 degrees of freedom.
double student_t_cdf(double t, double df);
// Regularized incomplete beta function I_x(a, b), a, b > 0, 0 <= x <= 1.
double regularized_incomplete_beta(double a, double b, double x);

// Bonferroni correction: min(1, p m). NaN stays NaN.
double bonferroni(double p, std::size_t comparisons);

}  // namespace graspflow::bench
