// LibTorch helpers shared by the model wrappers and the trainers (private to graspflow_learn).
#pragma once

#include <torch/script.h>
#include <torch/torch.h>

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/pose.h"
#include "graspflow/core/rng.h"
#include "graspflow/learn/train.h"

namespace graspflow::learn {

// (n,4,4) tensor of X_OG, and back.
torch::Tensor poses_tensor(std::span<const Pose> X, torch::Dtype dtype = torch::kFloat32);
std::vector<Pose> tensor_poses(const torch::Tensor& X);
// (P,3) tensor of a cloud; fails (naming `where`) on a non-finite point or a count other than
// `expected_points` (when > 0).
torch::Tensor cloud_tensor(std::span<const Vec3> cloud, int expected_points,
                           const std::string& where, torch::Dtype dtype = torch::kFloat32);

// Untrained modules with weights drawn from `rng` (uniform +-1/sqrt(fan in), as torch's Linear).
torch::jit::Module build_stability_module(const StabilityTrainConfig& config, int num_points,
                                          Rng& rng);
torch::jit::Module build_vae_module(const VaeTrainConfig& config, int num_points, Rng& rng);

// Loads a TorchScript file and checks its kind and contract version (errors name the file).
torch::jit::Module load_module(const std::filesystem::path& path, const std::string& kind);
// The module as TorchScript bytes (written with core's write_file_atomically).
std::string module_bytes(torch::jit::Module& module);

// The gripper control points (6,3) of grasp_frame.h and their mirror about the approach axis.
torch::Tensor control_points(torch::Dtype dtype = torch::kFloat32);
// L1 distance (x+y+z, mean over points) of the control points under predicted vs target grasps
// (n,4,4), the smaller of
// the target and its 180-degree turn about the approach axis (the hand is symmetric); (n,).
torch::Tensor control_point_l1(const torch::Tensor& predicted, const torch::Tensor& target);

}  // namespace graspflow::learn
