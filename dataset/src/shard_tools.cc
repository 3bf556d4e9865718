#include "graspflow/dataset/shard_tools.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/job_lock.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::dataset {

using sim::LabelConfig;
namespace {

using json = nlohmann::json;

// Root attributes a merged file takes from the first shard (the plan ones are rewritten).
const std::vector<std::string> kStringAttrs = {
    "schema",           "config",         "outcome_names", "source_names",    "graspflow_version",
    "project_revision", "mujoco_version", "hdf5_version",  "dataset_identity"};

void write_verified_manifest(const std::filesystem::path& dir, const VerifyReport& report,
                             const DatasetPlan& plan) {
  json shards = json::array();
  for (std::int64_t index : report.good) {
    const ShardExpectation e = expected_shard(plan, index);
    shards.push_back({{"index", index},
                      {"file", shard_path(dir, index).filename().string()},
                      {"grasps", e.grasp_count},
                      {"first_grasp", e.first_grasp}});
  }
  json bad = json::array();
  for (const auto& [file, reason] : report.bad)
    bad.push_back({{"file", file}, {"problem", reason}});
  write_file_atomically(
      dir / "manifest.json",
      json{{"shards", shards}, {"verified", true}, {"missing", report.missing}, {"bad", bad}}.dump(
          2) +
          "\n");
}

}  // namespace

namespace {

// Rewrites a lost DIR/dataset.json from the shards' dataset_identity, if they agree.
void rebuild_description(const std::filesystem::path& dir) {
  // The distinct identities (as the same dataset, not the same text) -> a shard holding each.
  std::vector<std::pair<std::string, std::string>> identities;
  for (const ShardFile& file : shard_files(dir, nullptr)) {
    try {
      const h5::File shard = h5::File::open_read(dir / file.name);
      if (!h5::has_attr(shard.root(), "dataset_identity")) continue;
      const std::string identity =
          json::parse(h5::attr_string(shard.root(), "dataset_identity")).dump(2);
      if (std::none_of(identities.begin(), identities.end(), [&](const auto& known) {
            return dataset_difference(known.first, identity).empty();
          }))
        identities.emplace_back(identity, file.name);
    } catch (const std::exception&) {
      // a damaged shard says nothing
    }
  }
  if (identities.empty())
    fail(dir.string(),
         "has no dataset.json, and no shard says which dataset it is (none carries the "
         "dataset_identity attribute): not a graspflow dataset folder, or one written by an "
         "older graspflow ('graspflow label' with its config rewrites dataset.json)");
  if (identities.size() > 1)
    fail(dir.string(),
         "has no dataset.json, and its shards are of {} different datasets ({} and {} differ: "
         "{}); sort them into folders of their own",
         identities.size(), identities[0].second, identities[1].second,
         dataset_difference(identities[0].first, identities[1].first));
  write_file_if_absent(dir / "dataset.json", identities[0].first + "\n");
}

// verify_dataset() under `lock` (null: the folder is in use by `in_use`, only read it). One lock
// per process and file: over NFS a second descriptor's close would drop the first one's lock.
VerifyReport verify_locked(const std::filesystem::path& dir, bool repair, const JobLock* lock,
                           const std::string& in_use) {
  VerifyReport report;
  if (std::filesystem::is_directory(dir) && !std::filesystem::exists(dir / "dataset.json") &&
      !shard_files(dir, nullptr).empty()) {
    if (!repair)
      fail(dir.string(),
           "has no dataset.json (lost?); 'graspflow verify --repair' rebuilds it from the shards");
    rebuild_description(dir);
    report.rebuilt_description = true;
  }
  const DatasetPlan plan = read_dataset_plan(dir);
  report.shard_count = plan.shard_count;
  report.label_protocol = plan.label_protocol;
  report.schema = fmt::format("{} version {}", kShardSchema.name, kShardSchema.version);
  LabelConfig config;
  load_config_text(plan.config_yaml, (dir / "dataset.json").string() + " (field 'config')", config);
  report.config_changes = config_changes_yaml(config);
  std::vector<ShardFile> temporaries;
  std::map<std::int64_t, std::string> good_files;
  for (const ShardFile& file : shard_files(dir, &temporaries)) {
    std::string problem;
    if (std::string foreign = foreign_shard(dir / file.name, plan.identity, plan.config_yaml);
        !foreign.empty()) {
      report.bad.emplace_back(file.name, foreign);
      report.foreign.push_back(file.name);
      continue;
    }
    if (file.index >= plan.shard_count)
      problem = fmt::format("shard index {} is outside the dataset's {} shards", file.index,
                            plan.shard_count);
    else if (file.name != shard_path(dir, file.index).filename().string())
      problem = fmt::format("misnamed (shard {} is {})", file.index,
                            shard_path(dir, file.index).filename().string());
    else
      problem = shard_problem(dir / file.name, expected_shard(plan, file.index));
    if (problem.empty() && good_files.count(file.index))
      problem = fmt::format("duplicate of shard {} ({})", file.index, good_files[file.index]);
    if (!problem.empty()) {
      report.bad.emplace_back(file.name, problem);
      continue;
    }
    good_files[file.index] = file.name;
    report.good.push_back(file.index);
    report.grasps += expected_shard(plan, file.index).grasp_count;
  }
  for (std::int64_t s = 0; s < plan.shard_count; ++s)
    if (!good_files.count(s)) report.missing.push_back(s);
  if (repair) {
    std::vector<ShardFile> doomed = temporaries;
    for (const auto& [name, reason] : report.bad) {
      if (std::find(report.foreign.begin(), report.foreign.end(), name) != report.foreign.end())
        continue;  // another dataset's: never removed
      for (const ShardFile& file : shard_files(dir, nullptr))
        if (file.name == name) doomed.push_back(file);
    }
    for (const ShardFile& file : doomed) {
      // A cluster task holds the lock of the shard it is writing: its files are left alone.
      std::string holder;
      const std::optional<FileLock> shard_lock =
          lock->try_lock_item(shard_lock_name(file.index), &holder);
      if (!shard_lock) {
        report.live.emplace_back(file.name, holder);
        continue;
      }
      std::error_code ec;
      std::filesystem::remove(dir / file.name, ec);
      if (ec) fail((dir / file.name).string(), "cannot remove: {}", ec.message());
      report.removed.push_back(file.name);
    }
  }
  if (!lock) {
    report.manifest_problem =
        fmt::format("{} is in use by {}; it rewrites manifest.json itself", dir.string(), in_use);
    return report;
  }
  try {
    write_verified_manifest(dir, report, plan);
  } catch (const Error& e) {
    report.manifest_problem = e.what();
  }
  return report;
}

}  // namespace

VerifyReport verify_dataset(const std::filesystem::path& dir, bool repair) {
  if (repair) {
    const JobLock lock = JobLock::shared(dir, "graspflow verify --repair");
    return verify_locked(dir, true, &lock, "");
  }
  if (!std::filesystem::is_directory(dir)) return verify_locked(dir, false, nullptr, "");
  std::string in_use;
  const std::optional<JobLock> lock = JobLock::try_shared(dir, "graspflow verify", &in_use);
  return verify_locked(dir, false, lock ? &*lock : nullptr, in_use);
}

MergeSummary merge_dataset(const std::filesystem::path& dir, const std::filesystem::path& out,
                           const MergeOptions& options) {
  if (std::filesystem::exists(out) && !options.force)
    fail(out.string(), "exists; refusing to overwrite it (use --force to replace it)");
  const JobLock lock = JobLock::shared(dir, "graspflow merge");
  const VerifyReport report = verify_locked(dir, false, &lock, "");
  if (!report.bad.empty()) {
    std::string list;
    for (const auto& [file, reason] : report.bad) list += fmt::format("\n  {}: {}", file, reason);
    fail(dir.string(),
         "refusing to merge: {} bad shard(s) (graspflow verify --repair removes them, "
         "graspflow label relabels them):{}",
         report.bad.size(), list);
  }
  if (!report.missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < report.missing.size() && i < 20; ++i)
      list += fmt::format("{}{}", i ? ", " : "", report.missing[i]);
    if (report.missing.size() > 20) list += ", ...";
    fail(dir.string(), "refusing to merge: {} of {} shards missing ({}); label them first",
         report.missing.size(), report.shard_count, list);
  }
  const DatasetPlan plan = read_dataset_plan(dir);
  const std::filesystem::path out_abs = std::filesystem::absolute(out);
  const std::filesystem::path out_dir = out_abs.parent_path();
  const std::filesystem::path dir_abs = std::filesystem::absolute(dir);

  AtomicOutput output(out_abs);
  {
    h5::File file = h5::File::create(output.temp_path());
    const h5::Location root = file.root();
    for (const ShardColumn& column : shard_columns()) {
      if (column.since_protocol > plan.label_protocol) continue;
      const std::string& name = column.name;
      std::vector<h5::ConcatSource> sources;
      for (std::int64_t s = 0; s < plan.shard_count; ++s) {
        const std::filesystem::path shard = shard_path(dir_abs, s);
        std::vector<hsize_t> dims = {static_cast<hsize_t>(expected_shard(plan, s).grasp_count)};
        dims.insert(dims.end(), column.row_dims.begin(), column.row_dims.end());
        sources.push_back({shard, std::filesystem::relative(shard, out_dir).string(), name, dims});
      }
      h5::write_concat(root, name, sources, !options.copy);
    }
    {
      const h5::File first = h5::File::open_read(shard_path(dir_abs, 0));
      const h5::Location first_root = first.root();
      h5::copy_object(first_root, "objects", root);
      for (const std::string& attr : kStringAttrs)
        h5::set_attr(root, attr, h5::attr_string(first_root, attr));
    }
    h5::set_attr(root, "schema_version", kShardSchema.version);
    // The dataset's (every shard was verified to carry it; an older folder's: 1).
    h5::set_attr(root, "label_protocol", std::int64_t{plan.label_protocol});
    h5::set_attr(root, "seed", static_cast<std::int64_t>(plan.seed));
    h5::set_attr(root, "shard_index", std::int64_t{0});
    h5::set_attr(root, "shard_count", std::int64_t{1});
    h5::set_attr(root, "first_grasp", std::int64_t{0});
    h5::set_attr(root, "grasp_count", plan.total_grasps);
    h5::set_attr(root, "merged_shards", plan.shard_count);
    h5::set_attr(root, "merge_layout", std::string(options.copy ? "copy" : "virtual"));
    file.close();
  }
  output.commit();
  return {plan.shard_count, plan.total_grasps, std::filesystem::file_size(out_abs)};
}

}  // namespace graspflow::dataset
