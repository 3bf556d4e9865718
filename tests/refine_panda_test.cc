#include <gtest/gtest.h>

#include <numbers>

#include "graspflow/core/rng.h"
#include "graspflow/refine/panda.h"

namespace graspflow::refine::panda {
namespace {

TEST(PandaKinematics, ReadyPoseFlange) {
  const Pose X = forward_kinematics(ready_pose());
  EXPECT_NEAR(X.translation().x(), 0.3069, 5e-5);
  EXPECT_NEAR(X.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(X.translation().z(), 0.5903, 5e-5);
  // The hand (flange rotated -45 deg about z) points down with R = diag(1, -1, -1).
  const Mat3 R_BH =
      X.linear() * Eigen::AngleAxisd(-std::numbers::pi / 4, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT((R_BH - Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  // TCP 0.1034 m along the hand's z.
  const Vec3 tcp = X.translation() + 0.1034 * X.linear().col(2);
  EXPECT_NEAR(tcp.z(), 0.4869, 5e-5);
}

TEST(PandaKinematics, ReadyPoseManipulability) {
  EXPECT_NEAR(manipulability(ready_pose()), 0.080, 1e-3);
}

Joints random_joints(Rng& rng) {
  Joints q;
  for (int i = 0; i < 7; ++i)
    q[i] =
        rng.uniform(kJointMin[static_cast<std::size_t>(i)], kJointMax[static_cast<std::size_t>(i)]);
  return q;
}

double pose_error(const Pose& A, const Pose& B) {
  return std::max((A.translation() - B.translation()).cwiseAbs().maxCoeff(),
                  (A.linear() - B.linear()).cwiseAbs().maxCoeff());
}

TEST(PandaKinematics, IkRecoversTheJointsAndFkOfEverySolutionIsTheTarget) {
  Rng rng(7, {0});
  int recovered = 0, solutions = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Joints q = random_joints(rng);
    const Pose X = forward_kinematics(q);
    const IkResult r = inverse_kinematics(X, q[6], q[0]);
    double best = 1e9;
    for (const IkSolution& s : r.solution) {
      if (!s.exists) continue;
      ++solutions;
      EXPECT_LT(pose_error(forward_kinematics(s.q), X), 1e-9) << "trial " << trial;
      best = std::min(best, (s.q - q).cwiseAbs().maxCoeff());
    }
    if (best < 1e-7) ++recovered;
  }
  EXPECT_EQ(recovered, 300);
  EXPECT_GT(solutions, 300);
}

TEST(PandaKinematics, FkOfIkIsTheTargetForEveryQ7) {
  Rng rng(8, {0});
  int valid = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Pose X = forward_kinematics(random_joints(rng));
    for (int k = 0; k < 100; ++k) {
      const double q7 = -2.8973 + 5.7946 * k / 99.0;
      const IkResult r = inverse_kinematics(X, q7);
      for (const IkSolution& s : r.solution) {
        if (!s.exists) continue;
        valid += s.valid;
        EXPECT_NEAR(s.q[6], q7, 0.0);
        ASSERT_LT(pose_error(forward_kinematics(s.q), X), 1e-9)
            << "trial " << trial << " q7 " << q7;
      }
    }
  }
  EXPECT_GT(valid, 1000);
}

TEST(PandaKinematics, ManipulabilityGradientMatchesFiniteDifferences) {
  Rng rng(9, {0});
  for (int trial = 0; trial < 50; ++trial) {
    const Joints q = random_joints(rng);
    Joints g;
    const double w = manipulability(q, &g);
    ASSERT_GT(w, 1e-4);
    for (int k = 0; k < 7; ++k) {
      Joints qp = q, qm = q;
      const double h = 1e-6;
      qp[k] += h;
      qm[k] -= h;
      const double fd = (manipulability(qp) - manipulability(qm)) / (2 * h);
      EXPECT_NEAR(g[k], fd, 1e-4 * std::max(std::abs(fd), 1e-2))
          << "trial " << trial << " joint " << k;
    }
  }
}

}  // namespace
}  // namespace graspflow::refine::panda
