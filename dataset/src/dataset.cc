#include "graspflow/dataset/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/progress.h"
#include "graspflow/sim/dataset_lock.h"

namespace graspflow::dataset {

using sim::DatasetLock;
using sim::GraspRecord;
using sim::LabelConfig;
using sim::Labeler;

using json = nlohmann::json;

DatasetPlan plan_dataset(const Labeler& labeler) {
  const LabelConfig& config = labeler.config();
  return make_dataset_plan(config_to_yaml(config), config.seed, config.shards.shard_size,
                           static_cast<std::int64_t>(labeler.total_grasps()), labeler.objects());
}

void claim_folder(const std::filesystem::path& dir, const DatasetPlan& plan) {
  require_writable_dir(dir, true);
  const std::string& identity = plan.identity;
  const std::filesystem::path file = dir / "dataset.json";
  if (!std::filesystem::exists(file)) {
    // A lost dataset.json: the shards say whose folder this is.
    const std::vector<ShardFile> shards = shard_files(dir);
    for (const ShardFile& shard : shards)
      if (const std::string foreign = foreign_shard(dir / shard.name, identity, plan.config_yaml);
          !foreign.empty())
        fail(dir.string(),
             "has no dataset.json and holds shards of another dataset ({}: {}); refusing to "
             "overwrite them: use another folder, or the config they were made with",
             shard.name, foreign);
    if (write_file_if_absent(file, identity + "\n")) {
      if (!shards.empty())
        notice("label", fmt::format("{}: dataset.json was missing; rewrote it (the {} shards "
                                    "there are of this dataset or damaged)",
                                    dir.string(), shards.size()));
      return;
    }
    // Another run created it meanwhile: compare with that one.
  }
  json existing;
  try {
    existing = json::parse(read_text_file(file));
  } catch (const json::exception& e) {
    fail(file.string(), "not a graspflow dataset description: {}", e.what());
  }
  // Labels of another protocol mean something else: never mixed into one folder.
  if (existing.is_object()) {
    const json protocol = existing.value("label_protocol", json(kLabelProtocolUnrecorded));
    if (protocol != json(plan.label_protocol))
      fail(dir.string(),
           "was labeled under label protocol {}, this graspflow labels under protocol {} (what "
           "changed: see docs/label-protocol.md); label into a new folder, or use the "
           "graspflow release that made it",
           protocol.dump(), plan.label_protocol);
  }
  if (const std::string difference = dataset_difference(existing.dump(2), identity);
      !difference.empty())
    fail(dir.string(),
         "holds shards of another dataset (its dataset.json differs: {}); use an empty folder or "
         "the same config",
         difference);
}

void write_manifest(const std::filesystem::path& dir) {
  json list = json::array();
  for (const ShardFile& shard : shard_files(dir)) {
    const h5::File file = h5::File::open_read(dir / shard.name);
    list.push_back({{"index", shard.index},
                    {"file", shard.name},
                    {"grasps", h5::attr_int(file.root(), "grasp_count")},
                    {"first_grasp", h5::attr_int(file.root(), "first_grasp")}});
  }
  write_file_atomically(dir / "manifest.json", json{{"shards", list}}.dump(2) + "\n");
}

LabelRunSummary label_dataset(Labeler& labeler, const LabelRunOptions& options) {
  if (options.task_count < 1 || options.task_index < 0 || options.task_index >= options.task_count)
    fail("task_index", "{} is not in [0, {}) (the number of tasks)", options.task_index,
         options.task_count);
  require_writable_dir(options.dir, true);
  const DatasetLock lock =
      options.task_count == 1
          ? DatasetLock::whole_folder(options.dir, "graspflow label")
          : DatasetLock::task(options.dir, options.task_index, options.task_count,
                              fmt::format("graspflow label --shard-index {} --shard-count {}",
                                          options.task_index, options.task_count));
  const DatasetPlan plan = plan_dataset(labeler);
  claim_folder(options.dir, plan);
  const auto start = std::chrono::steady_clock::now();
  LabelRunSummary summary;
  summary.shard_count = plan.shard_count;
  if (options.task_count > summary.shard_count)
    fail("task_count", "{} is larger than the dataset's {} shards", options.task_count,
         summary.shard_count);

  // Complete by construction (written under a temporary name), unless damaged since: a
  // truncated or corrupt shard is removed and relabeled; one of another dataset is never
  // touched (the run is refused).
  auto refuse_foreign = [](const std::filesystem::path& path, const ShardCheck& check) {
    if (check.state == ShardState::kForeign)
      fail(path.string(),
           "{}; refusing to overwrite it (move it out of the folder, or label into another one)",
           check.problem);
  };
  // Whether shard s needs labeling (false: it is complete).
  auto needs_labeling = [&](std::int64_t s) {
    const std::filesystem::path path = shard_path(options.dir, s);
    if (!std::filesystem::exists(path)) return true;
    const ShardCheck check = check_shard(path, expected_shard(plan, s));
    if (check.state == ShardState::kGood) return false;
    refuse_foreign(path, check);
    notice("label", fmt::format("{}: {}; relabeling it", path.string(), check.problem));
    std::filesystem::remove(path);
    return true;
  };
  std::vector<std::int64_t> todo;
  for (std::int64_t s = options.task_index; s < summary.shard_count; s += options.task_count) {
    if (lock.owns_whole_folder()) {
      if (needs_labeling(s))
        todo.push_back(s);
      else
        ++summary.shards_skipped;
      continue;
    }
    // A cluster task looks again under the shard's lock (another task may be at it); here it
    // only refuses early a shard of another dataset.
    const std::filesystem::path path = shard_path(options.dir, s);
    if (!std::filesystem::exists(path)) {
      todo.push_back(s);
      continue;
    }
    const ShardCheck check = check_shard(path, expected_shard(plan, s));
    refuse_foreign(path, check);
    if (check.state == ShardState::kGood)
      ++summary.shards_skipped;
    else
      todo.push_back(s);
  }
  std::uint64_t todo_grasps = 0;
  for (std::int64_t s : todo) todo_grasps += expected_shard(plan, s).grasp_count;

  Progress progress("label", todo_grasps, options.progress);
  for (std::int64_t s : todo) {
    const std::optional<FileLock> shard_lock = lock.lock_shard(s);
    if (shard_lock && !needs_labeling(s)) {  // completed by another task meanwhile
      ++summary.shards_skipped;
      continue;
    }
    progress.set_label(fmt::format("label shard {}/{}", s + 1, summary.shard_count));
    const ShardExpectation shard = expected_shard(plan, s);
    const auto first = static_cast<std::uint64_t>(shard.first_grasp);
    const std::vector<GraspRecord> records =
        labeler.label_range(first, first + static_cast<std::uint64_t>(shard.grasp_count),
                            [&progress] { progress.add(); });
    write_shard(shard_path(options.dir, s), records, labeler.objects(),
                {plan.config_yaml, plan.seed, s, plan.shard_count, shard.first_grasp},
                labeler.config().shards.deflate_level, plan.identity);
    ++summary.shards_written;
    for (const GraspRecord& r : records) {
      ++summary.outcome_counts[static_cast<std::size_t>(r.result.outcome)];
      auto& [held, all] =
          summary.held_by_category[labeler.objects()[static_cast<std::size_t>(r.object_index)]
                                       .category];
      held += r.result.held();
      ++all;
      summary.shake_tests += static_cast<std::uint64_t>(r.shake_tests);  // every replica's
      summary.mj_steps += static_cast<std::uint64_t>(r.mj_steps);
      summary.replica_trials += static_cast<std::uint64_t>(r.replica_trials);
      summary.grasps_with_replicas += r.replica_trials > 0;
    }
    summary.grasps_labeled += records.size();
  }
  progress.finish();
  write_manifest(options.dir);
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace graspflow::dataset
