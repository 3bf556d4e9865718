// The shard: graspflow's file of labeled grasps, and the plan of a dataset folder of them
// (dataset.h labels into a folder, shard_tools.h verifies and merges one).
//
// A shard is a flat table of N grasps: the per-grasp columns of shard_columns() (declared once,
// in grasp_fields.cc: writing, reading, verify, merge, `graspflow schema` for the table in
// docs/output-formats.md and the Python checkers all take them from there), then
//   objects/{name,category,split,geometry_hash} str, objects/{instance_seed} u64,
//   objects/{scale,mass,friction,density} f64
// and root attributes schema, schema_version (kShardSchema), label_protocol
// (kLabelProtocolVersion; absent from shards of protocol 1), config (YAML), seed, shard_index,
// shard_count, first_grasp, grasp_count, outcome_names, source_names, versions,
// dataset_identity (in a dataset folder's shards) and content_digests (written last: h5.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/grasp_fields.h"
#include "graspflow/dataset/provenance.h"
#include "graspflow/objects/object.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/shake_test.h"

namespace graspflow::dataset {

inline constexpr h5::Schema kShardSchema{"graspflow.shard", 1, "shard"};

// A per-grasp column of a shard: an HDF5 dataset of N rows, one of the per-grasp fields
// (grasp_fields.h, where the table that also drives the ACRONYM export, the relabel output and
// the trace is declared).
using ShardColumn = GraspField;
// The columns in file order.
const std::vector<ShardColumn>& shard_columns();
// {"schema", "schema_version", "columns": [{name, dtype, shape, row_dims, unit, meaning}]}: what
// `graspflow schema shard --format json` prints and the Python checkers read.
std::string shard_columns_json();

struct ShardMetadata {
  std::string config_yaml;
  std::uint64_t seed = 0;
  std::int64_t shard_index = 0, shard_count = 1, first_grasp = 0;
};

// Writes records as one shard, atomically, stamped with kLabelProtocolVersion (attribute
// label_protocol); `dataset_identity` (a dataset folder's dataset.json text, attribute
// dataset_identity) is left out when empty (a shard not in a dataset folder).
void write_shard(const std::filesystem::path& path, const std::vector<sim::GraspRecord>& records,
                 const std::vector<objects::ObjectModel>& objects, const ShardMetadata& metadata,
                 int deflate_level, const std::string& dataset_identity = "");

struct ShardContents {
  ShardMetadata metadata;
  int label_protocol = kLabelProtocolUnrecorded;  // attribute label_protocol (absent: 1)
  std::vector<sim::GraspRecord> records;
  std::vector<std::string> object_names;
};
// Reads a shard back (checks the schema and the shapes; errors name the file and dataset).
ShardContents read_shard(const std::filesystem::path& path);

std::filesystem::path shard_path(const std::filesystem::path& dir, std::int64_t index);

struct ShardFile {
  std::int64_t index;
  std::string name;
};
// The shard files of `dir` (shard-NNNNN.h5) sorted by index and, if `temporaries` is given, its
// temporary shard files (in-flight or left by a crash: shard-NNNNN.h5.tmp.*).
std::vector<ShardFile> shard_files(const std::filesystem::path& dir,
                                   std::vector<ShardFile>* temporaries = nullptr);
// The shard files of a dataset folder as paths, sorted; fails if it is not a folder or holds
// none.
std::vector<std::filesystem::path> list_shards(const std::filesystem::path& dir);

// What DIR/dataset.json says: the dataset's config, seed, objects and shard plan.
struct DatasetPlan {
  std::string identity;  // dataset.json's text (as the shards' dataset_identity attribute)
  std::string config_yaml;
  // What its labels mean (shake_test.h): kLabelProtocolVersion for a plan made now, the field
  // label_protocol of a dataset.json read (kLabelProtocolUnrecorded without one).
  int label_protocol = sim::kLabelProtocolVersion;
  std::uint64_t seed = 0;
  std::int64_t total_grasps = 0, shard_count = 0, shard_size = 0;
  std::vector<std::string> object_names;
};
// The plan of a dataset of `config` over `objects` (its identity is dataset.json's text).
DatasetPlan make_dataset_plan(const std::string& config_yaml, std::uint64_t seed,
                              std::int64_t shard_size, std::int64_t total_grasps,
                              const std::vector<objects::ObjectModel>& objects);
// Reads DIR/dataset.json strictly (its keys, its schema, its config as a label config, the
// shard plan's consistency); fails naming the file and the field. label_protocol is the one
// optional key (an older folder: protocol 1), so verify and merge read folders of any protocol.
DatasetPlan read_dataset_plan(const std::filesystem::path& dir);

// What shard `index` of a dataset must hold.
struct ShardExpectation {
  std::string identity, config_yaml;
  int label_protocol = sim::kLabelProtocolVersion;  // its attribute label_protocol (absent: 1)
  std::uint64_t seed = 0;
  std::int64_t shard_index = 0, shard_count = 1, first_grasp = 0, grasp_count = 0;
  std::vector<std::string> object_names;  // empty: not checked
};
ShardExpectation expected_shard(const DatasetPlan& plan, std::int64_t index);

// Whether shard `path` is good, damaged (unreadable, checksum or digest mismatch, wrong shape,
// plan or index: relabel it) or a whole shard of another dataset (its dataset_identity, or for
// older shards its config, differs and nothing in it is damaged: never overwrite it).
enum class ShardState { kGood, kDamaged, kForeign };
struct ShardCheck {
  ShardState state = ShardState::kGood;
  std::string problem;  // one line; empty when good
};
// Reads every dataset.
ShardCheck check_shard(const std::filesystem::path& path, const ShardExpectation& expected);
// check_shard(...).problem.
std::string shard_problem(const std::filesystem::path& path, const ShardExpectation& expected);
// How two dataset identities (dataset.json texts) differ: "labeled under label protocol 1, not
// 2", "made with a different config (seed: 7 vs 8)", "a different shard plan (...)", "different
// objects"; "" when they are the same dataset. A dataset is its label protocol, schema, shard
// plan, objects and its config's non-default values: configs are compared as read under today's
// defaults (label_config_difference), so a folder written before a field was added (with a
// default that keeps the old behaviour) or retired is still the same dataset.
std::string dataset_difference(const std::string& identity, const std::string& ours);
// The first field in which two stored label configs differ once read over today's defaults, as
// "shake.friction: 1 vs 1.2"; "" when they are the same config; a config that does not load
// here (a newer release's field) is a difference, never an error.
std::string label_config_difference(const std::string& theirs, const std::string& ours);
// If `path` is a whole shard of a dataset other than the one whose dataset.json text is
// `identity` (config: `config_yaml`), why ("belongs to another dataset: ..."); else "" (ours,
// or too damaged to tell). Reads the file in full only when the identities differ.
std::string foreign_shard(const std::filesystem::path& path, const std::string& identity,
                          const std::string& config_yaml);

}  // namespace graspflow::dataset
