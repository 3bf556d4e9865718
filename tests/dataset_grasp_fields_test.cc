// The per-grasp field table (dataset/grasp_fields.h) against the files the writers make, and the
// enum name tables (core/enum_names.h): a writer whose names, types or shapes drift from the
// table, a field written by hand beside it, or a name list spelled apart from its enum fails
// here.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "graspflow/core/enum_names.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/acronym_relabel.h"
#include "graspflow/dataset/grasp_fields.h"
#include "graspflow/dataset/shard.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/refine/refine.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/shake_test.h"
#include "test_support.h"

namespace graspflow::dataset {
namespace {

using namespace graspflow::sim;  // the records and the physics that the files hold

namespace fs = std::filesystem;
using testing::TempDir;

// What a file stores under a name: numpy's name of the element type ("str" for a string) and
// the dims (empty for a scalar).
struct Stored {
  std::string dtype;
  std::vector<hsize_t> dims;
  bool operator==(const Stored&) const = default;
};
std::ostream& operator<<(std::ostream& os, const Stored& s) {
  os << s.dtype << " (";
  for (std::size_t i = 0; i < s.dims.size(); ++i) os << (i ? "," : "") << s.dims[i];
  return os << ")";
}

std::string numpy_type(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_FLOAT:
      return fmt::format("float{}", 8 * H5Tget_size(type));
    case H5T_INTEGER:
      return fmt::format("{}int{}", H5Tget_sign(type) == H5T_SGN_NONE ? "u" : "",
                         8 * H5Tget_size(type));
    case H5T_STRING:
      return "str";
    default:
      return "other";
  }
}

std::vector<hsize_t> extent(hid_t space) {
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

Stored dataset_stored(const h5::Location& loc, const std::string& name) {
  const hid_t d = H5Dopen2(loc.id, name.c_str(), H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t type = H5Dget_type(d), space = H5Dget_space(d);
  Stored s{numpy_type(type), extent(space)};
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(d);
  return s;
}

Stored attribute_stored(const h5::Location& loc, const std::string& name) {
  const hid_t a = H5Aopen(loc.id, name.c_str(), H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  const hid_t type = H5Aget_type(a), space = H5Aget_space(a);
  Stored s{numpy_type(type), extent(space)};
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return s;
}

std::set<std::string> attribute_names(const h5::Location& loc) {
  std::set<std::string> names;
  hsize_t index = 0;
  H5Aiterate2(
      loc.id, H5_INDEX_NAME, H5_ITER_INC, &index,
      [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
        static_cast<std::set<std::string>*>(out)->insert(name);
        return 0;
      },
      &names);
  return names;
}

// Every dataset under `loc` (paths relative to it), but those under `skip`/.
std::map<std::string, Stored> datasets(const h5::Location& loc, const std::string& skip = "") {
  std::map<std::string, Stored> out;
  for (const std::string& path : h5::dataset_paths(loc))
    if (skip.empty() || !path.starts_with(skip + "/")) out[path] = dataset_stored(loc, path);
  return out;
}

// What the table says `group` holds for n rows, each under `prefix`.
std::map<std::string, Stored> expected(FieldGroup group, hsize_t n,
                                       const std::string& prefix = "") {
  std::map<std::string, Stored> out;
  for (const GraspField& f : grasp_fields_in(group))
    for (const FieldPlace& p : f.places_in(group)) out[prefix + p.name] = {p.dtype, f.dims(n)};
  return out;
}

// The value names a coded field's names attribute must hold.
void expect_names_attributes(const h5::Location& loc, FieldGroup group, const std::string& what) {
  for (const GraspField& f : grasp_fields_in(group)) {
    if (f.names_attribute.empty()) continue;
    EXPECT_EQ(h5::attr_string(loc, f.names_attribute), f.value_names_joined())
        << what << " @" << f.names_attribute;
  }
}

// The field table's own rules, without files.
TEST(GraspFields, TableIsTheShardsColumnsAndNamesItsCodes) {
  std::vector<std::string> shard_names, column_names;
  for (const GraspField& f : grasp_fields_in(FieldGroup::kShard)) shard_names.push_back(f.name);
  for (const ShardColumn& c : shard_columns()) column_names.push_back(c.name);
  EXPECT_EQ(column_names, shard_names);
  EXPECT_EQ(column_names.front(), "transforms");  // read_shard sizes the records by it
  // ACRONYM's names for graspflow's fields are the table's mapping, not the writers'.
  EXPECT_EQ(grasp_field("label").name_in(FieldGroup::kAcronymQualities), "object_in_gripper");
  EXPECT_EQ(grasp_field("transforms").name_in(FieldGroup::kTrace), "X_OG");
  EXPECT_FALSE(grasp_field("success_fraction").in(FieldGroup::kShard));
  EXPECT_THROW_MESSAGE(grasp_field("no_such_field"), "no_such_field");
  EXPECT_THROW_MESSAGE(grasp_field("sim_time").name_in(FieldGroup::kTrace), "sim_time", "trace");

  const GraspField& outcome = grasp_field("outcome");
  EXPECT_EQ(outcome.value_names_joined(), kOutcomeNames.joined());
  EXPECT_EQ(outcome.names_attribute, "outcome_names");
  EXPECT_EQ(outcome.meaning,
            "0 held, 1 dropped, 2 collision, 3 empty, 4 sim_unstable (attribute outcome_names)");
  const GraspField& source = grasp_field("source");
  EXPECT_EQ(source.value_names_joined(), "antipodal,uniform,given");
  EXPECT_EQ(source.meaning, "0 antipodal, 1 uniform, 2 given (attribute source_names)");
  for (const GraspField& f : grasp_fields()) {
    EXPECT_FALSE(f.places.empty()) << f.name << " is stored nowhere";
    EXPECT_EQ(f.dims(3).size(), 1 + f.row_dims.size()) << f.name;
  }
}

// A shard round trip keeps every settable column; a code outside its enum's names is refused
// naming the dataset and row.
TEST(GraspFields, ShardRoundTripAndCodeOutsideTheNames) {
  TempDir tmp;
  std::vector<GraspRecord> records(3);
  for (std::size_t i = 0; i < records.size(); ++i) {
    GraspRecord& r = records[i];
    r.X_OG = Pose::Identity();
    r.X_OG.translation() = Vec3(0.01 * static_cast<double>(i), 0, 0);
    r.object_index = 0;
    r.grasp_index = static_cast<std::int64_t>(10 + i);
    r.source = static_cast<CandidateSource>(i);
    r.result.outcome = static_cast<Outcome>(i + 1);
    r.result.closing_linear_m = 0.001 * static_cast<double>(i);
    r.result.final_width_m = 0.02;
    r.replica_successes = static_cast<std::int32_t>(i);
    r.replica_trials = 3;
  }
  objects::ObjectModel object;
  object.name = "thing";
  const fs::path path = tmp / "shard.h5";
  write_shard(path, records, {object}, {}, 0);
  {
    const h5::File file = h5::File::open_read(path);
    EXPECT_EQ(datasets(file.root(), "objects"), expected(FieldGroup::kShard, records.size()));
    expect_names_attributes(file.root(), FieldGroup::kShard, "shard");
    EXPECT_EQ(h5::attr_string(file.root(), "source_names"), kCandidateSourceNames.joined());
    EXPECT_EQ(h5::attr_string(file.root(), "outcome_names"), kOutcomeNames.joined());
  }
  const ShardContents back = read_shard(path);
  ASSERT_EQ(back.records.size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_TRUE(back.records[i].X_OG.isApprox(records[i].X_OG)) << i;
    EXPECT_EQ(back.records[i].grasp_index, records[i].grasp_index);
    EXPECT_EQ(back.records[i].source, records[i].source);
    EXPECT_EQ(back.records[i].result.outcome, records[i].result.outcome);
    EXPECT_EQ(back.records[i].result.closing_linear_m, records[i].result.closing_linear_m);
    EXPECT_EQ(back.records[i].replica_successes, records[i].replica_successes);
  }

  records[1].source = static_cast<CandidateSource>(7);
  write_shard(path, records, {object}, {}, 0);
  EXPECT_THROW_MESSAGE(read_shard(path), path.string(), "dataset 'source' row 1",
                       "invalid value 7");
}

// Every writer stores exactly the table's fields of its format, with the table's names, dtypes
// and shapes: shards and their merge, the ACRONYM export, the relabel output's quality groups
// and the trial trace.
TEST(GraspFields, EveryWriterStoresExactlyTheTablesFields) {
  TempDir tmp;
  std::ofstream(tmp / "objects.yaml") << "seed: 3\ninstances_per_category: 1\n"
                                         "unseen_per_category: 0\ncategories: [box, cylinder]\n";
  const std::string objects = (tmp / "objects").string();
  std::string err;
  const std::string shards_dir = (tmp / "shards").string();
  const std::string box_export = (tmp / "acronym" / "box_000.h5").string();
  fs::create_directories(tmp / "relabel_in");
  for (const std::string& args : {
           fmt::format("objects --config {} --out {}", (tmp / "objects.yaml").string(), objects),
           fmt::format("label --objects {} -n 6 --shard-size 8 --shards {} -j 2 -q", objects,
                       shards_dir),
           fmt::format("merge --shards {} --out {} --copy", shards_dir,
                       (tmp / "merged.h5").string()),
           fmt::format("export --acronym --shards {} --objects {} --out {}", shards_dir, objects,
                       (tmp / "acronym").string()),
           fmt::format("label --objects {} --object box_000 --poses {} --trace 0 --trace-dir {} "
                       "--out {} -q",
                       objects, box_export, (tmp / "traces").string(),
                       (tmp / "pose_labels.h5").string()),
           fmt::format("label --acronym {} --meshes / --out {} -j 2 -q",
                       (tmp / "relabel_in").string(), (tmp / "relabeled").string()),
       }) {
    // The relabel's input: the export of box_000, once it exists.
    if (args.starts_with("label --acronym"))
      fs::copy_file(box_export, tmp / "relabel_in" / "box_000.h5");
    ASSERT_EQ(testing::run_graspflow(args, &err), 0) << args << "\n" << err;
  }

  std::vector<fs::path> shards = list_shards(tmp / "shards");
  shards.push_back(tmp / "merged.h5");
  shards.push_back(tmp / "pose_labels.h5");
  for (const fs::path& path : shards) {
    const h5::File file = h5::File::open_read(path);
    const auto n = static_cast<hsize_t>(h5::attr_int(file.root(), "grasp_count"));
    ASSERT_GT(n, 0u) << path;
    EXPECT_EQ(datasets(file.root(), "objects"), expected(FieldGroup::kShard, n)) << path;
    expect_names_attributes(file.root(), FieldGroup::kShard, path.string());
  }

  int exported = 0;
  for (const auto& entry : fs::directory_iterator(tmp / "acronym")) {
    const h5::File file = h5::File::open_read(entry.path());
    const h5::Location grasps = h5::group(file.root(), "grasps");
    const hsize_t n = h5::dims(grasps, "transforms").at(0);
    auto want = expected(FieldGroup::kAcronymGrasps, n);
    want.merge(expected(FieldGroup::kAcronymQualities, n, "qualities/flex/"));
    EXPECT_EQ(datasets(grasps), want) << entry.path();
    ++exported;
  }
  EXPECT_EQ(exported, 2);

  {
    const h5::File file = h5::File::open_read(tmp / "relabeled" / "box_000.h5");
    const hsize_t n = h5::dims(file.root(), "grasps/transforms").at(0);
    const h5::Location q = h5::group(file.root(), "grasps/qualities/mujoco");
    EXPECT_EQ(datasets(q), expected(FieldGroup::kAcronymQualities, n));
    // The input's flex group is kept as it was: the same fields.
    EXPECT_EQ(datasets(h5::group(file.root(), "grasps/qualities/flex")),
              expected(FieldGroup::kAcronymQualities, n));
    const h5::Location own = h5::group(file.root(), "graspflow/qualities/mujoco");
    EXPECT_EQ(datasets(own), expected(FieldGroup::kRelabelOwn, n));
    expect_names_attributes(own, FieldGroup::kRelabelOwn, "relabel own group");
    expect_names_attributes(q, FieldGroup::kRelabelOwn, "relabel quality group");
  }

  {
    const h5::File file = h5::File::open_read(tmp / "traces" / "trace-0.h5");
    const h5::Location root = file.root();
    const std::set<std::string> attrs = attribute_names(root);
    std::set<std::string> trace_names, other_names;
    for (const GraspField& f : grasp_fields())
      for (const FieldPlace& p : f.places) {
        if (p.group != FieldGroup::kTrace) {
          other_names.insert(p.name);
          continue;
        }
        trace_names.insert(p.name);
        ASSERT_TRUE(attrs.count(p.name)) << "trace lacks attribute " << p.name;
        EXPECT_EQ(attribute_stored(root, p.name),
                  (Stored{p.dtype, p.dtype == "str" ? std::vector<hsize_t>{} : f.row_dims}))
            << p.name;
      }
    // Nothing of another format's fields is written into a trace by hand.
    for (const std::string& name : attrs)
      EXPECT_FALSE(other_names.count(name) && !trace_names.count(name))
          << "trace attribute " << name << " is a field the table does not place in traces";
    EXPECT_EQ(h5::attr_string(root, "outcome"),
              outcome_name(static_cast<Outcome>(h5::attr_int(root, "outcome_code"))));
    EXPECT_EQ(h5::attr_string(root, "phase_names"), kTrialPhaseNames.joined());
  }
}

// Each enum's table: name and parse are inverse over the table, a value outside it is
// "unknown" (the one sentinel), which parses to nothing, and the joined list is the names in
// order.
template <class E, std::size_t N>
void expect_round_trip(const EnumNames<E, N>& table, const char* (*name_of)(E),
                       const std::string& what) {
  std::vector<std::string> names;
  for (const auto& [value, name] : table.entries()) {
    EXPECT_STREQ(name_of(value), name) << what;
    ASSERT_TRUE(table.parse(name).has_value()) << what << " " << name;
    EXPECT_EQ(*table.parse(name), value) << what << " " << name;
    EXPECT_STRNE(name, kUnknownName) << what;
    names.push_back(name);
  }
  std::string joined;
  for (const std::string& n : names) joined += (joined.empty() ? "" : ",") + n;
  EXPECT_EQ(table.joined(), joined) << what;
  const E outside = static_cast<E>(N + 3);
  EXPECT_STREQ(name_of(outside), kUnknownName) << what;
  EXPECT_FALSE(table.parse(kUnknownName).has_value()) << what;
  EXPECT_FALSE(table.parse("").has_value()) << what;
  EXPECT_TRUE(table.unique()) << what;
}

TEST(EnumNames, EveryTableRoundTripsAndNamesAnOutsideValueUnknown) {
  EXPECT_STREQ(kUnknownName, "unknown");
  expect_round_trip(kOutcomeNames, &outcome_name, "Outcome");
  expect_round_trip(kCandidateSourceNames, &candidate_source_name, "CandidateSource");
  expect_round_trip(kTrialPhaseNames, &trial_phase_name, "TrialPhase");
  expect_round_trip(kRelabelStatusNames, &relabel_status_name, "RelabelStatus");
  expect_round_trip(objects::kMeshFailureNames, &objects::mesh_failure_name, "MeshFailure");
  // The coded columns' tables are their codes.
  EXPECT_TRUE(kOutcomeNames.dense());
  EXPECT_TRUE(kCandidateSourceNames.dense());
  EXPECT_TRUE(kTrialPhaseNames.dense());
  EXPECT_EQ(kOutcomeCount, 5);
  EXPECT_EQ(kOutcomeNames.joined(), "held,dropped,collision,empty,sim_unstable");
  EXPECT_EQ(kCandidateSourceNames.joined(), "antipodal,uniform,given");
  EXPECT_EQ(kTrialPhaseNames.joined(), "closing,settling,motion");

  // refine's methods: the same table behind parse_method and method_name.
  for (const char* name : {"kl", "logd", "js", "mh", "gradient"})
    EXPECT_EQ(refine::method_name(refine::parse_method(name)), name);
  EXPECT_EQ(refine::method_name(static_cast<refine::Method>(99)), kUnknownName);
  EXPECT_THROW_MESSAGE(refine::parse_method("unknown"), "method", "'unknown'",
                       "kl, logd, js, mh, gradient");
}

TEST(EnumNames, TellsTablesThatAreNotCodesOrRepeatANameOrValue) {
  enum class Sparse { kA = 1, kB = 5 };
  constexpr auto sparse = enum_names<Sparse>({{Sparse::kA, "a"}, {Sparse::kB, "b"}});
  static_assert(!sparse.dense() && sparse.unique());
  EXPECT_EQ(sparse.name(static_cast<Sparse>(0)), std::string(kUnknownName));
  EXPECT_EQ(sparse.joined(", "), "a, b");
  enum class Twice { kA, kB };
  constexpr auto same_name = enum_names<Twice>({{Twice::kA, "a"}, {Twice::kB, "a"}});
  constexpr auto same_value = enum_names<Twice>({{Twice::kA, "a"}, {Twice::kA, "b"}});
  static_assert(!same_name.unique() && !same_value.unique());
  EXPECT_FALSE(same_name.unique());
  EXPECT_FALSE(same_value.unique());
}

}  // namespace
}  // namespace graspflow::dataset
