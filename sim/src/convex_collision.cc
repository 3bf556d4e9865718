#include "convex_collision.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <unordered_map>
#include <utility>
#include <vector>

namespace graspflow::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>;

// A geom's pose in the world, as MuJoCo's geom_xpos / geom_xmat give it.
struct Placed {
  Eigen::Map<const Vec3> p_W;
  Eigen::Map<const Mat3> R_W;
  Placed(const mjData* d, int g) : p_W(d->geom_xpos + 3 * g), R_W(d->geom_xmat + 9 * g) {}
};

struct Box {
  Placed pose;
  Vec3 half;

  Vec3 corner_W(int k) const {  // bit i of k picks the sign along axis i
    const Vec3 c_B((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(),
                   (k & 4) ? half.z() : -half.z());
    return pose.p_W + pose.R_W * c_B;
  }
  // The box's extent along unit n: [lo, hi].
  std::pair<double, double> interval(const Vec3& n) const {
    const double centre = n.dot(pose.p_W);
    const double radius = (pose.R_W.transpose() * n).cwiseAbs().dot(half);
    return {centre - radius, centre + radius};
  }
};

// What the contacts need of a convex mesh, in its geom frame (whose origin, the mesh's
// centroid, lies inside the hull): its vertices, its distinct face planes (unit outward normal n
// and offset, n . x = offset on the face) and its edges with the normals of their two faces (for
// the Gauss-map test of edge pairs; edges inside a flat face are left out). A mesh whose edges do
// not each have two faces keeps its distinct edge directions instead, every one tested. The
// meshes of a registered model are computed once.
struct MeshEdge {
  Vec3 q0_M, q1_M;  // end points
  Vec3 c_M, d_M;    // unit outward normals of its two faces
  Vec3 d_x_c_M;     // d x c
};

struct MeshGeometry {
  std::vector<Vec3> vertices_M;
  std::vector<std::pair<Vec3, double>> planes_M;
  std::vector<MeshEdge> edges_M;
  bool has_adjacency = true;
  std::vector<Vec3> edge_directions_M;  // only without adjacency

  MeshGeometry(const mjModel* m, int id) {
    for (int i = 0; i < m->mesh_vertnum[id]; ++i) {
      const float* v = m->mesh_vert + 3 * (m->mesh_vertadr[id] + i);
      vertices_M.emplace_back(v[0], v[1], v[2]);
    }
    std::map<std::pair<int, int>, std::vector<Vec3>> faces_of_edge;
    for (int f = 0; f < m->mesh_facenum[id]; ++f) {
      const int* v = m->mesh_face + 3 * (m->mesh_faceadr[id] + f);
      const Vec3& a = vertices_M[v[0]];
      Vec3 n = (vertices_M[v[1]] - a).cross(vertices_M[v[2]] - a);
      if (!(n.norm() > 0)) {  // degenerate
        has_adjacency = false;
        continue;
      }
      if (n.dot(a) < 0) n = -n;
      n.normalize();
      const double offset = n.dot(a);
      const bool known = std::any_of(planes_M.begin(), planes_M.end(), [&](const auto& plane) {
        return plane.first.dot(n) > 1 - 1e-12 && std::abs(plane.second - offset) < 1e-12;
      });
      if (!known) planes_M.emplace_back(n, offset);
      for (int e = 0; e < 3; ++e) faces_of_edge[std::minmax(v[e], v[(e + 1) % 3])].push_back(n);
    }
    for (const auto& [edge, normals] : faces_of_edge) {
      if (normals.size() != 2) has_adjacency = false;
      if (!has_adjacency) break;
      const Vec3 &c = normals[0], &d = normals[1];
      if (c.dot(d) > 1 - 1e-12) continue;  // inside a flat face: no edge of the hull
      edges_M.push_back({vertices_M[edge.first], vertices_M[edge.second], c, d, d.cross(c)});
    }
    if (has_adjacency) return;
    edges_M.clear();
    for (const auto& [edge, normals] : faces_of_edge) {
      const Vec3 segment = vertices_M[edge.second] - vertices_M[edge.first];
      if (!(segment.norm() > 0)) continue;
      const Vec3 d = segment.normalized();
      const bool parallel =
          std::any_of(edge_directions_M.begin(), edge_directions_M.end(),
                      [&](const Vec3& known_d) { return known_d.cross(d).norm() < 1e-9; });
      if (!parallel) edge_directions_M.push_back(d);
    }
  }
};

// The meshes of the models that Worlds registered, so that no collision call recomputes them.
struct Registry {
  std::shared_mutex mutex;
  std::unordered_map<const mjModel*, std::vector<MeshGeometry>> models;
  std::atomic<std::uint64_t> generation{0};  // changes at every (un)registration
};
Registry& registry() {
  static Registry instance;
  return instance;
}

// The registered meshes of `m` (nullptr: none). Each thread keeps its last answer while no
// model is (un)registered: the shared lock cost 2 % of a labeling run (rwlock traffic on every
// box-mesh pair of every step), and a worker steps one model for thousands of steps.
const std::vector<MeshGeometry>* registered_meshes(const mjModel* m) {
  thread_local const mjModel* cached_model = nullptr;
  thread_local const std::vector<MeshGeometry>* cached_meshes = nullptr;
  thread_local std::uint64_t cached_generation = ~std::uint64_t{0};
  Registry& r = registry();
  const std::uint64_t generation = r.generation.load(std::memory_order_acquire);
  if (m == cached_model && generation == cached_generation) return cached_meshes;
  std::shared_lock lock(r.mutex);
  const auto it = r.models.find(m);
  cached_model = m;
  cached_meshes = it != r.models.end() ? &it->second : nullptr;
  cached_generation = r.generation.load(std::memory_order_relaxed);  // stable under the lock
  return cached_meshes;
}

// A convex mesh geom (MuJoCo collides a mesh as the convex hull of its vertices; our objects'
// parts are convex hulls already, so their faces are the hull's).
struct Mesh {
  const mjModel* m;
  int id;
  Placed pose;
  const MeshGeometry& geometry;

  int vertex_count() const { return static_cast<int>(geometry.vertices_M.size()); }
  Vec3 vertex_W(int i) const { return pose.p_W + pose.R_W * geometry.vertices_M[i]; }
  // The mesh's extent along unit n_M (in its own frame): [lo, hi].
  std::pair<double, double> interval_M(const Vec3& n_M) const {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& v : geometry.vertices_M) {
      const double s = n_M.dot(v);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
    return {lo, hi};
  }
  // The same along unit n in the world.
  std::pair<double, double> interval(const Vec3& n) const {
    const auto [lo, hi] = interval_M(pose.R_W.transpose() * n);
    const double offset = n.dot(pose.p_W);
    return {lo + offset, hi + offset};
  }
  // The face planes in the world: unit outward normal and offset.
  template <class F>
  void for_each_plane_W(F&& visit) const {
    for (const auto& [n_M, offset_M] : geometry.planes_M) {
      const Vec3 n_W = pose.R_W * n_M;
      if (!visit(n_W, offset_M + n_W.dot(pose.p_W))) return;
    }
  }
};

// The least overlap of the two shapes over the separating-axis candidates and its direction
// (unit, from the box into the mesh): the penetration depth if positive, and if negative a
// lower bound on their distance (exact when a face or edge pair is nearest). Nothing if an
// axis separates them by more than `margin`.
//
// For two convex polyhedra the candidates are the faces of their Minkowski difference: the box's
// face normals (both ways), the mesh's outward face normals, and the cross products of a box
// edge and a mesh edge whose arcs on the Gauss map cross (Gregorius, "The Separating Axis Test
// between Convex Polyhedra", GDC 2013); the least overlap over all directions is reached at one
// of them. Leaving out the edge-edge axes (as this function once did) reports phantom contacts
// where a mesh edge passes beside a box edge: measured on a mug wall, a phantom 0.5 mm contact
// took the full 70 N squeeze, vanished the next step, and the finger jumped 14 mm through the
// wall. Testing every edge pair by projecting both shapes made a round 64-vertex part 8x slower
// than the Gauss-map test, which needs the two edges only.
//
// Everything is computed in the mesh's frame M.
std::optional<std::pair<double, Vec3>> least_overlap(const Box& box, const Mesh& mesh,
                                                     double margin) {
  const Mat3 R_MB = mesh.pose.R_W.transpose() * box.pose.R_W;
  const Vec3 c_M = mesh.pose.R_W.transpose() * (box.pose.p_W - mesh.pose.p_W);
  std::pair<double, Vec3> best{std::numeric_limits<double>::infinity(), Vec3::UnitZ()};
  // False once the shapes are apart by more than the margin along the last axis: most pairs
  // the midphase passes are apart, and stopping at the first such axis keeps them cheap.
  auto take = [&](double overlap, const Vec3& direction_M) {
    if (overlap < best.first) best = {overlap, direction_M};
    return overlap > -margin;
  };
  auto box_radius = [&](const Vec3& n_M) {
    return (R_MB.transpose() * n_M).cwiseAbs().dot(box.half);
  };
  for (int k = 0; k < 3; ++k) {
    const Vec3 axis = R_MB.col(k);
    const auto [lo, hi] = mesh.interval_M(axis);
    const double centre = axis.dot(c_M);
    if (!take(centre + box.half[k] - lo, axis) || !take(hi - (centre - box.half[k]), -axis))
      return std::nullopt;
  }
  for (const auto& [n_M, offset] : mesh.geometry.planes_M)
    if (!take(offset - (n_M.dot(c_M) - box_radius(n_M)), -n_M)) return std::nullopt;

  if (mesh.geometry.has_adjacency) {
    for (int k = 0; k < 3; ++k) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      const Vec3 e = R_MB.col(k);
      for (const double si : {-1.0, 1.0})
        for (const double sj : {-1.0, 1.0}) {
          // The box edge along k on the faces si e_i and sj e_j.
          const Vec3 a = si * R_MB.col(i), b = sj * R_MB.col(j);
          const Vec3 b_x_a = b.cross(a);
          const Vec3 p0 = c_M + si * box.half[i] * R_MB.col(i) + sj * box.half[j] * R_MB.col(j);
          for (const MeshEdge& edge : mesh.geometry.edges_M) {
            // Arcs ab and (-c)(-d) cross on the unit sphere.
            const double cba = -edge.c_M.dot(b_x_a), dba = -edge.d_M.dot(b_x_a);
            const double adc = a.dot(edge.d_x_c_M), bdc = b.dot(edge.d_x_c_M);
            if (!(cba * dba < 0 && adc * bdc < 0 && cba * bdc > 0)) continue;
            const Vec3 segment = edge.q1_M - edge.q0_M;
            Vec3 n = e.cross(segment);
            const double length = n.norm();
            if (length <= 1e-9 * segment.norm()) continue;  // parallel: covered by face axes
            n /= length;
            if (n.dot(p0 - c_M) < 0) n = -n;  // from the box outwards
            if (!take(n.dot(p0 - edge.q0_M), n)) return std::nullopt;
          }
        }
    }
  } else {
    for (const Vec3& d_M : mesh.geometry.edge_directions_M)
      for (int k = 0; k < 3; ++k) {
        Vec3 axis = R_MB.col(k).cross(d_M);
        const double norm = axis.norm();
        if (norm <= 1e-9) continue;  // parallel edges: covered by face axes
        axis /= norm;
        const auto [lo, hi] = mesh.interval_M(axis);
        const double centre = axis.dot(c_M), radius = box_radius(axis);
        if (!take(centre + radius - lo, axis) || !take(hi - (centre - radius), -axis))
          return std::nullopt;
      }
  }
  return std::pair{best.first, Vec3(mesh.pose.R_W * best.second)};
}

// The polygon part of `polygon` inside the convex mesh (Sutherland-Hodgman against each face's
// plane).
std::vector<Vec3> clip_to_mesh(std::vector<Vec3> polygon, const Mesh& mesh) {
  std::vector<Vec3> kept;
  mesh.for_each_plane_W([&](const Vec3& n_W, double offset) {
    kept.clear();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Vec3& p = polygon[i];
      const Vec3& q = polygon[(i + 1) % polygon.size()];
      const double dp = n_W.dot(p) - offset, dq = n_W.dot(q) - offset;
      if (dp <= 0) kept.push_back(p);
      if ((dp < 0) != (dq < 0) && dp != dq) kept.push_back(p + (dp / (dp - dq)) * (q - p));
    }
    polygon.swap(kept);
    return !polygon.empty();
  });
  return polygon;
}

// The patch where the box face facing the mesh (along `normal_W`), moved `shift` along it, lies
// inside the mesh: a convex polygon in the world frame, empty when no box face reaches into the
// mesh (an edge contact).
std::vector<Vec3> contact_patch(const Box& box, const Mesh& mesh, const Vec3& normal_W,
                                double shift) {
  const Vec3 n_B = box.pose.R_W.transpose() * normal_W;
  int axis = 0;
  n_B.cwiseAbs().maxCoeff(&axis);
  const int side = n_B[axis] >= 0 ? 1 : 0;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  std::vector<Vec3> face;
  for (const auto& [su, sv] : {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 1}})
    face.push_back(box.corner_W((side << axis) | (su << u) | (sv << v)) + shift * normal_W);
  return clip_to_mesh(std::move(face), mesh);
}

// At most four of a convex polygon's vertices that span it: the one farthest from the centroid,
// the one farthest from that, and the farthest on either side of the line through both.
std::vector<Vec3> spanning_points(const std::vector<Vec3>& polygon, const Vec3& normal_W) {
  if (polygon.size() <= 4) return polygon;
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : polygon) centroid += p;
  centroid /= static_cast<double>(polygon.size());
  auto farthest = [&](auto score) {
    return *std::max_element(polygon.begin(), polygon.end(),
                             [&](const Vec3& a, const Vec3& b) { return score(a) < score(b); });
  };
  const Vec3 a = farthest([&](const Vec3& p) { return (p - centroid).squaredNorm(); });
  const Vec3 b = farthest([&](const Vec3& p) { return (p - a).squaredNorm(); });
  const Vec3 across = normal_W.cross(b - a);  // in the patch's plane, normal to ab
  const Vec3 c = farthest([&](const Vec3& p) { return across.dot(p - a); });
  const Vec3 d = farthest([&](const Vec3& p) { return -across.dot(p - a); });
  return {a, c, b, d};
}

// Where a pressure spread evenly over a convex polygon acts: its area centroid (a fan of
// triangles from the first vertex, each at its centroid, weighted by its area along normal_W).
// The vertex average it replaced leans towards wherever clipping left many vertices close
// together (a patch under a part's rounded or many-sided outline). A degenerate patch (less than
// 1e-12 m^2, say 1 um by 1 mm: a segment or a point) gets the vertex average.
Vec3 area_centroid(const std::vector<Vec3>& polygon, const Vec3& normal_W) {
  Vec3 average = Vec3::Zero();
  for (const Vec3& p : polygon) average += p;
  average /= static_cast<double>(polygon.size());
  Vec3 moment = Vec3::Zero();
  double area = 0;
  for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
    const Vec3 a = polygon[i] - polygon[0], b = polygon[i + 1] - polygon[0];
    const double triangle = 0.5 * normal_W.dot(a.cross(b));  // signed: one sign for all
    moment += triangle * (a + b) / 3.0;
    area += triangle;
  }
  constexpr double kDegenerateArea = 1e-12;  // m^2
  if (!(std::abs(area) > kDegenerateArea)) return average;
  return polygon[0] + moment / area;
}

// How deep point p (inside the mesh) lies along the contact normal: the distance from p back
// along -normal_W to where that ray leaves the mesh.
double depth_at(const Mesh& mesh, const Vec3& p_W, const Vec3& normal_W) {
  double depth = std::numeric_limits<double>::infinity();
  mesh.for_each_plane_W([&](const Vec3& n_W, double offset) {
    const double towards = -n_W.dot(normal_W);
    if (towards > 1e-9) depth = std::min(depth, (offset - n_W.dot(p_W)) / towards);
    return true;
  });
  return std::isfinite(depth) ? std::max(depth, 0.0) : 0.0;
}

// Closest points of segments [p0, p1] and [q0, q1]: their midpoint.
Vec3 segments_midpoint(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double c = d1.dot(r), b = d1.dot(d2), denom = a * e - b * b;
  double s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = e > 1e-18 ? (b * s + f) / e : 0.0;
  if (t < 0 || t > 1) {
    t = std::clamp(t, 0.0, 1.0);
    s = a > 1e-18 ? std::clamp((t * b - c) / a, 0.0, 1.0) : 0.0;
  }
  return 0.5 * ((p0 + s * d1) + (q0 + t * d2));
}

// Where an edge or vertex contact acts, midway between the surfaces as MuJoCo places contacts:
// between the box's and the mesh's deepest features along the normal (each a vertex or an edge,
// to within 10 um).
Vec3 edge_contact_point(const Box& box, const Mesh& mesh, const Vec3& normal_W, double depth) {
  constexpr double kFeatureTolerance = 1e-5;  // m
  std::vector<Vec3> box_feature, mesh_feature;
  const double box_hi = box.interval(normal_W).second;
  for (int k = 0; k < 8; ++k)
    if (normal_W.dot(box.corner_W(k)) >= box_hi - kFeatureTolerance)
      box_feature.push_back(box.corner_W(k));
  const double mesh_lo = mesh.interval(normal_W).first;
  for (int i = 0; i < mesh.vertex_count(); ++i)
    if (normal_W.dot(mesh.vertex_W(i)) <= mesh_lo + kFeatureTolerance)
      mesh_feature.push_back(mesh.vertex_W(i));
  if (box_feature.size() == 2 && mesh_feature.size() == 2)
    return segments_midpoint(box_feature[0], box_feature[1], mesh_feature[0], mesh_feature[1]);
  // A vertex against anything: that vertex; otherwise the midpoint of the features' centres.
  auto centre = [](const std::vector<Vec3>& points) {
    Vec3 sum = Vec3::Zero();
    for (const Vec3& p : points) sum += p;
    return Vec3(sum / static_cast<double>(points.size()));
  };
  if (box_feature.size() == 1) return box_feature[0] - 0.5 * depth * normal_W;
  if (mesh_feature.size() == 1) return mesh_feature[0] + 0.5 * depth * normal_W;
  return 0.5 * (centre(box_feature) + centre(mesh_feature));
}

// MuJoCo orders a pair by geom type, so g1 is the box and g2 the mesh; the normal points from
// g1 to g2, dist is negative for a penetration, and pairs closer than the margin count.
int collide_box_mesh(const mjModel* m, const mjData* d, mjContact* contact, int g1, int g2,
                     mjtNum margin) {
  const Box box{Placed(d, g1),
                Vec3(m->geom_size[3 * g1], m->geom_size[3 * g1 + 1], m->geom_size[3 * g1 + 2])};
  const int mesh_id = m->geom_dataid[g2];
  std::optional<MeshGeometry> unregistered;
  const std::vector<MeshGeometry>* registered = registered_meshes(m);
  const MeshGeometry* geometry = registered ? &(*registered)[static_cast<std::size_t>(mesh_id)]
                                            : &unregistered.emplace(m, mesh_id);
  const Mesh mesh{m, mesh_id, Placed(d, g2), *geometry};
  const auto found = least_overlap(box, mesh, margin);
  if (!found) return 0;
  const auto [depth, normal] = *found;

  auto emit = [&](mjContact& out, const Vec3& pos, double point_depth) {
    out.dist = -point_depth;
    for (int k = 0; k < 3; ++k) {
      out.pos[k] = pos[k];
      out.frame[k] = normal[k];
    }
    mju_zero(out.frame + 3, 6);  // MuJoCo completes the tangent frame from the normal
  };
  // The box face, moved at least 1 um into the mesh, finds the patch: a face on the mesh's face
  // plane (a pad apart within the margin, or barely touching) clips by rounding, and its
  // patch, hence the contact point, jumped by centimetres from step to step.
  constexpr double kInside = 1e-6;  // m
  const double shift = std::max(0.0, kInside - depth);
  const std::vector<Vec3> patch = contact_patch(box, mesh, normal, shift);
  if (patch.empty()) {
    emit(contact[0], edge_contact_point(box, mesh, normal, depth), depth);
    return 1;
  }
  // A pad on a face touches over a patch. One contact at the patch's centre puts up no torque
  // against tilting the part on the pad (measured: a light mug squeezed between pads whose
  // patches sat 17 mm apart turned into line before it settled). With multiccd each of the
  // patch's corners gets a contact at its own depth, as MuJoCo's box-box contacts do.
  auto emit_at = [&](mjContact& out, const Vec3& on_mesh, double point_depth) {
    emit(out, on_mesh - (shift + 0.5 * point_depth) * normal, point_depth);
  };
  if (mjENABLED(mjENBL_MULTICCD) && patch.size() >= 3) {
    int count = 0;
    for (const Vec3& corner : spanning_points(patch, normal))
      emit_at(contact[count++], corner, depth_at(mesh, corner, normal) - shift);
    return count;
  }
  // The patch's centre, not a vertex of either shape: a single point elsewhere on a long part
  // lets the part spin out of the grip.
  emit_at(contact[0], area_centroid(patch, normal), depth);
  return 1;
}

}  // namespace

void register_model_meshes(const mjModel* m) {
  std::vector<MeshGeometry> meshes;
  meshes.reserve(m->nmesh);
  for (int id = 0; id < m->nmesh; ++id) meshes.emplace_back(m, id);
  std::unique_lock lock(registry().mutex);
  registry().models[m] = std::move(meshes);
  registry().generation.fetch_add(1, std::memory_order_release);
}

void unregister_model_meshes(const mjModel* m) {
  std::unique_lock lock(registry().mutex);
  registry().models.erase(m);
  registry().generation.fetch_add(1, std::memory_order_release);
}

void install_box_mesh_collision() {
  static std::once_flag once;
  std::call_once(once, [] { mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_MESH] = collide_box_mesh; });
}

}  // namespace graspflow::sim
