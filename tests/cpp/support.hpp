// Independent reference computations for the ffplan tests. Nothing here calls ffplan's dynamics,
// transform or planner: the kinetic energy, momentum and reduced inertia are written from first
// principles (positions of the three body CMs in the plane), derivatives come from central
// differences or from Eigen's forward-mode AutoDiff.
#pragma once

#include <array>
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include <ffplan/params.hpp>

namespace fftest {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Params = ffplan::SystemParams<double>;
using AD3 = Eigen::AutoDiffScalar<Vec3>;

constexpr double kPi = 3.141592653589793238462643383279502884;
constexpr double kDeg = kPi / 180.0;

/// Planar positions (x, y) of the CMs of body 0, 1, 2 for absolute angles th, with the system CM
/// at the origin. Spacecraft CM p0; joint 1 = p0 + r0 e(th0); link-1 CM = joint1 + l1 e(th1);
/// joint 2 = joint1 + (l1 + r1) e(th1); link-2 CM = joint2 + l2 e(th2); p0 from sum m_i p_i = 0.
template <class T>
struct Positions {
  T x[3], y[3];
};

template <class T>
Positions<T> cm_positions(const Params& p, const T& th0, const T& th1, const T& th2) {
  using std::cos;
  using std::sin;
  // Relative to the spacecraft CM.
  const T j1x = p.r(0) * cos(th0), j1y = p.r(0) * sin(th0);
  const T c1x = j1x + p.l(1) * cos(th1), c1y = j1y + p.l(1) * sin(th1);
  const T j2x = j1x + (p.l(1) + p.r(1)) * cos(th1), j2y = j1y + (p.l(1) + p.r(1)) * sin(th1);
  const T c2x = j2x + p.l(2) * cos(th2), c2y = j2y + p.l(2) * sin(th2);
  const double M = p.m(0) + p.m(1) + p.m(2);
  // M p0 + m1 c1 + m2 c2 = 0.
  const T p0x = -(p.m(1) * c1x + p.m(2) * c2x) / M, p0y = -(p.m(1) * c1y + p.m(2) * c2y) / M;
  Positions<T> out;
  out.x[0] = p0x;
  out.y[0] = p0y;
  out.x[1] = p0x + c1x;
  out.y[1] = p0y + c1y;
  out.x[2] = p0x + c2x;
  out.y[2] = p0y + c2y;
  return out;
}

/// Position Jacobians d(x_i, y_i)/d(theta) of the three CMs by central differences (step h).
inline std::array<Mat23, 3> jacobians_fd(const Params& p, const Vec3& th, double h = 1e-6) {
  std::array<Mat23, 3> J;
  for (int k = 0; k < 3; ++k) {
    Vec3 a = th, b = th;
    a(k) += h;
    b(k) -= h;
    const auto pa = cm_positions<double>(p, a(0), a(1), a(2));
    const auto pb = cm_positions<double>(p, b(0), b(1), b(2));
    for (int i = 0; i < 3; ++i) {
      J[i](0, k) = (pa.x[i] - pb.x[i]) / (2 * h);
      J[i](1, k) = (pa.y[i] - pb.y[i]) / (2 * h);
    }
  }
  return J;
}

/// The same Jacobians exactly (to rounding), by forward-mode AutoDiff of cm_positions.
inline std::array<Mat23, 3> jacobians_ad(const Params& p, const Vec3& th) {
  const AD3 a0(th(0), 3, 0), a1(th(1), 3, 1), a2(th(2), 3, 2);
  const auto pos = cm_positions<AD3>(p, a0, a1, a2);
  std::array<Mat23, 3> J;
  for (int i = 0; i < 3; ++i) {
    J[i].row(0) = pos.x[i].derivatives().transpose();
    J[i].row(1) = pos.y[i].derivatives().transpose();
  }
  return J;
}

/// KE = 1/2 theta_dot^T K theta_dot with K = sum m_i J_i^T J_i + diag(I_i): the 3x3 kinetic-energy
/// matrix in absolute angles.
inline Mat3 ke_matrix(const Params& p, const std::array<Mat23, 3>& J) {
  Mat3 K = Mat3::Zero();
  for (int i = 0; i < 3; ++i) K += p.m(i) * J[i].transpose() * J[i];
  K += p.I.asDiagonal();
  return K;
}
inline Mat3 ke_matrix_fd(const Params& p, const Vec3& th) { return ke_matrix(p, jacobians_fd(p, th)); }
inline Mat3 ke_matrix_ad(const Params& p, const Vec3& th) { return ke_matrix(p, jacobians_ad(p, th)); }

/// Kinetic energy 1/2 sum m_i |v_i|^2 + 1/2 I_i w_i^2 computed body by body.
inline double kinetic_energy(const Params& p, const Vec3& th, const Vec3& thd) {
  const auto J = jacobians_ad(p, th);
  double T = 0;
  for (int i = 0; i < 3; ++i) T += 0.5 * p.m(i) * (J[i] * thd).squaredNorm() + 0.5 * p.I(i) * thd(i) * thd(i);
  return T;
}

/// Angular momentum about the system CM: sum m_i p_i x p_i_dot + I_i theta_i_dot.
inline double angular_momentum_fp(const Params& p, const Vec3& th, const Vec3& thd, bool use_ad = true) {
  const auto J = use_ad ? jacobians_ad(p, th) : jacobians_fd(p, th);
  const auto pos = cm_positions<double>(p, th(0), th(1), th(2));
  double L = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d v = J[i] * thd;
    L += p.m(i) * (pos.x[i] * v(1) - pos.y[i] * v(0)) + p.I(i) * thd(i);
  }
  return L;
}

/// Absolute angles of (theta_0, q_1, q_2): theta = (th0, th0 + q1, th0 + q1 + q2).
inline Vec3 absolute(double th0, const Vec2& q) { return Vec3(th0, th0 + q(0), th0 + q(0) + q(1)); }

/// Reduced inertia by elimination of theta_0 with zero momentum: in coordinates (theta_0, q_1, q_2)
/// the KE matrix is A^T K A; H is the Schur complement of its (0, 0) entry.
inline Mat2 schur_reduced(const Mat3& K) {
  Mat3 A;
  A << 1, 0, 0, 1, 1, 0, 1, 1, 1;
  const Mat3 Kq = A.transpose() * K * A;
  return Kq.block<2, 2>(1, 1) - Kq.block<2, 1>(1, 0) * Kq.block<1, 2>(0, 1) / Kq(0, 0);
}

/// Independent H(q) (theta_0 = 0; H does not depend on it), from the AutoDiff KE matrix.
inline Mat2 H_fp(const Params& p, const Vec2& q) { return schur_reduced(ke_matrix_ad(p, absolute(0.0, q))); }

/// Five-point central difference of a scalar or vector function of one variable at 0.
template <class F>
auto d5(F f, double h) -> decltype(f(0.0)) {
  return (f(-2 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2 * h)) / (12 * h);
}

/// Joint torques from the Lagrangian L = 1/2 q_dot^T H(q) q_dot (no potential), numerically:
/// tau = d/dt dL/dq_dot - dL/dq along q(t) = q + q_dot t + q_ddot t^2 / 2, at t = 0.
inline Vec2 torques_lagrange(const Params& p, const Vec2& q, const Vec2& qd, const Vec2& qdd) {
  const double h = 1e-3;
  auto momentum = [&](double t) -> Vec2 {
    const Vec2 qt = q + qd * t + 0.5 * qdd * t * t;
    const Vec2 qdt = qd + qdd * t;
    return H_fp(p, qt) * qdt;  // dL/dq_dot
  };
  const Vec2 dp = d5(momentum, h);
  Vec2 dLdq;
  for (int k = 0; k < 2; ++k) {
    auto L = [&](double s) -> double {
      Vec2 qs = q;
      qs(k) += s;
      return 0.5 * qd.dot(H_fp(p, qs) * qd);
    };
    dLdq(k) = d5(L, h);
  }
  return dp - dLdq;
}

/// Random valid parameter sets (masses, inertias positive; lengths nonnegative).
struct RandomParams {
  std::mt19937 rng;
  explicit RandomParams(unsigned seed) : rng(seed) {}
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  Params draw(double r0) {
    Params p;
    p.m << uni(10, 200), uni(1, 20), uni(1, 20);
    p.I << uni(0.5, 50), uni(0.05, 5), uni(0.05, 5);
    p.l << uni(0, 1), uni(0.05, 1.5), uni(0.05, 1.5);
    p.r << r0, uni(0.05, 1.5), uni(0, 1);
    return p;
  }
  Vec3 angles(double lim = kPi) { return Vec3(uni(-lim, lim), uni(-lim, lim), uni(-lim, lim)); }
  Vec2 vec2(double lim) { return Vec2(uni(-lim, lim), uni(-lim, lim)); }
};

/// max |a_ij - b_ij| / (1 + max |b_ij|): a relative-to-scale error measure.
template <class A, class B>
double rel_err(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / (1.0 + b.cwiseAbs().maxCoeff());
}

}  // namespace fftest
