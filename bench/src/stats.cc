#include "graspflow/bench/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "graspflow/core/error.h"

namespace graspflow::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require_finite(std::span<const double> values, std::string_view where) {
  for (double v : values)
    if (!std::isfinite(v)) fail(where, "non-finite value {}", v);
}

std::vector<double> differences(std::span<const double> x, std::span<const double> y,
                                std::string_view where) {
  if (x.size() != y.size()) fail(where, "{} values paired with {}", x.size(), y.size());
  require_finite(x, where);
  require_finite(y, where);
  std::vector<double> d(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) d[i] = x[i] - y[i];
  return d;
}

// Continued fraction of I_x(a, b) (the one in Abramowitz & Stegun 26.5.8), evaluated by the
// modified Lentz method: I_x(a,b) = x^a (1-x)^b / (a B(a,b)) * 1 / (1 + d1 / (1 + d2 / ...)) with
//   d_{2m+1} = -(a+m)(a+b+m) x / ((a+2m)(a+2m+1)),   d_{2m} = m(b-m) x / ((a+2m-1)(a+2m)).
// It converges quickly for x < (a+1)/(a+b+2); the caller uses I_x(a,b) = 1 - I_{1-x}(b,a)
// otherwise. `y` is 1 - x, passed separately so tails (x near 1) keep their precision.
double beta_continued_fraction(double a, double b, double x, double y) {
  constexpr double tiny = 1e-300, eps = 1e-15;
  constexpr int max_terms = 100000;
  double f = tiny, c = tiny, d = 0;
  for (int j = 1; j <= max_terms; ++j) {
    double numerator = 1;  // a_1 = 1, then a_j = d_{j-1}
    if (j > 1) {
      const int k = j - 1, m = k / 2;
      numerator = (k % 2 == 1) ? -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
                               : m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
    }
    d = 1 + numerator * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1 + numerator / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    const double delta = c * d;
    f *= delta;
    if (std::abs(delta - 1) < eps) {
      const double log_front =
          a * std::log(x) + b * std::log(y) - std::lgamma(a) - std::lgamma(b) + std::lgamma(a + b);
      return std::exp(log_front) * f / a;
    }
  }
  fail("regularized_incomplete_beta", "no convergence for a={} b={} x={}", a, b, x);
}

double incomplete_beta(double a, double b, double x, double y) {
  if (x <= 0) return 0;
  if (y <= 0) return 1;
  if (x < (a + 1) / (a + b + 2)) return beta_continued_fraction(a, b, x, y);
  return 1 - beta_continued_fraction(b, a, y, x);
}

// P(T > |t|) for Student's t with df degrees of freedom: I_{df/(df+t^2)}(df/2, 1/2) / 2.
double student_t_tail(double t, double df) {
  if (std::isinf(t)) return 0;
  const double t2 = t * t;
  return 0.5 * incomplete_beta(df / 2, 0.5, df / (df + t2), t2 / (df + t2));
}

}  // namespace

double quantile_sorted(std::span<const double> sorted, double q) {
  if (sorted.empty()) return kNaN;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

Summary summarize(std::span<const double> values) {
  require_finite(values, "summarize");
  Summary s;
  s.n = values.size();
  if (values.empty()) return s;
  std::vector<double> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  s.median = quantile_sorted(sorted, 0.5);
  s.q1 = quantile_sorted(sorted, 0.25);
  s.q3 = quantile_sorted(sorted, 0.75);
  const double n = static_cast<double>(values.size());
  s.mean = std::accumulate(sorted.begin(), sorted.end(), 0.0) / n;
  if (values.size() > 1) {
    double ss = 0;
    for (double v : sorted) ss += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(ss / (n - 1));
  }
  return s;
}

PairedTest wilcoxon_signed_rank(std::span<const double> x, std::span<const double> y,
                                WilcoxonMethod method) {
  std::vector<double> d = differences(x, y, "wilcoxon_signed_rank");
  if (d.empty()) return {0, kNaN, kNaN, "no pairs"};
  std::erase(d, 0.0);
  const std::size_t n = d.size();
  if (n == 0) return {0, 0, 1, "all pairs equal"};

  // Doubled average ranks of |d| are integers (a tie group over ranks i..j gets i + j), which
  // lets the exact null distribution be counted over integers.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  std::vector<std::int64_t> rank2(n);
  double tie_term = 0;  // sum over tie groups of t^3 - t
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
    for (std::size_t k = i; k <= j; ++k) rank2[order[k]] = static_cast<std::int64_t>(i + j + 2);
    const double t = static_cast<double>(j - i + 1);
    tie_term += t * t * t - t;
    i = j + 1;
  }
  std::int64_t plus2 = 0, total2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total2 += rank2[i];
    if (d[i] > 0) plus2 += rank2[i];
  }
  const std::int64_t min2 = std::min(plus2, total2 - plus2);
  PairedTest result{n, static_cast<double>(min2) / 2, kNaN, ""};

  const bool exact =
      method == WilcoxonMethod::kExact || (method == WilcoxonMethod::kAutomatic && n <= 25);
  if (exact) {
    // Under the null each sign is +/- with probability 1/2 independently: count the subsets of
    // ranks by their doubled sum. Counts up to 2^n are exact in a double for n <= 53.
    std::vector<double> count(static_cast<std::size_t>(total2) + 1, 0.0);
    count[0] = 1;
    std::int64_t reach = 0;
    for (std::int64_t r : rank2) {
      for (std::int64_t s = reach; s >= 0; --s) count[s + r] += count[s];
      reach += r;
    }
    double tail = 0;
    for (std::int64_t s = 0; s <= min2; ++s) tail += count[s];
    result.p_value = std::min(1.0, 2 * tail / std::ldexp(1.0, static_cast<int>(n)));
    result.method = "exact";
  } else {
    const double nn = static_cast<double>(n);
    const double mean = nn * (nn + 1) / 4;
    const double var = nn * (nn + 1) * (2 * nn + 1) / 24 - tie_term / 48;
    const double z = (result.statistic - mean) / std::sqrt(var);
    result.p_value = std::min(1.0, std::erfc(std::abs(z) / std::sqrt(2.0)));
    result.method = "normal";
  }
  return result;
}

PairedTest paired_t_test(std::span<const double> x, std::span<const double> y) {
  const std::vector<double> d = differences(x, y, "paired_t_test");
  const std::size_t n = d.size();
  if (n < 2) return {n, kNaN, kNaN, "fewer than 2 pairs"};
  const Summary s = summarize(d);
  if (s.sd == 0) {
    if (s.mean == 0) return {n, 0, 1, "all pairs equal"};
    return {n, std::copysign(std::numeric_limits<double>::infinity(), s.mean), 0, "t"};
  }
  const double t = s.mean / (s.sd / std::sqrt(static_cast<double>(n)));
  return {n, t, std::min(1.0, 2 * student_t_tail(t, static_cast<double>(n - 1))), "t"};
}

double regularized_incomplete_beta(double a, double b, double x) {
  if (!(a > 0) || !(b > 0) || !(x >= 0 && x <= 1))
    fail("regularized_incomplete_beta", "needs a, b > 0 and 0 <= x <= 1 (a={} b={} x={})", a, b, x);
  return incomplete_beta(a, b, x, 1 - x);
}

double student_t_cdf(double t, double df) {
  if (!(df > 0)) fail("student_t_cdf", "degrees of freedom must be positive, got {}", df);
  if (std::isnan(t)) return kNaN;
  const double tail = student_t_tail(t, df);
  return t > 0 ? 1 - tail : tail;
}

double bonferroni(double p, std::size_t comparisons) {
  if (std::isnan(p)) return p;
  return std::min(1.0, p * static_cast<double>(comparisons));
}

}  // namespace graspflow::bench
