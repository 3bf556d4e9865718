// Configuration of `graspflow refine` (configs/refine.yaml holds exactly these defaults).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/pose.h"

namespace graspflow::refine {

// Execution classifier (reference section 2): p = sigmoid(C (w - w_th)) with w the best
// manipulability over a q7 sweep and the IK branches. Defaults are the paper's.
struct ExecutionConfig {
  double C = 100.0;            // logit per unit of manipulability
  double w_th = 0.04;          // manipulability threshold
  int q7_samples = 100;        // sweep of q7 over the joint range shrunk by q7_margin_rad
  double q7_margin_rad = 0.2;  // GraspFlow's margin: q7 in [-2.6973, 2.6973]
  bool refine_q7 = true;       // refine the best sweep sample to the continuous optimum of w
  bool warm_start = true;      // in a run, search near each grasp's last q7 and branch
  double warm_start_window_rad = 0.1;  // +- this around the last q7 ...
  int warm_start_samples = 3;          // ... sampled at this many points
  // Unreachable grasps (no IK solution within limits anywhere on the sweep): logit
  //   d = -C w_th - unreachable_gain * e
  // where e is the smallest excess over the sweep and branches: the joint-limit excess (rad,
  // summed over joints) where an IK solution exists but violates limits, else
  // reach_rad_per_m * the reach excess (m) of the arm's shoulder-elbow-wrist triangle.
  double unreachable_gain = 10.0;  // logit per rad of excess
  double reach_rad_per_m = 10.0;   // weight of a metre of reach excess
  // Where the object frame O sits in the robot base frame B (X_BO): position (m) and roll,
  // pitch, yaw (rad, X_BO.linear = Rz(yaw) Ry(pitch) Rx(roll)).
  std::array<double, 3> object_position_in_base_m{0.5, 0.0, 0.1};
  std::array<double, 3> object_rpy_in_base_rad{0.0, 0.0, 0.0};

  template <class V>
  void visit(V& v) {
    v("C", C, positive());
    v("w_th", w_th, non_negative());
    v("q7_samples", q7_samples, in_range(2, 100000));
    v("q7_margin_rad", q7_margin_rad, in_range(0.0, 2.8));
    v("refine_q7", refine_q7);
    v("warm_start", warm_start);
    v("warm_start_window_rad", warm_start_window_rad, positive());
    v("warm_start_samples", warm_start_samples, in_range(1, 10000));
    v("unreachable_gain", unreachable_gain, non_negative());
    v("reach_rad_per_m", reach_rad_per_m, non_negative());
    v("object_position_in_base_m", object_position_in_base_m);
    v("object_rpy_in_base_rad", object_rpy_in_base_rad);
  }
};

// X_OB, the robot base in the object frame, from the configured X_BO.
Pose base_in_object(const ExecutionConfig& config);

// Handover classifier (reference section 7): the grasp should stay away from the part a person
// takes. With Delta = p_centroid - p_grasp (m, in O), p_grasp the point at point_z_m along the
// grasp frame's z (0: the grasp frame origin, i.e. the paper's g_translation):
//   form "relative" (default): d = C (|Delta|^2 - p_th^2) / p_th^2, dimensionless, 0 at
//                              |Delta| = p_th = 0.04 m, d = -C at the centroid;
//   form "literal":            d = C (|Delta|^2 [m^2] - p_th [m]), the paper's expression taken
//                              literally in SI units (a squared length minus a length: the
//                              boundary falls at |Delta| = sqrt(0.04) m = 0.2 m and d only spans
//                              C * [-0.04, ~0.05] over a hand-sized object).
struct HandoverConfig {
  double C = 10.0;
  double p_th_m = 0.04;
  std::string form = "relative";
  std::string part = "handle";  // label of the object part a person takes
  double point_z_m = 0.0;

  template <class V>
  void visit(V& v) {
    v("C", C, positive());
    v("p_th_m", p_th_m, positive());
    v.choice("form", form, {"relative", "literal"});
    v("part", part);
    v("point_z_m", point_z_m);
  }
};

// Euler-Maruyama flows: g <- g (+) (eta v + sqrt(2 gamma eta) xi), xi ~ N(0, I), with eta =
// eta_trans on the translation (m^2 per logit) and eta_rot on the rotation (rad^2 per logit).
// Paper settings (real robot) are the defaults.
struct FlowConfig {
  double eta_trans = 1e-5;
  double eta_rot = 1e-4;
  double gamma = 1e-4;
  double freeze_above = 1.0;  // a grasp whose composite score P exceeds this stops moving

  template <class V>
  void visit(V& v) {
    v("eta_trans", eta_trans, positive());
    v("eta_rot", eta_rot, positive());
    v("gamma", gamma, non_negative());
    v("freeze_above", freeze_above, unit_interval());
  }
};

// Metropolis-Hastings: proposal t' = t + U(-s_t, s_t)^3, R' = R exp([U(-s_r, s_r)^3]x)
// (symmetric), accepted with probability min(1, P'/P).
struct MhConfig {
  double translation_step_m = 0.02;
  double rotation_step_rad = 0.1;

  template <class V>
  void visit(V& v) {
    v("translation_step_m", translation_step_m, positive());
    v("rotation_step_rad", rotation_step_rad, positive());
  }
};

// GraspNet-style gradient ascent on the composite logit log P - log(1 - P): step
// s (eta_trans g_t, eta_rot g_phi) with s = min(1, max_translation_step_m / |eta_trans g_t|).
struct GradientConfig {
  double eta_trans = 1.0;
  double eta_rot = 1.0;
  double max_translation_step_m = 0.01;

  template <class V>
  void visit(V& v) {
    v("eta_trans", eta_trans, positive());
    v("eta_rot", eta_rot, positive());
    v("max_translation_step_m", max_translation_step_m, positive());
  }
};

// Compute budget (0 = none). Evaluations count grasp evaluations of the composite (value-only
// and value+gradient alike); the run stops before an iteration that would exceed it. The time
// budget stops the run at the iteration boundary nearest to it.
struct BudgetConfig {
  std::int64_t max_evaluations = 0;
  double max_wall_s = 0.0;

  template <class V>
  void visit(V& v) {
    v("max_evaluations", max_evaluations, non_negative());
    v("max_wall_s", max_wall_s, non_negative());
  }
};

struct RefineConfig {
  std::string method = "kl";
  int iterations = 50;
  std::vector<std::string> classifiers{"execution", "handover"};
  FlowConfig flow;
  MhConfig mh;
  GradientConfig gradient;
  BudgetConfig budget;
  ExecutionConfig execution;
  HandoverConfig handover;

  template <class V>
  void visit(V& v) {
    v.choice("method", method, {"kl", "logd", "js", "mh", "gradient"});
    v("iterations", iterations, in_range(1, 1e9));
    v("classifiers", classifiers);
    v.section("flow", flow);
    v.section("mh", mh);
    v.section("gradient", gradient);
    v.section("budget", budget);
    v.section("execution", execution);
    v.section("handover", handover);
  }
};

}  // namespace graspflow::refine
