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

}  // namespace graspflow::learn
