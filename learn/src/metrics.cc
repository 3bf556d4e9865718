#include "graspflow/learn/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "graspflow/core/error.h"

namespace graspflow::learn {
namespace {

// Indices sorted by decreasing score.
std::vector<std::size_t> by_score(std::span<const double> scores,
                                  std::span<const std::int8_t> labels) {
  if (scores.size() != labels.size())
    fail("metrics", "{} scores for {} labels", scores.size(), labels.size());
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  return order;
}

}  // namespace

double roc_auc(std::span<const double> scores, std::span<const std::int8_t> labels) {
  const std::vector<std::size_t> order = by_score(scores, labels);
  double positives = 0, negatives = 0, wins = 0;
  // Walk groups of tied scores from the top: each negative beats no positive above it.
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    double group_pos = 0, group_neg = 0;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) {
      (labels[order[j]] ? group_pos : group_neg) += 1;
      ++j;
    }
    wins += group_neg * (positives + 0.5 * group_pos);
    positives += group_pos;
    negatives += group_neg;
    i = j;
  }
  if (positives == 0 || negatives == 0) return std::numeric_limits<double>::quiet_NaN();
  return wins / (positives * negatives);
}

double average_precision(std::span<const double> scores, std::span<const std::int8_t> labels) {
  const std::vector<std::size_t> order = by_score(scores, labels);
  const double total_pos = static_cast<double>(
      std::count_if(labels.begin(), labels.end(), [](std::int8_t l) { return l != 0; }));
  if (total_pos == 0) return std::numeric_limits<double>::quiet_NaN();
  double tp = 0, seen = 0, ap = 0, last_recall = 0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) {
      tp += labels[order[j]] != 0;
      seen += 1;
      ++j;
    }
    const double recall = tp / total_pos;
    ap += (recall - last_recall) * (tp / seen);
    last_recall = recall;
    i = j;
  }
  return ap;
}

std::vector<CalibrationBin> reliability_bins(std::span<const double> probabilities,
                                             std::span<const std::int8_t> labels, int bins) {
  if (probabilities.size() != labels.size())
    fail("reliability_bins", "{} probabilities for {} labels", probabilities.size(), labels.size());
  if (bins < 1) fail("reliability_bins", "bins must be at least 1, not {}", bins);
  std::vector<CalibrationBin> out(static_cast<std::size_t>(bins));
  std::vector<double> positives(out.size(), 0.0);
  for (std::size_t b = 0; b < out.size(); ++b) {
    out[b].lower = static_cast<double>(b) / bins;
    out[b].upper = static_cast<double>(b + 1) / bins;
  }
  for (std::size_t i = 0; i < probabilities.size(); ++i) {
    const double p = probabilities[i];
    if (!(p >= 0.0 && p <= 1.0))
      fail("reliability_bins", "probability {} = {} is not in [0, 1]", i, p);
    const auto b = std::min(out.size() - 1, static_cast<std::size_t>(p * bins));
    out[b].count += 1;
    out[b].mean_probability += p;
    positives[b] += labels[i] != 0;
  }
  for (std::size_t b = 0; b < out.size(); ++b) {
    const double n = static_cast<double>(out[b].count);
    out[b].mean_probability = n > 0 ? out[b].mean_probability / n : std::nan("");
    out[b].positive_rate = n > 0 ? positives[b] / n : std::nan("");
  }
  return out;
}

double expected_calibration_error(const std::vector<CalibrationBin>& bins) {
  double total = 0, error = 0;
  for (const CalibrationBin& b : bins) {
    if (b.count == 0) continue;
    total += static_cast<double>(b.count);
    error += static_cast<double>(b.count) * std::abs(b.positive_rate - b.mean_probability);
  }
  return total > 0 ? error / total : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace graspflow::learn
