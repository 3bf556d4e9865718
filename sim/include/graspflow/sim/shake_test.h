// The shake test: is a grasp stable? The free-floating hand starts at the grasp pose around the
// free object at rest (gravity off), closes with the force-limited drive until the fingers stall,
// then runs the motion set, relative to the grasp frame. Each motion is a there-and-back leg
// following A sin^2(pi t / T): it starts and ends at rest, and its acceleration changes sign
// twice, so one leg loads the grip in both directions:
//   forward     along +z (approach) by translation_m and back
//   backward    along -z by translation_m and back
//   pitch_up    about rotation_axis (default: the closing axis x, the line through both pads,
//               about which only torsional friction holds the object) through the pad centre
//               by +rotation_deg and back
//   pitch_down  the same by -rotation_deg
// Gravity is off, so the load is inertial: peak acceleration 2 pi^2 A / T^2 (the defaults give
// about 3 g and 160 rad/s^2). The grasp is held when, at the end, both pads touch the object
// with a positive opening between them and the object has moved in the hand by at most the hold
// tolerances since the fingers closed.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/sim/world.h"

namespace graspflow::sim {

// The labeling protocol: what a label means and how the shake is run. Bumped whenever a change
// can flip labels of the same poses under the same config (a resume across versions is refused).
//   1: success judged by the mesh origin's motion in the hand, fixed-duration legs (until 2026-12)
//   2: success = object in gripper (both fingers touch it, the opening above min_final_width_m),
//      legs timed from the Panda's Cartesian limits, motions recorded at origin and COM
inline constexpr int kLabelProtocolVersion = 2;

// Stored as int8 in shards; the names are stored beside them (attribute `outcome_names`).
enum class Outcome : std::int8_t {
  kHeld = 0,
  kDropped = 1,
  kCollision = 2,
  kEmpty = 3,
  kSimUnstable = 4,
};
inline constexpr int kOutcomeCount = 5;
const char* outcome_name(Outcome outcome);

struct ShakeConfig {
  double close_time_s = 0.25;   // longest closing phase; ends earlier once the fingers stall
  double settle_time_s = 0.02;  // after closing, before the motions
  std::vector<std::string> motions{"forward", "pitch_up", "pitch_down"};  // run in this order
  double translation_m = 0.10;       // forward/backward amplitude
  double translation_time_s = 0.25;  // per there-and-back leg
  double rotation_deg = 30.0;
  double rotation_time_s = 0.25;                       // per there-and-back leg
  std::array<double, 3> rotation_axis{1.0, 0.0, 0.0};  // pitch: the closing axis
  double hold_translation_m = 0.02;  // object motion in the hand allowed while shaking
  double hold_rotation_deg = 20.0;
  double lost_distance_m = 0.05;   // stop early once the object is this far from its grip
  double stall_speed_m_s = 0.002;  // fingers count as stalled below this speed

  template <class V>
  void visit(V& v) {
    v("close_time_s", close_time_s, positive());
    v("settle_time_s", settle_time_s, non_negative());
    v("motions", motions);
    v("translation_m", translation_m, non_negative());
    v("translation_time_s", translation_time_s, positive());
    v("rotation_deg", rotation_deg, in_range(0.0, 180.0));
    v("rotation_time_s", rotation_time_s, positive());
    v("rotation_axis", rotation_axis);
    v("hold_translation_m", hold_translation_m, positive());
    v("hold_rotation_deg", hold_rotation_deg, positive());
    v("lost_distance_m", lost_distance_m, positive());
    v("stall_speed_m_s", stall_speed_m_s, positive());
  }
};

struct TrialResult {
  Outcome outcome = Outcome::kDropped;
  // The object's motion (as ACRONYM records it, so success can be re-thresholded): during
  // closing in the world, during shaking relative to the hand. Metres and radians.
  double closing_linear_m = 0, closing_angular_rad = 0;
  double shaking_linear_m = 0, shaking_angular_rad = 0;
  double final_width_m = 0;  // finger opening at the end
  double sim_time_s = 0;     // simulated time spent on this grasp
  int steps = 0;             // mj_step calls
  bool held() const { return outcome == Outcome::kHeld; }
};

// Phases of a trial, as reported to a TrialObserver.
enum class TrialPhase : std::int8_t { kClosing = 0, kSettling = 1, kMotion = 2 };
inline constexpr int kTrialPhaseCount = 3;
const char* trial_phase_name(TrialPhase phase);  // "closing", "settling", "motion"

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

 private:
  struct Leg {
    bool rotation;
    double amplitude;  // m or rad
    double duration_s;
  };
  ShakeConfig config_;
  Vec3 axis_G_;
  std::vector<Leg> legs_;
};

}  // namespace graspflow::sim
