// The Panda hand model: geometry agrees with the documented grasp frame, the fingers open to a
// commanded width, squeeze with the configured force, and hold a box under gravity.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/mesh.h"
#include "graspflow/objects/primitives.h"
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

}  // namespace
}  // namespace graspflow::sim
