// Distances from points to a triangle surface, through CGAL's AABB tree (its headers are heavy:
// they stay in surface_distance.cc), and area-weighted surface samples.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "graspflow/core/rng.h"
#include "graspflow/objects/mesh.h"

namespace graspflow::objects {

class SurfaceDistance {
 public:
  // Keeps its own copy of the triangles. Throws Error if the mesh has no triangles.
  explicit SurfaceDistance(const TriangleMesh& surface);
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;
  // Unsigned distance of p from the nearest point of the surface, m.
  double distance(const Vec3& p) const;
  // That nearest point.
  Vec3 closest_point(const Vec3& p) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

// Distances from points to the nearest of a fixed set of points (CGAL's k-d tree): the surface
// of a union known only by samples of it.
class PointSetDistance {
 public:
  // Throws Error if `points` is empty.
  explicit PointSetDistance(const std::vector<Vec3>& points);
  ~PointSetDistance();
  PointSetDistance(const PointSetDistance&) = delete;
  PointSetDistance& operator=(const PointSetDistance&) = delete;
  double distance(const Vec3& p) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

// n points uniformly distributed over the mesh's area (triangle by its area, then uniform in
// the triangle), each with the index of its triangle; the same Rng state gives the same points.
struct SurfaceSample {
  Vec3 point;
  int triangle;
};
std::vector<SurfaceSample> sample_surface(const TriangleMesh& mesh, std::size_t n, Rng& rng);

}  // namespace graspflow::objects
