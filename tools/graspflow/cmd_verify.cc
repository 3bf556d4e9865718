// graspflow verify: checks every shard of a dataset folder; graspflow merge: one file over them.
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "commands.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/shard_tools.h"

namespace graspflow::cli {
namespace {

struct VerifyOptions {
  std::string dir;
  bool repair = false, allow_missing = false, quiet = false;
};

void run_verify(const VerifyOptions& options) {
  const dataset::VerifyReport report = dataset::verify_dataset(options.dir, options.repair);
  if (report.rebuilt_description)
    std::fprintf(stderr, "graspflow verify: %s: rebuilt the lost dataset.json from the shards\n",
                 options.dir.c_str());
  for (const auto& [file, reason] : report.bad)
    std::fprintf(stderr, "graspflow verify: %s/%s: bad: %s\n", options.dir.c_str(), file.c_str(),
                 reason.c_str());
  for (const std::string& file : report.removed)
    std::fprintf(stderr,
                 "graspflow verify: removed %s/%s (the next 'graspflow label' relabels it)\n",
                 options.dir.c_str(), file.c_str());
  if (options.repair)
    for (const std::string& file : report.foreign)
      std::fprintf(stderr,
                   "graspflow verify: kept %s/%s: a shard of another dataset is never removed; "
                   "move it out of the folder\n",
                   options.dir.c_str(), file.c_str());
  for (const auto& [file, holder] : report.live)
    std::fprintf(stderr, "graspflow verify: left %s/%s alone: in use by %s\n", options.dir.c_str(),
                 file.c_str(), holder.c_str());
  if (!report.missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < report.missing.size(); ++i)
      list += (i ? ", " : "") + std::to_string(report.missing[i]);
    std::fprintf(stderr, "graspflow verify: %s: %zu shard(s) missing: %s\n", options.dir.c_str(),
                 report.missing.size(), list.c_str());
  }
  if (!report.manifest_problem.empty())
    std::fprintf(stderr, "graspflow verify: warning: manifest.json not rewritten: %s\n",
                 report.manifest_problem.c_str());
  if (!options.quiet) {
    // Readable whatever its protocol; a resume needs the graspflow of that protocol.
    std::string protocol = "label protocol " + std::to_string(report.label_protocol);
    if (report.label_protocol != sim::kLabelProtocolVersion)
      protocol +=
          " (this graspflow labels under " + std::to_string(sim::kLabelProtocolVersion) + ")";
    std::printf("%s: %s, %zu of %lld shards good (%lld grasps), %zu bad, %zu missing\n",
                options.dir.c_str(), protocol.c_str(), report.good.size(),
                static_cast<long long>(report.shard_count), static_cast<long long>(report.grasps),
                report.bad.size(), report.missing.size());
    // What makes it this dataset besides its objects and plan (docs/reliability.md, "A dataset
    // outlives a release").
    std::printf("schema %s; config: %s\n", report.schema.c_str(),
                report.config_changes.empty() ? "the defaults" : "these non-default values:");
    std::istringstream changes(report.config_changes);
    for (std::string line; std::getline(changes, line);) std::printf("  %s\n", line.c_str());
  }
  // After --repair the removed shards count as missing; the ones it kept are still bad.
  bool bad_left = !report.bad.empty();
  if (options.repair) {
    bad_left = !report.foreign.empty();
    for (const auto& [file, holder] : report.live)
      for (const auto& [bad_file, reason] : report.bad) bad_left |= file == bad_file;
  }
  if (bad_left || (!report.missing.empty() && !options.allow_missing)) std::exit(1);
}

struct MergeCommandOptions {
  std::string dir, out;
  dataset::MergeOptions merge;
};

void run_merge(const MergeCommandOptions& options) {
  const dataset::MergeSummary summary =
      dataset::merge_dataset(options.dir, options.out, options.merge);
  std::printf("merged %lld shards (%lld grasps) into %s (%s, %.1f MB)\n",
              static_cast<long long>(summary.shards), static_cast<long long>(summary.grasps),
              options.out.c_str(),
              options.merge.copy ? "self-contained copy" : "virtual datasets over the shards",
              summary.bytes / 1e6);
}

}  // namespace

void add_verify_command(CLI::App& app) {
  auto options = std::make_shared<VerifyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Check every shard of a dataset folder (opens, schema, counts, checksums, config and seed, "
      "missing or duplicate shards); rewrites manifest.json; exit 1 if any shard is bad or "
      "missing");
  cmd->add_option("--shards", options->dir, "Dataset folder (graspflow label --shards)")
      ->required();
  cmd->add_flag("--repair", options->repair,
                "Remove bad shards and stale temporary files so the next 'graspflow label' "
                "relabels them");
  cmd->add_flag("--allow-missing", options->allow_missing,
                "A partial dataset (missing shards, or bad ones removed by --repair) is not an "
                "error");
  cmd->add_flag("--quiet,-q", options->quiet, "No summary line");
  cmd->callback([options] { run_guarded("verify", [&] { run_verify(*options); }); });
}

void add_merge_command(CLI::App& app) {
  auto options = std::make_shared<MergeCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "merge",
      "One HDF5 file presenting all shards as single datasets: virtual datasets over the shards "
      "(no copy; keep the shards next to it) or, with --copy, a self-contained file");
  cmd->add_option("--shards", options->dir, "Dataset folder (complete: see graspflow verify)")
      ->required();
  cmd->add_option("--out", options->out, "Merged file to write (written atomically)")->required();
  cmd->add_flag("--copy", options->merge.copy, "Copy the data into a self-contained file");
  cmd->add_flag("--force", options->merge.force, "Replace --out if it exists");
  cmd->callback([options] { run_guarded("merge", [&] { run_merge(*options); }); });
}

}  // namespace graspflow::cli
