#include "graspflow/refine/execution.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "graspflow/core/error.h"

namespace graspflow::refine {

namespace {

struct Hint {
  bool has = false;
  double q7 = 0;
  int branch = -1;
};

class ExecutionState : public ClassifierState {
 public:
  explicit ExecutionState(std::size_t n) : hints(n) {}
  std::vector<Hint> hints;
};

// w and its slope along the self-motion at fixed flange pose (q7 as the parameter).
struct SelfMotion {
  double w = 0;
  double slope = 0;  // dw/dq7 with q1..q6 following the IK
};

SelfMotion self_motion(const panda::Joints& q) {
  const panda::Chain c = panda::chain(q);
  const panda::Jacobian J = panda::jacobian(c);
  panda::Joints dw;
  SelfMotion m;
  m.w = panda::manipulability(c, J, &dw);
  const Eigen::Matrix<double, 6, 1> n6 = -J.leftCols<6>().partialPivLu().solve(J.col(6));
  m.slope = dw.head<6>().dot(n6) + dw[6];
  return m;
}

}  // namespace

Pose base_in_object(const ExecutionConfig& config) {
  Pose X_BO = Pose::Identity();
  const auto& p = config.object_position_in_base_m;
  const auto& r = config.object_rpy_in_base_rad;
  X_BO.translation() = Vec3(p[0], p[1], p[2]);
  X_BO.linear() = (Eigen::AngleAxisd(r[2], Vec3::UnitZ()) * Eigen::AngleAxisd(r[1], Vec3::UnitY()) *
                   Eigen::AngleAxisd(r[0], Vec3::UnitX()))
                      .toRotationMatrix();
  return X_BO.inverse();
}

ExecutionClassifier::ExecutionClassifier(ExecutionConfig config) : config_(std::move(config)) {
  validate_config(config_);
  q7_lo_ = panda::kJointMin[6] + config_.q7_margin_rad;
  q7_hi_ = panda::kJointMax[6] - config_.q7_margin_rad;
}

std::unique_ptr<ClassifierState> ExecutionClassifier::make_state(std::size_t n) const {
  return std::make_unique<ExecutionState>(n);
}

Pose ExecutionClassifier::flange_pose(const Pose& X_OG, const Scene& scene) {
  return scene.X_OB.inverse() * X_OG * panda::flange_in_grasp();
}

bool ExecutionClassifier::reachable(const Pose& X_OG, const Scene& scene) const {
  const Pose X_BF = flange_pose(X_OG, scene);
  const int n = config_.q7_samples;
  for (int j = 0; j < n; ++j) {
    const panda::IkResult r =
        panda::inverse_kinematics(X_BF, q7_lo_ + j * (q7_hi_ - q7_lo_) / (n - 1));
    for (const auto& s : r.solution)
      if (s.valid) return true;
  }
  return false;
}

double ExecutionClassifier::logit_of(const Solution& s) const {
  if (s.reachable) return config_.C * (s.w - config_.w_th);
  return -config_.C * config_.w_th - config_.unreachable_gain * s.excess;
}

double ExecutionClassifier::branch_excess(const Pose& X_BF, double q7, int branch) const {
  double reach = 0;
  const panda::IkSolution s = panda::inverse_kinematics(X_BF, q7, branch, &reach);
  if (s.exists) return panda::limit_excess(s.q);
  return config_.reach_rad_per_m * reach;
}

ExecutionClassifier::Solution ExecutionClassifier::solve(const Pose& X_BF) const {
  const int n = config_.q7_samples;
  const double step = (q7_hi_ - q7_lo_) / (n - 1);
  Solution best;
  best.w = -1;
  std::array<Solution, panda::kBranches> per_branch;  // each branch's best sample
  for (int j = 0; j < n; ++j) {
    const double q7 = q7_lo_ + j * step;
    const panda::IkResult r = panda::inverse_kinematics(X_BF, q7);
    for (int b = 0; b < panda::kBranches; ++b) {
      const panda::IkSolution& s = r.solution[static_cast<std::size_t>(b)];
      if (!s.valid) continue;
      const double w = panda::manipulability(s.q);
      Solution& pb = per_branch[static_cast<std::size_t>(b)];
      if (!pb.reachable || w > pb.w) pb = {true, w, 0.0, s.q, b};
      if (w > best.w) best = pb;
    }
  }
  if (best.reachable && config_.refine_q7) {
    // Refine every branch whose best sample is within 10 % of the best: branches that differ
    // by a shoulder flip have the same w, and which sample wins is then down to rounding.
    const double w0 = best.w;
    for (const Solution& pb : per_branch) {
      if (!pb.reachable || pb.w < 0.9 * w0) continue;
      const Solution refined = refine(X_BF, pb, step);
      if (refined.w > best.w || (refined.w == best.w && refined.branch < best.branch))
        best = refined;
    }
    return best;
  }
  if (best.reachable) return config_.refine_q7 ? refine(X_BF, best, step) : best;
  // Unreachable: the smallest excess over the sweep and branches.
  best = Solution{};
  best.excess = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    const double q7 = q7_lo_ + j * step;
    for (int b = 0; b < panda::kBranches; ++b) {
      const double e = branch_excess(X_BF, q7, b);
      if (e < best.excess) {
        best.excess = e;
        best.branch = b;
        best.q[6] = q7;
      }
    }
  }
  return best;
}

ExecutionClassifier::Solution ExecutionClassifier::solve_near(const Pose& X_BF,
                                                              const Solution& hint) const {
  if (!hint.reachable) return solve(X_BF);
  const int n = config_.warm_start_samples;
  const double win = config_.warm_start_window_rad;
  const double step = n > 1 ? 2 * win / (n - 1) : win;
  Solution best;
  best.w = -1;
  for (int j = 0; j < n; ++j) {
    const double q7 = n > 1 ? hint.q[6] - win + j * step : hint.q[6];
    if (q7 < q7_lo_ || q7 > q7_hi_) continue;
    const panda::IkSolution s = panda::inverse_kinematics(X_BF, q7, hint.branch, nullptr);
    if (!s.valid) continue;
    const double w = panda::manipulability(s.q);
    if (w > best.w) {
      best.reachable = true;
      best.w = w;
      best.q = s.q;
      best.branch = hint.branch;
    }
  }
  if (!best.reachable) return solve(X_BF);
  return config_.refine_q7 ? refine(X_BF, best, step) : best;
}

ExecutionClassifier::Solution ExecutionClassifier::refine(const Pose& X_BF, Solution best,
                                                          double step) const {
  // Bracket the root of dw/dq7 next to the best sample, then Illinois false position.
  struct Point {
    double q7;
    SelfMotion m;
    panda::Joints q;
  };
  auto eval = [&](double q7, Point& p) {
    const panda::IkSolution s = panda::inverse_kinematics(X_BF, q7, best.branch, nullptr);
    if (!s.valid) return false;
    p = {q7, self_motion(s.q), s.q};
    return true;
  };
  Point mid;
  if (!eval(best.q[6], mid)) return best;
  // The neighbour on the uphill side; if it violates a joint limit, halve towards the sample.
  auto neighbour = [&](double dir, Point& p) {
    for (int halving = 0; halving < 8; ++halving) {
      const double q7 = std::clamp(mid.q7 + dir * step / (1 << halving), q7_lo_, q7_hi_);
      if (q7 == mid.q7) return false;
      if (eval(q7, p)) return true;
    }
    return false;
  };
  Point a, b;  // slope(a) > 0 > slope(b)
  if (mid.m.slope > 0) {
    a = mid;
    if (!neighbour(+1, b) || b.m.slope > 0) return best;
  } else if (mid.m.slope < 0) {
    b = mid;
    if (!neighbour(-1, a) || a.m.slope < 0) return best;
  } else {
    return best;
  }
  auto keep = [&](const Point& p) {
    if (p.m.w > best.w) {
      best.w = p.m.w;
      best.q = p.q;
    }
  };
  keep(a);
  keep(b);
  double fa = a.m.slope, fb = b.m.slope;
  int last = 0;  // +1: a was replaced last, -1: b
  for (int it = 0; it < 60 && b.q7 != a.q7 && std::abs(b.q7 - a.q7) > 1e-10; ++it) {
    double q7 = (a.q7 * fb - b.q7 * fa) / (fb - fa);
    if (!(q7 > std::min(a.q7, b.q7) && q7 < std::max(a.q7, b.q7))) q7 = 0.5 * (a.q7 + b.q7);
    Point p;
    if (!eval(q7, p)) break;
    keep(p);
    if (std::abs(p.m.slope) < 1e-15) break;
    if (p.m.slope > 0) {
      a = p;
      fa = p.m.slope;
      if (last == 1) fb *= 0.5;
      last = 1;
    } else {
      b = p;
      fb = p.m.slope;
      if (last == -1) fa *= 0.5;
      last = -1;
    }
  }
  return best;
}

Tangent ExecutionClassifier::gradient_of(const Pose& X_OG, const Scene& scene,
                                         const Solution& s) const {
  Tangent g;
  if (s.reachable) {
    const panda::Chain c = panda::chain(s.q);
    const panda::Jacobian J = panda::jacobian(c);
    panda::Joints dw;
    panda::manipulability(c, J, &dw);
    // dw = dw_dq6 . J_6^-1 [R_BO dt; R_BO R_OG dphi]
    const Eigen::Matrix<double, 6, 1> y =
        J.leftCols<6>().transpose().partialPivLu().solve(dw.head<6>());
    const Mat3 R_BO = scene.X_OB.linear().transpose();
    g.head<3>() = R_BO.transpose() * y.head<3>();
    g.tail<3>() = (R_BO * X_OG.linear()).transpose() * y.tail<3>();
    return config_.C * g;
  }
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    Tangent e = Tangent::Zero();
    e[i] = h;
    const double up = branch_excess(flange_pose(retract(X_OG, e), scene), s.q[6], s.branch);
    const double down = branch_excess(flange_pose(retract(X_OG, -e), scene), s.q[6], s.branch);
    g[i] = (up - down) / (2 * h);
  }
  return -config_.unreachable_gain * g;
}

void ExecutionClassifier::evaluate(std::span<const Pose> X_OG, std::span<const std::size_t> ids,
                                   const Scene& scene, ClassifierState* state,
                                   std::span<double> logit, std::span<Tangent> gradient) const {
  auto* hints = config_.warm_start ? dynamic_cast<ExecutionState*>(state) : nullptr;
  for (std::size_t k = 0; k < X_OG.size(); ++k) {
    const Pose X_BF = flange_pose(X_OG[k], scene);
    Solution s;
    Hint* hint = hints ? &hints->hints.at(ids[k]) : nullptr;
    if (hint && hint->has) {
      Solution h;
      h.reachable = true;
      h.q[6] = hint->q7;
      h.branch = hint->branch;
      s = solve_near(X_BF, h);
    } else {
      s = solve(X_BF);
    }
    if (hint) *hint = {s.reachable, s.q[6], s.branch};
    logit[k] = logit_of(s);
    if (!gradient.empty()) gradient[k] = gradient_of(X_OG[k], scene, s);
  }
}

}  // namespace graspflow::refine
