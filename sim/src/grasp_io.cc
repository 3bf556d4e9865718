#include "graspflow/sim/grasp_io.h"

#include "graspflow/core/error.h"

namespace graspflow::sim {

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

}  // namespace graspflow::sim
