// graspflow export --acronym: shards to one ACRONYM-layout file per object.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/acronym.h"

namespace graspflow::cli {

void add_export_command(CLI::App& app) {
  struct Options {
    bool acronym = false;
    std::string shards, objects, out;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "export", "Export labeled shards to other formats (ACRONYM: one HDF5 file per object)");
  cmd->add_flag("--acronym", options->acronym, "Write ACRONYM's layout (required for now)")
      ->required();
  cmd->add_option("--shards", options->shards, "Folder of shards from 'graspflow label'")
      ->required()
      ->check(ExistingDirectory);
  cmd->add_option("--objects", options->objects, "The object set the shards were labeled on")
      ->required()
      ->check(ExistingDirectory);
  cmd->add_option("--out", options->out, "Output folder (created)")->required();
  cmd->callback([options] {
    run_guarded("export", [&] {
      const auto summary = dataset::export_acronym(options->shards, options->objects, options->out);
      std::printf("wrote %zu ACRONYM files (%zu grasps) to %s\n", summary.files, summary.grasps,
                  options->out.c_str());
    });
  });
}

}  // namespace graspflow::cli
