// Coverage of a set of successful grasps: how much of an object's known ways of being held it
// reaches, and how many different grasps it holds. A method can raise its success rate by
// collapsing its grasps onto the one easiest grasp; success beside coverage shows that.
//
// Same grasp: two grasps X_a, X_b (grasp frame G in the object frame O, grasp_frame.h) are the
// same grasp when
//   - their pad centres (TCP, z = grasp_frame::kTcpZ in G) are at most radius_m apart, and
//   - the rotation between them is at most angle_rad, where the Panda hand's symmetry counts:
//     G and G turned by pi about its approach axis z (fingers swapped) are one grasp, so the
//     angle is the smaller of those of R_a^T R_b and R_a^T R_b Rz(pi).
// The relation is symmetric but not transitive.
//
// coverage(reference, successful) = share of the reference grasps that have a successful grasp
// within both thresholds; none when the reference is empty (undefined, not 0).
// distinct_count(successful) = the grasps kept by one greedy pass in the given order: a grasp is
// kept unless it is the same grasp as one kept before it. So n copies of one grasp count 1, and
// grasps farther apart than the thresholds all count; the result is a maximal set of pairwise
// different grasps (with another order, possibly one of another size).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "graspflow/core/pose.h"

namespace graspflow::bench {

// The rotation angle between two grasps, the smaller of R_a^T R_b's and of its turn by pi about
// z's, in [0, pi].
double grasp_angle_rad(const Pose& X_a, const Pose& X_b);

// Whether X_a and X_b are the same grasp (see above); the thresholds are inclusive.
bool within(const Pose& X_a, const Pose& X_b, double radius_m, double angle_rad);

std::optional<double> coverage(std::span<const Pose> reference, std::span<const Pose> successful,
                               double radius_m, double angle_rad);

std::int64_t distinct_count(std::span<const Pose> successful, double radius_m, double angle_rad);

}  // namespace graspflow::bench
