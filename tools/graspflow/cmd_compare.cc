// graspflow compare: agreement between two label files of the same poses (shards, `label
// --poses` outputs, ACRONYM files).
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <sstream>

#include "commands.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/dataset/label_compare.h"

namespace graspflow::cli {
namespace {

struct CompareOptions {
  std::string a, b;
  std::string quality_a, quality_b;
  std::string object, objects_dir;
  std::string com, down_axis = "0,0,-1";
  double pose_tolerance = 1e-6;
  std::string json_out;
  std::string acronym_dir;  // --acronym DIR: every file's two quality groups
};

// "x,y,z" to a vector; `option` names the flag in errors.
Vec3 parse_vec3(const std::string& text, const char* option) {
  std::istringstream in(text);
  Vec3 v;
  char comma1 = 0, comma2 = 0;
  std::string rest;
  if (!(in >> v.x() >> comma1 >> v.y() >> comma2 >> v.z()) || comma1 != ',' || comma2 != ',' ||
      (in >> rest) || !v.allFinite())
    fail(option, "expected three numbers 'x,y,z', got '{}'", text);
  return v;
}

// compare --acronym DIR: per file and pooled (dataset::compare_acronym_folder).
void run_compare_folder(const CompareOptions& options) {
  if (!options.a.empty() || !options.b.empty())
    fail("--acronym", "compares the quality groups within each file of the folder: give no A B");
  if (!options.object.empty() || !options.objects_dir.empty() || !options.com.empty())
    fail("--acronym",
         "gives the figures per file and pooled: --object, --objects and --com "
         "apply to two files only");
  const std::string quality_a = options.quality_a.empty() ? "flex" : options.quality_a;
  const std::string quality_b = options.quality_b.empty() ? "mujoco" : options.quality_b;
  const dataset::FolderCompareReport report = dataset::compare_acronym_folder(
      options.acronym_dir, quality_a, quality_b, options.pose_tolerance);
  std::fputs(dataset::format_folder_compare_text(report).c_str(), stdout);
  if (!options.json_out.empty()) {
    write_file_atomically(options.json_out, dataset::format_folder_compare_json(report));
    std::printf("wrote %s\n", options.json_out.c_str());
  }
  if (report.files.empty())
    fail(options.acronym_dir, "no file could be compared ({} skipped)", report.skipped.size());
  if (!report.skipped.empty())
    std::fprintf(stderr, "graspflow compare: warning: %zu files skipped\n", report.skipped.size());
}

void run_compare(const CompareOptions& options) {
  if (!options.acronym_dir.empty()) return run_compare_folder(options);
  if (options.a.empty() || options.b.empty())
    fail("compare", "give two label files A B, or --acronym DIR");
  const dataset::LabelSet a = dataset::read_labels(options.a, {options.quality_a, options.object});
  const dataset::LabelSet b = dataset::read_labels(options.b, {options.quality_b, options.object});

  dataset::CompareOptions compare;
  compare.pose_tolerance = options.pose_tolerance;
  compare.down_O = parse_vec3(options.down_axis, "--down-axis");
  if (compare.down_O.norm() == 0) fail("--down-axis", "must be a non-zero vector");
  // The COM: what the user gives first, then the files' own.
  if (!options.com.empty()) {
    compare.com_O = parse_vec3(options.com, "--com");
    compare.com_source = "--com";
  } else if (!options.objects_dir.empty()) {
    std::string name = options.object;
    if (name.empty()) name = !a.object.empty() ? a.object : b.object;
    const objects::ObjectModel object = load_one_object({options.objects_dir, "", 1.0}, name);
    compare.com_O = object.mass.com;
    compare.com_source = fmt::format("object '{}' of {}", object.name, options.objects_dir);
  } else {
    for (const dataset::LabelSet* set : {&a, &b})
      if (set->com_O) {
        compare.com_O = set->com_O;
        compare.com_source = fmt::format("/object/com of {}", set->file.string());
        break;
      }
  }

  dataset::CompareReport report;
  with_flag_names({{"down_axis", "--down-axis"}},
                  [&] { report = dataset::compare_labels(a, b, compare); });
  std::fputs(dataset::format_compare_text(report).c_str(), stdout);
  if (!options.json_out.empty()) {
    write_file_atomically(options.json_out, dataset::format_compare_json(report));
    std::printf("wrote %s\n", options.json_out.c_str());
  }
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto options = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Compare the labels of two files of the same grasp poses: agreement, Cohen's kappa, the "
      "confusion matrix, flip rates, and breakdowns by approach direction and by pad-centre "
      "distance to the centre of mass (text on stdout, --json for a file)");
  cmd->footer(
      "Each file is a graspflow shard (a shard, a merged dataset or a 'graspflow label --poses' "
      "output: /transforms, /label, /outcome) or an ACRONYM file (/grasps/transforms, "
      "/grasps/qualities/<group>/object_in_gripper). Held = label 1 / object_in_gripper 1; "
      "dropped, collision, empty and sim_unstable all count as dropped (not held). Rows are "
      "matched in order (a shard's rows of the chosen object sorted by grasp_index); every "
      "X_OG entry must agree to --pose-tolerance, or compare fails naming the row.\n"
      "COM for the distance breakdown: --com, else --objects (the object's mass.com), else "
      "an ACRONYM file's /object/com (A first); without one that breakdown is omitted.\n"
      "Kappa is n/a (null in JSON) when both files' labels are constant; rates with no grasps "
      "in their denominator likewise. Errors (missing file, unknown format, missing quality "
      "group, mismatched poses) exit with status 1.\n"
      "Approach bins [0,30) [30,60) [60,90) [90,180] degrees between G's z axis and "
      "--down-axis; COM distance bins [0,2) [2,4) [4,6) [6,inf) cm from the pad centre (z = "
      "0.1034 m in G).");
  cmd->add_option("A", options->a, "First label file (rows of the confusion matrix)");
  cmd->add_option("B", options->b, "Second label file (columns)");
  cmd->add_option("--acronym", options->acronym_dir,
                  "Instead of A B: every ACRONYM file (*.h5) of this folder, its --quality-a "
                  "(default flex) against its --quality-b (default mujoco), per file and pooled "
                  "(JSON: schema graspflow.compare_acronym)")
      ->check(ExistingDirectory);
  cmd->add_option("--quality-a", options->quality_a,
                  "ACRONYM quality group of A (e.g. flex, mujoco); default: its only group");
  cmd->add_option("--quality-b", options->quality_b, "ACRONYM quality group of B");
  cmd->add_option("--object", options->object,
                  "Shards holding several objects: compare this object's rows (objects/name); "
                  "also picks the object of --objects");
  cmd->add_option("--objects", options->objects_dir,
                  "Object set (graspflow objects) giving the COM of the compared object");
  cmd->add_option("--com", options->com, "Centre of mass x,y,z in the object frame, m");
  cmd->add_option("--down-axis", options->down_axis,
                  "Straight down in the object frame, x,y,z (approach angles are measured from "
                  "it; default 0,0,-1)");
  cmd->add_option("--pose-tolerance", options->pose_tolerance,
                  "Largest allowed difference per X_OG entry (default 1e-6)")
      ->check(NonNegativeNumber);
  cmd->add_option("--json", options->json_out,
                  "Also write the figures as JSON (schema graspflow.compare, version 1), "
                  "atomically");
  cmd->callback([options] { run_guarded("compare", [&] { run_compare(*options); }); });
}

}  // namespace graspflow::cli
