// Grasp classifiers for refinement, and the tangent space their gradients live in.
//
// Tangent space (used by every classifier, flow and baseline in graspflow::refine): a grasp
// X_OG = (R, t) is perturbed by xi = [v; phi] (6-vector) as
//
//     t <- t + v          v   in the object frame O, m
//     R <- R exp([phi]x)  phi in the grasp frame G (right perturbation), rad
//
// so a classifier's gradient is [dd/dv; dd/dphi] with the same convention: the translation part
// in logit per m in O, the rotation part in logit per rad about G's own axes. (This is the
// R^3 x SO(3) product structure, not the SE(3) exponential: translation and rotation steps are
// independent and take separate step sizes.)
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/pose.h"
#include "graspflow/objects/object.h"

namespace graspflow::refine {

using Tangent = Eigen::Matrix<double, 6, 1>;

// X ⊕ xi as documented above. The rotation is re-orthonormalised (one polar Newton step), so
// rotations stay orthonormal to rounding however many steps are taken.
Pose retract(const Pose& X_OG, const Tangent& xi);
// Pulls R back onto SO(3) (one Newton step of the polar decomposition, R (3 I - R^T R) / 2).
Mat3 reorthonormalize(const Mat3& R);

// What the classifiers see besides the grasps (not render::Observation, the camera's fused cloud).
struct Scene {
  const objects::ObjectModel* object = nullptr;  // may be null for analytic classifiers
  const std::vector<Vec3>* cloud_O = nullptr;    // object point cloud in O, m (optional)
  Pose X_OB = Pose::Identity();                  // robot base B in the object frame O
};

// Per-grasp memory a classifier keeps between calls of one refinement run (the execution
// classifier's last joint solution, which warm-starts its IK). Rows are indexed by grasp id.
class ClassifierState {
 public:
  virtual ~ClassifierState() = default;
};

// A classifier of one binary property c (stable, executable, handover-able...): it gives each
// grasp's logit d = log p(c=1|g) - log p(c=0|g), so p = sigmoid(d), and optionally the
// gradient of d in the tangent space above. Learned models plug in through the same interface.
class Classifier {
 public:
  virtual ~Classifier() = default;
  virtual std::string name() const = 0;
  // State for a run over n grasps; nullptr if the classifier keeps none.
  virtual std::unique_ptr<ClassifierState> make_state(std::size_t n) const {
    (void)n;
    return nullptr;
  }
  // For each k: logit[k] = d(X_OG[k]) and, unless `gradient` is empty, gradient[k] = grad d.
  // ids[k] is grasp k's row in `state` (which may be null: no warm start). Called concurrently
  // on disjoint ids; must give the same result whatever the batch split.
  virtual void evaluate(std::span<const Pose> X_OG, std::span<const std::size_t> ids,
                        const Scene& scene, ClassifierState* state, std::span<double> logit,
                        std::span<Tangent> gradient) const = 0;

  // True: evaluate() wants all grasps of an iteration in one call from the refining thread (a
  // model that runs its own threads, like LibTorch's); false: called on blocks in parallel.
  virtual bool batched() const { return false; }

  // Convenience: one grasp, no state.
  double logit(const Pose& X_OG, const Scene& scene, Tangent* gradient = nullptr) const;
};

using ClassifierPtr = std::shared_ptr<const Classifier>;

// Several classifiers combined under conditional independence (the paper): the composite
// success probability is P = prod_i p_i = prod_i sigmoid(d_i).
//
// log P = -sum_i softplus(-d_i) (computed without underflow).
double composite_log_score(std::span<const double> logits);

// The drifts of reference section 7, for K classifiers with logits d_i and gradients g_i,
// P = prod p_i and r = (1 - P) / P:
//   KL   v = grad[sum_i log p_i - log(1 - P)] = sum_i sigmoid(-d_i) g_i / (1 - P)
//        (= grad logit(P); one classifier: g)
//   logD v = sum_i grad log p_i = sum_i sigmoid(-d_i) g_i          (one classifier: sigmoid(-d) g)
//   JS   v = -P grad log r = P * v_KL                              (one classifier: sigmoid(d) g)
enum class Drift { kKl, kLogd, kJs };
Tangent composite_drift(Drift drift, std::span<const double> logits,
                        std::span<const Tangent> gradients);

// Numerically stable helpers.
double sigmoid(double x);
double softplus(double x);  // log(1 + e^x)

}  // namespace graspflow::refine
