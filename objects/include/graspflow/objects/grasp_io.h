// Grasp pose files. Every graspflow file that holds grasps stores them as
//   /transforms  float64 (N, 4, 4)  X_OG, row-major: the grasp frame G (grasp_frame.h) in the
//                                   object frame O, metres
// with attributes `schema` and `schema_version` on the root. ACRONYM files keep the same poses
// at /grasps/transforms; read_grasp_poses() accepts both. Shards (and merged datasets, and
// `graspflow label --poses` outputs) also name each row's object: /object_index into
// /objects/name, and /grasp_index within that object.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/core/pose.h"

namespace graspflow::objects {

// Writes `X_OG` as the (N,4,4) dataset `name` (default "transforms") at `loc`.
void write_grasp_poses(const h5::Location& loc, std::span<const Pose> X_OG,
                       const std::string& name = "transforms");

// Reads the poses of a graspflow grasp file, shard or ACRONYM file. Every pose is checked
// (finite, orthonormal rotation to 1e-6, last row 0 0 0 1); the error names the file, the
// dataset and the first bad row.
std::vector<Pose> read_grasp_poses(const std::filesystem::path& file);
std::vector<Pose> read_grasp_poses(const h5::Location& loc, const std::string& name);

// The rows of one object in a table whose row i is of object names[object_index[i]], sorted by
// grasp_index (stable). `object` empty: the table's only object with rows. Fails, naming `file`
// and the objects with rows, when `object` is empty and there are several, or has no rows.
struct ObjectRows {
  std::string object;  // the selected object ("" for a table without rows)
  std::vector<std::size_t> rows;
};
ObjectRows select_object_rows(const std::string& file, const std::vector<std::string>& names,
                              std::span<const std::int32_t> object_index,
                              std::span<const std::int64_t> grasp_index, const std::string& object);

// The poses of `file` (as read_grasp_poses) that are of object `object`. A file that names its
// rows' objects (a shard) gives that object's rows in grasp_index order and fails as
// select_object_rows does; `names_objects` tells whether it did. Other files (grasp files,
// ACRONYM files) give all their poses.
std::vector<Pose> read_object_poses(const std::filesystem::path& file, const std::string& object,
                                    bool* names_objects = nullptr);
// The objects with rows in `file`, in order of first appearance; empty if the file does not
// name its rows' objects.
std::vector<std::string> pose_file_objects(const std::filesystem::path& file);

}  // namespace graspflow::objects
