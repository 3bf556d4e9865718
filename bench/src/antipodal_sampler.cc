#include "graspflow/bench/antipodal_sampler.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/point_grid.h"
#include "graspflow/sim/candidates.h"
#include "graspflow/sim/grasp_checks.h"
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

void check_antipodal_config(const AntipodalConfig& config, const std::string& prefix) {
  ConfigValidator validator(prefix);
  const_cast<AntipodalConfig&>(config).visit(validator);
  if (!(config.aperture_m() > 0))
    fail(prefix + "outer_diameter_m",
         "{} m leaves no aperture between two fingers of {}finger_width_m {} m",
         config.outer_diameter_m, prefix, config.finger_width_m);
  if (config.init_bite_m > config.hand_depth_m)
    fail(prefix + "init_bite_m", "{} m is deeper than {}hand_depth_m {} m", config.init_bite_m,
         prefix, config.hand_depth_m);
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

namespace {

// Step 1's local frame at a sample.
struct LocalFrame {
  Vec3 normal, axis, binormal;
};

// A cloud point near the sample, by its coordinates along the local normal and binormal.
struct SlabPoint {
  double dn, db;
  std::size_t index;
};

// Step 2's hand: approach and closing axes after rotating the local frame by an angle about the
// curvature axis (cos ca, sin sa).
struct HandOrientation {
  double ca, sa;
  Vec3 approach, closing;
};

// Step 3's kept placement: the fingertips `bite` past the sample, the hand offset by c0 along
// the closing axis.
struct Placement {
  double bite, c0;
};

// 1. The local frame from M = sum n n^T over the cloud's normals within curvature_radius_m of p.
LocalFrame local_frame(const objects::PointGrid& grid, const std::vector<Vec3>& N, const Vec3& p,
                       double curvature_radius_m) {
  const std::vector<std::size_t> near = grid.within(p, curvature_radius_m);
  Mat3 M = Mat3::Zero();
  Vec3 mean_normal = Vec3::Zero();
  for (std::size_t j : near) {
    M += N[j] * N[j].transpose();
    mean_normal += N[j];
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(M);
  LocalFrame f;
  f.normal = eig.eigenvectors().col(2);
  if (f.normal.dot(mean_normal) < 0) f.normal = -f.normal;
  f.axis = eig.eigenvectors().col(0);
  f.axis = (f.axis - f.axis.dot(f.normal) * f.normal).normalized();
  f.binormal = f.axis.cross(f.normal);
  return f;
}

// The points the hand can reach, relative to the sample p. The hand's height axis is the
// curvature axis for every orientation, so the slab the fingers sweep (|d . axis| <=
// hand_height / 2) is found once; in it a point is kept by its coordinates along the normal and
// binormal.
std::vector<SlabPoint> hand_slab(const std::vector<Vec3>& P, const Vec3& p, const LocalFrame& f,
                                 const AntipodalConfig& cfg) {
  const double crop = std::hypot(cfg.outer_diameter_m, cfg.hand_depth_m);
  const double half_height = 0.5 * cfg.hand_height_m;
  std::vector<SlabPoint> slab;
  // A scan of the whole cloud: the crop spans most of a hand-sized object, where the fine grid
  // (curvature_radius_m cells) would visit thousands of empty cells.
  for (std::size_t j = 0; j < P.size(); ++j) {
    const Vec3 d = P[j] - p;
    if (std::abs(d.dot(f.axis)) > half_height || d.squaredNorm() > crop * crop) continue;
    slab.push_back({d.dot(f.normal), d.dot(f.binormal), j});
  }
  return slab;
}

// 2. Hand orientation o of cfg.orientations, rotated about the axis by an angle in [-90, 90) deg.
HandOrientation orientation(const LocalFrame& f, int o, const AntipodalConfig& cfg) {
  const double angle = std::numbers::pi * (-0.5 + static_cast<double>(o) / cfg.orientations);
  const double ca = std::cos(angle), sa = std::sin(angle);
  // Rotating by `angle` about the axis: R n = ca n + sa b, R b = ca b - sa n.
  return {ca, sa, -(ca * f.normal + sa * f.binormal), ca * f.binormal - sa * f.normal};
}

// The slab's points that some placement's hand in orientation h can touch: not beyond the
// deepest fingertips, not beyond the outer face of a finger at the widest offset.
void hand_band(const std::vector<SlabPoint>& slab, const HandOrientation& h,
               const AntipodalConfig& cfg, std::vector<HandPoint>& band) {
  band.clear();
  const double reach_c = 0.5 * (cfg.outer_diameter_m + cfg.aperture_m());
  for (const SlabPoint& q : slab) {
    const double a = -(h.ca * q.dn + h.sa * q.db), c = h.ca * q.db - h.sa * q.dn;
    if (a <= cfg.hand_depth_m && std::abs(c) <= reach_c) band.push_back({a, c, q.index});
  }
}

double placement_offset(int k, const AntipodalConfig& cfg) {
  const double aperture = cfg.aperture_m();
  return -0.5 * aperture + aperture * (k + 0.5) / cfg.finger_placements;
}

// 3. Finger placements and depth: the free placement reaching deepest, then the most central;
// none if no placement is free. With the fingertips at a = bite, a point between the fingers'
// inner faces collides (behind the palm) once bite > a + hand_depth, a point in a finger's slab
// once bite >= a; so the deepest free bite follows from two minima.
std::optional<Placement> best_placement(const std::vector<HandPoint>& band,
                                        const AntipodalConfig& cfg) {
  const double aperture = cfg.aperture_m();
  std::vector<double> bites(static_cast<std::size_t>(cfg.finger_placements), 0.0);
  std::vector<int> free;
  for (int k = 0; k < cfg.finger_placements; ++k) {
    const double c0 = placement_offset(k, cfg);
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
  if (free.empty()) return std::nullopt;
  double middle = 0;
  for (int k : free) middle += k;
  middle /= static_cast<double>(free.size());
  int best = -1;
  double best_bite = 0;
  for (int k : free) {
    const double bite = bites[static_cast<std::size_t>(k)];
    if (best < 0 || bite > best_bite + 1e-12 ||
        (std::abs(bite - best_bite) <= 1e-12 && std::abs(k - middle) < std::abs(best - middle))) {
      best = k;
      best_bite = bite;
    }
  }
  return Placement{best_bite, placement_offset(best, cfg)};
}

// 4. The antipodal test on the points between the fingers: the larger of the two sides' mean
// contact-normal angle (rad), or none if a side has fewer than min_contact_points contacts.
std::optional<double> antipodal_angle(const std::vector<HandPoint>& band,
                                      const std::vector<Vec3>& N, const HandOrientation& h,
                                      const Placement& at, const AntipodalConfig& cfg) {
  const double aperture = cfg.aperture_m();
  const double cos_cone = std::cos(cfg.friction_cone_deg * std::numbers::pi / 180);
  const double base = at.bite - cfg.hand_depth_m;
  double cmin = 1e9, cmax = -1e9;
  std::vector<const HandPoint*> inside;
  for (const HandPoint& q : band)
    if (q.a >= base && q.a <= at.bite && std::abs(q.c - at.c0) < 0.5 * aperture) {
      inside.push_back(&q);
      cmin = std::min(cmin, q.c);
      cmax = std::max(cmax, q.c);
    }
  if (inside.size() < 2 * static_cast<std::size_t>(cfg.min_contact_points)) return std::nullopt;
  int left = 0, right = 0;
  double left_angle = 0, right_angle = 0;
  for (const HandPoint* q : inside) {
    const double nc = N[q->index].dot(h.closing);
    if (q->c <= cmin + cfg.extremal_threshold_m && -nc >= cos_cone) {
      ++left;
      left_angle += std::acos(std::min(1.0, -nc));
    }
    if (q->c >= cmax - cfg.extremal_threshold_m && nc >= cos_cone) {
      ++right;
      right_angle += std::acos(std::min(1.0, nc));
    }
  }
  if (left < cfg.min_contact_points || right < cfg.min_contact_points) return std::nullopt;
  return std::max(left_angle / left, right_angle / right);
}

// The grasp frame of the hand at sample p: fingertips at kFingertipZ, centred between the
// fingers.
Pose grasp_pose(const Vec3& p, const HandOrientation& h, const Placement& at) {
  Pose X_OG = Pose::Identity();
  X_OG.linear().col(0) = h.closing;
  X_OG.linear().col(1) = h.approach.cross(h.closing);
  X_OG.linear().col(2) = h.approach;
  X_OG.translation() = p + h.approach * (at.bite - grasp_frame::kFingertipZ) + h.closing * at.c0;
  return X_OG;
}

}  // namespace

std::vector<SampledGrasp> AntipodalSampler::grasps_at(std::uint64_t seed, std::uint64_t sample,
                                                      SamplerStats* stats) const {
  const AntipodalConfig& cfg = config_;
  Rng rng(seed, {kSampleStream, sample});
  const Vec3 p = cloud_.points[rng.below(cloud_.points.size())];
  const LocalFrame frame = local_frame(impl_->grid, cloud_.normals, p, cfg.curvature_radius_m);
  const std::vector<SlabPoint> slab = hand_slab(cloud_.points, p, frame, cfg);

  std::vector<SampledGrasp> out;
  std::vector<HandPoint> band;
  band.reserve(slab.size());
  for (int o = 0; o < cfg.orientations; ++o) {
    const HandOrientation hand = orientation(frame, o, cfg);
    hand_band(slab, hand, cfg, band);
    const std::optional<Placement> at = best_placement(band, cfg);
    if (!at) continue;
    if (stats) ++stats->hands_free;
    const std::optional<double> worst = antipodal_angle(band, cloud_.normals, hand, *at, cfg);
    if (!worst) continue;
    if (stats) ++stats->antipodal;
    // 5. Collision rejection.
    const Pose X_OG = grasp_pose(p, hand, *at);
    if (cfg.reject_collisions && impl_->checker.check(X_OG) != sim::GeometricVerdict::kClear) {
      if (stats) ++stats->collision_rejected;
      continue;
    }
    const double cone = cfg.friction_cone_deg * std::numbers::pi / 180;
    out.push_back({X_OG, std::clamp(1.0 - *worst / cone, 0.0, 1.0), sample});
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
