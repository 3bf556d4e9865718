// Labeling one grasp: the geometric checks and the shake test on objects whose answer is known.
#include <gtest/gtest.h>

#include <numbers>

#include "graspflow/core/child_process.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/sim/shake_test.h"
#include "sim_fixture.h"
#include "test_support.h"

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

TEST(ShakeTest, RodHeldAtItsTipSlipsOnlyWhenTheArmOutpacesTorsionalFriction) {
  // A 40 cm, 216 g rod of friction 0.5 held 5 cm from its end. Pitching about the closing axis
  // only torsional friction holds it: 2 pads x 70 N x 0.005 m = 0.7 N m, against I alpha about
  // the pads (I = 7.7e-3 kg m^2 at the tip, 2.9e-3 at the middle). A cycloidal 30 deg leg peaks
  // at alpha = 2 pi A / tau^2. At the Panda's limits (tau = 0.42 s, velocity-bound) that is
  // 18.7 rad/s^2: 0.14 N m, so the rod sticks. An arm that turns at protocol 1's 165 rad/s^2
  // needs 1.27 N m at the tip: a stick-slip integration of the two legs by hand has the rod lag
  // by up to 9.4 deg and end 0.6 deg off (simulated: 1.4 deg); it is still in the gripper, so it
  // is held. (At 300 rad/s^2 the simulated rod twists out of the pads and is dropped.)
  const double length = 0.4;
  objects::ObjectModel rod = objects::make_box_object("rod", Vec3(0.03, 0.03, length), 600.0, 0.5);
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
  GraspSim panda(rod);
  for (double z : {length / 2 - 0.05, 0.0}) {
    const TrialResult r = panda.label(side_grasp(z));
    EXPECT_EQ(r.outcome, Outcome::kHeld) << outcome_name(r.outcome) << " at z " << z;
    EXPECT_LT(r.shaking_angular_rad, 0.5 * degree) << "at the arm's limits it sticks, z " << z;
    EXPECT_LT(r.shaking_com_m, 0.005);
  }
  ShakeConfig fast;
  fast.arm_limits.rotation_velocity_rad_s = 100;
  fast.arm_limits.rotation_acceleration_rad_s2 = 165;
  GraspSim fast_arm(rod, {}, fast);
  const TrialResult tip = fast_arm.label(side_grasp(length / 2 - 0.05));
  EXPECT_EQ(tip.outcome, Outcome::kHeld) << outcome_name(tip.outcome);
  EXPECT_GT(tip.shaking_angular_rad, 0.5 * degree) << "torsional friction cannot hold it still";
  EXPECT_LT(tip.shaking_angular_rad, 10.0 * degree) << "it slips no further than the lag";
}

// The commanded hand motion of every leg, sampled at the timestep as MuJoCo gets it, with rest
// before and after: its finite-difference velocity, acceleration and jerk at the TCP stay within
// the Panda's Cartesian limits, and the binding limit is reached (the leg is as fast as allowed).
TEST(ShakeTest, LegsStayWithinThePandasCartesianLimitsAndReachOne) {
  const ShakeConfig config;
  const ShakeTest test(config);
  const double dt = 0.002;
  const Vec3 axis(1, 0, 0), tcp(0, 0, gf::kTcpZ);
  const CartesianLimits& l = config.arm_limits;
  const std::vector<ShakeLeg> legs = test.legs(dt);
  ASSERT_EQ(legs.size(), 3u);
  for (const ShakeLeg& leg : legs) {
    std::vector<double> x;  // m along z, or rad about the axis
    for (int k = -3; k <= leg.steps + 3; ++k) {
      const Pose M = leg.offset_at(axis, k * dt);
      if (leg.rotation) {
        EXPECT_LT((M * tcp - tcp).norm(), 1e-12) << "pitch turns about the TCP";
        const Eigen::AngleAxisd turn(M.linear());
        x.push_back(turn.angle() * (turn.axis().dot(axis) < 0 ? -1 : 1));
      } else {
        x.push_back(M.translation().z());
      }
    }
    auto difference = [dt](const std::vector<double>& f) {
      std::vector<double> d;
      for (std::size_t i = 0; i + 1 < f.size(); ++i) d.push_back((f[i + 1] - f[i]) / dt);
      return d;
    };
    auto peak = [](const std::vector<double>& f) {
      double m = 0;
      for (double v : f) m = std::max(m, std::abs(v));
      return m;
    };
    const std::vector<double> v = difference(x), a = difference(v), j = difference(a);
    const double v_max = leg.rotation ? l.rotation_velocity_rad_s : l.translation_velocity_m_s;
    const double a_max =
        leg.rotation ? l.rotation_acceleration_rad_s2 : l.translation_acceleration_m_s2;
    const double j_max = leg.rotation ? l.rotation_jerk_rad_s3 : l.translation_jerk_m_s3;
    const std::string what = leg.rotation ? "pitch" : "forward";
    EXPECT_NEAR(peak(x), std::abs(leg.amplitude), 1e-3 * std::abs(leg.amplitude)) << what;
    EXPECT_LE(peak(v), v_max) << what;
    EXPECT_LE(peak(a), a_max) << what;
    EXPECT_LE(peak(j), j_max) << what;
    EXPECT_LE(leg.peak_velocity(), v_max);
    EXPECT_LE(leg.peak_acceleration(), a_max);
    EXPECT_LE(leg.peak_jerk(), j_max);
    EXPECT_GT(std::max({peak(v) / v_max, peak(a) / a_max, peak(j) / j_max}), 0.97)
        << what << ": slower than the limits need";
    EXPECT_NEAR(x.front(), 0, 1e-15);
    EXPECT_NEAR(x.back(), 0, 1e-12) << what << " ends where it started";
  }
  // The paper's motions at the Panda's limits: 10 cm in 0.44 s (acceleration-bound), 30 deg in
  // 0.84 s (velocity-bound).
  EXPECT_NEAR(legs[0].duration_s, 2 * std::sqrt(2 * std::numbers::pi * 0.1 / 13), dt);
  EXPECT_NEAR(legs[1].duration_s, 2 * 2 * (std::numbers::pi / 6) / 2.5, dt);
}

TEST(ShakeTest, ALegFasterThanTheArmCanMoveIsRefused) {
  ShakeConfig config;
  config.translation_time_s = 0.25;  // protocol 1's leg: 31.6 m/s^2 peak
  EXPECT_THROW_MESSAGE(ShakeTest{config}, "shake.translation_time_s", "faster than the arm",
                       "at least 0.440 s");
  config = {};
  config.rotation_time_s = 1.0;  // slower than the limits need: allowed
  const ShakeTest slow(config);
  EXPECT_NEAR(slow.legs(0.002)[1].duration_s, 1.0, 1e-9);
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
