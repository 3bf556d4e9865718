// Checking and merging a dataset folder of shards (see dataset.h).
//
// verify: every shard-NNNNN.h5 is opened and read in full (fletcher32 checksums catch flipped
// bytes), its schema, row counts and plan attributes are compared with DIR/dataset.json, and the
// folder is checked for missing, duplicate and foreign shard files. The labeler's resume calls
// shard_problem() on each existing shard, so a truncated or corrupt shard is relabeled.
//
// merge: one file presenting all shards as single datasets, in the shard layout (a merged file
// reads like one shard with shard_count 1). By default the per-grasp datasets are HDF5 virtual
// datasets mapping the shards by paths relative to the merged file (no data copied: keep the
// shards next to it); --copy writes a self-contained file. The objects table is the shards'
// (identical in every shard of a dataset, which verify checks).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace graspflow::sim {

// What DIR/dataset.json says.
struct DatasetPlan {
  std::string schema, config_yaml;
  std::int64_t schema_version = 0;
  std::uint64_t seed = 0;
  std::int64_t total_grasps = 0, shard_count = 0, shard_size = 0;
  std::vector<std::string> object_names;
};
// Fails (naming the folder) if there is no readable dataset.json.
DatasetPlan read_dataset_plan(const std::filesystem::path& dir);

// What shard `index` of a dataset must hold.
struct ShardExpectation {
  std::string config_yaml;
  std::uint64_t seed = 0;
  std::int64_t shard_index = 0, shard_count = 1, first_grasp = 0, grasp_count = 0;
  std::vector<std::string> object_names;  // empty: not checked
};
ShardExpectation expected_shard(const DatasetPlan& plan, std::int64_t index);

// Empty if the file is a whole, readable shard matching `expected`; otherwise why it is not
// (one line). Reads every dataset.
std::string shard_problem(const std::filesystem::path& path, const ShardExpectation& expected);

struct VerifyReport {
  std::int64_t shard_count = 0, grasps = 0;  // grasps in good shards
  std::vector<std::int64_t> good, missing;
  std::vector<std::pair<std::string, std::string>> bad;  // file name, reason
  std::vector<std::string> removed;                      // with repair
  std::string manifest_problem;  // manifest.json could not be written (e.g. disk full)
  bool complete() const { return bad.empty() && missing.empty(); }
};
// Checks the folder; with `repair`, removes bad shard files (and stale temporary files) so the
// next `graspflow label` relabels them. Rewrites DIR/manifest.json (good shards, and the
// missing and bad ones); a failure to write it is reported in manifest_problem, not thrown.
VerifyReport verify_dataset(const std::filesystem::path& dir, bool repair);

struct MergeOptions {
  bool copy = false;   // a self-contained file instead of virtual datasets
  bool force = false;  // replace an existing output file
};
struct MergeSummary {
  std::int64_t shards = 0, grasps = 0;
  std::uintmax_t bytes = 0;  // of the merged file
};
// Refuses an incomplete or inconsistent folder (naming the shards) and an existing `out`
// (unless force); writes atomically.
MergeSummary merge_dataset(const std::filesystem::path& dir, const std::filesystem::path& out,
                           const MergeOptions& options);

}  // namespace graspflow::sim
