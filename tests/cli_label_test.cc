// graspflow label and export as a user runs them: bad input is one clear message, a non-zero
// exit and no shard; a run's summary and resume.
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>

#include "graspflow/sim/object_io.h"
#include "graspflow/sim/primitives.h"
#include "test_support.h"

namespace graspflow::sim {
namespace {

using graspflow::testing::read_bytes;
using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;
namespace fs = std::filesystem;

// A two-object set on disk.
void write_small_set(const fs::path& dir) {
  ObjectModel box = make_box_object("box_a", Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  ObjectModel can = make_cylinder_object("can_a", 0.03, 0.1, 24);
  can.category = "cylinder";
  write_object_set({box, can}, dir);
}

bool has_shards(const fs::path& dir) {
  if (!fs::exists(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".h5") return true;
  return false;
}

TEST(LabelCommand, LabelsResumesAndSummarises) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string args = fmt::format("label --objects {} -n 24 --shard-size 16 --shards {} -q",
                                       (tmp / "objects").string(), (tmp / "shards").string());
  std::string err, out;
  ASSERT_EQ(run_graspflow(args, &err, &out), 0) << err;
  EXPECT_NE(out.find("labeled 48 grasps"), std::string::npos) << out;
  EXPECT_NE(out.find("3 written, 0 already complete, 3 in the dataset"), std::string::npos) << out;
  EXPECT_NE(out.find("cylinder"), std::string::npos) << out;
  ASSERT_EQ(run_graspflow(args, &err, &out), 0) << err;
  EXPECT_NE(out.find("0 written, 3 already complete"), std::string::npos) << out;
  // Export, then label the exported ACRONYM file's poses again: same labels.
  ASSERT_EQ(run_graspflow(fmt::format("export --acronym --shards {} --objects {} --out {}",
                                      (tmp / "shards").string(), (tmp / "objects").string(),
                                      (tmp / "acronym").string()),
                          &err, &out),
            0)
      << err;
  ASSERT_EQ(
      run_graspflow(fmt::format("label --objects {} --object box_a --poses {} --out {} -q",
                                (tmp / "objects").string(), (tmp / "acronym" / "box_a.h5").string(),
                                (tmp / "relabeled.h5").string()),
                    &err, &out),
      0)
      << err;
  EXPECT_NE(out.find("labeled 24 given poses on box_a"), std::string::npos) << out;
}

TEST(LabelCommand, BadInputIsOneClearErrorAndNoShard) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string objects = (tmp / "objects").string();
  fs::create_directories(tmp / "readonly");
  fs::permissions(tmp / "readonly", fs::perms::owner_read | fs::perms::owner_exec);
  std::ofstream(tmp / "bad.yaml") << "shake:\n  translation_time_s: -1\n";
  std::ofstream(tmp / "unknown.yaml") << "shake:\n  wobble: 1\n";
  std::ofstream(tmp / "zero.yaml") << "shards:\n  shard_size: 0\n";
  std::ofstream(tmp / "poses.h5") << "not an hdf5 file";
  const bool root = ::geteuid() == 0;  // root writes into read-only folders
  struct Case {
    std::string args, message;
    bool usage_error = false;  // caught by the option parser (its own exit code and hint line)
  };
  std::vector<Case> cases{
      {"label --objects " + (tmp / "missing").string() + " --shards " + (tmp / "s1").string(),
       "missing", true},
      {"label --objects " + objects + " --config " + (tmp / "bad.yaml").string() + " --shards " +
           (tmp / "s2").string(),
       "bad.yaml:2: shake.translation_time_s: must be > 0"},
      {"label --objects " + objects + " --config " + (tmp / "unknown.yaml").string() +
           " --shards " + (tmp / "s3").string(),
       "unknown key 'shake.wobble'"},
      {"label --objects " + objects + " --config " + (tmp / "zero.yaml").string() + " --shards " +
           (tmp / "s4").string(),
       "shards.shard_size"},
      {"label --objects " + objects + " --object box_a --poses " + (tmp / "poses.h5").string() +
           " --out " + (tmp / "s5" / "out.h5").string(),
       "poses.h5"},
      {"label --objects " + objects + " -n 4 --shard-count 9 --shards " + (tmp / "s6").string(),
       "--shard-count 9 is larger than the dataset's 1 shards"},
  };
  if (!root)
    cases.push_back(
        {"label --objects " + objects + " -n 4 --shards " + (tmp / "readonly" / "s").string(),
         "readonly"});
  for (const Case& c : cases) {
    std::string err;
    const int status = run_graspflow(c.args, &err);
    EXPECT_NE(err.find(c.message), std::string::npos) << c.args << "\n" << err;
    if (c.usage_error) {
      EXPECT_NE(status, 0) << c.args;
      continue;
    }
    EXPECT_EQ(status, 1) << c.args;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;
  }
  for (const char* dir : {"s1", "s2", "s3", "s4", "s5", "s6"}) EXPECT_FALSE(has_shards(tmp / dir));
}

// Issue 14, item 1: a second run into a folder in use is refused naming the first run's host
// and pid; a kill -9 of the first releases its lock (the kernel drops it).
TEST(LabelCommand, SecondRunIntoAFolderInUseIsRefusedAndAKillReleasesTheLock) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const fs::path shards = tmp / "shards";
  const std::string long_run =
      fmt::format("label --objects {} -n 100000 --shard-size 50 --threads 1 -q --shards {}",
                  (tmp / "objects").string(), shards.string());
  const std::string start = fmt::format("{} {} >/dev/null 2>&1 & echo $!", GRASPFLOW_BIN, long_run);
  FILE* pipe = ::popen(start.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  int pid = 0;
  ASSERT_EQ(std::fscanf(pipe, "%d", &pid), 1);
  ::pclose(pipe);
  const std::string pid_line = fmt::format("pid={}", pid);
  for (int i = 0;
       i < 600 && read_bytes(shards / "dataset.lock").find(pid_line) == std::string::npos; ++i)
    ::usleep(50'000);
  ASSERT_NE(read_bytes(shards / "dataset.lock").find(pid_line), std::string::npos)
      << "the first run did not take the lock";
  char host[256] = {};
  ::gethostname(host, sizeof(host) - 1);

  for (const std::string& args : {long_run,
                                  fmt::format("label --objects {} -n 24 --seed 9 -q --shards {}",
                                              (tmp / "objects").string(), shards.string()),
                                  fmt::format("verify --shards {} --repair", shards.string())}) {
    std::string err;
    EXPECT_EQ(run_graspflow(args, &err), 1) << args;
    EXPECT_NE(err.find("is in use by graspflow label"), std::string::npos) << args << "\n" << err;
    EXPECT_NE(err.find(fmt::format("pid {} on host {}", pid, host)), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;
  }

  ::kill(pid, SIGKILL);
  std::string err;
  int status = 1;
  for (int i = 0; i < 200 && status != 0; ++i) {
    ::usleep(50'000);
    status = run_graspflow(
        fmt::format("verify --shards {} --repair --allow-missing -q", shards.string()), &err);
  }
  EXPECT_EQ(status, 0) << "the lock outlived its run: " << err;
  for (const auto& e : fs::directory_iterator(shards))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}
// Issue 14, item 2 at the command line: a shard of another dataset is never overwritten or
// removed; verify --repair keeps it and exits 1, label refuses to run.
TEST(LabelCommand, ShardOfAnotherDatasetIsKeptAndRefused) {
  TempDir tmp;
  write_small_set(tmp / "objects");
  const std::string objects = (tmp / "objects").string();
  auto label = [&](const std::string& dir, int seed, std::string* err) {
    return run_graspflow(fmt::format("label --objects {} -n 8 --shard-size 4 --seed {} -q "
                                     "--threads 1 --shards {}",
                                     objects, seed, (tmp / dir).string()),
                         err);
  };
  std::string err;
  ASSERT_EQ(label("a", 1, &err), 0) << err;
  ASSERT_EQ(label("b", 2, &err), 0) << err;
  fs::copy_file(tmp / "b" / "shard-00001.h5", tmp / "a" / "shard-00001.h5",
                fs::copy_options::overwrite_existing);
  const std::string foreign = read_bytes(tmp / "a" / "shard-00001.h5");
  EXPECT_EQ(
      run_graspflow(
          fmt::format("verify --shards {} --repair --allow-missing", (tmp / "a").string()), &err),
      1);
  EXPECT_NE(err.find("kept"), std::string::npos) << err;
  EXPECT_NE(err.find("belongs to another dataset: made with a different config"), std::string::npos)
      << err;
  EXPECT_EQ(label("a", 1, &err), 1);
  EXPECT_NE(err.find("shard-00001.h5: belongs to another dataset"), std::string::npos) << err;
  EXPECT_NE(err.find("refusing to overwrite it"), std::string::npos) << err;
  EXPECT_EQ(read_bytes(tmp / "a" / "shard-00001.h5"), foreign);
  // Without dataset.json, a run of another config is refused too, and changes nothing.
  fs::remove(tmp / "b" / "dataset.json");
  EXPECT_EQ(label("b", 3, &err), 1);
  EXPECT_NE(err.find("has no dataset.json and holds shards of another dataset"), std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(tmp / "b" / "dataset.json"));
  EXPECT_EQ(label("b", 2, &err), 0) << err;  // its own config rewrites it
  EXPECT_TRUE(fs::exists(tmp / "b" / "dataset.json"));
}
}  // namespace
}  // namespace graspflow::sim
