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

// A there-and-back leg is two cycloidal rest-to-rest moves of time tau = T / 2 each:
// c(u) = u - sin(2 pi u) / (2 pi), u = t / tau, out to the amplitude A and back. Its peaks:
// velocity 2 A / tau, acceleration 2 pi A / tau^2, jerk 4 pi^2 A / tau^3 (at the start, the turn
// and the end, where velocity and acceleration are zero).
double cycloid(double u) { return u - std::sin(2 * std::numbers::pi * u) / (2 * std::numbers::pi); }

// The shortest half-leg time tau for amplitude A (> 0) within the limits.
double shortest_half_leg_s(double A, double v_max, double a_max, double j_max) {
  const double pi = std::numbers::pi;
  return std::max(
      {2 * A / v_max, std::sqrt(2 * pi * A / a_max), std::cbrt(4 * pi * pi * A / j_max)});
}

}  // namespace

Pose ShakeLeg::offset_at(const Vec3& axis_G, double t_s) const {
  const double half = duration_s / 2;
  const double t = std::clamp(t_s, 0.0, duration_s);
  const double shape = t <= half ? cycloid(t / half) : cycloid((duration_s - t) / half);
  Pose M = Pose::Identity();
  if (!rotation) {
    M.translation() = amplitude * shape * Vec3::UnitZ();
    return M;
  }
  // About the axis through the pad centre (TCP), so a held object turns in place.
  const Vec3 pivot(0, 0, grasp_frame::kTcpZ);
  M.linear() = Eigen::AngleAxisd(amplitude * shape, axis_G).toRotationMatrix();
  M.translation() = pivot - M.linear() * pivot;
  return M;
}

double ShakeLeg::peak_velocity() const { return 2 * std::abs(amplitude) / (duration_s / 2); }
double ShakeLeg::peak_acceleration() const {
  return 2 * std::numbers::pi * std::abs(amplitude) / std::pow(duration_s / 2, 2);
}
double ShakeLeg::peak_jerk() const {
  return 4 * std::numbers::pi * std::numbers::pi * std::abs(amplitude) /
         std::pow(duration_s / 2, 3);
}

ShakeTest::ShakeTest(const ShakeConfig& config) : config_(config) {
  validate_config(config_);
  axis_G_ = Vec3(config_.rotation_axis[0], config_.rotation_axis[1], config_.rotation_axis[2]);
  if (axis_G_.norm() < 1e-9) fail("shake.rotation_axis", "must not be the zero vector");
  axis_G_.normalize();
  for (const std::string& motion : config_.motions)
    if (motion != "forward" && motion != "backward" && motion != "pitch_up" &&
        motion != "pitch_down")
      fail("shake.motions", "unknown motion '{}' (known: forward, backward, pitch_up, pitch_down)",
           motion);
  const CartesianLimits& l = config_.arm_limits;
  const double rotation_rad = config_.rotation_deg * std::numbers::pi / 180.0;
  const double shortest_translation_s =
      2 * shortest_half_leg_s(config_.translation_m, l.translation_velocity_m_s,
                              l.translation_acceleration_m_s2, l.translation_jerk_m_s3);
  const double shortest_rotation_s =
      2 * shortest_half_leg_s(rotation_rad, l.rotation_velocity_rad_s,
                              l.rotation_acceleration_rad_s2, l.rotation_jerk_rad_s3);
  if (config_.translation_time_s > 0 && config_.translation_time_s < shortest_translation_s)
    fail("shake.translation_time_s",
         "{} s is faster than the arm can move {} m and back within shake.arm_limits (at least "
         "{:.3f} s; 0 times the leg from the limits)",
         config_.translation_time_s, config_.translation_m, shortest_translation_s);
  if (config_.rotation_time_s > 0 && config_.rotation_time_s < shortest_rotation_s)
    fail("shake.rotation_time_s",
         "{} s is faster than the arm can turn {} deg and back within shake.arm_limits (at least "
         "{:.3f} s; 0 times the leg from the limits)",
         config_.rotation_time_s, config_.rotation_deg, shortest_rotation_s);
  translation_leg_s_ =
      config_.translation_time_s > 0 ? config_.translation_time_s : shortest_translation_s;
  rotation_leg_s_ = config_.rotation_time_s > 0 ? config_.rotation_time_s : shortest_rotation_s;
}

std::vector<ShakeLeg> ShakeTest::legs(double timestep_s) const {
  const double rotation_rad = config_.rotation_deg * std::numbers::pi / 180.0;
  std::vector<ShakeLeg> legs;
  for (const std::string& motion : config_.motions) {
    ShakeLeg leg;
    leg.rotation = motion == "pitch_up" || motion == "pitch_down";
    const double magnitude = leg.rotation ? rotation_rad : config_.translation_m;
    leg.amplitude = motion == "backward" || motion == "pitch_down" ? -magnitude : magnitude;
    // Whole timesteps, rounded up: the commanded samples stay within the limits too.
    const double shortest_s = leg.rotation ? rotation_leg_s_ : translation_leg_s_;
    leg.steps = std::max(2, static_cast<int>(std::ceil(shortest_s / timestep_s - 1e-9)));
    leg.duration_s = leg.steps * timestep_s;
    legs.push_back(leg);
  }
  return legs;
}

TrialResult ShakeTest::run(WorldData& data, const Pose& X_OG, TrialObserver* observer) const {
  TrialResult result;
  const double dt = data.world().model()->opt.timestep;
  const Vec3 com_O = data.world().object().mass.com;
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
  auto both_fingers_touch = [&] {
    return data.finger_touches_object(0) && data.finger_touches_object(1);
  };

  // Close until both fingers stall (or the closing time runs out).
  data.command_close();
  int still_steps = 0;
  while (data.simulated_time() < config_.close_time_s) {
    if (!step()) return unstable();
    // Stalled: slow, and stopped by the object (both fingers on it) or by each other.
    const bool stopped = both_fingers_touch() || data.finger_width() < 1e-3;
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
  result.closing_com_m = (X_WO_closed * com_O - X_WO_start * com_O).norm();
  const Pose X_GO_closed = data.hand_pose().inverse() * X_WO_closed;
  const Vec3 com_G_closed = X_GO_closed * com_O;

  auto finish = [&](Outcome outcome) {
    const Pose X_GO = data.hand_pose().inverse() * data.object_pose();
    const RelativeMotion shaking = motion_between(X_GO_closed, X_GO);
    result.shaking_linear_m = shaking.linear_m;
    result.shaking_angular_rad = shaking.angular_rad;
    result.shaking_com_m = (X_GO * com_O - com_G_closed).norm();
    result.final_width_m = data.finger_width();
    result.sim_time_s = data.simulated_time();
    result.outcome = outcome;
    return result;
  };
  if (!both_fingers_touch()) return finish(Outcome::kDropped);

  phase = TrialPhase::kMotion;
  for (const ShakeLeg& leg : legs(dt)) {
    ++motion;
    for (int k = 1; k <= leg.steps; ++k) {
      data.set_hand_target(X_WG0 * leg.offset_at(axis_G_, k * dt));
      if (!step()) return unstable();
      // Lost: touching neither finger, and its centre of mass far from where it was gripped.
      if (!data.finger_touches_object(0) && !data.finger_touches_object(1)) {
        const Vec3 com_G = data.hand_pose().inverse() * data.object_pose() * com_O;
        if ((com_G - com_G_closed).norm() > config_.lost_distance_m)
          return finish(Outcome::kDropped);
      }
    }
  }
  TrialResult final_result = finish(Outcome::kDropped);
  // Object in gripper. An opening of zero or less means the pads passed each other and touch
  // the object from inside it: a contact resolution failure, never a hold (they were 100 % of
  // fork and scissors holds under MuJoCo's MPR contacts).
  const bool in_gripper =
      final_result.final_width_m > config_.min_final_width_m && both_fingers_touch();
  const bool within_limits =
      (config_.hold_translation_m == 0 ||
       final_result.shaking_com_m <= config_.hold_translation_m) &&
      (config_.hold_rotation_deg == 0 ||
       final_result.shaking_angular_rad <= config_.hold_rotation_deg * std::numbers::pi / 180.0);
  final_result.outcome = in_gripper && within_limits ? Outcome::kHeld : Outcome::kDropped;
  return final_result;
}

}  // namespace graspflow::sim
