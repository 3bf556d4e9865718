// graspflow objects: writes the built-in object set, imports one mesh file, or imports a folder of
// meshes, into DIR.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "command_config.h"
#include "commands.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/mesh_collection.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/render/object_sheet.h"

namespace graspflow::cli {
namespace {

struct ObjectsOptions {
  std::string out;
  std::string config;
  std::uint64_t seed = 0;
  std::string mesh;
  double scale = 1.0;
  std::optional<double> density_kg_m3, friction;
  bool force = false;
  // Import settings given on the command line; each overrides the config's `import` field
  // (`overrides` copies those that were given, `override_flags` names their flags by field).
  objects::MeshImportOptions import;
  bool no_repair = false;
  std::string repair;  // --repair: off, close or wrap
  std::vector<std::function<void(objects::MeshImportOptions&)>> overrides;
  FlagNames override_flags;
  // --meshes: a folder of meshes
  std::string meshes, table;
  int threads = 0;
  bool retry_failed = false, quiet = false;
  std::string sheet;  // --sheet: a PNG of each imported mesh beside its parts
};

objects::MeshImportOptions import_options(const ObjectsOptions& opt,
                                          const objects::ObjectSetConfig& config) {
  objects::MeshImportOptions import = config.import;
  for (const auto& apply : opt.overrides) apply(import);
  import.scale = opt.scale;
  import.density_kg_m3 = opt.density_kg_m3.value_or(config.density_kg_m3);
  import.friction = opt.friction.value_or(config.friction);
  // The config's values were checked as it loaded: a bad value here is a flag's.
  with_flag_names(opt.override_flags, [&] { validate_config(import); });
  return import;
}

// The source's caption in the sheet (the parts' half names their count): volume error (not for
// given parts) and deviation.
std::string sheet_caption(const objects::DecompositionReport& r) {
  std::string caption;
  if (r.method != "given") caption += fmt::format("vol {:+.1f} %, ", 100 * r.volume_error);
  return caption + fmt::format("dev {:.1f} mm", 1000 * r.max_surface_deviation_m);
}

struct SheetObject {
  objects::ObjectModel object;
  std::filesystem::path file;  // the mesh file, read again at `scale` for its source half
  double scale = 1;
  std::string caption;
};

// Writes the sheet (render/object_sheet.h): each object's source mesh, read again from its file,
// beside its parts. Rendering is the command's: objects/ does not depend on render/.
void write_sheet(const std::string& path, const std::vector<SheetObject>& objects) {
  if (objects.empty()) return;
  std::vector<render::ObjectSheetEntry> entries;
  for (const SheetObject& o : objects) {
    render::ObjectSheetEntry entry;
    entry.object = &o.object;
    entry.caption = o.caption;
    for (objects::NamedMesh& m : objects::read_mesh_file(o.file, o.scale))
      entry.source.push_back(std::move(m.mesh));
    entries.push_back(std::move(entry));
  }
  render::write_png(path, render::render_object_sheet(entries));
  std::printf("sheet: %s (%zu meshes)\n", path.c_str(), entries.size());
}

// Exit status 0 with a warning count when some meshes failed; 1 when none could be imported.
void run_collection(const ObjectsOptions& opt, const objects::ObjectSetConfig& config) {
  objects::MeshCollectionOptions options;
  options.meshes_dir = opt.meshes;
  options.out_dir = opt.out;
  options.table = opt.table;
  options.import = import_options(opt, config);
  options.parallel = opt.threads > 0
                         ? opt.threads
                         : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  options.seed = config.seed;
  options.retry_failed = opt.retry_failed;
  options.progress = !opt.quiet;
  objects::MeshCollectionSummary summary;
  with_flag_names({{"parallel", "--threads"}},
                  [&] { summary = objects::import_mesh_collection(options); });
  std::fputs(objects::format_import_table(summary).c_str(), stdout);
  std::printf("report: %s/import_report.json\n", opt.out.c_str());
  if (summary.imported + summary.reused == 0)
    fail(opt.meshes, "no mesh could be imported (reasons in {}/import_report.json)", opt.out);
  if (!opt.sheet.empty()) {
    std::vector<SheetObject> shown;
    for (const objects::MeshImportRecord& r : summary.records)
      if (r.imported())
        shown.push_back({objects::read_object(std::filesystem::path(opt.out) / (r.name + ".json")),
                         std::filesystem::path(opt.meshes) / r.mesh, r.scale,
                         sheet_caption(r.decomposition) + (r.wrap.wrapped ? "\nwrapped" : "")});
    write_sheet(opt.sheet, shown);
  }
  std::fflush(stdout);
  if (summary.failed > 0)
    std::fprintf(stderr, "graspflow objects: warning: %zu of %zu meshes failed (listed above)\n",
                 summary.failed, summary.records.size());
  std::printf("object set: %s (%zu objects)\n", opt.out.c_str(), summary.imported + summary.reused);
}

void print_set_summary(const std::vector<objects::ObjectModel>& objects, double seconds,
                       const std::filesystem::path& dir) {
  struct Row {
    int count = 0, unseen = 0;
    double size_min = 1e9, size_max = 0, mass_min = 1e9, mass_max = 0;
  };
  std::vector<std::string> order;
  std::map<std::string, Row> rows;
  for (const auto& o : objects) {
    if (!rows.count(o.category)) order.push_back(o.category);
    Row& r = rows[o.category];
    ++r.count;
    r.unseen += o.split == "unseen";
    const double size = o.bounds().sizes().maxCoeff() * 100;
    r.size_min = std::min(r.size_min, size);
    r.size_max = std::max(r.size_max, size);
    r.mass_min = std::min(r.mass_min, o.mass.mass_kg * 1000);
    r.mass_max = std::max(r.mass_max, o.mass.mass_kg * 1000);
  }
  std::printf("%-10s %5s %6s %15s %15s\n", "category", "count", "unseen", "size (cm)", "mass (g)");
  for (const auto& c : order) {
    const Row& r = rows[c];
    std::printf("%-10s %5d %6d %6.1f - %6.1f %6.1f - %6.1f\n", c.c_str(), r.count, r.unseen,
                r.size_min, r.size_max, r.mass_min, r.mass_max);
  }
  std::printf("%zu objects written to %s in %.2f s\n", objects.size(), dir.c_str(), seconds);
}

void run_objects(const ObjectsOptions& opt, bool seed_given) {
  const auto start = std::chrono::steady_clock::now();
  CommandConfig<objects::ObjectSetConfig> given(opt.config);
  if (seed_given) {
    given->seed = opt.seed;
    given.set_by("seed", "--seed");
  }
  const objects::ObjectSetConfig& config = given.check(objects::check_object_set_config);
  const std::filesystem::path dir(opt.out);
  if (opt.meshes.empty())  // before the work; checked again at the end
    objects::check_object_set_destination(dir, opt.force);

  if (!opt.meshes.empty()) {
    if (opt.force) fail("--force", "does not apply to --meshes (a rerun resumes the import)");
    run_collection(opt, config);
    return;
  }
  if (!opt.mesh.empty()) {
    const objects::MeshImportOptions import = import_options(opt, config);
    // Everything is computed before the first file is written: a bad mesh leaves no output.
    const objects::ImportedObject imported = objects::import_mesh(opt.mesh, import);
    objects::write_object_set({imported.object}, dir, opt.force);
    const auto& r = imported.report;
    const auto& o = imported.object;
    std::printf("%s: %zu mesh(es), %zu triangles, method %s\n", opt.mesh.c_str(), r.mesh_count,
                r.triangle_count, r.method.c_str());
    std::printf("parts %zu, parts volume %.6g m^3", r.part_count, r.parts_volume_m3);
    if (r.method != "given")
      std::printf(", mesh volume %.6g m^3, volume error %+.2f %%", r.mesh_volume_m3,
                  100 * r.volume_error);
    std::printf(", max surface deviation %.3f mm (%zu samples)", 1000 * r.max_surface_deviation_m,
                r.deviation_samples);
    if (r.has_grasp_check)
      std::printf(
          "\nmesh to parts max %.3f mm (mean %.3f mm); thinnest part %.2f mm, %zu under "
          "%.0f mm",
          1000 * r.mesh_to_parts_max_m, 1000 * r.mesh_to_parts_mean_m, 1000 * r.thinnest_part_m,
          r.thin_parts, 1000 * objects::kThinnestHeldWallM);
    std::printf("\nsize %.1f cm, mass %.1f g (density %g kg/m^3, from the %s)\n",
                o.bounds().sizes().maxCoeff() * 100, o.mass.mass_kg * 1000, o.density_kg_m3,
                o.mass_from_mesh ? "mesh" : "parts");
    if (imported.repair.attempted) std::printf("repair: %s\n", imported.repair.summary().c_str());
    if (imported.wrap.wrapped) std::printf("wrap: %s\n", imported.wrap.summary().c_str());
    std::printf("written %s/%s.{obj,json}\n", dir.c_str(), o.name.c_str());
    if (!opt.sheet.empty()) write_sheet(opt.sheet, {{o, opt.mesh, opt.scale, sheet_caption(r)}});
    return;
  }
  const std::vector<objects::ObjectModel> objects = objects::generate_object_set(config);
  objects::write_object_set(objects, dir, opt.force);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_set_summary(objects, seconds, dir);
}

// The objects command as it is declared: its options, and those its callback checks and reads.
struct ObjectsCommand {
  std::shared_ptr<ObjectsOptions> opt = std::make_shared<ObjectsOptions>();
  CLI::App* cmd = nullptr;
  CLI::Option *seed = nullptr, *mesh = nullptr, *meshes = nullptr, *no_repair = nullptr,
              *repair = nullptr;
  // Options that apply to --mesh or --meshes only, in the order they are checked.
  std::vector<CLI::Option*> import_only;
  // Each import setting's option, its field (as validate_config names it) and how it is copied.
  struct Setting {
    CLI::Option* option;
    std::string field;
    std::function<void(objects::MeshImportOptions&)> apply;
  };
  std::vector<Setting> settings;

  // An import setting: defaults from the config's `import` section (configs/objects.yaml).
  template <typename Field>
  CLI::Option* setting(CLI::Option* option, Field objects::MeshImportOptions::*field,
                       const char* field_name) {
    option->capture_default_str();
    import_only.push_back(option);
    settings.push_back({option, field_name, [opt = opt, field](objects::MeshImportOptions& to) {
                          to.*field = opt->import.*field;
                        }});
    return option;
  }

  template <typename Field>
  void decomposition(const char* name, Field objects::DecompositionOptions::*field,
                     const char* field_name, const char* help) {
    CLI::Option* option = cmd->add_option(name, opt->import.decomposition.*field, help);
    option->capture_default_str();
    import_only.push_back(option);
    settings.push_back({option, std::string("decomposition.") + field_name,
                        [opt = opt, field](objects::MeshImportOptions& to) {
                          to.decomposition.*field = opt->import.decomposition.*field;
                        }});
  }
};

// The generated set's options, shared by every mode: --out, --force, --config, --seed.
void add_set_options(ObjectsCommand& c) {
  CLI::App* cmd = c.cmd;
  ObjectsOptions& opt = *c.opt;
  cmd->add_option("--out", opt.out,
                  "Output folder (created whole once complete; if it exists it must be empty, or "
                  "an object set and --force given; with --meshes: filled mesh by mesh, index.json "
                  "last, and a rerun resumes)")
      ->required();
  cmd->add_flag("--force", opt.force,
                "Replace the object set in --out (the new set is swapped in whole once complete)");
  cmd->add_option("--config", opt.config,
                  "YAML object set config (default: built-in defaults = configs/objects.yaml)");
  c.seed = cmd->add_option("--seed", opt.seed, "Seed of the set (overrides the config)");
}

// --mesh or --meshes, and the per-object settings both take: --scale, --density, --friction.
void add_mesh_options(ObjectsCommand& c) {
  CLI::App* cmd = c.cmd;
  ObjectsOptions& opt = *c.opt;
  c.mesh = cmd->add_option(
      "--mesh", opt.mesh,
      "Import this mesh file instead (OBJ, STL, PLY, glTF/GLB, DAE, ...): several meshes = a "
      "convex decomposition, one non-convex closed mesh is decomposed");
  c.meshes = cmd->add_option(
      "--meshes", opt.meshes,
      "Import every mesh file under this folder instead, each in a child process (a crash or "
      "a hang costs that mesh only); category = parent folder name (Category/id.obj); failures "
      "are skipped and listed in OUT/import_report.json; rerunning resumes");
  c.mesh->excludes(c.meshes);
  c.seed->excludes(c.mesh);
  CLI::Option* scale =
      cmd->add_option("--scale", opt.scale, "Scale applied to the mesh coordinates (to metres)");
  CLI::Option* density =
      cmd->add_option("--density", opt.density_kg_m3,
                      "Density, kg/m^3 (default: the config's density_kg_m3, 150)")
          ->check(PositiveNumber);
  CLI::Option* friction =
      cmd->add_option("--friction", opt.friction, "Friction coefficient (default: the config's)")
          ->check(PositiveNumber);
  c.import_only = {scale, density, friction};
}

// --meshes only: --table, --threads, --retry-failed; and --quiet (any mode).
void add_collection_options(ObjectsCommand& c) {
  CLI::App* cmd = c.cmd;
  ObjectsOptions& opt = *c.opt;
  CLI::Option* table = cmd->add_option(
      "--table", opt.table,
      "With --meshes: per-mesh settings, CSV with a header or JSON array; columns mesh (path under "
      "--meshes, extension optional), scale, density_kg_m3, friction, category, split "
      "(train|unseen); empty cells take the defaults");
  table->check(ExistingFile)->needs(c.meshes);
  cmd->add_option("--threads,-j", opt.threads,
                  "With --meshes: meshes imported at once (default: all cores)")
      ->check(PositiveInteger)
      ->needs(c.meshes);
  cmd->add_flag("--retry-failed", opt.retry_failed,
                "With --meshes: import again the unchanged meshes that failed in an earlier run")
      ->needs(c.meshes);
  cmd->add_flag("--quiet,-q", opt.quiet, "No progress display");
  c.import_only.push_back(
      cmd->add_option("--sheet", opt.sheet,
                      "With --mesh or --meshes: write a PNG contact sheet, one panel per imported "
                      "mesh: the mesh as the file gives it beside its convex parts, coloured"));
}

// The config's `import` settings that a flag overrides: limits, the split and the repair.
void add_import_settings(ObjectsCommand& c) {
  CLI::App* cmd = c.cmd;
  objects::MeshImportOptions& import = c.opt->import;
  using Import = objects::MeshImportOptions;
  c.setting(cmd->add_option("--timeout", import.timeout_s,
                            "With --meshes: seconds one mesh may take before its import is killed"),
            &Import::timeout_s, "timeout_s")
      ->needs(c.meshes);
  c.setting(cmd->add_option("--max-memory-mb", import.max_memory_mb,
                            "With --meshes: memory one mesh's import may allocate, MiB"),
            &Import::max_memory_mb, "max_memory_mb")
      ->needs(c.meshes);
  c.setting(cmd->add_option("--unseen-fraction", import.unseen_fraction,
                            "With --meshes: share of each category held out as unseen where the "
                            "table gives no split (seeded by the config's seed; at least one of "
                            "two or more)"),
            &Import::unseen_fraction, "unseen_fraction")
      ->needs(c.meshes);
  c.setting(cmd->add_option("--max-triangles", import.max_triangles,
                            "Refuse a mesh with more triangles than this"),
            &Import::max_triangles, "max_triangles");
  c.setting(
      cmd->add_option("--max-hull-vertices", import.max_hull_vertices,
                      "Vertices of each convex part at most (a larger hull is replaced by an "
                      "inscribed one of its farthest vertices; collision time grows with them)"),
      &Import::max_hull_vertices, "max_hull_vertices");
  c.setting(cmd->add_option("--max-file-mb", import.max_file_mb,
                            "Refuse a mesh file larger than this, MiB"),
            &Import::max_file_mb, "max_file_mb");
  c.no_repair = cmd->add_flag(
      "--no-repair", c.opt->no_repair,
      "Refuse a mesh that is not closed instead of repairing it (dropping degenerate and "
      "duplicate faces, sewing borders, filling holes up to 20 % of its area); the same as "
      "--repair off");
  c.repair = cmd->add_option("--repair", c.opt->repair,
                             "What is done to a single mesh before its decomposition: off (refuse "
                             "one that is not closed), close (fill its holes, the config's "
                             "default), wrap (CGAL's alpha wrap: a watertight surface around any "
                             "mesh, open, self-intersecting or in loose pieces, within the "
                             "config's import.wrap_options offset_m and alpha_m of it)")
                 ->check(OneOf({"off", "close", "wrap"}))
                 ->excludes(c.no_repair);
  c.import_only.push_back(c.no_repair);
  c.import_only.push_back(c.repair);
}

// The config's `import.decomposition` settings that a flag overrides.
void add_decomposition_settings(ObjectsCommand& c) {
  using Decomposition = objects::DecompositionOptions;
  c.decomposition("--resolution", &Decomposition::resolution, "resolution",
                  "Decomposition: scanlines across the largest extent");
  c.decomposition("--max-parts", &Decomposition::max_parts, "max_parts",
                  "Decomposition: maximum number of convex parts (a file of more meshes, each a "
                  "closed convex part, is refused)");
  c.decomposition("--target-error", &Decomposition::target_volume_error, "target_volume_error",
                  "Decomposition: stop once the parts exceed the mesh volume by this fraction");
  c.decomposition("--target-deviation", &Decomposition::target_surface_deviation_m,
                  "target_surface_deviation_m",
                  "Decomposition: and once no part's surface is farther than this from the "
                  "mesh's, m");
}

// The callback: refuses import settings without --mesh/--meshes, collects the settings given
// (and the flags that name them) into the options, then runs the command.
void run_objects_command(const ObjectsCommand& c) {
  ObjectsOptions& opt = *c.opt;
  if (c.mesh->count() == 0 && c.meshes->count() == 0)
    for (CLI::Option* option : c.import_only)
      if (option->count() > 0) fail(option->get_name(), "applies to --mesh or --meshes only");
  opt.overrides.clear();
  opt.override_flags.clear();
  for (const ObjectsCommand::Setting& s : c.settings)
    if (s.option->count() > 0) {
      opt.overrides.push_back(s.apply);
      opt.override_flags[s.field] = s.option->get_name();
    }
  if (c.no_repair->count() > 0)
    opt.overrides.push_back(
        [](objects::MeshImportOptions& to) { to.repair = objects::RepairMode::kOff; });
  if (c.repair->count() > 0) {
    const objects::RepairMode mode = *objects::kRepairModeNames.parse(opt.repair);
    opt.overrides.push_back([mode](objects::MeshImportOptions& to) { to.repair = mode; });
    opt.override_flags["repair"] = c.repair->get_name();
  }
  run_objects(opt, c.seed->count() > 0);
}

}  // namespace

void add_objects_command(CLI::App& app) {
  ObjectsCommand c;
  c.cmd = app.add_subcommand(
      "objects",
      "Generate the built-in object set (10 categories, seeded), import one mesh file, or import "
      "a folder of meshes, into DIR as <name>.obj (one mesh per convex part) + <name>.json "
      "(metadata) + index.json");
  // Added in this order, which is the order --help lists them.
  add_set_options(c);
  add_mesh_options(c);
  add_collection_options(c);
  add_import_settings(c);
  add_decomposition_settings(c);
  c.cmd->footer(
      "The import settings (--timeout ... --target-deviation) default to the `import` section of "
      "the object config (configs/objects.yaml; `graspflow config objects` prints it); an option "
      "given here overrides it.");
  c.cmd->callback([c] { run_guarded("objects", [&] { run_objects_command(c); }); });
}

}  // namespace graspflow::cli
