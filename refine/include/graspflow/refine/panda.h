// Franka Emika Panda arm kinematics for the execution classifier: forward kinematics (modified
// DH, Craig), the 6x7 geometric Jacobian, Yoshikawa's manipulability w = sqrt(det(J J^T)) and
// its joint-space gradient, and the He & Liu (2021) analytical inverse kinematics with q7 as the
// free parameter.
//
// Frames: B = robot base (panda_link0); F = flange (panda_link8, 0.107 m beyond joint 7's frame
// along its z); H = panda_hand, the flange rotated by -45 deg about z, no offset; the grasp frame
// G (graspflow/objects/grasp_frame.h) is H rotated by -90 deg about z, so X_GF = RotZ(+135 deg)
// with no translation: the grasp frame origin is the hand base, which is the flange origin.
// (Franka's TCP lies 0.1034 m further along z; the IK below works on the flange, so no TCP offset
// enters.)
//
// Joint angles in rad, lengths in m. The Jacobian maps joint rates to the flange's twist
// [v; omega], both in B, v being the velocity of the flange origin.
#pragma once

#include <Eigen/Core>
#include <array>

#include "graspflow/core/pose.h"

namespace graspflow::refine::panda {

using Joints = Eigen::Matrix<double, 7, 1>;
using Jacobian = Eigen::Matrix<double, 6, 7>;

inline constexpr std::array<double, 7> kJointMin{-2.8973, -1.7628, -2.8973, -3.0718,
                                                 -2.8973, -0.0175, -2.8973};
inline constexpr std::array<double, 7> kJointMax{2.8973, 1.7628, 2.8973, -0.0698,
                                                 2.8973, 3.7525, 2.8973};
inline constexpr double kFlangeD = 0.107;  // m, joint 7 frame to flange along z

// The ready pose q = [0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4].
Joints ready_pose();

// X_GF: the flange in the grasp frame (rotation about z by +135 deg, no translation).
Pose flange_in_grasp();

// True if every joint lies within [kJointMin, kJointMax] (inclusive).
bool within_limits(const Joints& q);
// Sum over joints of the distance (rad) by which q lies outside the limits; 0 inside.
double limit_excess(const Joints& q);

// Kinematic chain at q: the frames of joints 1..7 (origin and z axis in B) and the flange.
struct Chain {
  std::array<Vec3, 7> origin;  // p_i, m
  std::array<Vec3, 7> axis;    // z_i
  Pose X_BF;
};
Chain chain(const Joints& q);
Pose forward_kinematics(const Joints& q);  // X_BF
// Geometric Jacobian of the flange in B.
Jacobian jacobian(const Chain& c);
Jacobian jacobian(const Joints& q);

// Manipulability w = sqrt(det(J J^T)); with dw_dq (if not null) its gradient in joint space
// (analytic, from the derivative of the geometric Jacobian). Returns 0 (gradient 0) where
// J J^T is singular.
double manipulability(const Joints& q, Joints* dw_dq = nullptr);
double manipulability(const Chain& c, const Jacobian& J, Joints* dw_dq = nullptr);

// Analytical IK (He & Liu 2021, re-derived on the flange): given the flange pose X_BF and q7,
// the wrist point p6 = p7 - a7 x6 with p7 = p_F - d_F z_F; q4 from the triangle
// p2 (shoulder) - p4 (elbow) - p6 (wrist) by the law of cosines (both roots of the cosine
// equation are tried, at most one is ever within limits); q5 two branches; q6 follows; q1, q2,
// q3 from the ZYZ decomposition of R_03 with two branches (shoulder flip, sign of q2). At the
// shoulder singularity (sin q2 = 0) q1 is taken from `q1_reference`.
//
// A solution is returned whether or not it is within the joint limits (`valid` says); it is
// absent only where the geometry admits none (the target out of the arm's reach for this q7).
struct IkSolution {
  Joints q = Joints::Zero();
  bool exists = false;  // geometrically solvable
  bool valid = false;   // exists and within joint limits
};
// Branch index b in [0, kBranches): bit 0 = q2 sign (shoulder), bit 1 = q5 branch, bit 2 = which
// root for q4.
inline constexpr int kBranches = 8;
struct IkResult {
  std::array<IkSolution, kBranches> solution;
  // If the triangle (q4) or the wrist (q5) equation has no solution: how far it is from one,
  // in m (0 when solvable). Smooth in the pose away from 0, used for the unreachable penalty.
  double reach_excess_m = 0.0;
};
IkResult inverse_kinematics(const Pose& X_BF, double q7, double q1_reference = 0.0);
// One branch only (cheaper when the branch is known).
IkSolution inverse_kinematics(const Pose& X_BF, double q7, int branch, double* reach_excess_m,
                              double q1_reference = 0.0);

}  // namespace graspflow::refine::panda
