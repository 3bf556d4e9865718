// Labeling datasets: determinism across threads and shards, resume, the shard files and the
// ACRONYM export as h5py reads them, and bad input.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/acronym.h"
#include "graspflow/sim/dataset.h"
#include "test_support.h"

namespace graspflow::sim {
namespace {

namespace fs = std::filesystem;
using graspflow::testing::read_bytes;
using graspflow::testing::TempDir;

std::vector<objects::ObjectModel> small_set() {
  objects::ObjectModel box = objects::make_box_object("box_a", Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  objects::ObjectModel can = objects::make_cylinder_object("can_a", 0.03, 0.1, 24, 300.0, 0.8);
  can.category = "cylinder";
  return {box, can};
}

LabelConfig small_config() {
  LabelConfig config;
  config.seed = 11;
  config.grasps_per_object = 36;
  config.shards.shard_size = 20;
  return config;
}

void expect_same(const std::vector<GraspRecord>& a, const std::vector<GraspRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].X_OG.isApprox(b[i].X_OG, 0.0)) << i;
    EXPECT_EQ(a[i].result.outcome, b[i].result.outcome) << i;
    EXPECT_EQ(a[i].result.steps, b[i].result.steps) << i;
    EXPECT_EQ(a[i].result.shaking_linear_m, b[i].result.shaking_linear_m) << i;
    EXPECT_EQ(a[i].result.final_width_m, b[i].result.final_width_m) << i;
  }
}

TEST(Labeling, SameSeedSameLabelsWhateverTheThreadCount) {
  Labeler labeler(small_set(), small_config());
  std::vector<GraspRecord> one, two;
  tbb::task_arena(1).execute([&] { one = labeler.label_range(0, labeler.total_grasps()); });
  tbb::task_arena(2).execute([&] { two = labeler.label_range(0, labeler.total_grasps()); });
  expect_same(one, two);
  // A sub-range labels the same grasps as the whole run.
  const auto part = labeler.label_range(30, 50);
  expect_same(part, std::vector<GraspRecord>(one.begin() + 30, one.begin() + 50));
  // The mix holds every outcome the geometry allows, and some held grasps.
  int held = 0;
  for (const auto& r : one) held += r.result.held();
  EXPECT_GT(held, 0);
  EXPECT_LT(held, static_cast<int>(one.size()));
}

TEST(Labeling, ResumeAfterInterruptionEqualsAnUninterruptedRun) {
  const TempDir tmp;
  const fs::path whole = tmp / "whole", resumed = tmp / "resumed";
  Labeler labeler(small_set(), small_config());
  const auto summary = label_dataset(labeler, {whole, 0, 1, false});
  EXPECT_EQ(summary.shard_count, 4);  // 72 grasps, 20 per shard
  EXPECT_EQ(summary.shards_written, 4);
  // An interrupted run: two of four shards done, one temporary file left behind by a crash.
  label_dataset(labeler, {resumed, 0, 2, false});
  std::ofstream(resumed / "shard-00001.h5.tmp.999.0") << "half a shard";
  const auto second = label_dataset(labeler, {resumed, 0, 1, false});
  EXPECT_EQ(second.shards_skipped, 2);
  EXPECT_EQ(second.shards_written, 2);
  for (int s = 0; s < 4; ++s)
    EXPECT_EQ(read_bytes(shard_path(whole, s)), read_bytes(shard_path(resumed, s))) << s;
  // Running again does nothing.
  EXPECT_EQ(label_dataset(labeler, {resumed, 0, 1, false}).shards_written, 0);
  const auto manifest = nlohmann::json::parse(std::ifstream(resumed / "manifest.json"));
  EXPECT_EQ(manifest["shards"].size(), 4u);
}

TEST(Labeling, FolderOfAnotherDatasetIsRefused) {
  const TempDir tmp;
  const fs::path dir = tmp / "foreign";
  Labeler labeler(small_set(), small_config());
  label_dataset(labeler, {dir, 0, 1, false});
  LabelConfig other = small_config();
  other.seed = 12;
  Labeler different(small_set(), other);
  ASSERT_THROW_MESSAGE(label_dataset(different, {dir, 0, 1, false}), "another dataset");
}

TEST(Labeling, ShardsAndAcronymExportReadBackInH5py) {
  const TempDir tmp;
  const fs::path dir = tmp / "shards", objects_dir = tmp / "objects";
  std::vector<objects::ObjectModel> objects = small_set();
  objects::write_object_set(objects, objects_dir);
  objects = objects::read_object_set(objects_dir);  // as a user's run would load them
  Labeler labeler(objects, small_config());
  label_dataset(labeler, {dir, 0, 1, false});
  const ShardContents shard = read_shard(shard_path(dir, 1));
  nlohmann::json expected{{"count", shard.records.size()},
                          {"seed", 11},
                          {"object_names", shard.object_names},
                          {"layout", nlohmann::json::parse(shard_columns_json())}};
  for (const auto& r : shard.records) {
    expected["label"].push_back(r.result.held() ? 1 : 0);
    expected["outcome"].push_back(static_cast<int>(r.result.outcome));
    expected["object_index"].push_back(r.object_index);
    expected["final_width"].push_back(r.result.final_width_m);
    nlohmann::json rows;
    for (int i = 0; i < 4; ++i)
      rows.push_back({r.X_OG.matrix()(i, 0), r.X_OG.matrix()(i, 1), r.X_OG.matrix()(i, 2),
                      r.X_OG.matrix()(i, 3)});
    expected["transforms"].push_back(rows);
  }
  std::ofstream(dir / "expected.json") << expected.dump();
  const std::string script = std::string(GRASPFLOW_SOURCE_DIR) + "/tests/check_h5.py";
  EXPECT_EQ(std::system(("/usr/bin/python3 " + script + " shard " + shard_path(dir, 1).string() +
                         " " + (dir / "expected.json").string())
                            .c_str()),
            0);

  const fs::path acronym = tmp / "acronym";
  const auto summary = export_acronym(dir, objects_dir, acronym);
  EXPECT_EQ(summary.files, 2u);
  EXPECT_EQ(summary.grasps, 72u);
  for (const auto& o : objects)
    EXPECT_EQ(std::system(("/usr/bin/python3 " + script + " acronym " +
                           (acronym / (o.name + ".h5")).string())
                              .c_str()),
              0)
        << o.name;
  // Our own reader takes the ACRONYM file's poses back (label --poses accepts it).
  EXPECT_EQ(objects::read_grasp_poses(acronym / "box_a.h5").size(), 36u);
  // Beside `simulator`: the label protocol of the shards it came from.
  for (const auto& o : objects) {
    const h5::File file = h5::File::open_read(acronym / (o.name + ".h5"));
    EXPECT_EQ(h5::attr_int(file.root(), "label_protocol"), kLabelProtocolVersion) << o.name;
  }
}

TEST(Labeling, BadPosesAreRefusedWithTheRow) {
  const TempDir dir;
  auto write_poses = [&](const std::string& name, const std::vector<double>& values) {
    h5::File file = h5::File::create(dir / name);
    h5::write<double>(file.root(), "transforms", values, {values.size() / 16, 4, 4});
    file.close();
  };
  std::vector<double> good(32, 0.0), nan_pose, skewed;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 4; ++i) good[16 * k + 5 * i] = 1.0;
  nan_pose = good;
  nan_pose[16 + 3] = std::nan("");
  skewed = good;
  skewed[16 + 1] = 0.3;
  write_poses("nan.h5", nan_pose);
  write_poses("skewed.h5", skewed);
  for (const auto& [file, problem] : std::vector<std::pair<std::string, std::string>>{
           {"nan.h5", "NaN"}, {"skewed.h5", "not orthonormal"}}) {
    ASSERT_THROW_MESSAGE(objects::read_grasp_poses(dir / file), file, "row 1", problem);
  }
  EXPECT_THROW(objects::read_grasp_poses(dir / "missing.h5"), Error);
  std::ofstream(dir / "garbage.h5") << "not hdf5";
  EXPECT_THROW(objects::read_grasp_poses(dir / "garbage.h5"), Error);
}

TEST(Labeling, InvalidConfigValuesAreRefused) {
  LabelConfig config = small_config();
  config.shake.translation_time_s = -1;
  EXPECT_THROW(Labeler(small_set(), config), Error);
  config = small_config();
  config.shards.shard_size = 0;
  EXPECT_THROW(Labeler(small_set(), config), Error);
  config = small_config();
  config.shake.motions = {"forward", "wiggle"};
  EXPECT_THROW(Labeler(small_set(), config), Error);
}

TEST(Labeling, DefaultConfigFileHoldsTheBuiltInDefaults) {
  const std::string path = std::string(GRASPFLOW_SOURCE_DIR) + "/configs/label.yaml";
  EXPECT_EQ(config_to_yaml(load_config<LabelConfig>(path)), config_to_yaml(LabelConfig{}));
}

}  // namespace
}  // namespace graspflow::sim
