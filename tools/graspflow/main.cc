// graspflow: grasp dataset generation in simulation and grasp refinement benchmarks.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/core/version.h"
#include "learn_commands.h"
#include "option_checks.h"
#include "stderr_reporter.h"

namespace graspflow::cli {

void run_guarded(const std::string& command, const std::function<void()>& body) {
  try {
    body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspflow %s: error: %s\n", command.c_str(), e.what());
    std::exit(1);
  }
}

namespace {

// `graspflow benchmark ...` is the old name of `graspflow perf ...`, kept for one release: the
// command word is rewritten to "perf" before parsing (same subcommands, options and help) with a
// notice on stderr. Only the command word (the first argument not an option) is looked at.
void rename_old_commands(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '-') continue;
    if (std::string_view(argv[i]) == "benchmark") {
      static char perf[] = "perf";
      argv[i] = perf;
      std::fprintf(
          stderr, "graspflow: 'benchmark' is now 'perf' (the old name goes in the next release)\n");
    }
    return;
  }
}

}  // namespace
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
  graspflow::cli::add_schema_command(app);
  graspflow::cli::add_export_command(app);
  graspflow::cli::add_sample_command(app);
  graspflow::cli::add_render_command(app);
  graspflow::cli::add_observe_command(app);
  graspflow::cli::add_perf_command(app);
  graspflow::cli::add_refine_command(app);
  graspflow::cli::add_train_command(app);
  graspflow::cli::add_bench_command(app);
  graspflow::cli::add_verify_command(app);
  graspflow::cli::add_merge_command(app);
  graspflow::cli::add_slurm_command(app);
  graspflow::cli::add_compare_command(app);
  try {
    graspflow::cli::check_option_values(app);
  } catch (const std::logic_error& e) {
    std::fprintf(stderr, "graspflow: internal error: %s\n", e.what());
    return 1;
  }
  graspflow::cli::rename_old_commands(argc, argv);
  graspflow::cli::start_process(argc, argv);  // a hand-over passes on the renamed command line
  graspflow::cli::install_stderr_reporter();  // the library's notices and progress
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help); every command-line error exits 1, as errors
    // found later do (docs/reliability.md, "Strict inputs": one exit status). A word it did not
    // take is said in our words (CLI11 says "A subcommand is required" without naming it).
    if (const auto message = graspflow::cli::usage_message(app, e)) {
      app.exit(CLI::ParseError(*message, e.get_exit_code()));
      return 1;
    }
    return app.exit(e) == 0 ? 0 : 1;
  }
  return 0;
}
