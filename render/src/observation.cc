#include "graspflow/render/observation.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/provenance.h"
#include "graspflow/core/rng.h"
#include "graspflow/core/version.h"
#include "graspflow/objects/point_grid.h"
#include "graspflow/sim/world.h"

namespace graspflow::render {

std::vector<CameraSpec> observation_cameras(const objects::ObjectModel& object,
                                            const ObservationConfig& config) {
  validate_config(config);
  std::vector<CameraSpec> cameras;
  for (int i = 0; i < config.views; ++i) {
    CameraSpec c;
    c.lookat = object.bounds().center();
    c.distance_m = config.distance_m;
    c.azimuth_deg = config.azimuth_offset_deg + 360.0 * i / config.views;
    c.elevation_deg = config.elevation_deg;
    c.fovy_deg = config.fovy_deg;
    c.width = config.width;
    c.height = config.height;
    cameras.push_back(c);
  }
  return cameras;
}

std::vector<Vec3> estimate_normals(std::span<const Vec3> points, std::span<const int> view,
                                   std::span<const Vec3> viewpoints, double radius_m) {
  const objects::PointGrid grid(points, radius_m);
  std::vector<Vec3> normals(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::vector<std::size_t> near = grid.within(points[i], radius_m);
    Vec3 mean = Vec3::Zero();
    for (std::size_t j : near) mean += points[j];
    mean /= static_cast<double>(near.size());
    Mat3 C = Mat3::Zero();
    for (std::size_t j : near) C += (points[j] - mean) * (points[j] - mean).transpose();
    Vec3 n = Vec3::UnitZ();
    if (near.size() >= 3) {
      Eigen::SelfAdjointEigenSolver<Mat3> eig(C);
      n = eig.eigenvectors().col(0);  // smallest eigenvalue
    }
    const Vec3 to_camera = viewpoints[static_cast<std::size_t>(view[i])] - points[i];
    if (n.dot(to_camera) < 0) n = -n;
    normals[i] = n.normalized();
  }
  return normals;
}

std::vector<std::size_t> farthest_point_sample(std::span<const Vec3> points, std::size_t count,
                                               std::uint64_t rng_seed) {
  if (count > points.size())
    fail("farthest_point_sample", "asked for {} of {} points", count, points.size());
  std::vector<std::size_t> chosen;
  if (count == 0) return chosen;
  chosen.reserve(count);
  Rng rng(rng_seed, {0x46505301});
  std::size_t next = rng.below(points.size());
  std::vector<double> d2(points.size(), std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < count; ++k) {
    chosen.push_back(next);
    const Vec3 p = points[next];
    double best = -1;
    std::size_t best_i = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double d = (points[i] - p).squaredNorm();
      if (d < d2[i]) d2[i] = d;
      if (d2[i] > best) {
        best = d2[i];
        best_i = i;
      }
    }
    next = best_i;
  }
  return chosen;
}

Observation fuse_depth_views(std::span<const DepthImage> views, const ObservationConfig& config) {
  struct Voxel {
    Vec3 sum = Vec3::Zero();
    int count = 0;
    int view = 0;
  };
  std::vector<Voxel> voxels;
  std::unordered_map<std::uint64_t, std::size_t> index;
  const double inv = 1.0 / config.voxel_m;
  auto key = [&](const Vec3& p) {
    auto u = [&](double x) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x * inv)) & 0x1fffff);
    };
    return u(p.x()) | (u(p.y()) << 21) | (u(p.z()) << 42);
  };
  Observation out;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const DepthImage& image = views[v];
    const CameraModel& cam = image.camera;
    out.cameras.push_back(cam);
    Rng noise(config.seed, {0x4e4f4953, v});
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        double z = image.depth_m[std::size_t(y) * cam.width + x];
        if (z <= 0) continue;
        if (config.depth_noise_m > 0) z += config.depth_noise_m * noise.normal();
        if (z <= 0) continue;
        const Vec3 p = cam.back_project(x + 0.5, y + 0.5, z);
        auto [it, inserted] = index.try_emplace(key(p), voxels.size());
        if (inserted) voxels.push_back({Vec3::Zero(), 0, static_cast<int>(v)});
        Voxel& voxel = voxels[it->second];
        voxel.sum += p;
        ++voxel.count;
      }
  }
  out.points.reserve(voxels.size());
  for (const Voxel& voxel : voxels) {
    out.points.push_back(voxel.sum / voxel.count);
    out.view.push_back(voxel.view);
  }
  std::vector<Vec3> viewpoints;
  for (const CameraModel& cam : out.cameras) viewpoints.push_back(cam.X_OC.translation());
  out.normals = estimate_normals(out.points, out.view, viewpoints, config.normal_radius_m);
  out.fused_points = out.points.size();
  return out;
}

Observation observe_fused(const objects::ObjectModel& object, const ObservationConfig& config,
                          OffscreenRenderer* renderer) {
  validate_config(config);
  std::unique_ptr<OffscreenRenderer> own;
  if (!renderer) {
    RenderSceneOptions options;
    options.max_width = config.width;
    options.max_height = config.height;
    own = std::make_unique<OffscreenRenderer>(object, options);
    renderer = own.get();
  }
  std::vector<DepthImage> depth;
  for (const CameraSpec& spec : observation_cameras(object, config))
    depth.push_back(renderer->render_depth(spec));
  Observation fused = fuse_depth_views(depth, config);
  if (fused.points.empty())
    fail(fmt::format("object '{}'", object.name),
         "no visible points from the {} cameras (distance_m {}, fovy_deg {}): the object is "
         "outside their view",
         config.views, config.distance_m, config.fovy_deg);
  return fused;
}

Observation observe(const objects::ObjectModel& object, const ObservationConfig& config,
                    OffscreenRenderer* renderer) {
  const Observation fused = observe_fused(object, config, renderer);
  const std::size_t count = static_cast<std::size_t>(config.points);
  if (fused.points.size() < count)
    fail(fmt::format("object '{}'", object.name),
         "only {} fused points ({} m voxels) for the {} asked for: lower points or voxel_m",
         fused.points.size(), config.voxel_m, count);
  const std::vector<std::size_t> keep = farthest_point_sample(fused.points, count, config.seed);
  Observation out;
  out.cameras = fused.cameras;
  out.fused_points = fused.fused_points;
  for (std::size_t i : keep) {
    out.points.push_back(fused.points[i]);
    out.normals.push_back(fused.normals[i]);
    out.view.push_back(fused.view[i]);
  }
  return out;
}

namespace {
std::vector<double> flatten(std::span<const Vec3> v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& p : v) out.insert(out.end(), {p.x(), p.y(), p.z()});
  return out;
}
std::vector<Vec3> unflatten(const std::vector<double>& d) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i + 2 < d.size(); i += 3) out.emplace_back(d[i], d[i + 1], d[i + 2]);
  return out;
}
}  // namespace

void write_observation(const std::filesystem::path& path, const Observation& obs,
                       const objects::ObjectModel& object, const ObservationConfig& config) {
  AtomicOutput out(path);
  {
    h5::File file = h5::File::create(out.temp_path());
    const h5::Location root = file.root();
    const std::size_t n = obs.points.size(), v = obs.cameras.size();
    h5::write<double>(root, "points", flatten(obs.points), {n, 3});
    h5::write<double>(root, "normals", flatten(obs.normals), {n, 3});
    std::vector<std::int32_t> view(obs.view.begin(), obs.view.end());
    h5::write<std::int32_t>(root, "view", view, {n});
    std::vector<double> poses, intrinsics;
    for (const CameraModel& c : obs.cameras) {
      const auto m = to_row_major(c.X_OC);
      poses.insert(poses.end(), m.begin(), m.end());
      intrinsics.insert(intrinsics.end(), {c.fx, c.fy, c.cx, c.cy});
    }
    h5::write<double>(root, "camera_poses", poses, {v, 4, 4});
    h5::write<double>(root, "camera_intrinsics", intrinsics, {v, 4});
    h5::stamp_schema(root, kObservationSchema);
    h5::set_attr(root, "object", object.name);
    h5::set_attr(root, "config", config_to_yaml(config));
    h5::set_attr(root, "seed", static_cast<std::int64_t>(config.seed));
    h5::set_attr(root, "width", static_cast<std::int64_t>(config.width));
    h5::set_attr(root, "height", static_cast<std::int64_t>(config.height));
    h5::set_attr(root, "fused_points", static_cast<std::int64_t>(obs.fused_points));
    write_version_attributes(root);
    file.close();
  }
  out.commit();
}

Observation read_observation(const std::filesystem::path& path) {
  const h5::File file = h5::File::open_read(path);
  const h5::Location root = file.root();
  h5::require_schema(root, kObservationSchema);
  Observation obs;
  std::vector<hsize_t> shape;
  obs.points = unflatten(h5::read<double>(root, "points", &shape));
  if (shape.size() != 2 || shape[1] != 3) fail(path.string(), "'points' must be (N, 3)");
  obs.normals = unflatten(h5::read<double>(root, "normals", &shape));
  if (obs.normals.size() != obs.points.size())
    fail(path.string(), "'normals' and 'points' differ in length");
  const auto view = h5::read<std::int32_t>(root, "view");
  obs.view.assign(view.begin(), view.end());
  const auto poses = h5::read<double>(root, "camera_poses");
  const auto intr = h5::read<double>(root, "camera_intrinsics");
  for (std::size_t i = 0; 16 * i + 15 < poses.size() && 4 * i + 3 < intr.size(); ++i) {
    CameraModel c;
    c.X_OC = from_row_major(std::span<const double, 16>(poses.data() + 16 * i, 16));
    c.fx = intr[4 * i];
    c.fy = intr[4 * i + 1];
    c.cx = intr[4 * i + 2];
    c.cy = intr[4 * i + 3];
    obs.cameras.push_back(c);
  }
  obs.fused_points = static_cast<std::size_t>(h5::attr_int(root, "fused_points"));
  return obs;
}

void write_ply(const std::filesystem::path& path, const Observation& obs) {
  std::string text = fmt::format(
      "ply\nformat ascii 1.0\ncomment graspflow observation, object frame, metres\n"
      "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nend_header\n",
      obs.points.size());
  for (std::size_t i = 0; i < obs.points.size(); ++i) {
    const Vec3& p = obs.points[i];
    const Vec3& n = obs.normals[i];
    text += fmt::format("{:.6f} {:.6f} {:.6f} {:.5f} {:.5f} {:.5f}\n", p.x(), p.y(), p.z(), n.x(),
                        n.y(), n.z());
  }
  write_file_atomically(path, text);
}

}  // namespace graspflow::render
