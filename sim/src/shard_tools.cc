#include "graspflow/sim/shard_tools.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/sim/dataset.h"
#include "graspflow/sim/dataset_lock.h"

namespace graspflow::sim {
namespace {

using json = nlohmann::json;

// The per-grasp datasets of the shard layout (dataset.h), concatenated by merge.
const std::vector<std::string>& grasp_datasets() {
  static const std::vector<std::string> names = {"transforms",
                                                 "object_index",
                                                 "grasp_index",
                                                 "source",
                                                 "label",
                                                 "outcome",
                                                 "object_motion_during_closing_linear",
                                                 "object_motion_during_closing_angular",
                                                 "object_motion_during_shaking_linear",
                                                 "object_motion_during_shaking_angular",
                                                 "final_width",
                                                 "sim_time"};
  return names;
}

// Root attributes a merged file takes from the first shard (the plan ones are rewritten).
const std::vector<std::string> kStringAttrs = {
    "schema",           "config",         "outcome_names", "source_names",    "graspflow_version",
    "project_revision", "mujoco_version", "hdf5_version",  "dataset_identity"};

// The first line where two YAML texts differ, for messages.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  int line = 0;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(sa, la));
    const bool gb = static_cast<bool>(std::getline(sb, lb));
    ++line;
    if (!ga && !gb) return "";
    if (!ga || !gb || la != lb)
      return fmt::format("line {}: '{}' vs '{}'", line, ga ? la : "<end>", gb ? lb : "<end>");
  }
}

// Whether the open shard `root` belongs to another dataset (see foreign_shard()).
std::string foreign_reason(const h5::Location& root, const std::string& identity,
                           const std::string& config_yaml) {
  if (!h5::has_attr(root, "dataset_identity")) {
    // Older shards: their config says whose they are.
    if (!h5::has_attr(root, "config")) return "";
    const std::string config = h5::attr_string(root, "config");
    if (config == config_yaml) return "";
    return "belongs to another dataset: made with a different config (" +
           first_difference(config, config_yaml) + ")";
  }
  const std::string theirs = h5::attr_string(root, "dataset_identity");
  json parsed;
  try {
    parsed = json::parse(theirs);
  } catch (const json::exception&) {
    return "";  // damaged (the digests say so)
  }
  if (parsed == json::parse(identity)) return "";
  // Another dataset's, or ours with its identity damaged: whole files are the former.
  if (!h5::has_content_digests(root) || !h5::digest_problem(root).empty()) return "";
  return "belongs to another dataset: " + dataset_difference(theirs, identity);
}

ShardCheck inspect(const std::filesystem::path& path, const ShardExpectation& e) {
  auto damaged = [](std::string problem) {
    return ShardCheck{ShardState::kDamaged, std::move(problem)};
  };
  const h5::File file = h5::File::open_read(path);
  const h5::Location root = file.root();
  if (!h5::has_attr(root, "schema") || h5::attr_string(root, "schema") != kShardSchema)
    return damaged(
        fmt::format("not a graspflow shard (attribute 'schema' is not '{}')", kShardSchema));
  const std::int64_t version = h5::attr_int(root, "schema_version");
  if (version != kShardSchemaVersion)
    return damaged(fmt::format("schema version {} is not the supported version {}", version,
                               kShardSchemaVersion));
  if (std::string foreign = foreign_reason(root, e.identity, e.config_yaml); !foreign.empty())
    return {ShardState::kForeign, foreign};
  // Every byte of every dataset and attribute: fletcher32 checks each chunk of the data, the
  // digests everything (string tables, attributes, which datasets there are).
  if (!h5::has_content_digests(root)) {
    h5::digest_problem(root);  // reads everything: a checksum failure throws
    return damaged(
        "written by an older graspflow: no content digests (relabeling gives the same data)");
  }
  if (std::string problem = h5::digest_problem(root); !problem.empty()) return damaged(problem);
  if (!h5::has_attr(root, "dataset_identity")) return damaged("no attribute 'dataset_identity'");
  const std::string config = h5::attr_string(root, "config");
  if (config != e.config_yaml)
    return damaged(fmt::format("made with a different config than the dataset's ({})",
                               first_difference(config, e.config_yaml)));
  const auto seed = static_cast<std::uint64_t>(h5::attr_int(root, "seed"));
  if (seed != e.seed) return damaged(fmt::format("seed {} is not the dataset's {}", seed, e.seed));
  auto plan_attr = [&](const char* name, std::int64_t wanted) -> std::string {
    const std::int64_t value = h5::attr_int(root, name);
    return value == wanted ? ""
                           : fmt::format("attribute {} is {}, expected {}", name, value, wanted);
  };
  for (const auto& [name, wanted] :
       {std::pair{"shard_index", e.shard_index}, std::pair{"shard_count", e.shard_count},
        std::pair{"first_grasp", e.first_grasp}, std::pair{"grasp_count", e.grasp_count}})
    if (std::string p = plan_attr(name, wanted); !p.empty()) return damaged(p);

  const auto n = static_cast<hsize_t>(e.grasp_count);
  for (const std::string& name : grasp_datasets()) {
    if (!h5::exists(root, name)) return damaged(fmt::format("missing dataset '{}'", name));
    const std::vector<hsize_t> dims = h5::dims(root, name);
    if (dims.empty() || dims[0] != n)
      return damaged(fmt::format("dataset '{}' has {} rows, expected {}", name,
                                 dims.empty() ? 0 : dims[0], n));
    if (name == "transforms" && (dims.size() != 3 || dims[1] != 4 || dims[2] != 4))
      return damaged("dataset 'transforms' is not (N, 4, 4)");
  }
  if (!h5::exists(root, "objects/name")) return damaged("missing dataset 'objects/name'");
  const h5::Location objects = h5::group(root, "objects");
  const std::vector<std::string> names = h5::read_strings(objects, "name");
  if (!e.object_names.empty() && names != e.object_names)
    return damaged("objects table differs from the dataset's objects");
  for (const std::string& name : h5::dataset_paths(objects)) {
    const std::vector<hsize_t> dims = h5::dims(objects, name);
    if (dims.empty() || dims[0] != names.size())
      return damaged(fmt::format("dataset 'objects/{}' has {} rows, objects/name has {}", name,
                                 dims.empty() ? 0 : dims[0], names.size()));
  }
  return {};
}

// Messages start with the file name; the caller names the file already.
std::string without_file_prefix(const std::filesystem::path& path, std::string message) {
  const std::string prefix = path.string() + ": ";
  if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
  return message;
}

struct ShardFile {
  std::int64_t index;
  std::string name;
};

// The shard files of `dir`, sorted by name, and its temporary shard files (in-flight or left by
// a crash: shard-NNNNN.h5.tmp.*).
std::vector<ShardFile> shard_files(const std::filesystem::path& dir,
                                   std::vector<ShardFile>* temporaries) {
  static const std::regex shard_name(R"(shard-(\d{5,})\.h5)");
  static const std::regex temp_name(R"(shard-(\d{5,})\.h5\.tmp\..*)");
  std::vector<ShardFile> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, shard_name))
      files.push_back({std::stoll(match[1]), name});
    else if (temporaries && std::regex_match(name, match, temp_name))
      temporaries->push_back({std::stoll(match[1]), name});
  }
  std::sort(files.begin(), files.end(),
            [](const ShardFile& a, const ShardFile& b) { return a.name < b.name; });
  return files;
}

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

DatasetPlan read_dataset_plan(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "dataset.json";
  if (!std::filesystem::is_directory(dir)) fail(dir.string(), "no such folder");
  if (!std::filesystem::exists(file))
    fail(dir.string(), "holds no dataset.json: not a graspflow dataset folder");
  DatasetPlan plan;
  try {
    const json j = json::parse(read_text_file(file));
    plan.identity = j.dump(2);
    plan.schema = j.at("schema").get<std::string>();
    plan.schema_version = j.at("schema_version").get<std::int64_t>();
    plan.config_yaml = j.at("config").get<std::string>();
    plan.total_grasps = j.at("total_grasps").get<std::int64_t>();
    plan.shard_count = j.at("shard_count").get<std::int64_t>();
    for (const auto& o : j.at("objects")) plan.object_names.push_back(o.at("name"));
  } catch (const json::exception& e) {
    fail(file.string(), "not a graspflow dataset description: {}", e.what());
  }
  if (plan.schema != kShardSchema || plan.schema_version != kShardSchemaVersion)
    fail(file.string(), "schema {} version {} is not the supported {} version {}", plan.schema,
         plan.schema_version, kShardSchema, kShardSchemaVersion);
  const YAML::Node config = parse_yaml_text(plan.config_yaml, file.string() + " (config)");
  try {
    plan.seed = config["seed"].as<std::uint64_t>();
    plan.shard_size = config["shards"]["shard_size"].as<std::int64_t>();
  } catch (const YAML::Exception& e) {
    fail(file.string(), "config lacks seed or shards.shard_size: {}", e.what());
  }
  if (plan.shard_size < 1 || plan.total_grasps < 0 ||
      plan.shard_count != (plan.total_grasps + plan.shard_size - 1) / plan.shard_size)
    fail(file.string(), "inconsistent shard plan: {} grasps in {} shards of {}", plan.total_grasps,
         plan.shard_count, plan.shard_size);
  return plan;
}

ShardExpectation expected_shard(const DatasetPlan& plan, std::int64_t index) {
  ShardExpectation e;
  e.identity = plan.identity;
  e.config_yaml = plan.config_yaml;
  e.seed = plan.seed;
  e.shard_index = index;
  e.shard_count = plan.shard_count;
  e.first_grasp = index * plan.shard_size;
  e.grasp_count = std::min(plan.shard_size, plan.total_grasps - e.first_grasp);
  e.object_names = plan.object_names;
  return e;
}

ShardCheck check_shard(const std::filesystem::path& path, const ShardExpectation& expected) {
  try {
    return inspect(path, expected);
  } catch (const std::exception& e) {
    return {ShardState::kDamaged, without_file_prefix(path, e.what())};
  }
}

std::string shard_problem(const std::filesystem::path& path, const ShardExpectation& expected) {
  return check_shard(path, expected).problem;
}

std::string foreign_shard(const std::filesystem::path& path, const std::string& identity,
                          const std::string& config_yaml) {
  try {
    const h5::File file = h5::File::open_read(path);
    const h5::Location root = file.root();
    if (!h5::has_attr(root, "schema") || h5::attr_string(root, "schema") != kShardSchema) return "";
    return foreign_reason(root, identity, config_yaml);
  } catch (const std::exception&) {
    return "";  // too damaged to say whose it is
  }
}

std::string dataset_difference(const std::string& identity, const std::string& ours) {
  try {
    const json a = json::parse(identity), b = json::parse(ours);
    if (a.value("config", "") != b.value("config", ""))
      return "made with a different config (" +
             first_difference(a.value("config", ""), b.value("config", "")) + ")";
    if (a.value("total_grasps", -1) != b.value("total_grasps", -1) ||
        a.value("shard_count", -1) != b.value("shard_count", -1))
      return fmt::format("a different shard plan ({} grasps in {} shards, not {} in {})",
                         a.value("total_grasps", -1), a.value("shard_count", -1),
                         b.value("total_grasps", -1), b.value("shard_count", -1));
    if (a.value("objects", json()) != b.value("objects", json()))
      return "different objects (names or geometry)";
    return a == b ? "none" : "a different description";
  } catch (const json::exception& e) {
    return fmt::format("unreadable description ({})", e.what());
  }
}

namespace {

// Rewrites a lost DIR/dataset.json from the shards' dataset_identity, if they agree.
void rebuild_description(const std::filesystem::path& dir) {
  std::map<std::string, std::string> identities;  // identity -> a shard holding it
  for (const ShardFile& file : shard_files(dir, nullptr)) {
    try {
      const h5::File shard = h5::File::open_read(dir / file.name);
      if (h5::has_attr(shard.root(), "dataset_identity"))
        identities.emplace(json::parse(h5::attr_string(shard.root(), "dataset_identity")).dump(2),
                           file.name);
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
         identities.size(), identities.begin()->second, std::next(identities.begin())->second,
         dataset_difference(identities.begin()->first, std::next(identities.begin())->first));
  write_file_if_absent(dir / "dataset.json", identities.begin()->first + "\n");
}

// verify_dataset() under `lock` (null: the folder is in use by `in_use`, only read it). One lock
// per process and file: over NFS a second descriptor's close would drop the first one's lock.
VerifyReport verify_locked(const std::filesystem::path& dir, bool repair, const DatasetLock* lock,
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
      const std::optional<FileLock> shard_lock = lock->try_lock_shard(file.index, &holder);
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
    const DatasetLock lock = DatasetLock::shared(dir, "graspflow verify --repair");
    return verify_locked(dir, true, &lock, "");
  }
  if (!std::filesystem::is_directory(dir)) return verify_locked(dir, false, nullptr, "");
  std::string in_use;
  const std::optional<DatasetLock> lock = DatasetLock::try_shared(dir, "graspflow verify", &in_use);
  return verify_locked(dir, false, lock ? &*lock : nullptr, in_use);
}

MergeSummary merge_dataset(const std::filesystem::path& dir, const std::filesystem::path& out,
                           const MergeOptions& options) {
  if (std::filesystem::exists(out) && !options.force)
    fail(out.string(), "exists; refusing to overwrite it (use --force to replace it)");
  const DatasetLock lock = DatasetLock::shared(dir, "graspflow merge");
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
    for (const std::string& name : grasp_datasets()) {
      std::vector<h5::ConcatSource> sources;
      for (std::int64_t s = 0; s < plan.shard_count; ++s) {
        const std::filesystem::path shard = shard_path(dir_abs, s);
        std::vector<hsize_t> dims = {static_cast<hsize_t>(expected_shard(plan, s).grasp_count)};
        if (name == "transforms") dims.insert(dims.end(), {4, 4});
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
    h5::set_attr(root, "schema_version", kShardSchemaVersion);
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

}  // namespace graspflow::sim
