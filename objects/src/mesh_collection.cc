#include "graspflow/objects/mesh_collection.h"

#include <fmt/format.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <new>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/child_process.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/hash.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/resumable_job.h"
#include "graspflow/core/version.h"
#include "graspflow/objects/object_io.h"

namespace graspflow::objects {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kRecordFolder = ".import";
constexpr int kRecordVersion = 1;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file.string(), "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// ---- the table ----

const std::set<std::string> kTableColumns{"mesh",     "scale",    "density_kg_m3",
                                          "friction", "category", "split"};

void set_table_value(MeshTableRow& row, const std::string& column, const std::string& text,
                     const std::string& where) {
  if (text.empty()) return;
  if (column == "category") {
    row.category = text;
    return;
  }
  if (column == "split") {
    if (text != "train" && text != "unseen") fail(where, "must be train or unseen, got '{}'", text);
    row.split = text;
    return;
  }
  double value = 0;
  std::size_t used = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value) || !(value > 0))
    fail(where, "must be a positive number, got '{}'", text);
  if (column == "scale")
    row.scale = value;
  else if (column == "density_kg_m3")
    row.density_kg_m3 = value;
  else
    row.friction = value;
}

// Splits one CSV line (fields may be double-quoted, "" inside quotes is a quote).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      fields.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      fields.emplace_back();
    } else if (c != '\r' || quoted) {
      fields.back() += c;
    }
  }
  for (auto& f : fields) {  // trim
    const auto b = f.find_first_not_of(" \t"), e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? "" : f.substr(b, e - b + 1);
  }
  return fields;
}

}  // namespace

std::map<std::string, MeshTableRow> read_mesh_table(const fs::path& file) {
  const std::string text = read_text(file);
  std::map<std::string, MeshTableRow> rows;
  auto add = [&](const std::string& mesh, MeshTableRow row, const std::string& where) {
    if (mesh.empty()) fail(where, "column 'mesh' is empty");
    if (rows.count(mesh))
      fail(where, "mesh '{}' is listed twice (also on line {})", mesh, rows[mesh].line);
    rows[mesh] = std::move(row);
  };
  if (file.extension() == ".json") {
    json j;
    try {
      j = json::parse(text);
    } catch (const json::exception& e) {
      fail(file.string(), "not valid JSON: {}", e.what());
    }
    if (!j.is_array()) fail(file.string(), "must be a JSON array of objects, one per mesh");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string where = fmt::format("{}: entry {}", file.string(), i + 1);
      if (!j[i].is_object()) fail(where, "is not an object");
      MeshTableRow row;
      row.line = i + 1;
      std::string mesh;
      for (const auto& [key, value] : j[i].items()) {
        if (!kTableColumns.count(key))
          fail(where, "unknown key '{}' (known: {})", key, fmt::join(kTableColumns, ", "));
        std::string v = value.is_string()   ? value.get<std::string>()
                        : value.is_number() ? fmt::format("{}", value.get<double>())
                                            : "";
        if (!value.is_string() && !value.is_number())
          fail(where, "key '{}' must be a string or a number, got {}", key, value.dump());
        if (key == "mesh")
          mesh = v;
        else
          set_table_value(row, key, v, fmt::format("{} key '{}'", where, key));
      }
      if (mesh.empty()) fail(where, "has no 'mesh'");
      add(mesh, row, where);
    }
    return rows;
  }
  if (file.extension() != ".csv")
    fail(file.string(), "a mesh table must be .csv or .json, not '{}'", file.extension().string());
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (split_csv(line) == std::vector<std::string>{""}) continue;  // blank line
    const std::vector<std::string> fields = split_csv(line);
    const std::string where = fmt::format("{}:{}", file.string(), number);
    if (header.empty()) {
      header = fields;
      for (const auto& column : header)
        if (!kTableColumns.count(column))
          fail(where, "unknown column '{}' (known: {})", column, fmt::join(kTableColumns, ", "));
      if (std::find(header.begin(), header.end(), "mesh") == header.end())
        fail(where, "the header has no 'mesh' column");
      if (std::set<std::string>(header.begin(), header.end()).size() != header.size())
        fail(where, "the header names a column twice");
      continue;
    }
    if (fields.size() != header.size())
      fail(where, "{} fields, the header has {}", fields.size(), header.size());
    MeshTableRow row;
    row.line = number;
    std::string mesh;
    for (std::size_t c = 0; c < header.size(); ++c) {
      if (header[c] == "mesh")
        mesh = fields[c];
      else
        set_table_value(row, header[c], fields[c], fmt::format("{} column '{}'", where, header[c]));
    }
    add(mesh, row, where);
  }
  if (header.empty()) fail(file.string(), "is empty (a header line is needed)");
  return rows;
}

std::vector<fs::path> find_mesh_files(const fs::path& dir, const fs::path& exclude) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir.string(), "is not a folder");
  const fs::path skip = exclude.empty() ? fs::path() : fs::weakly_canonical(exclude, ec);
  Assimp::Importer importer;
  std::vector<fs::path> files;
  for (auto it =
           fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied);
       it != fs::recursive_directory_iterator(); ++it) {
    const fs::path& path = it->path();
    const bool hidden = path.filename().string().starts_with(".");
    if (it->is_directory(ec)) {
      if (hidden || (!skip.empty() && fs::weakly_canonical(path, ec) == skip))
        it.disable_recursion_pending();
      continue;
    }
    if (hidden || !it->is_regular_file(ec)) continue;
    const std::string extension = path.extension().string();
    if (extension.empty() || !importer.IsExtensionSupported(extension)) continue;
    files.push_back(fs::relative(path, dir));
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::map<std::string, std::string> assign_splits(
    const std::map<std::string, std::string>& category_by_id, std::uint64_t seed,
    double unseen_fraction) {
  std::map<std::string, std::vector<std::pair<std::uint64_t, std::string>>> ranked;
  for (const auto& [id, category] : category_by_id) {
    Fnv1a hash;
    hash.mix_value(seed);
    hash.mix_string(id);
    ranked[category].emplace_back(hash.value(), id);
  }
  std::map<std::string, std::string> split;
  for (auto& [category, ids] : ranked) {
    std::sort(ids.begin(), ids.end());
    std::size_t unseen = static_cast<std::size_t>(std::llround(unseen_fraction * ids.size()));
    if (ids.size() >= 2) unseen = std::clamp<std::size_t>(unseen, 1, ids.size() - 1);
    for (std::size_t k = 0; k < ids.size(); ++k)
      split[ids[k].second] = k < unseen ? "unseen" : "train";
  }
  return split;
}

namespace {

// ---- planning ----

struct PlannedMesh {
  fs::path file;  // relative to the meshes folder
  std::string id, name, category;
  std::string split;  // from the table; empty: by the split rule, once the imports are done
  MeshImportOptions import;
  std::string source_digest, settings_digest;
};

std::string safe_name(const std::string& text) {
  std::string out;
  for (char c : text)
    out +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
  return out;
}

// Everything an import's result depends on besides the file's bytes.
std::string settings_digest(const PlannedMesh& m) {
  const MeshImportOptions& o = m.import;
  const DecompositionOptions& d = o.decomposition;
  json settings = {{"name", m.name},
                   {"category", m.category},
                   {"scale", o.scale},
                   {"density", o.density_kg_m3},
                   {"friction", o.friction},
                   {"convex_tolerance", o.convex_tolerance},
                   {"deviation_samples", o.deviation_samples},
                   {"size", {o.min_size_m, o.max_size_m}},
                   {"max_file_mb", o.max_file_mb},
                   {"max_triangles", o.max_triangles},
                   {"max_hull_vertices", o.max_hull_vertices},
                   // true / false for close / off as before: their digests stay.
                   {"repair", o.repair == RepairMode::kWrap ? json("wrap")
                                                            : json(o.repair == RepairMode::kClose)},
                   {"max_filled_area_fraction", o.repair_options.max_filled_area_fraction},
                   {"decomposition",
                    {d.resolution, d.target_volume_error, d.target_surface_deviation_m,
                     d.deviation_samples_per_part, d.max_parts}},
                   {"timeout_s", o.timeout_s},
                   {"max_memory_mb", o.max_memory_mb},
                   {"version", project_version()}};
  if (o.repair == RepairMode::kWrap)
    settings["wrap_options"] = {o.wrap_options.alpha_m, o.wrap_options.offset_m};
  Fnv1a hash;
  hash.mix_string(settings.dump());
  return hash.hex();
}

std::vector<PlannedMesh> plan(const MeshCollectionOptions& options) {
  const std::vector<fs::path> files = find_mesh_files(options.meshes_dir, options.out_dir);
  if (files.empty())
    fail(options.meshes_dir.string(), "holds no mesh files (of any format assimp reads)");
  std::map<std::string, MeshTableRow> table;
  if (!options.table.empty()) table = read_mesh_table(options.table);
  std::set<std::string> used_rows;

  std::vector<PlannedMesh> meshes;
  std::map<std::string, int> name_count;
  for (const fs::path& file : files) {
    PlannedMesh m;
    m.file = file;
    m.id = fs::path(file).replace_extension().generic_string();
    m.name = safe_name(fs::path(file).replace_extension().generic_string());
    ++name_count[m.name];
    const fs::path parent = file.parent_path();
    m.category = parent.empty() ? "mesh" : parent.filename().string();
    m.import = options.import;
    const MeshTableRow* row = nullptr;
    for (const std::string& key : {file.generic_string(), m.id})
      if (auto it = table.find(key); it != table.end() && !row) {
        row = &it->second;
        used_rows.insert(key);
      }
    if (row) {
      if (row->scale) m.import.scale = *row->scale;
      if (row->density_kg_m3) m.import.density_kg_m3 = *row->density_kg_m3;
      if (row->friction) m.import.friction = *row->friction;
      if (row->category) m.category = *row->category;
      if (row->split) m.split = *row->split;
    }
    meshes.push_back(std::move(m));
  }
  for (const auto& [mesh, row] : table)
    if (!used_rows.count(mesh))
      fail(fmt::format("{}:{}", options.table.string(), row.line),
           "mesh '{}' is not under {} (give its path under that folder, with or without the "
           "extension)",
           mesh, options.meshes_dir.string());
  // Two meshes that would share a name (box.obj, box.ply) each keep their extension.
  std::set<std::string> names;
  for (auto& m : meshes) {
    if (name_count[m.name] > 1) m.name += "_" + safe_name(m.file.extension().string().substr(1));
    if (!names.insert(m.name).second)
      fail(options.meshes_dir.string(), "two meshes would both be named '{}' (one is {})", m.name,
           m.file.string());
  }
  for (auto& m : meshes) {
    try {
      m.source_digest = file_digest(options.meshes_dir / m.file);
    } catch (const Error&) {
      m.source_digest = "unreadable";  // its import says why, as that mesh's failure
    }
    m.settings_digest = settings_digest(m);
  }
  return meshes;
}

// ---- records ----

// NaN (an open input has no volume) as null.
json number_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json wrap_json(const WrapReport& w) {
  return {{"alpha_m", w.alpha_m},
          {"offset_m", w.offset_m},
          {"input_triangles", w.input_triangles},
          {"wrap_triangles", w.wrap_triangles},
          {"samples", w.samples},
          {"wrap_to_input_max_m", w.wrap_to_input_max_m},
          {"wrap_to_input_mean_m", w.wrap_to_input_mean_m},
          {"input_to_wrap_max_m", w.input_to_wrap_max_m},
          {"input_to_wrap_mean_m", w.input_to_wrap_mean_m},
          {"buried_area_fraction", w.buried_area_fraction},
          {"input_volume_m3", number_or_null(w.input_volume_m3)},
          {"wrap_volume_m3", w.wrap_volume_m3},
          {"volume_change", number_or_null(w.volume_change)},
          {"seconds", w.seconds}};
}

double number_of(const json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

WrapReport wrap_of(const json& j) {
  WrapReport w;
  w.wrapped = true;
  w.alpha_m = j.at("alpha_m");
  w.offset_m = j.at("offset_m");
  w.input_triangles = j.at("input_triangles");
  w.wrap_triangles = j.at("wrap_triangles");
  w.samples = j.at("samples");
  w.wrap_to_input_max_m = j.at("wrap_to_input_max_m");
  w.wrap_to_input_mean_m = j.at("wrap_to_input_mean_m");
  w.input_to_wrap_max_m = j.at("input_to_wrap_max_m");
  w.input_to_wrap_mean_m = j.at("input_to_wrap_mean_m");
  w.buried_area_fraction = j.at("buried_area_fraction");
  w.input_volume_m3 = number_of(j.at("input_volume_m3"));
  w.wrap_volume_m3 = j.at("wrap_volume_m3");
  w.volume_change = number_of(j.at("volume_change"));
  w.seconds = j.at("seconds");
  return w;
}

// The option that would get a failed mesh past its failure, "" where none would.
std::string remedy_for(const MeshImportRecord& r, const MeshImportOptions& o) {
  const bool file_size = r.reason.find("MiB, over the limit") != std::string::npos;
  const bool collapsed = r.reason.find("collapse to points") != std::string::npos;
  if (r.failure == "not_closed")
    return o.repair == RepairMode::kWrap
               ? "a smaller import.wrap_options.alpha_m (the wrap came out open)"
               : "--repair wrap (a watertight surface around it)";
  if (r.failure == "too_large" && file_size)
    return fmt::format("--max-file-mb above the file's size (now {})", o.max_file_mb);
  if (r.failure == "too_large")
    return fmt::format(
        "a scale (--scale, or the table's scale column) that brings it under {} m: it is "
        "probably not in metres",
        o.max_size_m);
  if (r.failure == "too_small" || (r.failure == "degenerate" && collapsed))
    return fmt::format("a larger scale (--scale, or the table's scale column; now {})", r.scale);
  if (r.failure == "degenerate" && o.repair != RepairMode::kWrap)
    return "--repair wrap (a flat or inside-out surface becomes a thin closed shell)";
  if (r.failure == "too_many_triangles")
    return fmt::format("--max-triangles above its count (now {})", o.max_triangles);
  if (r.failure == "too_many_parts")
    return fmt::format("--max-parts above its meshes (now {})", o.decomposition.max_parts);
  if (r.failure == "out_of_memory")
    return fmt::format("--max-memory-mb above {} (or a coarser --resolution)", o.max_memory_mb);
  if (r.failure == "timeout")
    return fmt::format("--timeout above {} s (or a coarser --resolution)", o.timeout_s);
  return "";
}

json record_json(const MeshImportRecord& r) {
  const DecompositionReport& d = r.decomposition;
  json j = {{"mesh", r.mesh},
            {"name", r.name},
            {"category", r.category},
            {"split", r.split},
            {"outcome", r.outcome},
            {"failure", r.failure},
            {"reason", r.reason},
            {"scale", r.scale},
            {"density_kg_m3", r.density_kg_m3},
            {"friction", r.friction},
            {"seconds", r.seconds},
            {"source_digest", r.source_digest},
            {"settings_digest", r.settings_digest},
            {"repair", r.repair}};
  if (!r.remedy.empty()) j["remedy"] = r.remedy;
  if (r.wrap.wrapped) j["wrap"] = wrap_json(r.wrap);
  if (r.imported()) {
    j["decomposition"] = {
        {"method", d.method},
        {"meshes", d.mesh_count},
        {"triangles", d.triangle_count},
        {"parts", d.part_count},
        {"mesh_volume_m3", d.mesh_volume_m3},
        {"parts_volume_m3", d.parts_volume_m3},
        {"volume_error", d.method == "given" ? json(nullptr) : json(d.volume_error)},
        {"max_surface_deviation_m", d.max_surface_deviation_m},
        {"deviation_samples", d.deviation_samples}};
    if (d.has_grasp_check) {
      json& out = j["decomposition"];
      out["mesh_to_parts_max_m"] = d.mesh_to_parts_max_m;
      out["mesh_to_parts_mean_m"] = d.mesh_to_parts_mean_m;
      out["thinnest_part_m"] = d.thinnest_part_m;
      out["thin_parts"] = d.thin_parts;
    }
  }
  return j;
}

std::optional<MeshImportRecord> read_record(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  try {
    const json j = json::parse(read_text(file));
    if (j.at("record_version").get<int>() != kRecordVersion) return std::nullopt;
    const json& m = j.at("mesh");
    MeshImportRecord r;
    r.mesh = m.at("mesh");
    r.name = m.at("name");
    r.category = m.at("category");
    r.split = m.at("split");
    r.outcome = m.at("outcome");
    r.failure = m.at("failure");
    r.reason = m.at("reason");
    r.scale = m.at("scale");
    r.density_kg_m3 = m.at("density_kg_m3");
    r.friction = m.at("friction");
    r.seconds = m.at("seconds");
    r.source_digest = m.at("source_digest");
    r.settings_digest = m.at("settings_digest");
    r.repair = m.at("repair");
    if (m.contains("remedy")) r.remedy = m["remedy"];
    if (m.contains("wrap")) r.wrap = wrap_of(m["wrap"]);
    if (m.contains("decomposition")) {
      const json& d = m["decomposition"];
      DecompositionReport& o = r.decomposition;
      o.method = d.at("method");
      o.mesh_count = d.at("meshes");
      o.triangle_count = d.at("triangles");
      o.part_count = d.at("parts");
      o.mesh_volume_m3 = d.at("mesh_volume_m3");
      o.parts_volume_m3 = d.at("parts_volume_m3");
      o.volume_error = d.at("volume_error").is_null() ? 0.0 : d["volume_error"].get<double>();
      o.max_surface_deviation_m = d.at("max_surface_deviation_m");
      o.deviation_samples = d.at("deviation_samples");
      if (d.contains("mesh_to_parts_max_m")) {
        o.has_grasp_check = true;
        o.mesh_to_parts_max_m = d["mesh_to_parts_max_m"];
        o.mesh_to_parts_mean_m = d.at("mesh_to_parts_mean_m");
        o.thinnest_part_m = d.at("thinnest_part_m");
        o.thin_parts = d.at("thin_parts");
      }
    }
    return r;
  } catch (const std::exception&) {
    return std::nullopt;  // unreadable record: the mesh is imported again
  }
}

void write_record(const fs::path& file, const MeshImportRecord& r) {
  const json j = {{"record_version", kRecordVersion}, {"mesh", record_json(r)}};
  write_file_atomically(file, j.dump(2) + "\n");
}

MeshImportRecord new_record(const PlannedMesh& m) {
  MeshImportRecord r;
  r.mesh = m.file.generic_string();
  r.name = m.name;
  r.category = m.category;
  r.split = m.split.empty() ? "train" : m.split;
  r.scale = m.import.scale;
  r.density_kg_m3 = m.import.density_kg_m3;
  r.friction = m.import.friction;
  r.source_digest = m.source_digest;
  r.settings_digest = m.settings_digest;
  return r;
}

// In the child: imports one mesh, writes its object (if imported) and its record.
int import_one(const PlannedMesh& m, const MeshCollectionOptions& options,
               const fs::path& record_file) {
  const auto start = std::chrono::steady_clock::now();
  MeshImportRecord r = new_record(m);
  try {
    ImportedObject imported = import_mesh(options.meshes_dir / m.file, m.import);
    imported.object.name = m.name;
    imported.object.category = m.category;
    imported.object.split = r.split;
    write_object(imported.object, options.out_dir);
    r.outcome = "imported";
    r.decomposition = imported.report;
    if (imported.repair.attempted) r.repair = imported.repair.summary();
    if (imported.wrap.wrapped) {
      r.wrap = imported.wrap;
      r.repair = imported.wrap.summary();
    }
  } catch (const MeshImportError& e) {
    r.outcome = "failed";
    r.failure = mesh_failure_name(e.failure());
    r.reason = e.what();
  } catch (const std::bad_alloc&) {
    r.outcome = "failed";
    r.failure = "out_of_memory";
    r.reason = fmt::format("{}: the import needed more than the memory limit of {} MiB",
                           (options.meshes_dir / m.file).string(), options.import.max_memory_mb);
  } catch (const std::exception& e) {
    r.outcome = "failed";
    r.failure = "error";
    r.reason = e.what();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.remedy = remedy_for(r, m.import);
  write_record(record_file, r);
  return 0;
}

void remove_object_files(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  fs::remove(dir / (name + ".json"), ec);
  fs::remove(dir / (name + ".obj"), ec);
}

}  // namespace

namespace {

// Objects of meshes gone from the folder (or renamed) go with their records; returns how many.
std::size_t remove_stale(const fs::path& out, const std::vector<PlannedMesh>& meshes) {
  const fs::path records_dir = out / kRecordFolder;
  std::set<std::string> names;
  for (const auto& m : meshes) names.insert(m.name);
  std::vector<std::string> stale;
  for (const auto& entry : fs::directory_iterator(records_dir))
    if (entry.path().extension() == ".json" && !names.count(entry.path().stem().string()))
      stale.push_back(entry.path().stem().string());
  std::error_code ec;
  if (!stale.empty()) fs::remove(out / "index.json", ec);  // not a set until done
  for (const auto& name : stale) {
    remove_object_files(out, name);
    fs::remove(records_dir / (name + ".json"), ec);
  }
  return stale.size();
}

// Imports `todo` in child processes (options.parallel at a time), each bounded in time and
// memory; a child that dies gets its record from the parent.
void import_in_children(const std::vector<std::size_t>& todo,
                        const std::vector<PlannedMesh>& meshes,
                        const MeshCollectionOptions& options, Progress& progress,
                        std::vector<MeshImportRecord>& records) {
  const fs::path& out = options.out_dir;
  const fs::path records_dir = out / kRecordFolder;
  std::error_code ec;
  fs::remove(out / "index.json", ec);  // not a set until done
  run_in_child_processes(
      todo.size(), options.parallel, options.import.timeout_s,
      static_cast<std::uint64_t>(options.import.max_memory_mb * (1 << 20)),
      [&](std::size_t k) {
        const PlannedMesh& m = meshes[todo[k]];
        return import_one(m, options, records_dir / (m.name + ".json"));
      },
      [&](std::size_t k, const ChildOutcome& outcome) {
        const PlannedMesh& m = meshes[todo[k]];
        const fs::path record_file = records_dir / (m.name + ".json");
        std::optional<MeshImportRecord> record;
        if (outcome.ok()) record = read_record(record_file);
        if (!record || record->source_digest != m.source_digest ||
            record->settings_digest != m.settings_digest) {
          // Killed, crashed, or gone before its record was written: the parent writes it.
          MeshImportRecord r = new_record(m);
          r.outcome = outcome.kind == ChildOutcome::Kind::kTimedOut ? "timeout" : "crashed";
          r.failure = r.outcome;
          r.reason = fmt::format("{}: the import {}", (options.meshes_dir / m.file).string(),
                                 describe(outcome, options.import.timeout_s));
          r.seconds = outcome.seconds;
          r.remedy = remedy_for(r, m.import);
          remove_object_files(out, m.name);
          write_record(record_file, r);
          record = r;
        }
        if (!record->imported()) remove_object_files(out, m.name);  // an older import's
        records[todo[k]] = *record;
        progress.add();
      });
}

// Splits by the rule among the meshes that were imported (a failed mesh holds nothing out);
// the objects and records whose split changed are rewritten.
void assign_rule_splits(const std::vector<PlannedMesh>& meshes,
                        const MeshCollectionOptions& options,
                        std::vector<MeshImportRecord>& records) {
  std::map<std::string, std::string> category_by_id;
  for (std::size_t i = 0; i < meshes.size(); ++i)
    if (meshes[i].split.empty() && records[i].imported())
      category_by_id[meshes[i].id] = meshes[i].category;
  const auto splits = assign_splits(category_by_id, options.seed, options.import.unseen_fraction);
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    MeshImportRecord& r = records[i];
    const auto it = splits.find(meshes[i].id);
    if (it == splits.end() || it->second == r.split) continue;
    ObjectModel object = read_object(options.out_dir / (r.name + ".json"));
    object.split = r.split = it->second;
    write_object(object, options.out_dir);
    MeshImportRecord stored = r;
    if (stored.outcome == "reused") stored.outcome = "imported";
    write_record(options.out_dir / kRecordFolder / (r.name + ".json"), stored);
  }
}

std::string import_report_json(const MeshCollectionSummary& summary,
                               const MeshCollectionOptions& options) {
  json report = {{"schema", kImportReportSchema},
                 {"schema_version", kImportReportVersion},
                 {"graspflow_version", project_version()},
                 {"graspflow_revision", project_revision()},
                 {"meshes_dir", fs::absolute(options.meshes_dir).string()},
                 {"table", options.table.empty() ? json(nullptr) : json(options.table.string())},
                 {"seed", options.seed},
                 {"import_config", config_to_yaml(options.import)},
                 {"parallel", options.parallel},
                 {"counts",
                  {{"meshes", summary.records.size()},
                   {"imported", summary.imported},
                   {"reused", summary.reused},
                   {"failed", summary.failed},
                   {"stale_removed", summary.stale_removed}}},
                 {"wall_s", summary.wall_s},
                 {"meshes", json::array()}};
  for (const auto& r : summary.records) report["meshes"].push_back(record_json(r));
  return report.dump(2) + "\n";
}

}  // namespace

MeshCollectionSummary import_mesh_collection(const MeshCollectionOptions& options) {
  if (options.parallel < 1) fail("parallel", "must be at least 1, got {}", options.parallel);
  validate_config(options.import);
  const fs::path& out = options.out_dir;
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    fail(out.string(), "exists and is not a folder");
  if (fs::exists(out, ec) && !fs::is_empty(out, ec) && !fs::is_directory(out / kRecordFolder, ec))
    fail(out.string(),
         "is not empty and is not the output of an earlier 'objects --meshes' (no {}/): refusing "
         "to write there",
         kRecordFolder);
  const std::vector<PlannedMesh> meshes = plan(options);  // a bad table fails before any write
  JobOptions job_options;
  job_options.dir = out;
  job_options.what = "graspflow objects --meshes";
  job_options.lock_file = fs::path(kRecordFolder) / "lock";
  job_options.item_count = meshes.size();
  job_options.items = fmt::format("the {} meshes", meshes.size());
  job_options.item_name = [&](std::size_t i) { return meshes[i].name; };
  job_options.progress_label = "import meshes";
  job_options.progress = options.progress;
  ResumableJob job(std::move(job_options));

  MeshCollectionSummary summary;
  summary.records.resize(meshes.size());
  // A mesh is done when its record says it was imported (or failed, unless retried) from the
  // same bytes and settings: its record is reused.
  JobSteps steps;
  steps.check = [&](std::size_t i) {
    const PlannedMesh& m = meshes[i];
    const auto previous = read_record(out / kRecordFolder / (m.name + ".json"));
    const bool same = previous && previous->source_digest == m.source_digest &&
                      previous->settings_digest == m.settings_digest;
    if (same && previous->imported() && fs::exists(out / (m.name + ".json"))) {
      summary.records[i] = *previous;
      summary.records[i].outcome = "reused";
      return ItemState::complete();
    }
    if (same && !previous->imported() && !options.retry_failed) {
      summary.records[i] = *previous;
      summary.records[i].outcome = "failed_before";
      return ItemState::complete();
    }
    return ItemState::to_do();
  };
  summary.stale_removed = remove_stale(out, meshes);
  steps.run_all = [&](const std::vector<std::size_t>& todo, Progress& progress) {
    import_in_children(todo, meshes, options, progress, summary.records);
  };
  const JobOutcome outcome = job.run(steps);
  assign_rule_splits(meshes, options, summary.records);
  std::vector<std::string> imported;
  for (const auto& r : summary.records) {
    if (r.outcome == "imported") ++summary.imported;
    if (r.outcome == "reused") ++summary.reused;
    if (r.imported())
      imported.push_back(r.name);
    else
      ++summary.failed;
  }
  if (!imported.empty()) write_object_set_index(out, imported);
  summary.wall_s = job.elapsed_s();
  job.write_report("import_report.json", import_report_json(summary, options));
  return summary;
}

std::string format_import_table(const MeshCollectionSummary& summary) {
  std::string text = fmt::format("{:<40} {:<13} {:>5} {:>9} {:>9} {:>8}  {}\n", "mesh", "outcome",
                                 "parts", "vol err", "dev (mm)", "time (s)", "reason / repair");
  std::vector<double> times;
  for (const auto& r : summary.records) {
    const DecompositionReport& d = r.decomposition;
    std::string mesh = r.mesh.size() > 40 ? "..." + r.mesh.substr(r.mesh.size() - 37) : r.mesh;
    std::string note = r.imported() ? r.repair : r.failure + ": " + r.reason;
    if (!r.imported() && !r.remedy.empty()) note += " (try " + r.remedy + ")";
    if (r.outcome == "imported" || r.outcome == "failed" || r.outcome == "timeout" ||
        r.outcome == "crashed")
      times.push_back(r.seconds);
    text += fmt::format(
        "{:<40} {:<13} {:>5} {:>9} {:>9} {:>8.2f}  {}\n", mesh, r.outcome,
        r.imported() ? fmt::format("{}", d.part_count) : "-",
        r.imported() && d.method != "given" ? fmt::format("{:+.2f}%", 100 * d.volume_error) : "-",
        r.imported() ? fmt::format("{:.2f}", 1000 * d.max_surface_deviation_m) : "-", r.seconds,
        note);
  }
  text += fmt::format("{} meshes: {} imported, {} reused from an earlier run, {} failed",
                      summary.records.size(), summary.imported, summary.reused, summary.failed);
  if (summary.stale_removed)
    text += fmt::format(", {} stale objects removed", summary.stale_removed);
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    text += fmt::format("; import time per mesh: median {:.2f} s, slowest {:.2f} s",
                        times[times.size() / 2], times.back());
  }
  return text + fmt::format(" ({:.1f} s wall)\n", summary.wall_s);
}

}  // namespace graspflow::objects
