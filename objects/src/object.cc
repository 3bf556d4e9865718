#include "graspflow/objects/object.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstring>

#include "graspflow/core/hash.h"

namespace graspflow::objects {
namespace {

// Signed distance of p to the hull's supporting planes: > 0 outside, < 0 inside (a lower bound
// on the true distance for points outside, exact for points inside).
double plane_distance(const TriangleMesh& hull, const Vec3& p) {
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < hull.triangles.size(); ++t) {
    const Vec3 n = triangle_normal(hull, static_cast<int>(t));
    worst = std::max(worst, n.dot(p - hull.vertices[hull.triangles[t][0]]));
  }
  return worst;
}

}  // namespace

TriangleMesh ObjectModel::surface() const {
  TriangleMesh mesh;
  for (const auto& part : parts) mesh.append(part.hull);
  return mesh;
}

bool ObjectModel::inside(const Vec3& p, double margin_m) const {
  return std::any_of(parts.begin(), parts.end(), [&](const ConvexPart& part) {
    return plane_distance(part.hull, p) < -margin_m;
  });
}

bool ObjectModel::on_outer_surface(const Vec3& p, int part, double tolerance_m) const {
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (static_cast<int>(i) == part) continue;
    if (plane_distance(parts[i].hull, p) < tolerance_m) return false;
  }
  return true;
}

std::optional<Vec3> ObjectModel::part_centroid(const std::string& label) const {
  double volume = 0;
  Vec3 moment = Vec3::Zero();
  for (const auto& part : parts) {
    if (part.label != label) continue;
    const MassProperties props = mass_properties(part.hull, 1.0);
    volume += props.volume_m3;
    moment += props.volume_m3 * props.com;
  }
  if (volume <= 0) return std::nullopt;
  return moment / volume;
}

std::vector<std::string> ObjectModel::part_labels() const {
  std::vector<std::string> labels;
  for (const auto& part : parts)
    if (std::find(labels.begin(), labels.end(), part.label) == labels.end())
      labels.push_back(part.label);
  return labels;
}

Eigen::AlignedBox3d ObjectModel::bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& part : parts) box.extend(part.hull.bounds());
  return box;
}

std::string ObjectModel::geometry_hash() const {
  // FNV-1a over each part's hull vertices, sorted: the vertex set of a convex hull is unique,
  // while its triangulation (of coplanar faces) depends on the order qhull saw the points in.
  Fnv1a hash;
  for (const auto& part : parts) {
    std::vector<std::array<double, 3>> vertices;
    for (const Vec3& v : part.hull.vertices) vertices.push_back({v.x(), v.y(), v.z()});
    std::sort(vertices.begin(), vertices.end());
    hash.mix(vertices.data(), vertices.size() * sizeof(vertices[0]));
    hash.mix_value(vertices.size());
  }
  return hash.hex();
}

void ObjectModel::update_mass() {
  std::vector<TriangleMesh> hulls;
  hulls.reserve(parts.size());
  for (const auto& part : parts) hulls.push_back(part.hull);
  mass = mass_properties(hulls, density_kg_m3);
  mass_from_mesh = false;
}

}  // namespace graspflow::objects
