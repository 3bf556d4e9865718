// The learned models, run with LibTorch from TorchScript files (this header is torch-free; only
// learn/src includes LibTorch).
//
// Both models are TorchScript modules, so a model trained in Python PyTorch can replace ours and
// ours load in Python with torch.jit.load. The contract (all float32, metres, frame O = the
// object frame of the observation and of the grasps, grasp frame G of grasp_frame.h):
//
// Stability classifier (kind "graspflow.stability"):
//   forward(points: Tensor[P,3], grasps: Tensor[B,4,4]) -> Tensor[B]
//     points  the object's observed cloud in O (graspflow observe: P = num_points, 1024)
//     grasps  X_OG, homogeneous, rotation-orthonormal
//     returns the logit of "stable in the shake test" for each grasp; must be differentiable in
//     `grasps` (the pose gradient is taken by autograd through it).
// Grasp VAE (kind "graspflow.vae"):
//   forward(points: Tensor[P,3], z: Tensor[B,L]) -> Tensor[B,4,4]   decoder: X_OG for each z
//     (samplers draw z ~ N(0, I); graspflow's anchored VAE turns its last latent into the choice
//     of an anchor point, train.h, so L = latent_size + 1 of its training config)
//   encode(points: Tensor[P,3], grasps: Tensor[B,4,4]) -> Tensor[B,2L]   [mean, log variance]
// Attributes on both: kind (str), contract_version (int, 1), num_points (int), provenance (str:
// YAML with the training config, seed, data and versions); the VAE also has latent_size (int).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/pose.h"
#include "graspflow/refine/classifier.h"

namespace graspflow::learn {

inline constexpr const char* kStabilityKind = "graspflow.stability";
inline constexpr const char* kVaeKind = "graspflow.vae";
inline constexpr std::int64_t kContractVersion = 1;
// Grasps per stability-model call (StabilityModel::evaluate).
inline constexpr std::size_t kDefaultStabilityChunk = 200;

// Sets LibTorch's intra-op threads (call once per process before using a model).
void set_torch_threads(int threads);
// LibTorch's float32 matrix-product rate here (GFLOP/s, a 1024 x 1024 product, median of
// `repeats`): the baseline of the model benchmarks, and a check that OpenBLAS is in use.
double matmul_gflops(int repeats = 10);

// A loaded stability classifier. Thread-compatible: evaluate() from one thread at a time.
class StabilityModel {
 public:
  // Fails naming the file when it is missing, not TorchScript, of another kind or contract.
  // `double_precision` runs the model in float64 (for gradient checks; float32 otherwise).
  static StabilityModel load(const std::filesystem::path& path, bool double_precision = false);
  // Writes the model (TorchScript) atomically.
  void save(const std::filesystem::path& path) const;
  StabilityModel(StabilityModel&&) noexcept;
  StabilityModel& operator=(StabilityModel&&) noexcept;
  ~StabilityModel();

  int num_points() const;
  const std::string& provenance() const;
  const std::filesystem::path& path() const;

  // Logits for grasps X_OG given the cloud (O, m; exactly num_points() finite points) and,
  // when `gradient` is not empty, their gradients in refine's tangent space (classifier.h).
  // Grasps go through the model in chunks of `batch` (its tensors then stay under glibc's
  // mmap threshold and are reused; larger chunks are slower here).
  void evaluate(std::span<const Vec3> cloud_O, std::span<const Pose> X_OG, std::span<double> logit,
                std::span<refine::Tangent> gradient,
                std::size_t batch = kDefaultStabilityChunk) const;

  struct Impl;

 private:
  explicit StabilityModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The stability model as a refine classifier ("stability") on scene.cloud_O. Batched: refine()
// hands it every grasp of an iteration at once and LibTorch runs its own threads.
class StabilityClassifier final : public refine::Classifier {
 public:
  explicit StabilityClassifier(std::shared_ptr<const StabilityModel> model)
      : model_(std::move(model)) {}
  std::string name() const override { return "stability"; }
  bool batched() const override { return true; }
  void evaluate(std::span<const Pose> X_OG, std::span<const std::size_t> ids,
                const refine::Scene& scene, refine::ClassifierState* state, std::span<double> logit,
                std::span<refine::Tangent> gradient) const override;

 private:
  std::shared_ptr<const StabilityModel> model_;
};

// A loaded grasp VAE.
class VaeModel {
 public:
  static VaeModel load(const std::filesystem::path& path);
  VaeModel(VaeModel&&) noexcept;
  VaeModel& operator=(VaeModel&&) noexcept;
  ~VaeModel();

  int num_points() const;
  int latent_size() const;
  const std::string& provenance() const;

  // Decodes latents z (n x latent_size, row-major) into grasps X_OG.
  std::vector<Pose> decode(std::span<const Vec3> cloud_O, std::span<const double> z) const;
  // n grasps from z ~ N(0, I) drawn from Rng(seed, {stream}).
  std::vector<Pose> sample(std::span<const Vec3> cloud_O, std::size_t n, std::uint64_t seed,
                           std::uint64_t stream = 0) const;

  struct Impl;

 private:
  explicit VaeModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace graspflow::learn
