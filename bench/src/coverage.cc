#include "graspflow/bench/coverage.h"

#include <algorithm>
#include <vector>

#include "graspflow/objects/grasp_frame.h"

namespace graspflow::bench {
namespace {

Vec3 tcp_O(const Pose& X_OG) { return X_OG * Vec3(0, 0, grasp_frame::kTcpZ); }

// Pad centres first: the translation test is cheap and rejects most pairs.
std::vector<Vec3> tcps(std::span<const Pose> X) {
  std::vector<Vec3> p;
  p.reserve(X.size());
  for (const Pose& x : X) p.push_back(tcp_O(x));
  return p;
}

bool same(const Pose& X_a, const Vec3& p_a, const Pose& X_b, const Vec3& p_b, double radius_m,
          double angle_rad) {
  return (p_a - p_b).squaredNorm() <= radius_m * radius_m && grasp_angle_rad(X_a, X_b) <= angle_rad;
}

}  // namespace

double grasp_angle_rad(const Pose& X_a, const Pose& X_b) {
  const Mat3 R_ab = X_a.linear().transpose() * X_b.linear();
  // R_ab Rz(pi): x and y columns negated.
  Mat3 R_flip = R_ab;
  R_flip.col(0) *= -1;
  R_flip.col(1) *= -1;
  return std::min(so3_log(R_ab).norm(), so3_log(R_flip).norm());
}

bool within(const Pose& X_a, const Pose& X_b, double radius_m, double angle_rad) {
  return same(X_a, tcp_O(X_a), X_b, tcp_O(X_b), radius_m, angle_rad);
}

std::optional<double> coverage(std::span<const Pose> reference, std::span<const Pose> successful,
                               double radius_m, double angle_rad) {
  if (reference.empty()) return std::nullopt;
  const std::vector<Vec3> p_ref = tcps(reference), p_ok = tcps(successful);
  std::size_t covered = 0;
  for (std::size_t i = 0; i < reference.size(); ++i)
    for (std::size_t j = 0; j < successful.size(); ++j)
      if (same(reference[i], p_ref[i], successful[j], p_ok[j], radius_m, angle_rad)) {
        ++covered;
        break;
      }
  return static_cast<double>(covered) / static_cast<double>(reference.size());
}

std::int64_t distinct_count(std::span<const Pose> successful, double radius_m, double angle_rad) {
  const std::vector<Vec3> p = tcps(successful);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < successful.size(); ++i) {
    const bool seen = std::any_of(kept.begin(), kept.end(), [&](std::size_t k) {
      return same(successful[i], p[i], successful[k], p[k], radius_m, angle_rad);
    });
    if (!seen) kept.push_back(i);
  }
  return static_cast<std::int64_t>(kept.size());
}

}  // namespace graspflow::bench
