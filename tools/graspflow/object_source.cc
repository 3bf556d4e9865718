#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/object_io.h"

namespace graspflow::cli {

void add_object_source_options(CLI::App& cmd, ObjectSource& source) {
  cmd.add_option("--objects", source.dir, "Object set folder (from 'graspflow objects')")
      ->check(ExistingDirectory);
  cmd.add_option("--mesh", source.mesh, "A mesh file (OBJ, STL, PLY, glTF/GLB, DAE...)")
      ->check(ExistingFile);
  cmd.add_option("--scale", source.scale, "Scale of --mesh coordinates to metres")
      ->check(PositiveNumber);
}

std::vector<objects::ObjectModel> load_objects(const ObjectSource& source) {
  if (source.dir.empty() == source.mesh.empty())
    fail("objects", "give exactly one of --objects DIR and --mesh FILE");
  if (!source.dir.empty()) return objects::read_object_set(source.dir);
  return {objects::load_object(source.mesh, source.scale)};
}

objects::ObjectModel load_one_object(const ObjectSource& source, const std::string& name) {
  std::vector<objects::ObjectModel> objects = load_objects(source);
  if (!source.mesh.empty()) {
    if (!name.empty() && name != objects[0].name)
      fail("--object", "'{}' given with --mesh {} (whose object is '{}')", name, source.mesh,
           objects[0].name);
    return std::move(objects[0]);
  }
  if (name.empty()) {
    if (objects.size() == 1) return std::move(objects[0]);
    fail("--object", "the set {} holds {} objects: name one with --object NAME", source.dir,
         objects.size());
  }
  for (auto& object : objects)
    if (object.name == name) return std::move(object);
  std::string known;
  for (std::size_t i = 0; i < objects.size() && i < 5; ++i)
    known += (i ? ", " : "") + objects[i].name;
  fail("--object", "no object named '{}' in {} (it has {}{})", name, source.dir, known,
       objects.size() > 5 ? ", ..." : "");
}

std::optional<objects::ObjectModel> load_optional_object(const ObjectSource& source,
                                                         const std::string& name,
                                                         const std::string& command) {
  if (!source.dir.empty() || !source.mesh.empty()) return load_one_object(source, name);
  if (name.empty()) return std::nullopt;
  std::error_code ec;
  const bool is_path =
      std::filesystem::exists(name, ec) || std::filesystem::is_regular_file(name + ".json", ec);
  if (!is_path)
    fail("--object",
         "'{}' is not a path, and no --objects DIR holds it: give --objects DIR "
         "--object NAME (or --mesh FILE)",
         name);
  std::fprintf(stderr,
               "graspflow %s: '--object PATH' is deprecated (it goes in the next release): use "
               "--objects DIR --object NAME or --mesh FILE\n",
               command.c_str());
  return objects::load_object(name, source.scale);
}

}  // namespace graspflow::cli
