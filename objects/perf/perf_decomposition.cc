// graspflow-perf-decomposition: our convex decomposition (decompose_convex, a 64-part cap)
// against CGAL's exact one (CGAL::convex_decomposition_3 of a Nef polyhedron, no cap) on the same
// closed meshes: part count, volume error, parts to mesh (surface_deviation), mesh to parts and
// thin parts (check_decomposition), and wall time. Not a test; docs/mesh-import.md keeps its
// table ("Against CGAL's convex decomposition").
//
//   graspflow-perf-decomposition [--assimp-models DIR] [--timeout S] [--only NAME] [--thin]
//
// Meshes: an L-shaped block, a cube with a square through-hole (both exact Nef booleans of boxes,
// triangulated), a 3 mm cup (revolved, 48 sides) and assimp-testmodels' Wuson at scale 0.03
// (closed by repair_mesh as the import does), and Wuson alpha-wrapped (--repair wrap's defaults:
// the closed Wuson self-intersects, outside a Nef polyhedron's domain). CGAL's run is a child
// process killed after
// --timeout seconds (default 600). --thin lists our parts under 3 mm.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/convert_nef_polyhedron_to_polygon_mesh.h>
#include <CGAL/convex_decomposition_3.h>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "graspflow/core/child_process.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/primitives.h"

using namespace graspflow;
using namespace graspflow::objects;
using Clock = std::chrono::steady_clock;

namespace {

using Exact = CGAL::Exact_predicates_exact_constructions_kernel;
using Polyhedron = CGAL::Polyhedron_3<Exact>;
using Nef = CGAL::Nef_polyhedron_3<Exact>;
using Surface = CGAL::Surface_mesh<Exact::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Nef box(const Vec3& lo, const Vec3& hi) {
  std::vector<Exact::Point_3> points;
  for (int i = 0; i < 8; ++i)
    points.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  // The 6 faces, each counter-clockwise seen from outside.
  const std::vector<std::vector<std::size_t>> faces{{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                                    {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  Polyhedron p;
  PMP::polygon_soup_to_polygon_mesh(points, faces, p);
  return Nef(p);
}

// A Nef solid's boundary as a triangle mesh (outward).
TriangleMesh to_triangles(const Nef& nef) {
  Surface s;
  CGAL::convert_nef_polyhedron_to_polygon_mesh(nef, s, true);
  TriangleMesh out;
  for (const auto v : s.vertices()) {
    const auto& p = s.point(v);
    out.vertices.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                              CGAL::to_double(p.z()));
  }
  for (const auto f : s.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(s.halfedge(f), s)) t[k++] = int(v.idx());
    out.triangles.push_back(t);
  }
  return out;
}

// Wuson as the import closes it: read at scale 0.03 (vertices rounded to float), welded, holes
// filled by repair_mesh, oriented outward.
TriangleMesh wuson(const std::filesystem::path& models) {
  TriangleMesh mesh;
  for (const NamedMesh& m : read_mesh_file(models / "OBJ/WusonOBJ.obj", 0.03)) mesh.append(m.mesh);
  std::map<std::array<double, 3>, int> index;  // weld the groups' shared vertices
  std::vector<int> remap;
  TriangleMesh welded;
  for (const Vec3& v : mesh.vertices) {
    auto [it, inserted] =
        index.emplace(std::array{v.x(), v.y(), v.z()}, int(welded.vertices.size()));
    if (inserted) welded.vertices.push_back(v);
    remap.push_back(it->second);
  }
  for (const auto& t : mesh.triangles)
    welded.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  const MeshRepairReport repair = repair_mesh(welded, MeshRepairOptions{});
  if (!repair.closed) fail("wuson", "not closed by the repair: {}", repair.summary());
  if (mass_properties(welded, 1).volume_m3 < 0)
    for (auto& t : welded.triangles) std::swap(t[1], t[2]);
  return welded;
}

struct Figures {
  std::size_t parts = 0, flat = 0;  // flat: CGAL pieces with no volume in double
  double volume_error = 0, parts_to_mesh = 0, mesh_to_parts = 0, mesh_to_parts_mean = 0;
  double thinnest = 0;
  std::size_t thin = 0, max_hull_vertices = 0;
  double seconds = 0;
};

void measure(const std::vector<TriangleMesh>& parts, const TriangleMesh& mesh, Figures& f) {
  const double volume = mass_properties(mesh, 1).volume_m3;
  double parts_volume = 0;
  for (const auto& p : parts) {
    parts_volume += mass_properties(p, 1).volume_m3;
    f.max_hull_vertices = std::max(f.max_hull_vertices, p.vertices.size());
  }
  f.parts = parts.size();
  f.volume_error = (parts_volume - volume) / volume;
  f.parts_to_mesh = surface_deviation(parts, mesh, 20000).max_m;
  const DecompositionCheck check = check_decomposition(parts, mesh, 20000);
  f.mesh_to_parts = check.mesh_to_parts_max_m;
  f.mesh_to_parts_mean = check.mesh_to_parts_mean_m;
  f.thinnest = check.thinnest_part_m;
  f.thin = check.thin_parts;
}

// CGAL's decomposition: the mesh as an exact Nef polyhedron, decomposed, each marked volume's
// shell a convex part (its vertices rounded to double and hulled).
std::vector<TriangleMesh> cgal_parts(const TriangleMesh& mesh, std::size_t& flat) {
  std::vector<Exact::Point_3> points;
  for (const Vec3& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::vector<std::size_t>> faces;
  for (const auto& t : mesh.triangles)
    faces.push_back({std::size_t(t[0]), std::size_t(t[1]), std::size_t(t[2])});
  Polyhedron p;
  PMP::polygon_soup_to_polygon_mesh(points, faces, p);
  Nef nef(p);
  CGAL::convex_decomposition_3(nef);
  std::vector<TriangleMesh> parts;
  for (auto c = ++nef.volumes_begin(); c != nef.volumes_end(); ++c) {
    if (!c->mark()) continue;
    Polyhedron part;
    nef.convert_inner_shell_to_polyhedron(c->shells_begin(), part);
    std::vector<Vec3> vs;
    for (auto v = part.vertices_begin(); v != part.vertices_end(); ++v)
      vs.emplace_back(CGAL::to_double(v->point().x()), CGAL::to_double(v->point().y()),
                      CGAL::to_double(v->point().z()));
    try {
      parts.push_back(convex_hull(vs));
    } catch (const Error&) {
      ++flat;
    }
  }
  return parts;
}

std::string row(const std::string& mesh, const std::string& method, const Figures& f) {
  return fmt::format(
      "| {} | {} | {}{} | {:+.1f} % | {:.2f} | {:.2f} ({:.2f}) | {} ({:.3f}) | {} | {:.2f} |", mesh,
      method, f.parts, f.flat ? fmt::format(" (+{} flat)", f.flat) : "", 100 * f.volume_error,
      1e3 * f.parts_to_mesh, 1e3 * f.mesh_to_parts, 1e3 * f.mesh_to_parts_mean, f.thin,
      1e3 * f.thinnest, f.max_hull_vertices, f.seconds);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path models = "/usr/share/assimp/models";
  double timeout_s = 600;
  std::string only;
  bool thin = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--thin") {
      thin = true;
    } else if (i + 1 < argc && a == "--assimp-models") {
      models = argv[++i];
    } else if (i + 1 < argc && a == "--timeout") {
      timeout_s = std::stod(argv[++i]);
    } else if (i + 1 < argc && a == "--only") {
      only = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: graspflow-perf-decomposition [--assimp-models DIR] [--timeout S] "
                   "[--only NAME] [--thin]\n");
      return 2;
    }
  }
  try {
    std::vector<std::pair<std::string, TriangleMesh>> meshes;
    if (only.empty() || only == "L") {
      // 6 x 6 x 2 cm, arms 2 cm wide.
      meshes.emplace_back("L", to_triangles(box({0, 0, 0}, {0.06, 0.02, 0.02}) +
                                            box({0, 0, 0}, {0.02, 0.06, 0.02})));
    }
    if (only.empty() || only == "holed_cube") {
      // A 5 cm cube, a 2 cm square hole through it along z.
      meshes.emplace_back("holed_cube",
                          to_triangles(box({0, 0, 0}, {0.05, 0.05, 0.05}) -
                                       box({0.015, 0.015, -0.01}, {0.035, 0.035, 0.06})));
    }
    if (only.empty() || only == "cup")
      meshes.emplace_back("cup", revolved_cup_mesh(0.038, 0.08, 0.003, 0.003, 48));
    if (only.empty() || only == "wuson") meshes.emplace_back("wuson", wuson(models));
    if (only.empty() || only == "wuson_wrapped") {
      // Wuson's alpha wrap (--repair wrap's defaults): free of self-intersections, Nef's domain.
      TriangleMesh wrapped = wuson(models);
      wrap_mesh(wrapped, WrapOptions{}, 2000);
      meshes.emplace_back("wuson_wrapped", std::move(wrapped));
    }

    std::printf(
        "| mesh (triangles) | method | parts | volume error | parts to mesh, mm | mesh to "
        "parts max (mean), mm | thin parts (thinnest, mm) | hull vertices max | s |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const auto& [name, mesh] : meshes) {
      const std::string label = fmt::format("{} ({})", name, mesh.triangles.size());
      Figures ours;
      const auto t0 = Clock::now();
      const std::vector<TriangleMesh> parts = decompose_convex(mesh, DecompositionOptions{});
      ours.seconds = seconds_since(t0);
      measure(parts, mesh, ours);
      std::printf("%s\n", row(label, "decompose_convex", ours).c_str());
      if (thin)
        for (std::size_t i = 0; i < parts.size(); ++i)
          if (const double w = convex_width(parts[i]); w < kThinnestHeldWallM) {
            const auto b = parts[i].bounds();
            std::printf(
                "  part %zu: width %.6f mm, volume %.3g m^3, %zu vertices, box %s - %s\n", i,
                1e3 * w, mass_properties(parts[i], 1).volume_m3, parts[i].vertices.size(),
                fmt::format("{:.6f} {:.6f} {:.6f}", b.min().x(), b.min().y(), b.min().z()).c_str(),
                fmt::format("{:.6f} {:.6f} {:.6f}", b.max().x(), b.max().y(), b.max().z()).c_str());
          }
      std::fflush(stdout);
      // CGAL in a child (Nef's cost may be prohibitive): the row comes back through a file.
      Surface check;
      {
        std::vector<Exact::Point_3> points;
        for (const Vec3& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
        std::vector<std::vector<std::size_t>> faces;
        for (const auto& t : mesh.triangles)
          faces.push_back({std::size_t(t[0]), std::size_t(t[1]), std::size_t(t[2])});
        PMP::polygon_soup_to_polygon_mesh(points, faces, check);
      }
      const bool self_intersecting = PMP::does_self_intersect(check);
      const std::filesystem::path out =
          std::filesystem::temp_directory_path() / fmt::format("perf-decomposition-{}.txt", name);
      run_in_child_processes(
          1, 1, timeout_s, 0,
          [&](std::size_t) {
            Figures f;
            const auto c0 = Clock::now();
            try {
              const std::vector<TriangleMesh> cparts = cgal_parts(mesh, f.flat);
              f.seconds = seconds_since(c0);
              measure(cparts, mesh, f);
              std::ofstream(out) << row(label, "CGAL convex_decomposition_3", f);
            } catch (const std::exception& e) {
              std::ofstream(out) << fmt::format(
                  "| {} | CGAL convex_decomposition_3 | failed after "
                  "{:.1f} s: {} |",
                  label, seconds_since(c0), e.what());
            }
            return 0;
          },
          [&](std::size_t, const ChildOutcome& outcome) {
            std::string line;
            if (outcome.ok()) {
              std::ifstream in(out);
              std::getline(in, line);
            } else {
              line = fmt::format("| {} | CGAL convex_decomposition_3 | {} after {:.0f} s |", label,
                                 describe(outcome, timeout_s), outcome.seconds);
            }
            std::printf("%s%s\n", line.c_str(),
                        self_intersecting ? " (input self-intersects: outside Nef's domain)" : "");
            std::fflush(stdout);
          });
      std::filesystem::remove(out);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspflow-perf-decomposition: %s\n", e.what());
    return 1;
  }
  return 0;
}
