#include "graspflow/objects/surface_distance.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>

#include "graspflow/core/error.h"

namespace graspflow::objects {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<Kernel::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
using NearestSearch = CGAL::Orthogonal_k_neighbor_search<CGAL::Search_traits_3<Kernel>>;

Kernel::Point_3 point(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

struct SurfaceDistance::Tree {
  Triangles triangles;  // the tree points into these
  AabbTree tree;
};

SurfaceDistance::SurfaceDistance(const TriangleMesh& surface) : tree_(std::make_unique<Tree>()) {
  if (surface.empty()) fail("SurfaceDistance", "the surface has no triangles");
  tree_->triangles.reserve(surface.triangles.size());
  for (const auto& t : surface.triangles)
    tree_->triangles.emplace_back(point(surface.vertices[t[0]]), point(surface.vertices[t[1]]),
                                  point(surface.vertices[t[2]]));
  tree_->tree.insert(tree_->triangles.cbegin(), tree_->triangles.cend());
  tree_->tree.build();
  tree_->tree.accelerate_distance_queries();
}

SurfaceDistance::~SurfaceDistance() = default;

double SurfaceDistance::distance(const Vec3& p) const {
  return std::sqrt(tree_->tree.squared_distance(point(p)));
}

Vec3 SurfaceDistance::closest_point(const Vec3& p) const {
  const Kernel::Point_3 q = tree_->tree.closest_point(point(p));
  return {q.x(), q.y(), q.z()};
}

struct PointSetDistance::Tree {
  NearestSearch::Tree tree;
};

PointSetDistance::PointSetDistance(const std::vector<Vec3>& points)
    : tree_(std::make_unique<Tree>()) {
  if (points.empty()) fail("PointSetDistance", "no points");
  for (const Vec3& p : points) tree_->tree.insert(point(p));
  tree_->tree.build();
}

PointSetDistance::~PointSetDistance() = default;

double PointSetDistance::distance(const Vec3& p) const {
  const NearestSearch search(tree_->tree, point(p), 1);
  return std::sqrt(search.begin()->second);
}

std::vector<SurfaceSample> sample_surface(const TriangleMesh& mesh, std::size_t n, Rng& rng) {
  std::vector<double> cumulative;
  cumulative.reserve(mesh.triangles.size());
  double total = 0;
  for (const auto& t : mesh.triangles) {
    total += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                       .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]])
                       .norm();
    cumulative.push_back(total);
  }
  std::vector<SurfaceSample> out;
  if (!(total > 0)) return out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double at = rng.uniform() * total;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), at);
    const int t = int(
        std::min<std::ptrdiff_t>(it - cumulative.begin(), std::ptrdiff_t(cumulative.size()) - 1));
    // Uniform in the triangle: sqrt of one uniform for the distance from the first vertex.
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    const auto& tri = mesh.triangles[std::size_t(t)];
    const Vec3 p = (1 - r1) * mesh.vertices[tri[0]] + r1 * (1 - r2) * mesh.vertices[tri[1]] +
                   r1 * r2 * mesh.vertices[tri[2]];
    out.push_back({p, t});
  }
  return out;
}

}  // namespace graspflow::objects
