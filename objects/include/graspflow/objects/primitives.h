// Simple solids as objects: the shapes tests and examples need, with exact mass properties.
#pragma once

#include <string>

#include "graspflow/objects/object.h"

namespace graspflow::objects {

// A box of full extents `size_m` centred at the origin, one part labelled "body".
ObjectModel make_box_object(const std::string& name, const Vec3& size_m,
                            double density_kg_m3 = 150.0, double friction = 1.0);

// A cylinder along z (a prism of `sides` sides), centred at the origin, one part "body".
ObjectModel make_cylinder_object(const std::string& name, double radius_m, double height_m,
                                 int sides = 32, double density_kg_m3 = 150.0,
                                 double friction = 1.0);

// An open cup about z: a bottom disc of thickness `bottom_m` and a wall of `sides` segments and
// thickness `wall_m` up to `height_m`, outer radius `outer_radius_m`; bottom at z = 0. Parts
// "bottom" and "wall_K". `mass_kg` sets the density (> 0), otherwise `density_kg_m3` is used.
ObjectModel make_cup_object(const std::string& name, double outer_radius_m, double height_m,
                            double wall_m, double bottom_m, int sides = 24, double mass_kg = 0,
                            double density_kg_m3 = 150.0, double friction = 1.0);

// The same cup as one closed surface (a mesh file would give): the profile (r, z) of its wall and
// bottom revolved about z in `sides` steps, triangles facing out.
TriangleMesh revolved_cup_mesh(double outer_radius_m, double height_m, double wall_m,
                               double bottom_m, int sides);

// Sets the density so that the object weighs `mass_kg`, and its mass properties.
void set_object_mass(ObjectModel& object, double mass_kg);

}  // namespace graspflow::objects
