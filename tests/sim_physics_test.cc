// Physics acceptance: cases whose answer follows from statics by hand, on objects built for the
// purpose (a 13 g thin-walled cup, a 5 mm plate, a light box, friction wedges), at the default
// protocol. Each must-hold grasp has the pads fully on parallel faces and needs at least 10x
// less friction than the grip gives; each must-drop grasp cannot be held by any friction the
// object has. Nothing here is tuned to the simulator: the thresholds are the physics'.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/mesh.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/sim/shake_test.h"
#include "sim_fixture.h"

namespace graspflow::sim {
namespace {

namespace gf = grasp_frame;
constexpr double kPi = std::numbers::pi;

// Grasp frame with closing axis `x_O`, approach `z_O` and the pad centre (TCP) at `tcp_O`.
Pose grasp(const Vec3& x_O, const Vec3& z_O, const Vec3& tcp_O) {
  Pose X_OG = Pose::Identity();
  X_OG.linear().col(0) = x_O.normalized();
  X_OG.linear().col(2) = z_O.normalized();
  X_OG.linear().col(1) = X_OG.linear().col(2).cross(X_OG.linear().col(0));
  X_OG.translation() = tcp_O - gf::kTcpZ * X_OG.linear().col(2);
  return X_OG;
}

// The deepest pad penetration over a trial, from MuJoCo's contact distances.
struct PenetrationProbe : TrialObserver {
  double max_penetration_m = 0;
  void on_step(const WorldData& data, TrialPhase, int) override {
    const mjData* d = data.data();
    const auto& pads = data.world().pad_geom;
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& contact = d->contact[c];
      const bool pad = contact.geom1 == pads[0] || contact.geom1 == pads[1] ||
                       contact.geom2 == pads[0] || contact.geom2 == pads[1];
      if (pad) max_penetration_m = std::max(max_penetration_m, -contact.dist);
    }
  }
};

struct Trial {
  TrialResult result;
  double max_penetration_m = 0;
};

Trial label(const objects::ObjectModel& object, const Pose& X_OG) {
  GraspSim sim(object);
  PenetrationProbe probe;
  Trial trial;
  trial.result = sim.label(X_OG, &probe);
  trial.max_penetration_m = probe.max_penetration_m;
  return trial;
}

// The cup of the label-fidelity case: ShapeNet-mug-like, 13 g at a 3 mm wall.
constexpr double kCupRadius = 0.04, kCupHeight = 0.09, kWall = 0.003;
constexpr int kCupSides = 32;
objects::ObjectModel thin_cup(double mass_kg) {
  return objects::make_cup_object("cup", kCupRadius, kCupHeight, kWall, kWall, kCupSides, mass_kg);
}

// Top-down rim grasp on the wall segment centred at `azimuth`, pads `depth_m` below the rim:
// one pad inside the cup, one outside, both flat on the wall's faces.
Pose rim_grasp(double azimuth, double depth_m) {
  const double apothem = kCupRadius * std::cos(kPi / kCupSides);
  const Vec3 radial(std::cos(azimuth), std::sin(azimuth), 0);
  return grasp(radial, -Vec3::UnitZ(),
               (apothem - kWall / 2) * radial + Vec3(0, 0, kCupHeight - depth_m));
}

void expect_held_cleanly(const Trial& trial, double thickness_m, const std::string& what) {
  EXPECT_EQ(trial.result.outcome, Outcome::kHeld)
      << what << ": " << outcome_name(trial.result.outcome);
  EXPECT_LT(trial.max_penetration_m, 1e-3) << what << ": pads sink into the object";
  EXPECT_NEAR(trial.result.final_width_m, thickness_m, 1e-3) << what << ": width != thickness";
}

// Friction needed (forward shake: 2 pi^2 A / T^2 ~ 3.2 g on 13 g = 0.4 N; pitch: ~0.01 N m)
// is 100x below what two pads at 70 N with friction 1 give (140 N, 0.7 N m of torsion).
TEST(PhysicsAcceptance, ThinCupHeldAtItsRimAtEveryAzimuth) {
  for (double mass_kg : {0.013, 0.13}) {
    const objects::ObjectModel cup = thin_cup(mass_kg);
    for (int k = 0; k < 4; ++k)
      for (double depth : {0.012, 0.03}) {
        const Trial trial = label(cup, rim_grasp(k * kPi / 2, depth));
        const std::string what =
            fmt::format("{} g cup, azimuth {} deg, {} mm deep", mass_kg * 1e3, k * 90, depth * 1e3);
        expect_held_cleanly(trial, kWall, what);
        EXPECT_LT(trial.result.closing_linear_m, 0.01) << what << ": moved while closing";
      }
  }
}

TEST(PhysicsAcceptance, CentredGraspAcrossALightCupBarelyMovesIt) {
  const double radius = 0.03;
  const objects::ObjectModel cup =
      objects::make_cup_object("cup", radius, kCupHeight, kWall, kWall, kCupSides, 0.013);
  const double apothem = radius * std::cos(kPi / kCupSides);
  // From the side at half height, closing across the body along y (flat faces at +-90 deg).
  const Trial trial = label(cup, grasp(Vec3::UnitY(), -Vec3::UnitX(), Vec3(0, 0, kCupHeight / 2)));
  expect_held_cleanly(trial, 2 * apothem, "cup body");
  EXPECT_LT(trial.result.closing_linear_m, 0.01);
  EXPECT_LT(trial.result.closing_angular_rad, 0.05);
}

TEST(PhysicsAcceptance, PlateHeldAtItsEdge) {
  objects::ObjectModel plate = objects::make_box_object("plate", Vec3(0.15, 0.15, 0.005));
  objects::set_object_mass(plate, 0.1);
  // Approaching the edge at x = 0.075 along -x, closing across the 5 mm thickness, pads 12 mm
  // onto the plate. Pitch about the plate's normal through the pads: I ~ 9e-4 kg m^2 at
  // 165 rad/s^2 = 0.15 N m, against 0.7 N m of torsional friction.
  const Trial trial = label(plate, grasp(Vec3::UnitZ(), -Vec3::UnitX(), Vec3(0.075 - 0.012, 0, 0)));
  expect_held_cleanly(trial, 0.005, "plate edge");
}

TEST(PhysicsAcceptance, ThinLightRodHeldAcrossItsMiddle) {
  // A 6 mm, 2 g, 10 cm rod along z, closed across from the side. Forward shake: 3.2 g on 2 g is
  // 0.06 N; pitch about the pads' axis: I = m L^2 / 12 = 1.7e-6 kg m^2 at 165 rad/s^2 is
  // 3e-4 N m; against 140 N of friction and 0.7 N m of torsion.
  objects::ObjectModel rod = objects::make_cylinder_object("rod", 0.003, 0.1, 16);
  objects::set_object_mass(rod, 0.002);
  const Trial trial = label(rod, grasp(Vec3::UnitX(), -Vec3::UnitY(), Vec3::Zero()));
  expect_held_cleanly(trial, 0.006, "rod middle");
  EXPECT_LT(trial.result.closing_linear_m, 0.01) << "moved while closing";
}

TEST(PhysicsAcceptance, LightBoxHeldWithItsWidth) {
  for (double mass_kg : {0.019, 0.2}) {
    objects::ObjectModel box = objects::make_box_object("box", Vec3(0.05, 0.05, 0.05));
    objects::set_object_mass(box, mass_kg);
    const Trial trial = label(box, grasp(Vec3::UnitX(), -Vec3::UnitZ(), Vec3(0, 0, 0.01)));
    expect_held_cleanly(trial, 0.05, fmt::format("{} g box", mass_kg * 1e3));
    EXPECT_LT(trial.result.closing_linear_m, 0.001);
  }
}

// A prism whose two faces meet the closing axis at 45 degrees, narrowing towards the palm.
// Squeezed, each face pushes the object towards the fingertips with the same force it presses
// on the pad: it stays only if the friction coefficient exceeds tan 45 = 1.
objects::ObjectModel wedge(double friction) {
  objects::ObjectModel object;
  object.name = "wedge";
  object.friction = friction;
  std::vector<Vec3> points;
  // In the object frame, seen by a top-down grasp: base 0.04 wide at z = -0.0095 (towards the
  // fingertips), 2 mm wide top at z = +0.0095 (towards the palm): faces at 45 degrees, all
  // within the pads' height.
  for (double y : {-0.02, 0.02}) {
    points.push_back(objects::round_to_file_precision(Vec3(-0.02, y, -0.0095)));
    points.push_back(objects::round_to_file_precision(Vec3(0.02, y, -0.0095)));
    points.push_back(objects::round_to_file_precision(Vec3(-0.001, y, 0.0095)));
    points.push_back(objects::round_to_file_precision(Vec3(0.001, y, 0.0095)));
  }
  object.parts.push_back({"body_0", "body", objects::convex_hull(points)});
  objects::set_object_mass(object, 0.05);
  return object;
}

TEST(PhysicsAcceptance, WedgeSqueezedOutBelowTheFrictionItNeedsAndHeldAbove) {
  // Pads centred on the two 45-degree faces.
  const Pose X_OG = grasp(Vec3::UnitX(), -Vec3::UnitZ(), Vec3::Zero());
  const Trial slippery = label(wedge(0.5), X_OG);
  EXPECT_EQ(slippery.result.outcome, Outcome::kDropped) << outcome_name(slippery.result.outcome);
  const Trial grippy = label(wedge(1.5), X_OG);
  EXPECT_EQ(grippy.result.outcome, Outcome::kHeld) << outcome_name(grippy.result.outcome);
}

TEST(PhysicsAcceptance, PadsBeyondTheEdgeHoldNothing) {
  // The fingertips end 3 mm above the rim: the pads cannot squeeze it.
  const objects::ObjectModel cup = thin_cup(0.013);
  const double tip_below_tcp = gf::kPadBottomZ + gf::kPadSize.z() - gf::kTcpZ;
  const Trial above_rim = label(cup, rim_grasp(0, -tip_below_tcp - 0.003));
  EXPECT_FALSE(above_rim.result.held()) << outcome_name(above_rim.result.outcome);
  // The plate's edge likewise, 3 mm short of the pads.
  objects::ObjectModel plate = objects::make_box_object("plate", Vec3(0.15, 0.15, 0.005));
  objects::set_object_mass(plate, 0.1);
  const double tcp_x = 0.075 + tip_below_tcp + 0.003;
  const Trial beyond = label(plate, grasp(Vec3::UnitZ(), -Vec3::UnitX(), Vec3(tcp_x, 0, 0)));
  EXPECT_FALSE(beyond.result.held()) << outcome_name(beyond.result.outcome);
}

// At these loads friction, not inertia, decides: a tenfold heavier mug must keep its labels
// wherever the contact is resolved cleanly (pads less than 1 mm in the object). Trials where a
// pad sinks deeper while closing are counted apart: there the label reflects the contact
// resolution, not the physics. Measured: 0 flips in 127 clean trials; 53 of 180 mug trials
// are not clean (a pad more than 1 mm in for a few steps while closing on part edges and
// seams: 115 were clean with the fingers as two boxes, 93 before the exact separating axes and
// the finger drive), which the bound below guards against getting worse; the goal is all of
// them.
TEST(PhysicsAcceptance, TopDownAntipodalGraspsOnLightBuiltInMugsHold) {
  // ACRONYM's FleX shake test holds 82 % of the top-down antipodal grasps (approach within 60
  // degrees of straight down) on a 13 g ShapeNet mug; those grasps pinch the rim or a wall with
  // the pads on opposite faces. Before the exact separating axes and the finger drive, we held
  // 11 % here: the fingers went through the wall and crossed.
  CandidateConfig antipodal;
  antipodal.antipodal_fraction = 1.0;
  int trials = 0, held = 0, crossed = 0, deep = 0;
  for (int instance = 0; instance < 3; ++instance) {
    objects::ObjectModel mug = objects::generate_object("mug", instance, 1);
    objects::set_object_mass(mug, 0.013);
    GraspSim sim(mug);
    const CandidateGenerator generator(mug, antipodal);
    int taken = 0;
    for (std::uint64_t i = 0; taken < 20 && i < 2000; ++i) {
      const Pose X_OG = generator.candidate(11, instance, i).X_OG;
      if (X_OG.linear().col(2).dot(-Vec3::UnitZ()) < std::cos(kPi / 3)) continue;
      if (sim.checker.check(X_OG) != GeometricVerdict::kClear) continue;
      PenetrationProbe probe;
      const TrialResult result = sim.test.run(sim.data, X_OG, &probe);
      ++taken;
      held += result.held();
      crossed += result.final_width_m <= 0;
      deep += probe.max_penetration_m > 1.5e-3;
    }
    trials += taken;
  }
  RecordProperty("trials", trials);
  RecordProperty("held", held);
  RecordProperty("deep", deep);
  EXPECT_EQ(trials, 60);
  EXPECT_GE(held, 0.7 * trials) << held << " of " << trials << " held";
  EXPECT_EQ(crossed, 0) << "fingers ended past each other";
  // 6 of 60 before the object's body frame moved to its centre of mass (the same physics in
  // exact arithmetic; the count follows the trajectories' last bits), 8 of 60 since.
  EXPECT_LE(deep, 0.15 * trials) << "pads more than 1.5 mm inside the wall";
}

TEST(PhysicsAcceptance, TenfoldMassFlipsFewLabelsOnBuiltInMugs) {
  int trials = 0, clean = 0, flips = 0, held = 0;
  CandidateConfig candidates;
  for (int instance = 0; instance < 3; ++instance) {
    objects::ObjectModel light = objects::generate_object("mug", instance, 1);
    objects::set_object_mass(light, 0.013);
    objects::ObjectModel heavy = light;
    objects::set_object_mass(heavy, 0.13);
    const World light_world(light, WorldConfig{}), heavy_world(heavy, WorldConfig{});
    const GraspChecker checker(light_world);
    const ShakeTest test(ShakeConfig{});
    WorldData light_data(light_world), heavy_data(heavy_world);
    const CandidateGenerator generator(light, candidates);
    for (std::uint64_t i = 0; trials < 60 * (instance + 1) && i < 2000; ++i) {
      const Pose X_OG = generator.candidate(7, instance, i).X_OG;
      if (checker.check(X_OG) != GeometricVerdict::kClear) continue;
      PenetrationProbe light_probe, heavy_probe;
      const bool a = test.run(light_data, X_OG, &light_probe).held();
      const bool b = test.run(heavy_data, X_OG, &heavy_probe).held();
      ++trials;
      if (std::max(light_probe.max_penetration_m, heavy_probe.max_penetration_m) > 1e-3) continue;
      ++clean;
      held += a;
      flips += a != b;
    }
  }
  RecordProperty("trials", trials);
  RecordProperty("clean", clean);
  RecordProperty("flips", flips);
  RecordProperty("held_13g", held);

  EXPECT_EQ(trials, 180);
  EXPECT_GE(clean, 0.55 * trials) << "pads sink more than 1 mm in more trials than before";
  EXPECT_LE(flips, 0.05 * clean) << flips << " of " << clean << " labels flip";
  EXPECT_GT(held, 0.2 * clean) << "too few held grasps for the comparison to mean anything";
}

}  // namespace
}  // namespace graspflow::sim

namespace graspflow::sim {
namespace {

// Success is "object in gripper", and the optional limits are at the centre of mass: where a
// mesh keeps its modelling origin does not matter. ShapeNet meshes keep theirs (ACRONYM's table
// has it 3.0 m from its geometry); under protocol 1, which judged the origin's motion, a cup
// imported with its origin 3.3 m away flipped 168 of 240 labels.
TEST(PhysicsAcceptance, LabelsDoNotDependOnWhereTheMeshOriginIs) {
  const Pose X_O2O = Pose(Eigen::Translation3d(2.0, -2.0, 1.0));  // the origin 3 m away
  int labeled = 0, shaken = 0, held = 0;
  for (const char* category : {"mug", "hammer", "bottle", "spatula", "box"}) {
    const objects::ObjectModel object = objects::generate_object(category, 0, 1);
    objects::ObjectModel far = object;
    for (objects::ConvexPart& part : far.parts) part.hull = part.hull.transformed(X_O2O);
    far.update_mass();
    ASSERT_NEAR((far.mass.com - X_O2O * object.mass.com).norm(), 0, 1e-9);
    GraspSim near_sim(object), far_sim(far);
    const CandidateGenerator generator(object, CandidateConfig{});
    int category_shaken = 0;
    for (std::uint64_t i = 0; category_shaken < 45 && i < 2000; ++i) {
      const Pose X_OG = generator.candidate(5, 0, i).X_OG;
      const TrialResult a = near_sim.label(X_OG), b = far_sim.label(X_O2O * X_OG);
      ++labeled;
      EXPECT_EQ(outcome_name(a.outcome), std::string(outcome_name(b.outcome)))
          << category << " candidate " << i;
      if (a.outcome == Outcome::kCollision || a.outcome == Outcome::kEmpty) continue;
      ++category_shaken;
      held += a.held();
      EXPECT_NEAR(a.shaking_com_m, b.shaking_com_m, 1e-4) << category << " candidate " << i;
      EXPECT_NEAR(a.closing_com_m, b.closing_com_m, 1e-4) << category << " candidate " << i;
    }
    shaken += category_shaken;
  }
  RecordProperty("shaken", shaken);
  RecordProperty("held", held);
  EXPECT_GE(shaken, 200);
  EXPECT_GT(held, 20) << "some of them held: the comparison covers holds, not only drops";
  EXPECT_LT(held, shaken - 20) << "and some dropped";
}

}  // namespace
}  // namespace graspflow::sim
