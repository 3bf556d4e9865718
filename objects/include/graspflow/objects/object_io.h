// Object files. An object is two files side by side:
//   <name>.obj   one mesh ("o" group) per convex part, named after the part, in the object frame
//   <name>.json  metadata: name, category, instance seed, split, source, scale, density,
//                friction, parts (name, label), mass, volume, com, inertia, geometry hash
// An object set is a folder of such pairs plus index.json listing them in order.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "graspflow/objects/object.h"

namespace graspflow::objects {

// Writes <dir>/<name>.obj and <dir>/<name>.json atomically.
void write_object(const ObjectModel& object, const std::filesystem::path& dir);
// Reads an object from its .json file (the .obj beside it holds the geometry).
ObjectModel read_object(const std::filesystem::path& json_path);

// Writes every object and index.json (which lists each object's name, category, split, instance
// seed, geometry hash and file) as a whole: into a temporary folder beside `dir`, moved onto `dir`
// once complete (core/atomic_file.h AtomicFolder), so `dir` never holds a partial or mixed set
// and a failed run leaves nothing under its name. `dir` may be missing or an empty folder; a
// folder holding an object set is replaced only if `replace` (swapped in one step); any other
// non-empty folder is refused.
void write_object_set(const std::vector<ObjectModel>& objects, const std::filesystem::path& dir,
                      bool replace = false);
// Writes <dir>/index.json (atomically) listing the objects `names` already written to `dir`, in
// that order; each object is read back (and so checked) first. For sets built object by object
// (graspflow objects --meshes), where index.json, written last, makes the folder a set.
void write_object_set_index(const std::filesystem::path& dir,
                            const std::vector<std::string>& names);
// The check write_object_set makes first, for callers that want it before computing the set:
// returns whether `dir` holds a set (to be replaced), fails if it may not be written.
bool check_object_set_destination(const std::filesystem::path& dir, bool replace);
// Reads index.json and every object it lists; fails, naming index.json, the field and the object
// file, when a file disagrees with the index.
std::vector<ObjectModel> read_object_set(const std::filesystem::path& dir);

// Resolves a user's object argument: an object .json, a mesh file of any format assimp reads
// (imported with default options at `scale`), or "DIR/NAME" naming an object of a set.
ObjectModel load_object(const std::string& spec, double scale = 1.0);

}  // namespace graspflow::objects
