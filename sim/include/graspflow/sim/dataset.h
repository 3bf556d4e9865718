// Labeled datasets on disk: a folder of HDF5 shards.
//
//   DIR/dataset.json     what the dataset is (config YAML, seed, objects, shard plan); a run into
//                        a folder holding another dataset is refused. Every shard carries the
//                        same text (attribute dataset_identity), so a lost dataset.json is
//                        rebuilt from the shards, and a shard of another dataset is never
//                        overwritten
//   DIR/dataset.lock, DIR/locks/   run locks (dataset_lock.h)
//   DIR/shard-NNNNN.h5   shard NNNNN, written under a temporary name and renamed when complete,
//                        so a file with this name is always whole
//   DIR/manifest.json    the complete shards, rewritten at the end of every run
//
// Shard layout (README "Output formats"): a flat table of N grasps
//   transforms (N,4,4) f64 X_OG row-major | object_index (N,) i32 | grasp_index (N,) i64
//   source (N,) i8 | label (N,) i8 | outcome (N,) i8 | final_width (N,) f64 | sim_time (N,) f64
//   object_motion_during_{closing,shaking}_{linear,angular} (N,) f64
//   objects/{name,category,split,geometry_hash} str, objects/{instance_seed} u64,
//   objects/{scale,mass,friction,density} f64
// and root attributes schema, schema_version, config (YAML), seed, shard_index, shard_count,
// first_grasp, grasp_count, outcome_names, source_names, versions, dataset_identity (in a
// dataset folder's shards) and content_digests (written last: h5.h).
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "graspflow/sim/labeler.h"

namespace graspflow::sim {

inline constexpr const char* kShardSchema = "graspflow.shard";
inline constexpr std::int64_t kShardSchemaVersion = 1;

struct ShardMetadata {
  std::string config_yaml;
  std::uint64_t seed = 0;
  std::int64_t shard_index = 0, shard_count = 1, first_grasp = 0;
};

// Writes records as one shard, atomically; `dataset_identity` (a dataset folder's dataset.json
// text, attribute dataset_identity) is left out when empty (a shard not in a dataset folder).
void write_shard(const std::filesystem::path& path, const std::vector<GraspRecord>& records,
                 const std::vector<objects::ObjectModel>& objects, const ShardMetadata& metadata,
                 int deflate_level, const std::string& dataset_identity = "");

struct ShardContents {
  ShardMetadata metadata;
  std::vector<GraspRecord> records;
  std::vector<std::string> object_names;
};
// Reads a shard back (checks the schema and the shapes; errors name the file and dataset).
ShardContents read_shard(const std::filesystem::path& path);

std::filesystem::path shard_path(const std::filesystem::path& dir, std::int64_t index);
// The shard files of a dataset folder, sorted; fails if it is not a folder or holds none.
std::vector<std::filesystem::path> list_shards(const std::filesystem::path& dir);

struct LabelRunOptions {
  std::filesystem::path dir;
  int task_index = 0;  // this process labels the shards s with s % task_count == task_index
  int task_count = 1;
  bool progress = true;
};

struct LabelRunSummary {
  std::uint64_t grasps_labeled = 0;  // in this run (skipped shards not counted)
  std::int64_t shards_written = 0, shards_skipped = 0, shard_count = 0;
  std::array<std::uint64_t, kOutcomeCount> outcome_counts{};
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> held_by_category;  // held, all
  std::uint64_t shake_tests = 0, mj_steps = 0;
  double wall_s = 0;
};

// Creates DIR (if needed) and DIR/dataset.json, or checks that the one there describes the
// labeler's dataset; fails if the folder holds another dataset. Without a dataset.json, the
// shards in DIR say whose they are: if any is a whole shard of another dataset the folder is
// refused (naming it), else dataset.json is (re)written (created exclusively: of runs racing to
// claim an empty folder, one wins and the others compare with it).
void claim_folder(const std::filesystem::path& dir, const Labeler& labeler);

// Labels every shard of the dataset that this task owns and that is not complete yet, holding
// the folder's locks (dataset_lock.h: the whole folder for one task, else this task's shards):
// a run into a folder in use is refused naming the other run. A damaged shard (check_shard(),
// shard_tools.h) is removed and relabeled; a whole shard of another dataset is never
// overwritten: the run is refused, naming it.
LabelRunSummary label_dataset(Labeler& labeler, const LabelRunOptions& options);

// Rewrites DIR/manifest.json from the complete shards found in DIR.
void write_manifest(const std::filesystem::path& dir);

}  // namespace graspflow::sim
