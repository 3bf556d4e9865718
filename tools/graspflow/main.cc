// graspflow: grasp dataset generation in simulation and grasp refinement benchmarks.
#include <cstdio>
#include <cstdlib>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/core/version.h"

namespace graspflow::cli {

void run_guarded(const std::string& command, const std::function<void()>& body) {
  try {
    body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspflow %s: error: %s\n", command.c_str(), e.what());
    std::exit(1);
  }
}

}  // namespace graspflow::cli

int main(int argc, char** argv) {
  CLI::App app{
      "graspflow: label grasps in MuJoCo, refine them with GraspFlow, benchmark the result.\n"
      "Run 'graspflow <command> --help' for the options of each command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", graspflow::project_version());
  graspflow::cli::add_objects_command(app);
  graspflow::cli::add_label_command(app);
  graspflow::cli::add_config_command(app);
  graspflow::cli::add_export_command(app);
  graspflow::cli::add_sample_command(app);
  graspflow::cli::add_render_command(app);
  graspflow::cli::add_observe_command(app);
  graspflow::cli::add_benchmark_command(app);
  graspflow::cli::add_refine_command(app);
  graspflow::cli::add_train_command(app);
  graspflow::cli::add_bench_command(app);
  graspflow::cli::add_verify_command(app);
  graspflow::cli::add_merge_command(app);
  graspflow::cli::add_slurm_command(app);
  graspflow::cli::add_compare_command(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
