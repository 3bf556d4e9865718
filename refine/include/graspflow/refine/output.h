// The output file of `graspflow refine` (HDF5, written atomically):
//
//   /transforms          float64 (N,4,4)  refined grasps X_OG (grasp_io.h format)
//   /initial_transforms  float64 (N,4,4)  the input grasps
//   /scores              float64 (N,T+1)  composite score P = prod_k sigmoid(d_k) of each grasp
//                                         before refinement (column 0) and after each iteration
//   /final_scores        float64 (N)      the last column of /scores
//   /final_logits        float64 (N,K)    each classifier's final logit d_k
//   /classifiers         strings (K)      the classifiers' names, in /final_logits' column order
//   /initial_logits      float64 (N,K)    each classifier's logit on the input grasps
//   /accepted            int32   (N)      MH: accepted moves per grasp (0 for other methods)
//   /frozen              uint8   (N)      1 if the grasp was frozen above flow.freeze_above
//   /reachable_initial, /reachable_final  uint8 (N)  execution classifier only: an IK solution
//                                         within the joint limits exists
// Root attributes: schema ("graspflow.refine"), schema_version, method, seed, threads,
// iterations_requested, iterations_run, stop_reason, value_evaluations, gradient_evaluations,
// wall_time_s, config (the full YAML), graspflow_version, project_revision, mujoco_version,
// hdf5_version,
// warnings ("" or one per line; e.g. every initial grasp unreachable from the base pose),
// all_unreachable_initial (0/1, execution classifier only).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/refine/refine.h"

namespace graspflow::refine {

inline constexpr h5::Schema kRefineSchema{"graspflow.refine", 1, "refine output"};

struct RefineReport {
  std::vector<Pose> initial;
  RefineResult result;
  std::vector<std::string> classifier_names;
  std::optional<std::vector<std::uint8_t>> reachable_initial, reachable_final;
  std::string method;
  std::uint64_t seed = 0;
  int threads = 1;
  int iterations_requested = 0;
  std::string config_yaml;
  std::vector<std::string> warnings;
};

// Runs refine() and assembles its report: names, settings, the config as YAML, and, when an
// execution classifier is among `classifiers`, which initial and final grasps are reachable,
// with a warning if none of the initial grasps is (the caller prints rep.warnings).
RefineReport refine_with_report(std::span<const Pose> X_OG,
                                std::span<const ClassifierPtr> classifiers, const Scene& scene,
                                const RefineOptions& options, const RefineConfig& config);

void write_refine_file(const std::filesystem::path& path, const RefineReport& report);

// Reads the compute used by a refine output file (for matched budgets).
ComputeUsed read_compute_used(const std::filesystem::path& path);

}  // namespace graspflow::refine
