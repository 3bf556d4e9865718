// Export to ACRONYM's layout: one HDF5 file per object, readable unchanged by tools written for
// ACRONYM (acronym_tools.load_grasps, Contact-GraspNet's loaders); the grasps/ datasets are
// named and typed by the field table (grasp_fields.h: kAcronymGrasps, kAcronymQualities):
//   /grasps/transforms (N,4,4) f64          X_OG in the object (mesh) frame
//   /grasps/qualities/flex/object_in_gripper (N,) i64 0/1
//   /grasps/qualities/flex/object_motion_during_{closing,shaking}_{linear,angular} (N,) f64
//   /gripper/type "panda", /gripper/configuration (1,) f64 = 0.04
//   /object/file (the object set's .obj, in metres), /object/scale (1), /object/density,
//   /object/friction, /object/mass,
//   /object/volume, /object/com (3,), /object/inertia (3,3)
// The dataset names say "flex" because readers hard-code them; the root attribute `simulator`
// says the labels come from graspflow's MuJoCo shake test (ACRONYM's files have no attributes),
// `label_protocol` under which protocol (the shards'; they must agree).
#pragma once

#include <filesystem>
#include <vector>

#include "graspflow/objects/object.h"

namespace graspflow::dataset {

struct AcronymExportSummary {
  std::size_t files = 0, grasps = 0;
};

// Reads every shard of `shards_dir` (all of one label protocol), one at a time, and writes
// <out_dir>/<object name>.h5 for each object with grasps; each object's grasps must be
// together in shard order (as graspflow label writes them). The files appear together at the
// end (none on failure). `objects_dir` is the object set the shards were labeled on (for mesh
// files and mass properties); objects are matched by name.
AcronymExportSummary export_acronym(const std::filesystem::path& shards_dir,
                                    const std::filesystem::path& objects_dir,
                                    const std::filesystem::path& out_dir);

}  // namespace graspflow::dataset
