#include "graspflow/bench/antipodal_sampler.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/point_grid.h"
#include "graspflow/sim/world.h"

namespace graspflow::bench {
namespace {

constexpr std::uint64_t kSampleStream = 0x47504453;  // "GPDS"
constexpr std::uint64_t kCloudStream = 0x434c4f55;   // "CLOU"

// A cloud point in the hand frame centred at the sample: a along approach, c along closing.
struct HandPoint {
  double a, c;
  std::size_t index;
};

}  // namespace

void check_antipodal_config(const AntipodalConfig& config) {
  validate_config(config);
  if (!(config.aperture_m() > 0))
    fail("outer_diameter_m", "{} leaves no aperture between fingers {} m wide",
         config.outer_diameter_m, config.finger_width_m);
  if (config.init_bite_m > config.hand_depth_m)
    fail("init_bite_m", "{} is deeper than hand_depth_m {}", config.init_bite_m,
         config.hand_depth_m);
}

OrientedCloud mesh_cloud(const objects::ObjectModel& object, int count, std::uint64_t seed) {
  if (count <= 0) fail("mesh_cloud", "count must be positive (got {})", count);
  const sim::SurfaceSampler surface(object);
  Rng rng(seed, {kCloudStream});
  OrientedCloud cloud;
  cloud.points.resize(static_cast<std::size_t>(count));
  cloud.normals.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) surface.sample(rng, cloud.points[i], cloud.normals[i]);
  return cloud;
}

struct AntipodalSampler::Impl {
  Impl(const objects::ObjectModel& object, const OrientedCloud& cloud, double cell)
      : world(object, sim::WorldConfig{}), checker(world), grid(cloud.points, cell) {}
  sim::World world;
  sim::GraspChecker checker;
  objects::PointGrid grid;
};

AntipodalSampler::AntipodalSampler(const objects::ObjectModel& object, OrientedCloud cloud,
                                   const AntipodalConfig& config)
    : cloud_(std::move(cloud)), config_(config) {
  check_antipodal_config(config_);
  if (cloud_.points.empty()) fail("AntipodalSampler", "object '{}': empty cloud", object.name);
  if (cloud_.normals.size() != cloud_.points.size())
    fail("AntipodalSampler", "cloud has {} points but {} normals", cloud_.points.size(),
         cloud_.normals.size());
  impl_ = std::make_unique<Impl>(object, cloud_, config_.curvature_radius_m);
}

AntipodalSampler::~AntipodalSampler() = default;

std::vector<SampledGrasp> AntipodalSampler::grasps_at(std::uint64_t seed, std::uint64_t sample,
                                                      SamplerStats* stats) const {
  const AntipodalConfig& cfg = config_;
  const auto& P = cloud_.points;
  const auto& N = cloud_.normals;
  Rng rng(seed, {kSampleStream, sample});
  const std::size_t i = rng.below(P.size());
  const Vec3 p = P[i];

  // 1. Local frame.
  const std::vector<std::size_t> near = impl_->grid.within(p, cfg.curvature_radius_m);
  Mat3 M = Mat3::Zero();
  Vec3 mean_normal = Vec3::Zero();
  for (std::size_t j : near) {
    M += N[j] * N[j].transpose();
    mean_normal += N[j];
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(M);
  Vec3 normal = eig.eigenvectors().col(2);
  if (normal.dot(mean_normal) < 0) normal = -normal;
  Vec3 axis = eig.eigenvectors().col(0);
  axis = (axis - axis.dot(normal) * normal).normalized();
  const Vec3 binormal = axis.cross(normal);

  // Points the hand can reach, relative to the sample. The hand's height axis is the curvature
  // axis for every orientation, so the slab the fingers sweep (|d . axis| <= hand_height / 2)
  // is found once; in it a point is kept by its coordinates along the normal and binormal.
  const double crop = std::hypot(cfg.outer_diameter_m, cfg.hand_depth_m);
  const double half_height = 0.5 * cfg.hand_height_m;
  const double aperture = cfg.aperture_m();
  const double cos_cone = std::cos(cfg.friction_cone_deg * std::numbers::pi / 180);
  struct SlabPoint {
    double dn, db;
    std::size_t index;
  };
  std::vector<SlabPoint> slab;
  // A scan of the whole cloud: the crop spans most of a hand-sized object, where the fine grid
  // (curvature_radius_m cells) would visit thousands of empty cells.
  for (std::size_t j = 0; j < P.size(); ++j) {
    const Vec3 d = P[j] - p;
    if (std::abs(d.dot(axis)) > half_height || d.squaredNorm() > crop * crop) continue;
    slab.push_back({d.dot(normal), d.dot(binormal), j});
  }

  std::vector<SampledGrasp> out;
  std::vector<HandPoint> band;
  band.reserve(slab.size());
  std::vector<double> bites(static_cast<std::size_t>(cfg.finger_placements), 0.0);
  std::vector<int> free;
  for (int o = 0; o < cfg.orientations; ++o) {
    const double angle = std::numbers::pi * (-0.5 + static_cast<double>(o) / cfg.orientations);
    const double ca = std::cos(angle), sa = std::sin(angle);
    // Rotating by `angle` about the axis: R n = ca n + sa b, R b = ca b - sa n.
    const Vec3 approach = -(ca * normal + sa * binormal);
    const Vec3 closing = ca * binormal - sa * normal;
    // Only points that some placement's hand can touch: not beyond the deepest fingertips,
    // not beyond the outer face of a finger at the widest offset.
    band.clear();
    const double reach_c = 0.5 * (cfg.outer_diameter_m + aperture);
    for (const SlabPoint& q : slab) {
      const double a = -(ca * q.dn + sa * q.db), c = ca * q.db - sa * q.dn;
      if (a <= cfg.hand_depth_m && std::abs(c) <= reach_c) band.push_back({a, c, q.index});
    }
    // 3. Finger placements and depth. With the fingertips at a = bite, a point between the
    // fingers' inner faces collides (behind the palm) once bite > a + hand_depth, a point in a
    // finger's slab once bite >= a; so the deepest free bite follows from two minima.
    free.clear();
    for (int k = 0; k < cfg.finger_placements; ++k) {
      const double c0 = -0.5 * aperture + aperture * (k + 0.5) / cfg.finger_placements;
      double min_finger_a = 1e9, min_inner_a = 1e9;
      for (const HandPoint& q : band) {
        const double dc = std::abs(q.c - c0);
        if (dc < 0.5 * aperture)
          min_inner_a = std::min(min_inner_a, q.a);
        else if (dc <= 0.5 * aperture + cfg.finger_width_m)
          min_finger_a = std::min(min_finger_a, q.a);
      }
      auto free_at = [&](double bite) {
        return bite < min_finger_a && bite <= min_inner_a + cfg.hand_depth_m;
      };
      double bite = cfg.init_bite_m;
      if (!free_at(bite)) continue;
      while (bite + cfg.deepen_step_m <= cfg.hand_depth_m + 1e-12 &&
             free_at(bite + cfg.deepen_step_m))
        bite += cfg.deepen_step_m;
      free.push_back(k);
      bites[static_cast<std::size_t>(k)] = bite;
    }
    if (free.empty()) continue;
    double middle = 0;
    for (int k : free) middle += k;
    middle /= static_cast<double>(free.size());
    int best = -1;
    double best_bite = 0, best_c0 = 0;
    for (int k : free) {
      const double bite = bites[static_cast<std::size_t>(k)];
      if (best < 0 || bite > best_bite + 1e-12 ||
          (std::abs(bite - best_bite) <= 1e-12 && std::abs(k - middle) < std::abs(best - middle))) {
        best = k;
        best_bite = bite;
      }
    }
    best_c0 = -0.5 * aperture + aperture * (best + 0.5) / cfg.finger_placements;
    if (stats) ++stats->hands_free;

    // 4. Antipodal test on the points between the fingers.
    const double base = best_bite - cfg.hand_depth_m;
    double cmin = 1e9, cmax = -1e9;
    std::vector<const HandPoint*> inside;
    for (const HandPoint& q : band)
      if (q.a >= base && q.a <= best_bite && std::abs(q.c - best_c0) < 0.5 * aperture) {
        inside.push_back(&q);
        cmin = std::min(cmin, q.c);
        cmax = std::max(cmax, q.c);
      }
    if (inside.size() < 2 * static_cast<std::size_t>(cfg.min_contact_points)) continue;
    int left = 0, right = 0;
    double left_angle = 0, right_angle = 0;
    for (const HandPoint* q : inside) {
      const double nc = N[q->index].dot(closing);
      if (q->c <= cmin + cfg.extremal_threshold_m && -nc >= cos_cone) {
        ++left;
        left_angle += std::acos(std::min(1.0, -nc));
      }
      if (q->c >= cmax - cfg.extremal_threshold_m && nc >= cos_cone) {
        ++right;
        right_angle += std::acos(std::min(1.0, nc));
      }
    }
    if (left < cfg.min_contact_points || right < cfg.min_contact_points) continue;
    if (stats) ++stats->antipodal;

    // 5. The grasp frame: fingertips at kFingertipZ, centred between the fingers.
    Pose X_OG = Pose::Identity();
    X_OG.linear().col(0) = closing;
    X_OG.linear().col(1) = approach.cross(closing);
    X_OG.linear().col(2) = approach;
    X_OG.translation() = p + approach * (best_bite - grasp_frame::kFingertipZ) + closing * best_c0;
    if (cfg.reject_collisions && impl_->checker.check(X_OG) != sim::GeometricVerdict::kClear) {
      if (stats) ++stats->collision_rejected;
      continue;
    }
    const double worst = std::max(left_angle / left, right_angle / right);
    const double cone = cfg.friction_cone_deg * std::numbers::pi / 180;
    out.push_back({X_OG, std::clamp(1.0 - worst / cone, 0.0, 1.0), sample});
  }
  return out;
}

std::vector<SampledGrasp> AntipodalSampler::sample(
    std::size_t count, std::uint64_t seed, SamplerStats* stats,
    const std::function<void(std::size_t)>& progress) const {
  const auto start = std::chrono::steady_clock::now();
  std::vector<SampledGrasp> out;
  SamplerStats total;
  const std::uint64_t batch = static_cast<std::uint64_t>(config_.batch_samples);
  const std::uint64_t limit = static_cast<std::uint64_t>(config_.max_samples);
  std::uint64_t next = 0;
  while (out.size() < count && next < limit) {
    const std::uint64_t n = std::min(batch, limit - next);
    std::vector<std::vector<SampledGrasp>> results(n);
    std::vector<SamplerStats> batch_stats(n);
    tbb::parallel_for(std::uint64_t{0}, n, [&](std::uint64_t k) {
      results[k] = grasps_at(seed, next + k, &batch_stats[k]);
    });
    for (std::uint64_t k = 0; k < n; ++k) {
      for (const SampledGrasp& g : results[k])
        if (out.size() < count) out.push_back(g);
      total.hands_free += batch_stats[k].hands_free;
      total.antipodal += batch_stats[k].antipodal;
      total.collision_rejected += batch_stats[k].collision_rejected;
    }
    next += n;
    total.samples = next;
    if (progress) progress(out.size());
  }
  total.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = total;
  return out;
}

}  // namespace graspflow::bench
