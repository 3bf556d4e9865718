// A trace of one shake-test trial, for people: every step's finger and object state and every
// contact, so anyone can see why a grasp got its label. TrialRecorder collects it through the
// TrialObserver hook; write_trial_trace() stores it as HDF5 (layout in docs/output-formats.md,
// "Trial traces"). Rendering the trace (the contact sheet) is in trace_sheet.h (graspflow_render).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/core/pose.h"
#include "graspflow/sim/shake_test.h"

namespace graspflow::dataset {

inline constexpr h5::Schema kTraceSchema{"graspflow.trace", 1, "trial trace"};

// One hand-object contact at one step (MuJoCo's contact list after the step).
struct TraceContact {
  std::int32_t step = 0;  // index into the trace's steps
  std::int32_t geom1 = -1, geom2 = -1;
  std::string hand_geom;    // the hand's geom (left_pad, right_finger_web, palm...)
  std::string object_part;  // the object's convex part (objects::ConvexPart::name, e.g. wall_3)
  std::string
      object_label;  // the named part it belongs to (objects::ConvexPart::label, e.g. handle)
  double penetration_m = 0;        // -dist: positive means the geoms overlap
  double normal_force_n = 0;       // mj_contactForce's normal component
  Vec3 normal = Vec3::Zero();      // contact frame's normal, from geom1 to geom2, world
  Vec3 position_m = Vec3::Zero();  // world
};

// Per-step records; all vectors have one entry per step.
struct TrialTrace {
  std::vector<double> time_s;
  std::vector<std::int8_t> phase;    // TrialPhase
  std::vector<std::int32_t> motion;  // index into ShakeConfig::motions, -1 outside kMotion
  std::vector<std::array<double, 2>> finger_opening_m;    // per finger (0 left/+x, 1 right/-x)
  std::vector<std::array<double, 2>> finger_force_n;      // actuator force (negative: closing)
  std::vector<std::array<double, 2>> pad_normal_force_n;  // summed over the pad's contacts
  std::vector<Pose> X_WG, X_WO;                           // hand and object in the world
  std::vector<std::int32_t> contact_count;                // contacts recorded at this step
  std::vector<TraceContact> contacts;

  std::size_t steps() const { return time_s.size(); }
  Pose X_GO(std::size_t step) const { return X_WG[step].inverse() * X_WO[step]; }
  double finger_width_m(std::size_t step) const {
    return finger_opening_m[step][0] + finger_opening_m[step][1];
  }
  // Largest penetration over all contacts (0 without contacts).
  double max_penetration_m() const;
  // The last step of `phase`, or -1 if the trial never reached it.
  int last_step_of(sim::TrialPhase phase) const;
};

class TrialRecorder : public sim::TrialObserver {
 public:
  void on_step(const sim::WorldData& data, sim::TrialPhase phase, int motion) override;
  const TrialTrace& trace() const { return trace_; }
  TrialTrace take() { return std::move(trace_); }

 private:
  TrialTrace trace_;
};

// What the trace file says about where the trial came from.
struct TraceMetadata {
  std::int64_t grasp_index = 0;  // pose index in the labeled file
  std::string object_name;
  sim::TrialResult result;  // the label (outcome and motions), stored as attributes
  Pose X_OG = Pose::Identity();
  std::vector<std::string> motions;  // ShakeConfig::motions (names of `motion` indices)
  std::string config_yaml;           // the full label config
  std::uint64_t seed = 0;
};

// Writes the trace as HDF5 (schema graspflow.trace), atomically.
void write_trial_trace(const std::filesystem::path& path, const TrialTrace& trace,
                       const TraceMetadata& metadata);

}  // namespace graspflow::dataset
