// The robot's observation of an object: depth from several cameras around it, back-projected
// into the object frame, fused, and downsampled to a fixed count (the paper's robot fuses 4
// views into a 1024-point cloud).
//
// Pipeline: views cameras on a circle about the vertical through the object's bounding-box
// centre (azimuths azimuth_offset_deg + i 360/views, all at elevation_deg, looking at the
// centre) render metric depth (render.h); every hit pixel is back-projected (optional seeded
// Gaussian depth noise of depth_noise_m); points are fused on a voxel_m grid (voxel centroid);
// normals come from PCA over normal_radius_m and face the camera that saw the voxel; farthest
// point sampling keeps `points` of them.
//
// Observation file (HDF5), read by the classifiers and the VAE:
//   /points          float64 (N,3)   object frame O, metres
//   /normals         float64 (N,3)   unit, outward (towards the camera that saw the point)
//   /view            int32   (N,)    index of the camera that saw the point
//   /camera_poses    float64 (V,4,4) X_OC row-major; C: x right, y down, z forward
//   /camera_intrinsics float64 (V,4) fx, fy, cx, cy in pixels (pixel centres at +0.5)
// root attributes: schema "graspflow.observation", schema_version 1, object, config (YAML of
// ObservationConfig), seed, width, height, fused_points (before downsampling), graspflow_version,
// project_revision, mujoco_version, hdf5_version.
// write_ply() writes the same points and normals as ASCII PLY for viewers.
#pragma once

#include <filesystem>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/h5.h"
#include "graspflow/objects/object.h"
#include "graspflow/render/render.h"

namespace graspflow::render {

inline constexpr h5::Schema kObservationSchema{"graspflow.observation", 1, "observation"};

struct ObservationConfig {
  int views = 4;
  double distance_m = 0.5;       // camera to the object's bounding-box centre
  double elevation_deg = -30.0;  // MuJoCo's convention: negative looks down from above
  double azimuth_offset_deg = 45.0;
  int width = 640;  // pixels
  int height = 480;
  double fovy_deg = 45.0;      // vertical field of view
  double depth_noise_m = 0.0;  // standard deviation of Gaussian noise on each depth pixel
  double voxel_m = 0.003;      // fusion grid
  double normal_radius_m = 0.01;
  int points = 1024;       // farthest-point sampled count
  std::uint64_t seed = 0;  // depth noise and the first farthest point

  template <class V>
  void visit(V& v) {
    v("views", views, in_range(1, 64));
    v("distance_m", distance_m, positive());
    v("elevation_deg", elevation_deg, in_range(-90, 90));
    v("azimuth_offset_deg", azimuth_offset_deg, in_range(-360, 360));
    v("width", width, in_range(1, 8192));
    v("height", height, in_range(1, 8192));
    v("fovy_deg", fovy_deg, {0.0, 180.0, true, true});
    v("depth_noise_m", depth_noise_m, non_negative());
    v("voxel_m", voxel_m, positive());
    v("normal_radius_m", normal_radius_m, positive());
    v("points", points, in_range(1, 1000000));
    v("seed", seed);
  }
};

struct Observation {
  std::vector<Vec3> points;   // O, m
  std::vector<Vec3> normals;  // unit
  std::vector<int> view;
  std::vector<CameraModel> cameras;
  std::size_t fused_points = 0;  // voxels before downsampling
};

// The cameras of an observation.
std::vector<CameraSpec> observation_cameras(const objects::ObjectModel& object,
                                            const ObservationConfig& config);

// Fused cloud of every view, before downsampling (voxel centroids, normals, views).
Observation fuse_depth_views(std::span<const DepthImage> views, const ObservationConfig& config);

// Renders and fuses. `renderer` must have been made for `object` with a buffer of at least
// width x height (one is made when null). Fails, naming the object, when the cameras see none
// of it or fewer points than asked for.
Observation observe(const objects::ObjectModel& object, const ObservationConfig& config,
                    OffscreenRenderer* renderer = nullptr);
// The same views fused but not downsampled (every voxel, e.g. for the antipodal sampler).
Observation observe_fused(const objects::ObjectModel& object, const ObservationConfig& config,
                          OffscreenRenderer* renderer = nullptr);

// Farthest-point sampling of `count` indices; the first one drawn from `rng_seed`.
std::vector<std::size_t> farthest_point_sample(std::span<const Vec3> points, std::size_t count,
                                               std::uint64_t rng_seed);

// PCA normals over a radius, oriented towards `viewpoints[view[i]]`.
std::vector<Vec3> estimate_normals(std::span<const Vec3> points, std::span<const int> view,
                                   std::span<const Vec3> viewpoints, double radius_m);

void write_observation(const std::filesystem::path& path, const Observation& observation,
                       const objects::ObjectModel& object, const ObservationConfig& config);
Observation read_observation(const std::filesystem::path& path);
void write_ply(const std::filesystem::path& path, const Observation& observation);

}  // namespace graspflow::render
