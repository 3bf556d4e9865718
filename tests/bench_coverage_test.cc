// Grasp distance, coverage and distinct counts (bench/coverage.h) on hand-made grasps whose
// answers follow from the definitions: pad centres kTcpZ along each grasp's approach axis, the
// Panda hand's turn by pi about that axis being the same grasp.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "graspflow/bench/coverage.h"
#include "graspflow/objects/grasp_frame.h"

namespace graspflow::bench {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 0.02, kAngle = 30 * kPi / 180;

double deg(double d) { return d * kPi / 180; }

// A grasp with its pad centre (TCP) at tcp_O and rotation R_OG.
Pose grasp(const Vec3& tcp_O, const Mat3& R_OG = Mat3::Identity()) {
  Pose X_OG = Pose::Identity();
  X_OG.linear() = R_OG;
  X_OG.translation() = tcp_O - R_OG * Vec3(0, 0, grasp_frame::kTcpZ);
  return X_OG;
}

// X turned by `angle` about its own axis `axis_G` through its pad centre.
Pose turned(const Pose& X_OG, const Vec3& axis_G, double angle) {
  const Vec3 tcp = X_OG * Vec3(0, 0, grasp_frame::kTcpZ);
  return grasp(tcp, X_OG.linear() * so3_exp(angle * axis_G.normalized()));
}

// Ten grasps 5 cm apart along x, each tilted differently: no two are the same grasp.
std::vector<Pose> spread() {
  std::vector<Pose> X;
  for (int i = 0; i < 10; ++i)
    X.push_back(grasp(Vec3(0.05 * i, 0, 0), so3_exp(Vec3(0.1 * i, -0.05 * i, 0.3 * i))));
  return X;
}

TEST(BenchCoverage, AngleCountsTheHandsTurnAboutTheApproachAxis) {
  const Pose X = grasp(Vec3(0.1, 0.2, 0.3), so3_exp(Vec3(0.3, -0.2, 1.0)));
  EXPECT_NEAR(grasp_angle_rad(X, X), 0, 1e-12);
  EXPECT_NEAR(grasp_angle_rad(X, turned(X, Vec3::UnitZ(), kPi)), 0, 1e-9);
  // About z the angle folds at pi/2: 3 pi / 4 is pi / 4 from the turned grasp.
  EXPECT_NEAR(grasp_angle_rad(X, turned(X, Vec3::UnitZ(), kPi / 2)), kPi / 2, 1e-9);
  EXPECT_NEAR(grasp_angle_rad(X, turned(X, Vec3::UnitZ(), 3 * kPi / 4)), kPi / 4, 1e-9);
  // About another axis nothing folds: 40 degrees about x or y stays 40 degrees.
  EXPECT_NEAR(grasp_angle_rad(X, turned(X, Vec3::UnitX(), deg(40))), deg(40), 1e-9);
  EXPECT_NEAR(grasp_angle_rad(X, turned(X, Vec3::UnitY(), deg(40))), deg(40), 1e-9);
  // Symmetric in its arguments.
  const Pose Y = turned(X, Vec3(1, 2, 3), 0.7);
  EXPECT_NEAR(grasp_angle_rad(X, Y), grasp_angle_rad(Y, X), 1e-12);
}

TEST(BenchCoverage, WithinBothThresholds) {
  const Pose X = grasp(Vec3(0, 0, 0.1), so3_exp(Vec3(0.2, 0.1, -0.4)));
  EXPECT_TRUE(within(X, turned(X, Vec3::UnitZ(), kPi), kRadius, kAngle));  // fingers swapped
  EXPECT_FALSE(within(X, turned(X, Vec3::UnitX(), deg(40)), kRadius, kAngle));
  EXPECT_FALSE(within(X, turned(X, Vec3::UnitY(), deg(40)), kRadius, kAngle));
  EXPECT_TRUE(within(X, turned(X, Vec3::UnitY(), deg(25)), kRadius, kAngle));
  // Pad centres 1.9 cm and 2.1 cm apart, same rotation.
  Pose near = X, far = X;
  near.translation() += Vec3(0.019, 0, 0);
  far.translation() += Vec3(0, 0.021, 0);
  EXPECT_TRUE(within(X, near, kRadius, kAngle));
  EXPECT_FALSE(within(X, far, kRadius, kAngle));
  // The pad centre counts, not the hand's origin: turned 20 degrees about the origin's y, the
  // pad centre moves 2 sin(10 deg) kTcpZ = 3.6 cm.
  Pose about_origin = X;
  about_origin.linear() = X.linear() * so3_exp(deg(20) * Vec3::UnitY());
  EXPECT_FALSE(within(X, about_origin, kRadius, kAngle));
  EXPECT_TRUE(within(X, turned(X, Vec3::UnitY(), deg(20)), kRadius, kAngle));
}

TEST(BenchCoverage, IdenticalSetsCoverAllAndShiftedByThreeCentimetresNone) {
  const std::vector<Pose> X = spread();
  EXPECT_DOUBLE_EQ(*coverage(X, X, kRadius, kAngle), 1.0);
  EXPECT_EQ(distinct_count(X, kRadius, kAngle), 10);
  std::vector<Pose> shifted = X;
  for (Pose& x : shifted) x.translation() += Vec3(0, 0.03, 0);
  EXPECT_DOUBLE_EQ(*coverage(X, shifted, kRadius, kAngle), 0.0);
  // The same set with every grasp's fingers swapped covers everything.
  std::vector<Pose> swapped = X;
  for (Pose& x : swapped) x = turned(x, Vec3::UnitZ(), kPi);
  EXPECT_DOUBLE_EQ(*coverage(X, swapped, kRadius, kAngle), 1.0);
  // Turned by 40 degrees about x: nothing.
  std::vector<Pose> tilted = X;
  for (Pose& x : tilted) x = turned(x, Vec3::UnitX(), deg(40));
  EXPECT_DOUBLE_EQ(*coverage(X, tilted, kRadius, kAngle), 0.0);
  // Half of the set: half the coverage.
  const std::vector<Pose> half(X.begin(), X.begin() + 5);
  EXPECT_DOUBLE_EQ(*coverage(X, half, kRadius, kAngle), 0.5);
}

TEST(BenchCoverage, CollapsedSetCountsOneAndCoversLittle) {
  const std::vector<Pose> reference = spread();
  // 50 successes, all (nearly) the reference's third grasp.
  std::vector<Pose> collapsed;
  for (int i = 0; i < 50; ++i) {
    Pose x = reference[2];
    x.translation() += Vec3(0.0001 * i, 0, 0);  // 0.1 mm steps, 4.9 mm in all
    collapsed.push_back(x);
  }
  EXPECT_EQ(distinct_count(collapsed, kRadius, kAngle), 1);
  EXPECT_DOUBLE_EQ(*coverage(reference, collapsed, kRadius, kAngle), 0.1);
}

TEST(BenchCoverage, DistinctIsAGreedyPassInOrder) {
  // Pad centres at 0, 1.5 and 3 cm: the second is the same grasp as the first and is dropped;
  // the third is 3 cm from the only kept one, so it counts.
  const std::vector<Pose> line{grasp(Vec3(0, 0, 0)), grasp(Vec3(0.015, 0, 0)),
                               grasp(Vec3(0.03, 0, 0))};
  EXPECT_EQ(distinct_count(line, kRadius, kAngle), 2);
  // From the middle first: it is the same grasp as both others.
  const std::vector<Pose> middle_first{line[1], line[0], line[2]};
  EXPECT_EQ(distinct_count(middle_first, kRadius, kAngle), 1);
}

TEST(BenchCoverage, EmptySets) {
  const std::vector<Pose> X = spread(), none;
  EXPECT_FALSE(coverage(none, X, kRadius, kAngle).has_value());  // undefined, not 0
  EXPECT_DOUBLE_EQ(*coverage(X, none, kRadius, kAngle), 0.0);
  EXPECT_EQ(distinct_count(none, kRadius, kAngle), 0);
}

}  // namespace
}  // namespace graspflow::bench
