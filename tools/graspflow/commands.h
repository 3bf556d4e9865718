// Subcommands of the `graspflow` tool. Each add_*_command registers its CLI11 subcommand and its
// callback; the callback runs inside run_guarded(), the command boundary where errors are
// reported and turned into a non-zero exit status.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace graspflow::cli {

// Runs `body`, printing "graspflow <command>: error: <message>" and exiting with status 1 on
// any exception.
void run_guarded(const std::string& command, const std::function<void()>& body);

void add_objects_command(CLI::App& app);
void add_refine_command(CLI::App& app);

}  // namespace graspflow::cli
