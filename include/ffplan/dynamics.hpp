// ffplan: dynamics of the planar free-floating spacecraft + 2-link arm.
// D-terms and reduced inertia (Appendix A), Pfaffian coefficients (Eq. 6), momentum (Eqs. 2-4),
// Coriolis terms derived from H(q) by Christoffel symbols, and joint torques (Eq. 1).
// Valid for any mount point r_0 >= 0.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "ffplan/params.hpp"

namespace ffplan {

/// A fixed-size 2-vector (relative joint angles q, torques).
template <class Scalar>
using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
/// A fixed-size 3-vector (absolute angles theta = (theta_0, theta_1, theta_2)).
template <class Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
/// A fixed-size 2 x 2 matrix.
template <class Scalar>
using Matrix2 = Eigen::Matrix<Scalar, 2, 2>;
/// A fixed-size 3 x 3 matrix.
template <class Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

/// The configuration-independent constants of Appendix A (Eq. A1):
/// d_00, d_11, d_22 and the coupling amplitudes of cos(q_1), cos(q_1 + q_2), cos(q_2).
template <class Scalar>
struct InertiaConstants {
  Scalar d00 /**< 0d_00, kg m^2 */, d11 /**< 0d_11, kg m^2 */, d22;  ///< 0d_22, kg m^2
  Scalar k01;            ///< 0d_01 = k01 cos(q_1)        = k01 cos(theta_0 - theta_1)
  Scalar k02;            ///< 0d_02 = k02 cos(q_1 + q_2)  = k02 cos(theta_0 - theta_2)
  Scalar k12;            ///< 0d_12 = k12 cos(q_2)        = k12 cos(theta_1 - theta_2)
};

/// Eq. A1 (constant parts); the same constants appear in Eq. 6 and Eq. 22.
template <class Scalar>
InertiaConstants<Scalar> inertia_constants(const SystemParams<Scalar>& p) {
  const Scalar m0 = p.m(0), m1 = p.m(1), m2 = p.m(2);
  const Scalar M = m0 + m1 + m2;
  const Scalar l1 = p.l(1), l2 = p.l(2), r0 = p.r(0), r1 = p.r(1);
  InertiaConstants<Scalar> k;
  k.d00 = p.I(0) + m0 * (m1 + m2) / M * r0 * r0;
  k.d11 = p.I(1) + m0 * m1 / M * l1 * l1 + m1 * m2 / M * r1 * r1 + m0 * m2 / M * (l1 + r1) * (l1 + r1);
  k.d22 = p.I(2) + m2 * (m0 + m1) / M * l2 * l2;
  k.k01 = m0 * r0 / M * (l1 * (m1 + m2) + r1 * m2);
  k.k02 = m0 * m2 / M * r0 * l2;
  k.k12 = m2 * l2 / M * (m1 * r1 + m0 * (l1 + r1));
  return k;
}

/// The D-terms of Appendix A at one configuration.
template <class Scalar>
struct DTerms {
  Matrix3<Scalar> d;   ///< symmetric 0d_ij (Eq. A1)
  Vector3<Scalar> Dj;  ///< D_0, D_1, D_2 (D_j = sum_i 0d_ij)
  Scalar D;            ///< D = D_0 + D_1 + D_2
};

/// Eq. A1, in relative joint angles q = (q_1, q_2).
template <class Scalar>
DTerms<Scalar> d_terms(const InertiaConstants<Scalar>& k, const Vector2<Scalar>& q) {
  using std::cos;
  DTerms<Scalar> t;
  const Scalar d01 = k.k01 * cos(q(0));
  const Scalar d02 = k.k02 * cos(q(0) + q(1));
  const Scalar d12 = k.k12 * cos(q(1));
  t.d << k.d00, d01, d02, d01, k.d11, d12, d02, d12, k.d22;
  t.Dj = t.d.colwise().sum().transpose();
  t.D = t.Dj.sum();
  return t;
}

/// Eq. A1 for parameters p (computes their inertia constants first).
template <class Scalar>
DTerms<Scalar> d_terms(const SystemParams<Scalar>& p, const Vector2<Scalar>& q) {
  return d_terms(inertia_constants(p), q);
}

/// The points of the robot in the plane (paper Fig. 1), m: body CMs c0, c1, c2, joints j1, j2 and the
/// end effector ee.
template <class Scalar>
struct BodyPoints {
  Vector2<Scalar> c0 /**< spacecraft CM, m */, j1 /**< joint 1, m */, c1 /**< link 1 CM, m */,
      j2 /**< joint 2, m */, c2 /**< link 2 CM, m */, ee;  ///< end effector, m
};

/// The points of the robot for absolute angles theta with the spacecraft CM at c0 (Fig. 1: l_i joint i to
/// CM i, r_i CM i to joint i + 1).
template <class Scalar>
BodyPoints<Scalar> body_points(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta, const Vector2<Scalar>& c0) {
  using std::cos;
  using std::sin;
  const Vector2<Scalar> e0(cos(theta(0)), sin(theta(0))), e1(cos(theta(1)), sin(theta(1))), e2(cos(theta(2)), sin(theta(2)));
  BodyPoints<Scalar> b;
  b.c0 = c0;
  b.j1 = c0 + p.r(0) * e0;
  b.c1 = b.j1 + p.l(1) * e1;
  b.j2 = b.c1 + p.r(1) * e1;
  b.c2 = b.j2 + p.l(2) * e2;
  b.ee = b.c2 + p.r(2) * e2;
  return b;
}

/// The points of the robot with the system CM at the origin (zero momentum keeps it there).
template <class Scalar>
BodyPoints<Scalar> body_positions(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta) {
  const BodyPoints<Scalar> b = body_points(p, theta, Vector2<Scalar>(Vector2<Scalar>::Zero()));
  const Vector2<Scalar> cm = (p.m(0) * b.c0 + p.m(1) * b.c1 + p.m(2) * b.c2) / p.total_mass();
  return body_points(p, theta, Vector2<Scalar>(-cm));
}

/// Relative joint angles from absolute ones: q_1 = theta_1 - theta_0, q_2 = theta_2 - theta_1.
template <class Scalar>
Vector2<Scalar> relative_angles(const Vector3<Scalar>& theta) {
  return Vector2<Scalar>(theta(1) - theta(0), theta(2) - theta(1));
}

/// Eq. A1 "with the relative angles replaced by absolute angles": the D-terms of Eq. 4.
template <class Scalar>
DTerms<Scalar> d_terms_absolute(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta) {
  return d_terms(inertia_constants(p), relative_angles(theta));
}

/// Eq. 6: P, Q, R of the Pfaffian form (Eq. 5); equal to D_0, D_1, D_2 in absolute angles.
template <class Scalar>
Vector3<Scalar> pfaffian(const InertiaConstants<Scalar>& k, const Vector3<Scalar>& theta) {
  using std::cos;
  const Scalar c01 = cos(theta(0) - theta(1));
  const Scalar c02 = cos(theta(0) - theta(2));
  const Scalar c12 = cos(theta(1) - theta(2));
  return Vector3<Scalar>(k.d00 + k.k01 * c01 + k.k02 * c02,   // Eq. 6a
                         k.d11 + k.k01 * c01 + k.k12 * c12,   // Eq. 6b
                         k.d22 + k.k02 * c02 + k.k12 * c12);  // Eq. 6c
}

/// Eq. 6 for parameters p (computes their inertia constants first).
template <class Scalar>
Vector3<Scalar> pfaffian(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta) {
  return pfaffian(inertia_constants(p), theta);
}

/// Eq. 4: angular momentum about the system CM, D_0 theta0_dot + D_1 theta1_dot + D_2 theta2_dot.
template <class Scalar>
Scalar angular_momentum(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta,
                        const Vector3<Scalar>& theta_dot) {
  return pfaffian(p, theta).dot(theta_dot);
}

/// Eq. 3 (Eq. 2 for the planar case): spacecraft rate that keeps the angular momentum zero,
/// theta0_dot = -((D_1 + D_2) q1_dot + D_2 q2_dot) / D.
template <class Scalar>
Scalar spacecraft_rate(const SystemParams<Scalar>& p, const Vector2<Scalar>& q, const Vector2<Scalar>& q_dot) {
  const DTerms<Scalar> t = d_terms(p, q);
  return -((t.Dj(1) + t.Dj(2)) * q_dot(0) + t.Dj(2) * q_dot(1)) / t.D;
}

/// Eq. 4 solved for theta0_dot given the link rates in absolute angles.
template <class Scalar>
Scalar spacecraft_rate_absolute(const InertiaConstants<Scalar>& k, const Vector3<Scalar>& theta,
                                Scalar theta1_dot, Scalar theta2_dot) {
  const Vector3<Scalar> pqr = pfaffian(k, theta);
  return -(pqr(1) * theta1_dot + pqr(2) * theta2_dot) / pqr(0);
}

/// H(q) and its partial derivatives dH/dq_1, dH/dq_2.
template <class Scalar>
struct ReducedInertia {
  Matrix2<Scalar> H;      ///< the reduced inertia matrix H(q), kg m^2
  Matrix2<Scalar> dH[2];  ///< dH[j] = dH/dq_{j+1}, kg m^2 / rad
};

/// Eq. A2: reduced system inertia matrix, with its derivatives (for the Coriolis terms).
template <class Scalar>
ReducedInertia<Scalar> reduced_inertia_with_derivatives(const InertiaConstants<Scalar>& k,
                                                         const Vector2<Scalar>& q) {
  using std::sin;
  const DTerms<Scalar> t = d_terms(k, q);
  const Scalar d12 = t.d(1, 2), d22 = k.d22, d11 = k.d11;
  const Scalar S = t.Dj(1) + t.Dj(2), D2 = t.Dj(2), D = t.D;
  ReducedInertia<Scalar> out;
  out.H(0, 0) = d11 + Scalar(2) * d12 + d22 - S * S / D;
  out.H(0, 1) = d12 + d22 - D2 * S / D;
  out.H(1, 0) = out.H(0, 1);
  out.H(1, 1) = d22 - D2 * D2 / D;
  // Partials of the configuration-dependent d-terms.
  const Scalar s1 = sin(q(0)), s12 = sin(q(0) + q(1)), s2 = sin(q(1));
  const Scalar dd01[2] = {-k.k01 * s1, Scalar(0)};
  const Scalar dd02[2] = {-k.k02 * s12, -k.k02 * s12};
  const Scalar dd12[2] = {Scalar(0), -k.k12 * s2};
  for (int j = 0; j < 2; ++j) {
    const Scalar dS = dd01[j] + dd02[j] + Scalar(2) * dd12[j];
    const Scalar dD2 = dd02[j] + dd12[j];
    const Scalar dD = Scalar(2) * (dd01[j] + dd02[j] + dd12[j]);
    Matrix2<Scalar>& G = out.dH[j];
    G(0, 0) = Scalar(2) * dd12[j] - (Scalar(2) * S * dS * D - S * S * dD) / (D * D);
    G(0, 1) = dd12[j] - ((dD2 * S + D2 * dS) * D - D2 * S * dD) / (D * D);
    G(1, 0) = G(0, 1);
    G(1, 1) = -(Scalar(2) * D2 * dD2 * D - D2 * D2 * dD) / (D * D);
  }
  return out;
}

/// Eq. A2: the reduced system inertia matrix H(q), kg m^2.
template <class Scalar>
Matrix2<Scalar> reduced_inertia(const SystemParams<Scalar>& p, const Vector2<Scalar>& q) {
  return reduced_inertia_with_derivatives(inertia_constants(p), q).H;
}

/// Eq. 1: C(q, q_dot) from the Christoffel symbols of H(q) (not printed in the paper):
/// C_ij = sum_k 1/2 (dH_ij/dq_k + dH_ik/dq_j - dH_jk/dq_i) q_dot_k. With this choice
/// H_dot - 2C is skew-symmetric.
template <class Scalar>
Matrix2<Scalar> coriolis(const ReducedInertia<Scalar>& ri, const Vector2<Scalar>& q_dot) {
  Matrix2<Scalar> C = Matrix2<Scalar>::Zero();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        C(i, j) += Scalar(0.5) * (ri.dH[k](i, j) + ri.dH[j](i, k) - ri.dH[i](j, k)) * q_dot(k);
  return C;
}

/// Eq. 1: C(q, q_dot) for parameters p.
template <class Scalar>
Matrix2<Scalar> coriolis(const SystemParams<Scalar>& p, const Vector2<Scalar>& q, const Vector2<Scalar>& q_dot) {
  return coriolis(reduced_inertia_with_derivatives(inertia_constants(p), q), q_dot);
}

/// Eq. 1: tau = H(q) q_ddot + C(q, q_dot) q_dot.
template <class Scalar>
Vector2<Scalar> joint_torques(const InertiaConstants<Scalar>& k, const Vector2<Scalar>& q,
                              const Vector2<Scalar>& q_dot, const Vector2<Scalar>& q_ddot) {
  const ReducedInertia<Scalar> ri = reduced_inertia_with_derivatives(k, q);
  return ri.H * q_ddot + coriolis(ri, q_dot) * q_dot;
}

/// Eq. 1: tau = H(q) q_ddot + C(q, q_dot) q_dot for parameters p, N m.
template <class Scalar>
Vector2<Scalar> joint_torques(const SystemParams<Scalar>& p, const Vector2<Scalar>& q,
                              const Vector2<Scalar>& q_dot, const Vector2<Scalar>& q_ddot) {
  return joint_torques(inertia_constants(p), q, q_dot, q_ddot);
}

}  // namespace ffplan
