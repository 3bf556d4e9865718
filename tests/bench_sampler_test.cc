// The antipodal sampler: grasps on a box and a cylinder are antipodal on the true surface and
// collision-free; the sequence depends on the seed only; the shipped config is the default.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "graspflow/bench/antipodal_sampler.h"
#include "graspflow/bench/grasp_file.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/mesh.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/sim/world.h"
#include "test_support.h"

namespace graspflow::bench {
namespace {

// Where a flat finger closing along `dir` (+x or -x of G) first touches the object: among rays
// along dir over the finger's face (heuristic finger: hand_depth back from the fingertips,
// hand_height wide), the hit reached first. Returns false if no ray hits.
bool first_contact(const objects::TriangleMesh& surface, const Pose& X_OG, double dir,
                   const AntipodalConfig& config, Vec3& normal_G) {
  double best = 1e9;
  bool found = false;
  const Pose X_GO = X_OG.inverse();
  const double start = 0.5 * config.outer_diameter_m;
  for (int iz = 0; iz <= 18; ++iz)
    for (int iy = -4; iy <= 4; ++iy) {
      const double z = grasp_frame::kFingertipZ - config.hand_depth_m * iz / 18.0;
      const double y = 0.5 * config.hand_height_m * iy / 4.0;
      const Vec3 origin_G(-dir * start, y, z);
      const Vec3 dir_G(dir, 0, 0);
      const auto hits = objects::ray_hits(surface, X_OG * origin_G, X_OG.linear() * dir_G);
      if (hits.empty() || hits.front().distance > 2 * start) continue;
      if (hits.front().distance < best) {
        best = hits.front().distance;
        normal_G = X_GO.linear() * objects::triangle_normal(surface, hits.front().triangle);
        found = true;
      }
    }
  return found;
}

void expect_antipodal_and_free(const objects::ObjectModel& object, std::size_t count) {
  const AntipodalConfig config;
  const AntipodalSampler sampler(object, mesh_cloud(object, config.cloud_points, 11), config);
  SamplerStats stats;
  const auto grasps = sampler.sample(count, 5, &stats);
  ASSERT_EQ(grasps.size(), count) << "samples " << stats.samples;
  const sim::World world(object, sim::WorldConfig{});
  const sim::GraspChecker checker(world);
  const objects::TriangleMesh surface = object.surface();
  const double cos_cone = std::cos(config.friction_cone_deg * std::numbers::pi / 180);
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const Pose& X = grasps[i].X_OG;
    ASSERT_LT(orthonormality_error(X.linear()), 1e-9);
    EXPECT_EQ(checker.check(X), sim::GeometricVerdict::kClear) << "grasp " << i;
    Vec3 n_minus, n_plus;
    ASSERT_TRUE(first_contact(surface, X, +1, config, n_minus)) << "grasp " << i;
    ASSERT_TRUE(first_contact(surface, X, -1, config, n_plus)) << "grasp " << i;
    // The finger at -x meets a face whose outward normal points to -x, and vice versa.
    EXPECT_GE(-n_minus.x(), cos_cone) << "grasp " << i << " normal " << n_minus.transpose();
    EXPECT_GE(n_plus.x(), cos_cone) << "grasp " << i << " normal " << n_plus.transpose();
    EXPECT_GE(grasps[i].score, 0.0);
    EXPECT_LE(grasps[i].score, 1.0);
  }
}

TEST(AntipodalSampler, GraspsOnABoxAreAntipodalAndCollisionFree) {
  expect_antipodal_and_free(objects::make_box_object("box", Vec3(0.05, 0.07, 0.12)), 150);
}

TEST(AntipodalSampler, GraspsOnACylinderAreAntipodalAndCollisionFree) {
  expect_antipodal_and_free(objects::make_cylinder_object("cylinder", 0.03, 0.14, 32), 150);
}

TEST(AntipodalSampler, DeterministicBySeedWhateverTheThreads) {
  const objects::ObjectModel object = objects::make_cylinder_object("cylinder", 0.03, 0.1, 32);
  AntipodalConfig config;
  config.batch_samples = 64;
  const AntipodalSampler sampler(object, mesh_cloud(object, config.cloud_points, 1), config);
  std::vector<SampledGrasp> one, two, other;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = sampler.sample(400, 9);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = sampler.sample(400, 9);
    other = sampler.sample(400, 10);
  }
  config.batch_samples = 1000;
  const AntipodalSampler big_batches(object, mesh_cloud(object, config.cloud_points, 1), config);
  const auto three = big_batches.sample(400, 9);
  ASSERT_EQ(one.size(), 400u);
  ASSERT_EQ(two.size(), 400u);
  ASSERT_EQ(three.size(), 400u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].X_OG.matrix(), two[i].X_OG.matrix()) << i;
    EXPECT_EQ(one[i].X_OG.matrix(), three[i].X_OG.matrix()) << i;
    EXPECT_EQ(one[i].score, two[i].score) << i;
  }
  EXPECT_NE(one[0].X_OG.matrix(), other[0].X_OG.matrix());
}

TEST(AntipodalSampler, GraspFileRoundTrips) {
  const testing::TempDir dir;
  const auto path = dir / "grasps.h5";
  GraspFile file;
  Pose X = Pose::Identity();
  X.translation() = Vec3(0.1, 0.2, 0.3);
  file.X_OG = {X, Pose::Identity()};
  file.scores = {0.5, 0.25};
  file.object = "box";
  file.sampler = "antipodal";
  file.cloud_from = "mesh";
  file.seed = 42;
  file.config_yaml = config_to_yaml(AntipodalConfig{});
  write_grasp_file(path, file);
  const GraspFile back = read_grasp_file(path);
  EXPECT_EQ(back.X_OG[0].matrix(), X.matrix());
  EXPECT_EQ(back.scores, file.scores);
  EXPECT_EQ(back.object, "box");
  EXPECT_EQ(back.cloud_from, "mesh");
  EXPECT_EQ(back.seed, 42u);
}

TEST(AntipodalSampler, ShippedConfigEqualsTheDefaults) {
  const auto loaded = load_config<AntipodalConfig>(std::filesystem::path(GRASPFLOW_SOURCE_DIR) /
                                                   "configs/sampler.yaml");
  EXPECT_EQ(config_to_yaml(loaded), config_to_yaml(AntipodalConfig{}));
  AntipodalConfig bad;
  bad.finger_width_m = 0.07;  // fingers wider than half the outer diameter
  EXPECT_THROW_MESSAGE(check_antipodal_config(bad), "outer_diameter_m", "no aperture",
                       "finger_width_m 0.07");
}

}  // namespace
}  // namespace graspflow::bench
