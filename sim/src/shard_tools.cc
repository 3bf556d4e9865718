#include "graspflow/sim/shard_tools.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/sim/dataset.h"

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
    "schema",           "config",         "outcome_names", "source_names", "graspflow_version",
    "project_revision", "mujoco_version", "hdf5_version"};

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

std::string describe_problem(const std::filesystem::path& path, const ShardExpectation& e) {
  const h5::File file = h5::File::open_read(path);
  const h5::Location root = file.root();
  if (!h5::has_attr(root, "schema") || h5::attr_string(root, "schema") != kShardSchema)
    return fmt::format("not a graspflow shard (attribute 'schema' is not '{}')", kShardSchema);
  const std::int64_t version = h5::attr_int(root, "schema_version");
  if (version != kShardSchemaVersion)
    return fmt::format("schema version {} is not the supported version {}", version,
                       kShardSchemaVersion);
  const std::string config = h5::attr_string(root, "config");
  if (config != e.config_yaml)
    return fmt::format("made with a different config than the dataset's ({})",
                       first_difference(config, e.config_yaml));
  const auto seed = static_cast<std::uint64_t>(h5::attr_int(root, "seed"));
  if (seed != e.seed) return fmt::format("seed {} is not the dataset's {}", seed, e.seed);
  auto plan_attr = [&](const char* name, std::int64_t wanted) -> std::string {
    const std::int64_t value = h5::attr_int(root, name);
    return value == wanted ? ""
                           : fmt::format("attribute {} is {}, expected {}", name, value, wanted);
  };
  for (const auto& [name, wanted] :
       {std::pair{"shard_index", e.shard_index}, std::pair{"shard_count", e.shard_count},
        std::pair{"first_grasp", e.first_grasp}, std::pair{"grasp_count", e.grasp_count}})
    if (std::string p = plan_attr(name, wanted); !p.empty()) return p;

  const auto n = static_cast<hsize_t>(e.grasp_count);
  for (const std::string& name : grasp_datasets()) {
    if (!h5::exists(root, name)) return fmt::format("missing dataset '{}'", name);
    const std::vector<hsize_t> dims = h5::dims(root, name);
    if (dims.empty() || dims[0] != n)
      return fmt::format("dataset '{}' has {} rows, expected {}", name, dims.empty() ? 0 : dims[0],
                         n);
    if (name == "transforms" && (dims.size() != 3 || dims[1] != 4 || dims[2] != 4))
      return "dataset 'transforms' is not (N, 4, 4)";
  }
  if (!h5::exists(root, "objects/name")) return "missing dataset 'objects/name'";
  const h5::Location objects = h5::group(root, "objects");
  const std::vector<std::string> names = h5::read_strings(objects, "name");
  if (!e.object_names.empty() && names != e.object_names)
    return "objects table differs from the dataset's objects";
  for (const std::string& name : h5::dataset_paths(objects)) {
    const std::vector<hsize_t> dims = h5::dims(objects, name);
    if (dims.empty() || dims[0] != names.size())
      return fmt::format("dataset 'objects/{}' has {} rows, objects/name has {}", name,
                         dims.empty() ? 0 : dims[0], names.size());
  }
  // Every byte of every dataset: fletcher32 checks each chunk.
  for (const std::string& name : h5::dataset_paths(root)) h5::read_through(root, name);
  return "";
}

struct ShardFile {
  std::int64_t index;
  std::string name;
};

std::vector<ShardFile> shard_files(const std::filesystem::path& dir,
                                   std::vector<std::string>* temporaries) {
  static const std::regex shard_name(R"(shard-(\d{5,})\.h5)");
  static const std::regex temp_name(R"(shard-\d{5,}\.h5\.tmp\..*)");
  std::vector<ShardFile> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, shard_name))
      files.push_back({std::stoll(match[1]), name});
    else if (temporaries && std::regex_match(name, temp_name))
      temporaries->push_back(name);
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
  e.config_yaml = plan.config_yaml;
  e.seed = plan.seed;
  e.shard_index = index;
  e.shard_count = plan.shard_count;
  e.first_grasp = index * plan.shard_size;
  e.grasp_count = std::min(plan.shard_size, plan.total_grasps - e.first_grasp);
  e.object_names = plan.object_names;
  return e;
}

std::string shard_problem(const std::filesystem::path& path, const ShardExpectation& expected) {
  try {
    return describe_problem(path, expected);
  } catch (const std::exception& e) {
    // Messages start with the file name; the caller names the file already.
    std::string message = e.what();
    const std::string prefix = path.string() + ": ";
    if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
    return message;
  }
}

VerifyReport verify_dataset(const std::filesystem::path& dir, bool repair) {
  const DatasetPlan plan = read_dataset_plan(dir);
  VerifyReport report;
  report.shard_count = plan.shard_count;
  std::vector<std::string> temporaries;
  std::map<std::int64_t, std::string> good_files;
  for (const ShardFile& file : shard_files(dir, &temporaries)) {
    std::string problem;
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
    std::vector<std::string> doomed = temporaries;
    for (const auto& [file, reason] : report.bad) doomed.push_back(file);
    for (const std::string& name : doomed) {
      std::error_code ec;
      std::filesystem::remove(dir / name, ec);
      if (ec) fail((dir / name).string(), "cannot remove: {}", ec.message());
      report.removed.push_back(name);
    }
  }
  try {
    write_verified_manifest(dir, report, plan);
  } catch (const Error& e) {
    report.manifest_problem = e.what();
  }
  return report;
}

MergeSummary merge_dataset(const std::filesystem::path& dir, const std::filesystem::path& out,
                           const MergeOptions& options) {
  if (std::filesystem::exists(out) && !options.force)
    fail(out.string(), "exists; refusing to overwrite it (use --force to replace it)");
  const VerifyReport report = verify_dataset(dir, false);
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
