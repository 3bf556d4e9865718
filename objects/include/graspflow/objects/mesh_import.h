// Mesh files through assimp (OBJ, STL, PLY, glTF/GLB, DAE, ...) and the approximate convex
// decomposition of a non-convex closed mesh into parts MuJoCo can collide.
//
// Import rules: a file with several meshes, each a closed convex solid (within
// `convex_tolerance`), is taken as a convex decomposition (each mesh one part). Otherwise the
// meshes are welded into one (ShapeNet's OBJ files group one surface by material). A single mesh
// must be closed (or repaired); if it is not convex (its hull exceeds its volume by more than
// `convex_tolerance`) it is decomposed. Mass properties come from the mesh
// (a single mesh) or from the parts (a decomposition given in the file). Vertices are rounded to
// float, as the OBJ files of the object set store them. Imported objects keep the file's frame
// (scaled): grasps stored against it stay valid.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/enum_names.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/object.h"

namespace graspflow::objects {

// Why a mesh could not be imported: the `failure` of import_report.json (graspflow objects
// --meshes), and the kind of every error import_mesh throws.
enum class MeshFailure {
  kUnreadable,        // missing, not a file, or a format or content assimp cannot parse
  kEmpty,             // no triangles (points or lines only, or nothing at all)
  kDegenerate,        // NaN or infinite vertices, zero volume, a flat part
  kNotClosed,         // open or non-manifold, and the repair could not close it
  kTooManyParts,      // more convex parts (meshes of a given decomposition) than allowed
  kTooLarge,          // larger than max_size_m after scaling (or the file over max_file_mb)
  kTooSmall,          // smaller than min_size_m after scaling
  kTooManyTriangles,  // over max_triangles
};
// The names of MeshFailure (import_report.json's `failure`; "unknown" outside it).
inline constexpr auto kMeshFailureNames =
    enum_names<MeshFailure>({{MeshFailure::kUnreadable, "unreadable"},
                             {MeshFailure::kEmpty, "empty"},
                             {MeshFailure::kDegenerate, "degenerate"},
                             {MeshFailure::kNotClosed, "not_closed"},
                             {MeshFailure::kTooManyParts, "too_many_parts"},
                             {MeshFailure::kTooLarge, "too_large"},
                             {MeshFailure::kTooSmall, "too_small"},
                             {MeshFailure::kTooManyTriangles, "too_many_triangles"}});
static_assert(kMeshFailureNames.unique());
inline const char* mesh_failure_name(MeshFailure failure) {
  return kMeshFailureNames.name(failure);
}

// An Error that says which MeshFailure it is.
class MeshImportError : public Error {
 public:
  MeshImportError(MeshFailure failure, const std::string& message)
      : Error(message), failure_(failure) {}
  MeshFailure failure() const { return failure_; }

 private:
  MeshFailure failure_;
};

// Rounds a coordinate to what an OBJ file written and re-read by assimp holds (a float printed
// with 9 digits, parsed by assimp's own, not correctly rounded, parser). Object vertices are
// rounded so, which makes a written object read back bit for bit.
double round_to_file_precision(double x);
Vec3 round_to_file_precision(const Vec3& v);

struct NamedMesh {
  std::string name;
  TriangleMesh mesh;
};

// Every mesh of the file, node transforms applied, vertices welded (identical positions merged),
// scaled by `scale`. Throws MeshImportError naming the file: missing, unreadable, no triangles,
// NaN or infinite vertices.
std::vector<NamedMesh> read_mesh_file(const std::filesystem::path& file, double scale = 1.0);

// Serialises meshes (one aiMesh and one node per entry, both named after it) with assimp's
// exporter. `format` is an assimp export id: "objnomtl", "stl", "stlb", "ply", "plyb",
// "gltf2", "glb2", "collada", ...
std::string export_meshes(std::span<const NamedMesh> meshes, const std::string& format);
// The same, written atomically to `file`.
void write_mesh_file(std::span<const NamedMesh> meshes, const std::filesystem::path& file,
                     const std::string& format);

struct DecompositionOptions {
  // Scanlines along x across the largest extent of the mesh: sets the size (extent/resolution)
  // of the smallest cut and of the volume estimates.
  int resolution = 64;
  // Stop splitting once the parts' hulls exceed the mesh volume by at most this fraction...
  double target_volume_error = 0.02;
  // ... and no part's surface lies farther than this from the mesh's surface (estimated on
  // `deviation_samples_per_part` points of each part's surface off its cut faces).
  double target_surface_deviation_m = 0.002;
  int deviation_samples_per_part = 400;
  int max_parts = 64;

  template <class V>
  void visit(V& v) {
    v("resolution", resolution, in_range(4, 4096));
    v("target_volume_error", target_volume_error, in_range(0, 10));
    v("target_surface_deviation_m", target_surface_deviation_m, positive());
    v("deviation_samples_per_part", deviation_samples_per_part, in_range(1, 1e6));
    v("max_parts", max_parts, in_range(1, 4096));
  }
};

struct DecompositionReport {
  std::string method;  // "convex", "decomposed" or "given" (one part per mesh of the file)
  std::size_t mesh_count = 0;
  std::size_t part_count = 0;
  std::size_t triangle_count = 0;
  double mesh_volume_m3 = 0;   // of the closed mesh (0 for a given decomposition)
  double parts_volume_m3 = 0;  // sum of the convex parts
  // (parts - mesh) / mesh: > 0 where the parts' hulls cover the mesh's empty space.
  double volume_error = 0;
  // Largest distance of the parts' outer surface from the source mesh's surface (one-sided
  // Hausdorff, estimated on `deviation_samples` points; see surface_deviation()).
  double max_surface_deviation_m = 0;
  std::size_t deviation_samples = 0;
  // And back (check_decomposition()): the largest and mean distance of the source's surface
  // from the parts' union, and the parts' thinness. Not measured for records written before
  // (has_grasp_check false).
  bool has_grasp_check = false;
  double mesh_to_parts_max_m = 0, mesh_to_parts_mean_m = 0;
  double thinnest_part_m = 0;
  std::size_t thin_parts = 0;
};

// One-sided Hausdorff estimate from the parts to `source`: `samples` points drawn area-weighted
// over the parts' surfaces (Rng(seed)), those on faces shared by touching parts dropped (they
// lie inside the union), and the largest distance of the rest from the source's surface.
struct SurfaceDeviation {
  double max_m = 0;
  double mean_m = 0;
  std::size_t samples = 0;  // points measured (on the parts' outer surface)
};
SurfaceDeviation surface_deviation(std::span<const TriangleMesh> parts, const TriangleMesh& source,
                                   std::size_t samples, std::uint64_t seed = 0);

// The thinnest wall the Panda's pads are taken to hold (the wrap's alpha keeps one: 2 alpha).
// A thinner convex part is a plate MuJoCo's contacts may pass through under the pads' force,
// or a sliver a cut left: either is worth a look.
inline constexpr double kThinnestHeldWallM = 0.003;

// The width of a closed convex mesh: the smallest extent along its faces' normals (exact for
// boxes and prisms; for other hulls an upper bound on the width, whose minimum may lie between
// two edges).
double convex_width(const TriangleMesh& hull);

// The decomposition checked for grasping, against the surface it stands for:
// - mesh to parts: `samples` points of `source`'s surface (Rng(seed)), each one's distance from
//   the boundary of the parts' union: the distance to the nearest point of the parts' faces,
//   exact for a point outside every part and for one inside whose nearest face point is on no
//   other part; else (inside, nearest to a face two parts share) the distance to the nearest of
//   `samples` points of the union's outer surface (parts' faces off the shared ones), within
//   about the spacing of those points. Where a finger meets the simulated surface early (or
//   late) of the real one: a lost leg reads far, a part bulging over a concavity its depth.
// - the way back is surface_deviation().
// - thin parts: convex_width() under kThinnestHeldWallM, and the thinnest.
struct DecompositionCheck {
  double mesh_to_parts_max_m = 0, mesh_to_parts_mean_m = 0;
  std::size_t samples = 0;
  double thinnest_part_m = 0;
  std::size_t thin_parts = 0;
};
DecompositionCheck check_decomposition(std::span<const TriangleMesh> parts,
                                       const TriangleMesh& source, std::size_t samples,
                                       std::uint64_t seed = 0);

// Splits a closed, outward-oriented mesh into convex parts: recursive axis-aligned cuts (the cut
// that most reduces the hulls' excess volume, among candidates at the mesh's vertex coordinates
// and evenly spaced planes), each cell's part the exact hull of the solid clipped to the cell.
// Parts never overlap (cells are disjoint) and cover the whole solid.
std::vector<TriangleMesh> decompose_convex(const TriangleMesh& mesh,
                                           const DecompositionOptions& options,
                                           DecompositionReport* report = nullptr);

struct MeshRepairOptions {
  // Holes are filled only while their filling adds at most this share of the mesh's area: a
  // larger opening is a shape (a bowl modelled as one sheet), not a defect.
  double max_filled_area_fraction = 0.2;

  template <class V>
  void visit(V& v) {
    v("max_filled_area_fraction", max_filled_area_fraction, in_range(0, 1));
  }
};

struct MeshRepairReport {
  bool attempted = false;            // the mesh was not closed
  bool closed = false;               // and is now
  std::size_t removed_faces = 0;     // duplicate and degenerate triangles dropped
  std::size_t stitched_edges = 0;    // border edge pairs sewn together
  std::size_t filled_holes = 0;      // boundary loops triangulated
  std::size_t added_triangles = 0;   // by the hole filling
  double filled_area_fraction = 0;   // added area / repaired mesh's area
  double filled_max_distance_m = 0;  // the filling's largest distance from the given surface
  std::string refused;               // why a closed result was not taken, if it was not
  std::string summary() const;       // "removed 2 faces, filled 1 hole (14 triangles, 3.1 %)"
};

// Closes a triangle soup where it can (CGAL's Polygon Mesh Processing): drops degenerate and
// duplicate faces, orients the soup consistently, sews borders that meet, fills the remaining
// holes (each within max_filled_area_fraction of the area in all) and orients the result to bound
// a volume. `mesh` is replaced by the repaired surface only when it came out closed.
MeshRepairReport repair_mesh(TriangleMesh& mesh, const MeshRepairOptions& options);

// What is done to a single mesh before it is decomposed: nothing (an open mesh is refused),
// close it (repair_mesh: fill its holes), or wrap it (wrap_mesh: a new watertight surface around
// it). `repair: true` / `false` in older configs mean close / off.
enum class RepairMode { kOff, kClose, kWrap };
inline constexpr auto kRepairModeNames = enum_names<RepairMode>(
    {{RepairMode::kOff, "off"}, {RepairMode::kClose, "close"}, {RepairMode::kWrap, "wrap"}});
static_assert(kRepairModeNames.unique());
inline const char* repair_mode_name(RepairMode mode) { return kRepairModeNames.name(mode); }

// CGAL's alpha wrap (CGAL::alpha_wrap_3), in metres after scaling. Defaults from the Panda's
// fingers (docs/mesh-import.md, "Wrap"):
// - offset_m: the wrap lies about this far outside the input everywhere (an open sheet becomes a
//   plate 2 x offset thick). 0.2 mm is a fifth of the finger pad's ~1 mm contact tolerance;
//   smaller offsets cost more time (the wrap is refined until it is within the offset).
// - alpha_m: the wrap's triangles have circumradius at most about alpha and its ball enters any
//   gap wider than 2 alpha. At 1.5 mm a 3 mm wall (2 alpha) keeps its rim, a 6 mm rod (radius
//   2 alpha) its cross-section (chord sagitta r - sqrt(r^2 - alpha^2) = 0.40 mm, under the pad's
//   1 mm), and a gap of 3 mm or more (a handle's) stays open. A point of the wrap then lies
//   within offset + alpha of the input (the bound the tests hold it to).
struct WrapOptions {
  double alpha_m = 0.0015;
  double offset_m = 0.0002;

  template <class V>
  void visit(V& v) {
    v("alpha_m", alpha_m, in_range(1e-6, 1));
    v("offset_m", offset_m, in_range(1e-7, 0.1));
  }
};

// The wrap against its input, both ways, on seeded area-weighted surface samples.
struct WrapReport {
  bool wrapped = false;
  double alpha_m = 0, offset_m = 0;
  std::size_t input_triangles = 0, wrap_triangles = 0;
  std::size_t samples = 0;  // on each surface
  // Distance of the wrap's points from the input's surface: about offset; up to offset + alpha
  // where the wrap bridges a gap narrower than 2 alpha.
  double wrap_to_input_max_m = 0, wrap_to_input_mean_m = 0;
  // Distance of the input's points from the wrap, all of them (interior faces included)...
  double input_to_wrap_max_m = 0, input_to_wrap_mean_m = 0;
  // ... and the share of the input's area buried deeper than offset + alpha inside the wrap:
  // faces inside a self-intersecting union, cavities the wrap closed over. Not on the surface a
  // finger can touch.
  double buried_area_fraction = 0;
  // The input's volume where it is closed (NaN for an open input), the wrap's, and
  // (wrap - input) / input (NaN when the input has none).
  double input_volume_m3 = 0, wrap_volume_m3 = 0, volume_change = 0;
  double seconds = 0;
  std::string summary() const;  // "wrapped (alpha 1.5 mm, offset 0.2 mm): 2310 triangles, ..."
};

// Replaces `mesh` (any triangle soup: open, self-intersecting, loose pieces) by its alpha wrap,
// watertight, 2-manifold and outward, and measures it against the input on `samples` points of
// each surface (Rng(seed)). Throws Error when the wrap comes out empty or not closed.
WrapReport wrap_mesh(TriangleMesh& mesh, const WrapOptions& options, std::size_t samples,
                     std::uint64_t seed = 0);

// How meshes are imported (graspflow objects --mesh and --meshes): the `import` section of
// configs/objects.yaml (ObjectSetConfig), which the command's options override. Scale, density
// and friction are per mesh (the table, the options, the object config's density and friction).
struct MeshImportOptions {
  double scale = 1.0;
  double density_kg_m3 = 150.0;
  double friction = 1.0;
  // A single mesh whose hull exceeds its volume by at most this fraction is used as one part.
  double convex_tolerance = 0.01;
  DecompositionOptions decomposition;
  // Surface samples of the reported deviation (DecompositionReport::max_surface_deviation_m).
  std::size_t deviation_samples = 20000;
  // Sizes allowed after scaling (largest bounding-box extent), m.
  double min_size_m = 0.005;
  double max_size_m = 2.0;
  // Limits that keep one pathological file from stalling a collection: the file's size, its
  // triangles, and the meshes of a given decomposition (decomposition.max_parts caps the parts
  // of a decomposed mesh); with --meshes also the time and memory of each mesh's import (its
  // child process is killed past timeout_s; an allocation past max_memory_mb fails).
  double max_file_mb = 512;
  std::size_t max_triangles = 2000000;
  double timeout_s = 300;
  double max_memory_mb = 4096;
  // Vertices of each convex part at most (V-HACD's default): a part's hull with more is replaced
  // by an inscribed hull of this many of its vertices (the farthest first; the surface deviation
  // reports what that costs). Collision time grows with a part's vertices and edges.
  std::size_t max_hull_vertices = 64;
  // A single mesh: kClose repairs one that is not closed (repair_mesh); kWrap wraps every one
  // (wrap_mesh), closed or not; kOff refuses one that is not closed.
  RepairMode repair = RepairMode::kClose;
  MeshRepairOptions repair_options;
  WrapOptions wrap_options;
  // --meshes: the share of each category held out as unseen where the table gives no split
  // (assign_splits in mesh_collection.h).
  double unseen_fraction = 0.1;

  template <class V>
  void visit(V& v) {
    v("convex_tolerance", convex_tolerance, in_range(0, 1));
    v("deviation_samples", deviation_samples, in_range(1, 1e8));
    v("min_size_m", min_size_m, positive());
    v("max_size_m", max_size_m, positive());
    v("max_file_mb", max_file_mb, positive());
    v("max_triangles", max_triangles, in_range(4, 1e9));
    v("timeout_s", timeout_s, positive());
    v("max_memory_mb", max_memory_mb, positive());
    v("max_hull_vertices", max_hull_vertices, in_range(4, 100000));
    visit_repair_mode(v);
    v.section("repair_options", repair_options);
    // Written only for wrap: the configs of older imports dump as they did.
    if (!std::is_same_v<V, ConfigWriter> || repair == RepairMode::kWrap)
      v.section("wrap_options", wrap_options);
    v("unseen_fraction", unseen_fraction, in_range(0, 0.99));
    v.section("decomposition", decomposition);
  }

 private:
  // `repair` reads off / close / wrap, and true / false as older configs wrote it (close / off);
  // it is written as true / false for those two, so their dumps and digests do not change.
  template <class V>
  void visit_repair_mode(V& v) {
    std::string text = repair == RepairMode::kWrap    ? "wrap"
                       : repair == RepairMode::kClose ? "true"
                                                      : "false";
    if constexpr (std::is_same_v<V, ConfigReader>) {
      v.choice("repair", text, {"off", "close", "wrap", "true", "false"});
      repair = text == "wrap"                      ? RepairMode::kWrap
               : text == "close" || text == "true" ? RepairMode::kClose
                                                   : RepairMode::kOff;
    } else if constexpr (std::is_same_v<V, ConfigWriter>) {
      if (repair == RepairMode::kWrap)
        v("repair", text);
      else
        v("repair", repair == RepairMode::kClose);
    } else {
      v.choice("repair", text, {"wrap", "true", "false"});
    }
  }
};

struct ImportedObject {
  ObjectModel object;
  DecompositionReport report;
  MeshRepairReport repair;  // what was done to close the mesh (nothing for a closed one)
  WrapReport wrap;          // the wrap and its deviation (repair: wrap)
};

// Imports a mesh file as an object named after the file's stem (category "mesh"). Throws
// MeshImportError naming the file for: missing or unreadable file, empty mesh, NaN/inf
// vertices, zero volume, a single mesh that is not closed (after the repair, if enabled), a size
// outside [min_size_m, max_size_m] after scaling, a limit exceeded.
ImportedObject import_mesh(const std::filesystem::path& file, const MeshImportOptions& options);

}  // namespace graspflow::objects
