#include "graspflow/objects/grasp_io.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <numeric>
#include <optional>

#include "graspflow/core/error.h"

namespace graspflow::objects {

void write_grasp_poses(const h5::Location& loc, std::span<const Pose> X_OG,
                       const std::string& name) {
  std::vector<double> data;
  data.reserve(16 * X_OG.size());
  for (const Pose& X : X_OG) {
    const auto m = to_row_major(X);
    data.insert(data.end(), m.begin(), m.end());
  }
  h5::write<double>(loc, name, data, {X_OG.size(), 4, 4});
}

std::vector<Pose> read_grasp_poses(const h5::Location& loc, const std::string& name) {
  std::vector<hsize_t> shape;
  const std::vector<double> data = h5::read<double>(loc, name, &shape);
  if (shape.size() != 3 || shape[1] != 4 || shape[2] != 4)
    fail(loc.file, "dataset '{}' must have shape (N, 4, 4)", name);
  std::vector<Pose> poses;
  poses.reserve(shape[0]);
  for (std::size_t i = 0; i < shape[0]; ++i) {
    std::span<const double, 16> m(data.data() + 16 * i, 16);
    const std::string problem = rigid_transform_problem(m);
    if (!problem.empty()) fail(loc.file, "dataset '{}' row {}: {}", name, i, problem);
    poses.push_back(from_row_major(m));
  }
  return poses;
}

std::vector<Pose> read_grasp_poses(const std::filesystem::path& file) {
  const h5::File f = h5::File::open_read(file);
  const h5::Location root = f.root();
  if (h5::exists(root, "transforms")) return read_grasp_poses(root, "transforms");
  if (h5::exists(root, "grasps/transforms")) return read_grasp_poses(root, "grasps/transforms");
  fail(file.string(), "no grasp poses: expected a 'transforms' or 'grasps/transforms' dataset");
}

namespace {

// Objects with rows, in order of first appearance.
std::vector<std::string> objects_with_rows(const std::string& file,
                                           const std::vector<std::string>& names,
                                           std::span<const std::int32_t> object_index) {
  std::vector<char> seen(names.size(), 0);
  std::vector<std::string> present;
  for (const std::int32_t index : object_index) {
    if (index < 0 || static_cast<std::size_t>(index) >= names.size())
      fail(file, "dataset 'object_index' holds {}, but objects/name has {} entries", index,
           names.size());
    if (!seen[static_cast<std::size_t>(index)]++)
      present.push_back(names[static_cast<std::size_t>(index)]);
  }
  return present;
}

// A file's per-row object table: names, object_index and grasp_index, if it has them.
struct RowObjects {
  std::vector<std::string> names;
  std::vector<std::int32_t> object_index;
  std::vector<std::int64_t> grasp_index;
};

std::optional<RowObjects> read_row_objects(const h5::Location& root) {
  if (!h5::exists(root, "object_index") || !h5::exists(root, "objects/name")) return std::nullopt;
  RowObjects t;
  t.names = h5::read_strings(h5::group(root, "objects"), "name");
  t.object_index = h5::read<std::int32_t>(root, "object_index");
  if (h5::exists(root, "grasp_index")) {
    t.grasp_index = h5::read<std::int64_t>(root, "grasp_index");
  } else {
    t.grasp_index.resize(t.object_index.size());
    std::iota(t.grasp_index.begin(), t.grasp_index.end(), std::int64_t{0});
  }
  return t;
}

}  // namespace

ObjectRows select_object_rows(const std::string& file, const std::vector<std::string>& names,
                              std::span<const std::int32_t> object_index,
                              std::span<const std::int64_t> grasp_index,
                              const std::string& object) {
  const std::vector<std::string> present = objects_with_rows(file, names, object_index);
  ObjectRows out;
  out.object = object;
  if (object.empty()) {
    if (present.size() > 1)
      fail(file, "holds grasps of {} objects ({}): choose one with --object NAME", present.size(),
           fmt::join(present, ", "));
    if (!present.empty()) out.object = present[0];
  } else if (std::find(present.begin(), present.end(), object) == present.end()) {
    fail(file, "no grasps of object '{}' (objects/name with grasps: {})", object,
         present.empty() ? std::string("none") : fmt::format("{}", fmt::join(present, ", ")));
  }
  for (std::size_t i = 0; i < object_index.size(); ++i)
    if (names[static_cast<std::size_t>(object_index[i])] == out.object) out.rows.push_back(i);
  std::stable_sort(out.rows.begin(), out.rows.end(),
                   [&](std::size_t x, std::size_t y) { return grasp_index[x] < grasp_index[y]; });
  return out;
}

std::vector<Pose> read_object_poses(const std::filesystem::path& file, const std::string& object,
                                    bool* names_objects) {
  std::vector<Pose> poses = read_grasp_poses(file);
  const h5::File f = h5::File::open_read(file);
  const std::optional<RowObjects> table = read_row_objects(f.root());
  if (names_objects) *names_objects = table.has_value();
  if (!table) return poses;
  if (table->object_index.size() != poses.size() || table->grasp_index.size() != poses.size())
    fail(file.string(),
         "datasets 'object_index' and 'grasp_index' have {} and {} rows, transforms {}",
         table->object_index.size(), table->grasp_index.size(), poses.size());
  const ObjectRows selected = select_object_rows(file.string(), table->names, table->object_index,
                                                 table->grasp_index, object);
  std::vector<Pose> out;
  out.reserve(selected.rows.size());
  for (std::size_t i : selected.rows) out.push_back(poses[i]);
  return out;
}

std::vector<std::string> pose_file_objects(const std::filesystem::path& file) {
  const h5::File f = h5::File::open_read(file);
  const std::optional<RowObjects> table = read_row_objects(f.root());
  return table ? objects_with_rows(file.string(), table->names, table->object_index)
               : std::vector<std::string>{};
}

}  // namespace graspflow::objects
