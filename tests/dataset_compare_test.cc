// graspflow compare: the statistics against hand-computed values, the bins, the readers of both
// formats, and the command end to end (constructed files with known figures, and a real
// `graspflow label --poses` output against an ACRONYM file).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/dataset.h"
#include "graspflow/dataset/label_compare.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "test_support.h"

namespace graspflow::dataset {
namespace {

using namespace graspflow::sim;  // the records and the physics that the files hold

using graspflow::testing::read_bytes;
using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;
using json = nlohmann::json;
namespace fs = std::filesystem;
using graspflow::testing::error_of;

Agreement from_counts(std::uint64_t hh, std::uint64_t hd, std::uint64_t dh, std::uint64_t dd) {
  Agreement a;
  a.counts[1][1] = hh;
  a.counts[1][0] = hd;
  a.counts[0][1] = dh;
  a.counts[0][0] = dd;
  return a;
}

// A grasp whose approach axis makes `angle_deg` with straight down (0,0,-1) and whose pad centre
// is `distance_m` from `com_O` along x.
Pose grasp_at(double angle_deg, double distance_m, const Vec3& com_O = Vec3::Zero()) {
  const double a = angle_deg * std::numbers::pi / 180;
  const Vec3 approach_O(0, std::sin(a), -std::cos(a));
  Pose X_OG = Pose::Identity();
  X_OG.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), approach_O).toRotationMatrix();
  const Vec3 pad_O = com_O + Vec3(distance_m, 0, 0);
  X_OG.translation() = pad_O - X_OG.linear() * Vec3(0, 0, grasp_frame::kTcpZ);
  return X_OG;
}

// An ACRONYM-layout file: poses, one object_in_gripper per quality group, /object/com.
void write_acronym(const fs::path& path, const std::vector<Pose>& X_OG,
                   const std::vector<std::pair<std::string, std::vector<std::int64_t>>>& groups,
                   const Vec3& com_O) {
  h5::File file = h5::File::create(path);
  const h5::Location root = file.root();
  objects::write_grasp_poses(h5::group(root, "grasps"), X_OG);
  for (const auto& [name, labels] : groups)
    h5::write<std::int64_t>(h5::group(root, "grasps/qualities/" + name), "object_in_gripper",
                            labels, {labels.size()});
  h5::write<double>(h5::group(root, "object"), "com", std::span<const double>(com_O.data(), 3),
                    {3});
  file.close();
}

objects::ObjectModel test_box(const std::string& name) {
  objects::ObjectModel box = objects::make_box_object(name, Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  return box;
}

// A shard of grasps with the given outcomes (label = outcome is held), object `object_index`.
void write_test_shard(const fs::path& path, const std::vector<Pose>& X_OG,
                      const std::vector<Outcome>& outcomes,
                      const std::vector<objects::ObjectModel>& objects,
                      const std::vector<std::int32_t>& object_index = {},
                      const std::vector<std::int64_t>& grasp_index = {}) {
  std::vector<GraspRecord> records(X_OG.size());
  for (std::size_t i = 0; i < X_OG.size(); ++i) {
    records[i].X_OG = X_OG[i];
    records[i].object_index = object_index.empty() ? 0 : object_index[i];
    records[i].grasp_index = grasp_index.empty() ? static_cast<std::int64_t>(i) : grasp_index[i];
    records[i].result.outcome = outcomes[i];
  }
  write_shard(path, records, objects, {"", 1, 0, 1, 0}, 0);
}

TEST(CompareStats, KappaAgreementAndFlipRatesByHand) {
  // n = 50: p_o = 35/50 = 0.7; p_A = 25/50, p_B = 30/50; p_e = 0.5*0.6 + 0.5*0.4 = 0.5;
  // kappa = (0.7 - 0.5) / (1 - 0.5) = 0.4.
  const Agreement a = from_counts(20, 5, 10, 15);
  EXPECT_EQ(a.n(), 50u);
  EXPECT_DOUBLE_EQ(*a.agreement(), 0.7);
  EXPECT_NEAR(*a.kappa(), 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(*a.positive_rate_a(), 0.5);
  EXPECT_DOUBLE_EQ(*a.positive_rate_b(), 0.6);
  EXPECT_DOUBLE_EQ(*a.flip_held_to_dropped(), 0.2);  // 5 of A's 25 held
  EXPECT_DOUBLE_EQ(*a.flip_dropped_to_held(), 0.4);  // 10 of A's 25 dropped
  // n = 100: p_o = 0.6; p_A = 0.6, p_B = 0.7; p_e = 0.42 + 0.12 = 0.54; kappa = 0.06 / 0.46.
  const Agreement b = from_counts(45, 15, 25, 15);
  EXPECT_DOUBLE_EQ(*b.agreement(), 0.6);
  EXPECT_NEAR(*b.kappa(), 0.06 / 0.46, 1e-12);
  // Perfect disagreement of two varying raters: kappa -1.
  EXPECT_NEAR(*from_counts(0, 5, 5, 0).kappa(), -1.0, 1e-12);
}

TEST(CompareStats, KappaUndefinedWhenBothRatersConstant) {
  const Agreement same = from_counts(10, 0, 0, 0);
  EXPECT_FALSE(same.kappa().has_value());
  EXPECT_DOUBLE_EQ(*same.agreement(), 1.0);
  EXPECT_FALSE(same.flip_dropped_to_held().has_value());  // A never dropped
  const Agreement opposite = from_counts(0, 10, 0, 0);
  EXPECT_FALSE(opposite.kappa().has_value());
  EXPECT_DOUBLE_EQ(*opposite.agreement(), 0.0);
  // One constant rater: kappa is defined and 0 (agreement equals chance).
  const Agreement one = from_counts(6, 4, 0, 0);
  ASSERT_TRUE(one.kappa().has_value());
  EXPECT_NEAR(*one.kappa(), 0.0, 1e-12);
  const Agreement empty;
  EXPECT_FALSE(empty.kappa().has_value());
  EXPECT_FALSE(empty.agreement().has_value());

  // Through the report: null in JSON, n/a in text.
  LabelSet a, b;
  a.file = "a.h5";
  b.file = "b.h5";
  a.format = b.format = "acronym";
  for (int i = 0; i < 4; ++i) {
    a.X_OG.push_back(grasp_at(10.0 * i, 0.01));
    a.held.push_back(1);
    b.held.push_back(1);
  }
  b.X_OG = a.X_OG;
  const CompareReport report = compare_labels(a, b, {});
  const json j = json::parse(format_compare_json(report));
  EXPECT_TRUE(j["overall"]["kappa"].is_null());
  EXPECT_DOUBLE_EQ(j["overall"]["agreement"].get<double>(), 1.0);
  const std::string text = format_compare_text(report);
  EXPECT_CONTAINS(text, "kappa n/a");
}

TEST(CompareBins, EdgesAndBreakdowns) {
  std::vector<AgreementBin> bins = make_bins({0, 30, 60, 90, 180});
  ASSERT_EQ(bins.size(), 4u);
  for (double v : {0.0, 29.9, 30.0, 59.0, 60.0, 90.0, 180.0, 181.0, -1.0})
    add_to_bins(bins, v, true, true);
  EXPECT_EQ(bins[0].agreement.n(), 2u);  // 0, 29.9
  EXPECT_EQ(bins[1].agreement.n(), 2u);  // 30, 59
  EXPECT_EQ(bins[2].agreement.n(), 1u);  // 60
  EXPECT_EQ(bins[3].agreement.n(), 2u);  // 90 and 180 (closed); 181 and -1 in no bin
  EXPECT_THROW_MESSAGE(make_bins({0, 30, 30}), "edges must ascend", "30 then 30");

  EXPECT_NEAR(approach_angle_deg(grasp_at(0, 0), {0, 0, -1}), 0, 1e-9);
  EXPECT_NEAR(approach_angle_deg(grasp_at(45, 0), {0, 0, -1}), 45, 1e-9);
  EXPECT_NEAR(approach_angle_deg(grasp_at(180, 0), {0, 0, -1}), 180, 1e-9);
  // Horizontal approaches are exactly 90 (the [90, 180] bin) despite cos(pi/2) != 0.
  EXPECT_EQ(approach_angle_deg(grasp_at(90, 0), {0, 0, -1}), 90.0);
  EXPECT_EQ(approach_angle_deg(grasp_at(90, 0), {0, 0, 1}), 90.0);
  EXPECT_NEAR(approach_angle_deg(grasp_at(0, 0), {0, 0, 1}), 180, 1e-9);  // other down axis
  const Vec3 com(0.01, -0.02, 0.03);
  EXPECT_NEAR(pad_to_com_distance_m(grasp_at(70, 0.035, com), com), 0.035, 1e-12);

  // Per bin: angles 10, 40, 40, 100 degrees; distances 1, 3, 3, 7 cm; the 40-degree pair
  // disagrees once.
  LabelSet a, b;
  a.file = "a.h5";
  b.file = "b.h5";
  a.format = b.format = "acronym";
  const std::vector<std::pair<double, double>> grasps{
      {10, 0.01}, {40, 0.03}, {40, 0.03}, {100, 0.07}};
  for (const auto& [angle, distance] : grasps) a.X_OG.push_back(grasp_at(angle, distance, com));
  b.X_OG = a.X_OG;
  a.held = {1, 1, 0, 0};
  b.held = {1, 0, 0, 0};
  CompareOptions options;
  options.com_O = com;
  options.com_source = "test";
  const CompareReport r = compare_labels(a, b, options);
  ASSERT_EQ(r.by_approach_deg.size(), 4u);
  EXPECT_EQ(r.by_approach_deg[0].agreement.n(), 1u);
  EXPECT_EQ(r.by_approach_deg[1].agreement.n(), 2u);
  EXPECT_DOUBLE_EQ(*r.by_approach_deg[1].agreement.agreement(), 0.5);
  EXPECT_DOUBLE_EQ(*r.by_approach_deg[1].agreement.positive_rate_a(), 0.5);
  EXPECT_DOUBLE_EQ(*r.by_approach_deg[1].agreement.positive_rate_b(), 0.0);
  EXPECT_EQ(r.by_approach_deg[2].agreement.n(), 0u);
  EXPECT_EQ(r.by_approach_deg[3].agreement.n(), 1u);
  ASSERT_EQ(r.by_com_distance_cm.size(), 4u);
  EXPECT_EQ(r.by_com_distance_cm[0].agreement.n(), 1u);
  EXPECT_EQ(r.by_com_distance_cm[1].agreement.n(), 2u);
  EXPECT_EQ(r.by_com_distance_cm[2].agreement.n(), 0u);
  EXPECT_EQ(r.by_com_distance_cm[3].agreement.n(), 1u);
  EXPECT_TRUE(std::isinf(r.by_com_distance_cm[3].hi));
  // Without a COM the distance breakdown is omitted with a note.
  const CompareReport no_com = compare_labels(a, b, {});
  EXPECT_TRUE(no_com.by_com_distance_cm.empty());
  ASSERT_EQ(no_com.notes.size(), 1u);
  EXPECT_TRUE(json::parse(format_compare_json(no_com))["by_com_distance"].is_null());
}

TEST(CompareRead, AcronymQualityGroupsAndFormats) {
  TempDir tmp;
  const std::vector<Pose> poses{grasp_at(0, 0.01), grasp_at(50, 0.02), grasp_at(120, 0.05)};
  const fs::path acronym = tmp / "acronym.h5";
  write_acronym(acronym, poses, {{"flex", {1, 0, 0}}, {"mujoco", {0, 1, 1}}}, Vec3(0, 0, 0.01));

  const std::string ambiguous = error_of([&] { read_labels(acronym); });
  EXPECT_CONTAINS(ambiguous, "acronym.h5");
  EXPECT_CONTAINS(ambiguous, "flex, mujoco");
  const LabelSet mujoco = read_labels(acronym, {"mujoco", ""});
  EXPECT_EQ(mujoco.format, "acronym");
  EXPECT_EQ(mujoco.quality, "mujoco");
  EXPECT_EQ(mujoco.held, (std::vector<std::int8_t>{0, 1, 1}));
  ASSERT_TRUE(mujoco.com_O.has_value());
  EXPECT_DOUBLE_EQ(mujoco.com_O->z(), 0.01);
  EXPECT_TRUE(mujoco.outcome.empty());
  const std::string missing = error_of([&] { read_labels(acronym, {"physx", ""}); });
  EXPECT_CONTAINS(missing, "grasps/qualities/physx/object_in_gripper");

  const fs::path one = tmp / "one.h5";
  write_acronym(one, poses, {{"flex", {1, 0, 2}}}, Vec3::Zero());
  const std::string bad_value = error_of([&] { read_labels(one); });
  EXPECT_CONTAINS(bad_value, "row 2: 2 is not 0 or 1");

  // A float copy of the labels (0.0 / 1.0) reads the same.
  {
    h5::File f = h5::File::create(tmp / "float.h5");
    objects::write_grasp_poses(h5::group(f.root(), "grasps"), poses);
    const std::vector<double> labels{0.0, 1.0, 0.0};
    h5::write<double>(h5::group(f.root(), "grasps/qualities/flex"), "object_in_gripper", labels,
                      {3});
    f.close();
  }
  const LabelSet floats = read_labels(tmp / "float.h5");
  EXPECT_EQ(floats.held, (std::vector<std::int8_t>{0, 1, 0}));
  EXPECT_FALSE(floats.com_O.has_value());

  EXPECT_THROW_MESSAGE(read_labels(tmp / "nothere.h5"), "does not exist");
  {
    h5::File other = h5::File::create(tmp / "other.h5");
    const std::vector<double> x{1, 2};
    h5::write<double>(other.root(), "points", x, {2});
    other.close();
  }
  const std::string neither = error_of([&] { read_labels(tmp / "other.h5"); });
  EXPECT_CONTAINS(neither, "neither a graspflow shard");
  std::ofstream(tmp / "text.h5") << "not hdf5";
  EXPECT_THROW_MESSAGE(read_labels(tmp / "text.h5"), "text.h5");
}

TEST(CompareRead, ShardObjectSelectionAndPoseMatching) {
  TempDir tmp;
  const std::vector<objects::ObjectModel> objects{test_box("box_a"), test_box("box_b")};
  // Rows of two objects, box_a's out of grasp_index order.
  const std::vector<Pose> poses{grasp_at(0, 0.01), grasp_at(10, 0.01), grasp_at(20, 0.01),
                                grasp_at(30, 0.01)};
  const fs::path shard = tmp / "shard.h5";
  write_test_shard(shard, poses,
                   {Outcome::kHeld, Outcome::kCollision, Outcome::kDropped, Outcome::kHeld},
                   objects, {0, 1, 0, 1}, {1, 0, 0, 1});
  const std::string ambiguous = error_of([&] { read_labels(shard); });
  EXPECT_CONTAINS(ambiguous, "box_a, box_b");
  EXPECT_CONTAINS(ambiguous, "--object");
  EXPECT_THROW_MESSAGE(read_labels(shard, {"", "mug"}), "no grasps of object 'mug'");
  EXPECT_THROW_MESSAGE(read_labels(shard, {"flex", "box_a"}), "no quality groups");
  const LabelSet a = read_labels(shard, {"", "box_a"});
  EXPECT_EQ(a.object, "box_a");
  ASSERT_EQ(a.held.size(), 2u);
  // grasp_index 0 is file row 2 (dropped), grasp_index 1 is row 0 (held).
  EXPECT_EQ(a.held, (std::vector<std::int8_t>{0, 1}));
  EXPECT_EQ(a.outcome, (std::vector<std::int8_t>{static_cast<std::int8_t>(Outcome::kDropped),
                                                 static_cast<std::int8_t>(Outcome::kHeld)}));
  EXPECT_TRUE(a.X_OG[0].isApprox(poses[2]));
  const LabelSet b = read_labels(shard, {"", "box_b"});

  // Same count, different poses: the error names both files and the row.
  const std::string differ = error_of([&] { check_same_poses(a, b, 1e-6); });
  EXPECT_CONTAINS(differ, "row 0");
  EXPECT_CONTAINS(differ, "shard.h5 and");
  EXPECT_DOUBLE_EQ(check_same_poses(a, a, 0), 0.0);
  LabelSet shifted = a;
  shifted.X_OG[1].translation().x() += 5e-7;  // within the default tolerance
  EXPECT_NEAR(check_same_poses(a, shifted, 1e-6), 5e-7, 1e-12);
  EXPECT_THROW_MESSAGE(check_same_poses(a, shifted, 1e-7), "row 1");
  LabelSet shorter = a;
  shorter.X_OG.pop_back();
  EXPECT_THROW_MESSAGE(check_same_poses(a, shorter, 1e-6), "holds 2 grasps");
}

// Ten grasps with known bins: approach angles and pad-to-COM distances.
const std::vector<double> kAngles{0, 10, 40, 50, 70, 80, 100, 135, 170, 180};
const std::vector<double> kDistancesCm{1, 1, 3, 3, 5, 5, 7, 7, 10, 1};

TEST(CompareCommand, ShardAgainstAcronymJsonAndErrors) {
  TempDir tmp;
  const Vec3 com(0.002, 0.0, -0.004);
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < kAngles.size(); ++i)
    poses.push_back(grasp_at(kAngles[i], kDistancesCm[i] / 100, com));
  // A: labels 1 1 1 1 0 0 0 0 0 1; B (mujoco): 1 1 1 0 1 0 1 0 0 0.
  // held-held 3, held-dropped 2 (rows 3, 9), dropped-held 2 (rows 4 dropped, 6 collision),
  // dropped-dropped 3. p_o = 0.6, p_A = p_B = 0.5, p_e = 0.5: kappa = 0.2.
  const std::vector<Outcome> outcomes{Outcome::kHeld,      Outcome::kHeld,      Outcome::kHeld,
                                      Outcome::kHeld,      Outcome::kDropped,   Outcome::kDropped,
                                      Outcome::kCollision, Outcome::kCollision, Outcome::kEmpty,
                                      Outcome::kHeld};
  write_test_shard(tmp / "a.h5", poses, outcomes, {test_box("box_a")});
  write_acronym(
      tmp / "b.h5", poses,
      {{"flex", std::vector<std::int64_t>(10, 0)}, {"mujoco", {1, 1, 1, 0, 1, 0, 1, 0, 0, 0}}},
      com);

  std::string err, out;
  const std::string files = fmt::format("{} {}", (tmp / "a.h5").string(), (tmp / "b.h5").string());
  ASSERT_EQ(run_graspflow(fmt::format("compare {} --quality-b mujoco --json {}", files,
                                      (tmp / "out.json").string()),
                          &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "kappa 0.200");
  const json j = json::parse(read_bytes(tmp / "out.json"));
  EXPECT_EQ(j["schema"], "graspflow.compare");
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["a"]["path"], (tmp / "a.h5").string());
  EXPECT_EQ(j["a"]["format"], "graspflow.shard");
  EXPECT_EQ(j["a"]["object"], "box_a");
  EXPECT_EQ(j["b"]["format"], "acronym");
  EXPECT_EQ(j["b"]["quality"], "mujoco");
  EXPECT_EQ(j["grasps"], 10);
  const json& o = j["overall"];
  EXPECT_EQ(o["confusion"]["a_held_b_held"], 3);
  EXPECT_EQ(o["confusion"]["a_held_b_dropped"], 2);
  EXPECT_EQ(o["confusion"]["a_dropped_b_held"], 2);
  EXPECT_EQ(o["confusion"]["a_dropped_b_dropped"], 3);
  EXPECT_NEAR(o["agreement"].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(o["kappa"].get<double>(), 0.2, 1e-12);
  EXPECT_NEAR(o["flip_rate_held_to_dropped"].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(o["flip_rate_dropped_to_held"].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(o["positive_rate_a"].get<double>(), 0.5, 1e-12);
  // Outcomes of A where A said dropped and B held; B (ACRONYM) records none.
  EXPECT_EQ(j["disagreement_outcomes"]["a_when_a_dropped_b_held"]["dropped"], 1);
  EXPECT_EQ(j["disagreement_outcomes"]["a_when_a_dropped_b_held"]["collision"], 1);
  EXPECT_EQ(j["disagreement_outcomes"]["a_when_a_dropped_b_held"]["empty"], 0);
  EXPECT_TRUE(j["disagreement_outcomes"]["b_when_a_held_b_dropped"].is_null());
  // Bins: angles 0 10 | 40 50 | 70 80 | 100 135 170 180; distances 1 1 1 | 3 3 | 5 5 | 7 7 10.
  const json& approach = j["by_approach"]["bins"];
  ASSERT_EQ(approach.size(), 4u);
  EXPECT_EQ(approach[0]["n"], 2);
  EXPECT_EQ(approach[1]["n"], 2);
  EXPECT_EQ(approach[2]["n"], 2);
  EXPECT_EQ(approach[3]["n"], 4);
  EXPECT_EQ(approach[3]["hi"], 180.0);
  const json& distance = j["by_com_distance"]["bins"];
  ASSERT_EQ(distance.size(), 4u);
  EXPECT_EQ(distance[0]["n"], 3);
  EXPECT_EQ(distance[1]["n"], 2);
  EXPECT_EQ(distance[2]["n"], 2);
  EXPECT_EQ(distance[3]["n"], 3);
  EXPECT_TRUE(distance[3]["hi"].is_null());
  EXPECT_CONTAINS(j["by_com_distance"]["com_source"].get<std::string>(), "b.h5");
  EXPECT_NEAR(j["by_com_distance"]["com"][2].get<double>(), -0.004, 1e-15);
  // Rows 4 and 5 (distance 5 cm): A dropped both, B held row 4 only.
  EXPECT_NEAR(distance[2]["agreement"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(distance[2]["positive_rate_b"].get<double>(), 0.5, 1e-12);

  // --com overrides the file's COM: all pads then lie >= 6 cm away.
  ASSERT_EQ(run_graspflow(fmt::format("compare {} --quality-b mujoco --com 1,0,0 --json {}", files,
                                      (tmp / "com.json").string()),
                          &err, &out),
            0)
      << err;
  EXPECT_EQ(json::parse(read_bytes(tmp / "com.json"))["by_com_distance"]["bins"][3]["n"], 10);

  // Two quality groups and no choice: exit 1, naming the file and the groups.
  EXPECT_EQ(run_graspflow("compare " + files, &err, &out), 1);
  EXPECT_CONTAINS(err, "b.h5");
  EXPECT_CONTAINS(err, "flex, mujoco");
  // A constant B (flex, all dropped) against a varying A: kappa 0, not n/a.
  ASSERT_EQ(run_graspflow("compare " + files + " --quality-b flex", &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "kappa 0.000");

  // A pose off by 1e-4 in row 7: exit 1 naming both files and the row; no JSON written.
  std::vector<Pose> moved = poses;
  moved[7].translation().y() += 1e-4;
  write_acronym(tmp / "moved.h5", moved, {{"flex", std::vector<std::int64_t>(10, 1)}}, com);
  EXPECT_EQ(run_graspflow(fmt::format("compare {} {} --json {}", (tmp / "a.h5").string(),
                                      (tmp / "moved.h5").string(), (tmp / "bad.json").string()),
                          &err, &out),
            1);
  EXPECT_CONTAINS(err, "row 7");
  EXPECT_CONTAINS(err, "a.h5");
  EXPECT_CONTAINS(err, "moved.h5");
  EXPECT_FALSE(fs::exists(tmp / "bad.json"));
  // ...and passes with a looser tolerance.
  EXPECT_EQ(run_graspflow(fmt::format("compare {} {} --pose-tolerance 1e-3",
                                      (tmp / "a.h5").string(), (tmp / "moved.h5").string()),
                          &err, &out),
            0)
      << err;

  // A missing file: exit 1 naming it.
  EXPECT_EQ(
      run_graspflow("compare " + (tmp / "a.h5").string() + " " + (tmp / "missing.h5").string(),
                    &err, &out),
      1);
  EXPECT_CONTAINS(err, "missing.h5: file does not exist");
  // --help documents the options.
  ASSERT_EQ(run_graspflow("compare --help", &err, &out), 0);
  for (const char* option : {"--quality-a", "--quality-b", "--object", "--objects", "--com",
                             "--down-axis", "--pose-tolerance", "--json"})
    EXPECT_CONTAINS(out, option);
}

TEST(CompareCommand, LabelPosesOutputAgainstItsAcronymInput) {
  TempDir tmp;
  objects::write_object_set({test_box("box_a")}, tmp / "objects");
  // Top-down and tilted grasps around the box's centre, closing across its 5 cm side.
  std::vector<Pose> poses;
  for (int i = 0; i < 8; ++i) poses.push_back(grasp_at(15.0 * i, 0.005 * (i % 3)));
  std::vector<std::int64_t> flex{1, 1, 1, 1, 0, 0, 0, 0};
  write_acronym(tmp / "given.h5", poses, {{"flex", flex}}, Vec3(0.5, 0.5, 0.5));
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("label --objects {} --object box_a --poses {} --out {} -q",
                                      (tmp / "objects").string(), (tmp / "given.h5").string(),
                                      (tmp / "labeled.h5").string()),
                          &err, &out),
            0)
      << err;
  ASSERT_EQ(run_graspflow(fmt::format("compare {} {} --objects {} --json {}",
                                      (tmp / "labeled.h5").string(), (tmp / "given.h5").string(),
                                      (tmp / "objects").string(), (tmp / "out.json").string()),
                          &err, &out),
            0)
      << err;
  const json j = json::parse(read_bytes(tmp / "out.json"));
  EXPECT_EQ(j["grasps"], 8);
  EXPECT_EQ(j["a"]["object"], "box_a");
  EXPECT_EQ(j["max_pose_difference"], 0.0);  // label --poses keeps the poses bit for bit
  // The COM comes from the object set (--objects wins over the file's), the box's centre.
  EXPECT_CONTAINS(j["by_com_distance"]["com_source"].get<std::string>(), "box_a");
  EXPECT_NEAR(j["by_com_distance"]["com"][0].get<double>(), 0.0, 1e-9);
  // The confusion matrix matches the labels read independently.
  const LabelSet labeled = read_labels(tmp / "labeled.h5");
  std::uint64_t hh = 0, hd = 0;
  for (std::size_t i = 0; i < flex.size(); ++i) {
    hh += labeled.held[i] && flex[i];
    hd += labeled.held[i] && !flex[i];
  }
  EXPECT_EQ(j["overall"]["confusion"]["a_held_b_held"], hh);
  EXPECT_EQ(j["overall"]["confusion"]["a_held_b_dropped"], hd);
  std::uint64_t binned = 0;
  for (const json& bin : j["by_approach"]["bins"]) binned += bin["n"].get<std::uint64_t>();
  EXPECT_EQ(binned, 8u);
}

}  // namespace
}  // namespace graspflow::dataset
