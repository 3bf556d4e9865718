// Grasp pose files. Every graspflow file that holds grasps stores them as
//   /transforms  float64 (N, 4, 4)  X_OG, row-major: the grasp frame G (grasp_frame.h) in the
//                                   object frame O, metres
// with attributes `schema` and `schema_version` on the root. ACRONYM files keep the same poses
// at /grasps/transforms; read_grasp_poses() accepts both.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/core/pose.h"

namespace graspflow::sim {

// Writes `X_OG` as the (N,4,4) dataset `name` (default "transforms") at `loc`.
void write_grasp_poses(const h5::Location& loc, std::span<const Pose> X_OG,
                       const std::string& name = "transforms");

// Reads the poses of a graspflow grasp file, shard or ACRONYM file. Every pose is checked
// (finite, orthonormal rotation to 1e-6, last row 0 0 0 1); the error names the file, the
// dataset and the first bad row.
std::vector<Pose> read_grasp_poses(const std::filesystem::path& file);
std::vector<Pose> read_grasp_poses(const h5::Location& loc, const std::string& name);

}  // namespace graspflow::sim
