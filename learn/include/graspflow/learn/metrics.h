// Ranking metrics of a binary classifier's scores (higher = more likely positive).
#pragma once

#include <cstdint>
#include <span>

namespace graspflow::learn {

// Area under the ROC curve = P(score of a random positive > score of a random negative), ties
// counting one half (Mann-Whitney). NaN unless both classes are present.
double roc_auc(std::span<const double> scores, std::span<const std::int8_t> labels);
// Average precision, sum over score thresholds of (recall step) x precision, tied scores taken as
// one threshold (scikit-learn's definition). NaN without positives.
double average_precision(std::span<const double> scores, std::span<const std::int8_t> labels);

}  // namespace graspflow::learn
