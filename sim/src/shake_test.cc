#include "graspflow/sim/shake_test.h"

#include <cmath>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/objects/grasp_frame.h"

namespace graspflow::sim {
namespace {

struct RelativeMotion {
  double linear_m, angular_rad;
};

RelativeMotion motion_between(const Pose& a, const Pose& b) {
  const Pose delta = a.inverse() * b;
  return {delta.translation().norm(), Eigen::AngleAxisd(delta.linear()).angle()};
}

// The hand's offset in the grasp frame along a there-and-back leg at phase s in [0, 1].
Pose leg_offset(bool rotation, double amplitude, const Vec3& axis, double s) {
  const double shape = std::pow(std::sin(std::numbers::pi * s), 2);
  Pose M = Pose::Identity();
  if (!rotation) {
    M.translation() = amplitude * shape * Vec3::UnitZ();
    return M;
  }
  // About `axis` through the pad centre (TCP), so a held object turns in place.
  const Vec3 pivot(0, 0, grasp_frame::kTcpZ);
  M.linear() = Eigen::AngleAxisd(amplitude * shape, axis).toRotationMatrix();
  M.translation() = pivot - M.linear() * pivot;
  return M;
}

}  // namespace

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::kHeld:
      return "held";
    case Outcome::kDropped:
      return "dropped";
    case Outcome::kCollision:
      return "collision";
    case Outcome::kEmpty:
      return "empty";
    case Outcome::kSimUnstable:
      return "sim_unstable";
  }
  return "unknown";
}

const char* trial_phase_name(TrialPhase phase) {
  switch (phase) {
    case TrialPhase::kClosing:
      return "closing";
    case TrialPhase::kSettling:
      return "settling";
    case TrialPhase::kMotion:
      return "motion";
  }
  return "unknown";
}

ShakeTest::ShakeTest(const ShakeConfig& config) : config_(config) {
  validate_config(config_);
  axis_G_ = Vec3(config_.rotation_axis[0], config_.rotation_axis[1], config_.rotation_axis[2]);
  if (axis_G_.norm() < 1e-9) fail("shake.rotation_axis", "must not be the zero vector");
  axis_G_.normalize();
  const double rotation_rad = config_.rotation_deg * std::numbers::pi / 180.0;
  for (const std::string& motion : config_.motions) {
    if (motion == "forward")
      legs_.push_back({false, config_.translation_m, config_.translation_time_s});
    else if (motion == "backward")
      legs_.push_back({false, -config_.translation_m, config_.translation_time_s});
    else if (motion == "pitch_up")
      legs_.push_back({true, rotation_rad, config_.rotation_time_s});
    else if (motion == "pitch_down")
      legs_.push_back({true, -rotation_rad, config_.rotation_time_s});
    else
      fail("shake.motions", "unknown motion '{}' (known: forward, backward, pitch_up, pitch_down)",
           motion);
  }
}

TrialResult ShakeTest::run(WorldData& data, const Pose& X_OG, TrialObserver* observer) const {
  TrialResult result;
  const double dt = data.world().model()->opt.timestep;
  const Pose X_WG0 = X_OG;  // the object starts at the world origin
  data.reset(X_WG0, grasp_frame::kMaxFingerOpening);
  const Pose X_WO_start = data.object_pose();
  auto unstable = [&] {
    result.outcome = Outcome::kSimUnstable;
    result.sim_time_s = data.simulated_time();
    return result;
  };
  TrialPhase phase = TrialPhase::kClosing;
  int motion = -1;
  auto step = [&] {
    ++result.steps;
    const bool ok = data.step();
    if (observer) observer->on_step(data, phase, motion);
    return ok;
  };

  // Close until both fingers stall (or the closing time runs out).
  data.command_close();
  int still_steps = 0;
  while (data.simulated_time() < config_.close_time_s) {
    if (!step()) return unstable();
    // Stalled: slow, and stopped by the object (both pads on it) or by each other.
    const bool stopped =
        (data.pad_touches_object(0) && data.pad_touches_object(1)) || data.finger_width() < 1e-3;
    still_steps = stopped && data.finger_speed() < config_.stall_speed_m_s ? still_steps + 1 : 0;
    if (still_steps >= 5) break;
  }
  phase = TrialPhase::kSettling;
  for (double t = 0; t < config_.settle_time_s; t += dt)
    if (!step()) return unstable();
  const Pose X_WO_closed = data.object_pose();
  const RelativeMotion closing = motion_between(X_WO_start, X_WO_closed);
  result.closing_linear_m = closing.linear_m;
  result.closing_angular_rad = closing.angular_rad;
  const Pose X_GO_closed = data.hand_pose().inverse() * X_WO_closed;

  auto finish = [&](Outcome outcome) {
    const RelativeMotion shaking =
        motion_between(X_GO_closed, data.hand_pose().inverse() * data.object_pose());
    result.shaking_linear_m = shaking.linear_m;
    result.shaking_angular_rad = shaking.angular_rad;
    result.final_width_m = data.finger_width();
    result.sim_time_s = data.simulated_time();
    result.outcome = outcome;
    return result;
  };
  const bool gripped = data.pad_touches_object(0) && data.pad_touches_object(1);
  if (!gripped) return finish(Outcome::kDropped);

  phase = TrialPhase::kMotion;
  for (const Leg& leg : legs_) {
    ++motion;
    const int steps = std::max(1, static_cast<int>(std::lround(leg.duration_s / dt)));
    for (int k = 1; k <= steps; ++k) {
      const double s = static_cast<double>(k) / steps;
      data.set_hand_target(X_WG0 * leg_offset(leg.rotation, leg.amplitude, axis_G_, s));
      if (!step()) return unstable();
      const Pose X_GO = data.hand_pose().inverse() * data.object_pose();
      if ((X_GO.translation() - X_GO_closed.translation()).norm() > config_.lost_distance_m)
        return finish(Outcome::kDropped);
    }
  }
  TrialResult final_result = finish(Outcome::kDropped);
  // Pads that passed each other (width <= 0) touch the object from inside it, not around it:
  // a contact resolution failure, never a hold (they were 100 % of fork and scissors holds
  // under MuJoCo's MPR contacts).
  const bool held =
      final_result.final_width_m > 0 && data.pad_touches_object(0) && data.pad_touches_object(1) &&
      final_result.shaking_linear_m <= config_.hold_translation_m &&
      final_result.shaking_angular_rad <= config_.hold_rotation_deg * std::numbers::pi / 180.0;
  final_result.outcome = held ? Outcome::kHeld : Outcome::kDropped;
  return final_result;
}

}  // namespace graspflow::sim
