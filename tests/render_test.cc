// Off-screen rendering and observations: depth back-projection, fused coverage, colours where
// the projection says, PNG round trips, bad input through the tool.
#include "graspflow/render/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <thread>

#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/render/observation.h"
#include "test_support.h"

namespace graspflow::render {
namespace {

namespace fs = std::filesystem;
using graspflow::testing::TempDir;

TEST(ObservationConfigFile, ShippedConfigEqualsTheDefaults) {
  const auto loaded =
      load_config<ObservationConfig>(fs::path(GRASPFLOW_SOURCE_DIR) / "configs/observation.yaml");
  EXPECT_EQ(config_to_yaml(loaded), config_to_yaml(ObservationConfig{}));
}

// Distance of p from the surface of the axis-aligned box of half extents h centred at 0.
double box_surface_distance(const Vec3& p, const Vec3& h) {
  const Vec3 q = p.cwiseAbs() - h;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return std::abs(outside + inside);
}

TEST(Render, DepthBufferConversionInvertsThePerspectiveMapping) {
  const double near = 0.004, far = 20.0;
  EXPECT_NEAR(depth_buffer_to_metres(0.0, near, far), near, 1e-12);
  EXPECT_NEAR(depth_buffer_to_metres(1.0, near, far), far, 1e-9);
  // OpenGL's mapping of eye depth z to the buffer: d = (1/near - 1/z) / (1/near - 1/far).
  for (double z : {0.01, 0.3, 0.5, 2.0}) {
    const double d = (1 / near - 1 / z) / (1 / near - 1 / far);
    EXPECT_NEAR(depth_buffer_to_metres(d, near, far), z, 1e-9 * z);
  }
}

TEST(Render, BackProjectedDepthOfABoxLandsOnItsFaces) {
  const Vec3 size(0.10, 0.06, 0.04);
  const objects::ObjectModel box = objects::make_box_object("box", size);
  ObservationConfig config;
  config.width = 320;
  config.height = 240;
  config.views = 4;
  config.elevation_deg = -35;
  RenderSceneOptions scene;
  scene.max_width = config.width;
  scene.max_height = config.height;
  OffscreenRenderer renderer(box, scene);
  std::size_t hits = 0;
  double worst = 0;
  for (const CameraSpec& spec : observation_cameras(box, config)) {
    const DepthImage depth = renderer.render_depth(spec);
    for (int v = 0; v < spec.height; ++v)
      for (int u = 0; u < spec.width; ++u) {
        const float z = depth.depth_m[std::size_t(v) * spec.width + u];
        if (z <= 0) continue;
        ++hits;
        const Vec3 p = depth.camera.back_project(u + 0.5, v + 0.5, z);
        worst = std::max(worst, box_surface_distance(p, 0.5 * size));
      }
  }
  EXPECT_GT(hits, 4000u);
  EXPECT_LT(worst, 0.001) << "a back-projected pixel lies " << worst * 1e3 << " mm off the box";
}

TEST(Render, FusedCloudOfACylinderCoversItsSide) {
  const double radius = 0.04, height = 0.12;
  const objects::ObjectModel cylinder =
      objects::make_cylinder_object("cylinder", radius, height, 48);
  ObservationConfig config;  // 4 views, 1024 points
  config.width = 320;
  config.height = 240;
  const Observation obs = observe(cylinder, config);
  ASSERT_EQ(obs.points.size(), 1024u);
  ASSERT_EQ(obs.normals.size(), 1024u);
  std::vector<double> angles;
  double worst_radial = 0;
  for (std::size_t i = 0; i < obs.points.size(); ++i) {
    const Vec3& p = obs.points[i];
    if (std::abs(p.z()) > 0.5 * height - 0.005) continue;  // caps
    const double r = std::hypot(p.x(), p.y());
    worst_radial = std::max(worst_radial, std::abs(r - radius));
    angles.push_back(std::atan2(p.y(), p.x()) * 180 / std::numbers::pi);
    // Side normals point away from the axis.
    EXPECT_GT(obs.normals[i].dot(Vec3(p.x(), p.y(), 0).normalized()), 0.8);
  }
  ASSERT_GT(angles.size(), 300u);
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + 360 - angles.back();
  for (std::size_t i = 1; i < angles.size(); ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
  EXPECT_LT(gap, 10.0) << "largest angular gap around the side, deg";
  EXPECT_LT(worst_radial, 0.002);  // voxel centroids of a 48-gon
}

TEST(Render, ARedObjectHasRedPixelsWhereTheProjectionSays) {
  const Vec3 size(0.08, 0.08, 0.08);
  const objects::ObjectModel box = objects::make_box_object("red_box", size);
  RenderSceneOptions scene;
  scene.max_width = 200;
  scene.max_height = 150;
  scene.object_color = {1, 0, 0, 1};
  OffscreenRenderer renderer(box, scene);
  CameraSpec spec;
  spec.width = 200;
  spec.height = 150;
  spec.distance_m = 0.5;
  spec.azimuth_deg = 30;
  spec.elevation_deg = -25;
  const Image image = renderer.render(spec);
  const CameraModel camera = renderer.camera_model(spec);
  ASSERT_EQ(image.rgb.size(), 200u * 150 * 3);
  auto red = [](const std::uint8_t* px) {
    return px[0] > 100 && px[0] > 2 * px[1] && px[0] > 2 * px[2];
  };
  auto neutral = [](const std::uint8_t* px) {
    return std::abs(px[0] - px[1]) < 8 && std::abs(px[1] - px[2]) < 8 && px[0] > 150;
  };
  // The projected centre and points inside the projected faces are red.
  double u = 0, v = 0;
  ASSERT_TRUE(camera.project(Vec3::Zero(), u, v));
  EXPECT_TRUE(red(image.pixel(int(u), int(v))));
  // Every red pixel lies within the bounding rectangle of the projected corners; pixels well
  // outside it are the neutral background.
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner(c & 1 ? 0.04 : -0.04, c & 2 ? 0.04 : -0.04, c & 4 ? 0.04 : -0.04);
    ASSERT_TRUE(camera.project(corner, u, v));
    umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v),
    vmax = std::max(vmax, v);
  }
  int red_pixels = 0, misplaced = 0, background = 0, not_neutral = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const bool inside =
          x + 0.5 >= umin - 1 && x + 0.5 <= umax + 1 && y + 0.5 >= vmin - 1 && y + 0.5 <= vmax + 1;
      if (red(image.pixel(x, y))) {
        ++red_pixels;
        misplaced += !inside;
      }
      const bool far_outside =
          x + 0.5 < umin - 3 || x + 0.5 > umax + 3 || y + 0.5 < vmin - 3 || y + 0.5 > vmax + 3;
      if (far_outside) {
        ++background;
        not_neutral += !neutral(image.pixel(x, y));
      }
    }
  EXPECT_GT(red_pixels, 0.5 * (umax - umin) * (vmax - vmin));
  EXPECT_EQ(misplaced, 0);
  EXPECT_GT(background, 1000);
  EXPECT_EQ(not_neutral, 0);
}

TEST(Render, PngsDecodeBack) {
  const TempDir dir;
  const objects::ObjectModel box = objects::make_box_object("box", Vec3(0.05, 0.05, 0.05));
  RenderSceneOptions scene;
  scene.max_width = 96;
  scene.max_height = 64;
  OffscreenRenderer renderer(box, scene);
  CameraSpec spec;
  spec.width = 96;
  spec.height = 64;
  spec.distance_m = 0.3;
  HandOverlay hand;
  hand.X_OG.translation() = Vec3(0, 0, -0.13);
  const Image image = renderer.render(spec, std::span(&hand, 1));
  write_png(dir / "snap.png", image);
  const Image back = read_png(dir / "snap.png");
  EXPECT_EQ(back.width, 96);
  EXPECT_EQ(back.height, 64);
  EXPECT_EQ(back.rgb, image.rgb);
  const Image grid = tile_images(std::vector<Image>{image, image, image}, 2);
  EXPECT_EQ(grid.width, 192);
  EXPECT_EQ(grid.height, 128);
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename(), "snap.png") << "temporary file left behind";
  EXPECT_THROW_MESSAGE(read_png(dir / "missing.png"), (dir / "missing.png").string(),
                       "cannot read PNG");
}

TEST(Render, ObservationRoundTripsThroughItsFile) {
  const TempDir dir;
  const objects::ObjectModel box = objects::make_box_object("box", Vec3(0.06, 0.05, 0.04));
  ObservationConfig config;
  config.width = 160;
  config.height = 120;
  config.points = 256;
  config.depth_noise_m = 0.001;
  config.seed = 3;
  const Observation a = observe(box, config);
  const Observation b = observe(box, config);
  ASSERT_EQ(a.points, b.points);  // seeded noise: the same cloud
  config.seed = 4;
  EXPECT_NE(observe(box, config).points, a.points);
  write_observation(dir / "cloud.h5", a, box, config);
  write_ply(dir / "cloud.ply", a);
  const Observation read = read_observation(dir / "cloud.h5");
  EXPECT_EQ(read.points, a.points);
  EXPECT_EQ(read.normals, a.normals);
  EXPECT_EQ(read.cameras.size(), 4u);
  EXPECT_TRUE(read.cameras[1].X_OC.isApprox(a.cameras[1].X_OC));
}

TEST(Render, AnObjectTheCamerasCannotSeeIsAnError) {
  const objects::ObjectModel box = objects::make_box_object("hidden_box", Vec3(0.05, 0.05, 0.05));
  ObservationConfig config;
  config.width = 64;
  config.height = 48;
  config.distance_m = 1000;  // beyond the far clip plane
  ASSERT_THROW_MESSAGE(observe(box, config), "no visible points", "hidden_box");
  config.distance_m = 0.5;
  config.views = 0;
  ASSERT_THROW_MESSAGE(observe(box, config), "views");
}

TEST(Render, RendererRefusesAnotherThread) {
  const objects::ObjectModel box = objects::make_box_object("box", Vec3(0.05, 0.05, 0.05));
  RenderSceneOptions scene;
  scene.max_width = 32;
  scene.max_height = 32;
  OffscreenRenderer renderer(box, scene);
  CameraSpec spec;
  spec.width = 32;
  spec.height = 32;
  bool threw = false;
  std::thread([&] {
    try {
      renderer.render(spec);
    } catch (const Error&) {
      threw = true;
    }
  }).join();
  EXPECT_TRUE(threw);
  EXPECT_EQ(renderer.render(spec).width, 32);
}

// The tool's bad-input paths: clear errors, non-zero exit, no partial files.
struct ToolRun {
  int status;
  std::string output;
};
ToolRun run_tool(const std::string& args) {
  const TempDir tmp;
  const fs::path log = tmp / "tool.log";
  const std::string command =
      std::string(GRASPFLOW_BIN) + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(command.c_str());
  return {status, testing::read_bytes(log)};
}

TEST(RenderTool, BadInputFailsClearlyWithoutPartialFiles) {
  const TempDir dir;
  // Generated objects (their vertices are rounded to the object file's precision).
  objects::ObjectModel box = objects::generate_object("box", 0, 0);
  box.name = "box_a";
  objects::ObjectModel cylinder = objects::generate_object("cylinder", 0, 0);
  cylinder.name = "cyl_b";
  objects::write_object_set({box, cylinder}, dir / "objects");
  const std::string objects = "--objects " + (dir / "objects").string();
  const std::string out = (dir / "out").string();
  fs::create_directories(out);

  ToolRun r = run_tool("observe " + objects + " --object nope --out " + out + "/c.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_CONTAINS(r.output, "nope");
  r = run_tool("observe " + objects + " --object box_a --views 0 --out " + out + "/c.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_CONTAINS(r.output, "views");
  r = run_tool("observe " + objects + " --object box_a --width -5 --out " + out + "/c.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_CONTAINS(r.output, "width");
  r = run_tool("observe " + objects + " --object box_a --distance 1000 --out " + out + "/c.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_CONTAINS(r.output, "no visible points");
  r = run_tool("observe " + objects + " --object box_a --out " + out + "/missing_dir/c.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_CONTAINS(r.output, "missing_dir");
  r = run_tool("render " + objects + " --object box_a --height 0 --out " + out + "/s.png");
  EXPECT_NE(r.status, 0);
  EXPECT_CONTAINS(r.output, "height");
  r = run_tool("sample " + objects + " --object cyl_b -n 0 --out " + out + "/g.h5");
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(fs::is_empty(out)) << "a failed command left a file in " << out;

  // And the good paths write what they say.
  r = run_tool("observe " + objects +
               " --object box_a --width 160 --height 120 --points 200 --out " + out +
               "/c.h5 --ply " + out + "/c.ply");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_observation(out + "/c.h5").points.size(), 200u);
  r = run_tool("render " + objects + " --object box_a --cloud " + out +
               "/c.h5 --grid --width 120 --height 90 --out " + out + "/s.png");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_png(out + "/s.png").width, 240);
}

}  // namespace
}  // namespace graspflow::render
