// Labeling datasets: determinism across threads and shards, resume, the shard files and the
// ACRONYM export as h5py reads them, bad input, and robust labels (replicas of each grasp).
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/acronym.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "sim_fixture.h"
#include "test_support.h"

namespace graspflow::sim {
namespace {

using namespace graspflow::dataset;  // the files labeling writes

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

// The export streams one shard at a time, writing an object's file once its grasps end: an
// object whose grasps resume after another object's is refused, naming it, with no file written.
TEST(Labeling, AcronymExportRefusesAnObjectSplitByAnotherAndWritesNothing) {
  const TempDir tmp;
  const fs::path dir = tmp / "shards", objects_dir = tmp / "objects";
  fs::create_directories(dir);
  std::vector<objects::ObjectModel> objects = small_set();
  objects::write_object_set(objects, objects_dir);
  Labeler labeler(objects, small_config());
  const std::vector<GraspRecord> records = labeler.label_range(0, labeler.total_grasps());
  ASSERT_EQ(records.size(), 72u);  // box_a's 36, then can_a's
  auto part = [&](std::size_t first, std::size_t last) {
    return std::vector<GraspRecord>(records.begin() + static_cast<std::ptrdiff_t>(first),
                                    records.begin() + static_cast<std::ptrdiff_t>(last));
  };
  write_shard(shard_path(dir, 0), part(0, 18), objects, {"", 11, 0, 3, 0}, 0);
  write_shard(shard_path(dir, 1), part(36, 72), objects, {"", 11, 1, 3, 18}, 0);
  write_shard(shard_path(dir, 2), part(18, 36), objects, {"", 11, 2, 3, 54}, 0);
  const fs::path acronym = tmp / "acronym";
  ASSERT_THROW_MESSAGE(export_acronym(dir, objects_dir, acronym), "shard-00002.h5",
                       "object 'box_a' has grasps here after other objects' grasps");
  ASSERT_TRUE(fs::is_directory(acronym));
  EXPECT_TRUE(fs::is_empty(acronym)) << "no file, not even a temporary one";
  // In order, the same rows export.
  fs::remove(shard_path(dir, 1));
  fs::remove(shard_path(dir, 2));
  write_shard(shard_path(dir, 1), part(18, 72), objects, {"", 11, 1, 2, 18}, 0);
  const auto summary = export_acronym(dir, objects_dir, acronym);
  EXPECT_EQ(summary.files, 2u);
  EXPECT_EQ(objects::read_grasp_poses(acronym / "box_a.h5").size(), 36u);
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
  EXPECT_THROW_MESSAGE(objects::read_grasp_poses(dir / "missing.h5"), (dir / "missing.h5").string(),
                       "does not exist");
  std::ofstream(dir / "garbage.h5") << "not hdf5";
  EXPECT_THROW_MESSAGE(objects::read_grasp_poses(dir / "garbage.h5"), (dir / "garbage.h5").string(),
                       "not a readable HDF5 file");
}

TEST(Labeling, InvalidConfigValuesAreRefused) {
  LabelConfig config = small_config();
  config.shake.translation_time_s = -1;
  // Named by its path in label.yaml, not by the section's own check.
  EXPECT_THROW_MESSAGE(Labeler(small_set(), config), "shake.translation_time_s", "must be >= 0",
                       "got -1");
  config = small_config();
  config.shards.shard_size = 0;
  EXPECT_THROW_MESSAGE(Labeler(small_set(), config), "shards.shard_size", "must be in [1, ",
                       "got 0");
  config = small_config();
  config.shake.motions = {"forward", "wiggle"};
  EXPECT_THROW_MESSAGE(Labeler(small_set(), config), "shake.motions", "unknown motion 'wiggle'");
}

TEST(Labeling, DefaultConfigFileHoldsTheBuiltInDefaults) {
  const std::string path = std::string(GRASPFLOW_SOURCE_DIR) + "/configs/label.yaml";
  EXPECT_EQ(config_to_yaml(load_config<LabelConfig>(path)), config_to_yaml(LabelConfig{}));
}

// The ACRONYM preset's file lists only what differs from the defaults and loads as the preset.
TEST(Labeling, AcronymPresetFileIsThePreset) {
  const std::string path = std::string(GRASPFLOW_SOURCE_DIR) + "/configs/label-acronym.yaml";
  const LabelConfig preset = acronym_label_config();
  EXPECT_EQ(config_to_yaml(load_config<LabelConfig>(path)), config_to_yaml(preset));
  EXPECT_EQ(preset.robust.replicas, 5);
  LabelConfig defaults;
  defaults.robust.replicas = 5;  // everything else is the default
  EXPECT_EQ(config_to_yaml(preset), config_to_yaml(defaults));
}

// A trial stops once the object is lost (touching neither finger, its centre of mass
// lost_distance_m from where it was gripped): the label must be the one the full trial gives. One
// object of each category, the full trials run with a lost distance no object can reach.
TEST(Labeler, StoppingALostObjectEarlyKeepsEveryLabel) {
  std::vector<objects::ObjectModel> set;
  for (const std::string& category : objects::object_categories())
    set.push_back(objects::generate_object(category, 0, 1));
  LabelConfig config;
  config.seed = 9;
  config.grasps_per_object = 60;
  const std::vector<GraspRecord> stopping = Labeler(set, config).label_range(0, 60 * set.size());
  config.shake.lost_distance_m = 1e9;
  const std::vector<GraspRecord> full = Labeler(set, config).label_range(0, 60 * set.size());
  ASSERT_EQ(stopping.size(), full.size());
  std::int64_t stopped = 0, steps_saved = 0, steps_full = 0, dropped = 0;
  for (std::size_t g = 0; g < full.size(); ++g) {
    SCOPED_TRACE(fmt::format("{} grasp {}", set[g / 60].name, g % 60));
    EXPECT_EQ(stopping[g].result.outcome, full[g].result.outcome);
    EXPECT_LE(stopping[g].mj_steps, full[g].mj_steps);
    stopped += stopping[g].mj_steps < full[g].mj_steps;
    steps_saved += static_cast<std::int64_t>(full[g].mj_steps - stopping[g].mj_steps);
    steps_full += static_cast<std::int64_t>(full[g].mj_steps);
    dropped += full[g].result.outcome == Outcome::kDropped;
  }
  std::printf("%zu grasps, %lld dropped; %lld trials stopped early, %.1f %% of the steps saved\n",
              full.size(), static_cast<long long>(dropped), static_cast<long long>(stopped),
              100.0 * static_cast<double>(steps_saved) / static_cast<double>(steps_full));
  EXPECT_GT(stopped, 0) << "some trial stops early, or this test checks nothing";
}

// --- Robust labels (issue 23 item 5; labeler.h RobustConfig) ---

// A few built-in objects (instance 0 of four categories).
std::vector<objects::ObjectModel> built_in_objects() {
  std::vector<objects::ObjectModel> set;
  for (const char* category : {"box", "cylinder", "bottle", "mug"})
    set.push_back(objects::generate_object(category, 0, 1));
  return set;
}

constexpr int kPerObject = 40;

LabelConfig robust_config(int replicas, int per_object) {
  LabelConfig config;
  config.seed = 5;
  config.grasps_per_object = per_object;
  config.robust.replicas = replicas;
  return config;
}

// Derived by hand: a 76 mm cylinder across its body at its middle, the fingers at the 80 mm
// aperture: the pads' inner faces at x = +-40 mm, the body at +-38 mm, 2 mm per finger (the
// finger's inner side runs further out below the pad: the pads are the nearest). With position
// noise e ~ N(0, sigma^2) along the closing axis only, a replica starts clear when
// -c < e < c: P = erf(c / (sigma sqrt 2)) = 0.576 for c = 2 mm, sigma = 2.5 mm. The clearances
// are measured on the hand's geometry (the checker's), so the expected share follows them.
TEST(RobustLabels, AGraspAtFullApertureStartsClearAsOftenAsTheNormalLawSays) {
  // 64 sides, a vertex at angle 0: the body spans x +-38 mm exactly at y = 0.
  const objects::ObjectModel can = objects::make_cylinder_object("can76", 0.038, 0.06, 64);
  ShakeConfig shake;
  shake.motions.clear();  // the question is the start: close and judge, no motions
  GraspSim sim(can, {}, shake);
  const Pose X_OG = top_down_grasp(Vec3::Zero());  // closing along x_O, pad centre at the middle
  ASSERT_EQ(sim.checker.check(X_OG), GeometricVerdict::kClear);
  // How far the hand moves along +x_G (sign +1) or -x_G before it touches the body.
  auto clearance = [&](double sign) {
    double clear = 0, hit = 0.01;
    auto moved = [&](double d) {
      Pose X = X_OG;
      X.translation() += sign * d * X_OG.linear().col(0);
      return X;
    };
    EXPECT_TRUE(sim.checker.hand_collides(moved(hit)));
    while (hit - clear > 1e-7) {
      const double mid = (clear + hit) / 2;
      (sim.checker.hand_collides(moved(mid)) ? hit : clear) = mid;
    }
    return clear;
  };
  const double c_plus = clearance(1), c_minus = clearance(-1);
  std::printf("clearance per finger: %.4f mm (+x), %.4f mm (-x)\n", 1000 * c_plus, 1000 * c_minus);
  EXPECT_NEAR(c_plus, 0.002, 2e-5);
  EXPECT_NEAR(c_minus, 0.002, 2e-5);

  RobustConfig robust;
  robust.replicas = 601;  // replica 0 is the nominal pose: 600 perturbed ones
  robust.position_sigma_m = {0.0025, 0, 0};
  robust.rotation_sigma_rad = 0;
  robust.com_sigma_m = 0;
  robust.stop_when_decided = false;
  const RobustLabel label =
      label_grasp_robust(sim.checker, sim.test, robust, sim.data, X_OG, {7, 0, 0});
  ASSERT_EQ(label.trials, robust.replicas);
  int clear = 0;
  for (int r = 1; r < label.trials; ++r) {
    const Outcome o = label.replica_outcomes[static_cast<std::size_t>(r)];
    EXPECT_NE(o, Outcome::kEmpty) << r;  // a few mm along x keeps the body between the fingers
    clear += o != Outcome::kCollision;
  }
  EXPECT_EQ(label.shake_tests, clear + 1);
  const double sigma = robust.position_sigma_m[0], n = robust.replicas - 1;
  const double p = 0.5 * (std::erf(c_plus / (sigma * std::sqrt(2.0))) +
                          std::erf(c_minus / (sigma * std::sqrt(2.0))));
  EXPECT_NEAR(p, 0.576, 0.001);
  const double share = clear / n, band = 3 * std::sqrt(p * (1 - p) / n);
  std::printf("clear at the start: %d of %.0f = %.3f; expected %.3f +- %.3f (3 sd)\n", clear, n,
              share, p, band);
  EXPECT_NEAR(share, p, band);
  // Only a clear start can hold (no motions here: held = closed on the can).
  EXPECT_LE(label.successes, label.shake_tests);
  std::printf("held: %d of %d replicas\n", label.successes, label.trials);
}

TEST(RobustLabels, OneReplicaIsThePlainLabelerBitForBit) {
  const std::vector<objects::ObjectModel> set = built_in_objects();
  Labeler labeler(set, robust_config(1, kPerObject));
  const std::vector<GraspRecord> records = labeler.label_range(0, labeler.total_grasps());
  ASSERT_GE(records.size(), 100u);
  // And with five replicas, each grasp's replica 0 is that same trial, though the worker's data
  // ran perturbed replicas (its own model copy) before it.
  Labeler five(set, robust_config(5, kPerObject));
  const std::vector<GraspRecord> robust = five.label_range(0, five.total_grasps());
  int shaken = 0;
  for (std::size_t k = 0; k < set.size(); ++k) {
    GraspSim sim(set[k], labeler.config().world, labeler.config().shake);
    for (int i = 0; i < kPerObject; ++i) {
      const std::size_t g = k * kPerObject + static_cast<std::size_t>(i);
      const GraspRecord& r = records[g];
      const TrialResult plain = sim.label(r.X_OG);
      SCOPED_TRACE(fmt::format("{} grasp {}", set[k].name, i));
      EXPECT_EQ(r.result.outcome, plain.outcome);
      EXPECT_EQ(r.result.steps, plain.steps);
      EXPECT_EQ(r.result.closing_linear_m, plain.closing_linear_m);
      EXPECT_EQ(r.result.closing_angular_rad, plain.closing_angular_rad);
      EXPECT_EQ(r.result.shaking_linear_m, plain.shaking_linear_m);
      EXPECT_EQ(r.result.shaking_angular_rad, plain.shaking_angular_rad);
      EXPECT_EQ(r.result.closing_com_m, plain.closing_com_m);
      EXPECT_EQ(r.result.shaking_com_m, plain.shaking_com_m);
      EXPECT_EQ(r.result.final_width_m, plain.final_width_m);
      EXPECT_EQ(r.result.sim_time_s, plain.sim_time_s);
      const bool simulated = plain.steps > 0;
      shaken += simulated;
      EXPECT_EQ(r.replica_trials, simulated ? 1 : 0);
      EXPECT_EQ(r.replica_successes, plain.held() ? 1 : 0);
      // Five replicas: the stored motions are the nominal trial's.
      const GraspRecord& f = robust[g];
      EXPECT_EQ(f.result.steps, plain.steps);
      EXPECT_EQ(f.result.shaking_linear_m, plain.shaking_linear_m);
      EXPECT_EQ(f.result.final_width_m, plain.final_width_m);
      if (!simulated) {
        EXPECT_EQ(f.result.outcome, plain.outcome);  // one prefilter per grasp
      }
      EXPECT_EQ(f.replica_trials > 0, simulated);
    }
  }
  EXPECT_GT(shaken, 10);
}

TEST(RobustLabels, SameSeedSameReplicasWhateverTheThreadCountAndStoppingEarlyKeepsTheLabels) {
  const std::vector<objects::ObjectModel> set = built_in_objects();
  LabelConfig config = robust_config(5, kPerObject);
  config.robust.friction_sigma = 0.2;  // every noise on: pose, centre of mass, friction
  Labeler labeler(set, config);
  std::vector<GraspRecord> one, two;
  tbb::task_arena(1).execute([&] { one = labeler.label_range(0, labeler.total_grasps()); });
  tbb::task_arena(2).execute([&] { two = labeler.label_range(0, labeler.total_grasps()); });
  ASSERT_EQ(one.size(), two.size());
  ASSERT_GE(one.size(), 100u);
  for (std::size_t g = 0; g < one.size(); ++g) {
    EXPECT_EQ(one[g].result.outcome, two[g].result.outcome) << g;
    EXPECT_EQ(one[g].replica_successes, two[g].replica_successes) << g;
    EXPECT_EQ(one[g].replica_trials, two[g].replica_trials) << g;
    EXPECT_EQ(one[g].mj_steps, two[g].mj_steps) << g;
  }
  // Every replica run: the same labels, and never fewer successes needed.
  config.robust.stop_when_decided = false;
  Labeler all(set, config);
  const std::vector<GraspRecord> every = all.label_range(0, all.total_grasps());
  int trials_stopping = 0, trials_all = 0, shaken = 0, held = 0, mixed = 0;
  for (std::size_t g = 0; g < one.size(); ++g) {
    const GraspRecord &a = one[g], &b = every[g];
    EXPECT_EQ(a.result.outcome, b.result.outcome) << g;
    EXPECT_EQ(a.result.held(), 2 * b.replica_successes >= b.replica_trials && b.replica_trials)
        << g;
    EXPECT_LE(a.replica_trials, b.replica_trials) << g;
    EXPECT_EQ(b.replica_trials, a.replica_trials > 0 ? 5 : 0) << g;
    trials_stopping += a.replica_trials;
    trials_all += b.replica_trials;
    shaken += b.replica_trials > 0;
    held += a.result.held();
    mixed += b.replica_successes > 0 && b.replica_successes < b.replica_trials;
  }
  std::printf(
      "%zu grasps, %d past the checks, %d held, %d with mixed replicas; replicas run: %d "
      "stopping when decided, %d all (%.0f %% saved)\n",
      one.size(), shaken, held, mixed, trials_stopping, trials_all,
      100.0 * (trials_all - trials_stopping) / std::max(trials_all, 1));
  EXPECT_GT(shaken, 10);
  EXPECT_GT(held, 0);
  EXPECT_LT(trials_stopping, trials_all);
}

// A replica's centre of mass and friction live in the worker's own model copy: they change the
// trial, the shared World stays as compiled, and a nominal trial afterwards is bit for bit the
// first.
TEST(RobustLabels, CentreOfMassAndFrictionChangeTheTrialNotTheWorld) {
  objects::ObjectModel box = objects::make_box_object("box", Vec3(0.04, 0.04, 0.12), 300.0, 0.5);
  GraspSim sim(box);
  const Pose X_OG = top_down_grasp(Vec3(0, 0, 0.04));  // 2 cm below the top, across x
  const mjModel* shared = sim.world.model();
  const int b = sim.world.object_body, g = sim.world.object_first_geom;
  const std::vector<double> ipos(shared->body_ipos + 3 * b, shared->body_ipos + 3 * b + 3);
  const double friction = shared->geom_friction[3 * g];
  const TrialResult nominal = sim.test.run(sim.data, X_OG);
  ASSERT_TRUE(nominal.held());
  // The centre of mass 4 cm further from the grasp: the pitch turns it more in the pads.
  sim.data.set_object_perturbation(Vec3(0, 0, -0.04), 1.0);
  EXPECT_NE(sim.data.model(), shared);
  EXPECT_EQ(sim.data.model()->body_ipos[3 * b + 2], ipos[2] - 0.04);
  const TrialResult far_com = sim.test.run(sim.data, X_OG);
  EXPECT_GT(far_com.shaking_angular_rad, nominal.shaking_angular_rad);
  // Almost no friction: the shake pulls it out.
  sim.data.set_object_perturbation(Vec3::Zero(), 0.002);
  EXPECT_EQ(sim.data.model()->geom_friction[3 * g], friction * 0.002);
  EXPECT_EQ(sim.data.model()->body_ipos[3 * b + 2], ipos[2]);  // each change from the World's
  EXPECT_EQ(sim.test.run(sim.data, X_OG).outcome, Outcome::kDropped);
  // Back to nominal: the World's own model, the same trial to the bit.
  sim.data.set_object_perturbation(Vec3::Zero(), 1.0);
  EXPECT_EQ(sim.data.model(), shared);
  const TrialResult again = sim.test.run(sim.data, X_OG);
  EXPECT_EQ(again.steps, nominal.steps);
  EXPECT_EQ(again.shaking_linear_m, nominal.shaking_linear_m);
  EXPECT_EQ(again.shaking_angular_rad, nominal.shaking_angular_rad);
  EXPECT_EQ(again.final_width_m, nominal.final_width_m);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(shared->body_ipos[3 * b + k], ipos[static_cast<std::size_t>(k)]);
  EXPECT_EQ(shared->geom_friction[3 * g], friction);
}

TEST(RobustLabels, ReplicaZeroIsNominalAndTheNoiseIsSeeded) {
  RobustConfig robust;
  const GraspStream stream{3, 1, 17};
  const ReplicaPerturbation zero = replica_perturbation(robust, stream, 0);
  EXPECT_TRUE(zero.X_GGr.isApprox(Pose::Identity(), 0.0));
  EXPECT_EQ(zero.com_offset_O, Vec3::Zero());
  EXPECT_EQ(zero.friction_scale, 1.0);
  const ReplicaPerturbation a = replica_perturbation(robust, stream, 2);
  const ReplicaPerturbation b = replica_perturbation(robust, stream, 2);
  EXPECT_TRUE(a.X_GGr.isApprox(b.X_GGr, 0.0));
  EXPECT_EQ(a.com_offset_O, b.com_offset_O);
  EXPECT_FALSE(a.X_GGr.isApprox(replica_perturbation(robust, stream, 3).X_GGr, 1e-12));
  EXPECT_FALSE(a.X_GGr.isApprox(replica_perturbation(robust, {3, 1, 18}, 2).X_GGr, 1e-12));
  EXPECT_FALSE(a.X_GGr.isApprox(replica_perturbation(robust, {4, 1, 17}, 2).X_GGr, 1e-12));
  EXPECT_EQ(a.friction_scale, 1.0);  // friction_sigma 0: FleX perturbs no friction
  // Switching one noise off leaves the others' draws as they were.
  RobustConfig no_com = robust;
  no_com.com_sigma_m = 0;
  const ReplicaPerturbation c = replica_perturbation(no_com, stream, 2);
  EXPECT_TRUE(c.X_GGr.isApprox(a.X_GGr, 0.0));
  EXPECT_EQ(c.com_offset_O, Vec3::Zero());
  // The spread: sigma per axis over many replicas.
  double sx = 0, sz = 0, sr = 0, sc = 0;
  const int n = 4000;
  for (int r = 1; r <= n; ++r) {
    const ReplicaPerturbation p = replica_perturbation(robust, stream, r);
    sx += std::pow(p.X_GGr.translation().x(), 2);
    sz += std::pow(p.X_GGr.translation().z(), 2);
    sr += std::pow(Eigen::AngleAxisd(p.X_GGr.linear()).angle(), 2) / 3;
    sc += p.com_offset_O.squaredNorm() / 3;
  }
  EXPECT_NEAR(std::sqrt(sx / n), 0.0025, 0.0025 * 0.05);
  EXPECT_NEAR(std::sqrt(sz / n), 0.0025, 0.0025 * 0.05);
  EXPECT_NEAR(std::sqrt(sr / n), 0.01, 0.01 * 0.05);
  EXPECT_NEAR(std::sqrt(sc / n), 0.01, 0.01 * 0.05);
}

TEST(RobustLabels, BadValuesAreRefusedNamingTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"robust:\n  replicas: 0\n", "robust.replicas"},
      {"robust:\n  replicas: 2.5\n", "robust.replicas"},
      {"robust:\n  success_threshold: 0\n", "robust.success_threshold"},
      {"robust:\n  success_threshold: 1.5\n", "robust.success_threshold"},
      {"robust:\n  position_sigma_m: [0.0025, -0.001, 0]\n", "robust.position_sigma_m"},
      {"robust:\n  position_sigma_m: 0.0025\n", "robust.position_sigma_m"},
      {"robust:\n  rotation_sigma_rad: -0.01\n", "robust.rotation_sigma_rad"},
      {"robust:\n  com_sigma_m: -1\n", "robust.com_sigma_m"},
      {"robust:\n  friction_sigma: 5\n", "robust.friction_sigma"},
      {"robust:\n  stop_when_decided: maybe\n", "robust.stop_when_decided"},
      {"robust:\n  replica: 5\n", "replica"},
  };
  for (const auto& [text, field] : cases) {
    SCOPED_TRACE(text);
    LabelConfig config;
    EXPECT_THROW_MESSAGE(load_config_text(text, "bad.yaml", config), "bad.yaml:2", field);
  }
  // Values set in code are checked by the labeler the same way.
  LabelConfig config = small_config();
  config.robust.replicas = 0;
  EXPECT_THROW_MESSAGE(Labeler(small_set(), config), "robust.replicas");
  config = small_config();
  config.robust.success_threshold = 0;
  EXPECT_THROW_MESSAGE(Labeler(small_set(), config), "robust.success_threshold");
}

}  // namespace
}  // namespace graspflow::sim
