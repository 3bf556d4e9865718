// graspflow bench: the refinement benchmark (bench/benchmark.h) and its report folder.
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <thread>

#include "commands.h"
#include "graspflow/bench/benchmark.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"

namespace graspflow::cli {
namespace {

struct BenchArgs {
  ObjectSource objects;
  std::string config, out, stability_model, vae_model;
  std::optional<std::uint64_t> seed;
  std::optional<int> grasps;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool force = false, quiet = false;
};

void run_bench(const BenchArgs& a) {
  bench::BenchConfig config;
  if (!a.config.empty()) config = load_config<bench::BenchConfig>(a.config);
  if (a.seed) config.seed = *a.seed;
  if (a.grasps) config.grasps_per_object = *a.grasps;
  if (!a.stability_model.empty()) config.models.stability = a.stability_model;
  if (!a.vae_model.empty()) config.models.vae = a.vae_model;
  if (!a.objects.mesh.empty()) config.objects.split = "all";  // a given mesh is the object set
  bench::check_bench_config(config);
  ObjectSource source = a.objects;
  if (source.dir.empty() && source.mesh.empty()) source.dir = "out/objects";
  bench::BenchOptions options;
  options.out = a.out;
  options.force = a.force;
  options.threads = a.threads;
  options.progress = !a.quiet;
  options.config_file = a.config;
  const bench::BenchOutcome outcome = bench::run_benchmark(load_objects(source), config, options);

  std::printf("%-10s %-6s %-9s %8s %8s %8s %8s\n", "sampler", "set", "method", "objects", "median",
              "q1", "q3");
  for (const bench::GroupSummary& g : bench::summarize_groups(outcome.report.rows))
    std::printf("%-10s %-6s %-9s %8zu %8.3f %8.3f %8.3f   success %.1f%% -> %.1f%%\n",
                g.sampler.c_str(), g.classifiers.c_str(), g.method.c_str(),
                g.relative_improvement.n, g.relative_improvement.median, g.relative_improvement.q1,
                g.relative_improvement.q3, 100 * g.success_rate_before, 100 * g.success_rate_after);
  std::printf("benchmark finished in %.0f s; report: %s/report.md\n", outcome.wall_s,
              options.out.string().c_str());
  if (!outcome.threshold_failures.empty()) {
    for (const auto& f : outcome.threshold_failures)
      std::fprintf(stderr, "graspflow bench: threshold missed: %s\n", f.c_str());
    std::exit(1);
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Refinement benchmark: sample, judge, refine with each method and classifier set, judge "
      "again, and write a report (JSON, CSV, Markdown, plots, snapshots)");
  add_object_source_options(*cmd, a->objects);
  cmd->add_option("--config", a->config, "Benchmark config YAML (default: configs/bench.yaml's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Report folder (must not exist unless --force)")->required();
  cmd->add_flag("--force", a->force, "Replace an existing report folder (once the run is done)");
  cmd->add_option("--stability-model", a->stability_model, "Stability classifier (TorchScript)");
  cmd->add_option("--vae-model", a->vae_model, "Grasp VAE (TorchScript)");
  cmd->add_option("--seed", a->seed, "Random seed (overrides the config's)");
  cmd->add_option("-n,--grasps-per-object", a->grasps, "Grasps per object and sampler")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads,-j", a->threads, "Threads")->check(CLI::PositiveNumber);
  cmd->add_flag("--quiet,-q", a->quiet, "No progress display");
  cmd->callback([a] { run_guarded("bench", [&] { run_bench(*a); }); });
}

}  // namespace graspflow::cli
