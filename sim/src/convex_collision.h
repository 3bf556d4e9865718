// Box-versus-convex-mesh contacts for MuJoCo 2.2, by libccd's GJK + EPA (exact minimum
// penetration of two convex polytopes) instead of MuJoCo's MPR.
//
// MPR measures penetration along the line between the two geoms' centres. For a finger pad on a
// thin part (a 3 mm cup wall, a plate, a rod) whose centre lies far along the part, that line is
// nearly parallel to the surface: the contact normal it reports tilts along the wall, its depth
// jumps, and under a 70 N squeeze the pads are pushed through the part or the part is thrown out
// of the hand. EPA gives the true separating direction whatever the shapes' proportions.
#pragma once

namespace graspflow::sim {

// Installs the box-mesh entry of MuJoCo's process-wide collision table (idempotent, thread-safe).
// Pairs with a positive margin keep MuJoCo's own function.
void install_box_mesh_collision();

}  // namespace graspflow::sim
