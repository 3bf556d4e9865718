// The execution classifier (GraspFlow): can the Panda arm, its base at Scene::X_OB,
// execute the grasp with a well-conditioned configuration?
//
//   X_BF = X_OB^-1 X_OG X_GF  (X_GF = panda::flange_in_grasp(): the grasp frame is the hand
//                              base, which is the flange rotated; no translation)
//   w(X) = max over q7 in [-2.8973 + m, 2.8973 - m] and the IK branches of the valid
//          solutions' manipulability sqrt(det(J J^T)): a sweep of q7_samples values, then (with
//          refine_q7) the continuous optimum of the best branch around the best sample, found
//          by a bracketed root search on dw/dq7 along the arm's self-motion;
//   d    = C (w - w_th)  where some solution is within the joint limits;
//   d    = -C w_th - unreachable_gain * e  otherwise (e: see ExecutionConfig; smallest over the
//          sweep, so the gradient points towards the nearest reachable poses).
//
// Gradient, reachable: analytic. By the envelope theorem dw/dX is the derivative at fixed q7
// (the optimum), dq_1..6 = J_6^-1 dX (the grasp twist mapped into B), dw/dq analytic
// (panda::manipulability). Unreachable: central differences of e at the minimising q7 and
// branch, step 1e-6 (m, rad).
//
// Warm start (ExecutionConfig::warm_start, when a state is given): a grasp that had a valid
// solution at its last evaluation is searched only within +- warm_start_window_rad of its last
// q7 on its last branch (then refined); a full sweep runs when none of those is valid. This
// follows the optimum continuously as the grasp moves, at a fraction of the sweep's cost, but
// does not jump to another branch that became better.
#pragma once

#include "graspflow/refine/classifier.h"
#include "graspflow/refine/config.h"
#include "graspflow/refine/panda.h"

namespace graspflow::refine {

class ExecutionClassifier : public Classifier {
 public:
  explicit ExecutionClassifier(ExecutionConfig config);
  std::string name() const override { return "execution"; }
  std::unique_ptr<ClassifierState> make_state(std::size_t n) const override;
  void evaluate(std::span<const Pose> X_OG, std::span<const std::size_t> ids, const Scene& scene,
                ClassifierState* state, std::span<double> logit,
                std::span<Tangent> gradient) const override;

  struct Solution {
    bool reachable = false;
    double w = 0.0;                           // best manipulability (reachable)
    double excess = 0.0;                      // smallest excess (unreachable), rad-equivalent
    panda::Joints q = panda::Joints::Zero();  // the solution (reachable) or its nearest try
    int branch = -1;
  };
  // The best solution for a flange pose by a full sweep (refined if configured).
  Solution solve(const Pose& X_BF) const;
  // Warm-started from `hint` (falls back to solve()).
  Solution solve_near(const Pose& X_BF, const Solution& hint) const;
  // The flange pose of a grasp for this observation.
  static Pose flange_pose(const Pose& X_OG, const Scene& scene);
  double logit_of(const Solution& s) const;
  // True if some IK solution within the joint limits exists on the q7 sweep.
  bool reachable(const Pose& X_OG, const Scene& scene) const;
  const ExecutionConfig& config() const { return config_; }

 private:
  Solution refine(const Pose& X_BF, Solution best, double step) const;
  double branch_excess(const Pose& X_BF, double q7, int branch) const;
  Tangent gradient_of(const Pose& X_OG, const Scene& scene, const Solution& s) const;

  ExecutionConfig config_;
  double q7_lo_, q7_hi_;
};

}  // namespace graspflow::refine
