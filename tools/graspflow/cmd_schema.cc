// graspflow schema shard: the shard's per-grasp columns (dataset/shard.h, declared once) as the
// table in docs/output-formats.md (Markdown) or as JSON, for the Python checkers and others.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/shard.h"

namespace graspflow::cli {
namespace {

std::string columns_markdown() {
  std::string text = "| dataset | type | unit | meaning |\n| --- | --- | --- | --- |\n";
  for (const dataset::ShardColumn& c : dataset::shard_columns())
    text +=
        fmt::format("| `{}` | {} {} | {} | {} |\n", c.name, c.dtype, c.shape, c.unit, c.meaning);
  return text;
}

}  // namespace

void add_schema_command(CLI::App& app) {
  auto format = std::make_shared<std::string>("markdown");
  auto name = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "schema", "Print a file format's per-grasp columns (the shard's: 'graspflow schema shard')");
  cmd->add_option("format_name", *name, "The format: shard")->required();
  cmd->add_option("--format", *format, "markdown (the table in docs/output-formats.md) or json")
      ->check(OneOf({"markdown", "json"}))
      ->capture_default_str();
  cmd->callback([name, format] {
    run_guarded("schema", [&] {
      if (*name != "shard") throw Error(not_one_of(*name, "format", {"shard"}));
      std::fputs((*format == "json" ? dataset::shard_columns_json() : columns_markdown()).c_str(),
                 stdout);
    });
  });
}

}  // namespace graspflow::cli
