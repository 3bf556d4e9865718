#include "graspflow/objects/object_io.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/mesh_import.h"

namespace graspflow::objects {
namespace {

using nlohmann::json;
constexpr int kFormatVersion = 1;
// Recomputed mass properties must match the stored ones this closely (relative): the OBJ holds
// the exact float vertices, so only summation order differs.
constexpr double kMatchTolerance = 1e-9;

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

json mass_json(const MassProperties& m) {
  json inertia = json::array();
  for (int r = 0; r < 3; ++r)
    inertia.push_back(json::array(
        {m.inertia_about_com(r, 0), m.inertia_about_com(r, 1), m.inertia_about_com(r, 2)}));
  return {{"volume_m3", m.volume_m3},
          {"mass_kg", m.mass_kg},
          {"com_m", vec_json(m.com)},
          {"inertia_about_com_kg_m2", inertia}};
}

// Field access that names the file and the field in every error.
class Reader {
 public:
  Reader(const json& j, std::string file, std::string prefix = "")
      : j_(j), file_(std::move(file)), prefix_(std::move(prefix)) {}

  const json& at(const std::string& key) const {
    if (!j_.is_object() || !j_.contains(key)) fail(file_, "field '{}{}' is missing", prefix_, key);
    return j_.at(key);
  }
  template <class T>
  T get(const std::string& key) const {
    const json& v = at(key);
    try {
      T out = v.get<T>();
      if constexpr (std::is_floating_point_v<T>) {
        if (!std::isfinite(out)) throw std::domain_error("not finite");
      }
      return out;
    } catch (const std::exception&) {
      fail(file_, "field '{}{}' has the wrong type or value: {}", prefix_, key, v.dump());
    }
  }
  Vec3 vec3(const std::string& key) const {
    const auto a = get<std::vector<double>>(key);
    if (a.size() != 3) fail(file_, "field '{}{}' must have 3 numbers", prefix_, key);
    for (double x : a)
      if (!std::isfinite(x)) fail(file_, "field '{}{}' must be finite", prefix_, key);
    return {a[0], a[1], a[2]};
  }
  Reader sub(const std::string& key) const { return Reader(at(key), file_, prefix_ + key + "."); }
  Reader element(const std::string& key, std::size_t i) const {
    return Reader(at(key).at(i), file_, fmt::format("{}{}[{}].", prefix_, key, i));
  }
  [[noreturn]] void invalid(const std::string& key, const std::string& what) const {
    fail(file_, "field '{}{}' {}", prefix_, key, what);
  }
  [[noreturn]] void mismatch(const std::string& key, double stored, double recomputed,
                             const std::string& mesh) const {
    fail(file_, "field '{}{}' is {} but the geometry in {} gives {}", prefix_, key, stored, mesh,
         recomputed);
  }

 private:
  const json& j_;
  std::string file_;
  std::string prefix_;
};

MassProperties read_mass(const Reader& r) {
  MassProperties m;
  m.volume_m3 = r.get<double>("volume_m3");
  m.mass_kg = r.get<double>("mass_kg");
  m.com = r.vec3("com_m");
  const auto rows = r.get<std::vector<std::vector<double>>>("inertia_about_com_kg_m2");
  if (rows.size() != 3) r.invalid("inertia_about_com_kg_m2", "must be a 3x3 matrix");
  for (int i = 0; i < 3; ++i) {
    if (rows[i].size() != 3) r.invalid("inertia_about_com_kg_m2", "must be a 3x3 matrix");
    for (int k = 0; k < 3; ++k) m.inertia_about_com(i, k) = rows[i][k];
  }
  if (!(m.volume_m3 > 0)) r.invalid("volume_m3", "must be positive");
  if (!(m.mass_kg > 0)) r.invalid("mass_kg", "must be positive");
  if (!m.inertia_about_com.allFinite()) r.invalid("inertia_about_com_kg_m2", "must be finite");
  return m;
}

json parse_json_file(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    fail(path.string(), "not valid JSON: {}", e.what());
  }
}

bool close(double a, double b, double scale) {
  return std::abs(a - b) <= kMatchTolerance * std::max(scale, 1e-300);
}

}  // namespace

void write_object(const ObjectModel& object, const std::filesystem::path& dir) {
  if (object.parts.empty()) fail(object.name, "object has no parts");
  std::vector<NamedMesh> meshes;
  json parts = json::array();
  for (const auto& part : object.parts) {
    meshes.push_back({part.name, part.hull});
    parts.push_back({{"name", part.name},
                     {"label", part.label},
                     {"volume_m3", mass_properties(part.hull, 1.0).volume_m3}});
  }
  const Eigen::AlignedBox3d bounds = object.bounds();
  json j = {{"format_version", kFormatVersion},
            {"name", object.name},
            {"category", object.category},
            {"instance_seed", object.instance_seed},
            {"split", object.split},
            {"source", object.source},
            {"scale", object.scale},
            {"density_kg_m3", object.density_kg_m3},
            {"friction", object.friction},
            {"mesh_file", object.name + ".obj"},
            {"frame", "object frame O, metres; parts are convex, non-overlapping"},
            {"parts", parts},
            {"mass_from", object.mass_from_mesh ? "mesh" : "parts"},
            {"mass", mass_json(object.mass)},
            {"bounds_m", {{"min", vec_json(bounds.min())}, {"max", vec_json(bounds.max())}}},
            {"geometry_hash", object.geometry_hash()}};
  if (const auto& a = object.approximation) {
    json d = {{"method", a->method},
              {"max_surface_deviation_m", a->max_surface_deviation_m},
              {"surface_deviation_samples", a->deviation_samples}};
    if (std::isfinite(a->volume_error)) d["volume_error"] = a->volume_error;
    j["decomposition"] = d;
  }
  // The mesh first: a reader starts from the .json, which then always finds its .obj.
  write_mesh_file(meshes, dir / (object.name + ".obj"), "objnomtl");
  write_file_atomically(dir / (object.name + ".json"), j.dump(2) + "\n");
}

ObjectModel read_object(const std::filesystem::path& json_path) {
  const std::string file = json_path.string();
  const json j = parse_json_file(json_path);
  const Reader r(j, file);
  if (const int version = r.get<int>("format_version"); version != kFormatVersion)
    fail(file, "field 'format_version' is {}, this build reads {}", version, kFormatVersion);
  ObjectModel object;
  object.name = r.get<std::string>("name");
  object.category = r.get<std::string>("category");
  object.instance_seed = r.get<std::uint64_t>("instance_seed");
  object.split = r.get<std::string>("split");
  if (object.split != "train" && object.split != "unseen")
    fail(file, "field 'split' must be \"train\" or \"unseen\", got \"{}\"", object.split);
  object.source = r.get<std::string>("source");
  object.scale = r.get<double>("scale");
  object.density_kg_m3 = r.get<double>("density_kg_m3");
  if (!(object.density_kg_m3 > 0)) fail(file, "field 'density_kg_m3' must be positive");
  object.friction = r.get<double>("friction");
  if (!(object.friction > 0)) fail(file, "field 'friction' must be positive");
  const std::string mass_from = r.get<std::string>("mass_from");
  if (mass_from != "parts" && mass_from != "mesh")
    fail(file, "field 'mass_from' must be \"parts\" or \"mesh\", got \"{}\"", mass_from);

  // Geometry: one mesh per part, matched by name.
  const std::filesystem::path obj = json_path.parent_path() / r.get<std::string>("mesh_file");
  std::vector<NamedMesh> meshes = read_mesh_file(obj);
  std::map<std::string, const NamedMesh*> by_name;
  for (const auto& m : meshes) by_name[m.name] = &m;
  const json& parts = r.at("parts");
  if (!parts.is_array() || parts.empty()) fail(file, "field 'parts' must be a non-empty list");
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const Reader p = r.element("parts", i);
    ConvexPart part{p.get<std::string>("name"), p.get<std::string>("label"), {}};
    auto it = by_name.find(part.name);
    if (it == by_name.end())
      fail(obj.string(), "no mesh named '{}' (part {} of {})", part.name, i, file);
    // The part is the file's mesh as written, checked, not re-hulled: qhull keeps or drops
    // nearly coplanar points depending on the point set it is given, so the hull of a hull's
    // vertices can lose some, and the geometry would no longer be the one the hash recorded.
    part.hull = it->second->mesh;
    if (const std::string problem = convex_part_problem(part.hull); !problem.empty())
      fail(obj.string(), "mesh '{}' is not a valid convex part: {}", part.name, problem);
    const double stored = p.get<double>("volume_m3");
    const double volume = mass_properties(part.hull, 1.0).volume_m3;
    if (!close(stored, volume, stored)) p.mismatch("volume_m3", stored, volume, obj.string());
    by_name.erase(it);
    object.parts.push_back(std::move(part));
  }
  if (!by_name.empty())
    fail(obj.string(), "mesh '{}' is not listed in the parts of {}", by_name.begin()->first, file);

  const MassProperties stored = read_mass(r.sub("mass"));
  object.update_mass();
  if (mass_from == "mesh") {
    object.mass = stored;  // from the source mesh, which the parts only approximate
    object.mass_from_mesh = true;
  } else {
    const Reader m = r.sub("mass");
    const MassProperties& now = object.mass;
    const double extent = object.bounds().sizes().maxCoeff();
    if (!close(stored.volume_m3, now.volume_m3, stored.volume_m3))
      m.mismatch("volume_m3", stored.volume_m3, now.volume_m3, obj.string());
    if (!close(stored.mass_kg, now.mass_kg, stored.mass_kg))
      m.mismatch("mass_kg", stored.mass_kg, now.mass_kg, obj.string());
    for (int k = 0; k < 3; ++k)
      if (!close(stored.com[k], now.com[k], extent))
        m.mismatch(fmt::format("com_m[{}]", k), stored.com[k], now.com[k], obj.string());
    const double inertia_scale = now.inertia_about_com.norm();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (!close(stored.inertia_about_com(a, b), now.inertia_about_com(a, b), inertia_scale))
          m.mismatch(fmt::format("inertia_about_com_kg_m2[{}][{}]", a, b),
                     stored.inertia_about_com(a, b), now.inertia_about_com(a, b), obj.string());
  }
  if (j.contains("decomposition")) {  // imported objects; files before it lack it
    const Reader d = r.sub("decomposition");
    MeshApproximation a;
    a.method = d.get<std::string>("method");
    a.volume_error = j["decomposition"].contains("volume_error")
                         ? d.get<double>("volume_error")
                         : std::numeric_limits<double>::quiet_NaN();
    a.max_surface_deviation_m = d.get<double>("max_surface_deviation_m");
    if (!(a.max_surface_deviation_m >= 0))
      d.invalid("max_surface_deviation_m", "must not be negative");
    a.deviation_samples = d.get<std::size_t>("surface_deviation_samples");
    object.approximation = a;
  }
  const std::string hash = r.get<std::string>("geometry_hash");
  if (hash != object.geometry_hash())
    fail(file, "field 'geometry_hash' is {} but the geometry in {} hashes to {}", hash,
         obj.string(), object.geometry_hash());
  return object;
}

bool check_object_set_destination(const std::filesystem::path& dir, bool replace) {
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec)) return false;
  if (!std::filesystem::is_directory(dir, ec)) fail(dir.string(), "exists and is not a folder");
  if (std::filesystem::is_empty(dir, ec)) return false;
  if (!std::filesystem::exists(dir / "index.json", ec))
    fail(dir.string(),
         "is not empty and holds no object set (no index.json): refusing to write there");
  if (!replace)
    fail(dir.string(),
         "already holds an object set: refusing to replace it (--force replaces it whole, once "
         "the new set is complete)");
  return true;
}

namespace {

json index_entry(const ObjectModel& object) {
  return {{"name", object.name},
          {"category", object.category},
          {"split", object.split},
          {"instance_seed", object.instance_seed},
          {"geometry_hash", object.geometry_hash()},
          {"file", object.name + ".json"}};
}

void write_index(const json& entries, const std::filesystem::path& dir) {
  json j = {{"format_version", kFormatVersion}, {"objects", entries}};
  write_file_atomically(dir / "index.json", j.dump(2) + "\n");
}

}  // namespace

void write_object_set_index(const std::filesystem::path& dir,
                            const std::vector<std::string>& names) {
  json index = json::array();
  for (const auto& name : names) index.push_back(index_entry(read_object(dir / (name + ".json"))));
  write_index(index, dir);
}

void write_object_set(const std::vector<ObjectModel>& objects, const std::filesystem::path& dir,
                      bool replace) {
  const bool existing = check_object_set_destination(dir, replace);
  // The whole set is written beside `dir` and moved in at the end: `dir` is always one whole
  // set, the old or the new, and a failed run leaves nothing under its name.
  AtomicFolder folder(dir);
  json index = json::array();
  for (const auto& object : objects) {
    write_object(object, folder.temp_path());
    index.push_back(index_entry(object));
  }
  write_index(index, folder.temp_path());
  if (existing)
    folder.commit_replacing();
  else
    folder.commit();
}

namespace {

// The objects list of an index.json, its version checked.
json read_index(const std::filesystem::path& index_path) {
  json j = parse_json_file(index_path);
  const Reader r(j, index_path.string());
  if (const int version = r.get<int>("format_version"); version != kFormatVersion)
    fail(index_path.string(), "field 'format_version' is {}, this build reads {}", version,
         kFormatVersion);
  if (!r.at("objects").is_array()) fail(index_path.string(), "field 'objects' must be a list");
  return j;
}

// The index and an object file must describe the same object: a set mixing two runs, or an
// object file replaced or edited by hand, is refused. Indexes written before instance_seed and
// geometry_hash were listed are checked on the rest.
void check_index_entry(const json& index, std::size_t i, const std::filesystem::path& index_path,
                       const std::filesystem::path& object_file, const ObjectModel& object) {
  const Reader e = Reader(index, index_path.string()).element("objects", i);
  auto check = [&](const std::string& field, const std::string& listed, const std::string& held) {
    if (listed != held)
      fail(index_path.string(), "field 'objects[{}].{}' is '{}' but {} holds '{}'", i, field,
           listed, object_file.string(), held);
  };
  check("name", e.get<std::string>("name"), object.name);
  check("category", e.get<std::string>("category"), object.category);
  check("split", e.get<std::string>("split"), object.split);
  const json& entry = index["objects"][i];
  if (entry.contains("instance_seed"))
    check("instance_seed", std::to_string(e.get<std::uint64_t>("instance_seed")),
          std::to_string(object.instance_seed));
  if (entry.contains("geometry_hash"))
    check("geometry_hash", e.get<std::string>("geometry_hash"), object.geometry_hash());
}

// An object file read on its own: if it sits in a set, the set's index must list and agree
// with it.
ObjectModel read_listed_object(const std::filesystem::path& json_path) {
  ObjectModel object = read_object(json_path);
  const std::filesystem::path index_path = json_path.parent_path() / "index.json";
  std::error_code ec;
  if (!std::filesystem::exists(index_path, ec)) return object;
  const json index = read_index(index_path);
  const json& list = index["objects"];
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].is_object() && list[i].contains("file") &&
        list[i]["file"] == json_path.filename().string()) {
      check_index_entry(index, i, index_path, json_path, object);
      return object;
    }
  fail(index_path.string(), "does not list {}, which lies in its set", json_path.string());
}

}  // namespace

std::vector<ObjectModel> read_object_set(const std::filesystem::path& dir) {
  const std::filesystem::path index_path = dir / "index.json";
  const json index = read_index(index_path);
  const Reader r(index, index_path.string());
  std::vector<ObjectModel> objects;
  for (std::size_t i = 0; i < index["objects"].size(); ++i) {
    const std::filesystem::path file = dir / r.element("objects", i).get<std::string>("file");
    ObjectModel object = read_object(file);
    check_index_entry(index, i, index_path, file, object);
    objects.push_back(std::move(object));
  }
  return objects;
}

ObjectModel load_object(const std::string& spec, double scale) {
  const std::filesystem::path path(spec);
  std::error_code ec;
  if (path.extension() == ".json") return read_listed_object(path);
  if (std::filesystem::is_regular_file(path, ec)) {
    MeshImportOptions options;
    options.scale = scale;
    return import_mesh(path, options).object;
  }
  const std::filesystem::path json_path = path.string() + ".json";
  if (std::filesystem::is_regular_file(json_path, ec)) return read_listed_object(json_path);
  fail(spec, "no such object: not an object .json, a mesh file, or DIR/NAME of an object set");
}

}  // namespace graspflow::objects
