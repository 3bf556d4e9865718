#include "graspflow/core/pose.h"

#include <fmt/format.h>

#include <cmath>

namespace graspflow {

Mat3 skew(const Vec3& w) {
  Mat3 S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

Mat3 so3_exp(const Vec3& w) {
  const double theta = w.norm();
  const Mat3 W = skew(w);
  if (theta < 1e-8) return Mat3::Identity() + W + 0.5 * W * W;  // Taylor: exact to O(theta^3)
  return Mat3::Identity() + (std::sin(theta) / theta) * W +
         ((1.0 - std::cos(theta)) / (theta * theta)) * W * W;
}

Vec3 so3_log(const Mat3& R) {
  // Eigen's AngleAxis handles the angle-near-pi case through the symmetric part.
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

double orthonormality_error(const Mat3& R) {
  const double ortho = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  return std::max(ortho, std::abs(R.determinant() - 1.0));
}

std::array<double, 16> to_row_major(const Pose& X) {
  std::array<double, 16> m{};
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[static_cast<std::size_t>(4 * r + c)] = M(r, c);
  return m;
}

Pose from_row_major(std::span<const double, 16> m) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = m[static_cast<std::size_t>(4 * r + c)];
  Pose X;
  X.matrix() = M;
  return X;
}

std::string rigid_transform_problem(std::span<const double, 16> m, double tolerance) {
  for (double v : m)
    if (!std::isfinite(v)) return "contains NaN or infinite values";
  if (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0)
    return "last row is not 0 0 0 1";
  const Pose X = from_row_major(m);
  const double error = orthonormality_error(X.linear());
  if (error > tolerance)
    return fmt::format("rotation is not orthonormal (error {:.3g} > {:.3g})", error, tolerance);
  return "";
}

}  // namespace graspflow
