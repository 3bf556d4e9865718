// Labeling many grasps: candidates for every object of a set, checked and shake-tested in
// parallel (TBB), one compiled World per object shared read-only, one WorldData per worker.
// The grasps of a run are numbered object by object (object k's grasp i is global index
// k * grasps_per_object + i); a grasp's candidate and label depend only on the seed, k and i, so
// results are identical for any thread count and any split into shards or cluster tasks. With
// robust labels (RobustConfig) a grasp's replicas draw their noise from
// Rng(seed, {k, i, replica, kReplicaStream}), so that holds for them too.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/progress.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/grasp_record.h"
#include "graspflow/sim/shake_test.h"
#include "graspflow/sim/world.h"

namespace graspflow::sim {

// Robust labels, as NVIDIA's FleX shake scene makes ACRONYM's (REFERENCE.md 3b): each grasp is
// run as `replicas` copies and labeled held when at least `success_threshold` of them hold.
// Replica 0 is the nominal trial (the pose as given, the object's own centre of mass and
// friction), so replicas = 1 is the plain shake test, bit for bit. Replica r > 0 starts from the
// pose perturbed in the grasp frame G, X_OG * [R(w) | t] (t_j ~ N(0, position_sigma_m[j]) along
// G's x closing, y, z approach axes; w ~ N(0, rotation_sigma_rad^2 I) a rotation vector, about
// G's origin), with the object's centre of mass moved by c ~ N(0, com_sigma_m^2 I) (object axes)
// and its friction coefficients (sliding, torsional, rolling) multiplied by
// exp(friction_sigma n), n ~ N(0, 1). A replica whose perturbed pose is in collision or empty is
// a failed replica (the arm's pose error put a finger into the object); the others are
// shake-tested. The nominal pose's geometric checks decide the grasp alone: a nominal pose in
// collision or empty runs no replica (replica_trials = 0).
struct RobustConfig {
  int replicas = 1;  // 1: the nominal trial only (the plain shake test)
  std::array<double, 3> position_sigma_m{0.0025, 0.0025, 0.0025};  // FleX: 2.5 mm
  double rotation_sigma_rad = 0.01;                                // FleX: 0.01 rad
  double com_sigma_m = 0.01;                                       // FleX: 1 cm
  double friction_sigma = 0;       // relative (log-normal factor); FleX perturbs no friction
  double success_threshold = 0.5;  // FleX's binSuccessThrshldFlex
  // Stop once the replicas left cannot change the label (the same labels, fewer trials).
  bool stop_when_decided = true;

  template <class V>
  void visit(V& v) {
    v("replicas", replicas, in_range(1, 10000));
    v("position_sigma_m", position_sigma_m, in_range(0.0, 0.05));
    v("rotation_sigma_rad", rotation_sigma_rad, in_range(0.0, 0.5));
    v("com_sigma_m", com_sigma_m, in_range(0.0, 0.1));
    v("friction_sigma", friction_sigma, in_range(0.0, 2.0));
    v("success_threshold", success_threshold, Bounds{0.0, 1.0, true, false});  // (0, 1]
    v("stop_when_decided", stop_when_decided);
  }
};

// How a dataset is cut into shard files (dataset/'s shard.h writes them). Part of the label
// config, under `shards`, because a dataset's identity is its config; the labeler reads none of it.
struct ShardConfig {
  int shard_size = 100000;  // grasps per shard (the last one may hold fewer)
  int deflate_level = 4;    // gzip level of the datasets, 0 = off

  template <class V>
  void visit(V& v) {
    v("shard_size", shard_size, in_range(1, 100000000));
    v("deflate_level", deflate_level, in_range(0, 9));
  }
};

// Everything that determines a dataset. configs/label.yaml holds exactly these defaults.
struct LabelConfig {
  std::uint64_t seed = 1;
  int grasps_per_object = 2000;  // ACRONYM's count
  WorldConfig world;
  CandidateConfig candidates;
  ShakeConfig shake;
  RobustConfig robust;
  ShardConfig shards;

  template <class V>
  void visit(V& v) {
    v("seed", seed);
    v("grasps_per_object", grasps_per_object, in_range(1, 100000000));
    v.section("world", world);
    v.section("candidates", candidates);
    v.section("shake", shake);
    v.section("robust", robust);
    v.section("shards", shards);
  }
};

// The preset for comparisons with ACRONYM (configs/label-acronym.yaml, `graspflow config
// label-acronym`, what `graspflow label --acronym` uses without --config): the defaults with
// FleX's robust labels, 5 replicas at FleX's sigmas.
LabelConfig acronym_label_config();

// The whole label of one candidate: geometric checks, then the shake test if they pass.
TrialResult label_grasp(const GraspChecker& checker, const ShakeTest& test, WorldData& data,
                        const Pose& X_OG, TrialObserver* observer = nullptr);

// Which grasp a robust label is of: its replicas' random streams.
struct GraspStream {
  std::uint64_t seed = 0;          // the run's seed
  std::uint64_t object_index = 0;  // k
  std::uint64_t grasp_index = 0;   // i (a given pose's index)
};
inline constexpr std::uint64_t kReplicaStream = 0x7265706c696361;  // "replica"

// Replica r's perturbation (replica 0: none).
struct ReplicaPerturbation {
  Pose X_GGr = Pose::Identity();  // the perturbed grasp frame in the nominal one
  Vec3 com_offset_O = Vec3::Zero();
  double friction_scale = 1;
};
ReplicaPerturbation replica_perturbation(const RobustConfig& robust, const GraspStream& stream,
                                         int replica);

struct RobustLabel {
  // What the grasp stores: outcome held when labeled held; otherwise the nominal trial's outcome
  // if it failed, `dropped` if the nominal trial held but too few replicas did. The motions,
  // final width, simulated time and steps are the nominal trial's (replica 0).
  TrialResult result;
  TrialResult nominal;     // replica 0's trial as it came out
  int successes = 0;       // replicas held
  int trials = 0;          // replicas run (0: the nominal pose is in collision or empty)
  int shake_tests = 0;     // replicas shake-tested (the others' perturbed pose failed the checks)
  std::int64_t steps = 0;  // mj_step calls of all replicas
  std::vector<Outcome> replica_outcomes;  // replica r's outcome, r < trials
};

// The robust label of one grasp (RobustConfig); `observer` sees replica 0, the nominal trial.
// With replicas = 1 the result is label_grasp's.
RobustLabel label_grasp_robust(const GraspChecker& checker, const ShakeTest& test,
                               const RobustConfig& robust, WorldData& data, const Pose& X_OG,
                               const GraspStream& stream, TrialObserver* observer = nullptr);

class Labeler {
 public:
  using OnLabeled = std::function<void(const GraspRecord&)>;
  // Validates the config; compiles objects lazily (see prepare()).
  Labeler(std::vector<objects::ObjectModel> objects, LabelConfig config);
  ~Labeler();

  const std::vector<objects::ObjectModel>& objects() const { return objects_; }
  const LabelConfig& config() const { return config_; }
  std::uint64_t total_grasps() const;

  // Labels global grasps [first, last) in parallel in the current TBB arena. `on_done` is
  // called (from any thread) with each grasp's record once it is labeled. Compiled objects outside
  // the range are released, so memory stays flat over a long run.
  std::vector<GraspRecord> label_range(std::uint64_t first, std::uint64_t last,
                                       const OnLabeled& on_done = {});
  // Labels given poses X_OG on object `object_index`.
  std::vector<GraspRecord> label_poses(int object_index, const std::vector<Pose>& X_OG,
                                       const OnLabeled& on_done = {});

 private:
  struct ObjectContext;
  ObjectContext& context(int object_index);
  void keep_only(int first_object, int last_object);
  std::vector<GraspRecord> run(int object_index_for_given, std::uint64_t first, std::uint64_t last,
                               const std::vector<Pose>* given, const OnLabeled& on_done);

  std::vector<objects::ObjectModel> objects_;
  LabelConfig config_;
  ShakeTest shake_;
  std::vector<std::unique_ptr<ObjectContext>> contexts_;
};

// A Labeler callback that counts each labeled grasp into `progress`, by outcome, for a progress
// display that shows "held 812  dropped 95  collision 3012 ...".
Labeler::OnLabeled count_outcomes(Progress& progress);

}  // namespace graspflow::sim
