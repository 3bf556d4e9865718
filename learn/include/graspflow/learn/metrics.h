// Ranking metrics of a binary classifier's scores (higher = more likely positive).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace graspflow::learn {

// Area under the ROC curve = P(score of a random positive > score of a random negative), ties
// counting one half (Mann-Whitney). NaN unless both classes are present.
double roc_auc(std::span<const double> scores, std::span<const std::int8_t> labels);
// Average precision, sum over score thresholds of (recall step) x precision, tied scores taken as
// one threshold (scikit-learn's definition). NaN without positives.
double average_precision(std::span<const double> scores, std::span<const std::int8_t> labels);

// Calibration of predicted probabilities: equal-width bins over [0, 1] (the last one closed);
// per bin the number of predictions, their mean probability and the share that are positive.
struct CalibrationBin {
  double lower = 0, upper = 0;
  std::size_t count = 0;
  double mean_probability = 0;  // NaN when empty
  double positive_rate = 0;     // NaN when empty
};
std::vector<CalibrationBin> reliability_bins(std::span<const double> probabilities,
                                             std::span<const std::int8_t> labels, int bins = 10);
// Expected calibration error: sum over bins of count / total x |positive rate - mean
// probability| (Naeini et al. 2015; Guo et al. 2017). NaN without predictions.
double expected_calibration_error(const std::vector<CalibrationBin>& bins);

}  // namespace graspflow::learn
