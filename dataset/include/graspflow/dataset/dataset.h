// Labeled datasets on disk: a folder of HDF5 shards.
//
//   DIR/dataset.json     what the dataset is (label protocol, config YAML, seed, objects, shard
//                        plan); a run into a folder holding another dataset, or one labeled under
//                        another label protocol (shake_test.h), is refused. Every shard carries the
//                        same text (attribute dataset_identity), so a lost dataset.json is
//                        rebuilt from the shards, and a shard of another dataset is never
//                        overwritten
//   DIR/dataset.lock, DIR/locks/   run locks (core/job_lock.h; a shard's is locks/shard-NNNNN)
//   DIR/shard-NNNNN.h5   shard NNNNN, written under a temporary name and renamed when complete,
//                        so a file with this name is always whole
//   DIR/manifest.json    the complete shards, rewritten at the end of every run
//
// The shard layout and the dataset plan: shard.h.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "graspflow/dataset/shard.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::dataset {

struct LabelRunOptions {
  std::filesystem::path dir;
  int task_index = 0;  // this process labels the shards s with s % task_count == task_index
  int task_count = 1;
  bool progress = true;
};

struct LabelRunSummary {
  std::uint64_t grasps_labeled = 0;  // in this run (skipped shards not counted)
  std::int64_t shards_written = 0, shards_skipped = 0, shard_count = 0;
  std::array<std::uint64_t, sim::kOutcomeCount> outcome_counts{};
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> held_by_category;  // held, all
  std::uint64_t shake_tests = 0, mj_steps = 0;  // every replica's (robust labels)
  // Robust labels: replicas run over the grasps whose nominal pose passed the checks.
  std::uint64_t replica_trials = 0, grasps_with_replicas = 0;
  double wall_s = 0;
};

// The plan of the labeler's dataset (its config, objects and shard size).
DatasetPlan plan_dataset(const sim::Labeler& labeler);

// Creates DIR (if needed) and DIR/dataset.json, or checks that the one there describes the
// dataset of `plan`; fails if the folder holds another dataset, first (naming both versions)
// if its dataset.json says another label protocol (none: protocol 1). Without a dataset.json, the
// shards in DIR say whose they are: if any is a whole shard of another dataset the folder is
// refused (naming it), else dataset.json is (re)written (created exclusively: of runs racing to
// claim an empty folder, one wins and the others compare with it).
void claim_folder(const std::filesystem::path& dir, const DatasetPlan& plan);

// Labels every shard of the dataset that this task owns and that is not complete yet, as a
// resumable job (core/resumable_job.h; items: shards), holding the folder's locks (the whole
// folder for one task, else this task's shards):
// a run into a folder in use is refused naming the other run. A damaged shard (check_shard(),
// shard.h) is removed and relabeled; a whole shard of another dataset is never
// overwritten: the run is refused, naming it.
LabelRunSummary label_dataset(sim::Labeler& labeler, const LabelRunOptions& options);

// The name of shard `index`'s lock (core/job_lock.h): "shard-NNNNN".
std::string shard_lock_name(std::int64_t index);

// Rewrites DIR/manifest.json from the complete shards found in DIR.
void write_manifest(const std::filesystem::path& dir);

}  // namespace graspflow::dataset
