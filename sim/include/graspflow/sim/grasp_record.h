// The record of one labeled grasp: what the labeler (labeler.h) returns for each grasp it
// labels. A plain struct of physics results; how it is stored (a shard's row, an ACRONYM
// quality, a trace's attributes) is dataset/'s concern (graspflow/dataset/grasp_fields.h).
#pragma once

#include <cstdint>

#include "graspflow/core/pose.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/shake_test.h"

namespace graspflow::sim {

// One labeled grasp: a row of a shard.
struct GraspRecord {
  Pose X_OG;
  std::int32_t object_index = 0;
  std::int64_t grasp_index = 0;  // within its object
  CandidateSource source = CandidateSource::kGiven;
  TrialResult result;
  // Robust labels (labeler.h RobustConfig): replicas held of replicas run (0 of 0 when the
  // nominal pose failed the geometric checks; 1 of 1 or 0 of 1 with a single replica).
  std::int32_t replica_successes = 0, replica_trials = 0;
  // Not stored: replicas shake-tested and their mj_step calls, for the run's figures.
  std::int32_t shake_tests = 0;
  std::int64_t mj_steps = 0;
};
// replica_successes / replica_trials, 0 without replicas (the nominal pose failed the checks).
inline double replica_success_fraction(const GraspRecord& r) {
  return r.replica_trials > 0 ? static_cast<double>(r.replica_successes) / r.replica_trials : 0.0;
}

}  // namespace graspflow::sim
