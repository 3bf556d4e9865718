// The Panda hand model: geometry agrees with the documented grasp frame, the fingers open to a
// commanded width, squeeze with the configured force, and hold a box under gravity.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/mesh.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/sim/world.h"
#include "test_support.h"

namespace graspflow::sim {
namespace {

namespace gf = grasp_frame;

// Simulates `seconds` of time; fails the test if MuJoCo reports trouble.
void simulate(WorldData& data, double seconds) {
  const double end = data.simulated_time() + seconds;
  while (data.simulated_time() < end) ASSERT_TRUE(data.step());
}

Vec3 geom_position(const WorldData& data, int geom) {
  return Eigen::Map<const Vec3>(data.data()->geom_xpos + 3 * geom);
}

// A box far away from the hand, so the hand moves freely.
objects::ObjectModel distant_box() {
  objects::ObjectModel box = objects::make_box_object("box", Vec3(0.02, 0.02, 0.02));
  for (auto& part : box.parts)
    for (Vec3& v : part.hull.vertices) v += Vec3(1.0, 1.0, 1.0);
  box.update_mass();
  return box;
}

TEST(PandaHand, PadsSitWhereTheGraspFrameSays) {
  const World world(distant_box(), WorldConfig{});
  WorldData data(world);
  for (double opening : {0.0, 0.013, 0.04}) {
    data.reset(Pose::Identity(), opening);
    const mjModel* m = world.model();
    for (int side = 0; side < 2; ++side) {
      const int g = world.pad_geom[side];
      const Vec3 center = geom_position(data, g);
      const Vec3 half(m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]);
      const double sign = side == 0 ? 1.0 : -1.0;
      EXPECT_NEAR(sign * center.x() - half.x(), opening, 1e-12) << "inner face at the opening";
      EXPECT_NEAR(2 * half.x(), gf::kPadSize.x(), 1e-12);
      EXPECT_NEAR(2 * half.y(), gf::kPadSize.y(), 1e-12);
      EXPECT_NEAR(2 * half.z(), gf::kPadSize.z(), 1e-12);
      EXPECT_NEAR(center.z() - half.z(), gf::kPadBottomZ, 1e-12);
      EXPECT_NEAR(center.y(), 0.0, 1e-12);
      // The documented TCP (pad centre) lies on the pads' height span.
      EXPECT_GT(gf::kTcpZ, center.z() - half.z());
      EXPECT_LT(gf::kTcpZ, center.z() + half.z());
    }
    EXPECT_NEAR(data.finger_width(), 2 * opening, 1e-12);
  }
  const mjModel* m = world.model();
  for (const char* finger : {"left_finger", "right_finger"}) {
    const int body = mj_name2id(m, mjOBJ_BODY, finger);
    EXPECT_NEAR(m->body_pos[3 * body + 2], gf::kFingerMountZ, 1e-12);
  }
  EXPECT_NEAR(m->body_mass[world.hand_body], 0.73, 1e-12);
}

// The corners of box geom g in the world (the hand frame, for a hand at the identity).
std::array<Vec3, 8> box_corners(const WorldData& data, int g) {
  const mjModel* m = data.world().model();
  const Vec3 centre = geom_position(data, g);
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(data.data()->geom_xmat +
                                                                         9 * g);
  const Vec3 half(m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]);
  std::array<Vec3, 8> corners;
  for (int k = 0; k < 8; ++k)
    corners[k] = centre + R * Vec3((k & 1) ? half.x() : -half.x(), (k & 2) ? half.y() : -half.y(),
                                   (k & 4) ? half.z() : -half.z());
  return corners;
}

// Where the finger's inner side is at height z: the least sign * x over the sections of its
// boxes by the plane z (a box's section is the hull of the points where its edges cross it).
double inner_side_x(const WorldData& data, const std::vector<int>& geoms, double sign, double z) {
  double inner = std::numeric_limits<double>::infinity();
  for (int g : geoms) {
    const std::array<Vec3, 8> c = box_corners(data, g);
    for (int a = 0; a < 8; ++a)
      for (int bit : {1, 2, 4}) {
        if (a & bit) continue;
        const Vec3 &p = c[a], &q = c[a | bit];
        if ((p.z() - z) * (q.z() - z) > 0 || p.z() == q.z()) continue;
        inner = std::min(inner, sign * (p + (z - p.z()) / (q.z() - p.z()) * (q - p)).x());
      }
  }
  return inner;
}

// The fingers as built: ACRONYM's gripper collision mesh (franka_gripper_collision_mesh.stl,
// REFERENCE.md section 1), hand frame, fingers at the 0.08 m opening, within 0.5 mm. The old
// finger (a link box and a pad box along the axes) missed a wedge of 0 to 3.6 mm under the pad
// and the outer 10.8 mm of the finger.
TEST(PandaHand, FingersAreTheRealFingerWithinHalfAMillimetre) {
  constexpr double kTolerance = 5e-4;  // m
  const World world(distant_box(), WorldConfig{});
  WorldData data(world);
  data.reset(Pose::Identity(), gf::kMaxFingerOpening);
  const mjModel* m = world.model();
  // Every hand geom that collides is a box: all hand-object contacts are graspflow's exact
  // box-mesh ones (a mesh or another type would fall back to MuJoCo's MPR).
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == world.object_body || m->geom_contype[g] == 0) continue;
    EXPECT_EQ(m->geom_type[g], mjGEOM_BOX) << mj_id2name(m, mjOBJ_GEOM, g);
  }
  for (int f = 0; f < 2; ++f) {
    SCOPED_TRACE(f == 0 ? "left finger" : "right finger");
    const double sign = f == 0 ? 1.0 : -1.0;
    std::vector<int> geoms;
    for (int g = 0; g < m->ngeom; ++g)
      if (m->geom_bodyid[g] == world.finger_body[f]) geoms.push_back(g);
    ASSERT_GT(geoms.size(), 2u) << "the fingertip and the pieces below it";
    // Extents: the union of the boxes' corners.
    Eigen::AlignedBox3d extent;
    for (int g : geoms)
      for (const Vec3& c : box_corners(data, g)) extent.extend(Vec3(sign * c.x(), c.y(), c.z()));
    EXPECT_NEAR(extent.min().x(), 0.0399, kTolerance);
    EXPECT_NEAR(extent.max().x(), 0.0664, kTolerance);
    EXPECT_NEAR(extent.min().y(), -0.0105, kTolerance);
    EXPECT_NEAR(extent.max().y(), 0.0105, kTolerance);
    EXPECT_NEAR(extent.min().z(), 0.0585, kTolerance);
    EXPECT_NEAR(extent.max().z(), 0.1122, kTolerance);
    EXPECT_NEAR(extent.max().z(), gf::kFingertipZ, 1e-9);
    // The fingertip's face (the pad's inner face, facing the other finger): 17.4 x 17.6 mm,
    // centred on the TCP.
    const int pad = world.pad_geom[f];
    EXPECT_EQ(m->geom_bodyid[pad], world.finger_body[f]);
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_pad(
        data.data()->geom_xmat + 9 * pad);
    EXPECT_NEAR(std::abs(R_pad(0, 0)), 1.0, 1e-12)
        << "the pad's face is normal to the closing axis";
    EXPECT_NEAR(2 * m->geom_size[3 * pad + 1], 0.0174, kTolerance);
    EXPECT_NEAR(2 * m->geom_size[3 * pad + 2], 0.0176, kTolerance);
    EXPECT_NEAR(geom_position(data, pad).z(), gf::kTcpZ, 1e-9);
    // The inner side: x 0.0425 at z 0.0585, x 0.0400 over the fingertip (z 0.0946..0.1122), and
    // almost flat between, along the straight line (no wedge missing under the pad).
    EXPECT_NEAR(inner_side_x(data, geoms, sign, 0.0585 + 1e-5), 0.0425, kTolerance);
    for (double z = 0.0947; z < 0.1122; z += 0.001)
      EXPECT_NEAR(inner_side_x(data, geoms, sign, z), 0.0400, kTolerance) << "z " << z;
    for (double z = 0.0586; z < 0.0946; z += 0.001) {
      const double line = 0.0425 + (0.0400 - 0.0425) * (z - 0.0585) / (0.0946 - 0.0585);
      EXPECT_NEAR(inner_side_x(data, geoms, sign, z), line, kTolerance) << "z " << z;
    }
  }
}

// The finger joints are coupled (the real fingers move symmetrically): a finger driven alone
// takes the other along, to 0.1 mm. The coupling, like the hand's weld, is as stiff as the
// config's contacts.
TEST(PandaHand, FingerJointsAreCoupled) {
  WorldConfig config;
  config.physics.contact_timeconst_s = 0.006;
  const World world(distant_box(), config);
  const mjModel* m = world.model();
  const int coupling = mj_name2id(m, mjOBJ_EQUALITY, "finger_coupling");
  ASSERT_GE(coupling, 0);
  EXPECT_EQ(m->eq_type[coupling], mjEQ_JOINT);
  for (int e = 0; e < m->neq; ++e)
    EXPECT_EQ(m->eq_solref[mjNREF * e], 0.006) << mj_id2name(m, mjOBJ_EQUALITY, e);

  // The left servo drives; the right one is made passive (no stiffness, no damping), so the right
  // finger moves only through the coupling.
  mjModel* passive = mj_copyModel(nullptr, m);
  const int right = world.finger_actuator[1];
  passive->actuator_gainprm[mjNGAIN * right] = 0;
  passive->actuator_biasprm[mjNBIAS * right + 1] = 0;
  passive->actuator_biasprm[mjNBIAS * right + 2] = 0;
  mjData* d = mj_makeData(passive);
  WorldData start(world);
  start.reset(Pose::Identity(), 0.0);
  std::copy_n(start.data()->qpos, m->nq, d->qpos);
  std::copy_n(start.data()->mocap_pos, 3 * m->nmocap, d->mocap_pos);
  std::copy_n(start.data()->mocap_quat, 4 * m->nmocap, d->mocap_quat);
  mj_forward(passive, d);
  const int q_left = world.finger_qpos[0], q_right = world.finger_qpos[1];
  double worst = 0;
  for (double target : {0.04, 0.01, 0.03}) {
    d->ctrl[world.finger_actuator[0]] = target;
    for (int s = 0; s < 250; ++s) {  // 0.5 s
      mj_step(passive, d);
      worst = std::max(worst, std::abs(d->qpos[q_left] - d->qpos[q_right]));
    }
    EXPECT_NEAR(d->qpos[q_left], target, 1e-3);
  }
  EXPECT_LT(worst, 1e-4) << "the fingers parted";
  mj_deleteData(d);
  mj_deleteModel(passive);

  // Closing as Franka's gripper does: both fingers together, at the closing speed.
  WorldData data(world);
  data.reset(Pose::Identity(), gf::kMaxFingerOpening);
  data.command_close();
  double opening_at_60ms = 0;
  worst = 0;
  while (data.simulated_time() < 0.12 - 1e-9) {
    ASSERT_TRUE(data.step());
    worst = std::max(worst, std::abs(data.data()->qpos[q_left] - data.data()->qpos[q_right]));
    if (std::abs(data.simulated_time() - 0.06) < 1e-9) opening_at_60ms = data.data()->qpos[q_left];
  }
  const double speed = (opening_at_60ms - data.data()->qpos[q_left]) / 0.06;
  EXPECT_NEAR(speed, config.hand.closing_speed_m_s, 0.05 * config.hand.closing_speed_m_s);
  EXPECT_LT(worst, 1e-4);
}

// Puts the object at p_WO, rotated by q_WO, and computes the contacts.
void place_object(WorldData& data, const Vec3& p_WO, const Eigen::Quaterniond& q_WO) {
  Pose X_WO = Pose::Identity();
  X_WO.linear() = q_WO.toRotationMatrix();
  X_WO.translation() = p_WO;
  data.set_object_pose(X_WO);
  mj_forward(data.world().model(), data.data());
}

// Contacts (within a 0.2 mm margin) between the pad and a cube whose edge crosses the pad's
// vertical edge at `gap_m` (negative: overlapping), the cube tilted so that no face of either
// separates them: only the cross product of the two edges does. The left pad's inner face lies
// at x = 0.04 (open hand at the origin); the crossing point is the pad edge's midpoint, and the
// cube's edge runs across it at 45 degrees in the horizontal plane.
std::vector<mjContact> pad_contacts_with_crossed_cube(double gap_m, Vec3* normal_W) {
  const double a = 0.02;  // m, the cube's side
  WorldConfig config;
  config.physics.contact_margin_m = 0.0002;
  const World world(objects::make_box_object("cube", Vec3(a, a, a)), config);
  WorldData data(world);
  data.reset(Pose::Identity(), 0.04);
  const mjModel* m = world.model();
  const int pad = world.pad_geom[0];
  const Vec3 centre = geom_position(data, pad);
  const Vec3 corner(centre.x() - m->geom_size[3 * pad], centre.y() + m->geom_size[3 * pad + 1],
                    centre.z());
  const Vec3 n = Vec3(-1, 1, 0).normalized();  // out of the pad's edge, between its two faces
  const Vec3 d = Vec3::UnitZ().cross(n);       // the cube's edge
  Eigen::Matrix3d R_WO;
  R_WO << d, (n + Vec3::UnitZ()).normalized(), (n - Vec3::UnitZ()).normalized();
  const Vec3 p_WO = corner + (gap_m + a / std::sqrt(2.0)) * n;  // the cube's edge at the gap
  mjData* raw = data.data();
  place_object(data, p_WO, Eigen::Quaterniond(R_WO));
  // No face normal of either box separates them (else this tests nothing new).
  const Vec3 half_pad(m->geom_size[3 * pad], m->geom_size[3 * pad + 1], m->geom_size[3 * pad + 2]);
  for (const Vec3& axis : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ()),
                           Vec3(R_WO.col(0)), Vec3(R_WO.col(1)), Vec3(R_WO.col(2))}) {
    const double pad_radius = half_pad.dot(axis.cwiseAbs());
    const double cube_radius = 0.5 * a * (R_WO.transpose() * axis).cwiseAbs().sum();
    EXPECT_LT(std::abs(axis.dot(p_WO - centre)), pad_radius + cube_radius - 1e-3)
        << "a face axis separates the shapes";
  }
  *normal_W = n;
  std::vector<mjContact> contacts;
  for (int c = 0; c < raw->ncon; ++c) {
    EXPECT_TRUE(raw->contact[c].geom1 == pad || raw->contact[c].geom2 == pad)
        << "only the pad is near the cube";
    contacts.push_back(raw->contact[c]);
  }
  return contacts;
}

TEST(PandaHand, CrossedEdgesTouchOnlyWhenTheyMeet) {
  // Separating axes over face normals alone called this pair 1 mm apart a contact, which took
  // the squeeze and vanished the next step (measured on mug walls).
  Vec3 n;
  EXPECT_TRUE(pad_contacts_with_crossed_cube(0.001, &n).empty());
  for (double gap : {1e-4, -3e-4}) {  // inside the 0.2 mm contact margin; overlapping
    const std::vector<mjContact> contacts = pad_contacts_with_crossed_cube(gap, &n);
    ASSERT_EQ(contacts.size(), 1u) << "gap " << gap;
    EXPECT_NEAR(contacts[0].dist, gap, 1e-6);
    // From the pad (MuJoCo's geom1, the box) towards the cube, along the crossing's normal.
    EXPECT_NEAR(Eigen::Map<const Vec3>(contacts[0].frame).dot(n), 1.0, 1e-6);
  }
}

// The separating-axis test done the slow, obvious way: every candidate axis (the box's face
// normals, the hull's face normals, every box edge x hull edge cross product, both directions)
// and both shapes projected whole onto it. Returns the least overlap (the penetration depth
// when positive).
double brute_force_least_overlap(const Vec3& p_box, const Eigen::Matrix3d& R_box, const Vec3& half,
                                 const std::vector<Vec3>& hull_W,
                                 const objects::TriangleMesh& hull_M,
                                 const Eigen::Matrix3d& R_hull) {
  std::vector<Vec3> axes;
  std::vector<Vec3> hull_edges;
  for (int k = 0; k < 3; ++k) axes.push_back(R_box.col(k));
  for (std::size_t t = 0; t < hull_M.triangles.size(); ++t) {
    axes.push_back(R_hull * objects::triangle_normal(hull_M, static_cast<int>(t)));
    for (int e = 0; e < 3; ++e)
      hull_edges.push_back(R_hull * (hull_M.vertices[hull_M.triangles[t][(e + 1) % 3]] -
                                     hull_M.vertices[hull_M.triangles[t][e]]));
  }
  for (const Vec3& e : hull_edges)
    for (int k = 0; k < 3; ++k)
      if (const Vec3 axis = R_box.col(k).cross(e); axis.norm() > 1e-9 * e.norm())
        axes.push_back(axis.normalized());
  double least = std::numeric_limits<double>::infinity();
  for (const Vec3& n : axes) {
    const double centre = n.dot(p_box), radius = (R_box.transpose() * n).cwiseAbs().dot(half);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& v : hull_W) {
      lo = std::min(lo, n.dot(v));
      hi = std::max(hi, n.dot(v));
    }
    least = std::min({least, centre + radius - lo, hi - (centre - radius)});
  }
  return least;
}

TEST(PandaHand, PadContactDepthsMatchTheBruteForceSeparatingAxisTest) {
  // Random convex parts (a few corners, or a round hull of 64 vertices) at random poses across
  // the left pad: the collider's depth must be the least overlap over every axis, and it must
  // report a contact exactly when the shapes overlap.
  Rng rng(2024, {1});
  int touching = 0, apart = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Vec3> points;
    const int count = trial % 3 == 0 ? 400 : 6 + static_cast<int>(rng.uniform(0, 20));
    for (int i = 0; i < count; ++i) {
      Vec3 p(rng.normal(), rng.normal(), rng.normal());
      if (trial % 3 == 0) p.normalize();  // round: points on a sphere
      points.push_back(0.012 * p);
    }
    objects::ObjectModel part;
    part.name = "part";
    part.parts.push_back({"body_0", "body", objects::convex_hull(points)});
    if (trial % 3 == 0) {  // as imports cap their parts
      std::vector<Vec3> capped(part.parts[0].hull.vertices.begin(),
                               part.parts[0].hull.vertices.begin() + 64);
      part.parts[0].hull = objects::convex_hull(capped);
    }
    part.update_mass();
    const World world(part, WorldConfig{});
    WorldData data(world);
    data.reset(Pose::Identity(), 0.04);
    const mjModel* m = world.model();
    mjData* raw = data.data();
    const int pad = world.pad_geom[0];
    const Vec3 pad_centre = geom_position(data, pad);
    // The part's centre near the pad's inner face, at a random rotation.
    Eigen::Quaterniond rotation(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    rotation.normalize();
    const Vec3 offset(-m->geom_size[3 * pad] - rng.uniform(0.0, 0.02), rng.uniform(-0.012, 0.012),
                      rng.uniform(-0.012, 0.012));
    place_object(data, pad_centre + offset, rotation);

    const int object_geom = m->body_geomadr[world.object_body];
    const Eigen::Matrix3d R_box =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(raw->geom_xmat + 9 * pad);
    const Eigen::Matrix3d R_hull = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        raw->geom_xmat + 9 * object_geom);
    const Vec3 p_hull = Eigen::Map<const Vec3>(raw->geom_xpos + 3 * object_geom);
    // The hull as MuJoCo holds it: its vertices in the geom frame (about the centroid).
    const int mesh = m->geom_dataid[object_geom];
    objects::TriangleMesh hull_M;
    for (int v = 0; v < m->mesh_vertnum[mesh]; ++v) {
      const float* x = m->mesh_vert + 3 * (m->mesh_vertadr[mesh] + v);
      hull_M.vertices.emplace_back(x[0], x[1], x[2]);
    }
    for (int f = 0; f < m->mesh_facenum[mesh]; ++f) {
      const int* x = m->mesh_face + 3 * (m->mesh_faceadr[mesh] + f);
      hull_M.triangles.emplace_back(x[0], x[1], x[2]);
    }
    std::vector<Vec3> hull_W;
    for (const Vec3& v : hull_M.vertices) hull_W.push_back(p_hull + R_hull * v);
    const Vec3 half(m->geom_size[3 * pad], m->geom_size[3 * pad + 1], m->geom_size[3 * pad + 2]);
    const double expected =
        brute_force_least_overlap(pad_centre, R_box, half, hull_W, hull_M, R_hull);

    std::vector<double> depths;
    for (int c = 0; c < raw->ncon; ++c)
      if (raw->contact[c].geom1 == pad && raw->contact[c].geom2 == object_geom)
        depths.push_back(-raw->contact[c].dist);
    if (std::abs(expected) < 1e-9) continue;  // touching within rounding: either is right
    if (expected > 0) {
      ++touching;
      ASSERT_EQ(depths.size(), 1u) << "trial " << trial << ": overlap " << expected;
      EXPECT_NEAR(depths[0], expected, 1e-9) << "trial " << trial;
    } else {
      ++apart;
      EXPECT_TRUE(depths.empty()) << "trial " << trial << ": apart by " << -expected;
    }
  }
  EXPECT_GT(touching, 80) << "apart " << apart;
  EXPECT_GT(apart, 80) << "touching " << touching;
}

TEST(PandaHand, ContactImpedanceOutsideMuJoCosRangeIsRefused) {
  WorldConfig config;
  config.physics.contact_solimp = {0.995, 1.5, 0.0005, 0.5, 2.0};
  ASSERT_THROW_MESSAGE(const World world(distant_box(), config), "contact_solimp");  // dmax 1.5
}

TEST(PandaHand, FingersGoToTheCommandedWidthAndClose) {
  const World world(distant_box(), WorldConfig{});
  WorldData data(world);
  data.reset(Pose::Identity(), 0.04);
  EXPECT_NEAR(data.finger_width(), gf::kMaxWidth, 1e-9);
  data.command_finger_opening(0.015);
  simulate(data, 0.5);
  EXPECT_NEAR(data.finger_width(), 0.03, 5e-4);
  data.command_close();
  simulate(data, 0.5);
  EXPECT_LT(data.finger_width(), 1e-3);
  data.command_finger_opening(0.04);
  simulate(data, 0.5);
  EXPECT_NEAR(data.finger_width(), gf::kMaxWidth, 5e-4);
}

// A box centred between the pads at the pad height.
objects::ObjectModel box_between_pads(double width_m, double mass_kg) {
  const Vec3 size(width_m, 0.04, 0.04);
  objects::ObjectModel box = objects::make_box_object("held_box", size, mass_kg / size.prod());
  for (auto& part : box.parts)
    for (Vec3& v : part.hull.vertices) v.z() += gf::kTcpZ;
  box.update_mass();
  return box;
}

TEST(PandaHand, SqueezesWithTheConfiguredGripForce) {
  for (double grip_force : {70.0, 120.0}) {
    WorldConfig config;
    config.hand.grip_force_n = grip_force;
    const World world(box_between_pads(0.04, 0.2), config);
    WorldData data(world);
    data.reset(Pose::Identity(), 0.04);
    data.command_close();
    simulate(data, 0.4);
    for (int pad = 0; pad < 2; ++pad) {
      double force = 0;
      ASSERT_TRUE(data.pad_touches_object(pad, &force));
      EXPECT_NEAR(force, grip_force, 0.03 * grip_force) << "pad " << pad;
    }
    // Stiff contacts: the pads stop within half a millimetre of the box's faces.
    EXPECT_NEAR(data.finger_width(), 0.04, 5e-4);
  }
}

// Gravity pulls the box out of the fingertips (approach axis pointing down); it must creep less
// than 1 mm in 2 s (REFERENCE.md section 4).
TEST(PandaHand, HeldBoxCreepsLessThanOneMillimetreUnderGravity) {
  WorldConfig config;
  config.physics.gravity_m_s2 = {0.0, 0.0, -9.81};
  const World world(box_between_pads(0.04, 0.2), config);
  WorldData data(world);
  // The object starts at the world origin frame; a hand turned upside down about x puts the box
  // below the palm, so gravity acts along the approach axis.
  Pose X_WG = Pose::Identity();
  X_WG.linear() = Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitX()).toRotationMatrix();
  // Keep the box where it is in the hand: flip the object with the hand. The fingers start
  // 1 mm off the box so they grip it before gravity pulls it away.
  data.reset(X_WG, 0.021);
  mjData* d = data.data();
  Pose X_WO = Pose::Identity();
  X_WO.linear() = X_WG.linear();
  data.set_object_pose(X_WO);
  mj_forward(world.model(), d);
  data.command_close();
  simulate(data, 0.5);
  ASSERT_TRUE(data.pad_touches_object(0) && data.pad_touches_object(1));
  const Vec3 start = (data.hand_pose().inverse() * data.object_pose()).translation();
  simulate(data, 2.0);
  const Vec3 end = (data.hand_pose().inverse() * data.object_pose()).translation();
  const double creep_m = (end - start).norm();
  RecordProperty("creep_mm", std::to_string(creep_m * 1e3));
  std::printf("held 0.2 kg box creep over 2 s: %.4f mm\n", creep_m * 1e3);
  EXPECT_LT(creep_m, 1e-3);
  EXPECT_TRUE(data.pad_touches_object(0) && data.pad_touches_object(1));
}

// A free box off the hand's centre: the left finger reaches it first and, coupled to the right
// one, pushes it along until the right finger touches it too; then each finger squeezes it with
// the grip force, and it ends centred between them.
TEST(PandaHand, ABoxOneFingerReachesFirstIsPushedUntilBothSqueezeIt) {
  constexpr double kOffset = 0.008;  // m, towards the left finger
  objects::ObjectModel box = box_between_pads(0.03, 0.05);
  for (auto& part : box.parts)
    for (Vec3& v : part.hull.vertices) v.x() += kOffset;
  box.update_mass();
  const World world(box, WorldConfig{});
  WorldData data(world);
  data.reset(Pose::Identity(), gf::kMaxFingerOpening);
  data.command_close();
  bool left_first = false, touched = false;
  while (data.simulated_time() < 0.5) {
    ASSERT_TRUE(data.step());
    if (!touched && (data.finger_touches_object(0) || data.finger_touches_object(1))) {
      touched = true;
      left_first = data.finger_touches_object(0) && !data.finger_touches_object(1);
    }
  }
  EXPECT_TRUE(left_first);
  for (int pad = 0; pad < 2; ++pad) {
    double force = 0;
    ASSERT_TRUE(data.pad_touches_object(pad, &force)) << "pad " << pad;
    EXPECT_NEAR(force, world.config().hand.grip_force_n, 0.03 * world.config().hand.grip_force_n)
        << "pad " << pad;
  }
  const mjData* d = data.data();
  EXPECT_NEAR(d->qpos[world.finger_qpos[0]], 0.015, 5e-4);
  EXPECT_NEAR(d->qpos[world.finger_qpos[1]], 0.015, 5e-4);
  const Vec3 centre_G =
      data.hand_pose().inverse() * data.object_pose() * Vec3(kOffset, 0, gf::kTcpZ);
  EXPECT_NEAR(centre_G.x(), 0.0, 5e-4) << "pushed to the middle";
}

// A pad on a face pushes where the patch's area is, at its area centroid. Here the patch is a
// trapezoid: the pad's face over a part whose top edge runs slanted across it, 2 mm above the
// pad's lower edge at one side and 12 mm at the other. Its vertex average (the contact point
// before) lies on the pad's centre line, 2.1 mm beside the area centroid.
TEST(PandaHand, PadContactActsAtThePatchsAreaCentroid) {
  const double x_face = gf::kMaxFingerOpening;  // the left pad's inner face, hand open
  const double w = gf::kPadSize.y() / 2, z0 = gf::kPadBottomZ;
  const double h0 = 0.002, h1 = 0.012;  // the patch's height at y = -w and at y = +w
  const double depth = 2e-4;            // the part's face this far into the pad
  auto top = [&](double y) { return z0 + h0 + (h1 - h0) * (y + w) / (2 * w); };
  // A prism along x, reaching 5 mm beyond the pad's sides and 10 mm below it.
  std::vector<Vec3> points;
  for (double x : {x_face + depth - 0.02, x_face + depth})
    for (double y : {-w - 0.005, w + 0.005}) {
      points.emplace_back(x, y, z0 - 0.01);
      points.emplace_back(x, y, top(y));
    }
  objects::ObjectModel part;
  part.name = "slanted";
  part.parts.push_back({"body_0", "body", objects::convex_hull(points)});
  part.update_mass();
  const World world(part, WorldConfig{});
  WorldData data(world);
  data.reset(Pose::Identity(), gf::kMaxFingerOpening);
  std::vector<mjContact> contacts;
  for (int c = 0; c < data.data()->ncon; ++c)
    if (data.data()->contact[c].geom1 == world.pad_geom[0])
      contacts.push_back(data.data()->contact[c]);
  ASSERT_EQ(contacts.size(), 1u);
  // The trapezoid y in [-w, w], z from z0 to top(y), by hand: area 2w (h0 + h1) / 2.
  const double y_centroid = w * (h1 - h0) / (3 * (h0 + h1));
  const double z_centroid = z0 + (h0 * h0 + h0 * h1 + h1 * h1) / (3 * (h0 + h1));
  ASSERT_GT(y_centroid, 2e-3) << "the vertex average (y = 0) would pass";
  EXPECT_NEAR(contacts[0].pos[0], x_face + depth / 2, 1e-6) << "midway between the surfaces";
  EXPECT_NEAR(contacts[0].pos[1], y_centroid, 1e-6);
  EXPECT_NEAR(contacts[0].pos[2], z_centroid, 1e-6);
  EXPECT_NEAR(contacts[0].dist, -depth, 1e-6);
}

// world.hand.pad_friction was removed (hand-object contacts take the object's friction: its
// geoms have contact priority). Configs stored with it (every dataset.json and shard labeled
// before) still load; a key never known still fails; the key is written no more.
TEST(PandaHand, RetiredPadFrictionStillLoadsAndIsWrittenNoMore) {
  LabelConfig config;
  load_config_text("world:\n  hand:\n    pad_friction: 1\n    grip_force_n: 60\n", "old.yaml",
                   config);
  EXPECT_EQ(config.world.hand.grip_force_n, 60);
  EXPECT_THROW_MESSAGE(
      load_config_text("world:\n  hand:\n    pad_frictoin: 1\n", "typo.yaml", config),
      "typo.yaml:3", "unknown key 'world.hand.pad_frictoin'");
  EXPECT_EQ(config_to_yaml(LabelConfig{}).find("pad_friction"), std::string::npos);
}

}  // namespace
}  // namespace graspflow::sim
