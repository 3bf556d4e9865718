// Labeling one grasp: the geometric checks and the shake test on objects whose answer is known.
#include <gtest/gtest.h>

#include <numbers>

#include "graspflow/sim/grasp_frame.h"
#include "graspflow/sim/primitives.h"
#include "graspflow/sim/shake_test.h"
#include "sim_fixture.h"

namespace graspflow::sim {
namespace {

namespace gf = grasp_frame;

TEST(ShakeTest, BoxCentredBetweenTheFingersIsHeld) {
  GraspSim sim(make_box_object("box", Vec3(0.05, 0.05, 0.05)));
  const TrialResult result = sim.label(top_down_grasp(Vec3::Zero()));
  EXPECT_EQ(result.outcome, Outcome::kHeld) << outcome_name(result.outcome);
  EXPECT_LT(result.shaking_linear_m, 0.005);
  // The pads stop on the faces: the final width is the box's within a millimetre.
  EXPECT_NEAR(result.final_width_m, 0.05, 1e-3);
  EXPECT_GT(result.steps, 100);
  EXPECT_NEAR(result.sim_time_s, result.steps * sim.world.model()->opt.timestep, 1e-9);
}

TEST(ShakeTest, PoseInEmptySpaceIsEmpty) {
  GraspSim sim(make_box_object("box", Vec3(0.05, 0.05, 0.05)));
  const TrialResult result = sim.label(top_down_grasp(Vec3(0.3, 0, 0)));
  EXPECT_EQ(result.outcome, Outcome::kEmpty) << outcome_name(result.outcome);
  EXPECT_EQ(result.steps, 0);
}

TEST(ShakeTest, PoseThroughTheObjectIsCollision) {
  // A box wider than the hand opens: the fingers land inside it.
  GraspSim sim(make_box_object("wide_box", Vec3(0.12, 0.05, 0.05)));
  const TrialResult result = sim.label(top_down_grasp(Vec3::Zero()));
  EXPECT_EQ(result.outcome, Outcome::kCollision) << outcome_name(result.outcome);
}

TEST(ShakeTest, HandSwallowedByALargeObjectIsCollision) {
  // The whole hand lies inside a 1 m box: no surface touches it, the solid does.
  GraspSim sim(make_box_object("huge_box", Vec3(1.0, 1.0, 1.0)));
  EXPECT_TRUE(sim.checker.hand_collides(top_down_grasp(Vec3::Zero())));
  EXPECT_EQ(sim.label(top_down_grasp(Vec3::Zero())).outcome, Outcome::kCollision);
}

TEST(ShakeTest, RodHeldAtItsTipSlipsAsCoulombTorsionPredicts) {
  // A 40 cm, 216 g rod of friction 0.5 held 5 cm from its end. Pitching about the closing axis
  // only torsional friction holds it: 2 pads x 70 N x 0.005 m = 0.7 N m, against the 1.28 N m
  // the peak 165 rad/s^2 needs about the pads (I = 7.7e-3 kg m^2). A stick-slip integration of
  // the two pitch legs by hand: the rod lags by up to 11 degrees and ends 2.5 degrees off, so
  // the protocol (20 degrees) holds it; where it ends within the lag depends on when it sticks
  // again. Held at its middle, I = 2.9e-3 kg m^2 needs 0.48 N m: it sticks and ends where it
  // was.
  const double length = 0.4;
  ObjectModel rod = make_box_object("rod", Vec3(0.03, 0.03, length), 600.0, 0.5);
  GraspSim sim(rod);
  // Approach along +x_O, fingers closing along y_O across the rod.
  auto side_grasp = [](double z) {
    Pose X_OG = Pose::Identity();
    X_OG.linear().col(0) = Vec3::UnitY();
    X_OG.linear().col(1) = Vec3::UnitZ();
    X_OG.linear().col(2) = Vec3::UnitX();
    X_OG.translation() = Vec3(-gf::kTcpZ, 0, z);
    return X_OG;
  };
  const double degree = std::numbers::pi / 180;
  const TrialResult tip = sim.label(side_grasp(length / 2 - 0.05));
  EXPECT_EQ(tip.outcome, Outcome::kHeld) << outcome_name(tip.outcome);
  EXPECT_GT(tip.shaking_angular_rad, 1.0 * degree) << "torsional friction cannot hold it still";
  EXPECT_LT(tip.shaking_angular_rad, 11.0 * degree) << "it slips no further than the lag";
  const TrialResult middle = sim.label(side_grasp(0.0));
  EXPECT_EQ(middle.outcome, Outcome::kHeld) << outcome_name(middle.outcome);
  EXPECT_LT(middle.shaking_angular_rad, 0.5 * degree);
  EXPECT_LT(middle.shaking_linear_m, 0.005);
}

TEST(ShakeTest, SameGraspSameResult) {
  GraspSim sim(make_cylinder_object("can", 0.03, 0.1));
  const Pose X_OG = top_down_grasp(Vec3(0.005, 0.002, 0.03));
  const TrialResult a = sim.label(X_OG);
  sim.label(top_down_grasp(Vec3(0.01, 0, 0)));  // state from another trial must not leak
  const TrialResult b = sim.label(X_OG);
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.shaking_linear_m, b.shaking_linear_m);
  EXPECT_EQ(a.final_width_m, b.final_width_m);
}

}  // namespace
}  // namespace graspflow::sim
