// Triangle meshes and the geometry computed from them: convex hulls (qhull), mass properties
// (exact for closed meshes, by the divergence theorem), point containment and ray casts.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/pose.h"

namespace graspflow::objects {

struct TriangleMesh {
  std::vector<Vec3> vertices;              // m
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside

  bool empty() const { return triangles.empty(); }
  Eigen::AlignedBox3d bounds() const;
  double area() const;
  // Appends `other`, re-indexing its triangles.
  void append(const TriangleMesh& other);
  // Number of edges not shared by exactly two triangles with opposite orientation (0: closed
  // and consistently oriented).
  std::size_t open_edge_count() const;
  // Applies X to every vertex.
  TriangleMesh transformed(const Pose& X) const;
};

// Convex hull of a point set, outward oriented. Throws Error if the points are degenerate
// (fewer than 4, or all on a plane).
TriangleMesh convex_hull(std::span<const Vec3> points);
// Why `mesh` is not a closed convex hull (outward, every vertex on or behind every face up to
// float rounding), or "" if it is one.
std::string convex_part_problem(const TriangleMesh& mesh);

struct MassProperties {
  double volume_m3 = 0;
  double mass_kg = 0;
  Vec3 com = Vec3::Zero();                // centre of mass in the mesh frame, m
  Mat3 inertia_about_com = Mat3::Zero();  // kg m^2, in the mesh frame axes
};

// Mass properties of a closed, outward-oriented mesh of uniform density (kg/m^3).
MassProperties mass_properties(const TriangleMesh& mesh, double density_kg_m3);
// Of several disjoint closed meshes taken as one rigid body.
MassProperties mass_properties(std::span<const TriangleMesh> parts, double density_kg_m3);

// True if p lies inside the closed mesh (ray parity, robust to hits on edges by retrying
// along other directions).
bool contains(const TriangleMesh& mesh, const Vec3& p);

struct RayHit {
  double distance;  // m along the unit direction
  int triangle;
};
// All intersections of the ray origin + t dir (t > 0) with the mesh, nearest first.
std::vector<RayHit> ray_hits(const TriangleMesh& mesh, const Vec3& origin, const Vec3& dir);

// Outward unit normal of triangle t.
Vec3 triangle_normal(const TriangleMesh& mesh, int t);

}  // namespace graspflow::objects
