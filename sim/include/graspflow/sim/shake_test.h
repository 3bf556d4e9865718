// The shake test: is a grasp stable? The free-floating hand starts at the grasp pose around the
// free object at rest (gravity off), closes with the force-limited drive until the fingers stall,
// then runs the motion set, relative to the grasp frame:
//   forward     along +z (approach) by translation_m and back
//   backward    along -z by translation_m and back
//   pitch_up    about rotation_axis (default: the closing axis x, the line through both pads,
//               about which only torsional friction holds the object) through the pad centre
//               (the TCP) by +rotation_deg and back
//   pitch_down  the same by -rotation_deg
// Each motion is a there-and-back leg: a cycloidal rest-to-rest move out and one back, so
// velocity and acceleration start, turn and end at zero and the jerk stays bounded. Each leg is
// as fast as the Panda's Cartesian limits allow (CartesianLimits: velocity, acceleration and jerk
// of the TCP, from libfranka), so the load is what the arm can apply: gravity is off and the load
// is inertial.
// Success is the anchors' "object in gripper" (REFERENCE.md 3b): at the end both fingers (any
// finger surface) touch the object and the opening between them exceeds min_final_width_m. The
// object's motion is recorded, never judged at the mesh origin: ACRONYM's four motion values
// (origin-based, as ACRONYM stores them) and the centre of mass's motion in the hand frame, which
// the optional limits hold_translation_m / hold_rotation_deg use.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/enum_names.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/sim/world.h"

namespace graspflow::sim {

// The labeling protocol: what a label means and how the shake is run. Bumped whenever a change
// can flip labels of the same poses under the same config (a resume across versions is refused).
//   1: success judged by the mesh origin's motion in the hand, fixed-duration legs (until 2026-12)
//   2: success = object in gripper (both fingers touch it, the opening above min_final_width_m),
//      legs timed from the Panda's Cartesian limits, motions recorded at origin and COM, the
//      object's body frame at its COM, fingers as built (ACRONYM's finger shape) and coupled,
//      optional replicas (robust labels; 1 by default)
inline constexpr int kLabelProtocolVersion = 2;

// Stored as int8 in shards; the names are stored beside them (attribute `outcome_names`).
enum class Outcome : std::int8_t {
  kHeld = 0,
  kDropped = 1,
  kCollision = 2,
  kEmpty = 3,
  kSimUnstable = 4,
};
// The names of Outcome (core/enum_names.h; "unknown" for a value outside it).
inline constexpr auto kOutcomeNames =
    enum_names<Outcome>({{Outcome::kHeld, "held"},
                         {Outcome::kDropped, "dropped"},
                         {Outcome::kCollision, "collision"},
                         {Outcome::kEmpty, "empty"},
                         {Outcome::kSimUnstable, "sim_unstable"}});
static_assert(kOutcomeNames.dense() && kOutcomeNames.unique());
inline constexpr int kOutcomeCount = static_cast<int>(kOutcomeNames.size());
inline const char* outcome_name(Outcome outcome) { return kOutcomeNames.name(outcome); }

// The Panda's Cartesian limits of the end effector (libfranka rate_limiting.h, Panda).
struct CartesianLimits {
  double translation_velocity_m_s = 1.7;
  double translation_acceleration_m_s2 = 13.0;
  double translation_jerk_m_s3 = 6500.0;
  double rotation_velocity_rad_s = 2.5;
  double rotation_acceleration_rad_s2 = 25.0;
  double rotation_jerk_rad_s3 = 12500.0;

  template <class V>
  void visit(V& v) {
    v("translation_velocity_m_s", translation_velocity_m_s, positive());
    v("translation_acceleration_m_s2", translation_acceleration_m_s2, positive());
    v("translation_jerk_m_s3", translation_jerk_m_s3, positive());
    v("rotation_velocity_rad_s", rotation_velocity_rad_s, positive());
    v("rotation_acceleration_rad_s2", rotation_acceleration_rad_s2, positive());
    v("rotation_jerk_rad_s3", rotation_jerk_rad_s3, positive());
  }
};

struct ShakeConfig {
  double close_time_s = 0.25;   // longest closing phase; ends earlier once the fingers stall
  double settle_time_s = 0.02;  // after closing, before the motions
  std::vector<std::string> motions{"forward", "pitch_up", "pitch_down"};  // run in this order
  double translation_m = 0.10;  // forward/backward amplitude (the paper's 10 cm)
  double rotation_deg = 30.0;   // pitch amplitude (the paper's 30 deg)
  std::array<double, 3> rotation_axis{1.0, 0.0, 0.0};  // pitch: the closing axis
  CartesianLimits arm_limits;  // each leg is timed to the fastest these allow
  // A fixed duration per there-and-back leg instead (0: timed from arm_limits). A duration the
  // limits do not allow is refused.
  double translation_time_s = 0;
  double rotation_time_s = 0;
  // Held needs an opening above this at the end: 0 is FleX's "fingers still apart"; GraspFlow's
  // Isaac labeler used 0.0053.
  double min_final_width_m = 0;
  // Optional limits on the object's motion in the hand while shaking, at its centre of mass
  // (0: off, the anchors' definition).
  double hold_translation_m = 0;
  double hold_rotation_deg = 0;
  // Stop early once no finger touches the object and its centre of mass is this far from where
  // the fingers closed on it.
  double lost_distance_m = 0.05;
  double stall_speed_m_s = 0.002;  // fingers count as stalled below this speed

  template <class V>
  void visit(V& v) {
    v("close_time_s", close_time_s, positive());
    v("settle_time_s", settle_time_s, non_negative());
    v("motions", motions);
    v("translation_m", translation_m, non_negative());
    v("rotation_deg", rotation_deg, in_range(0.0, 180.0));
    v("rotation_axis", rotation_axis);
    v.section("arm_limits", arm_limits);
    v("translation_time_s", translation_time_s, non_negative());
    v("rotation_time_s", rotation_time_s, non_negative());
    v("min_final_width_m", min_final_width_m, non_negative());
    v("hold_translation_m", hold_translation_m, non_negative());
    v("hold_rotation_deg", hold_rotation_deg, non_negative());
    v("lost_distance_m", lost_distance_m, positive());
    v("stall_speed_m_s", stall_speed_m_s, positive());
  }
};

// One there-and-back leg of the shake, in the grasp frame G at the start of the motions.
struct ShakeLeg {
  bool rotation = false;
  double amplitude = 0;  // m or rad
  int steps = 1;         // timesteps of the whole leg
  double duration_s = 0;
  // The hand's commanded offset at time t in [0, duration_s] of the leg (X_G0 G(t)).
  Pose offset_at(const Vec3& axis_G, double t_s) const;
  // The peaks of the commanded motion (of the TCP: m/s, m/s^2, m/s^3, or rad/s, rad/s^2, rad/s^3).
  double peak_velocity() const;
  double peak_acceleration() const;
  double peak_jerk() const;
};

struct TrialResult {
  Outcome outcome = Outcome::kDropped;
  // The object's motion (as ACRONYM records it, so success can be re-thresholded): during
  // closing in the world, during shaking relative to the hand. Metres and radians. The linear
  // values are ACRONYM's, of the mesh origin (which may lie far from the object: a rotation then
  // reads as a large motion); the com values are of the centre of mass.
  double closing_linear_m = 0, closing_angular_rad = 0;
  double shaking_linear_m = 0, shaking_angular_rad = 0;
  double closing_com_m = 0, shaking_com_m = 0;
  double final_width_m = 0;  // finger opening at the end
  double sim_time_s = 0;     // simulated time spent on this grasp
  int steps = 0;             // mj_step calls
  bool held() const { return outcome == Outcome::kHeld; }
};

// Phases of a trial, as reported to a TrialObserver.
enum class TrialPhase : std::int8_t { kClosing = 0, kSettling = 1, kMotion = 2 };
// The names of TrialPhase (a trace's attribute phase_names; "unknown" outside it).
inline constexpr auto kTrialPhaseNames =
    enum_names<TrialPhase>({{TrialPhase::kClosing, "closing"},
                            {TrialPhase::kSettling, "settling"},
                            {TrialPhase::kMotion, "motion"}});
static_assert(kTrialPhaseNames.dense() && kTrialPhaseNames.unique());
inline constexpr int kTrialPhaseCount = static_cast<int>(kTrialPhaseNames.size());
inline const char* trial_phase_name(TrialPhase phase) { return kTrialPhaseNames.name(phase); }

// Sees every step of a trial (for traces and diagnostics); `motion` is the index into
// ShakeConfig::motions during kMotion, -1 otherwise.
class TrialObserver {
 public:
  virtual ~TrialObserver() = default;
  virtual void on_step(const WorldData& data, TrialPhase phase, int motion) = 0;
};

class ShakeTest {
 public:
  explicit ShakeTest(const ShakeConfig& config);
  // Simulates the grasp X_OG (object frame = world frame at the start). Physics trouble is an
  // outcome (kSimUnstable), never an exception.
  // An observer, if given, sees the state after every step.
  TrialResult run(WorldData& data, const Pose& X_OG, TrialObserver* observer = nullptr) const;
  const ShakeConfig& config() const { return config_; }
  // The motions' legs as commanded at `timestep_s`.
  std::vector<ShakeLeg> legs(double timestep_s) const;

 private:
  ShakeConfig config_;
  Vec3 axis_G_;
  double translation_leg_s_ = 0, rotation_leg_s_ = 0;  // before rounding to timesteps
};

}  // namespace graspflow::sim
