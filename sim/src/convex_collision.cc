#include "convex_collision.h"

#include <ccd/ccd.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <limits>
#include <mutex>
#include <optional>
#include <tuple>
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
};

struct Mesh {
  Placed pose;
  const float* vertices;  // in the geom frame
  int count;
};

void to_ccd(const Vec3& v, ccd_vec3_t* out) { ccdVec3Set(out, v.x(), v.y(), v.z()); }
Vec3 from_ccd(const ccd_vec3_t* v) { return {ccdVec3X(v), ccdVec3Y(v), ccdVec3Z(v)}; }

void box_support(const void* object, const ccd_vec3_t* direction, ccd_vec3_t* out) {
  const Box& box = *static_cast<const Box*>(object);
  const Vec3 d_B = box.pose.R_W.transpose() * from_ccd(direction);
  const Vec3 corner_B(d_B.x() >= 0 ? box.half.x() : -box.half.x(),
                      d_B.y() >= 0 ? box.half.y() : -box.half.y(),
                      d_B.z() >= 0 ? box.half.z() : -box.half.z());
  to_ccd(box.pose.p_W + box.pose.R_W * corner_B, out);
}

void mesh_support(const void* object, const ccd_vec3_t* direction, ccd_vec3_t* out) {
  const Mesh& mesh = *static_cast<const Mesh*>(object);
  const Vec3 d_M = mesh.pose.R_W.transpose() * from_ccd(direction);
  int best = 0;
  double best_dot = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < mesh.count; ++i) {
    const float* v = mesh.vertices + 3 * i;
    const double dot = d_M.x() * v[0] + d_M.y() * v[1] + d_M.z() * v[2];
    if (dot > best_dot) {
      best_dot = dot;
      best = i;
    }
  }
  const float* v = mesh.vertices + 3 * best;
  to_ccd(mesh.pose.p_W + mesh.pose.R_W * Vec3(v[0], v[1], v[2]), out);
}

// Face f of the mesh: a vertex on it and its unit outward normal, both in the geom frame
// (whose origin, the mesh's centroid, lies inside it); nothing for a degenerate face.
std::optional<std::pair<Vec3, Vec3>> face_plane_M(const mjModel* m, int mesh_id, const Mesh& mesh,
                                                  int f) {
  const int* face = m->mesh_face + 3 * (m->mesh_faceadr[mesh_id] + f);
  auto vertex = [&](int k) {
    const float* v = mesh.vertices + 3 * face[k];
    return Vec3(v[0], v[1], v[2]);
  };
  const Vec3 a = vertex(0);
  Vec3 n_M = (vertex(1) - a).cross(vertex(2) - a);
  if (!(n_M.norm() > 0)) return std::nullopt;
  if (n_M.dot(a) < 0) n_M = -n_M;
  return std::pair{a, Vec3(n_M.normalized())};
}

// The polygon part of `polygon` inside the convex mesh (Sutherland-Hodgman against each face's
// plane).
std::vector<Vec3> clip_to_mesh(std::vector<Vec3> polygon, const mjModel* m, int mesh_id,
                               const Mesh& mesh) {
  std::vector<Vec3> kept;
  for (int f = 0; f < m->mesh_facenum[mesh_id] && !polygon.empty(); ++f) {
    const auto plane = face_plane_M(m, mesh_id, mesh, f);
    if (!plane) continue;
    const Vec3 n_W = mesh.pose.R_W * plane->second;
    const double offset = n_W.dot(mesh.pose.p_W + mesh.pose.R_W * plane->first);
    kept.clear();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Vec3& p = polygon[i];
      const Vec3& q = polygon[(i + 1) % polygon.size()];
      const double dp = n_W.dot(p) - offset, dq = n_W.dot(q) - offset;
      if (dp <= 0) kept.push_back(p);
      if ((dp < 0) != (dq < 0) && dp != dq) kept.push_back(p + (dp / (dp - dq)) * (q - p));
    }
    polygon.swap(kept);
  }
  return polygon;
}

// Where a single contact should act: the centre of the patch where the box face facing the
// mesh lies inside it. EPA's own point is an average of simplex vertices, which for a pad
// on a long part can sit centimetres away from the pad and lets the part spin out of the grip.
std::optional<Vec3> patch_centre(const mjModel* m, int mesh_id, const Box& box, const Mesh& mesh,
                                 const Vec3& normal_W) {
  const Vec3 n_B = box.pose.R_W.transpose() * normal_W;
  int axis = 0;
  n_B.cwiseAbs().maxCoeff(&axis);
  const double side = n_B[axis] >= 0 ? 1.0 : -1.0;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  std::vector<Vec3> face;
  for (const auto& [su, sv] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    Vec3 corner_B;
    corner_B[axis] = side * box.half[axis];
    corner_B[u] = su * box.half[u];
    corner_B[v] = sv * box.half[v];
    face.push_back(box.pose.p_W + box.pose.R_W * corner_B);
  }
  const std::vector<Vec3> patch = clip_to_mesh(std::move(face), m, mesh_id, mesh);
  if (patch.empty()) return std::nullopt;
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : patch) centre += p;
  return centre / static_cast<double>(patch.size());
}

// Overlap of the two shapes along unit `n` (pointing from the box to the mesh): > 0 when their
// projections overlap, and the penetration depth if `n` is the separating direction.
double overlap_along(const Box& box, const Mesh& mesh, const Vec3& n) {
  ccd_vec3_t direction, on_box, on_mesh;
  to_ccd(n, &direction);
  box_support(&box, &direction, &on_box);
  to_ccd(-n, &direction);
  mesh_support(&mesh, &direction, &on_mesh);
  return n.dot(from_ccd(&on_box) - from_ccd(&on_mesh));
}

// Separating-axis search over the box's axes and the mesh's face normals: the least overlap
// and its axis. A check on EPA, whose polytope degenerates when the shapes barely touch
// (measured: a pad 0.2 mm into a box face got a normal 60 degrees off).
std::pair<double, Vec3> least_overlap_axis(const mjModel* m, int mesh_id, const Box& box,
                                           const Mesh& mesh) {
  std::pair<double, Vec3> best{std::numeric_limits<double>::infinity(), Vec3::UnitZ()};
  // False once an axis separates the shapes: most pairs the midphase passes are apart, and
  // stopping at the first separating axis keeps them cheap.
  auto consider = [&](const Vec3& n) {
    const double overlap = overlap_along(box, mesh, n);
    if (overlap < best.first) best = {overlap, n};
    return overlap > 0;
  };
  for (int k = 0; k < 3; ++k)
    if (!consider(box.pose.R_W.col(k)) || !consider(-box.pose.R_W.col(k))) return best;
  for (int f = 0; f < m->mesh_facenum[mesh_id]; ++f) {
    const auto plane = face_plane_M(m, mesh_id, mesh, f);
    if (!plane) continue;
    // The mesh's outward normal, reversed: the direction from the box into the mesh.
    if (!consider(-(mesh.pose.R_W * plane->second))) return best;
  }
  return best;
}

mjfCollision mujoco_box_mesh = nullptr;

// MuJoCo orders a pair by geom type, so g1 is the box and g2 the mesh; the normal points from
// g1 to g2 and a negative dist is a penetration.
int collide_box_mesh(const mjModel* m, const mjData* d, mjContact* contact, int g1, int g2,
                     mjtNum margin) {
  if (margin > 0) return mujoco_box_mesh(m, d, contact, g1, g2, margin);
  const Box box{Placed(d, g1),
                Vec3(m->geom_size[3 * g1], m->geom_size[3 * g1 + 1], m->geom_size[3 * g1 + 2])};
  const int mesh_id = m->geom_dataid[g2];
  const Mesh mesh{Placed(d, g2), m->mesh_vert + 3 * m->mesh_vertadr[mesh_id],
                  m->mesh_vertnum[mesh_id]};
  // Face normals first: exact whenever one of them separates the shapes or is the contact
  // normal (a pad on a face), and robust where GJK alone missed shallow face contacts
  // (measured: a pad 0.2 mm into a cup wall reported as separate, then pushed through it).
  auto [depth, normal] = least_overlap_axis(m, mesh_id, box, mesh);
  if (!(depth > 0)) return 0;
  // An edge-edge contact can penetrate less than any face normal says: EPA finds it. Its
  // answer counts only when the shapes really overlap by its depth along its normal.
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = box_support;
  ccd.support2 = mesh_support;
  ccd.max_iterations = 100;
  ccd.epa_tolerance = 1e-7;  // m: far below the penetrations that matter (~0.1 mm)
  ccd.dist_tolerance = 1e-9;
  ccd_real_t epa_depth = 0;
  ccd_vec3_t direction, position;  // EPA's position is an average of simplex points: unused
  if (ccdGJKPenetration(&box, &mesh, &ccd, &epa_depth, &direction, &position) == 0) {
    Vec3 epa_normal = from_ccd(&direction);
    if (epa_normal.norm() > 0 && std::isfinite(epa_depth) && epa_depth < depth) {
      epa_normal.normalize();
      if (std::abs(overlap_along(box, mesh, epa_normal) - epa_depth) <= 1e-6 + 0.01 * epa_depth) {
        depth = epa_depth;
        normal = epa_normal;
      }
    }
  }
  contact->dist = -depth;
  // MuJoCo's contact point lies midway between the surfaces; the box face is `depth` inside.
  const std::optional<Vec3> centre = patch_centre(m, mesh_id, box, mesh, normal);
  Vec3 pos;
  if (centre) {
    pos = *centre - 0.5 * depth * normal;
  } else {  // no face patch (an edge or corner contact): the box's deepest point
    ccd_vec3_t n, deepest;
    to_ccd(normal, &n);
    box_support(&box, &n, &deepest);
    pos = from_ccd(&deepest) - 0.5 * depth * normal;
  }
  for (int k = 0; k < 3; ++k) {
    contact->pos[k] = pos[k];
    contact->frame[k] = normal[k];
  }
  mju_zero(contact->frame + 3, 6);  // MuJoCo completes the tangent frame from the normal
  return 1;
}

}  // namespace

void install_box_mesh_collision() {
  static std::once_flag once;
  std::call_once(once, [] {
    mujoco_box_mesh = mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_MESH];
    mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_MESH] = collide_box_mesh;
  });
}

}  // namespace graspflow::sim
