// Labeling one grasp: the geometric checks and the shake test on objects whose answer is known.
#include <gtest/gtest.h>

#include <numbers>

#include "graspflow/core/child_process.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/sim/shake_test.h"
#include "sim_fixture.h"

namespace graspflow::sim {
namespace {

namespace gf = grasp_frame;

TEST(ShakeTest, BoxCentredBetweenTheFingersIsHeld) {
  GraspSim sim(objects::make_box_object("box", Vec3(0.05, 0.05, 0.05)));
  const TrialResult result = sim.label(top_down_grasp(Vec3::Zero()));
  EXPECT_EQ(result.outcome, Outcome::kHeld) << outcome_name(result.outcome);
  EXPECT_LT(result.shaking_linear_m, 0.005);
  // The pads stop on the faces: the final width is the box's within a millimetre.
  EXPECT_NEAR(result.final_width_m, 0.05, 1e-3);
  EXPECT_GT(result.steps, 100);
  EXPECT_NEAR(result.sim_time_s, result.steps * sim.world.model()->opt.timestep, 1e-9);
}

TEST(ShakeTest, PoseInEmptySpaceIsEmpty) {
  GraspSim sim(objects::make_box_object("box", Vec3(0.05, 0.05, 0.05)));
  const TrialResult result = sim.label(top_down_grasp(Vec3(0.3, 0, 0)));
  EXPECT_EQ(result.outcome, Outcome::kEmpty) << outcome_name(result.outcome);
  EXPECT_EQ(result.steps, 0);
}

TEST(ShakeTest, PoseThroughTheObjectIsCollision) {
  // A box wider than the hand opens: the fingers land inside it.
  GraspSim sim(objects::make_box_object("wide_box", Vec3(0.12, 0.05, 0.05)));
  const TrialResult result = sim.label(top_down_grasp(Vec3::Zero()));
  EXPECT_EQ(result.outcome, Outcome::kCollision) << outcome_name(result.outcome);
}

TEST(ShakeTest, HandSwallowedByALargeObjectIsCollision) {
  // The whole hand lies inside a 1 m box: no surface touches it, the solid does.
  GraspSim sim(objects::make_box_object("huge_box", Vec3(1.0, 1.0, 1.0)));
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
  objects::ObjectModel rod = objects::make_box_object("rod", Vec3(0.03, 0.03, length), 600.0, 0.5);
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
  GraspSim sim(objects::make_cylinder_object("can", 0.03, 0.1));
  const Pose X_OG = top_down_grasp(Vec3(0.005, 0.002, 0.03));
  const TrialResult a = sim.label(X_OG);
  sim.label(top_down_grasp(Vec3(0.01, 0, 0)));  // state from another trial must not leak
  const TrialResult b = sim.label(X_OG);
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.shaking_linear_m, b.shaking_linear_m);
  EXPECT_EQ(a.final_width_m, b.final_width_m);
}

TEST(ShakeTest, PhysicsThatBlowsUpIsSimUnstableNeitherACrashNorAHold) {
  // A finger servo of 1e12 N/m, with the force limit to match, on the drive's 0.2 kg at the
  // default 2 ms step: explicit integration of it is stable only below dt = 2 sqrt(m / k) =
  // 0.9 us, so the first steps blow up (MuJoCo flags a bad acceleration and resets its state).
  const objects::ObjectModel box = objects::make_box_object("box", Vec3(0.05, 0.05, 0.05));
  const Pose X_OG = top_down_grasp(Vec3::Zero());
  WorldConfig stiff;
  stiff.hand.finger_gain_n_per_m = 1e12;
  stiff.hand.grip_force_n = 1e12;
  // First in a child process: MuJoCo's reset also resets the time, so a trial whose trouble went
  // unnoticed would close forever; the child's time limit turns that into a failure.
  ChildOutcome child;
  run_in_child_processes(
      1, 1, 20.0, 0,
      [&](std::size_t) { return static_cast<int>(GraspSim(box, stiff).label(X_OG).outcome); },
      [&](std::size_t, const ChildOutcome& o) { child = o; });
  ASSERT_EQ(child.kind, ChildOutcome::Kind::kExited) << describe(child, 20.0);
  ASSERT_EQ(child.exit_code, static_cast<int>(Outcome::kSimUnstable))
      << outcome_name(static_cast<Outcome>(child.exit_code));
  // The same trial here (it ends): stopped at the trouble, a few steps in, and not held.
  GraspSim sim(box, stiff);
  const TrialResult result = sim.label(X_OG);
  EXPECT_EQ(result.outcome, Outcome::kSimUnstable) << outcome_name(result.outcome);
  EXPECT_STREQ(outcome_name(result.outcome), "sim_unstable");  // the name shards store
  EXPECT_FALSE(result.held());
  EXPECT_GT(result.steps, 0);
  EXPECT_LT(result.steps, 10);
  // With the default hand the same grasp of the same box is held: the servo is the cause.
  EXPECT_EQ(GraspSim(box).label(X_OG).outcome, Outcome::kHeld);
  // A dataset labeled with that hand records its trials so, none as held.
  LabelConfig config;
  config.world = stiff;
  config.grasps_per_object = 24;
  Labeler labeler({box}, config);
  int unstable = 0;
  for (const GraspRecord& r : labeler.label_range(0, labeler.total_grasps())) {
    EXPECT_FALSE(r.result.held()) << r.grasp_index;
    unstable += r.result.outcome == Outcome::kSimUnstable;
  }
  EXPECT_GT(unstable, 0);
}

}  // namespace
}  // namespace graspflow::sim
