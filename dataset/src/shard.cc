#include "graspflow/dataset/shard.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/provenance.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::dataset {

using sim::GraspRecord;
using sim::LabelConfig;
namespace {

using json = nlohmann::json;

}  // namespace

const std::vector<ShardColumn>& shard_columns() {
  static const std::vector<ShardColumn> infos = grasp_fields_in(FieldGroup::kShard);
  return infos;
}

std::string shard_columns_json() {
  json listed = json::array();
  for (const ShardColumn& c : shard_columns())
    listed.push_back({{"name", c.name},
                      {"dtype", c.dtype},
                      {"shape", c.shape},
                      {"row_dims", c.row_dims},
                      {"unit", c.unit},
                      {"meaning", c.meaning}});
  return json{{"schema", kShardSchema.name},
              {"schema_version", kShardSchema.version},
              {"columns", listed}}
             .dump(2) +
         "\n";
}

std::string label_config_difference(const std::string& theirs, const std::string& ours) {
  try {
    return config_difference<LabelConfig>(theirs, "their config", ours, "this config");
  } catch (const std::exception& e) {
    return fmt::format("its config does not load in this graspflow ({})", e.what());
  }
}

namespace {

// Whether the open shard `root` belongs to another dataset (see foreign_shard()).
std::string foreign_reason(const h5::Location& root, const std::string& identity,
                           const std::string& config_yaml) {
  if (!h5::has_attr(root, "dataset_identity")) {
    // Older shards: their config says whose they are.
    if (!h5::has_attr(root, "config")) return "";
    const std::string config = h5::attr_string(root, "config");
    const std::string difference = label_config_difference(config, config_yaml);
    if (difference.empty()) return "";
    return "belongs to another dataset: made with a different config (" + difference + ")";
  }
  const std::string theirs = h5::attr_string(root, "dataset_identity");
  json parsed;
  try {
    parsed = json::parse(theirs);
  } catch (const json::exception&) {
    return "";  // damaged (the digests say so)
  }
  const std::string difference = dataset_difference(theirs, identity);
  if (difference.empty()) return "";
  // Another dataset's, or ours with its identity damaged: whole files are the former.
  if (!h5::has_content_digests(root) || !h5::digest_problem(root).empty()) return "";
  return "belongs to another dataset: " + difference;
}

ShardCheck inspect(const std::filesystem::path& path, const ShardExpectation& e) {
  auto damaged = [](std::string problem) {
    return ShardCheck{ShardState::kDamaged, std::move(problem)};
  };
  const h5::File file = h5::File::open_read(path);
  const h5::Location root = file.root();
  if (std::string problem = h5::schema_problem(root, kShardSchema); !problem.empty())
    return damaged(problem);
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
  if (std::string difference =
          label_config_difference(h5::attr_string(root, "config"), e.config_yaml);
      !difference.empty())
    return damaged(fmt::format("made with a different config than the dataset's ({})", difference));
  if (const int protocol = read_label_protocol(root); protocol != e.label_protocol)
    return damaged(fmt::format("attribute label_protocol is {}, the dataset's label protocol {}",
                               protocol, e.label_protocol));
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
  for (const ShardColumn& column : shard_columns()) {
    const std::string& name = column.name;
    if (column.since_protocol > e.label_protocol) continue;
    if (!h5::exists(root, name)) return damaged(fmt::format("missing dataset '{}'", name));
    const std::vector<hsize_t> dims = h5::dims(root, name);
    if (dims.empty() || dims[0] != n)
      return damaged(fmt::format("dataset '{}' has {} rows, expected {}", name,
                                 dims.empty() ? 0 : dims[0], n));
    if (dims != column.dims(n))
      return damaged(fmt::format("dataset '{}' is not {}", name, column.shape));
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

}  // namespace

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
    write_grasp_fields(root, FieldGroup::kShard, records, options);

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
    using objects::ObjectModel;
    strings("name", [](const ObjectModel& o) { return o.name; });
    strings("category", [](const ObjectModel& o) { return o.category; });
    strings("split", [](const ObjectModel& o) { return o.split; });
    strings("geometry_hash", [](const ObjectModel& o) { return o.geometry_hash(); });
    std::vector<std::uint64_t> seeds;
    for (const auto& o : objects) seeds.push_back(o.instance_seed);
    h5::write<std::uint64_t>(table, "instance_seed", seeds, {objects.size()});
    numbers("scale", [](const ObjectModel& o) { return o.scale; });
    numbers("mass", [](const ObjectModel& o) { return o.mass.mass_kg; });
    numbers("friction", [](const ObjectModel& o) { return o.friction; });
    numbers("density", [](const ObjectModel& o) { return o.density_kg_m3; });

    h5::stamp_schema(root, kShardSchema);
    write_label_protocol(root);
    h5::set_attr(root, "config", metadata.config_yaml);
    h5::set_attr(root, "seed", static_cast<std::int64_t>(metadata.seed));
    h5::set_attr(root, "shard_index", metadata.shard_index);
    h5::set_attr(root, "shard_count", metadata.shard_count);
    h5::set_attr(root, "first_grasp", metadata.first_grasp);
    h5::set_attr(root, "grasp_count", static_cast<std::int64_t>(n));
    write_value_names(root, FieldGroup::kShard);  // source_names, outcome_names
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
  h5::require_schema(root, kShardSchema);
  ShardContents contents;
  contents.label_protocol = read_label_protocol(root);
  contents.metadata.config_yaml = h5::attr_string(root, "config");
  contents.metadata.seed = static_cast<std::uint64_t>(h5::attr_int(root, "seed"));
  contents.metadata.shard_index = h5::attr_int(root, "shard_index");
  contents.metadata.shard_count = h5::attr_int(root, "shard_count");
  contents.metadata.first_grasp = h5::attr_int(root, "first_grasp");
  contents.records = read_shard_fields(root, contents.label_protocol);
  contents.object_names = h5::read_strings(h5::group(root, "objects"), "name");
  return contents;
}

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
  std::sort(files.begin(), files.end(), [](const ShardFile& a, const ShardFile& b) {
    return std::tie(a.index, a.name) < std::tie(b.index, b.name);
  });
  return files;
}

std::vector<std::filesystem::path> list_shards(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) fail(dir.string(), "is not a folder of shards");
  std::vector<std::filesystem::path> shards;
  for (const ShardFile& file : shard_files(dir)) shards.push_back(dir / file.name);
  if (shards.empty()) fail(dir.string(), "holds no shards (shard-NNNNN.h5)");
  return shards;
}

DatasetPlan make_dataset_plan(const std::string& config_yaml, std::uint64_t seed,
                              std::int64_t shard_size, std::int64_t total_grasps,
                              const std::vector<objects::ObjectModel>& objects) {
  DatasetPlan plan;
  plan.config_yaml = config_yaml;
  plan.seed = seed;
  plan.shard_size = shard_size;
  plan.total_grasps = total_grasps;
  plan.shard_count = (total_grasps + shard_size - 1) / shard_size;
  json listed = json::array();
  for (const auto& object : objects) {
    listed.push_back({{"name", object.name}, {"geometry_hash", object.geometry_hash()}});
    plan.object_names.push_back(object.name);
  }
  const json identity = {{"schema", kShardSchema.name},
                         {"schema_version", kShardSchema.version},
                         {"label_protocol", plan.label_protocol},
                         {"config", config_yaml},
                         {"total_grasps", total_grasps},
                         {"shard_count", plan.shard_count},
                         {"objects", listed}};
  plan.identity = identity.dump(2);
  return plan;
}

DatasetPlan read_dataset_plan(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "dataset.json";
  if (!std::filesystem::is_directory(dir)) fail(dir.string(), "no such folder");
  if (!std::filesystem::exists(file))
    fail(dir.string(), "holds no dataset.json: not a graspflow dataset folder");
  const std::string where = file.string();
  json j;
  try {
    j = json::parse(read_text_file(file));
  } catch (const json::exception& e) {
    fail(where, "not a graspflow dataset description: {}", e.what());
  }
  static const std::set<std::string> keys = {"schema",       "schema_version", "config",
                                             "total_grasps", "shard_count",    "objects"};
  // Optional: a folder labeled before the protocol was recorded has none (protocol 1).
  static const std::set<std::string> optional_keys = {"label_protocol"};
  if (!j.is_object()) fail(where, "not a graspflow dataset description: not a JSON object");
  for (const auto& [key, value] : j.items())
    if (!keys.count(key) && !optional_keys.count(key)) fail(where, "unknown field '{}'", key);
  for (const std::string& key : keys)
    if (!j.contains(key)) fail(where, "field '{}' is missing", key);
  DatasetPlan plan;
  LabelConfig config;
  try {
    if (j["schema"] != kShardSchema.name || j["schema_version"] != kShardSchema.version)
      fail(where, "field 'schema': {} version {} is not the supported {} version {}",
           j["schema"].dump(), j["schema_version"].dump(), kShardSchema.name, kShardSchema.version);
    plan.label_protocol = kLabelProtocolUnrecorded;
    if (j.contains("label_protocol")) {
      const json& protocol = j["label_protocol"];
      if (!protocol.is_number_integer() || protocol.get<std::int64_t>() < 1 ||
          protocol.get<std::int64_t>() > std::numeric_limits<int>::max())
        fail(where, "field 'label_protocol': {} is not a label protocol (a positive integer)",
             protocol.dump());
      plan.label_protocol = protocol.get<int>();
    }
    plan.config_yaml = j["config"].get<std::string>();
    plan.total_grasps = j["total_grasps"].get<std::int64_t>();
    plan.shard_count = j["shard_count"].get<std::int64_t>();
    for (const auto& o : j["objects"]) plan.object_names.push_back(o.at("name"));
  } catch (const json::exception& e) {
    fail(where, "not a graspflow dataset description: {}", e.what());
  }
  load_config_text(plan.config_yaml, where + " (field 'config')", config);
  plan.seed = config.seed;
  plan.shard_size = config.shards.shard_size;
  if (plan.total_grasps < 0 ||
      plan.shard_count != (plan.total_grasps + plan.shard_size - 1) / plan.shard_size)
    fail(where, "inconsistent shard plan: {} grasps in {} shards of {}", plan.total_grasps,
         plan.shard_count, plan.shard_size);
  plan.identity = j.dump(2);
  return plan;
}

ShardExpectation expected_shard(const DatasetPlan& plan, std::int64_t index) {
  ShardExpectation e;
  e.identity = plan.identity;
  e.config_yaml = plan.config_yaml;
  e.label_protocol = plan.label_protocol;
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
    if (!h5::has_schema(root, kShardSchema)) return "";
    return foreign_reason(root, identity, config_yaml);
  } catch (const std::exception&) {
    return "";  // too damaged to say whose it is
  }
}

std::string dataset_difference(const std::string& identity, const std::string& ours) {
  try {
    json a = json::parse(identity), b = json::parse(ours);
    if (a.value("label_protocol", kLabelProtocolUnrecorded) !=
        b.value("label_protocol", kLabelProtocolUnrecorded))
      return fmt::format("labeled under label protocol {}, not {}",
                         a.value("label_protocol", kLabelProtocolUnrecorded),
                         b.value("label_protocol", kLabelProtocolUnrecorded));
    if (a.value("schema", "") != b.value("schema", "") ||
        a.value("schema_version", -1) != b.value("schema_version", -1))
      return fmt::format("another schema ({} version {}, not {} version {})", a.value("schema", ""),
                         a.value("schema_version", -1), b.value("schema", ""),
                         b.value("schema_version", -1));
    // The same config when its non-default values are (read under today's defaults).
    if (std::string difference =
            label_config_difference(a.value("config", ""), b.value("config", ""));
        !difference.empty())
      return "made with a different config (" + difference + ")";
    if (a.value("total_grasps", -1) != b.value("total_grasps", -1) ||
        a.value("shard_count", -1) != b.value("shard_count", -1))
      return fmt::format("a different shard plan ({} grasps in {} shards, not {} in {})",
                         a.value("total_grasps", -1), a.value("shard_count", -1),
                         b.value("total_grasps", -1), b.value("shard_count", -1));
    if (a.value("objects", json()) != b.value("objects", json()))
      return "different objects (names or geometry)";
    for (json* j : {&a, &b}) {
      j->erase("config");
      j->erase("label_protocol");
    }
    return a == b ? "" : "a different description";
  } catch (const json::exception& e) {
    return fmt::format("unreadable description ({})", e.what());
  }
}

}  // namespace graspflow::dataset
