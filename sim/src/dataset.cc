#include "graspflow/sim/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/version.h"
#include "graspflow/sim/dataset_lock.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/sim/provenance.h"
#include "graspflow/sim/shard_tools.h"

namespace graspflow::sim {
namespace {

using json = nlohmann::json;

std::string names_of_outcomes() {
  std::string names;
  for (int i = 0; i < kOutcomeCount; ++i)
    names += (i ? "," : "") + std::string(outcome_name(static_cast<Outcome>(i)));
  return names;
}

template <class T, class F>
std::vector<T> column(const std::vector<GraspRecord>& records, F&& get) {
  std::vector<T> out;
  out.reserve(records.size());
  for (const auto& r : records) out.push_back(static_cast<T>(get(r)));
  return out;
}

json dataset_description(const Labeler& labeler) {
  json objects = json::array();
  for (const auto& object : labeler.objects())
    objects.push_back({{"name", object.name}, {"geometry_hash", object.geometry_hash()}});
  const auto& config = labeler.config();
  const std::uint64_t total = labeler.total_grasps();
  const std::uint64_t shard_size = static_cast<std::uint64_t>(config.shards.shard_size);
  return {{"schema", kShardSchema},
          {"schema_version", kShardSchemaVersion},
          {"config", config_to_yaml(config)},
          {"total_grasps", total},
          {"shard_count", (total + shard_size - 1) / shard_size},
          {"objects", objects}};
}

// The shard files in `dir` (shard-NNNNN.h5), sorted.
std::vector<std::filesystem::path> shard_files_in(const std::filesystem::path& dir) {
  static const std::regex shard_name(R"(shard-\d{5,}\.h5)");
  std::vector<std::filesystem::path> shards;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (std::regex_match(entry.path().filename().string(), shard_name))
      shards.push_back(entry.path());
  std::sort(shards.begin(), shards.end());
  return shards;
}

}  // namespace

void claim_folder(const std::filesystem::path& dir, const Labeler& labeler) {
  require_writable_dir(dir, true);
  const json wanted = dataset_description(labeler);
  const std::string identity = wanted.dump(2);
  const std::filesystem::path file = dir / "dataset.json";
  if (!std::filesystem::exists(file)) {
    // A lost dataset.json: the shards say whose folder this is.
    const std::vector<std::filesystem::path> shards = shard_files_in(dir);
    const std::string config = config_to_yaml(labeler.config());
    for (const auto& shard : shards)
      if (const std::string foreign = foreign_shard(shard, identity, config); !foreign.empty())
        fail(dir.string(),
             "has no dataset.json and holds shards of another dataset ({}: {}); refusing to "
             "overwrite them: use another folder, or the config they were made with",
             shard.filename().string(), foreign);
    if (write_file_if_absent(file, identity + "\n")) {
      if (!shards.empty())
        std::fprintf(stderr,
                     "label: %s: dataset.json was missing; rewrote it (the %zu shards there are "
                     "of this dataset or damaged)\n",
                     dir.c_str(), shards.size());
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
  if (existing != wanted)
    fail(dir.string(),
         "holds shards of another dataset (its dataset.json differs: {}); use an empty folder or "
         "the same config",
         dataset_difference(existing.dump(2), identity));
}

std::filesystem::path shard_path(const std::filesystem::path& dir, std::int64_t index) {
  return dir / fmt::format("shard-{:05}.h5", index);
}

void write_shard(const std::filesystem::path& path, const std::vector<GraspRecord>& records,
                 const std::vector<objects::ObjectModel>& objects, const ShardMetadata& metadata,
                 int deflate_level, const std::string& dataset_identity) {
  AtomicOutput out(path);
  {
    h5::File file = h5::File::create(out.temp_path());
    const h5::Location root = file.root();
    const std::uint64_t n = records.size();
    const h5::WriteOptions options{.chunk_rows = 4096, .deflate_level = deflate_level};
    std::vector<Pose> poses = column<Pose>(records, [](const auto& r) { return r.X_OG; });
    objects::write_grasp_poses(root, poses);
    auto write1 = [&](const char* name, const auto& values) {
      using T = typename std::decay_t<decltype(values)>::value_type;
      h5::write<T>(root, name, values, {n}, options);
    };
    write1("object_index",
           column<std::int32_t>(records, [](const auto& r) { return r.object_index; }));
    write1("grasp_index",
           column<std::int64_t>(records, [](const auto& r) { return r.grasp_index; }));
    write1("source", column<std::int8_t>(records, [](const auto& r) { return r.source; }));
    write1("label", column<std::int8_t>(records, [](const auto& r) { return r.result.held(); }));
    write1("outcome", column<std::int8_t>(records, [](const auto& r) { return r.result.outcome; }));
    write1("object_motion_during_closing_linear",
           column<double>(records, [](const auto& r) { return r.result.closing_linear_m; }));
    write1("object_motion_during_closing_angular",
           column<double>(records, [](const auto& r) { return r.result.closing_angular_rad; }));
    write1("object_motion_during_shaking_linear",
           column<double>(records, [](const auto& r) { return r.result.shaking_linear_m; }));
    write1("object_motion_during_shaking_angular",
           column<double>(records, [](const auto& r) { return r.result.shaking_angular_rad; }));
    write1("final_width",
           column<double>(records, [](const auto& r) { return r.result.final_width_m; }));
    write1("sim_time", column<double>(records, [](const auto& r) { return r.result.sim_time_s; }));

    const h5::Location table = h5::group(root, "objects");
    auto strings = [&](const char* name, auto get) {
      std::vector<std::string> values;
      for (const auto& o : objects) values.push_back(get(o));
      h5::write_strings(table, name, values);
    };
    auto numbers = [&](const char* name, auto get) {
      std::vector<double> values;
      for (const auto& o : objects) values.push_back(get(o));
      h5::write<double>(table, name, values, {objects.size()});
    };
    strings("name", [](const objects::ObjectModel& o) { return o.name; });
    strings("category", [](const objects::ObjectModel& o) { return o.category; });
    strings("split", [](const objects::ObjectModel& o) { return o.split; });
    strings("geometry_hash", [](const objects::ObjectModel& o) { return o.geometry_hash(); });
    std::vector<std::uint64_t> seeds;
    for (const auto& o : objects) seeds.push_back(o.instance_seed);
    h5::write<std::uint64_t>(table, "instance_seed", seeds, {objects.size()});
    numbers("scale", [](const objects::ObjectModel& o) { return o.scale; });
    numbers("mass", [](const objects::ObjectModel& o) { return o.mass.mass_kg; });
    numbers("friction", [](const objects::ObjectModel& o) { return o.friction; });
    numbers("density", [](const objects::ObjectModel& o) { return o.density_kg_m3; });

    h5::set_attr(root, "schema", std::string(kShardSchema));
    h5::set_attr(root, "schema_version", kShardSchemaVersion);
    h5::set_attr(root, "config", metadata.config_yaml);
    h5::set_attr(root, "seed", static_cast<std::int64_t>(metadata.seed));
    h5::set_attr(root, "shard_index", metadata.shard_index);
    h5::set_attr(root, "shard_count", metadata.shard_count);
    h5::set_attr(root, "first_grasp", metadata.first_grasp);
    h5::set_attr(root, "grasp_count", static_cast<std::int64_t>(n));
    h5::set_attr(root, "outcome_names", names_of_outcomes());
    h5::set_attr(root, "source_names", std::string("antipodal,uniform,given"));
    if (!dataset_identity.empty()) h5::set_attr(root, "dataset_identity", dataset_identity);
    write_version_attributes(root);
    h5::set_content_digests(root);  // last: covers everything above
    file.close();
  }
  out.commit();
}

ShardContents read_shard(const std::filesystem::path& path) {
  const h5::File file = h5::File::open_read(path);
  const h5::Location root = file.root();
  if (!h5::has_attr(root, "schema") || h5::attr_string(root, "schema") != kShardSchema)
    fail(path.string(), "not a graspflow shard (attribute 'schema' is not '{}')", kShardSchema);
  const std::int64_t version = h5::attr_int(root, "schema_version");
  if (version != kShardSchemaVersion)
    fail(path.string(), "shard schema version {} is not the supported version {}", version,
         kShardSchemaVersion);
  ShardContents contents;
  contents.metadata.config_yaml = h5::attr_string(root, "config");
  contents.metadata.seed = static_cast<std::uint64_t>(h5::attr_int(root, "seed"));
  contents.metadata.shard_index = h5::attr_int(root, "shard_index");
  contents.metadata.shard_count = h5::attr_int(root, "shard_count");
  contents.metadata.first_grasp = h5::attr_int(root, "first_grasp");
  const std::vector<Pose> poses = objects::read_grasp_poses(root, "transforms");
  const std::size_t n = poses.size();
  auto read1 = [&]<class T>(const char* name, T) {
    std::vector<T> values = h5::read<T>(root, name);
    if (values.size() != n)
      fail(path.string(), "dataset '{}' has {} rows, transforms has {}", name, values.size(), n);
    return values;
  };
  const auto object_index = read1("object_index", std::int32_t{});
  const auto grasp_index = read1("grasp_index", std::int64_t{});
  const auto source = read1("source", std::int8_t{});
  const auto outcome = read1("outcome", std::int8_t{});
  const auto closing_linear = read1("object_motion_during_closing_linear", 0.0);
  const auto closing_angular = read1("object_motion_during_closing_angular", 0.0);
  const auto shaking_linear = read1("object_motion_during_shaking_linear", 0.0);
  const auto shaking_angular = read1("object_motion_during_shaking_angular", 0.0);
  const auto final_width = read1("final_width", 0.0);
  const auto sim_time = read1("sim_time", 0.0);
  contents.records.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    GraspRecord& r = contents.records[i];
    r.X_OG = poses[i];
    r.object_index = object_index[i];
    r.grasp_index = grasp_index[i];
    r.source = static_cast<CandidateSource>(source[i]);
    if (outcome[i] < 0 || outcome[i] >= kOutcomeCount)
      fail(path.string(), "dataset 'outcome' row {}: invalid value {}", i, outcome[i]);
    r.result.outcome = static_cast<Outcome>(outcome[i]);
    r.result.closing_linear_m = closing_linear[i];
    r.result.closing_angular_rad = closing_angular[i];
    r.result.shaking_linear_m = shaking_linear[i];
    r.result.shaking_angular_rad = shaking_angular[i];
    r.result.final_width_m = final_width[i];
    r.result.sim_time_s = sim_time[i];
  }
  contents.object_names = h5::read_strings(h5::group(root, "objects"), "name");
  return contents;
}

std::vector<std::filesystem::path> list_shards(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) fail(dir.string(), "is not a folder of shards");
  std::vector<std::filesystem::path> shards = shard_files_in(dir);
  if (shards.empty()) fail(dir.string(), "holds no shards (shard-NNNNN.h5)");
  return shards;
}

void write_manifest(const std::filesystem::path& dir) {
  static const std::regex shard_name(R"(shard-(\d{5,})\.h5)");
  std::vector<std::pair<std::int64_t, std::string>> shards;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, shard_name)) shards.emplace_back(std::stoll(match[1]), name);
  }
  std::sort(shards.begin(), shards.end());
  json list = json::array();
  for (const auto& [index, name] : shards) {
    const h5::File file = h5::File::open_read(dir / name);
    list.push_back({{"index", index},
                    {"file", name},
                    {"grasps", h5::attr_int(file.root(), "grasp_count")},
                    {"first_grasp", h5::attr_int(file.root(), "first_grasp")}});
  }
  write_file_atomically(dir / "manifest.json", json{{"shards", list}}.dump(2) + "\n");
}

LabelRunSummary label_dataset(Labeler& labeler, const LabelRunOptions& options) {
  if (options.task_count < 1 || options.task_index < 0 || options.task_index >= options.task_count)
    fail("label", "--shard-index {} must be in [0, --shard-count {})", options.task_index,
         options.task_count);
  require_writable_dir(options.dir, true);
  const DatasetLock lock =
      options.task_count == 1
          ? DatasetLock::whole_folder(options.dir, "graspflow label")
          : DatasetLock::task(options.dir, options.task_index, options.task_count,
                              fmt::format("graspflow label --shard-index {} --shard-count {}",
                                          options.task_index, options.task_count));
  claim_folder(options.dir, labeler);
  const auto start = std::chrono::steady_clock::now();
  const std::uint64_t total = labeler.total_grasps();
  const std::uint64_t shard_size = static_cast<std::uint64_t>(labeler.config().shards.shard_size);
  LabelRunSummary summary;
  summary.shard_count = static_cast<std::int64_t>((total + shard_size - 1) / shard_size);
  if (options.task_count > summary.shard_count)
    fail("label", "--shard-count {} is larger than the dataset's {} shards", options.task_count,
         summary.shard_count);

  const DatasetPlan plan = read_dataset_plan(options.dir);
  // Complete by construction (written under a temporary name), unless damaged since: a
  // truncated or corrupt shard is removed and relabeled; one of another dataset is never
  // touched (the run is refused).
  auto refuse_foreign = [](const std::filesystem::path& path, const ShardCheck& check) {
    if (check.state == ShardState::foreign)
      fail(path.string(),
           "{}; refusing to overwrite it (move it out of the folder, or label into another one)",
           check.problem);
  };
  // Whether shard s needs labeling (false: it is complete).
  auto needs_labeling = [&](std::int64_t s) {
    const std::filesystem::path path = shard_path(options.dir, s);
    if (!std::filesystem::exists(path)) return true;
    const ShardCheck check = check_shard(path, expected_shard(plan, s));
    if (check.state == ShardState::good) return false;
    refuse_foreign(path, check);
    std::fprintf(stderr, "label: %s: %s; relabeling it\n", path.c_str(), check.problem.c_str());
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
    if (check.state == ShardState::good)
      ++summary.shards_skipped;
    else
      todo.push_back(s);
  }
  std::uint64_t todo_grasps = 0;
  for (std::int64_t s : todo)
    todo_grasps += std::min(shard_size, total - static_cast<std::uint64_t>(s) * shard_size);

  Progress progress("label", todo_grasps, options.progress);
  const std::string config_yaml = config_to_yaml(labeler.config());
  for (std::int64_t s : todo) {
    const std::optional<FileLock> shard_lock = lock.lock_shard(s);
    if (shard_lock && !needs_labeling(s)) {  // completed by another task meanwhile
      ++summary.shards_skipped;
      continue;
    }
    progress.set_label(fmt::format("label shard {}/{}", s + 1, summary.shard_count));
    const std::uint64_t first = static_cast<std::uint64_t>(s) * shard_size;
    const std::uint64_t last = std::min(total, first + shard_size);
    const std::vector<GraspRecord> records =
        labeler.label_range(first, last, [&progress] { progress.add(); });
    write_shard(shard_path(options.dir, s), records, labeler.objects(),
                {config_yaml, labeler.config().seed, s, summary.shard_count,
                 static_cast<std::int64_t>(first)},
                labeler.config().shards.deflate_level, plan.identity);
    ++summary.shards_written;
    for (const GraspRecord& r : records) {
      ++summary.outcome_counts[static_cast<std::size_t>(r.result.outcome)];
      auto& [held, all] =
          summary.held_by_category[labeler.objects()[static_cast<std::size_t>(r.object_index)]
                                       .category];
      held += r.result.held();
      ++all;
      if (r.result.steps > 0) ++summary.shake_tests;
      summary.mj_steps += static_cast<std::uint64_t>(r.result.steps);
    }
    summary.grasps_labeled += records.size();
  }
  progress.finish();
  write_manifest(options.dir);
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace graspflow::sim
