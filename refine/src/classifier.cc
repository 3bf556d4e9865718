#include "graspflow/refine/classifier.h"

#include <cmath>
#include <limits>

#include "graspflow/core/error.h"

namespace graspflow::refine {

Mat3 reorthonormalize(const Mat3& R) {
  return 0.5 * R * (3.0 * Mat3::Identity() - R.transpose() * R);
}

Pose retract(const Pose& X_OG, const Tangent& xi) {
  Pose X = Pose::Identity();
  X.translation() = X_OG.translation() + xi.head<3>();
  X.linear() = reorthonormalize(X_OG.linear() * so3_exp(xi.tail<3>()));
  return X;
}

double Classifier::logit(const Pose& X_OG, const Scene& scene, Tangent* gradient) const {
  double d = 0;
  const std::size_t id = 0;
  Tangent g;
  evaluate(std::span<const Pose>(&X_OG, 1), std::span<const std::size_t>(&id, 1), scene, nullptr,
           std::span<double>(&d, 1), gradient ? std::span<Tangent>(&g, 1) : std::span<Tangent>());
  if (gradient) *gradient = g;
  return d;
}

double sigmoid(double x) {
  if (x >= 0) return 1.0 / (1.0 + std::exp(-x));
  const double e = std::exp(x);
  return e / (1.0 + e);
}

double softplus(double x) { return x > 0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x)); }

double composite_log_score(std::span<const double> logits) {
  double s = 0;
  for (double d : logits) s -= softplus(-d);
  return s;
}

Tangent composite_drift(Drift drift, std::span<const double> logits,
                        std::span<const Tangent> gradients) {
  if (logits.size() != gradients.size() || logits.empty())
    fail("composite_drift", "{} logits and {} gradients", logits.size(), gradients.size());
  Tangent logd = Tangent::Zero();
  for (std::size_t i = 0; i < logits.size(); ++i) logd += sigmoid(-logits[i]) * gradients[i];
  if (drift == Drift::kLogd) return logd;
  const double log_p = composite_log_score(logits);
  const double one_minus_p = -std::expm1(log_p);
  Tangent kl;
  if (one_minus_p > 1e-280) {
    kl = logd / one_minus_p;
  } else {
    // Every p_i is 1 to double precision: 1 - P ~ sum_i e^-d_i, so the drift tends to the
    // softmin-weighted mean of the gradients.
    double dmin = std::numeric_limits<double>::infinity();
    for (double d : logits) dmin = std::min(dmin, d);
    double z = 0;
    kl.setZero();
    for (std::size_t i = 0; i < logits.size(); ++i) {
      const double wgt = std::exp(dmin - logits[i]);
      z += wgt;
      kl += wgt * gradients[i];
    }
    kl /= z;
  }
  if (drift == Drift::kKl) return kl;
  return std::exp(log_p) * kl;
}

}  // namespace graspflow::refine
