// The handover classifier (GraspFlow): keep the robot's grasp away from the part a person takes
// (a hammer's handle). Formula, units and forms: HandoverConfig (config.h). In short, by
// default
//   p_grasp = t + R (0, 0, point_z_m)            (m, object frame; point_z_m = 0: the origin)
//   Delta   = p_centroid - p_grasp               (m)
//   d       = C (|Delta|^2 - p_th^2) / p_th^2    (dimensionless; p_th = 0.04 m, C = 10)
// so p = 1/2 at 4 cm from the centroid, p = sigmoid(-10) at the centroid, and p -> 1 further
// away. Gradient analytic.
#pragma once

#include "graspflow/refine/classifier.h"
#include "graspflow/refine/config.h"

namespace graspflow::refine {

class HandoverClassifier : public Classifier {
 public:
  // `centroid_O`: the centroid of the part to keep free, in the object frame (m), usually
  // ObjectModel::part_centroid(config.part).
  HandoverClassifier(HandoverConfig config, const Vec3& centroid_O);
  std::string name() const override { return "handover"; }
  void evaluate(std::span<const Pose> X_OG, std::span<const std::size_t> ids, const Scene& scene,
                ClassifierState* state, std::span<double> logit,
                std::span<Tangent> gradient) const override;
  const Vec3& centroid() const { return centroid_O_; }

 private:
  HandoverConfig config_;
  Vec3 centroid_O_;
};

// The centroid of `config.part` of the object; fails naming the object's parts if absent.
Vec3 handover_centroid(const objects::ObjectModel& object, const HandoverConfig& config);

}  // namespace graspflow::refine
