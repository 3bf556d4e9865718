#include "graspflow/refine/handover.h"

#include <fmt/ranges.h>

#include "graspflow/core/error.h"

namespace graspflow::refine {

HandoverClassifier::HandoverClassifier(HandoverConfig config, const Vec3& centroid_O)
    : config_(std::move(config)), centroid_O_(centroid_O) {
  validate_config(config_);
  if (!centroid_O_.allFinite()) fail("handover classifier", "the part centroid is not finite");
}

void HandoverClassifier::evaluate(std::span<const Pose> X_OG, std::span<const std::size_t>,
                                  const Scene&, ClassifierState*, std::span<double> logit,
                                  std::span<Tangent> gradient) const {
  const bool relative = config_.form == "relative";
  const double p2 = config_.p_th_m * config_.p_th_m;
  // d = scale (|Delta|^2 - offset)
  const double scale = relative ? config_.C / p2 : config_.C;
  const double offset = relative ? p2 : config_.p_th_m;
  const Vec3 a(0, 0, config_.point_z_m);
  for (std::size_t k = 0; k < X_OG.size(); ++k) {
    const Mat3& R = X_OG[k].linear();
    const Vec3 delta = centroid_O_ - (X_OG[k].translation() + R * a);
    logit[k] = scale * (delta.squaredNorm() - offset);
    if (!gradient.empty()) {
      // d(p_grasp) = dt + R (dphi x a) = dt - R [a]x dphi and d|Delta|^2 = -2 Delta . d(p_grasp).
      Tangent g;
      g.head<3>() = -2.0 * scale * delta;
      g.tail<3>() = -2.0 * scale * (skew(a) * R.transpose() * delta);
      gradient[k] = g;
    }
  }
}

Vec3 handover_centroid(const objects::ObjectModel& object, const HandoverConfig& config) {
  const auto c = object.part_centroid(config.part);
  if (!c)
    fail("handover classifier", "object '{}' has no part labelled '{}' (its parts: {})",
         object.name, config.part, fmt::join(object.part_labels(), ", "));
  return *c;
}

}  // namespace graspflow::refine
