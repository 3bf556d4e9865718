// repair_mesh and wrap_mesh (mesh_import.h) on CGAL's Polygon Mesh Processing and alpha wrap.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/surface_distance.h"

namespace graspflow::objects {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Surface = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

// The surface's triangles (every face of these surfaces is one), vertices renumbered densely.
TriangleMesh to_triangle_mesh(const Surface& surface) {
  TriangleMesh out;
  std::vector<int> index(surface.number_of_vertices() + surface.number_of_removed_vertices(), -1);
  for (const auto v : surface.vertices()) {
    const Point& p = surface.point(v);
    index[v.idx()] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (const auto f : surface.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) {
      if (k == 3) fail("to_triangle_mesh", "face {} is not a triangle", f.idx());
      t[k++] = index[v.idx()];
    }
    out.triangles.push_back(t);
  }
  return out;
}

struct OneWay {
  double max = 0, mean = 0, beyond = 0;  // beyond: share of the samples farther than `limit`
};

// Points on the filling of a repair's holes, for its distance from the given surface.
constexpr std::size_t kFillingSamples = 2000;

// `mesh` without its zero-area triangles (a soup has them; they add no surface).
TriangleMesh without_degenerate(const TriangleMesh& mesh) {
  TriangleMesh out{mesh.vertices, {}};
  for (const auto& t : mesh.triangles)
    if ((mesh.vertices[t[1]] - mesh.vertices[t[0]])
            .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]])
            .squaredNorm() > 0)
      out.triangles.push_back(t);
  return out;
}

// Distances of `samples` area-weighted points of `from` from the surface `to`.
OneWay one_way(const TriangleMesh& from, const TriangleMesh& to, std::size_t samples, Rng rng,
               double limit) {
  const SurfaceDistance distance(without_degenerate(to));
  OneWay out;
  const std::vector<SurfaceSample> points = sample_surface(from, samples, rng);
  for (const SurfaceSample& s : points) {
    const double d = distance.distance(s.point);
    out.max = std::max(out.max, d);
    out.mean += d;
    out.beyond += d > limit;
  }
  if (!points.empty()) out.mean /= double(points.size()), out.beyond /= double(points.size());
  return out;
}

// The mesh as CGAL's polygon soup (points, index triples).
std::pair<std::vector<Point>, std::vector<std::array<std::size_t, 3>>> polygon_soup(
    const TriangleMesh& mesh) {
  std::vector<Point> points;
  for (const Vec3& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> faces;
  for (const auto& t : mesh.triangles)
    faces.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                     static_cast<std::size_t>(t[2])});
  return {std::move(points), std::move(faces)};
}

}  // namespace

std::string WrapReport::summary() const {
  if (!wrapped) return "not wrapped";
  return fmt::format(
      "wrapped (alpha {:.2f} mm, offset {:.2f} mm): {} triangles from {}; wrap to input max "
      "{:.3f} mm, input to wrap max {:.3f} mm ({:.1f} % of the input's area buried), volume "
      "{:.4g} m^3{}",
      1e3 * alpha_m, 1e3 * offset_m, wrap_triangles, input_triangles, 1e3 * wrap_to_input_max_m,
      1e3 * input_to_wrap_max_m, 100 * buried_area_fraction, wrap_volume_m3,
      std::isfinite(volume_change) ? fmt::format(" ({:+.1f} %)", 100 * volume_change) : "");
}

WrapReport wrap_mesh(TriangleMesh& mesh, const WrapOptions& options, std::size_t samples,
                     std::uint64_t seed) {
  const auto start = std::chrono::steady_clock::now();
  WrapReport report;
  report.alpha_m = options.alpha_m;
  report.offset_m = options.offset_m;
  report.input_triangles = mesh.triangles.size();
  report.samples = samples;
  if (mesh.empty()) fail("wrap_mesh", "the mesh has no triangles");
  auto [points, faces] = polygon_soup(mesh);
  Surface surface;
  CGAL::alpha_wrap_3(points, faces, options.alpha_m, options.offset_m, surface);
  if (surface.is_empty() || !CGAL::is_closed(surface))
    fail("wrap_mesh", "the alpha wrap (alpha {} m, offset {} m) came out {}", options.alpha_m,
         options.offset_m, surface.is_empty() ? "empty" : "open");
  // The wrap is outward already; orienting keeps that true should CGAL's convention change.
  PMP::orient_to_bound_a_volume(surface);
  TriangleMesh wrap = to_triangle_mesh(surface);
  report.wrap_triangles = wrap.triangles.size();

  // The wrap contains the input: an input point deeper than offset + alpha inside it is one no
  // alpha ball reached (an interior face, a closed-over cavity).
  const double bound = options.offset_m + options.alpha_m;
  const OneWay out = one_way(wrap, mesh, samples, Rng(seed, {1}), bound);
  const OneWay in = one_way(mesh, wrap, samples, Rng(seed, {2}), bound);
  report.wrap_to_input_max_m = out.max;
  report.wrap_to_input_mean_m = out.mean;
  report.input_to_wrap_max_m = in.max;
  report.input_to_wrap_mean_m = in.mean;
  report.buried_area_fraction = in.beyond;
  report.input_volume_m3 = mesh.open_edge_count() == 0
                               ? std::abs(mass_properties(mesh, 1.0).volume_m3)
                               : std::numeric_limits<double>::quiet_NaN();
  report.wrap_volume_m3 = mass_properties(wrap, 1.0).volume_m3;
  report.volume_change =
      report.input_volume_m3 > 0
          ? (report.wrap_volume_m3 - report.input_volume_m3) / report.input_volume_m3
          : std::numeric_limits<double>::quiet_NaN();
  report.wrapped = true;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  mesh = std::move(wrap);
  return report;
}

std::string MeshRepairReport::summary() const {
  if (!attempted) return "not needed";
  std::vector<std::string> steps;
  if (removed_faces) steps.push_back(fmt::format("removed {} faces", removed_faces));
  if (stitched_edges) steps.push_back(fmt::format("stitched {} edges", stitched_edges));
  if (filled_holes)
    steps.push_back(fmt::format(
        "filled {} hole(s) ({} triangles, {:.1f} % of the area, up to {:.1f} mm from the given "
        "surface)",
        filled_holes, added_triangles, 100 * filled_area_fraction, 1e3 * filled_max_distance_m));
  if (steps.empty()) steps.push_back("nothing it could change");
  return fmt::format("{}; {}", fmt::join(steps, ", "),
                     closed            ? "closed"
                     : refused.empty() ? "still open"
                                       : refused);
}

MeshRepairReport repair_mesh(TriangleMesh& mesh, const MeshRepairOptions& options) {
  MeshRepairReport report;
  report.attempted = true;
  auto [points, faces] = polygon_soup(mesh);
  const std::size_t faces_before = faces.size();
  PMP::repair_polygon_soup(points, faces);
  report.removed_faces = faces_before - faces.size();
  // Duplicates the vertices where the soup is not a manifold, so that it can be oriented.
  PMP::orient_polygon_soup(points, faces);
  Surface surface;
  PMP::polygon_soup_to_polygon_mesh(points, faces, surface);
  report.stitched_edges = PMP::stitch_borders(surface);

  std::vector<Surface::Halfedge_index> holes;
  PMP::extract_boundary_cycles(surface, std::back_inserter(holes));
  const double area_before = PMP::area(surface);
  TriangleMesh filling;  // the added triangles
  for (const auto h : holes) {
    std::vector<Surface::Face_index> added;
    PMP::triangulate_hole(surface, h, std::back_inserter(added));
    ++report.filled_holes;
    report.added_triangles += added.size();
    for (const auto f : added) {
      for (const auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) {
        const Point& p = surface.point(v);
        filling.vertices.emplace_back(p.x(), p.y(), p.z());
      }
      const int n = static_cast<int>(filling.vertices.size());
      filling.triangles.emplace_back(n - 3, n - 2, n - 1);
    }
  }
  // How far the filling strays from the given surface: a missing triangle's patch stays near
  // its rim, the base of an open cone lies a cone's radius away from anything the file gave.
  if (!filling.empty() && !mesh.empty())
    report.filled_max_distance_m = one_way(filling, mesh, kFillingSamples, Rng(0, {3}), 0).max;
  const double area_after = PMP::area(surface);
  report.filled_area_fraction = area_after > 0 ? (area_after - area_before) / area_after : 0;
  if (!CGAL::is_closed(surface)) return report;
  if (report.filled_area_fraction > options.max_filled_area_fraction) {
    report.refused = fmt::format("refused: the filling is over the limit of {:.0f} % of the area",
                                 100 * options.max_filled_area_fraction);
    return report;
  }
  PMP::orient_to_bound_a_volume(surface);

  TriangleMesh repaired = to_triangle_mesh(surface);
  report.closed = repaired.open_edge_count() == 0;
  if (report.closed) mesh = std::move(repaired);
  return report;
}

}  // namespace graspflow::objects
