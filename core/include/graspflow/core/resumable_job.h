// A resumable job: work split into items, each with one output in a folder, each output written
// atomically (atomic_file.h), so an output under its final name is whole, a killed run loses only
// the items it was doing, and a rerun does only what is missing. Labeling (items: shards),
// relabeling (ACRONYM files) and mesh import (meshes) are such jobs. A run:
//
//   1. checks its arguments (the task split), then takes the folder's locks (job_lock.h): the
//      whole folder, or, for cluster task I of N, the folder shared and task I exclusively;
//   2. when it owns the whole folder, removes what killed runs left: temporary outputs
//      ("*.tmp.*" in the folder), before it starts and again when it ends;
//   3. checks each of its items with the job's own check: complete, to do (an output there is
//      redone, and why), or refused (an output it must not overwrite);
//   4. does the items to do with one progress display over their work. A cluster task takes each
//      item's lock first and checks it again: a task of an overlapping array may have done it
//      meanwhile. The item's work runs while the run holds the item, so it may replace the
//      item's output;
//   5. writes its report atomically.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/core/job_lock.h"
#include "graspflow/core/progress.h"

namespace graspflow {

struct JobOptions {
  std::filesystem::path dir;  // the outputs' folder (created)
  std::string what;           // names the run in locks and messages: "graspflow label"
  std::filesystem::path lock_file = kDatasetLockFile;  // a single run's lock, relative to dir
  int task_index = 0;  // cluster task I of N does the items i with i % N == I
  int task_count = 1;
  std::size_t item_count = 0;
  std::string items;  // the items for messages: "the dataset's 4 shards"
  // Names the item in the progress display and in its lock for cluster tasks, DIR/locks/NAME.lock
  // ("shard-00003", "box.h5").
  std::function<std::string(std::size_t)> item_name;
  std::string progress_label;  // "label": shown as "label 3/10 shard-00002"
  bool progress = true;
};

// What a check says about an item's output.
struct ItemState {
  enum Kind { kComplete, kToDo, kRefused };
  Kind kind = kToDo;
  std::string reason;  // kToDo: why an output there is redone ("" if none yet); kRefused: why
  static ItemState complete() { return {kComplete, ""}; }
  static ItemState to_do(std::string why_redone = "") { return {kToDo, std::move(why_redone)}; }
  static ItemState refused(std::string why) { return {kRefused, std::move(why)}; }
};

// The job's own parts. `check` must not change the item's output (a cluster task checks
// before it holds the item); `run` does the item and writes its output atomically.
struct JobSteps {
  std::function<ItemState(std::size_t item)> check;
  std::function<std::uint64_t(std::size_t item)> work = [](std::size_t) { return 1; };
  // `why_redone`: the check's reason when an output is there (run may remove it first).
  std::function<void(std::size_t item, const std::string& why_redone, Progress& progress)> run;
  // Instead of `run`, for a run owning the whole folder: does all the items to do at once (in
  // child processes, say), adding to `progress` as each ends. Not called when nothing is to do.
  std::function<void(const std::vector<std::size_t>& items, Progress& progress)> run_all;
};

// This task's items, ascending, each with its state: after plan() as checked; after run(),
// kToDo means done (its reason: why an output there was redone).
struct JobOutcome {
  struct Item {
    std::size_t index = 0;
    ItemState state;
  };
  std::vector<Item> items;
  std::size_t count(ItemState::Kind kind) const;
};

class ResumableJob {
 public:
  // Steps 1-2: fails, naming the field (task_index, task_count) or the folder and its holder,
  // before it writes anything.
  explicit ResumableJob(JobOptions options);
  ~ResumableJob();  // step 2 again if it owns the whole folder
  ResumableJob(const ResumableJob&) = delete;
  ResumableJob& operator=(const ResumableJob&) = delete;

  const JobLock& lock() const { return lock_; }
  const JobOptions& options() const { return options_; }
  double elapsed_s() const;  // since the run took its locks
  // This task's items, ascending.
  std::vector<std::size_t> items() const;

  // Steps 3-4: each item done one after the other (steps.run), or all at once (steps.run_all).
  JobOutcome run(const JobSteps& steps);
  // Step 3 alone, for a job that does its items its own way (in child processes, say).
  JobOutcome plan(const JobSteps& steps) const;

  // Step 5: writes `text` to DIR/NAME atomically.
  void write_report(const std::string& name, const std::string& text) const;
  // Removes the folder's temporary outputs when this run owns the whole folder (step 2).
  void remove_temporaries() const;

 private:
  JobOptions options_;
  JobLock lock_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace graspflow
