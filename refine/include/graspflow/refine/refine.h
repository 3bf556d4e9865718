// Grasp refinement: GraspFlow's Euler-Maruyama flows (KL, logD, JS) on R^3 x SO(3), and the
// Metropolis-Hastings and GraspNet gradient-ascent baselines, on a batch of grasps, with
// evaluation and wall-time accounting so methods can be compared at matched compute.
//
// Every grasp has its own random stream Rng(seed, {grasp index}) and is updated independently,
// so results are identical for any thread count and batch split (unless a wall-time budget
// stops the run, which depends on the machine).
//
// Scores: the composite score of grasp i after iteration t is P = prod_k sigmoid(d_k); t = 0 is
// the initial grasp. Tangent space and gradients: classifier.h.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "graspflow/refine/classifier.h"
#include "graspflow/refine/config.h"

namespace graspflow::refine {

// Adding a method: a value here, its name in refine.cc's kMethodNames, a function there
// returning its Step (propose, accept) with its case in step_for(), and the name in
// RefineConfig's method choice (config.h) and configs/refine.yaml.
enum class Method { kKl, kLogd, kJs, kMh, kGradient };
// Fails listing the known names.
Method parse_method(std::string_view name);
std::string method_name(Method method);

struct Budget {
  std::int64_t max_evaluations = 0;  // 0: none
  double max_wall_s = 0.0;           // 0: none
};

struct ComputeUsed {
  // Grasp evaluations of the composite (each runs every classifier once).
  std::int64_t value_evaluations = 0;     // value only
  std::int64_t gradient_evaluations = 0;  // value and gradient
  double wall_s = 0.0;
  std::int64_t total_evaluations() const { return value_evaluations + gradient_evaluations; }
};

// The budget that gives another method the compute `used` by a run: by "time" (wall seconds) or
// by "evaluations" (total grasp evaluations). Fails on another `by`.
Budget matched_budget(const ComputeUsed& used, std::string_view by);

struct RefineOptions {
  Method method = Method::kKl;
  int iterations = 50;  // maximum; a budget may stop the run earlier
  FlowConfig flow;
  MhConfig mh;
  GradientConfig gradient;
  Budget budget;
  std::uint64_t seed = 0;
  int threads = 1;
};

// RefineOptions from a config (its method, iterations, method sections and budget).
RefineOptions options_from_config(const RefineConfig& config, std::uint64_t seed, int threads);

struct RefineResult {
  std::size_t n = 0;                   // grasps
  std::size_t k = 0;                   // classifiers
  int iterations = 0;                  // iterations run
  std::vector<Pose> X_OG;              // refined grasps
  std::vector<double> scores;          // n x (iterations + 1), row-major, composite P
  std::vector<double> logits;          // n x k, row-major: every classifier's final logit
  std::vector<double> initial_logits;  // n x k: on the input grasps
  std::vector<std::int32_t> accepted;  // MH: accepted moves per grasp; others: 0
  std::vector<std::uint8_t> frozen;    // flows, gradient: frozen above flow.freeze_above
  ComputeUsed used;
  std::string stop_reason;  // "iterations", "evaluation budget", "time budget", "all frozen"

  double score(std::size_t i, int t) const {
    return scores[i * static_cast<std::size_t>(iterations + 1) + static_cast<std::size_t>(t)];
  }
  double final_score(std::size_t i) const { return score(i, iterations); }
};

// Fails unless there is at least one grasp and every pose is finite and rigid (rotation
// orthonormal to 1e-6); the message names the first bad grasp.
void check_grasps(std::span<const Pose> X_OG);

RefineResult refine(std::span<const Pose> X_OG, std::span<const ClassifierPtr> classifiers,
                    const Scene& scene, const RefineOptions& options);

// The classifiers named (known: "execution", "handover"), configured from `config`. The
// handover classifier needs the centroid of config.handover.part: from `handover_point_O` if
// given, else from `object`. Fails on unknown or repeated names, or a missing object or part.
std::vector<ClassifierPtr> make_classifiers(const std::vector<std::string>& names,
                                            const RefineConfig& config,
                                            const objects::ObjectModel* object,
                                            std::optional<Vec3> handover_point_O = std::nullopt);

}  // namespace graspflow::refine
