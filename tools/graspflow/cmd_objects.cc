// graspflow objects: writes the built-in object set, or imports one mesh file, into DIR.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>

#include "commands.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/sim/mesh_import.h"
#include "graspflow/sim/object_generator.h"
#include "graspflow/sim/object_io.h"

namespace graspflow::cli {
namespace {

struct ObjectsOptions {
  std::string out;
  std::string config;
  std::uint64_t seed = 0;
  std::string mesh;
  double scale = 1.0;
  bool force = false;
  sim::DecompositionOptions decomposition;
};

void print_set_summary(const std::vector<sim::ObjectModel>& objects, double seconds,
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
  sim::ObjectSetConfig config;
  if (!opt.config.empty()) config = load_config<sim::ObjectSetConfig>(opt.config);
  if (seed_given) config.seed = opt.seed;
  sim::check_object_set_config(config);
  const std::filesystem::path dir(opt.out);
  sim::check_object_set_destination(dir, opt.force);  // before the work; checked again at the end

  if (!opt.mesh.empty()) {
    sim::MeshImportOptions import;
    import.scale = opt.scale;
    import.density_kg_m3 = config.density_kg_m3;
    import.friction = config.friction;
    import.decomposition = opt.decomposition;
    // Everything is computed before the first file is written: a bad mesh leaves no output.
    const sim::ImportedObject imported = sim::import_mesh(opt.mesh, import);
    sim::write_object_set({imported.object}, dir, opt.force);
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
    std::printf("\nsize %.1f cm, mass %.1f g (density %g kg/m^3, from the %s)\n",
                o.bounds().sizes().maxCoeff() * 100, o.mass.mass_kg * 1000, o.density_kg_m3,
                o.mass_from_mesh ? "mesh" : "parts");
    std::printf("written %s/%s.{obj,json}\n", dir.c_str(), o.name.c_str());
    return;
  }
  const std::vector<sim::ObjectModel> objects = sim::generate_object_set(config);
  sim::write_object_set(objects, dir, opt.force);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_set_summary(objects, seconds, dir);
}

}  // namespace

void add_objects_command(CLI::App& app) {
  auto opt = std::make_shared<ObjectsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "objects",
      "Generate the built-in object set (10 categories, seeded), or import one mesh file, into "
      "DIR as <name>.obj (one mesh per convex part) + <name>.json (metadata) + index.json");
  cmd->add_option("--out", opt->out,
                  "Output folder (created whole once complete; if it exists it must be empty, or "
                  "an object set and --force given)")
      ->required();
  cmd->add_flag("--force", opt->force,
                "Replace the object set in --out (the new set is swapped in whole once complete)");
  cmd->add_option("--config", opt->config,
                  "YAML object set config (default: built-in defaults = configs/objects.yaml)");
  CLI::Option* seed =
      cmd->add_option("--seed", opt->seed, "Seed of the set (overrides the config)");
  CLI::Option* mesh = cmd->add_option(
      "--mesh", opt->mesh,
      "Import this mesh file instead (OBJ, STL, PLY, glTF/GLB, DAE, ...): several meshes = a "
      "convex decomposition, one non-convex closed mesh is decomposed");
  cmd->add_option("--scale", opt->scale, "Scale applied to the mesh file's coordinates (to metres)")
      ->needs(mesh);
  cmd->add_option("--resolution", opt->decomposition.resolution,
                  "Decomposition: scanlines across the largest extent")
      ->capture_default_str()
      ->needs(mesh);
  cmd->add_option("--max-parts", opt->decomposition.max_parts,
                  "Decomposition: maximum number of convex parts")
      ->capture_default_str()
      ->needs(mesh);
  cmd->add_option("--target-error", opt->decomposition.target_volume_error,
                  "Decomposition: stop once the parts exceed the mesh volume by this fraction")
      ->capture_default_str()
      ->needs(mesh);
  cmd->add_option(
         "--target-deviation", opt->decomposition.target_surface_deviation_m,
         "Decomposition: and once no part's surface is farther than this from the mesh's, m")
      ->capture_default_str()
      ->needs(mesh);
  seed->excludes(mesh);
  cmd->callback(
      [opt, seed] { run_guarded("objects", [&] { run_objects(*opt, seed->count() > 0); }); });
}

}  // namespace graspflow::cli
