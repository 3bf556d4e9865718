// An object to grasp: convex parts for MuJoCo (which collides each mesh as its convex hull), the
// surface they bound, named parts, and mass properties.
//
// Object frame O: the frame of the object's mesh file (ACRONYM's "scaled mesh frame"), metres.
// Generated objects are centred on their bounding box and rest on no particular axis.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/objects/mesh.h"

namespace graspflow::objects {

struct ConvexPart {
  std::string name;   // unique in the object, e.g. "handle_2"
  std::string label;  // the named part it belongs to: "handle", "head", "body", "blade", ...
  TriangleMesh hull;  // closed, convex, outward oriented, in O
};

// How well an imported object's convex parts approximate its source mesh (written in the
// object's JSON as "decomposition"; absent for generated objects and for files written before).
struct MeshApproximation {
  std::string method;  // "convex", "decomposed" or "given"
  // (parts - mesh) / mesh volume; not defined (NaN) for "given" (no single closed mesh).
  double volume_error = 0;
  // One-sided Hausdorff estimate: the largest distance of a point of the parts' outer surface
  // from the source mesh's surface, over `deviation_samples` seeded, area-weighted samples.
  double max_surface_deviation_m = 0;
  std::size_t deviation_samples = 0;
};

struct ObjectModel {
  std::string name;      // unique in a set, e.g. "mug_003"
  std::string category;  // "mug", "hammer", ... or "mesh" for an imported file
  std::uint64_t instance_seed = 0;
  std::string split = "train";       // "train" or "unseen" (held out for benchmarks)
  std::string source = "generated";  // the mesh file for an imported object
  double scale = 1.0;
  double density_kg_m3 = 150.0;
  double friction = 1.0;
  std::vector<ConvexPart> parts;
  MassProperties mass;  // from the parts, which must not overlap (or from the source mesh)
  // True when `mass` was computed from an imported closed mesh rather than from the parts
  // (which only approximate a non-convex mesh); update_mass() resets it.
  bool mass_from_mesh = false;
  std::optional<MeshApproximation> approximation;  // imported objects only

  // The surface used for sampling, FCL and rendering: the union of the parts' closed hulls,
  // kept as separate closed shells (where parts touch, their shared faces lie inside the
  // union; use on_outer_surface() to tell).
  TriangleMesh surface() const;
  // True if p is inside any part (parts are convex: a half-space test).
  bool inside(const Vec3& p, double margin_m = 0.0) const;
  // True unless p lies strictly inside another part than `part` by more than `tolerance_m`
  // (used to drop surface samples on faces shared between touching parts).
  bool on_outer_surface(const Vec3& p, int part, double tolerance_m = 1e-6) const;
  // Centroid (volume-weighted) of the parts with this label, or nothing if none.
  std::optional<Vec3> part_centroid(const std::string& label) const;
  std::vector<std::string> part_labels() const;  // distinct, in order of first appearance
  Eigen::AlignedBox3d bounds() const;
  // Content hash of the geometry (hex), recorded in datasets to tie labels to a mesh: part names
  // and each part's vertex set (sorted, so re-hulling the same points gives the same hash).
  std::string geometry_hash() const;
  // Recomputes `mass` from parts and density.
  void update_mass();
};

}  // namespace graspflow::objects
