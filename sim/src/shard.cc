#include "graspflow/sim/shard.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>
#include <variant>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/sim/labeler.h"
#include "graspflow/sim/provenance.h"

namespace graspflow::sim {
namespace {

using json = nlohmann::json;

// A column's accessors: the value of a record and, where it is not derived from others, how a
// read value is stored.
template <class T>
struct Field {
  T (*get)(const GraspRecord&);
  void (*set)(GraspRecord&, T);  // null: derived (label = outcome is held)
};
// numpy's name of a column's element type (a pose is stored as 4x4 float64).
template <class T>
constexpr const char* dtype_name() {
  if constexpr (std::is_same_v<T, double> || std::is_same_v<T, Pose>)
    return "float64";
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return "int64";
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return "int32";
  else
    return "int8";
}

struct Column {
  ShardColumn info;
  std::variant<Field<Pose>, Field<std::int32_t>, Field<std::int64_t>, Field<std::int8_t>,
               Field<double>>
      field;
  std::vector<hsize_t> dims(hsize_t n) const {
    std::vector<hsize_t> all = {n};
    all.insert(all.end(), info.row_dims.begin(), info.row_dims.end());
    return all;
  }
};

template <class T>
Column column(const char* name, const char* unit, const char* meaning, Field<T> field,
              int since_protocol = 1) {
  const bool pose = std::is_same_v<T, Pose>;
  return {
      {name, dtype_name<T>(), pose ? "(N,4,4)" : "(N,)",
       pose ? std::vector<hsize_t>{4, 4} : std::vector<hsize_t>{}, unit, meaning, since_protocol},
      field};
}

// The shard's per-grasp columns, in file order: the one declaration of the layout.
const std::vector<Column>& columns() {
  static const std::vector<Column> table = {
      column<Pose>("transforms", "m", "X_OG, the grasp frame G in the object frame O, row-major",
                   {[](const GraspRecord& r) { return r.X_OG; },
                    [](GraspRecord& r, Pose X) { r.X_OG = X; }}),
      column<std::int32_t>("object_index", "", "row of objects/*",
                           {[](const GraspRecord& r) { return r.object_index; },
                            [](GraspRecord& r, std::int32_t v) { r.object_index = v; }}),
      column<std::int64_t>("grasp_index", "", "candidate index within its object",
                           {[](const GraspRecord& r) { return r.grasp_index; },
                            [](GraspRecord& r, std::int64_t v) { r.grasp_index = v; }}),
      column<std::int8_t>(
          "source", "", "0 antipodal, 1 uniform, 2 given (attribute source_names)",
          {[](const GraspRecord& r) { return static_cast<std::int8_t>(r.source); },
           [](GraspRecord& r, std::int8_t v) { r.source = static_cast<CandidateSource>(v); }}),
      column<std::int8_t>(
          "label", "", "1 = held",
          {[](const GraspRecord& r) { return static_cast<std::int8_t>(r.result.held()); },
           nullptr}),
      column<std::int8_t>(
          "outcome", "",
          "0 held, 1 dropped, 2 collision, 3 empty, 4 sim_unstable (attribute outcome_names)",
          {[](const GraspRecord& r) { return static_cast<std::int8_t>(r.result.outcome); },
           [](GraspRecord& r, std::int8_t v) { r.result.outcome = static_cast<Outcome>(v); }}),
      column<double>("object_motion_during_closing_linear", "m",
                     "mesh origin's motion while the fingers close (ACRONYM's)",
                     {[](const GraspRecord& r) { return r.result.closing_linear_m; },
                      [](GraspRecord& r, double v) { r.result.closing_linear_m = v; }}),
      column<double>("object_motion_during_closing_angular", "rad",
                     "object rotation while the fingers close",
                     {[](const GraspRecord& r) { return r.result.closing_angular_rad; },
                      [](GraspRecord& r, double v) { r.result.closing_angular_rad = v; }}),
      column<double>("object_motion_during_shaking_linear", "m",
                     "mesh origin's motion in the hand while shaking (ACRONYM's)",
                     {[](const GraspRecord& r) { return r.result.shaking_linear_m; },
                      [](GraspRecord& r, double v) { r.result.shaking_linear_m = v; }}),
      column<double>("object_motion_during_shaking_angular", "rad",
                     "object rotation in the hand while shaking",
                     {[](const GraspRecord& r) { return r.result.shaking_angular_rad; },
                      [](GraspRecord& r, double v) { r.result.shaking_angular_rad = v; }}),
      column<double>("object_com_motion_during_closing", "m",
                     "centre of mass motion while the fingers close",
                     {[](const GraspRecord& r) { return r.result.closing_com_m; },
                      [](GraspRecord& r, double v) { r.result.closing_com_m = v; }},
                     2),
      column<double>("object_com_motion_during_shaking", "m",
                     "centre of mass motion in the hand while shaking",
                     {[](const GraspRecord& r) { return r.result.shaking_com_m; },
                      [](GraspRecord& r, double v) { r.result.shaking_com_m = v; }},
                     2),
      column<double>("final_width", "m", "finger opening at the end",
                     {[](const GraspRecord& r) { return r.result.final_width_m; },
                      [](GraspRecord& r, double v) { r.result.final_width_m = v; }}),
      column<double>("sim_time", "s", "simulated time of the trial",
                     {[](const GraspRecord& r) { return r.result.sim_time_s; },
                      [](GraspRecord& r, double v) { r.result.sim_time_s = v; }}),
      column<std::int32_t>(
          "replica_successes", "",
          "replicas held (config robust: perturbed copies of the grasp, replica 0 the nominal one)",
          {[](const GraspRecord& r) { return r.replica_successes; },
           [](GraspRecord& r, std::int32_t v) { r.replica_successes = v; }},
          2),
      column<std::int32_t>(
          "replica_trials", "",
          "replicas run (0: the nominal pose is in collision or empty; fewer than robust.replicas "
          "once the label was decided)",
          {[](const GraspRecord& r) { return r.replica_trials; },
           [](GraspRecord& r, std::int32_t v) { r.replica_trials = v; }},
          2),
  };
  return table;
}

}  // namespace

const std::vector<ShardColumn>& shard_columns() {
  static const std::vector<ShardColumn> infos = [] {
    std::vector<ShardColumn> out;
    for (const Column& column : columns()) out.push_back(column.info);
    return out;
  }();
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

namespace {

void write_column(const h5::Location& root, const Column& column,
                  const std::vector<GraspRecord>& records, const h5::WriteOptions& options) {
  std::visit(
      [&]<class T>(const Field<T>& field) {
        std::vector<T> values;
        values.reserve(records.size());
        for (const GraspRecord& r : records) values.push_back(field.get(r));
        if constexpr (std::is_same_v<T, Pose>)
          objects::write_grasp_poses(root, values, column.info.name);
        else
          h5::write<T>(root, column.info.name, values, {records.size()}, options);
      },
      column.field);
}

// Reads `column` into `records`; the first column (`sizes`) gives the row count, which the
// others must have.
void read_column(const h5::Location& root, const Column& column, bool sizes,
                 std::vector<GraspRecord>& records) {
  std::visit(
      [&]<class T>(const Field<T>& field) {
        if (!field.set) return;
        std::vector<T> values;
        if constexpr (std::is_same_v<T, Pose>)
          values = objects::read_grasp_poses(root, column.info.name);
        else
          values = h5::read<T>(root, column.info.name);
        if (sizes) records.resize(values.size());
        if (values.size() != records.size())
          fail(root.file, "dataset '{}' has {} rows, transforms has {}", column.info.name,
               values.size(), records.size());
        for (std::size_t i = 0; i < values.size(); ++i) field.set(records[i], values[i]);
      },
      column.field);
}

std::string names_of_outcomes() {
  std::string names;
  for (int i = 0; i < kOutcomeCount; ++i)
    names += (i ? "," : "") + std::string(outcome_name(static_cast<Outcome>(i)));
  return names;
}

}  // namespace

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
  for (const Column& column : columns()) {
    const std::string& name = column.info.name;
    if (column.info.since_protocol > e.label_protocol) continue;
    if (!h5::exists(root, name)) return damaged(fmt::format("missing dataset '{}'", name));
    const std::vector<hsize_t> dims = h5::dims(root, name);
    if (dims.empty() || dims[0] != n)
      return damaged(fmt::format("dataset '{}' has {} rows, expected {}", name,
                                 dims.empty() ? 0 : dims[0], n));
    if (dims != column.dims(n))
      return damaged(fmt::format("dataset '{}' is not {}", name, column.info.shape));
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
    for (const Column& column : columns()) write_column(root, column, records, options);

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
  h5::require_schema(root, kShardSchema);
  ShardContents contents;
  contents.label_protocol = read_label_protocol(root);
  contents.metadata.config_yaml = h5::attr_string(root, "config");
  contents.metadata.seed = static_cast<std::uint64_t>(h5::attr_int(root, "seed"));
  contents.metadata.shard_index = h5::attr_int(root, "shard_index");
  contents.metadata.shard_count = h5::attr_int(root, "shard_count");
  contents.metadata.first_grasp = h5::attr_int(root, "first_grasp");
  for (const Column& column : columns())
    if (column.info.since_protocol <= contents.label_protocol)
      read_column(root, column, &column == &columns().front(), contents.records);
  for (std::size_t i = 0; i < contents.records.size(); ++i) {
    const int outcome = static_cast<int>(contents.records[i].result.outcome);
    if (outcome < 0 || outcome >= kOutcomeCount)
      fail(path.string(), "dataset 'outcome' row {}: invalid value {}", i, outcome);
  }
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

}  // namespace graspflow::sim
