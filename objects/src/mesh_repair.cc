// repair_mesh (mesh_import.h) on CGAL's Polygon Mesh Processing.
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
#include <fmt/format.h>

#include <array>
#include <vector>

#include "graspflow/objects/mesh_import.h"

namespace graspflow::objects {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Surface = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

}  // namespace

std::string MeshRepairReport::summary() const {
  if (!attempted) return "not needed";
  std::vector<std::string> steps;
  if (removed_faces) steps.push_back(fmt::format("removed {} faces", removed_faces));
  if (stitched_edges) steps.push_back(fmt::format("stitched {} edges", stitched_edges));
  if (filled_holes)
    steps.push_back(fmt::format("filled {} hole(s) ({} triangles, {:.1f} % of the area)",
                                filled_holes, added_triangles, 100 * filled_area_fraction));
  if (steps.empty()) steps.push_back("nothing it could change");
  return fmt::format("{}; {}", fmt::join(steps, ", "),
                     closed            ? "closed"
                     : refused.empty() ? "still open"
                                       : refused);
}

MeshRepairReport repair_mesh(TriangleMesh& mesh, const MeshRepairOptions& options) {
  MeshRepairReport report;
  report.attempted = true;
  std::vector<Point> points;
  for (const Vec3& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> faces;
  for (const auto& t : mesh.triangles)
    faces.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                     static_cast<std::size_t>(t[2])});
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
  for (const auto h : holes) {
    std::vector<Surface::Face_index> added;
    PMP::triangulate_hole(surface, h, std::back_inserter(added));
    ++report.filled_holes;
    report.added_triangles += added.size();
  }
  const double area_after = PMP::area(surface);
  report.filled_area_fraction = area_after > 0 ? (area_after - area_before) / area_after : 0;
  if (!CGAL::is_closed(surface)) return report;
  if (report.filled_area_fraction > options.max_filled_area_fraction) {
    report.refused = fmt::format("refused: the filling is over the limit of {:.0f} % of the area",
                                 100 * options.max_filled_area_fraction);
    return report;
  }
  PMP::orient_to_bound_a_volume(surface);

  TriangleMesh repaired;
  std::vector<int> index(surface.number_of_vertices() + surface.number_of_removed_vertices(), -1);
  for (const auto v : surface.vertices()) {
    const Point& p = surface.point(v);
    index[v.idx()] = static_cast<int>(repaired.vertices.size());
    repaired.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (const auto f : surface.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) {
      if (k == 3) return report;  // not a triangle: cannot happen after triangulate_hole
      t[k++] = index[v.idx()];
    }
    repaired.triangles.push_back(t);
  }
  report.closed = repaired.open_edge_count() == 0;
  if (report.closed) mesh = std::move(repaired);
  return report;
}

}  // namespace graspflow::objects
