#include "graspflow/dataset/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/resumable_job.h"

namespace graspflow::dataset {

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

std::string shard_lock_name(std::int64_t index) { return fmt::format("shard-{:05}", index); }

namespace {

// A completed shard's records in the run's summary.
void count_records(const std::vector<GraspRecord>& records,
                   const std::vector<objects::ObjectModel>& objects, LabelRunSummary& summary) {
  for (const GraspRecord& r : records) {
    ++summary.outcome_counts[static_cast<std::size_t>(r.result.outcome)];
    auto& [held, all] =
        summary.held_by_category[objects[static_cast<std::size_t>(r.object_index)].category];
    held += r.result.held();
    ++all;
    summary.shake_tests += static_cast<std::uint64_t>(r.shake_tests);  // every replica's
    summary.mj_steps += static_cast<std::uint64_t>(r.mj_steps);
    summary.replica_trials += static_cast<std::uint64_t>(r.replica_trials);
    summary.grasps_with_replicas += r.replica_trials > 0;
  }
  summary.grasps_labeled += records.size();
}

}  // namespace

LabelRunSummary label_dataset(Labeler& labeler, const LabelRunOptions& options) {
  const DatasetPlan plan = plan_dataset(labeler);
  JobOptions job_options;
  job_options.dir = options.dir;
  job_options.what = options.task_count == 1
                         ? "graspflow label"
                         : fmt::format("graspflow label --shard-index {} --shard-count {}",
                                       options.task_index, options.task_count);
  job_options.task_index = options.task_index;
  job_options.task_count = options.task_count;
  job_options.item_count = static_cast<std::size_t>(plan.shard_count);
  job_options.items = fmt::format("the dataset's {} shards", plan.shard_count);
  job_options.item_name = [](std::size_t s) {
    return shard_lock_name(static_cast<std::int64_t>(s));
  };
  job_options.progress_label = "label";
  job_options.progress = options.progress;
  ResumableJob job(std::move(job_options));
  claim_folder(options.dir, plan);

  LabelRunSummary summary;
  summary.shard_count = plan.shard_count;
  JobSteps steps;
  // Complete by construction (written under a temporary name), unless damaged since: a
  // truncated or corrupt shard is relabeled; one of another dataset is never touched (the run
  // is refused).
  steps.check = [&](std::size_t s) {
    const std::filesystem::path path = shard_path(options.dir, static_cast<std::int64_t>(s));
    if (!std::filesystem::exists(path)) return ItemState::to_do();
    const ShardCheck check = check_shard(path, expected_shard(plan, static_cast<std::int64_t>(s)));
    if (check.state == ShardState::kForeign)
      fail(path.string(),
           "{}; refusing to overwrite it (move it out of the folder, or label into another one)",
           check.problem);
    return check.state == ShardState::kGood ? ItemState::complete()
                                            : ItemState::to_do(check.problem);
  };
  steps.work = [&](std::size_t s) {
    return static_cast<std::uint64_t>(
        expected_shard(plan, static_cast<std::int64_t>(s)).grasp_count);
  };
  steps.run = [&](std::size_t item, const std::string& damage, Progress& progress) {
    const auto s = static_cast<std::int64_t>(item);
    const std::filesystem::path path = shard_path(options.dir, s);
    if (!damage.empty()) {
      notice("label", fmt::format("{}: {}; relabeling it", path.string(), damage));
      std::filesystem::remove(path);
    }
    const ShardExpectation shard = expected_shard(plan, s);
    const auto first = static_cast<std::uint64_t>(shard.first_grasp);
    const std::vector<GraspRecord> records =
        labeler.label_range(first, first + static_cast<std::uint64_t>(shard.grasp_count),
                            sim::count_outcomes(progress));
    write_shard(path, records, labeler.objects(),
                {plan.config_yaml, plan.seed, s, plan.shard_count, shard.first_grasp},
                labeler.config().shards.deflate_level, plan.identity);
    count_records(records, labeler.objects(), summary);
  };
  const JobOutcome outcome = job.run(steps);
  summary.shards_written = static_cast<std::int64_t>(outcome.count(ItemState::kToDo));
  summary.shards_skipped = static_cast<std::int64_t>(outcome.count(ItemState::kComplete));
  write_manifest(options.dir);
  summary.wall_s = job.elapsed_s();
  return summary;
}

}  // namespace graspflow::dataset
