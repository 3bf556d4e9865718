// Subcommands of the `graspflow` tool. Each add_*_command registers its CLI11 subcommand and its
// callback; the callback runs inside run_guarded(), the command boundary where errors are
// reported and turned into a non-zero exit status.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/core/error.h"
#include "graspflow/objects/object.h"
#include "option_checks.h"  // the checks of every command's options

namespace graspflow::cli {

// Runs `body`, printing "graspflow <command>: error: <message>" and exiting with status 1 on
// any exception.
void run_guarded(const std::string& command, const std::function<void()>& body);

// Library errors name the library's fields (an options member such as "task_count"); the user
// knows the command's flags. Runs `body`; an Error whose where() is a field in `flags` is
// rethrown under that field's flag ("--shard-count: 9 is larger than ...").
using FlagNames = std::map<std::string, std::string>;  // field -> flag
inline void with_flag_names(const FlagNames& flags, const std::function<void()>& body) {
  try {
    body();
  } catch (const Error& e) {
    const auto flag = flags.find(e.where());
    if (flag == flags.end()) throw;
    throw Error(flag->second, e.detail());
  }
}

// Where a command's objects come from: an object set folder, or a mesh file.
struct ObjectSource {
  std::string dir;   // --objects DIR (graspflow objects' output)
  std::string mesh;  // --mesh FILE (any format assimp reads)
  double scale = 1.0;
};
void add_object_source_options(CLI::App& cmd, ObjectSource& source);
// Loads the objects; exactly one of --objects and --mesh must be given.
std::vector<objects::ObjectModel> load_objects(const ObjectSource& source);
// Loads one object: the --mesh, or the object `name` of the --objects set (a set of one object
// needs no name). Errors name the folder and list a few known names.
objects::ObjectModel load_one_object(const ObjectSource& source, const std::string& name);
// For a command whose object is optional (refine): std::nullopt when none of --objects, --mesh
// and --object is given, else load_one_object. For one release `--object PATH` alone (an object
// .json, a mesh file, or DIR/NAME of a set: the old form) still loads, with a one-line notice on
// stderr naming the new form; `command` names the command in that notice.
std::optional<objects::ObjectModel> load_optional_object(const ObjectSource& source,
                                                         const std::string& name,
                                                         const std::string& command);

// A dataset plan of more shards than this is refused before anything is written: a resume looks
// at every shard of the plan, and a folder of millions of files is a mistake (a shard size of 1).
inline constexpr std::uint64_t kMaxShards = 100000;
// Fails, naming --shard-size and the numbers, if the plan has more than kMaxShards shards.
void check_shard_plan(std::size_t object_count, std::uint64_t grasps_per_object,
                      std::uint64_t shard_size);

void add_objects_command(CLI::App& app);
void add_label_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_bench_command(CLI::App& app);
// graspflow perf stability (cmd_train.cc)
void add_model_perf_commands(CLI::App& perf);
void add_config_command(CLI::App& app);
void add_schema_command(CLI::App& app);
void add_export_command(CLI::App& app);
// graspflow perf: the speed measurements (label here; render, sample and stability below).
void add_perf_command(CLI::App& app);
void add_sample_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_observe_command(CLI::App& app);
// 'graspflow perf render|sample', under the perf command.
void add_render_perf_commands(CLI::App& perf);
// Built-in defaults of each config by name (label, objects, ...), as YAML.
const std::map<std::string, std::function<std::string()>>& default_configs();
void add_refine_command(CLI::App& app);
void add_verify_command(CLI::App& app);
void add_merge_command(CLI::App& app);
void add_slurm_command(CLI::App& app);
void add_compare_command(CLI::App& app);

}  // namespace graspflow::cli
