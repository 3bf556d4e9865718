// graspflow observe: the robot's observation of an object (fused depth views, downsampled).
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "command_config.h"
#include "commands.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/render/observation.h"

namespace graspflow::cli {
namespace {

struct ObserveOptions {
  ObjectSource objects;
  std::string object_name, config_file, out_file, ply_file;
  render::ObservationConfig overrides;
  bool views = false, distance = false, width = false, height = false, fovy = false, noise = false,
       points = false, seed = false, elevation = false;
};

void run_observe(const ObserveOptions& o) {
  if (o.out_file.empty() && o.ply_file.empty())
    fail("observe", "give --out FILE.h5 and/or --ply FILE.ply");
  CommandConfig<render::ObservationConfig> given(o.config_file);
  const auto set = [&](bool flag_given, auto member, const char* field, const char* flag) {
    if (!flag_given) return;
    (*given).*member = o.overrides.*member;
    given.set_by(field, flag);
  };
  using Config = render::ObservationConfig;
  set(o.views, &Config::views, "views", "--views");
  set(o.distance, &Config::distance_m, "distance_m", "--distance");
  set(o.elevation, &Config::elevation_deg, "elevation_deg", "--elevation");
  set(o.width, &Config::width, "width", "--width");
  set(o.height, &Config::height, "height", "--height");
  set(o.fovy, &Config::fovy_deg, "fovy_deg", "--fovy");
  set(o.noise, &Config::depth_noise_m, "depth_noise_m", "--noise");
  set(o.points, &Config::points, "points", "--points");
  set(o.seed, &Config::seed, "seed", "--seed");
  const render::ObservationConfig& config = given.check();
  if (!o.out_file.empty()) {
    AtomicOutput check(o.out_file);
  }
  if (!o.ply_file.empty()) {
    AtomicOutput check(o.ply_file);
  }
  const objects::ObjectModel object = load_one_object(o.objects, o.object_name);
  const auto start = std::chrono::steady_clock::now();
  const render::Observation observation = render::observe(object, config);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.out_file.empty()) render::write_observation(o.out_file, observation, object, config);
  if (!o.ply_file.empty()) render::write_ply(o.ply_file, observation);
  std::printf("observed %s from %d views (%dx%d): %zu fused points, %zu kept, %.3f s%s%s%s%s\n",
              object.name.c_str(), config.views, config.width, config.height,
              observation.fused_points, observation.points.size(), seconds,
              o.out_file.empty() ? "" : ", written to ", o.out_file.c_str(),
              o.ply_file.empty() ? "" : " and ", o.ply_file.c_str());
}

}  // namespace

void add_observe_command(CLI::App& app) {
  auto o = std::make_shared<ObserveOptions>();
  CLI::App* cmd = app.add_subcommand(
      "observe", "Render depth from cameras around an object and fuse it into a point cloud");
  add_object_source_options(*cmd, o->objects);
  cmd->add_option("--object", o->object_name, "Object name in the --objects set");
  cmd->add_option("--config", o->config_file, "Observation config YAML (configs/observation.yaml)")
      ->check(ExistingFile);
  auto flag = [&](CLI::Option* opt, bool& given) {
    opt->each([&given](const std::string&) { given = true; });
  };
  flag(cmd->add_option("--views", o->overrides.views, "Number of cameras (default 4)"), o->views);
  flag(cmd->add_option("--distance", o->overrides.distance_m, "Camera distance, m"), o->distance);
  flag(cmd->add_option("--elevation", o->overrides.elevation_deg,
                       "Camera elevation, deg (negative: from above)"),
       o->elevation);
  flag(cmd->add_option("--width", o->overrides.width, "Image width, pixels"), o->width);
  flag(cmd->add_option("--height", o->overrides.height, "Image height, pixels"), o->height);
  flag(cmd->add_option("--fovy", o->overrides.fovy_deg, "Vertical field of view, deg"), o->fovy);
  flag(cmd->add_option("--noise", o->overrides.depth_noise_m, "Depth noise std dev, m"), o->noise);
  flag(cmd->add_option("--points", o->overrides.points, "Points kept (farthest point sampling)"),
       o->points);
  flag(cmd->add_option("--seed", o->overrides.seed, "Seed of the noise and of the sampling"),
       o->seed);
  cmd->add_option("--out", o->out_file, "Output observation file (.h5)");
  cmd->add_option("--ply", o->ply_file, "Also write the cloud as PLY");
  cmd->callback([o] { run_guarded("observe", [&] { run_observe(*o); }); });
}

}  // namespace graspflow::cli
