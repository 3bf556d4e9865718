// The grasp frame G, used everywhere in graspflow (datasets, samplers, classifiers, refinement):
// the ACRONYM / 6-DOF GraspNet frame of the Franka Panda hand.
//
//   origin  at the base of the hand (the flange side of the palm)
//   z       approach axis: from the palm towards the fingertips
//   x       closing axis: the fingers move along +-x
//   y       z cross x
//
// The fingers are mounted at z = 0.0584 m and open 0 to 0.04 m each (0.08 m in all). A grasp
// pose X_OG places this frame in the object frame O. Franka's own `panda_hand` frame closes
// along y; G is `panda_hand` rotated by -90 degrees about z (see panda_hand_from_grasp()).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <numbers>

namespace graspflow::grasp_frame {

inline constexpr double kFingerMountZ = 0.0584;     // m, finger base plane
inline constexpr double kFingertipZ = 0.1122;       // m, end of the fingertips
inline constexpr double kTcpZ = 0.1034;             // m, pad centre (Franka's TCP)
inline constexpr double kContactMidpointZ = 0.100;  // m, where samplers put the contact midpoint
inline constexpr double kMaxFingerOpening = 0.04;   // m per finger
inline constexpr double kMaxWidth = 2 * kMaxFingerOpening;  // m, full opening

// Fingertip box (the rubber pad and the metal behind it; ACRONYM's gripper collision mesh), full
// extents in G: thickness along x, width along y, height along z; its inner face is the
// finger's contact face, 17.4 x 17.6 mm, spanning z in [kPadBottomZ, kPadBottomZ +
// kPadSize.z()] = [0.0946, kFingertipZ], centred on kTcpZ.
inline const Eigen::Vector3d kPadSize{0.0143, 0.0174, 0.0176};
inline constexpr double kPadBottomZ = 0.0946;

// Palm (hand body) box, full extents, spanning z in [0, kFingerMountZ].
inline const Eigen::Vector3d kPalmSize{0.20, 0.06, kFingerMountZ};

// Closing region used to reject empty grasps (ACRONYM): a box with these full extents centred at
// kClosingRegionCenter. A candidate whose closing region holds no object volume is `empty`.
inline const Eigen::Vector3d kClosingRegionSize{0.08, 0.01, 0.04};
inline const Eigen::Vector3d kClosingRegionCenter{0.0, 0.0, 0.09};

// 6-DOF GraspNet's gripper control points in G (m); its losses compare grasps through them.
inline const std::array<Eigen::Vector3d, 6> kControlPoints{{
    {0.0, 0.0, 0.0},
    {0.0, 0.0, 0.0},
    {0.0527, 0.0, 0.0753},
    {-0.0527, 0.0, 0.0753},
    {0.0527, 0.0, 0.1053},
    {-0.0527, 0.0, 0.1053},
}};

// X_HG: the grasp frame G expressed in Franka's panda_hand frame H. G is H rotated by -90 degrees
// about z, so G's closing axis x is H's -y (H closes along y) and G's y is H's x.
inline Eigen::Isometry3d panda_hand_from_grasp() {
  Eigen::Isometry3d X_HG = Eigen::Isometry3d::Identity();
  X_HG.linear() =
      Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X_HG;
}

}  // namespace graspflow::grasp_frame
