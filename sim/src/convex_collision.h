// Box-versus-convex-mesh contacts for MuJoCo 2.2 (pads, finger links and palm against an
// object's convex parts), instead of MuJoCo's MPR: the exact separating-axis test (the box's
// axes, the part's face normals and every box-edge x part-edge cross product), whose least
// overlap is the penetration depth and its direction, within MuJoCo's contact margin; one contact
// at the centre of the patch where the box face lies in the part, or, with multiccd, one at each
// of up to four corners of that patch.
//
// MPR measures penetration along the line between the two geoms' centres. For a finger pad on a
// thin part (a 3 mm cup wall, a plate, a rod) whose centre lies far along the part, that line is
// nearly parallel to the surface: the contact normal it reports tilts along the wall, its depth
// jumps, and under a 70 N squeeze the pads are pushed through the part or the part is thrown out
// of the hand. Separating axes give the true direction whatever the shapes' proportions.
#pragma once

#include <mujoco/mujoco.h>

namespace graspflow::sim {

// Installs the box-mesh entry of MuJoCo's process-wide collision table (idempotent, thread-safe).
void install_box_mesh_collision();

// Computes a model's per-mesh data for these contacts once (face planes, distinct edge
// directions) instead of in every collision call; a World registers its model for its lifetime.
// Contacts of an unregistered model are the same, only slower.
void register_model_meshes(const mjModel* m);
void unregister_model_meshes(const mjModel* m);

}  // namespace graspflow::sim
