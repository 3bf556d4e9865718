// The simulation stack the sim tests label grasps with: one object's World (the compiled MuJoCo
// model of hand and object), its geometric checker, a shake test and the mjData (WorldData),
// plus the top-down grasp pose most of them use.
#pragma once

#include <Eigen/Geometry>
#include <numbers>

#include "graspflow/objects/grasp_frame.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/sim/shake_test.h"
#include "graspflow/sim/world.h"

namespace graspflow::sim {

// A grasp whose pad centre (TCP) sits at `tcp_O`, approaching along -z_O from above.
inline Pose top_down_grasp(const Vec3& tcp_O) {
  Pose X_OG = Pose::Identity();
  X_OG.linear() = Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitX()).toRotationMatrix();
  X_OG.translation() = tcp_O - grasp_frame::kTcpZ * X_OG.linear().col(2);
  return X_OG;
}

// Labels grasps of one object as graspflow label does: the checks, then the shake test.
struct GraspSim {
  explicit GraspSim(const objects::ObjectModel& object, const WorldConfig& world_config = {},
                    const ShakeConfig& shake = {})
      : world(object, world_config), checker(world), test(shake), data(world) {}
  TrialResult label(const Pose& X_OG, TrialObserver* observer = nullptr) {
    return label_grasp(checker, test, data, X_OG, observer);
  }
  World world;
  GraspChecker checker;
  ShakeTest test;
  WorldData data;
};

}  // namespace graspflow::sim
