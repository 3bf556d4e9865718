// Labeling many grasps: candidates for every object of a set, checked and shake-tested in
// parallel (TBB), one compiled World per object shared read-only, one WorldData per worker.
// The grasps of a run are numbered object by object (object k's grasp i is global index
// k * grasps_per_object + i); a grasp's candidate and label depend only on the seed, k and i, so
// results are identical for any thread count and any split into shards or cluster tasks.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/shake_test.h"
#include "graspflow/sim/shard.h"
#include "graspflow/sim/world.h"

namespace graspflow::sim {

// Everything that determines a dataset. configs/label.yaml holds exactly these defaults.
struct LabelConfig {
  std::uint64_t seed = 1;
  int grasps_per_object = 2000;  // ACRONYM's count
  WorldConfig world;
  CandidateConfig candidates;
  ShakeConfig shake;
  ShardConfig shards;

  template <class V>
  void visit(V& v) {
    v("seed", seed);
    v("grasps_per_object", grasps_per_object, in_range(1, 100000000));
    v.section("world", world);
    v.section("candidates", candidates);
    v.section("shake", shake);
    v.section("shards", shards);
  }
};

// The whole label of one candidate: geometric checks, then the shake test if they pass.
TrialResult label_grasp(const GraspChecker& checker, const ShakeTest& test, WorldData& data,
                        const Pose& X_OG, TrialObserver* observer = nullptr);

class Labeler {
 public:
  // Validates the config; compiles objects lazily (see prepare()).
  Labeler(std::vector<objects::ObjectModel> objects, LabelConfig config);
  ~Labeler();

  const std::vector<objects::ObjectModel>& objects() const { return objects_; }
  const LabelConfig& config() const { return config_; }
  std::uint64_t total_grasps() const;

  // Labels global grasps [first, last) in parallel in the current TBB arena. `on_done` is
  // called (from any thread) after each grasp. Compiled objects outside the range are released,
  // so memory stays flat over a long run.
  std::vector<GraspRecord> label_range(std::uint64_t first, std::uint64_t last,
                                       const std::function<void()>& on_done = {});
  // Labels given poses X_OG on object `object_index`.
  std::vector<GraspRecord> label_poses(int object_index, const std::vector<Pose>& X_OG,
                                       const std::function<void()>& on_done = {});

 private:
  struct ObjectContext;
  ObjectContext& context(int object_index);
  void keep_only(int first_object, int last_object);
  std::vector<GraspRecord> run(int object_index_for_given, std::uint64_t first, std::uint64_t last,
                               const std::vector<Pose>* given,
                               const std::function<void()>& on_done);

  std::vector<objects::ObjectModel> objects_;
  LabelConfig config_;
  ShakeTest shake_;
  std::vector<std::unique_ptr<ObjectContext>> contexts_;
};

}  // namespace graspflow::sim
