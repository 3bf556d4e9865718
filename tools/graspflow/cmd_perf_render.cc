// graspflow perf render|sample: timings of the observation pipeline and of the antipodal
// sampler on one object (not a test: the figures depend on the machine).
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>

#include "commands.h"
#include "graspflow/bench/antipodal_sampler.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/render/observation.h"

namespace graspflow::cli {
namespace {

struct PerfOptions {
  ObjectSource objects;
  std::string object_name, what;
  int repeats = 5, grasps = 5000, threads = 1;
  render::ObservationConfig observation;
};

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Process CPU time: the machine may be shared, so wall time alone overstates the cost.
double cpu_s(std::clock_t start) { return double(std::clock() - start) / CLOCKS_PER_SEC; }

void run_render_perf(const PerfOptions& o) {
  validate_config(o.observation);
  if (o.repeats <= 0) fail("--repeats", "must be positive");
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(o.threads));
  // Default object: the first generated mug (as 'graspflow objects' makes it with seed 0).
  const objects::ObjectModel object = o.objects.dir.empty() && o.objects.mesh.empty()
                                          ? objects::generate_object("mug", 0, 0)
                                          : load_one_object(o.objects, o.object_name);
  std::printf("object %s, %d thread(s)\n", object.name.c_str(), o.threads);
  if (o.what == "render") {
    auto t = std::chrono::steady_clock::now();
    render::RenderSceneOptions scene;
    scene.max_width = o.observation.width;
    scene.max_height = o.observation.height;
    render::OffscreenRenderer renderer(object, scene);
    std::printf("renderer setup (compile scene, OSMesa context): %.3f s\n", seconds_since(t));
    std::vector<double> total, render, cpu;
    for (int r = 0; r < o.repeats; ++r) {
      t = std::chrono::steady_clock::now();
      const std::clock_t cpu_start = std::clock();
      std::vector<render::DepthImage> depth;
      for (const auto& spec : render::observation_cameras(object, o.observation))
        depth.push_back(renderer.render_depth(spec));
      render.push_back(seconds_since(t));
      const render::Observation fused = render::fuse_depth_views(depth, o.observation);
      const auto keep = render::farthest_point_sample(
          fused.points, std::min<std::size_t>(fused.points.size(), o.observation.points), 0);
      total.push_back(seconds_since(t));
      cpu.push_back(cpu_s(cpu_start));
      if (r == 0) std::printf("  %zu fused points, %zu kept\n", fused.points.size(), keep.size());
    }
    std::sort(total.begin(), total.end());
    std::sort(render.begin(), render.end());
    std::sort(cpu.begin(), cpu.end());
    std::printf(
        "observation (%d views %dx%d, back-projection, fusion, normals, FPS to %d): median %.3f "
        "s wall (min %.3f), median %.3f s CPU; rendering + readback median %.3f s wall (%.1f ms "
        "per view)\n",
        o.observation.views, o.observation.width, o.observation.height, o.observation.points,
        total[total.size() / 2], total[0], cpu[cpu.size() / 2], render[render.size() / 2],
        1e3 * render[render.size() / 2] / o.observation.views);
  }
  if (o.what == "sample") {
    bench::AntipodalConfig config;
    auto t = std::chrono::steady_clock::now();
    const bench::AntipodalSampler sampler(object, bench::mesh_cloud(object, config.cloud_points, 0),
                                          config);
    std::printf("sampler setup (%d-point cloud, World, collision checker): %.3f s\n",
                config.cloud_points, seconds_since(t));
    bench::SamplerStats stats;
    const std::clock_t cpu_start = std::clock();
    const auto grasps = sampler.sample(static_cast<std::size_t>(o.grasps), 0, &stats);
    std::printf(
        "antipodal sampling: %zu grasps in %.3f s wall, %.3f s CPU = %.1f us per grasp wall, %.1f "
        "us CPU (%llu samples, %llu antipodal hands, %llu rejected for collision)\n",
        grasps.size(), stats.wall_s, cpu_s(cpu_start),
        1e6 * stats.wall_s / std::max<std::size_t>(1, grasps.size()),
        1e6 * cpu_s(cpu_start) / std::max<std::size_t>(1, grasps.size()),
        static_cast<unsigned long long>(stats.samples),
        static_cast<unsigned long long>(stats.antipodal),
        static_cast<unsigned long long>(stats.collision_rejected));
  }
}

}  // namespace

void add_render_perf_commands(CLI::App& perf) {
  const std::pair<const char*, const char*> commands[] = {
      {"render", "Observation of one object: 4 views 640x480, back-projection, fusion, FPS"},
      {"sample", "Antipodal sampling of 5000 grasps on one object, time per grasp"}};
  for (const auto& [name, help] : commands) {
    auto o = std::make_shared<PerfOptions>();
    o->what = name;
    CLI::App* cmd = perf.add_subcommand(name, help);
    add_object_source_options(*cmd, o->objects);
    cmd->add_option("--object", o->object_name, "Object name (default: a generated mug)");
    cmd->add_option("--threads,-j", o->threads, "Threads (default 1)")->check(PositiveInteger);
    if (o->what == "render") {
      cmd->add_option("--repeats", o->repeats, "Observation repeats (median reported)");
      cmd->add_option("--views", o->observation.views, "Cameras");
      cmd->add_option("--width", o->observation.width, "Image width");
      cmd->add_option("--height", o->observation.height, "Image height");
    } else {
      cmd->add_option("--grasps", o->grasps, "Grasps to sample")->check(PositiveInteger);
    }
    cmd->callback([o] { run_guarded("perf " + o->what, [&] { run_render_perf(*o); }); });
  }
}

}  // namespace graspflow::cli
