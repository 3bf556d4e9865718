// graspflow: grasp dataset generation in simulation and grasp refinement benchmarks.
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string_view>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/core/version.h"
#include "learn_commands.h"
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

// CLI11 2.1 reads integers with strtoll/strtoull in base 0: it clamps values beyond 64 bits,
// wraps "-1" into an unsigned option and reads "010" as octal. This check runs first on every
// integer option's text: decimal digits (a leading '-' only for signed options) within 64 bits,
// rewritten to plain decimal for CLI11's conversion, which then refuses values too large for
// narrower types. Returns the problem, or "" when the text is a valid integer.
template <class T>
std::string strict_integer(std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, value);
  const std::string range = fmt::format("an integer from {} to {}", std::numeric_limits<T>::min(),
                                        std::numeric_limits<T>::max());
  if (ec == std::errc::result_out_of_range) return fmt::format("{} is not {}", text, range);
  if (ec != std::errc() || stop != end || text.empty())
    return fmt::format("'{}' is not {} (decimal digits only)", text, range);
  text = std::to_string(value);
  return "";
}

bool has_type(const std::string& type_name, const std::string& type) {
  return type_name.starts_with(type) &&
         (type_name.size() == type.size() || type_name[type.size()] == ':' ||
          type_name[type.size()] == ' ');
}

// Adds strict_integer to every integer option of `app` and its subcommands.
void check_integer_options(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    const std::string type = option->get_type_name();
    if (has_type(type, "UINT"))
      option->check(CLI::Validator(strict_integer<std::uint64_t>, ""));
    else if (has_type(type, "INT"))
      option->check(CLI::Validator(strict_integer<std::int64_t>, ""));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    check_integer_options(*sub);
}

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
  graspflow::cli::check_integer_options(app);
  graspflow::cli::rename_old_commands(argc, argv);
  graspflow::cli::start_process(argc, argv);  // a hand-over passes on the renamed command line
  graspflow::cli::install_stderr_reporter();   // the library's notices and progress
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help); every command-line error exits 1, as errors
    // found later do (docs/reliability.md, "Strict inputs": one exit status).
    return app.exit(e) == 0 ? 0 : 1;
  }
  return 0;
}
