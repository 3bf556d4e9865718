// Antipodal heuristic grasp sampler in the manner of GPD (ten Pas et al., "Grasp Pose
// Detection in Point Clouds", 2017), for the Panda hand; the paper refines its grasps.
//
// Input: an oriented point cloud of the object in its frame O (outward normals), either
// sampled from the mesh surface (mesh_cloud()) or observed (observation.h, fused views).
// For sample k (a cloud point drawn by Rng(seed, {k})):
//   1. Local frame from M = sum n n^T over the points within curvature_radius_m: the largest
//      eigenvector is the surface normal n, the smallest the curvature axis (the direction the
//      surface curves least, e.g. a cylinder's axis), binormal b = axis x n.
//   2. `orientations` hands rotated about the curvature axis by angles in [-90, 90) deg:
//      approach = -n', closing = b' (n', b' the rotated normal and binormal).
//   3. Finger placement search in the hand's plane (points within hand_height_m/2 of it):
//      `finger_placements` offsets of the hand along the closing axis keep the sample between
//      the fingers; a placement is rejected if any point lies inside a finger (finger_width_m
//      thick boxes, inner faces aperture = outer_diameter_m - 2 finger_width_m apart, spanning
//      hand_depth_m from the fingertips back) or behind the palm (between the fingers' outer
//      faces, further back than the finger base). The hand starts with the fingertips
//      init_bite_m past the sample and is pushed forward in deepen_step_m steps while free, up
//      to hand_depth_m. The free placement reaching deepest (then the most central) is kept.
//   4. Antipodal test: among the points between the fingers, those within
//      extremal_threshold_m of the outermost on each side whose normals lie within
//      friction_cone_deg of the closing direction (facing that finger); at least
//      min_contact_points on each side.
//   5. Collision rejection with GraspChecker (the simulated hand, open, must not touch the
//      object; the closing region must not be empty).
// Output: X_OG in the grasp frame (objects/grasp_frame.h), the heuristic fingertips at
// kFingertipZ, x the closing axis, z the approach axis; and a score in [0, 1]:
// 1 - (the larger of the two sides' mean contact-normal angle) / friction_cone_deg.
//
// Grasps come out in order of sample index, then orientation; samples are processed in fixed
// batches in parallel (TBB), so the result depends on the seed only, never on the threads.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/pose.h"
#include "graspflow/objects/object.h"

namespace graspflow::bench {

// Defaults: GPD's algorithm parameters with GraspFlow's Panda hand settings (REFERENCE.md
// section 6); configs/sampler.yaml holds the same values.
struct AntipodalConfig {
  int cloud_points = 8000;  // mesh_cloud() surface samples
  double curvature_radius_m = 0.01;
  int orientations = 8;
  int finger_placements = 10;
  double finger_width_m = 0.025;
  double outer_diameter_m = 0.13;
  double hand_depth_m = 0.045;
  double hand_height_m = 0.02;
  double init_bite_m = 0.01;
  double deepen_step_m = 0.005;
  double friction_cone_deg = 20.0;
  double extremal_threshold_m = 0.003;
  int min_contact_points = 6;
  bool reject_collisions = true;
  int batch_samples = 256;   // samples per parallel batch (does not change the result)
  int max_samples = 200000;  // give up after this many samples

  template <class V>
  void visit(V& v) {
    v("cloud_points", cloud_points, in_range(10, 10000000));
    v("curvature_radius_m", curvature_radius_m, positive());
    v("orientations", orientations, in_range(1, 3600));
    v("finger_placements", finger_placements, in_range(1, 1000));
    v("finger_width_m", finger_width_m, positive());
    v("outer_diameter_m", outer_diameter_m, positive());
    v("hand_depth_m", hand_depth_m, positive());
    v("hand_height_m", hand_height_m, positive());
    v("init_bite_m", init_bite_m, positive());
    v("deepen_step_m", deepen_step_m, positive());
    v("friction_cone_deg", friction_cone_deg, {0.0, 90.0, true, true});
    v("extremal_threshold_m", extremal_threshold_m, positive());
    v("min_contact_points", min_contact_points, in_range(1, 100000));
    v("reject_collisions", reject_collisions);
    v("batch_samples", batch_samples, in_range(1, 1000000));
    v("max_samples", max_samples, in_range(1, 1000000000));
  }
  double aperture_m() const { return outer_diameter_m - 2 * finger_width_m; }
};

// Fails (naming the field) on parameters that describe no hand. `prefix` is the section the
// config sits in ("antipodal." in the benchmark's config), so the field is named as the user wrote
// it.
void check_antipodal_config(const AntipodalConfig& config, const std::string& prefix = "");

struct OrientedCloud {
  std::vector<Vec3> points;   // O, m
  std::vector<Vec3> normals;  // unit, outward
};

// Area-weighted samples of the object's outer surface with their exact normals.
OrientedCloud mesh_cloud(const objects::ObjectModel& object, int count, std::uint64_t seed);

struct SampledGrasp {
  Pose X_OG;
  double score = 0;
  std::uint64_t sample = 0;  // index of the sample that produced it
};

struct SamplerStats {
  std::uint64_t samples = 0, hands_free = 0, antipodal = 0, collision_rejected = 0;
  double wall_s = 0;
};

class AntipodalSampler {
 public:
  AntipodalSampler(const objects::ObjectModel& object, OrientedCloud cloud,
                   const AntipodalConfig& config);
  ~AntipodalSampler();
  AntipodalSampler(const AntipodalSampler&) = delete;
  AntipodalSampler& operator=(const AntipodalSampler&) = delete;

  // The first `count` grasps of the seed's sequence (fewer only if max_samples runs out).
  // `progress` is called with the number of grasps so far after each batch.
  std::vector<SampledGrasp> sample(std::size_t count, std::uint64_t seed,
                                   SamplerStats* stats = nullptr,
                                   const std::function<void(std::size_t)>& progress = {}) const;
  // The grasps of one sample (thread-safe).
  std::vector<SampledGrasp> grasps_at(std::uint64_t seed, std::uint64_t sample,
                                      SamplerStats* stats) const;

  const OrientedCloud& cloud() const { return cloud_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  OrientedCloud cloud_;
  AntipodalConfig config_;
};

}  // namespace graspflow::bench
