#include "commands.h"
#include "graspflow/core/error.h"

namespace graspflow::cli {

void add_objects_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("objects", "Generate the built-in object set");
  cmd->callback([] { run_guarded("objects", [] { fail("objects", "not implemented yet"); }); });
}

}  // namespace graspflow::cli
