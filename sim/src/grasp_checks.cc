#include "graspflow/sim/grasp_checks.h"

#include <fcl/narrowphase/collision.h>

#include "graspflow/objects/grasp_frame.h"

namespace graspflow::sim {

struct GraspChecker::Geometry {
  struct Box {
    std::shared_ptr<fcl::Boxd> shape;
    Pose X_GB;  // box frame in the grasp frame
  };
  struct Part {
    std::shared_ptr<fcl::Convexd> shape;
    Eigen::AlignedBox3d bounds_O;
  };
  std::vector<Box> hand_boxes;
  Box closing_region;
  std::vector<Part> parts;
};

namespace {

Eigen::AlignedBox3d box_bounds(const Vec3& half, const Pose& X) {
  const Vec3 extent = X.linear().cwiseAbs() * half;
  return {X.translation() - extent, X.translation() + extent};
}

bool collides(const GraspChecker::Geometry& g, const auto& box, const Pose& X_OG) {
  const Pose X_OB = X_OG * box.X_GB;
  const Eigen::AlignedBox3d box_O = box_bounds(box.shape->side / 2, X_OB);
  fcl::CollisionRequestd request;
  for (const auto& part : g.parts) {
    if (!box_O.intersects(part.bounds_O)) continue;
    fcl::CollisionResultd result;
    if (fcl::collide(box.shape.get(), fcl::Transform3d(X_OB.matrix()), part.shape.get(),
                     fcl::Transform3d::Identity(), request, result) > 0)
      return true;
  }
  return false;
}

}  // namespace

GraspChecker::GraspChecker(const World& world) : geometry_(std::make_unique<Geometry>()) {
  // Hand boxes at full opening, in the grasp frame: pose the hand at identity and read MuJoCo's
  // geom frames.
  WorldData data(world);
  data.reset(Pose::Identity(), grasp_frame::kMaxFingerOpening);
  const mjModel* m = world.model();
  const mjData* d = data.data();
  for (int g = 0; g < m->ngeom; ++g) {
    const int body = m->geom_bodyid[g];
    const bool on_hand = body == world.hand_body || m->body_parentid[body] == world.hand_body;
    if (!on_hand || m->geom_type[g] != mjGEOM_BOX) continue;
    Geometry::Box box;
    const Vec3 half(m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]);
    box.shape = std::make_shared<fcl::Boxd>(2 * half);
    box.X_GB = Pose::Identity();
    box.X_GB.translation() = Eigen::Map<const Vec3>(d->geom_xpos + 3 * g);
    box.X_GB.linear() =
        Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(d->geom_xmat + 9 * g);
    geometry_->hand_boxes.push_back(box);
  }
  auto& region = geometry_->closing_region;
  region.shape = std::make_shared<fcl::Boxd>(grasp_frame::kClosingRegionSize);
  region.X_GB = Pose::Identity();
  region.X_GB.translation() = grasp_frame::kClosingRegionCenter;

  for (const objects::ConvexPart& part : world.object().parts) {
    auto vertices = std::make_shared<std::vector<Vec3>>(part.hull.vertices);
    auto faces = std::make_shared<std::vector<int>>();
    for (const auto& t : part.hull.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
    geometry_->parts.push_back({std::make_shared<fcl::Convexd>(
                                    vertices, static_cast<int>(part.hull.triangles.size()), faces),
                                part.hull.bounds()});
  }
}

GraspChecker::~GraspChecker() = default;

bool GraspChecker::hand_collides(const Pose& X_OG) const {
  for (const auto& box : geometry_->hand_boxes)
    if (collides(*geometry_, box, X_OG)) return true;
  return false;
}

bool GraspChecker::closing_region_empty(const Pose& X_OG) const {
  return !collides(*geometry_, geometry_->closing_region, X_OG);
}

GeometricVerdict GraspChecker::check(const Pose& X_OG) const {
  if (hand_collides(X_OG)) return GeometricVerdict::kCollision;
  if (closing_region_empty(X_OG)) return GeometricVerdict::kEmpty;
  return GeometricVerdict::kClear;
}

}  // namespace graspflow::sim
