// Physics-free checks of a grasp candidate against an object, with FCL:
//   collision  the open hand (fingers at full opening) intersects the object. Object parts are
//              convex solids, so a hand or finger entirely inside the object counts too (FCL
//              alone, on a surface mesh, would miss that case).
//   empty      the closing region (grasp_frame.h) holds no object volume.
// The hand's boxes are read from the compiled World, so they match the simulated hand exactly.
#pragma once

#include <memory>
#include <vector>

#include "graspflow/sim/world.h"

namespace graspflow::sim {

enum class GeometricVerdict { kClear, kCollision, kEmpty };

class GraspChecker {
 public:
  explicit GraspChecker(const World& world);
  ~GraspChecker();
  GraspChecker(const GraspChecker&) = delete;
  GraspChecker& operator=(const GraspChecker&) = delete;

  // Thread-safe: shares the object's geometry read-only.
  GeometricVerdict check(const Pose& X_OG) const;
  bool hand_collides(const Pose& X_OG) const;
  bool closing_region_empty(const Pose& X_OG) const;

  struct Geometry;  // FCL shapes, defined in grasp_checks.cc

 private:
  std::unique_ptr<Geometry> geometry_;
};

}  // namespace graspflow::sim
