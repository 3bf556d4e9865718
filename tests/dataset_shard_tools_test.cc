// verify and merge over small labeled datasets: a truncated shard and a flipped byte are named
// and relabeled by resume; foreign, misplaced and missing shards are reported; merge refuses
// mismatched configs, incomplete folders and an existing output; virtual and copied merges read
// back as the concatenated shards (in C++ and in h5py, from another folder).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/job_lock.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/dataset/shard_tools.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/sim/labeler.h"
#include "test_support.h"

namespace graspflow::dataset {
namespace {

using namespace graspflow::sim;  // the records and the physics that the files hold

namespace fs = std::filesystem;
using graspflow::testing::error_of;
using graspflow::testing::read_bytes;
using graspflow::testing::TempDir;

std::vector<objects::ObjectModel> small_objects() {
  objects::ObjectSetConfig config;
  config.instances_per_category = 1;
  config.unseen_per_category = 0;
  config.categories = {"box", "cylinder"};
  return objects::generate_object_set(config);
}

LabelConfig small_config(std::uint64_t seed) {
  LabelConfig config;
  config.seed = seed;
  config.grasps_per_object = 16;
  config.shards.shard_size = 8;  // 4 shards
  return config;
}

LabelRunSummary label(const fs::path& dir, std::uint64_t seed, int task = 0, int tasks = 1) {
  Labeler labeler(small_objects(), small_config(seed));
  return label_dataset(labeler, {dir, task, tasks, false});
}

std::string host_name() {
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);
  return host;
}

class ShardToolsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_dir_ = std::make_unique<TempDir>();
    root_ = root_dir_->path();
    label(root_ / "a", 1);
    label(root_ / "b", 2);
  }
  static void TearDownTestSuite() { root_dir_.reset(); }

  void SetUp() override { fs::copy(root_ / "a", dir_ / "a"); }

  fs::path shard(int index) const { return shard_path(dir_ / "a", index); }
  // The bytes of shard `index` of the reference dataset.
  static std::string reference(int index) { return read_bytes(shard_path(root_ / "a", index)); }

  static inline std::unique_ptr<TempDir> root_dir_;
  static inline fs::path root_;  // two labeled datasets, a (seed 1) and b (seed 2)
  TempDir dir_;                  // this test's copy of a
};

std::string bad_reason(const VerifyReport& report, const std::string& file) {
  for (const auto& [name, reason] : report.bad)
    if (name == file) return reason;
  return "";
}

TEST_F(ShardToolsTest, CompleteDatasetVerifies) {
  const VerifyReport report = verify_dataset(dir_ / "a", false);
  EXPECT_TRUE(report.complete());
  EXPECT_EQ(report.good, (std::vector<std::int64_t>{0, 1, 2, 3}));
  EXPECT_EQ(report.grasps, 32);
  const std::string manifest = read_bytes(dir_ / "a" / "manifest.json");
  EXPECT_CONTAINS(manifest, "\"verified\": true");
  EXPECT_CONTAINS(manifest, "shard-00003.h5");
}

TEST_F(ShardToolsTest, TruncatedShardIsNamedAndRelabeledByResume) {
  fs::resize_file(shard(1), fs::file_size(shard(1)) / 2);
  const VerifyReport report = verify_dataset(dir_ / "a", false);
  EXPECT_FALSE(report.complete());
  EXPECT_EQ(report.bad.size(), 1u);
  EXPECT_CONTAINS(bad_reason(report, "shard-00001.h5"), "truncated");
  EXPECT_EQ(report.missing, std::vector<std::int64_t>{1});
  // The manifest lists the good shards, and the bad one apart.
  const auto manifest = nlohmann::json::parse(read_bytes(dir_ / "a" / "manifest.json"));
  EXPECT_EQ(manifest["shards"].size(), 3u);
  for (const auto& entry : manifest["shards"]) EXPECT_NE(entry["file"], "shard-00001.h5");
  EXPECT_EQ(manifest["bad"][0]["file"], "shard-00001.h5");
  EXPECT_EQ(manifest["missing"], nlohmann::json::array({1}));

  // The user hears of it through the command's reporter, naming the shard and the problem.
  const graspflow::testing::CapturedNotices notices;
  const LabelRunSummary summary = label(dir_ / "a", 1);
  EXPECT_EQ(summary.shards_written, 1);
  EXPECT_EQ(summary.shards_skipped, 3);
  EXPECT_EQ(read_bytes(shard(1)), reference(1));
  EXPECT_TRUE(verify_dataset(dir_ / "a", false).complete());
  ASSERT_EQ(notices.lines().size(), 1u);
  EXPECT_CONTAINS(notices.lines()[0], "label: " + shard(1).string() + ": ");
  EXPECT_CONTAINS(notices.lines()[0], "truncated");
  EXPECT_CONTAINS(notices.lines()[0], "; relabeling it");
}

// The file offset of the first chunk of a dataset.
haddr_t chunk_offset(const fs::path& file, const char* dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  hsize_t offset[3];
  unsigned mask;
  haddr_t address = HADDR_UNDEF;
  hsize_t size = 0;
  H5Dget_chunk_info(d, space, 0, offset, &mask, &address, &size);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return address + size / 2;
}

TEST_F(ShardToolsTest, FlippedByteIsCaughtByChecksumsAndRepaired) {
  const haddr_t offset = chunk_offset(shard(2), "transforms");
  ASSERT_NE(offset, HADDR_UNDEF);
  {
    std::fstream file(shard(2), std::ios::in | std::ios::out | std::ios::binary);
    file.seekg(static_cast<std::streamoff>(offset));
    char byte = 0;
    file.read(&byte, 1);
    byte = static_cast<char>(byte ^ 0x10);
    file.seekp(static_cast<std::streamoff>(offset));
    file.write(&byte, 1);
  }
  ASSERT_NE(read_bytes(shard(2)), reference(2));
  // The plain reader sees the damage too (the checksums are checked on every read).
  EXPECT_THROW_MESSAGE(read_shard(shard(2)), shard(2).string(), "transforms", "corrupt");
  const VerifyReport report = verify_dataset(dir_ / "a", true);
  const std::string reason = bad_reason(report, "shard-00002.h5");
  EXPECT_CONTAINS(reason, "transforms");
  EXPECT_EQ(report.removed, std::vector<std::string>{"shard-00002.h5"});
  EXPECT_FALSE(fs::exists(shard(2)));

  EXPECT_EQ(label(dir_ / "a", 1).shards_written, 1);
  EXPECT_EQ(read_bytes(shard(2)), reference(2));
}

TEST_F(ShardToolsTest, ForeignMisplacedAndMissingShardsAreNamed) {
  fs::copy_file(shard_path(root_ / "b", 0), shard(0), fs::copy_options::overwrite_existing);
  fs::copy_file(shard(2), shard_path(dir_ / "a", 7));
  fs::copy_file(shard(1), dir_ / "a" / "shard-000001.h5");
  fs::rename(shard(3), dir_ / "a" / "shard-00003.h5.tmp.123.0");
  const VerifyReport report = verify_dataset(dir_ / "a", false);
  EXPECT_CONTAINS(bad_reason(report, "shard-00000.h5"), "config");
  EXPECT_CONTAINS(bad_reason(report, "shard-00007.h5"), "outside");
  EXPECT_CONTAINS(bad_reason(report, "shard-000001.h5"), "misnamed");
  EXPECT_EQ(report.missing, (std::vector<std::int64_t>{0, 3}));
  EXPECT_EQ(report.good, (std::vector<std::int64_t>{1, 2}));

  // A shard under the wrong index is caught by its attributes.
  fs::copy_file(shard(2), shard(3));
  EXPECT_CONTAINS(bad_reason(verify_dataset(dir_ / "a", false), "shard-00003.h5"), "shard_index");

  // Repair removes the bad files and the stale temporary, but never the shard of another
  // dataset: resume refuses to overwrite it, naming it, until it is moved away.
  const std::string foreign_bytes = read_bytes(shard(0));
  const VerifyReport repaired = verify_dataset(dir_ / "a", true);
  EXPECT_EQ(repaired.foreign, std::vector<std::string>{"shard-00000.h5"});
  EXPECT_FALSE(fs::exists(dir_ / "a" / "shard-00003.h5.tmp.123.0"));
  EXPECT_EQ(read_bytes(shard(0)), foreign_bytes);
  // Resume does not overwrite a shard of another dataset.
  ASSERT_THROW_MESSAGE(label(dir_ / "a", 1), "shard-00000.h5", "another dataset");
  EXPECT_EQ(read_bytes(shard(0)), foreign_bytes);
  fs::remove(shard(0));
  EXPECT_EQ(label(dir_ / "a", 1).shards_written, 2);
  for (int s = 0; s < 4; ++s) EXPECT_EQ(read_bytes(shard(s)), reference(s)) << s;
  EXPECT_TRUE(verify_dataset(dir_ / "a", false).complete());
}

TEST_F(ShardToolsTest, VerifyRefusesAFolderWithoutDatasetJson) {
  fs::remove(dir_ / "a" / "dataset.json");
  EXPECT_THROW_MESSAGE(verify_dataset(dir_ / "a", false), (dir_ / "a").string(), "no dataset.json",
                       "graspflow verify --repair");
}

TEST_F(ShardToolsTest, MergeRefusesMismatchedConfigsNamingTheShard) {
  fs::copy_file(shard_path(root_ / "b", 1), shard(1), fs::copy_options::overwrite_existing);
  const std::string message = error_of([&] { merge_dataset(dir_ / "a", dir_ / "merged.h5", {}); });
  EXPECT_CONTAINS(message, "shard-00001.h5");
  EXPECT_CONTAINS(message, "different config");
  EXPECT_NOT_CONTAINS(message, "shard-00000.h5");
  EXPECT_FALSE(fs::exists(dir_ / "merged.h5"));
  for (const auto& entry : fs::directory_iterator(dir_.path()))
    EXPECT_NOT_CONTAINS(entry.path().filename().string(), ".tmp.");
}

TEST_F(ShardToolsTest, MergeRefusesIncompleteFoldersAndExistingOutput) {
  fs::remove(shard(3));
  EXPECT_THROW_MESSAGE(merge_dataset(dir_ / "a", dir_ / "merged.h5", {}), (dir_ / "a").string(),
                       "refusing to merge", "1 of 4 shards missing (3)");
  EXPECT_FALSE(fs::exists(dir_ / "merged.h5"));
  label(dir_ / "a", 1);
  merge_dataset(dir_ / "a", dir_ / "merged.h5", {});
  const std::string first = read_bytes(dir_ / "merged.h5");
  EXPECT_THROW_MESSAGE(merge_dataset(dir_ / "a", dir_ / "merged.h5", {.copy = true}),
                       (dir_ / "merged.h5").string(), "exists", "--force");
  EXPECT_EQ(read_bytes(dir_ / "merged.h5"), first);
  merge_dataset(dir_ / "a", dir_ / "merged.h5", {.copy = true, .force = true});
  EXPECT_NE(read_bytes(dir_ / "merged.h5"), first);
}

void expect_same_records(const ShardContents& merged, const std::vector<ShardContents>& parts) {
  std::size_t row = 0;
  for (const ShardContents& part : parts)
    for (const GraspRecord& r : part.records) {
      ASSERT_LT(row, merged.records.size());
      const GraspRecord& m = merged.records[row++];
      EXPECT_TRUE(m.X_OG.isApprox(r.X_OG, 0.0));
      EXPECT_EQ(m.object_index, r.object_index);
      EXPECT_EQ(m.grasp_index, r.grasp_index);
      EXPECT_EQ(m.result.outcome, r.result.outcome);
      EXPECT_EQ(m.result.final_width_m, r.result.final_width_m);
      EXPECT_EQ(m.result.shaking_linear_m, r.result.shaking_linear_m);
    }
  EXPECT_EQ(row, merged.records.size());
}

int run_python_check(const fs::path& merged, const fs::path& shards, const char* layout) {
  // From another folder: the virtual datasets' paths are relative to the merged file.
  const fs::path columns = merged.parent_path() / "columns.json";
  std::ofstream(columns) << shard_columns_json();
  const std::string command = fmt::format(
      "cd / && /usr/bin/python3 {}/tests/compare_datasets.py {} {} --columns {} --layout {}",
      GRASPFLOW_SOURCE_DIR, merged.string(), shards.string(), columns.string(), layout);
  return std::system(command.c_str());
}

TEST_F(ShardToolsTest, VirtualAndCopiedMergesEqualTheConcatenatedShards) {
  std::vector<ShardContents> parts;
  for (int s = 0; s < 4; ++s) parts.push_back(read_shard(shard(s)));

  const MergeSummary summary = merge_dataset(dir_ / "a", dir_ / "a" / "dataset.h5", {});
  EXPECT_EQ(summary.grasps, 32);
  {
    const h5::File file = h5::File::open_read(dir_ / "a" / "dataset.h5");
    EXPECT_TRUE(h5::is_virtual(file.root(), "transforms"));
    EXPECT_TRUE(h5::is_virtual(file.root(), "label"));
  }
  // A virtual merge is small: it holds the mapping, not the data.
  EXPECT_LT(summary.bytes, fs::file_size(shard(0)) * 2);
  expect_same_records(read_shard(dir_ / "a" / "dataset.h5"), parts);
  EXPECT_EQ(read_shard(dir_ / "a" / "dataset.h5").object_names, parts[0].object_names);
  EXPECT_EQ(run_python_check(dir_ / "a" / "dataset.h5", dir_ / "a", "virtual"), 0);
  // The merged file is not a shard: verify still sees the dataset as complete.
  EXPECT_TRUE(verify_dataset(dir_ / "a", false).complete());

  // The folder moves as a whole: the links are relative.
  fs::rename(dir_ / "a", dir_ / "moved");
  expect_same_records(read_shard(dir_ / "moved" / "dataset.h5"), parts);

  // A copy is self-contained.
  merge_dataset(dir_ / "moved", dir_ / "copy.h5", {.copy = true});
  fs::remove_all(dir_ / "moved");
  {
    const h5::File file = h5::File::open_read(dir_ / "copy.h5");
    EXPECT_FALSE(h5::is_virtual(file.root(), "transforms"));
  }
  expect_same_records(read_shard(dir_ / "copy.h5"), parts);
  fs::copy(root_ / "a", dir_ / "a");
  EXPECT_EQ(run_python_check(dir_ / "copy.h5", dir_ / "a", "copy"), 0);
}

// Issue 14, item 1: a folder in use is refused, naming the run that holds it.
TEST_F(ShardToolsTest, RunIntoAFolderInUseIsRefusedNamingHostAndPid) {
  const fs::path dir = dir_ / "a";
  fs::remove(shard(2));
  const JobLock other = JobLock::whole_folder(dir, "graspflow label (the other run)");
  const std::string pid = fmt::format("pid {}", ::getpid());
  for (std::uint64_t seed : {1, 2}) {  // the same config, and another one
    const std::string message = error_of([&] { label(dir, seed); });
    EXPECT_CONTAINS(message, "is in use by graspflow label (the other run)");
    EXPECT_CONTAINS(message, pid);
    EXPECT_CONTAINS(message, "on host " + host_name());
  }
  EXPECT_FALSE(fs::exists(shard(2)));  // nothing labeled
  EXPECT_THROW_MESSAGE(label(dir, 1, 0, 2), "in use");
  EXPECT_THROW_MESSAGE(verify_dataset(dir, true), "in use");
  EXPECT_THROW_MESSAGE(merge_dataset(dir, dir_ / "merged.h5", {}), "in use");
  // A plain verify reads, and leaves manifest.json to the run.
  const std::string manifest = read_bytes(dir / "manifest.json");
  const VerifyReport report = verify_dataset(dir, false);
  EXPECT_EQ(report.missing, std::vector<std::int64_t>{2});
  EXPECT_CONTAINS(report.manifest_problem, "in use");
  EXPECT_EQ(read_bytes(dir / "manifest.json"), manifest);
}

TEST_F(ShardToolsTest, LockIsReleasedWithItsHolder) {
  const fs::path dir = dir_ / "a";
  fs::remove(shard(2));
  { const JobLock other = JobLock::whole_folder(dir, "graspflow label"); }
  EXPECT_EQ(folder_users(dir), "");
  EXPECT_EQ(label(dir, 1).shards_written, 1);
  EXPECT_EQ(read_bytes(shard(2)), reference(2));
}

// Cluster tasks of one dataset share the folder; each locks only its own shards.
TEST_F(ShardToolsTest, ClusterTasksShareTheFolderButNotATask) {
  const fs::path dir = dir_ / "a";
  for (int s = 0; s < 4; ++s) fs::remove(shard(s));
  const JobLock task0 = JobLock::task(dir, 0, 2, "graspflow label task 0 (live)");
  const LabelRunSummary summary = label(dir, 1, 1, 2);  // beside the live task 0
  EXPECT_EQ(summary.shards_written, 2);
  EXPECT_EQ(read_bytes(shard(1)), reference(1));
  EXPECT_EQ(read_bytes(shard(3)), reference(3));
  const std::string twice = error_of([&] { label(dir, 1, 0, 2); });
  EXPECT_CONTAINS(twice, "task 0 of 2 is already running: graspflow label task 0 (live)");
  EXPECT_CONTAINS(twice, fmt::format("pid {} on host {}", ::getpid(), host_name()));
  const std::string whole = error_of([&] { label(dir, 1); });
  EXPECT_CONTAINS(whole, "in use by graspflow label task 0 (live)");
  EXPECT_FALSE(fs::exists(shard(0)));
}

// Tasks of overlapping arrays: one waits for the shard another holds, then finds it complete.
TEST_F(ShardToolsTest, OverlappingTasksWaitForAShardAndDoNotLabelItTwice) {
  const fs::path dir = dir_ / "a";
  fs::remove(shard(1));
  fs::remove(shard(3));
  const JobLock other = JobLock::task(dir, 1, 4, "graspflow label task 1 of 4");
  std::optional<FileLock> busy = other.try_lock_item(shard_lock_name(1), nullptr);
  ASSERT_TRUE(busy);
  LabelRunSummary summary;
  std::thread task([&] { summary = label(dir, 1, 1, 2); });  // shards 1 and 3
  ::usleep(300'000);
  // The other task completes shard 1 (a whole file under its final name), then lets go.
  fs::copy_file(shard_path(root_ / "a", 1), dir / "shard-00001.h5.tmp.other.1.0");
  fs::rename(dir / "shard-00001.h5.tmp.other.1.0", shard(1));
  busy.reset();
  task.join();
  EXPECT_EQ(summary.shards_written, 1);  // shard 3 only
  EXPECT_EQ(summary.shards_skipped, 1);
  EXPECT_EQ(read_bytes(shard(3)), reference(3));
  EXPECT_TRUE(verify_dataset(dir, false).complete());
}

// verify --repair never deletes a live run's in-flight temporary shard.
TEST_F(ShardToolsTest, RepairLeavesALiveTasksFilesAlone) {
  const fs::path dir = dir_ / "a";
  const std::string in_flight = "shard-00003.h5.tmp.node7.123.0";
  const std::string stale = "shard-00002.h5.tmp.node7.99.0";
  fs::rename(shard(3), dir / in_flight);
  fs::copy_file(shard(2), dir / stale);
  {
    const JobLock task = JobLock::task(dir, 1, 2, "graspflow label task 1 (live)");
    const std::optional<FileLock> writing = task.try_lock_item(shard_lock_name(3), nullptr);
    ASSERT_TRUE(writing);
    const VerifyReport report = verify_dataset(dir, true);
    EXPECT_TRUE(fs::exists(dir / in_flight));
    EXPECT_FALSE(fs::exists(dir / stale));
    ASSERT_EQ(report.live.size(), 1u);
    EXPECT_EQ(report.live[0].first, in_flight);
    EXPECT_CONTAINS(report.live[0].second, "graspflow label task 1 (live)");
    EXPECT_EQ(report.removed, std::vector<std::string>{stale});
  }
  // Once that run is gone, its leftovers are stale.
  EXPECT_EQ(verify_dataset(dir, true).removed, std::vector<std::string>{in_flight});
}

// Issue 14, item 2: every shard says which dataset it belongs to.
TEST_F(ShardToolsTest, EveryShardCarriesTheDatasetIdentity) {
  const std::string description = read_bytes(dir_ / "a" / "dataset.json");
  for (int s = 0; s < 4; ++s) {
    const h5::File file = h5::File::open_read(shard(s));
    EXPECT_EQ(h5::attr_string(file.root(), "dataset_identity") + "\n", description) << s;
  }
}

TEST_F(ShardToolsTest, LostDatasetJsonIsRebuiltOrAnotherConfigRefused) {
  const fs::path dir = dir_ / "a";
  const std::string description = read_bytes(dir / "dataset.json");
  fs::remove(dir / "dataset.json");
  // Another config: refused, naming a shard; nothing is overwritten.
  const std::string message = error_of([&] { label(dir, 2); });
  EXPECT_CONTAINS(message, "has no dataset.json and holds shards of another dataset");
  EXPECT_CONTAINS(message, "shard-00000.h5");
  EXPECT_CONTAINS(message, "different config");
  for (int s = 0; s < 4; ++s) EXPECT_EQ(read_bytes(shard(s)), reference(s)) << s;
  EXPECT_FALSE(fs::exists(dir / "dataset.json"));
  // The same config: dataset.json is back, nothing relabeled.
  const LabelRunSummary summary = label(dir, 1);
  EXPECT_EQ(summary.shards_written, 0);
  EXPECT_EQ(read_bytes(dir / "dataset.json"), description);
  // verify --repair rebuilds it from the shards alone.
  fs::remove(dir / "dataset.json");
  EXPECT_THROW_MESSAGE(verify_dataset(dir, false), "--repair");
  const VerifyReport report = verify_dataset(dir, true);
  EXPECT_TRUE(report.rebuilt_description);
  EXPECT_TRUE(report.complete());
  EXPECT_EQ(read_bytes(dir / "dataset.json"), description);
}

// Issue 23, item 6: every labeled output says under which label protocol it was labeled.
TEST_F(ShardToolsTest, ShardsDatasetJsonVerifyAndMergeCarryTheLabelProtocol) {
  const fs::path dir = dir_ / "a";
  const auto description = nlohmann::json::parse(read_bytes(dir / "dataset.json"));
  EXPECT_EQ(description["label_protocol"], kLabelProtocolVersion);
  EXPECT_EQ(read_dataset_plan(dir).label_protocol, kLabelProtocolVersion);
  for (int s = 0; s < 4; ++s) {
    const h5::File file = h5::File::open_read(shard(s));
    EXPECT_EQ(h5::attr_int(file.root(), "label_protocol"), kLabelProtocolVersion) << s;
    EXPECT_EQ(read_shard(shard(s)).label_protocol, kLabelProtocolVersion) << s;
  }
  EXPECT_EQ(verify_dataset(dir, false).label_protocol, kLabelProtocolVersion);
  merge_dataset(dir, dir_ / "merged.h5", {});
  const h5::File merged = h5::File::open_read(dir_ / "merged.h5");
  EXPECT_EQ(h5::attr_int(merged.root(), "label_protocol"), kLabelProtocolVersion);
  EXPECT_EQ(read_shard(dir_ / "merged.h5").label_protocol, kLabelProtocolVersion);
}

// A resume across protocols would mix labels that mean different things: refused, naming the
// folder and both protocols, before the generic "another dataset" comparison. The folder still
// reads (verify and merge take folders of any protocol).
TEST_F(ShardToolsTest, ResumeIntoAFolderOfAnotherLabelProtocolIsRefused) {
  const fs::path dir = dir_ / "a";
  fs::remove(shard(3));
  auto description = nlohmann::json::parse(read_bytes(dir / "dataset.json"));
  const std::string ours = fmt::format("protocol {}", kLabelProtocolVersion);
  // Without the field (a folder labeled before it existed: protocol 1), and with it set to 1.
  description.erase("label_protocol");
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE(round);
    std::ofstream(dir / "dataset.json") << description.dump(2) << "\n";
    const std::string message = error_of([&] { label(dir, 1); });
    EXPECT_CONTAINS(message, dir.string() + ": was labeled under label protocol 1");
    EXPECT_CONTAINS(message, "this graspflow labels under " + ours);
    EXPECT_CONTAINS(message, "label into a new folder");
    EXPECT_NOT_CONTAINS(message, "another dataset");
    EXPECT_FALSE(fs::exists(shard(3)));  // nothing labeled
    for (int s = 0; s < 3; ++s) EXPECT_EQ(read_bytes(shard(s)), reference(s)) << s;
    // Another config too: the protocol is what the user hears about.
    EXPECT_THROW_MESSAGE(label(dir, 2), "protocol 1", ours);
    EXPECT_EQ(read_dataset_plan(dir).label_protocol, 1);
    description["label_protocol"] = 1;
  }
  // A protocol this graspflow does not know (a newer one's folder) is refused the same way.
  description["label_protocol"] = kLabelProtocolVersion + 1;
  std::ofstream(dir / "dataset.json") << description.dump(2) << "\n";
  EXPECT_THROW_MESSAGE(label(dir, 1), fmt::format("label protocol {}", kLabelProtocolVersion + 1),
                       ours);
  EXPECT_EQ(read_dataset_plan(dir).label_protocol, kLabelProtocolVersion + 1);
  // Not a protocol: named as a bad field.
  for (const nlohmann::json& bad : {nlohmann::json("2"), nlohmann::json(0)}) {
    description["label_protocol"] = bad;
    std::ofstream(dir / "dataset.json") << description.dump(2) << "\n";
    EXPECT_THROW_MESSAGE(read_dataset_plan(dir), "dataset.json", "field 'label_protocol'");
  }
}

// Makes `path` a shard as graspflow wrote it before the label protocol was recorded: no
// attribute label_protocol, a dataset_identity without the field, digests over what is left.
void make_protocol_1_shard(const fs::path& path) {
  h5::File file = h5::File::open_write(path);
  const h5::Location root = file.root();
  ASSERT_GE(H5Adelete(root.id, "label_protocol"), 0);
  auto identity = nlohmann::json::parse(h5::attr_string(root, "dataset_identity"));
  identity.erase("label_protocol");
  h5::set_attr(root, "dataset_identity", identity.dump(2));
  h5::set_content_digests(root);
  file.close();
}

// A folder labeled before the protocol was recorded (protocol 1) verifies, merges and exports as
// before; only a resume is refused, and a shard of this protocol in it is another dataset's.
TEST_F(ShardToolsTest, AnOldFolderOfProtocol1VerifiesAndMergesButDoesNotResume) {
  const fs::path dir = dir_ / "a";
  for (int s = 0; s < 4; ++s) make_protocol_1_shard(shard(s));
  {
    const h5::File file = h5::File::open_read(shard(0));
    std::ofstream(dir / "dataset.json") << h5::attr_string(file.root(), "dataset_identity") << "\n";
  }
  ASSERT_NOT_CONTAINS(read_bytes(dir / "dataset.json"), "label_protocol");
  EXPECT_EQ(read_dataset_plan(dir).label_protocol, 1);
  EXPECT_EQ(read_shard(shard(2)).label_protocol, 1);
  const VerifyReport report = verify_dataset(dir, false);
  EXPECT_TRUE(report.complete()) << (report.bad.empty() ? "" : report.bad[0].second);
  EXPECT_EQ(report.label_protocol, 1);
  merge_dataset(dir, dir_ / "merged.h5", {.copy = true});
  {
    const h5::File merged = h5::File::open_read(dir_ / "merged.h5");
    EXPECT_EQ(h5::attr_int(merged.root(), "label_protocol"), 1);
  }
  EXPECT_THROW_MESSAGE(label(dir, 1), "protocol 1",
                       fmt::format("protocol {}", kLabelProtocolVersion));
  // A shard of today's protocol among them belongs to another dataset.
  fs::copy_file(shard_path(root_ / "a", 1), shard(1), fs::copy_options::overwrite_existing);
  const VerifyReport mixed = verify_dataset(dir, false);
  EXPECT_EQ(mixed.foreign, std::vector<std::string>{"shard-00001.h5"});
  EXPECT_CONTAINS(bad_reason(mixed, "shard-00001.h5"),
                  fmt::format("labeled under label protocol {}, not 1", kLabelProtocolVersion));
  // Without dataset.json, today's graspflow takes none of the old shards as its own.
  fs::remove(shard(1));
  fs::remove(dir / "dataset.json");
  EXPECT_THROW_MESSAGE(
      label(dir, 1), "has no dataset.json and holds shards of another dataset",
      fmt::format("labeled under label protocol 1, not {}", kLabelProtocolVersion));
  for (int s : {0, 2, 3}) EXPECT_FALSE(read_bytes(shard(s)).empty()) << s;
}

// Replaces the config stored in the folder (dataset.json, and each shard's config and
// identity, digests renewed) with `config`, as another release would have written it.
void store_config(const fs::path& dir, const std::string& config) {
  auto description = nlohmann::json::parse(read_bytes(dir / "dataset.json"));
  description["config"] = config;
  std::ofstream(dir / "dataset.json") << description.dump(2) << "\n";
  for (const ShardFile& file : shard_files(dir)) {
    h5::File shard = h5::File::open_write(dir / file.name);
    const h5::Location root = shard.root();
    h5::set_attr(root, "config", config);
    auto identity = nlohmann::json::parse(h5::attr_string(root, "dataset_identity"));
    identity["config"] = config;
    h5::set_attr(root, "dataset_identity", identity.dump(2));
    h5::set_content_digests(root);
    shard.close();
  }
}

// `config` with the line `line` inserted after `anchor` (both whole lines).
std::string with_line_after(std::string config, const std::string& anchor,
                            const std::string& line) {
  const std::size_t at = config.find(anchor);
  EXPECT_NE(at, std::string::npos) << anchor << " in " << config;
  return at == std::string::npos ? config : config.insert(at + anchor.size(), line);
}

// Issue 23 item 3: world.hand.pad_friction was removed (it had no effect: hand-object contacts
// take the object's friction). Every folder labeled before carries it in the config of its
// dataset.json and of each shard: such a folder still verifies and merges. A key graspflow
// never knew is still refused.
TEST_F(ShardToolsTest, AFolderWhoseConfigHasTheRetiredPadFrictionVerifiesAndMerges) {
  const fs::path dir = dir_ / "a";
  const std::string config = read_dataset_plan(dir).config_yaml;
  auto with_key = [&](const std::string& key) {
    return with_line_after(config, "    hand_mass_kg: 0.73\n", "    " + key + ": 1\n");
  };
  const std::string old_config = with_key("pad_friction");
  store_config(dir, old_config);
  EXPECT_EQ(read_dataset_plan(dir).config_yaml, old_config);
  const VerifyReport report = verify_dataset(dir, false);
  EXPECT_TRUE(report.complete()) << (report.bad.empty() ? "" : report.bad[0].second);
  merge_dataset(dir, dir_ / "merged.h5", {});
  EXPECT_EQ(read_shard(dir_ / "merged.h5").records.size(), 32u);
  // A misspelt key is no retired one.
  auto description = nlohmann::json::parse(read_bytes(dir / "dataset.json"));
  description["config"] = with_key("pad_frictoin");
  std::ofstream(dir / "dataset.json") << description.dump(2) << "\n";
  EXPECT_THROW_MESSAGE(read_dataset_plan(dir), "dataset.json (field 'config')",
                       "unknown key 'world.hand.pad_frictoin'");
}

// Flips one byte of the first occurrence of `text` in the file that is not inside a JSON string
// (the dataset_identity attribute quotes object names): the string table's copy.
void flip_string_table_byte(const fs::path& file, const std::string& text) {
  std::string bytes = read_bytes(file);
  std::size_t at = bytes.find(text);
  while (at != std::string::npos && at > 0 && bytes[at - 1] == '"') at = bytes.find(text, at + 1);
  ASSERT_NE(at, std::string::npos) << text;
  std::fstream out(file, std::ios::in | std::ios::out | std::ios::binary);
  out.seekp(static_cast<std::streamoff>(at));
  const char flipped = static_cast<char>(bytes[at] ^ 0x01);
  out.write(&flipped, 1);
}

// Issue 14, item 5: what fletcher32 does not cover (string tables, attributes, dataset names).
TEST_F(ShardToolsTest, FlippedByteInAStringTableIsCaughtAndNotMerged) {
  const std::string name = read_shard(shard(1)).object_names.at(0);
  flip_string_table_byte(shard(1), name);
  ASSERT_NE(read_shard(shard(1)).object_names.at(0), name);  // the reader sees a wrong name
  const VerifyReport report = verify_dataset(dir_ / "a", false);
  const std::string reason = bad_reason(report, "shard-00001.h5");
  EXPECT_CONTAINS(reason, "dataset 'objects/name' differs from its stored digest");
  const std::string merge = error_of([&] { merge_dataset(dir_ / "a", dir_ / "merged.h5", {}); });
  EXPECT_CONTAINS(merge, "shard-00001.h5");
  EXPECT_FALSE(fs::exists(dir_ / "merged.h5"));
  // Damage, not another dataset: resume relabels it.
  EXPECT_EQ(label(dir_ / "a", 1).shards_written, 1);
  EXPECT_EQ(read_bytes(shard(1)), reference(1));
}

TEST_F(ShardToolsTest, RenamedDatasetAndChangedAttributeAreCaught) {
  {
    const hid_t file = H5Fopen(shard(1).c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    ASSERT_GE(H5Lmove(file, "objects/category", file, "objects/kind", H5P_DEFAULT, H5P_DEFAULT), 0);
    H5Fclose(file);
  }
  {
    const hid_t file = H5Fopen(shard(2).c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    h5::set_attr({file, shard(2).string(), nullptr}, "source_names",
                 std::string("uniform,antipodal,given"));
    H5Fclose(file);
  }
  const VerifyReport report = verify_dataset(dir_ / "a", false);
  const std::string renamed = bad_reason(report, "shard-00001.h5");
  EXPECT_CONTAINS(renamed,
                  "dataset 'objects/category' is missing and dataset 'objects/kind' is "
                  "unexpected (renamed?)");
  const std::string changed = bad_reason(report, "shard-00002.h5");
  EXPECT_CONTAINS(changed, "attribute 'source_names' differs");
  EXPECT_EQ(report.good, (std::vector<std::int64_t>{0, 3}));
  EXPECT_THROW_MESSAGE(merge_dataset(dir_ / "a", dir_ / "merged.h5", {}), "refusing to merge",
                       "2 bad shard(s)", "shard-00001.h5", "shard-00002.h5", "renamed?",
                       "differs from its stored digest");
}

// Issue 24 item 1: a folder written by the previous release (tests/fixtures, committed as that
// release wrote it) verifies, merges and resumes with this one; a resume relabels a lost shard
// to the same labels. If the label protocol has changed since, the resume is refused naming both
// protocols instead, and the folder still verifies and merges.
const fs::path kPreviousRelease =
    fs::path(GRASPFLOW_SOURCE_DIR) / "tests" / "fixtures" / "release-2026-12-20";

LabelConfig stored_config(const fs::path& dir) {
  LabelConfig config;
  load_config_text(read_dataset_plan(dir).config_yaml, "dataset.json", config);
  return config;
}

LabelRunSummary resume(const fs::path& dir, const LabelConfig& config) {
  Labeler labeler(objects::read_object_set(kPreviousRelease / "objects"), config);
  return label_dataset(labeler, {dir, 0, 1, false});
}

TEST(PreviousRelease, FolderVerifiesMergesAndResumesOrIsRefusedByProtocol) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "dataset";
  fs::copy(kPreviousRelease / "dataset", dir);
  const VerifyReport report = verify_dataset(dir, false);
  ASSERT_TRUE(report.complete()) << (report.bad.empty() ? "" : report.bad[0].second);
  EXPECT_EQ(report.grasps, 32);
  merge_dataset(dir, tmp.path() / "merged.h5", {});
  const std::vector<GraspRecord> merged = read_shard(tmp.path() / "merged.h5").records;
  ASSERT_EQ(merged.size(), 32u);

  const ShardContents lost = read_shard(shard_path(dir, 2));
  fs::remove(shard_path(dir, 2));
  if (report.label_protocol != kLabelProtocolVersion) {
    EXPECT_THROW_MESSAGE(resume(dir, stored_config(dir)),
                         fmt::format("label protocol {}", report.label_protocol),
                         fmt::format("protocol {}", kLabelProtocolVersion));
    return;
  }
  const LabelRunSummary summary = resume(dir, stored_config(dir));
  EXPECT_EQ(summary.shards_written, 1);
  EXPECT_EQ(summary.shards_skipped, 3);
  const ShardContents relabeled = read_shard(shard_path(dir, 2));
  ASSERT_EQ(relabeled.records.size(), lost.records.size());
  for (std::size_t i = 0; i < lost.records.size(); ++i) {
    EXPECT_EQ(relabeled.records[i].grasp_index, lost.records[i].grasp_index) << i;
    EXPECT_EQ(relabeled.records[i].result.outcome, lost.records[i].result.outcome) << i;
    EXPECT_TRUE(relabeled.records[i].X_OG.isApprox(lost.records[i].X_OG, 1e-12)) << i;
  }
  EXPECT_TRUE(verify_dataset(dir, false).complete());
}

// A config field added after a folder was written, whose default keeps the old behaviour, does
// not make the folder another dataset: the stored config lacks the field (simulated by removing
// one from a folder this release labeled), and the resume skips its complete shards. A changed
// value does, and the refusal names the field.
TEST_F(ShardToolsTest, AFieldAddedSinceDoesNotBreakResumeAChangedValueIsRefused) {
  const fs::path dir = dir_ / "a";
  std::string older = read_dataset_plan(dir).config_yaml;
  const std::string added = "  stop_when_decided: true\n";
  ASSERT_NE(older.find(added), std::string::npos) << older;
  older.erase(older.find(added), added.size());
  store_config(dir, older);
  fs::remove(shard(1));
  const LabelRunSummary summary = label(dir, 1);
  EXPECT_EQ(summary.shards_written, 1);
  EXPECT_EQ(summary.shards_skipped, 3);
  EXPECT_EQ(read_bytes(shard(1)), reference(1));
  EXPECT_TRUE(verify_dataset(dir, false).complete());

  LabelConfig changed = small_config(1);
  changed.shake.lost_distance_m *= 2;
  Labeler labeler(small_objects(), changed);
  const std::string message = error_of([&] { label_dataset(labeler, {dir, 0, 1, false}); });
  EXPECT_CONTAINS(message, dir.string() + ": holds shards of another dataset");
  EXPECT_CONTAINS(message, "shake.lost_distance_m: 0.05 vs 0.1");
}

}  // namespace
}  // namespace graspflow::dataset
