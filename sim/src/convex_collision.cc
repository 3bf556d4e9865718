#include "convex_collision.h"

#include <ccd/ccd.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <limits>
#include <mutex>
#include <optional>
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

// The polygon part of `polygon` inside the convex mesh (Sutherland-Hodgman against each face's
// plane; the geom frame's origin is the mesh's centroid, inside it).
std::vector<Vec3> clip_to_mesh(std::vector<Vec3> polygon, const mjModel* m, int mesh_id,
                               const Mesh& mesh) {
  const int* faces = m->mesh_face + 3 * m->mesh_faceadr[mesh_id];
  std::vector<Vec3> kept;
  for (int f = 0; f < m->mesh_facenum[mesh_id] && !polygon.empty(); ++f) {
    auto vertex = [&](int k) {
      const float* v = mesh.vertices + 3 * faces[3 * f + k];
      return Vec3(v[0], v[1], v[2]);
    };
    const Vec3 a = vertex(0);
    Vec3 n_M = (vertex(1) - a).cross(vertex(2) - a);
    if (!(n_M.norm() > 0)) continue;
    if (n_M.dot(a) < 0) n_M = -n_M;
    const Vec3 n_W = mesh.pose.R_W * n_M.normalized();
    const double offset = n_W.dot(mesh.pose.p_W + mesh.pose.R_W * a);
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

mjfCollision mujoco_box_mesh = nullptr;

// MuJoCo orders a pair by geom type, so g1 is the box and g2 the mesh; the normal points from
// g1 to g2 and a negative dist is a penetration.
int collide_box_mesh(const mjModel* m, const mjData* d, mjContact* contact, int g1, int g2,
                     mjtNum margin) {
  if (margin > 0) return mujoco_box_mesh(m, d, contact, g1, g2, margin);
  const Box box{Placed(d, g1), Vec3(m->geom_size[3 * g1], m->geom_size[3 * g1 + 1],
                                    m->geom_size[3 * g1 + 2])};
  const int mesh_id = m->geom_dataid[g2];
  const Mesh mesh{Placed(d, g2), m->mesh_vert + 3 * m->mesh_vertadr[mesh_id],
                  m->mesh_vertnum[mesh_id]};
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = box_support;
  ccd.support2 = mesh_support;
  ccd.max_iterations = 100;
  ccd.epa_tolerance = 1e-7;  // m: far below the penetrations that matter (~0.1 mm)
  ccd.dist_tolerance = 1e-9;
  ccd_real_t depth = 0;
  ccd_vec3_t direction, position;
  if (ccdGJKPenetration(&box, &mesh, &ccd, &depth, &direction, &position) != 0) return 0;
  Vec3 normal = from_ccd(&direction);
  if (!(normal.norm() > 0) || !std::isfinite(depth)) return 0;
  normal.normalize();
  contact->dist = -depth;
  // MuJoCo's contact point lies midway between the surfaces; the box face is `depth` inside.
  const std::optional<Vec3> centre = patch_centre(m, mesh_id, box, mesh, normal);
  const Vec3 pos = centre ? *centre - 0.5 * depth * normal : from_ccd(&position);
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
