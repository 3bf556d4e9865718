// The built-in object set: procedural, seeded instances of the GraspFlow paper's 10 categories.
//
// Every object is a set of non-overlapping convex parts (touching is allowed) because MuJoCo
// collides each mesh geom as its convex hull: a mug is a ring of wall segments, a bottom and
// handle segments. Parts carry labels (handle, head, blade, ...) that classifiers use. Vertices
// are rounded to float (what the OBJ file stores), so a written and re-read object is identical.
// Objects are centred on their bounding box; the category's natural "up" is +z where it has one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object.h"

namespace graspflow::objects {

// The 10 categories, in the order used for seeding and for the set's index.
const std::vector<std::string>& object_categories();

// What a category's instances look like: bounding-box size ranges along the object's x, y, z
// (m) and the part labels every instance has.
struct CategoryInfo {
  std::string name;
  Vec3 min_size_m;
  Vec3 max_size_m;
  std::vector<std::string> required_labels;
};
// Throws Error for an unknown category.
const CategoryInfo& category_info(const std::string& category);

struct ObjectSetConfig {
  std::uint64_t seed = 0;
  int instances_per_category = 20;
  // The last `unseen_per_category` instances of each category are held out for benchmarks.
  int unseen_per_category = 2;
  double density_kg_m3 = 150.0;  // ACRONYM's
  double friction = 1.0;
  std::vector<std::string> categories = object_categories();
  // How `objects --mesh` and `--meshes` import meshes (limits, repair, decomposition, splits);
  // its scale, density and friction are not read from here (density_kg_m3 and friction above).
  MeshImportOptions import;

  template <class V>
  void visit(V& v) {
    v("seed", seed);
    v("instances_per_category", instances_per_category, in_range(1, 999));
    v("unseen_per_category", unseen_per_category, in_range(0, 999));
    v("density_kg_m3", density_kg_m3, positive());
    v("friction", friction, positive());
    v("categories", categories);
    v.section("import", import);
  }
};

// Checks what the bounds in visit() cannot: known, distinct categories; unseen <= instances.
void check_object_set_config(const ObjectSetConfig& config);

// One instance, named "<category>_<NNN>". Its geometry depends only on (seed, category,
// instance); density, friction and split are left at the ObjectModel defaults.
ObjectModel generate_object(const std::string& category, int instance, std::uint64_t seed);

// All instances of all configured categories, in category order then instance order.
std::vector<ObjectModel> generate_object_set(const ObjectSetConfig& config);

}  // namespace graspflow::objects
