#include "graspflow/refine/panda.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace graspflow::refine::panda {

namespace {

constexpr double kPi = std::numbers::pi;
// Modified DH (Craig): link i is RotX(alpha_i) TransX(a_i) RotZ(q_i) TransZ(d_i).
constexpr std::array<double, 7> kA{0, 0, 0, 0.0825, -0.0825, 0, 0.088};
constexpr std::array<double, 7> kD{0.333, 0, 0.316, 0, 0.384, 0, 0};
// cos and sin of alpha_i, exactly (alpha in {0, +-pi/2}).
constexpr std::array<double, 7> kCosAlpha{1, 0, 0, 0, 0, 0, 0};
constexpr std::array<double, 7> kSinAlpha{0, -1, 1, 1, -1, 1, 1};

// Triangle shoulder (p2) - elbow (p4) - wrist (p6), in the frame of joint 4.
constexpr double kD3 = 0.316, kD5 = 0.384, kA4 = 0.0825, kA7 = 0.088;
const double kLenU2 = kA4 * kA4 + kD3 * kD3;  // |p4 p2|^2
const double kLenV2 = kA4 * kA4 + kD5 * kD5;  // |p4 p6|^2
const double kLenU = std::sqrt(kLenU2), kLenV = std::sqrt(kLenV2);
// u.v = kCosCoeff cos q4 + kSinCoeff sin q4.
constexpr double kCosCoeff = kA4 * kA4 - kD3 * kD5;
constexpr double kSinCoeff = kA4 * (kD3 + kD5);

double wrap(double a) {  // to (-pi, pi]; inputs here are sums of a few angles
  if (!std::isfinite(a)) return a;
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

// Picks the representative of angle q (mod 2 pi) within joint i's limits if there is one.
double into_limits(double q, int i) {
  q = wrap(q);
  const auto idx = static_cast<std::size_t>(i);
  if (q < kJointMin[idx] && q + 2 * kPi <= kJointMax[idx]) return q + 2 * kPi;
  if (q > kJointMax[idx] && q - 2 * kPi >= kJointMin[idx]) return q - 2 * kPi;
  return q;
}

Mat3 rot_x_half_pi(int sign) {  // RotX(sign * pi/2)
  Mat3 R;
  R << 1, 0, 0, 0, 0, -sign, 0, sign, 0;
  return R;
}
Mat3 rot_z(double q) {
  const double c = std::cos(q), s = std::sin(q);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

}  // namespace

Joints ready_pose() {
  Joints q;
  q << 0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4;
  return q;
}

Pose flange_in_grasp() {
  // X_GF = X_GH X_HF = RotZ(+90 deg) RotZ(+45 deg).
  Pose X = Pose::Identity();
  X.linear() = rot_z(3 * kPi / 4);
  return X;
}

bool within_limits(const Joints& q) {
  for (int i = 0; i < 7; ++i) {
    const auto idx = static_cast<std::size_t>(i);
    if (!(q[i] >= kJointMin[idx] && q[i] <= kJointMax[idx])) return false;
  }
  return true;
}

double limit_excess(const Joints& q) {
  double e = 0;
  for (int i = 0; i < 7; ++i) {
    const auto idx = static_cast<std::size_t>(i);
    e += std::max(0.0, kJointMin[idx] - q[i]) + std::max(0.0, q[i] - kJointMax[idx]);
  }
  return e;
}

Chain chain(const Joints& q) {
  Chain c;
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < 7; ++i) {
    const auto idx = static_cast<std::size_t>(i);
    const double ct = std::cos(q[i]), st = std::sin(q[i]);
    const double ca = kCosAlpha[idx], sa = kSinAlpha[idx];
    Mat3 L;  // RotX(alpha) RotZ(q)
    L << ct, -st, 0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca;
    const Vec3 offset(kA[idx], -sa * kD[idx], ca * kD[idx]);
    p = p + R * offset;
    R = R * L;
    c.origin[idx] = p;
    c.axis[idx] = R.col(2);
  }
  c.X_BF = Pose::Identity();
  c.X_BF.linear() = R;
  c.X_BF.translation() = p + kFlangeD * R.col(2);
  return c;
}

Pose forward_kinematics(const Joints& q) { return chain(q).X_BF; }

Jacobian jacobian(const Chain& c) {
  Jacobian J;
  const Vec3 pe = c.X_BF.translation();
  for (int j = 0; j < 7; ++j) {
    const auto idx = static_cast<std::size_t>(j);
    J.block<3, 1>(0, j) = c.axis[idx].cross(pe - c.origin[idx]);
    J.block<3, 1>(3, j) = c.axis[idx];
  }
  return J;
}

Jacobian jacobian(const Joints& q) { return jacobian(chain(q)); }

double manipulability(const Chain& c, const Jacobian& J, Joints* dw_dq) {
  const Eigen::Matrix<double, 6, 6> A = J * J.transpose();
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(A);
  if (llt.info() != Eigen::Success) {
    if (dw_dq) dw_dq->setZero();
    return 0.0;
  }
  double det = 1;
  for (int i = 0; i < 6; ++i) det *= llt.matrixLLT()(i, i);
  const double w = std::abs(det);  // sqrt(det A) = prod diag(L)
  if (!dw_dq) return w;
  // dw/dq_k = w <A^-1 J, dJ/dq_k> (from d log det A = 2 tr(J^T A^-1 dJ)). M = A^-1 J by
  // forward and back substitution with the Cholesky factor (fixed-size loops: Eigen's generic
  // triangular solve for a matrix right-hand side is slow at this size).
  const Eigen::Matrix<double, 6, 6>& LL = llt.matrixLLT();  // lower triangle holds L
  Jacobian M = J;
  for (int col = 0; col < 7; ++col) {
    for (int i = 0; i < 6; ++i) {  // L y = j
      double v = M(i, col);
      for (int j = 0; j < i; ++j) v -= LL(i, j) * M(j, col);
      M(i, col) = v / LL(i, i);
    }
    for (int i = 5; i >= 0; --i) {  // L^T x = y
      double v = M(i, col);
      for (int j = i + 1; j < 6; ++j) v -= LL(j, i) * M(j, col);
      M(i, col) = v / LL(i, i);
    }
  }
  const Vec3 pe = c.X_BF.translation();
  for (int k = 0; k < 7; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const Vec3& zk = c.axis[kk];
    double acc = 0;
    for (int j = 0; j < 7; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const Vec3& zj = c.axis[jj];
      const Vec3 r = pe - c.origin[jj];
      Vec3 dz = Vec3::Zero(), dr;
      if (k < j) {
        dz = zk.cross(zj);
        dr = zk.cross(r);
      } else {
        dr = zk.cross(pe - c.origin[kk]);
      }
      const Vec3 dlin = dz.cross(r) + zj.cross(dr);
      acc += M.block<3, 1>(0, j).dot(dlin) + M.block<3, 1>(3, j).dot(dz);
    }
    (*dw_dq)[k] = w * acc;
  }
  return w;
}

double manipulability(const Joints& q, Joints* dw_dq) {
  const Chain c = chain(q);
  return manipulability(c, jacobian(c), dw_dq);
}

namespace {

// The part of the IK shared by every branch, for one q7.
struct IkCommon {
  Mat3 R6;           // frame 6 in B
  Vec3 p2_minus_p6;  // in B
  double D = 0;      // |p2 - p6|
  bool triangle_ok = false;
  double reach_excess_m = 0;
  std::array<double, 2> q4{};
};

IkCommon ik_common(const Pose& X_BF, double q7) {
  IkCommon c;
  const Mat3& R7 = X_BF.linear();
  const Vec3 p7 = X_BF.translation() - kFlangeD * R7.col(2);
  // Frame 7 is frame 6 rotated by RotX(pi/2) RotZ(q7) and offset a7 along x6.
  c.R6 = R7 * (rot_x_half_pi(1) * rot_z(q7)).transpose();
  const Vec3 p6 = p7 - kA7 * c.R6.col(0);
  c.p2_minus_p6 = Vec3(0, 0, kD[0]) - p6;
  c.D = c.p2_minus_p6.norm();
  const double dmax = kLenU + kLenV, dmin = std::abs(kLenU - kLenV);
  if (c.D > dmax) {
    c.reach_excess_m = c.D - dmax;
    return c;
  }
  if (c.D < dmin) {
    c.reach_excess_m = dmin - c.D;
    return c;
  }
  // u.v = (|u|^2 + |v|^2 - D^2) / 2 = kCosCoeff cos q4 + kSinCoeff sin q4.
  const double K = 0.5 * (kLenU2 + kLenV2 - c.D * c.D);
  const double Rm = std::hypot(kCosCoeff, kSinCoeff);
  const double phi = std::atan2(kSinCoeff, kCosCoeff);
  const double x = std::acos(std::clamp(K / Rm, -1.0, 1.0));
  c.q4 = {into_limits(phi + x, 3), into_limits(phi - x, 3)};
  c.triangle_ok = true;
  return c;
}

// Branch bits 0 (q2 sign) and 1 (q5) for a given q4; returns false with the wrist excess if the
// wrist equation has no solution.
IkSolution ik_branch(const IkCommon& c, double q4, int branch, double q7, double q1_reference,
                     double* wrist_excess_m) {
  IkSolution s;
  const double c4 = std::cos(q4), s4 = std::sin(q4);
  // In frame 4: u = p4->p2, v = p4->p6; both in its x-y plane.
  const Vec3 u(-kA4 * c4 - kD3 * s4, kA4 * s4 - kD3 * c4, 0);
  const Vec3 v(-kA4, kD5, 0);
  const double a = u.x() - v.x(), b = u.y() - v.y();  // p6->p2 in frame 4 = (a, b, 0)
  const Vec3 w6 = c.R6.transpose() * c.p2_minus_p6;   // p6->p2 in frame 6
  // w6 = RotZ(-q6) RotX(-pi/2) RotZ(-q5) RotX(pi/2) (a, b, 0) = RotZ(-q6) (a c5, b, a s5).
  if (std::abs(w6.z()) > std::abs(a)) {
    if (wrist_excess_m) *wrist_excess_m = std::abs(w6.z()) - std::abs(a);
    return s;
  }
  if (wrist_excess_m) *wrist_excess_m = 0;
  const double s5 = w6.z() / a;
  const double q5a = std::asin(std::clamp(s5, -1.0, 1.0));
  const double q5 = into_limits((branch & 2) ? kPi - q5a : q5a, 4);
  const double c5 = std::cos(q5);
  const double q6 = into_limits(std::atan2(b, a * c5) - std::atan2(w6.y(), w6.x()), 5);
  // R_04 = R_06 (R_45 R_56)^T, R_03 = R_04 R_34^T, R_03 = RotZ(q1) RotY(q2) RotZ(q3).
  const Mat3 R46 = rot_x_half_pi(-1) * rot_z(q5) * rot_x_half_pi(1) * rot_z(q6);
  const Mat3 R4 = c.R6 * R46.transpose();
  const Mat3 M = R4 * (rot_x_half_pi(1) * rot_z(q4)).transpose();
  const double c2 = std::clamp(M(2, 2), -1.0, 1.0);
  double q1, q2, q3;
  const double sin2 = std::sqrt(std::max(0.0, 1.0 - c2 * c2));
  if (sin2 < 1e-12) {  // shoulder singularity: only q1 + q3 is defined
    q1 = q1_reference;
    q2 = 0.0;
    q3 = std::atan2(M(1, 0), M(0, 0)) - q1;
  } else if (branch & 1) {
    q2 = -std::acos(c2);
    q1 = std::atan2(-M(1, 2), -M(0, 2));
    q3 = std::atan2(-M(2, 1), M(2, 0));
  } else {
    q2 = std::acos(c2);
    q1 = std::atan2(M(1, 2), M(0, 2));
    q3 = std::atan2(M(2, 1), -M(2, 0));
  }
  s.q << into_limits(q1, 0), q2, into_limits(q3, 2), q4, q5, q6, q7;
  s.exists = true;
  s.valid = within_limits(s.q);
  return s;
}

}  // namespace

IkResult inverse_kinematics(const Pose& X_BF, double q7, double q1_reference) {
  IkResult r;
  const IkCommon c = ik_common(X_BF, q7);
  if (!c.triangle_ok) {
    r.reach_excess_m = c.reach_excess_m;
    return r;
  }
  double min_wrist = std::numeric_limits<double>::infinity();
  bool any = false;
  for (int b = 0; b < kBranches; ++b) {
    double wrist = 0;
    r.solution[static_cast<std::size_t>(b)] =
        ik_branch(c, c.q4[(b >> 2) & 1], b, q7, q1_reference, &wrist);
    if (r.solution[static_cast<std::size_t>(b)].exists)
      any = true;
    else
      min_wrist = std::min(min_wrist, wrist);
  }
  r.reach_excess_m = any ? 0.0 : min_wrist;
  return r;
}

IkSolution inverse_kinematics(const Pose& X_BF, double q7, int branch, double* reach_excess_m,
                              double q1_reference) {
  const IkCommon c = ik_common(X_BF, q7);
  if (!c.triangle_ok) {
    if (reach_excess_m) *reach_excess_m = c.reach_excess_m;
    return {};
  }
  return ik_branch(c, c.q4[(branch >> 2) & 1], branch, q7, q1_reference, reach_excess_m);
}

}  // namespace graspflow::refine::panda
