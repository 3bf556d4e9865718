// Checking and merging a dataset folder of shards (see dataset.h).
//
// verify: every shard-NNNNN.h5 is opened and read in full (fletcher32 checksums catch flipped
// bytes in the data; the content digests, h5.h, everything else: string tables, attributes, the
// names of the datasets), its identity, schema, row counts and plan attributes are compared
// with DIR/dataset.json, and the folder is checked for missing, duplicate and foreign shard
// files. The labeler's resume calls check_shard() on each existing shard, so a truncated or
// corrupt shard is relabeled, and a shard of another dataset is left alone.
//
// merge: one file presenting all shards as single datasets, in the shard layout (a merged file
// reads like one shard with shard_count 1, with the dataset's label_protocol). By default the
// per-grasp datasets are HDF5 virtual datasets mapping the shards by paths relative to the merged
// file (no data copied: keep the shards next to it); --copy writes a self-contained file. The
// objects table is the shards' (identical in every shard of a dataset, which verify checks).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "graspflow/dataset/shard.h"

namespace graspflow::dataset {

struct VerifyReport {
  std::int64_t shard_count = 0, grasps = 0;  // grasps in good shards
  int label_protocol = 0;                    // dataset.json's (shake_test.h; none: 1)
  std::string schema;                        // dataset.json's shard schema, "name version N"
  std::string config_changes;                // its config's non-default values, YAML ("": none)
  std::vector<std::int64_t> good, missing;
  std::vector<std::pair<std::string, std::string>> bad;   // file name, reason
  std::vector<std::string> removed;                       // with repair
  std::vector<std::string> foreign;                       // bad: of another dataset (never removed)
  std::vector<std::pair<std::string, std::string>> live;  // repair left alone: file, run using it
  bool rebuilt_description = false;  // repair rewrote a lost dataset.json from the shards
  std::string manifest_problem;      // manifest.json not written (disk full, folder in use)
  bool complete() const { return bad.empty() && missing.empty(); }
};
// Checks the folder; with `repair`, removes bad shard files (and stale temporary files) so the
// next `graspflow label` relabels them, except shards of another dataset and the files of a
// shard a live cluster task holds (core/job_lock.h), and rebuilds a lost dataset.json from the
// shards when they agree. Repair holds the folder shared (refused while a run owns the whole
// folder). Rewrites DIR/manifest.json (good shards, and the missing and bad ones) unless a
// run owns the folder; a failure to write it is reported in manifest_problem, not thrown.
VerifyReport verify_dataset(const std::filesystem::path& dir, bool repair);

struct MergeOptions {
  bool copy = false;   // a self-contained file instead of virtual datasets
  bool force = false;  // replace an existing output file
};
struct MergeSummary {
  std::int64_t shards = 0, grasps = 0;
  std::uintmax_t bytes = 0;  // of the merged file
};
// Refuses an incomplete or inconsistent folder (naming the shards: every shard is verified in
// full first, so no damage is carried into the merged file), a folder a run owns, and an
// existing `out` (unless force); holds the folder shared while it runs; writes atomically.
MergeSummary merge_dataset(const std::filesystem::path& dir, const std::filesystem::path& out,
                           const MergeOptions& options);

}  // namespace graspflow::dataset
