#include "graspflow/objects/mesh.h"

#include <fmt/format.h>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <memory>

#include "graspflow/core/error.h"

namespace graspflow::objects {

Eigen::AlignedBox3d TriangleMesh::bounds() const {
  Eigen::AlignedBox3d box;
  for (const Vec3& v : vertices) box.extend(v);
  return box;
}

double TriangleMesh::area() const {
  double total = 0;
  for (const auto& t : triangles)
    total += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return total;
}

void TriangleMesh::append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles) triangles.push_back(t.array() + offset);
}

std::size_t TriangleMesh::open_edge_count() const {
  // A closed, consistently oriented mesh uses every directed edge once and its reverse once.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  std::size_t open = 0;
  for (const auto& [edge, count] : directed) {
    auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) ++open;
  }
  return open;
}

TriangleMesh TriangleMesh::transformed(const Pose& X) const {
  TriangleMesh out = *this;
  for (Vec3& v : out.vertices) v = X * v;
  return out;
}

Vec3 triangle_normal(const TriangleMesh& mesh, int t) {
  const auto& tri = mesh.triangles[static_cast<std::size_t>(t)];
  const Vec3 n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                     .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
  return n.normalized();
}

TriangleMesh convex_hull(std::span<const Vec3> points) {
  if (points.size() < 4) fail("convex_hull", "needs at least 4 points, got {}", points.size());
  std::vector<coordT> coords;
  coords.reserve(3 * points.size());
  for (const Vec3& p : points) {
    if (!p.allFinite()) fail("convex_hull", "point with NaN or infinite coordinates");
    coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  }
  std::unique_ptr<FILE, int (*)(FILE*)> devnull(std::fopen("/dev/null", "w"), &std::fclose);
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, devnull.get());
  char flags[] = "qhull Qt";  // triangulated facets
  const int status = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False,
                                  flags, nullptr, devnull.get());
  TriangleMesh hull;
  if (status == 0) {
    std::map<int, int> remap;
    auto index_of = [&](vertexT* vertex) {
      const int id = qh_pointid(qh, vertex->point);
      auto [it, inserted] = remap.emplace(id, static_cast<int>(hull.vertices.size()));
      if (inserted) hull.vertices.push_back(points[static_cast<std::size_t>(id)]);
      return it->second;
    };
    facetT* facet;
    FORALLfacets {
      std::array<int, 3> tri{};
      int k = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) tri[static_cast<std::size_t>(k)] = index_of(vertex);
        ++k;
      }
      if (k != 3) continue;
      Eigen::Vector3i t(tri[0], tri[1], tri[2]);
      const Vec3 n = (hull.vertices[t[1]] - hull.vertices[t[0]])
                         .cross(hull.vertices[t[2]] - hull.vertices[t[0]]);
      const Vec3 facet_normal(facet->normal[0], facet->normal[1], facet->normal[2]);
      if (n.dot(facet_normal) < 0) std::swap(t[1], t[2]);
      hull.triangles.push_back(t);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (status != 0 || hull.triangles.size() < 4)
    fail("convex_hull", "points are degenerate (coplanar or coincident), qhull status {}", status);
  return hull;
}

MassProperties mass_properties(const TriangleMesh& mesh, double density_kg_m3) {
  // Polyhedral mass properties by the divergence theorem (Eberly, "Polyhedral Mass Properties
  // (Revisited)"): integrals of 1, x, y, z, x^2, y^2, z^2, xy, yz, zx over the volume.
  std::array<double, 10> integral{};
  auto subexpressions = [](double w0, double w1, double w2, double& f1, double& f2, double& f3,
                           double& g0, double& g1, double& g2) {
    const double temp0 = w0 + w1;
    f1 = temp0 + w2;
    const double temp1 = w0 * w0;
    const double temp2 = temp1 + w1 * temp0;
    f2 = temp2 + w2 * f1;
    f3 = w0 * temp1 + w1 * temp2 + w2 * f2;
    g0 = f2 + w0 * (f1 + w0);
    g1 = f2 + w1 * (f1 + w1);
    g2 = f2 + w2 * (f1 + w2);
  };
  for (const auto& t : mesh.triangles) {
    const Vec3& p0 = mesh.vertices[t[0]];
    const Vec3& p1 = mesh.vertices[t[1]];
    const Vec3& p2 = mesh.vertices[t[2]];
    const Vec3 d = (p1 - p0).cross(p2 - p0);
    double f1x, f2x, f3x, g0x, g1x, g2x, f1y, f2y, f3y, g0y, g1y, g2y, f1z, f2z, f3z, g0z, g1z, g2z;
    subexpressions(p0.x(), p1.x(), p2.x(), f1x, f2x, f3x, g0x, g1x, g2x);
    subexpressions(p0.y(), p1.y(), p2.y(), f1y, f2y, f3y, g0y, g1y, g2y);
    subexpressions(p0.z(), p1.z(), p2.z(), f1z, f2z, f3z, g0z, g1z, g2z);
    integral[0] += d.x() * f1x;
    integral[1] += d.x() * f2x;
    integral[2] += d.y() * f2y;
    integral[3] += d.z() * f2z;
    integral[4] += d.x() * f3x;
    integral[5] += d.y() * f3y;
    integral[6] += d.z() * f3z;
    integral[7] += d.x() * (p0.y() * g0x + p1.y() * g1x + p2.y() * g2x);
    integral[8] += d.y() * (p0.z() * g0y + p1.z() * g1y + p2.z() * g2y);
    integral[9] += d.z() * (p0.x() * g0z + p1.x() * g1z + p2.x() * g2z);
  }
  constexpr std::array<double, 10> kScale{1.0 / 6,  1.0 / 24, 1.0 / 24,  1.0 / 24,  1.0 / 60,
                                          1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (std::size_t i = 0; i < integral.size(); ++i) integral[i] *= kScale[i];

  MassProperties props;
  props.volume_m3 = integral[0];
  if (!(props.volume_m3 > 0)) return props;  // callers check the volume
  props.mass_kg = density_kg_m3 * props.volume_m3;
  props.com = Vec3(integral[1], integral[2], integral[3]) / props.volume_m3;
  const Vec3& c = props.com;
  const double m = props.mass_kg, rho = density_kg_m3;
  Mat3& I = props.inertia_about_com;
  I(0, 0) = rho * (integral[5] + integral[6]) - m * (c.y() * c.y() + c.z() * c.z());
  I(1, 1) = rho * (integral[4] + integral[6]) - m * (c.z() * c.z() + c.x() * c.x());
  I(2, 2) = rho * (integral[4] + integral[5]) - m * (c.x() * c.x() + c.y() * c.y());
  I(0, 1) = I(1, 0) = -(rho * integral[7] - m * c.x() * c.y());
  I(1, 2) = I(2, 1) = -(rho * integral[8] - m * c.y() * c.z());
  I(0, 2) = I(2, 0) = -(rho * integral[9] - m * c.z() * c.x());
  return props;
}

MassProperties mass_properties(std::span<const TriangleMesh> parts, double density_kg_m3) {
  MassProperties total;
  std::vector<MassProperties> each;
  for (const auto& part : parts) {
    each.push_back(mass_properties(part, density_kg_m3));
    total.volume_m3 += each.back().volume_m3;
    total.mass_kg += each.back().mass_kg;
    total.com += each.back().mass_kg * each.back().com;
  }
  if (total.mass_kg <= 0) return total;
  total.com /= total.mass_kg;
  for (const auto& p : each) {
    // Parallel-axis theorem moves each part's inertia to the common centre of mass.
    const Vec3 r = p.com - total.com;
    total.inertia_about_com +=
        p.inertia_about_com + p.mass_kg * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
  }
  return total;
}

std::vector<RayHit> ray_hits(const TriangleMesh& mesh, const Vec3& origin, const Vec3& dir) {
  // Moller-Trumbore against every triangle: meshes here have at most a few thousand.
  std::vector<RayHit> hits;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    const Vec3 e1 = mesh.vertices[t[1]] - mesh.vertices[t[0]];
    const Vec3 e2 = mesh.vertices[t[2]] - mesh.vertices[t[0]];
    const Vec3 p = dir.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-18) continue;
    const double inv = 1.0 / det;
    const Vec3 s = origin - mesh.vertices[t[0]];
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3 q = s.cross(e1);
    const double v = dir.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double distance = e2.dot(q) * inv;
    if (distance > 1e-12) hits.push_back({distance, static_cast<int>(i)});
  }
  std::sort(hits.begin(), hits.end(),
            [](const RayHit& a, const RayHit& b) { return a.distance < b.distance; });
  return hits;
}

bool contains(const TriangleMesh& mesh, const Vec3& p) {
  // Parity along three fixed, generic directions, by majority: a ray grazing an edge or vertex
  // miscounts on one direction at most.
  static const std::array<Vec3, 3> kDirections{Vec3(0.5773, 0.5774, 0.5774).normalized(),
                                               Vec3(-0.2673, 0.5345, -0.8018).normalized(),
                                               Vec3(0.8729, -0.2182, 0.4364).normalized()};
  int inside_votes = 0;
  for (const Vec3& d : kDirections) inside_votes += ray_hits(mesh, p, d).size() % 2;
  return inside_votes >= 2;
}

std::string convex_part_problem(const TriangleMesh& mesh) {
  if (mesh.vertices.size() < 4 || mesh.triangles.size() < 4)
    return fmt::format("{} vertices and {} triangles do not bound a solid", mesh.vertices.size(),
                       mesh.triangles.size());
  if (const std::size_t open = mesh.open_edge_count(); open > 0)
    return fmt::format("not closed ({} edges not shared by exactly two triangles)", open);
  if (!(mass_properties(mesh, 1.0).volume_m3 > 0)) return "encloses no volume (or inside out)";
  // Every vertex on or behind every face's plane, up to rounding (qhull merges facets that are
  // coplanar within its precision, ~1e-15 relative; vertices are floats).
  const double tolerance = 1e-7 * mesh.bounds().sizes().maxCoeff();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3 n = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                       .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
    if (n.norm() == 0) continue;  // a zero-area sliver of a triangulated facet
    const Vec3 unit = n.normalized();
    for (const Vec3& v : mesh.vertices)
      if (unit.dot(v - mesh.vertices[tri[0]]) > tolerance)
        return fmt::format("not convex (a vertex lies {:.3g} m outside face {})",
                           unit.dot(v - mesh.vertices[tri[0]]), t);
  }
  return "";
}

}  // namespace graspflow::objects
