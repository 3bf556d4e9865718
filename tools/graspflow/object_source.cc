#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/sim/object_io.h"

namespace graspflow::cli {

void add_object_source_options(CLI::App& cmd, ObjectSource& source) {
  cmd.add_option("--objects", source.dir, "Object set folder (from 'graspflow objects')")
      ->check(CLI::ExistingDirectory);
  cmd.add_option("--mesh", source.mesh, "A mesh file (OBJ, STL, PLY, glTF/GLB, DAE...)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--scale", source.scale, "Scale of --mesh coordinates to metres")
      ->check(CLI::PositiveNumber);
}

std::vector<sim::ObjectModel> load_objects(const ObjectSource& source) {
  if (source.dir.empty() == source.mesh.empty())
    fail("objects", "give exactly one of --objects DIR and --mesh FILE");
  if (!source.dir.empty()) return sim::read_object_set(source.dir);
  return {sim::load_object(source.mesh, source.scale)};
}

}  // namespace graspflow::cli
