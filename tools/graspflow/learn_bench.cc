// graspflow bench: the body, which runs LibTorch models (graspflow-learn only; the options are
// in cmd_bench.cc).
#include <cstdio>
#include <cstdlib>

#include "command_config.h"
#include "graspflow/bench/benchmark.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "learn_commands.h"

namespace graspflow::cli {

void run_bench(const BenchArgs& a) {
  CommandConfig<bench::BenchConfig> given(a.config);
  if (a.seed) {
    given->seed = *a.seed;
    given.set_by("seed", "--seed");
  }
  if (a.grasps) {
    given->grasps_per_object = *a.grasps;
    given.set_by("grasps_per_object", "--grasps-per-object");
  }
  if (!a.stability_model.empty()) {
    given->models.stability = a.stability_model;
    given.set_by("models.stability", "--stability-model");
  }
  if (!a.vae_model.empty()) {
    given->models.vae = a.vae_model;
    given.set_by("models.vae", "--vae-model");
  }
  if (!a.objects.mesh.empty()) given->objects.split = "all";  // a given mesh is the object set
  const bench::BenchConfig& config = given.check(bench::check_bench_config);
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

}  // namespace graspflow::cli
