// Simple solids as objects: the shapes tests and examples need, with exact mass properties.
#pragma once

#include <string>

#include "graspflow/sim/object.h"

namespace graspflow::sim {

// A box of full extents `size_m` centred at the origin, one part labelled "body".
ObjectModel make_box_object(const std::string& name, const Vec3& size_m,
                            double density_kg_m3 = 150.0, double friction = 1.0);

// A cylinder along z (a prism of `sides` sides), centred at the origin, one part "body".
ObjectModel make_cylinder_object(const std::string& name, double radius_m, double height_m,
                                 int sides = 32, double density_kg_m3 = 150.0,
                                 double friction = 1.0);

}  // namespace graspflow::sim
