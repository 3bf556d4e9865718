// Rigid transforms. Poses are Eigen::Isometry3d named X_AB: frame B expressed in frame A
// (X_OG = grasp frame G in object frame O), so X_AC = X_AB * X_BC. Lengths in metres, angles in
// radians.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <span>
#include <string>

namespace graspflow {

using Pose = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// so(3) exponential: the rotation by |w| radians about w/|w|.
Mat3 so3_exp(const Vec3& w);
// so(3) logarithm, |result| in [0, pi].
Vec3 so3_log(const Mat3& R);
// [w]x, the skew-symmetric matrix with [w]x v = w x v.
Mat3 skew(const Vec3& w);

// Largest deviation of R^T R from identity and of det(R) from 1.
double orthonormality_error(const Mat3& R);

// Row-major 4x4 (HDF5 and ACRONYM store grasps so) to and from a pose.
std::array<double, 16> to_row_major(const Pose& X);
Pose from_row_major(std::span<const double, 16> m);

// Checks that a 4x4 row-major matrix is a finite rigid transform (rotation orthonormal to
// `tolerance`, last row 0 0 0 1); returns a description of the problem, or "" when valid.
std::string rigid_transform_problem(std::span<const double, 16> m, double tolerance = 1e-6);

}  // namespace graspflow
