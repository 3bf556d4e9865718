// Relabeling ACRONYM files with graspflow's shake test (graspflow label --acronym): each input
// file's grasps are labeled on its own mesh and written, with the input kept whole, to a file of
// the same name in the output folder:
//
//   everything of the input, unchanged (copied byte for byte, the `flex` group included), plus
//   (names and types from the field table, grasp_fields.h: kAcronymQualities, kRelabelOwn)
//   /grasps/qualities/mujoco/object_in_gripper (N,) i64 0/1
//   /grasps/qualities/mujoco/object_motion_during_{closing,shaking}_{linear,angular} (N,) f64
//       the names and types of ACRONYM's flex group; the group's attributes record what made
//       it: schema, schema_version, label_protocol (shake_test.h), simulator, config (YAML),
//       seed, source_file, source_digest (FNV-1a of the input file's bytes), mesh_file (as in
//       /object/file), mesh_digest, mesh_parts, mesh_method, outcome_names, versions and
//       content_digests (written last)
//   /graspflow/qualities/mujoco/outcome (N,) i8     sim::Outcome (attribute outcome_names)
//   /graspflow/qualities/mujoco/final_width (N,) f64 finger opening at the end, m
//       in graspflow's own namespace, which ACRONYM readers do not look at; content_digests
//       on /graspflow
//
// An output is complete when it carries these, its digests hold, everything outside the two
// groups equals the input's (content digests), and it was made from the same input bytes, mesh
// bytes and label config under this label protocol (an output without label_protocol is of
// protocol 1); a rerun skips complete outputs and redoes the others. Each output is written
// under a temporary name and renamed when whole.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "graspflow/core/enum_names.h"
#include "graspflow/core/h5.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::dataset {

inline constexpr h5::Schema kRelabelSchema{"graspflow.acronym_relabel", 1, "ACRONYM relabel group"};
inline constexpr const char* kRelabelReportSchema = "graspflow.relabel_report";
inline constexpr std::int64_t kRelabelReportSchemaVersion = 1;
inline constexpr const char* kMujocoQuality = "mujoco";

// The ACRONYM files of a folder (*.h5), sorted by name; fails if it is not a folder or holds
// none.
std::vector<std::filesystem::path> list_acronym_files(const std::filesystem::path& dir);
// The files of cluster task `index` of `count`: those k with k % count == index.
std::vector<std::filesystem::path> task_files(const std::vector<std::filesystem::path>& files,
                                              int index, int count);

// Why `output` is not a complete relabeling of `input` under `config_yaml` with the meshes of
// `meshes_dir` ("" when it is complete: a rerun skips it). Never throws for a damaged output:
// says what is wrong.
std::string relabel_output_problem(const std::filesystem::path& input,
                                   const std::filesystem::path& output,
                                   const std::filesystem::path& meshes_dir,
                                   const std::string& config_yaml);

struct RelabelOptions {
  std::filesystem::path acronym_dir, meshes_dir, out_dir;
  int task_index = 0;  // this process relabels the files k with k % task_count == task_index
  int task_count = 1;
  bool replace_quality = false;  // relabel inputs that already have a mujoco group
  bool progress = true;
  int threads = 1;  // for the report only (the caller sets TBB's limit)
};

enum class RelabelStatus { kRelabeled, kComplete, kFailed };
// "relabeled", "complete" (skipped: the output was complete), "failed" (the report's `status`;
// "unknown" outside the table).
inline constexpr auto kRelabelStatusNames =
    enum_names<RelabelStatus>({{RelabelStatus::kRelabeled, "relabeled"},
                               {RelabelStatus::kComplete, "complete"},
                               {RelabelStatus::kFailed, "failed"}});
static_assert(kRelabelStatusNames.unique());
const char* relabel_status_name(RelabelStatus status);

struct RelabelFileResult {
  std::string file;  // the input's name
  RelabelStatus status = RelabelStatus::kFailed;
  // kFailed: why (names the file's dataset or mesh and the problem); kRelabeled: why an
  // existing output was redone ("" for a new one).
  std::string reason;
  std::string mesh;  // the resolved mesh path ("" when unknown)
  std::uint64_t grasps = 0, held = 0;
  std::array<std::uint64_t, sim::kOutcomeCount> outcomes{};  // kRelabeled only
  double seconds = 0;
};

struct RelabelSummary {
  std::vector<RelabelFileResult> files;
  std::uint64_t grasps_labeled = 0;
  double wall_s = 0;
  std::filesystem::path report;  // where the report was written
  std::size_t count(RelabelStatus status) const;
};

// OUT/relabel_report.json, or OUT/relabel_report-task-IIIII-of-NNNNN.json for a cluster task.
std::filesystem::path relabel_report_path(const std::filesystem::path& out_dir, int task_index,
                                          int task_count);

// Relabels this task's files of options.acronym_dir into options.out_dir (created) as a
// resumable job (core/resumable_job.h; items: the files), holding the folder's locks
// (core/job_lock.h: the whole folder for a single run, shared plus this task's lock for a
// cluster task, and while relabeling a file OUT/locks/NAME.lock), and writes
// the report (atomically). A file that cannot be relabeled (bad layout, missing mesh, failed
// import, an existing mujoco group without replace_quality, an output of the same name that
// graspflow did not write) is listed as failed with the reason; only errors that concern the
// whole run (folders, locks, the config) throw.
RelabelSummary relabel_acronym(const sim::LabelConfig& config, const RelabelOptions& options);

// The report (schema graspflow.relabel_report, version 1; docs/output-formats.md).
std::string format_relabel_report_json(const RelabelSummary& summary, const RelabelOptions& options,
                                       const sim::LabelConfig& config);

}  // namespace graspflow::dataset
