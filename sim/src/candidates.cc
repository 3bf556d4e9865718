#include "graspflow/sim/candidates.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/objects/grasp_frame.h"

namespace graspflow::sim {
namespace {

// Stream ids that keep the group-kind, antipodal and uniform draws independent.
constexpr std::uint64_t kKindStream = 0, kGroupStream = 1, kUniformStream = 2;

Vec3 any_perpendicular(const Vec3& axis) {
  const Vec3 helper = std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return axis.cross(helper).normalized();
}

// The grasp whose closing axis is x_O, approach z_O, and whose contact midpoint (at
// kContactMidpointZ along the approach) is `midpoint`.
Pose grasp_at(const Vec3& midpoint, const Vec3& x_O, const Vec3& z_O) {
  Pose X_OG = Pose::Identity();
  X_OG.linear().col(0) = x_O;
  X_OG.linear().col(1) = z_O.cross(x_O);
  X_OG.linear().col(2) = z_O;
  X_OG.translation() = midpoint - grasp_frame::kContactMidpointZ * z_O;
  return X_OG;
}

}  // namespace

SurfaceSampler::SurfaceSampler(const objects::ObjectModel& object) : object_(object) {
  for (std::size_t p = 0; p < object.parts.size(); ++p) {
    const objects::TriangleMesh& hull = object.parts[p].hull;
    surface_.append(hull);
    triangle_part_.insert(triangle_part_.end(), hull.triangles.size(), static_cast<int>(p));
  }
  double total = 0;
  for (std::size_t t = 0; t < surface_.triangles.size(); ++t) {
    const auto& tri = surface_.triangles[t];
    const Vec3 a = surface_.vertices[tri[0]], b = surface_.vertices[tri[1]],
               c = surface_.vertices[tri[2]];
    // A triangle whose centroid lies inside another part is (mostly) interior: give it no area.
    const bool outer = object.on_outer_surface((a + b + c) / 3.0, triangle_part_[t], 1e-6);
    total += outer ? 0.5 * (b - a).cross(c - a).norm() : 0.0;
    cumulative_area_.push_back(total);
  }
  if (!(total > 0)) fail("SurfaceSampler", "object '{}' has no outer surface", object.name);
}

void SurfaceSampler::sample(Rng& rng, Vec3& point, Vec3& normal) const {
  for (;;) {
    const double target = rng.uniform() * cumulative_area_.back();
    const auto it = std::upper_bound(cumulative_area_.begin(), cumulative_area_.end(), target);
    const std::size_t t = static_cast<std::size_t>(it - cumulative_area_.begin());
    const auto& tri = surface_.triangles[std::min(t, surface_.triangles.size() - 1)];
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Vec3 a = surface_.vertices[tri[0]];
    point = a + u * (surface_.vertices[tri[1]] - a) + v * (surface_.vertices[tri[2]] - a);
    // A triangle partly covered by a touching part: reject the covered samples.
    if (object_.on_outer_surface(point, triangle_part_[t], 1e-6)) {
      normal = objects::triangle_normal(surface_, static_cast<int>(t));
      return;
    }
  }
}

CandidateGenerator::CandidateGenerator(const objects::ObjectModel& object,
                                       const CandidateConfig& config)
    : object_(object), config_(config), surface_(object) {
  validate_config(config_);
}

Candidate CandidateGenerator::candidate(std::uint64_t seed, std::uint64_t object_index,
                                        std::uint64_t index) const {
  const std::uint64_t rolls = static_cast<std::uint64_t>(config_.rolls);
  const std::uint64_t group = index / rolls, roll = index % rolls;
  Rng kind_rng(seed, {object_index, group, kKindStream});
  const bool antipodal = kind_rng.uniform() < config_.antipodal_fraction;
  // Every candidate of a group re-draws the group's shared values from the same stream.
  Rng rng(seed, {object_index, group, kGroupStream});

  auto uniform_candidate = [&] {
    Eigen::AlignedBox3d box = object_.bounds();
    box.min().array() -= config_.uniform_margin_m;
    box.max().array() += config_.uniform_margin_m;
    Rng own(seed, {object_index, index, kUniformStream});
    const Vec3 center(own.uniform(box.min().x(), box.max().x()),
                      own.uniform(box.min().y(), box.max().y()),
                      own.uniform(box.min().z(), box.max().z()));
    Pose X_OG = Pose::Identity();
    X_OG.linear() = own.rotation().toRotationMatrix();
    X_OG.translation() = center - grasp_frame::kClosingRegionCenter.z() * X_OG.linear().col(2);
    return Candidate{X_OG, CandidateSource::kUniform};
  };
  if (!antipodal) return uniform_candidate();

  for (int attempt = 0; attempt < config_.max_attempts; ++attempt) {
    Vec3 p1, n1;
    surface_.sample(rng, p1, n1);
    const double roll_offset = rng.uniform(0.0, 2.0 * std::numbers::pi);
    std::vector<objects::RayHit> hits = objects::ray_hits(surface_.surface(), p1 - 1e-6 * n1, -n1);
    if (hits.empty()) continue;
    const Vec3 p2 = p1 - (hits.back().distance + 1e-6) * n1;  // the farthest hit
    const double width = (p2 - p1).norm();
    if (width > config_.max_width_m || width < 1e-4) continue;
    const Vec3 x_O = (p2 - p1) / width;
    const Vec3 z0 = any_perpendicular(x_O);
    const double angle = roll_offset + 2.0 * std::numbers::pi * static_cast<double>(roll) /
                                           static_cast<double>(rolls);
    const Vec3 z_O = Eigen::AngleAxisd(angle, x_O) * z0;
    return {grasp_at(0.5 * (p1 + p2), x_O, z_O), CandidateSource::kAntipodal};
  }
  // No antipodal pair within the hand's reach (a large object): fall back to uniform.
  return uniform_candidate();
}

}  // namespace graspflow::sim
