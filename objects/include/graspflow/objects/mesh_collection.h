// Importing a folder of meshes as one object set (graspflow objects --meshes): ShapeNet's and
// ACRONYM's `Category/id.obj` layout, Objaverse dumps, a lab's scans.
//
// Every mesh file under the folder (any format assimp reads) becomes one object, imported by
// import_mesh in a child process of its own (core/child_process.h), so a mesh that crashes the
// parser or never finishes costs that mesh only. A mesh that fails is skipped, never fatal.
//
// The output folder OUT:
//   <name>.obj, <name>.json   each imported object (object_io.h), written as it is imported
//   index.json                the set (imported objects, in mesh order), written last: until it
//                             exists the folder is not a set, and a run that changes anything
//                             removes it first
//   import_report.json        every mesh with its outcome (schema graspflow.import_report)
//   .import/<name>.json       the record of each mesh, written as it ends: what a rerun resumes
//                             from (a mesh whose source bytes and settings are unchanged is not
//                             imported again)
//
// Object names: the mesh's path under the folder, without its extension, with '/' and any
// character other than [A-Za-z0-9_.-] replaced by '_' ("Mug/1a2b.obj" -> "Mug_1a2b"); where two
// meshes would share a name, each gets its extension appended ("box_obj", "box_ply").
// Category: the mesh's parent folder name ("mesh" at the top level). Split: from the table, else
// the seeded rule of assign_splits().
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "graspflow/objects/mesh_import.h"

namespace graspflow::objects {

inline constexpr const char* kImportReportSchema = "graspflow.import_report";
inline constexpr int kImportReportVersion = 1;

// One row of the per-mesh table (CSV with a header, or JSON: an array of objects). Columns:
// mesh (required: the path under the folder, with or without its extension), scale (file units
// to metres), density_kg_m3, friction, category, split (train or unseen). Empty cells and
// missing columns take the defaults.
struct MeshTableRow {
  std::optional<double> scale, density_kg_m3, friction;
  std::optional<std::string> category, split;
  std::size_t line = 0;  // where it was read (CSV line, JSON array index + 1)
};
// Reads the table strictly: an unknown column, a duplicate mesh, a value that is not a positive
// finite number, or a split other than train/unseen fails naming the file, the line and the column.
std::map<std::string, MeshTableRow> read_mesh_table(const std::filesystem::path& file);

// Every file under `dir` (recursively, sorted, hidden files and folders skipped) whose extension
// assimp reads, as paths relative to `dir`. `exclude` (e.g. the output folder) is not entered.
std::vector<std::filesystem::path> find_mesh_files(const std::filesystem::path& dir,
                                                   const std::filesystem::path& exclude = {});

// The seeded split rule, applied to the imported meshes the table gives no split: within each
// category of n such meshes, k = round(unseen_fraction * n) (at least one when n >= 2, never all)
// are unseen, those whose hash of (seed, mesh id) is smallest. A mesh's rank does not depend on
// the others', so adding meshes to a category moves few. Keys: mesh id (path without extension).
std::map<std::string, std::string> assign_splits(
    const std::map<std::string, std::string>& category_by_id, std::uint64_t seed,
    double unseen_fraction);

struct MeshCollectionOptions {
  std::filesystem::path meshes_dir;
  std::filesystem::path out_dir;
  std::filesystem::path table;  // optional
  // Defaults for every mesh (scale, density, friction) and the limits, timeout and memory cap
  // of each mesh's import (its child process), the split rule's unseen_fraction.
  MeshImportOptions import;
  int parallel = 1;           // meshes imported at once (child processes)
  std::uint64_t seed = 0;     // of the split rule
  bool retry_failed = false;  // re-import unchanged meshes that failed before
  bool progress = true;
};

struct MeshImportRecord {
  std::string mesh;  // path under the meshes folder
  std::string name, category, split;
  // imported, reused (imported by an earlier run, unchanged), failed, timeout, crashed,
  // failed_before (failed in an earlier run, unchanged, not retried)
  std::string outcome;
  // MeshFailure name, "out_of_memory", "timeout", "crashed" or "error"; empty if imported
  std::string failure;
  std::string reason;  // the error message
  double scale = 1, density_kg_m3 = 0, friction = 0;
  DecompositionReport decomposition;
  // MeshRepairReport::summary() when a repair was attempted, WrapReport::summary() for a wrap
  std::string repair;
  WrapReport wrap;     // repair: wrap, the wrap's deviation from the file's surface
  std::string remedy;  // a failure's way past it: "--repair wrap", a scale, "--max-memory-mb ..."
  double seconds = 0;
  std::string source_digest, settings_digest;

  bool imported() const { return outcome == "imported" || outcome == "reused"; }
};

struct MeshCollectionSummary {
  std::vector<MeshImportRecord> records;  // in mesh order
  std::size_t imported = 0, reused = 0, failed = 0;
  std::size_t stale_removed = 0;  // objects of meshes no longer in the folder, removed
  double wall_s = 0;
};

// Imports the collection into options.out_dir (see the top of this file). The folder must be
// missing, empty, or the output of an earlier import. Throws Error only for what stops the whole
// run (a bad table, an unusable output folder, another import running there); every mesh's own
// failure is a record.
MeshCollectionSummary import_mesh_collection(const MeshCollectionOptions& options);

// Every mesh as a text table (outcome, parts, volume error, surface deviation, time), then the
// counts by outcome and the median and slowest import time.
std::string format_import_table(const MeshCollectionSummary& summary);

}  // namespace graspflow::objects
