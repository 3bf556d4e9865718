// graspflow bench: the refinement benchmark (bench/benchmark.h) and its report folder. The options;
// the body runs LibTorch models: learn_bench.cc (learn_commands.h says where it runs).
#include <memory>

#include "learn_commands.h"

namespace graspflow::cli {

void add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Refinement benchmark: sample, judge, refine with each method and classifier set, judge "
      "again, and write a report (JSON, CSV, Markdown, plots, snapshots)");
  add_object_source_options(*cmd, a->objects);
  cmd->add_option("--config", a->config, "Benchmark config YAML (default: configs/bench.yaml's)")
      ->check(ExistingFile);
  cmd->add_option("--out", a->out, "Report folder (must not exist unless --force)")->required();
  cmd->add_flag("--force", a->force, "Replace an existing report folder (once the run is done)");
  cmd->add_option("--stability-model", a->stability_model, "Stability classifier (TorchScript)");
  cmd->add_option("--vae-model", a->vae_model, "Grasp VAE (TorchScript)");
  cmd->add_option("--seed", a->seed, "Random seed (overrides the config's)");
  cmd->add_option("-n,--grasps-per-object", a->grasps, "Grasps per object and sampler")
      ->check(PositiveInteger);
  cmd->add_option("--threads,-j", a->threads, "Threads")->check(PositiveInteger);
  cmd->add_flag("--quiet,-q", a->quiet, "No progress display");
  cmd->callback([a] { run_guarded("bench", [&] { run_bench(*a); }); });
}

}  // namespace graspflow::cli
