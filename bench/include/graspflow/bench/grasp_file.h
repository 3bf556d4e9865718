// Sampled grasp files (graspflow sample):
//   /transforms  float64 (N,4,4)  X_OG row-major (objects/grasp_io.h), metres
//   /scores      float64 (N,)     the sampler's score, higher is better (when it scores)
// root attributes: schema "graspflow.grasps", schema_version 1, object, sampler, cloud_from, seed,
// config (the sampler's YAML), graspflow_version, project_revision, mujoco_version,
// hdf5_version. Written atomically.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/core/pose.h"

namespace graspflow::bench {

inline constexpr h5::Schema kGraspSchema{"graspflow.grasps", 1, "grasp file"};

struct GraspFile {
  std::vector<Pose> X_OG;
  std::vector<double> scores;  // empty when the sampler does not score
  std::string object, sampler, config_yaml;
  std::string cloud_from;  // "mesh" or "observation": the points the sampler worked on
  std::uint64_t seed = 0;
};

void write_grasp_file(const std::filesystem::path& path, const GraspFile& grasps);
GraspFile read_grasp_file(const std::filesystem::path& path);

}  // namespace graspflow::bench
