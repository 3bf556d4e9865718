// graspflow sample: heuristic grasp candidates for an object (the antipodal GPD-style sampler);
// --sampler vae runs the learned VAE (learn_models.cc).
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cstdio>
#include <memory>

#include "command_config.h"
#include "graspflow/bench/antipodal_sampler.h"
#include "graspflow/bench/grasp_file.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"
#include "graspflow/render/observation.h"
#include "learn_commands.h"

namespace graspflow::cli {
namespace {

void run_sample(const SampleOptions& options) {
  if (options.out_file.empty()) fail("sample", "give --out FILE.h5");
  if (options.sampler == "vae") return run_vae_sample(options);
  const bench::AntipodalConfig config =
      CommandConfig<bench::AntipodalConfig>(options.config_file)
          .check([](const bench::AntipodalConfig& c) { bench::check_antipodal_config(c); });
  { AtomicOutput check(options.out_file); }  // an unwritable destination fails before the work
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  const objects::ObjectModel object = load_one_object(options.objects, options.object_name);
  const std::uint64_t seed = static_cast<std::uint64_t>(options.seed);

  bench::OrientedCloud cloud;
  if (options.cloud_from == "mesh") {
    cloud = bench::mesh_cloud(object, config.cloud_points, seed);
  } else {
    render::ObservationConfig observation;
    observation.seed = seed;
    const render::Observation fused = render::observe_fused(object, observation);
    cloud.points = fused.points;
    cloud.normals = fused.normals;
  }
  const bench::AntipodalSampler sampler(object, std::move(cloud), config);
  Progress progress("sample", static_cast<std::uint64_t>(options.count), !options.quiet);
  bench::SamplerStats stats;
  std::size_t shown = 0;
  const auto grasps =
      sampler.sample(static_cast<std::size_t>(options.count), seed, &stats, [&](std::size_t n) {
        progress.add(n - shown);
        shown = n;
      });
  progress.finish();
  if (grasps.empty())
    fail(fmt::format("object '{}'", object.name),
         "the antipodal sampler found no grasp in {} samples ({} free hands, {} antipodal, {} "
         "rejected for collision)",
         stats.samples, stats.hands_free, stats.antipodal, stats.collision_rejected);
  bench::GraspFile file;
  for (const auto& g : grasps) {
    file.X_OG.push_back(g.X_OG);
    file.scores.push_back(g.score);
  }
  file.object = object.name;
  file.sampler = options.sampler;
  file.seed = seed;
  file.config_yaml = config_to_yaml(config);
  file.cloud_from = options.cloud_from;
  bench::write_grasp_file(options.out_file, file);
  std::printf(
      "sampled %zu grasps on %s in %.2f s (%d threads, %.1f us/grasp): %llu samples, %llu "
      "free hands, %llu antipodal, %llu rejected for collision; written to %s\n",
      grasps.size(), object.name.c_str(), stats.wall_s, threads, 1e6 * stats.wall_s / grasps.size(),
      static_cast<unsigned long long>(stats.samples),
      static_cast<unsigned long long>(stats.hands_free),
      static_cast<unsigned long long>(stats.antipodal),
      static_cast<unsigned long long>(stats.collision_rejected), options.out_file.c_str());
  if (grasps.size() < static_cast<std::size_t>(options.count))
    std::fprintf(stderr, "graspflow sample: warning: only %zu of %lld grasps (max_samples %d)\n",
                 grasps.size(), static_cast<long long>(options.count), config.max_samples);
}

}  // namespace

void add_sample_command(CLI::App& app) {
  auto options = std::make_shared<SampleOptions>();
  CLI::App* cmd = app.add_subcommand("sample", "Sample grasps on an object (antipodal or VAE)");
  add_object_source_options(*cmd, options->objects);
  cmd->add_option("--object", options->object_name, "Object name in the --objects set");
  cmd->add_option("--sampler", options->sampler, "Sampler: antipodal (heuristic) or vae (learned)")
      ->check(OneOf({"antipodal", "vae"}));
  cmd->add_option("--model", options->model, "The VAE (TorchScript) for --sampler vae")
      ->check(ExistingFile);
  cmd->add_option("--config", options->config_file,
                  "Sampler config YAML (default: built-in, as configs/sampler.yaml)")
      ->check(ExistingFile);
  cmd->add_option("--cloud-from", options->cloud_from,
                  "Points to sample from: the mesh surface or the 4-view observation (fused)")
      ->check(OneOf({"mesh", "observation"}));
  cmd->add_option("-n,--count", options->count, "Number of grasps")
      ->required()
      ->check(PositiveInteger);
  cmd->add_option("--seed", options->seed, "Random seed")->check(NonNegativeInteger);
  cmd->add_option("--out", options->out_file, "Output grasp file (.h5)")->required();
  cmd->add_option("--threads,-j", options->threads, "Worker threads (default: all cores)")
      ->check(PositiveInteger);
  cmd->add_flag("--quiet,-q", options->quiet, "No progress display");
  cmd->callback([options] { run_guarded("sample", [&] { run_sample(*options); }); });
}

}  // namespace graspflow::cli
