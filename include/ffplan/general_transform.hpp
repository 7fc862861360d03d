// ffplan: a (u, v, w) transform for an arm mounted anywhere on the spacecraft (r_0 >= 0), which maps
// the momentum constraint (Eq. 5) to du + v dw = 0 (Eq. 7). It REPLACES the printed Eqs. 19b/19c
// (which fail Eq. 8, see docs/general_mount.md); derivation and checks: docs/general_mount.md and
// docs/derivations/general_mount_check.py.
//
// Derivation in one line: the couplings of Eq. 6 factor, K01 = g0 g1, K02 = g0 g2, K12 = g1 g2. With the
// "virtual manipulator" Z = sum_j g_j exp(i theta_j) = X + i Y one has Im(conj(Z) dZ) = |Z|^2 d(arg Z) =
// sum_k (g_k^2 + sum_{j != k} K_jk c_jk) dtheta_k, hence (Eq. 6)
//     omega = P dtheta0 + Q dtheta1 + R dtheta2 = d(sum_k e_k theta_k) + |Z|^2 d(arg Z),  e_k = d_kk - g_k^2,
// so u = sum_k e_k theta_k, v = |Z|^2, w = arg Z satisfies Eq. 8 exactly.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "ffplan/dynamics.hpp"
#include "ffplan/status.hpp"
#include "ffplan/transform.hpp"
#include "ffplan/work.hpp"

namespace ffplan {

/// Constants of the general-mount transform: the virtual-manipulator link lengths g_j (units sqrt(kg) m),
/// the linear coefficients e_j = d_jj - g_j^2 of u (kg m^2), and the annulus rho_min <= |Z| <= rho_max.
template <class Scalar>
struct GeneralCoefficients {
  Scalar g0 /**< g_0, sqrt(kg) m */, g1 /**< g_1, sqrt(kg) m */, g2;  ///< g_2, sqrt(kg) m
  Scalar e0 /**< e_0, kg m^2 */, e1 /**< e_1, kg m^2 */, e2;  ///< e_2, kg m^2
  Scalar rho_min /**< inner radius of the annulus of Z */, rho_max;  ///< outer radius of the annulus of Z

  /// g_k for k = 0, 1, 2.
  Scalar g(int k) const { return k == 0 ? g0 : (k == 1 ? g1 : g2); }
  /// e_k for k = 0, 1, 2.
  Scalar e(int k) const { return k == 0 ? e0 : (k == 1 ? e1 : e2); }
  Scalar v_min() const { return rho_min * rho_min; }  ///< smallest reachable v = |Z|^2
  Scalar v_max() const { return rho_max * rho_max; }  ///< largest reachable v = |Z|^2
};

/// Factorisation of the Eq. 6 couplings and e_k = d_kk - g_k^2 (derived; docs/general_mount.md, Sec. 1-2).
/// Closed forms with A = l1 (m1 + m2) + r1 m2, C = m1 r1 + m0 (l1 + r1), M = m0 + m1 + m2:
///   g0 = m0 r0 sqrt(A / (M C)), g1 = sqrt(A C / M), g2 = m2 l2 sqrt(C / (M A))
///   e0 = I0 + m0 m1 r1 r0^2 / C, e1 = I1 - m1 l1 r1, e2 = I2 + m1 m2 l1 l2^2 / A.
/// These are polynomial in r0, so r0 = 0 needs no special case (g0 = 0, the other five do not depend on r0).
/// Fails for invalid parameters; DegenerateCoupling if l1 = r1 = 0 (K01 = K12 = 0: the split g0 g2 = K02 has
/// no unique value or limit) or if r0 = l2 = 0 (then only g1 != 0, v is constant and Eq. 5 is integrable).
template <class Scalar>
Result<GeneralCoefficients<Scalar>> general_coefficients(const SystemParams<Scalar>& p) {
  using std::sqrt;
  using Out = Result<GeneralCoefficients<Scalar>>;
  const Status st = p.validate();
  if (!st) return Out{{}, st};
  const Scalar m0 = p.m(0), m1 = p.m(1), m2 = p.m(2), M = m0 + m1 + m2;
  const Scalar l1 = p.l(1), l2 = p.l(2), r0 = p.r(0), r1 = p.r(1);
  const Scalar A = l1 * (m1 + m2) + r1 * m2;
  const Scalar C = m1 * r1 + m0 * (l1 + r1);
  if (!(A > Scalar(0)) || !(C > Scalar(0)))
    return make_error<GeneralCoefficients<Scalar>>(
        ErrorCode::DegenerateCoupling,
        "l1 = r1 = 0 (upper arm of zero length): K01 = K12 = 0 and the virtual-manipulator lengths g0, g2 are not determined",
        7);
  if (r0 == Scalar(0) && l2 == Scalar(0))
    return make_error<GeneralCoefficients<Scalar>>(
        ErrorCode::DegenerateCoupling,
        "r0 = l2 = 0: K01 = K02 = K12 = 0, so v = |Z|^2 is constant and the constraint is integrable (no (u, v, w) chart)",
        8);
  GeneralCoefficients<Scalar> c;
  c.g0 = m0 * r0 * sqrt(A / (M * C));
  c.g1 = sqrt(A * C / M);
  c.g2 = m2 * l2 * sqrt(C / (M * A));
  c.e0 = p.I(0) + m0 * m1 * r1 * r0 * r0 / C;
  c.e1 = p.I(1) - m1 * l1 * r1;
  c.e2 = p.I(2) + m1 * m2 * l1 * l2 * l2 / A;
  c.rho_max = c.g0 + c.g1 + c.g2;
  Scalar gmax = c.g0 > c.g1 ? c.g0 : c.g1;
  if (c.g2 > gmax) gmax = c.g2;
  const Scalar rmin = Scalar(2) * gmax - c.rho_max;
  c.rho_min = rmin > Scalar(0) ? rmin : Scalar(0);
  return make_result(c);
}

namespace detail {
// cos and sin of the three absolute angles, computed once where Z and the Jacobian at the same theta are both needed.
template <class Scalar>
struct Trig3 {
  Vector3<Scalar> c, s;
};

template <class Scalar>
Trig3<Scalar> trig3(const Vector3<Scalar>& theta) {
  using std::cos;
  using std::sin;
  Trig3<Scalar> t;
  for (int k = 0; k < 3; ++k) {
    t.c(k) = cos(theta(k));
    t.s(k) = sin(theta(k));
  }
  return t;
}

template <class Scalar>
Vector2<Scalar> z_of(const GeneralCoefficients<Scalar>& c, const Trig3<Scalar>& t) {
  return Vector2<Scalar>(c.g0 * t.c(0) + c.g1 * t.c(1) + c.g2 * t.c(2), c.g0 * t.s(0) + c.g1 * t.s(1) + c.g2 * t.s(2));
}

template <class Scalar>
Matrix3<Scalar> cartesian_jacobian_of(const GeneralCoefficients<Scalar>& c, const Trig3<Scalar>& t) {
  Matrix3<Scalar> J;
  for (int k = 0; k < 3; ++k) {
    J(0, k) = c.e(k);
    J(1, k) = -c.g(k) * t.s(k);
    J(2, k) = c.g(k) * t.c(k);
  }
  return J;
}
}  // namespace detail

/// The virtual-manipulator tip Z = sum_j g_j exp(i theta_j) as (X, Y) = (Re Z, Im Z) (derived).
template <class Scalar>
Vector2<Scalar> general_z(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta) {
  return detail::z_of(c, detail::trig3(theta));
}

namespace detail {
// The representative of w + 2 pi n closest to w_ref.
template <class Scalar>
Scalar unwrap_near(Scalar w, Scalar w_ref) {
  using std::floor;
  const Scalar two_pi = Scalar(2) * pi<Scalar>();
  return w + two_pi * floor((w_ref - w) / two_pi + Scalar(0.5));
}
}  // namespace detail

/// Eq. 8 (derived): u = e0 theta0 + e1 theta1 + e2 theta2, v = |Z|^2, w = arg Z in (-pi, pi].
/// Unchecked: at Z = 0 (possible only when rho_min = 0) w is atan2(0, 0) = 0 and meaningless.
template <class Scalar>
Vector3<Scalar> general_forward(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta) {
  using std::atan2;
  const Vector2<Scalar> z = general_z(c, theta);
  return Vector3<Scalar>(c.e0 * theta(0) + c.e1 * theta(1) + c.e2 * theta(2),  // u (derived)
                         z(0) * z(0) + z(1) * z(1),                            // v = |Z|^2 (derived)
                         atan2(z(1), z(0)));                                   // w = arg Z (derived)
}

/// Eq. 8 (derived), with w = arg Z taken as the branch closest to w_ref (arg is multivalued: passing the
/// previous sample's w keeps w continuous along a path).
template <class Scalar>
Vector3<Scalar> general_forward(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta, Scalar w_ref) {
  Vector3<Scalar> x = general_forward(c, theta);
  x(2) = detail::unwrap_near(x(2), w_ref);
  return x;
}

/// Relative size of |Z| below which w = arg Z is treated as undefined (ChartBoundary).
template <class Scalar>
Scalar chart_boundary_tolerance() {
  using std::sqrt;
  return sqrt(std::numeric_limits<Scalar>::epsilon());
}

namespace detail {
template <class Scalar>
Result<Vector3<Scalar>> forward_checked(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta,
                                        const Scalar* w_ref) {
  using std::isfinite;
  using std::sqrt;
  const auto c = general_coefficients(p);
  if (!c) return {{}, c.status};
  if (!all_finite(theta)) return make_error<Vector3<Scalar>>(ErrorCode::AngleNotFinite, "theta must be finite");
  if (w_ref && !isfinite(*w_ref))
    return make_error<Vector3<Scalar>>(ErrorCode::AngleNotFinite, "w_ref must be finite");
  Vector3<Scalar> x = general_forward(c.value, theta);
  if (!(sqrt(x(1)) > chart_boundary_tolerance<Scalar>() * c.value.rho_max))
    return make_error<Vector3<Scalar>>(ErrorCode::ChartBoundary,
                                       "|Z| is ~0 at this configuration: w = arg Z is undefined (chart boundary)");
  if (w_ref) x(2) = unwrap_near(x(2), *w_ref);
  return make_result(x);
}
}  // namespace detail

/// Checked forward transform (Eq. 8, derived) from parameters; w in (-pi, pi]. ChartBoundary when |Z| ~ 0.
template <class Scalar>
Result<Vector3<Scalar>> transform_forward_general(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta) {
  return detail::forward_checked<Scalar>(p, theta, nullptr);
}

/// Checked forward transform (Eq. 8, derived) with w the branch of arg Z closest to w_ref.
template <class Scalar>
Result<Vector3<Scalar>> transform_forward_general(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta,
                                                  Scalar w_ref) {
  return detail::forward_checked<Scalar>(p, theta, &w_ref);
}

/// Jacobian of (u, X, Y) = (sum e_k theta_k, Re Z, Im Z) (derived): rows e_k, -g_k sin theta_k, g_k cos theta_k.
/// Defined everywhere; det = e0 K12 sin(th2 - th1) + e1 K02 sin(th0 - th2) + e2 K01 sin(th1 - th0).
template <class Scalar>
Matrix3<Scalar> general_cartesian_jacobian(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta) {
  return detail::cartesian_jacobian_of(c, detail::trig3(theta));
}

/// Jacobian d(u, v, w)/dtheta (derived, docs/general_mount.md Sec. 3):
///   du/dth_k = e_k,  dv/dth_k = 2 g_k (Y cos th_k - X sin th_k),  dw/dth_k = g_k (X cos th_k + Y sin th_k) / |Z|^2.
/// det = -(P P' + Q Q' + R R') (Eqs. 9, 12) = 2 det(general_cartesian_jacobian). ChartBoundary when |Z| ~ 0.
template <class Scalar>
Result<Matrix3<Scalar>> general_jacobian(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Vector2<Scalar> z = general_z(c, theta);
  const Scalar v = z.squaredNorm();
  if (!(sqrt(v) > chart_boundary_tolerance<Scalar>() * c.rho_max))
    return make_error<Matrix3<Scalar>>(ErrorCode::ChartBoundary,
                                       "|Z| is ~0: dw/dtheta is undefined there (chart boundary)");
  Matrix3<Scalar> J;
  for (int k = 0; k < 3; ++k) {
    const Scalar ck = cos(theta(k)), sk = sin(theta(k));
    J(0, k) = c.e(k);
    J(1, k) = Scalar(2) * c.g(k) * (z(1) * ck - z(0) * sk);
    J(2, k) = c.g(k) * (z(0) * ck + z(1) * sk) / v;
  }
  return make_result(J);
}

namespace detail {
// Largest eigenvalue of a symmetric 3x3 matrix A, closed form (the trigonometric solution of the characteristic
// cubic): q = tr A / 3, B = A - q I, p = sqrt(tr(B^2) / 6), r = det(B / p) / 2 in [-1, 1],
// lambda_max = q + 2 p cos(acos(r) / 3). No iteration. Accuracy: relative eps where the two smaller eigenvalues
// coincide (r = 1, where cos is flat) or are apart; relative sqrt(eps) (1.5e-8 in double) where the two larger
// coincide (r = -1: acos has an infinite slope there).
template <class Scalar>
Scalar sym3_max_eigenvalue(const Matrix3<Scalar>& A) {
  using std::acos;
  using std::cos;
  using std::sqrt;
  const Scalar q = A.trace() / Scalar(3);
  Matrix3<Scalar> B = A;
  B.diagonal().array() -= q;
  const Scalar p2 = B.cwiseAbs2().sum() / Scalar(6);
  if (!(p2 > Scalar(0))) return q;  // A = q I
  const Scalar p = sqrt(p2);
  Scalar r = (B / p).determinant() / Scalar(2);
  r = r < Scalar(-1) ? Scalar(-1) : (r > Scalar(1) ? Scalar(1) : r);
  return q + Scalar(2) * p * cos(acos(r) / Scalar(3));
}

// The cofactor matrix of J, C.col(k) = J.col(k + 1) x J.col(k + 2) (indices mod 3); det J = J.col(0) . C.col(0).
template <class Scalar>
Matrix3<Scalar> cofactor_columns(const Matrix3<Scalar>& Js) {
  Matrix3<Scalar> C;
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    C(0, k) = Js(1, i) * Js(2, j) - Js(2, i) * Js(1, j);
    C(1, k) = Js(2, i) * Js(0, j) - Js(0, i) * Js(2, j);
    C(2, k) = Js(0, i) * Js(1, j) - Js(1, i) * Js(0, j);
  }
  return C;
}

// Inverse condition number sigma_min / sigma_max of a 3x3 matrix (0 when singular or not finite): a scale-free
// distance-to-fold measure when J is first scaled row-wise to dimensionless units. Closed form, no iteration (an
// SVD's sweeps have no iteration cap): with the cofactor matrix C (columns j1 x j2, j2 x j0, j0 x j1 of the columns
// j_k of J; its singular values are s1 s2, s1 s3, s2 s3), sigma_max = s1 = sqrt(lambda_max(J^T J)),
// s1 s2 = sqrt(lambda_max(C^T C)) and s3 = |det J| / (s1 s2), clamped to s2 (s3 <= s2). Unlike the smallest
// eigenvalue of J^T J (whose absolute error eps s1^2 would hide any s3 / s1 below sqrt(eps)), det J and C have
// absolute errors of a few eps s1^3 and eps s1^2, so the ratio's absolute error is a few eps (s1 / s2), plus a
// relative sqrt(eps) from sym3_max_eigenvalue where two singular values coincide. That is a few eps where only one
// singular value is small (a fold); where two are small (s2 / s1 = d) it is at most min(eps / d, d) <= 1.5e-8.
// Checked against Eigen's JacobiSVD in tests/cpp/test_general_transform.cpp.
template <class Scalar>
Scalar inverse_condition(const Matrix3<Scalar>& J) {
  using std::fabs;
  using std::sqrt;
  const Scalar m = J.cwiseAbs().maxCoeff();
  if (!(m > Scalar(0)) || !(m < std::numeric_limits<Scalar>::infinity())) return Scalar(0);  // zero, NaN or inf
  const Matrix3<Scalar> Js = J / m;  // the ratio is scale-free; no overflow in J^T J
  const Matrix3<Scalar> C = cofactor_columns(Js);
  const Scalar s1 = sqrt(sym3_max_eigenvalue(Matrix3<Scalar>(Js.transpose() * Js)));
  const Scalar s12 = sqrt(sym3_max_eigenvalue(Matrix3<Scalar>(C.transpose() * C)));
  if (!(s1 > Scalar(0)) || !(s12 > Scalar(0))) return Scalar(0);  // rank <= 1
  const Scalar s2_rel = s12 / (s1 * s1);  // s2 / s1
  Scalar ratio = fabs(Js.col(0).dot(C.col(0))) / (s1 * s12);
  if (ratio > s2_rel) ratio = s2_rel;
  if (!(ratio >= Scalar(0))) return Scalar(0);
  return ratio < Scalar(1) ? ratio : Scalar(1);
}

// inverse_condition(J) where it may be at most t (t >= 0); elsewhere, skipping the eigenvalues, the value
// t' = t + 2 (1e-6 t + cbrt(eps)) (cbrt(eps) = 6e-6 in double) once a cheap lower bound is seen to exceed t'. The
// bound: sigma_max = s1 <= |J|_F and s1 s2 <= |C|_F (C's singular values are s1 s2, s1 s3, s2 s3), so
// s3 / s1 = |det J| / (s1 (s1 s2)) >= |det J| / (|J|_F |C|_F), within a factor 3 of s3 / s1; tested as
// det^2 > t'^2 |J|_F^2 |C|_F^2 (no square root, no division; J unscaled where its largest entry m has m^9 normal,
// so that nothing over- or underflows; otherwise the exact ratio). The margin t' - t is far above the rounding errors
// of the bound (a few eps, relative) and of the exact ratio (per inverse_condition: a few eps / (s2 / s1) <= a few
// eps / bound, ~1e-10 absolute here, plus a relative sqrt(eps)), so t' <= the exact ratio and any comparison of the
// result with t (>, >=, <, <=) has the answer the exact ratio gives: callers deciding "above a threshold" or keeping
// a running minimum (t = the minimum so far) get what inverse_condition would give them, faster.
template <class Scalar>
Scalar inverse_condition_or_bound(const Matrix3<Scalar>& J, Scalar t) {
  using std::cbrt;
  static const Scalar cbrt_eps = cbrt(std::numeric_limits<Scalar>::epsilon());
  static const Scalar big = Scalar(1) / cbrt(cbrt(std::numeric_limits<Scalar>::min()));  // m^9 stays normal
  const Scalar tp = t + Scalar(2) * (Scalar(1e-6) * t + cbrt_eps);
  const Scalar m = J.cwiseAbs().maxCoeff();
  if (m > Scalar(1) / big && m < big) {
    const Matrix3<Scalar> C = cofactor_columns(J);
    const Scalar det = J.col(0).dot(C.col(0));
    if (det * det > tp * tp * (J.squaredNorm() * C.squaredNorm())) return tp;
  }
  return inverse_condition(J);
}

// J (= d(u, X, Y)/dtheta) scaled to dimensionless rows (u by sum |e_k|, X and Y by rho_max).
template <class Scalar>
Matrix3<Scalar> scale_cartesian_rows(const GeneralCoefficients<Scalar>& c, Matrix3<Scalar> J) {
  using std::fabs;
  J.row(0) /= (fabs(c.e0) + fabs(c.e1) + fabs(c.e2));
  J.row(1) /= c.rho_max;
  J.row(2) /= c.rho_max;
  return J;
}

// d(u, X, Y)/dtheta scaled to dimensionless rows (u by sum |e_k|, X and Y by rho_max).
template <class Scalar>
Matrix3<Scalar> scaled_cartesian_jacobian(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta) {
  return scale_cartesian_rows(c, general_cartesian_jacobian(c, theta));
}
}  // namespace detail

/// Distance of a configuration from the folds of the transform: sigma_min / sigma_max of the row-scaled
/// d(u, X, Y)/dtheta, in [0, 1]; 0 exactly on a fold (det d(u,v,w)/dtheta = 0, Eq. 12's PP' + QQ' + RR' = 0).
template <class Scalar>
Scalar general_fold_distance(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta) {
  return detail::inverse_condition(detail::scaled_cartesian_jacobian(c, theta));
}

namespace detail {
// general_fold_distance where it may be at most t, else a lower bound above t (inverse_condition_or_bound): for
// comparisons with t only.
template <class Scalar>
Scalar fold_distance_or_bound(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta, Scalar t) {
  return inverse_condition_or_bound(scaled_cartesian_jacobian(c, theta), t);
}
}  // namespace detail

/// Singularity threshold on general_fold_distance used by the rate and inverse solvers.
template <class Scalar>
Scalar general_singular_tolerance() {
  return Scalar(1e3) * std::numeric_limits<Scalar>::epsilon();
}

/// Joint rates from transform rates (derived): theta_dot = J^{-1} (u_dot, v_dot, w_dot), J = d(u, v, w)/dtheta.
/// ChartBoundary at |Z| ~ 0, SingularJacobian on a fold (det J ~ 0), AngleNotFinite for non-finite input.
template <class Scalar>
Result<Vector3<Scalar>> general_rates(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta,
                                      const Vector3<Scalar>& uvw_dot) {
  if (!detail::all_finite(theta) || !detail::all_finite(uvw_dot))
    return make_error<Vector3<Scalar>>(ErrorCode::AngleNotFinite, "theta and (u_dot, v_dot, w_dot) must be finite");
  const auto J = general_jacobian(c, theta);
  if (!J) return {{}, J.status};
  const Scalar tol = general_singular_tolerance<Scalar>();
  if (!(detail::fold_distance_or_bound(c, theta, tol) > tol))
    return make_error<Vector3<Scalar>>(ErrorCode::SingularJacobian,
                                       "d(u, v, w)/dtheta is singular here (a fold of the transform): rates undefined");
  return make_result(Vector3<Scalar>(J.value.partialPivLu().solve(uvw_dot)));
}

/// Largest GeneralInverseOptions::max_iterations accepted (ToleranceInvalid above).
constexpr int kMaxInverseIterations = 1000;
/// Largest max_substeps of general_track_path accepted (OptionInvalid above): 2047 inverses per sample at most.
constexpr int kMaxTrackSubsteps = 1024;

/// Default tolerance of the Newton inverse: 1e-13 in double, 64 eps for a shorter Scalar (float: 7.6e-6), which
/// it can reach.
template <class Scalar>
constexpr Scalar default_inverse_tolerance() {
  return sizeof(Scalar) >= sizeof(double) ? Scalar(1e-13) : Scalar(64) * std::numeric_limits<Scalar>::epsilon();
}

/// Options of the Newton inverse (checked by general_inverse: ToleranceInvalid).
template <class Scalar>
struct GeneralInverseOptions {
  int max_iterations = 60;  ///< Newton iterations before giving up, 1..kMaxInverseIterations
  Scalar tolerance = default_inverse_tolerance<Scalar>();  ///< on the scaled residual (u / sum|e_k|, Z / rho_max), infinity norm; finite, > 0
  Scalar max_step = Scalar(0.5);     ///< rad, finite, > 0; larger Newton steps are shortened (stay on the warm start's sheet)
  Scalar domain_slack = Scalar(1e-12);  ///< relative slack on v in [rho_min^2, rho_max^2]; finite, >= 0
};

namespace detail {
// J.partialPivLu().solve(b) for a 3x3 J, with Eigen 3.4's operations in its order (unblocked_lu: the first largest
// |pivot| of the column, the column below divided by it, the rank-1 update; then the transpositions, the unit-lower
// and the upper triangular solves, each row's sum left to right), so bit-identical, without its dynamic-size blocks.
template <class Scalar>
Vector3<Scalar> lu3_solve(Matrix3<Scalar> a, Vector3<Scalar> b) {
  using std::fabs;
  for (int k = 0; k < 2; ++k) {
    int p = k;
    Scalar best = fabs(a(k, k));
    for (int i = k + 1; i < 3; ++i)
      if (fabs(a(i, k)) > best) {
        best = fabs(a(i, k));
        p = i;
      }
    if (best != Scalar(0)) {
      if (p != k) {
        a.row(k).swap(a.row(p));
        const Scalar t = b(k);
        b(k) = b(p);
        b(p) = t;
      }
      for (int i = k + 1; i < 3; ++i) a(i, k) /= a(k, k);
    }
    for (int j = k + 1; j < 3; ++j)
      for (int i = k + 1; i < 3; ++i) a(i, j) -= a(i, k) * a(k, j);
  }
  b(1) -= a(1, 0) * b(0);
  b(2) -= a(2, 0) * b(0) + a(2, 1) * b(1);
  b(2) /= a(2, 2);
  b(1) -= a(1, 2) * b(2);
  b(1) /= a(1, 1);
  b(0) -= a(0, 1) * b(1) + a(0, 2) * b(2);
  b(0) /= a(0, 0);
  return b;
}

// A lower bound on |r(lambda)|, the residual (inverse_residual) of the Newton trial theta + lambda step, from the
// data at theta (its sines and cosines t, the scaled Jacobian J, the residual r): exactly (Taylor in lambda)
//   r(lambda) = r + lambda a + lambda^2 q + R3,  a = J step,  q = F''[step, step] / 2 (the u row is linear:
//   q = (0, -sum_k g_k cos th_k step_k^2, -sum_k g_k sin th_k step_k^2) / (2 sz)),
// |R3| <= lambda^3 m, m = (sqrt(2) / 6) sum_k g_k |step_k|^3 / sz (third derivatives of X, Y), less e for the rounding
// of r, a, q and of the trial's own residual (8 eps times the magnitudes summed in them). fails(lambda, f): the
// Armijo test |r(lambda)|^2 <= (1 - 1e-4 lambda) f, as general_inverse_trig evaluates it, provably fails.
template <class Scalar>
struct TrialBound {
  Vector3<Scalar> r = Vector3<Scalar>::Zero(), a = Vector3<Scalar>::Zero(), q = Vector3<Scalar>::Zero();
  Scalar m = 0, e = 0;
  TrialBound() = default;
  TrialBound(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& th, const Trig3<Scalar>& t,
             const Vector3<Scalar>& step, const Matrix3<Scalar>& J, const Vector3<Scalar>& r_, Scalar u,
             const Vector2<Scalar>& zt, Scalar su, Scalar sz)
      : r(r_), a(J * step) {
    using std::fabs;
    Scalar tu = fabs(u), tz = fabs(zt(0)) + fabs(zt(1)), et = 0, ea = 0;
    for (int k = 0; k < 3; ++k) {
      const Scalar gk = c.g(k) / sz, ek = fabs(c.e(k)) / su, sk = step(k), sk2 = sk * sk;
      q(1) -= gk * t.c(k) * sk2 / Scalar(2);
      q(2) -= gk * t.s(k) * sk2 / Scalar(2);
      m += gk * fabs(sk) * sk2;
      tu += fabs(c.e(k) * th(k));
      tz += c.g(k);
      et += (ek + Scalar(2) * gk) * (fabs(th(k)) + fabs(sk));
      ea += (ek + Scalar(2) * gk) * (fabs(sk) + sk2);
    }
    m *= Scalar(0.2357022603955159);  // sqrt(2) / 6: two rows
    e = Scalar(8) * std::numeric_limits<Scalar>::epsilon() * (Scalar(2) * (tu / su + tz / sz + Scalar(1)) + et + ea);
  }
  /// The lower bound on |r(lambda)| (may be negative), lambda in (0, 1].
  Scalar lower(Scalar lambda) const {
    return (r + lambda * a + lambda * lambda * q).norm() - lambda * lambda * lambda * m - e;
  }
  bool fails(Scalar lambda, Scalar f) const {
    const Scalar lb = lower(lambda);
    const Scalar thr = (Scalar(1) - Scalar(1e-4) * lambda) * f;  // as in general_inverse_trig
    return lb > Scalar(0) && lb * lb * (Scalar(1) - Scalar(16) * std::numeric_limits<Scalar>::epsilon()) > thr;
  }
};

template <class Scalar>
Vector3<Scalar> inverse_residual(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>& theta,
                                 const Trig3<Scalar>& t, Scalar u, const Vector2<Scalar>& z_target, Scalar su,
                                 Scalar sz) {
  const Vector2<Scalar> z = z_of(c, t);
  return Vector3<Scalar>((c.e0 * theta(0) + c.e1 * theta(1) + c.e2 * theta(2) - u) / su, (z(0) - z_target(0)) / sz,
                         (z(1) - z_target(1)) / sz);
}
}  // namespace detail

/// Inverse of the derived transform (docs/general_mount.md Sec. 4): solve Z(theta) = sqrt(v) e^{i w},
/// sum_k e_k theta_k = u by damped Newton (backtracking on the residual norm, step length capped), written in the
/// Cartesian form (u, Re Z, Im Z) so that it stays smooth at Z = 0. Warm start from theta_guess (the previous sample of
/// a path): the solution found is the one on the guess's sheet. Errors: AngleNotFinite, InverseOutOfDomain
/// (v outside [rho_min^2, rho_max^2]), SingularJacobian (Newton met a fold), NoConvergence. Never returns NaN.
template <class Scalar>
Result<Vector3<Scalar>> general_inverse(const GeneralCoefficients<Scalar>& c, Scalar u, Scalar v, Scalar w,
                                        const Vector3<Scalar>& theta_guess,
                                        const GeneralInverseOptions<Scalar>& opt = GeneralInverseOptions<Scalar>{});

namespace detail {
// general_inverse with the sines and cosines of theta_guess given (guess_trig, or nullptr: computed) and those of the
// solution returned in *trig_out (on success), for a continuation that needs them next (the same operations, so
// bit-identical results). own_lu (the reachable set's probes): the Newton step by lu3_solve instead of Eigen's
// PartialPivLU (bit-identical unless the compiler contracts a * b + c into an FMA, which may differ between the two).
template <class Scalar>
Result<Vector3<Scalar>> general_inverse_trig(const GeneralCoefficients<Scalar>& c, Scalar u, Scalar v, Scalar w,
                                             const Vector3<Scalar>& theta_guess, const Trig3<Scalar>* guess_trig,
                                             const GeneralInverseOptions<Scalar>& opt, Trig3<Scalar>* trig_out,
                                             bool own_lu = false) {
  using std::cos;
  using std::fabs;
  using std::isfinite;
  using std::sin;
  using std::sqrt;
  using V3 = Vector3<Scalar>;
  if (!isfinite(u) || !isfinite(v) || !isfinite(w))
    return make_error<V3>(ErrorCode::AngleNotFinite, "u, v and w must be finite");
  if (!detail::all_finite(theta_guess))
    return make_error<V3>(ErrorCode::AngleNotFinite, "theta_guess must be finite");
  if (opt.max_iterations < 1 || opt.max_iterations > kMaxInverseIterations || !(opt.tolerance > Scalar(0)) ||
      !isfinite(opt.tolerance) || !(opt.max_step > Scalar(0)) || !isfinite(opt.max_step) ||
      !(opt.domain_slack >= Scalar(0)) || !isfinite(opt.domain_slack))
    return make_error<V3>(ErrorCode::ToleranceInvalid,
                          "GeneralInverseOptions: max_iterations must be in [1, 1000], tolerance and max_step finite "
                          "and > 0, domain_slack finite and >= 0");
  const Scalar vmax = c.v_max(), slack = opt.domain_slack * vmax;
  if (v < c.v_min() - slack || v > vmax + slack)
    return make_error<V3>(ErrorCode::InverseOutOfDomain,
                          "v is outside [rho_min^2, rho_max^2]: no configuration has |Z|^2 = v");
  const Scalar vc = v < Scalar(0) ? Scalar(0) : v;
  const Scalar rho = sqrt(vc);
  const Vector2<Scalar> zt(rho * cos(w), rho * sin(w));
  const Scalar su = fabs(c.e0) + fabs(c.e1) + fabs(c.e2);
  const Scalar sz = c.rho_max;
  V3 th = theta_guess;
  detail::Trig3<Scalar> tr = guess_trig ? *guess_trig : detail::trig3(th);  // of th, for its residual and Jacobian
  auto done = [&] {
    if (trig_out) *trig_out = tr;
    return make_result(th);
  };
  V3 r = detail::inverse_residual(c, th, tr, u, zt, su, sz);
  Scalar f = r.squaredNorm();
  for (int it = 0; it < opt.max_iterations; ++it) {
    FFPLAN_WORK_HOOK();
    if (r.cwiseAbs().maxCoeff() <= opt.tolerance) return done();
    Matrix3<Scalar> J = detail::cartesian_jacobian_of(c, tr);
    J.row(0) /= su;
    J.row(1) /= sz;
    J.row(2) /= sz;
    if (!(detail::inverse_condition_or_bound(J, general_singular_tolerance<Scalar>()) >
          general_singular_tolerance<Scalar>()))
      return make_error<V3>(ErrorCode::SingularJacobian,
                            "Newton inverse met a singular Jacobian (a fold of the transform): no local solution branch");
    V3 step = own_lu ? detail::lu3_solve(J, V3(-r)) : V3(J.partialPivLu().solve(-r));
    const Scalar sn = step.cwiseAbs().maxCoeff();
    if (!isfinite(sn)) return make_error<V3>(ErrorCode::SingularJacobian, "Newton step is not finite");
    if (sn > opt.max_step) step *= opt.max_step / sn;
    // Backtracking: accept the first step length that decreases |r|^2 (Armijo with a small constant). After the full
    // step fails, a trial that TrialBound proves to fail is not evaluated (the same step is accepted).
    Scalar lambda = Scalar(1);
    bool accepted = false;
    detail::TrialBound<Scalar> bound;
    for (int ls = 0; ls < 40; ++ls) {
      FFPLAN_WORK_HOOK();
      if (ls == 1) bound = detail::TrialBound<Scalar>(c, th, tr, step, J, r, u, zt, su, sz);
      if (ls >= 1 && bound.fails(lambda, f)) {
        lambda /= Scalar(2);
        continue;
      }
      const V3 trial = th + lambda * step;
      const detail::Trig3<Scalar> tt = detail::trig3(trial);
      const V3 rt = detail::inverse_residual(c, trial, tt, u, zt, su, sz);
      const Scalar ft = rt.squaredNorm();
      if (ft <= (Scalar(1) - Scalar(1e-4) * lambda) * f || ft == Scalar(0)) {
        th = trial;
        tr = tt;
        r = rt;
        f = ft;
        accepted = true;
        break;
      }
      lambda /= Scalar(2);
    }
    if (!accepted) {
      if (r.cwiseAbs().maxCoeff() <= Scalar(100) * opt.tolerance) return done();  // at round-off level
      return make_error<V3>(ErrorCode::NoConvergence,
                            "Newton inverse stalled (no descent step): (u, v, w) is not reached from this start");
    }
  }
  if (r.cwiseAbs().maxCoeff() <= opt.tolerance) return done();
  return make_error<V3>(ErrorCode::NoConvergence, "Newton inverse did not converge within max_iterations");
}
}  // namespace detail

template <class Scalar>
Result<Vector3<Scalar>> general_inverse(const GeneralCoefficients<Scalar>& c, Scalar u, Scalar v, Scalar w,
                                        const Vector3<Scalar>& theta_guess, const GeneralInverseOptions<Scalar>& opt) {
  return detail::general_inverse_trig(c, u, v, w, theta_guess, static_cast<const detail::Trig3<Scalar>*>(nullptr),
                                      opt, static_cast<detail::Trig3<Scalar>*>(nullptr));
}


/// Outcome of tracking a path.
template <class Scalar>
struct TrackInfo {
  int solved = 0;        ///< number of samples solved (== n on success; index of the failing sample otherwise)
  Scalar max_jump = 0;   ///< largest |theta_k - theta_{k-1}|_inf between consecutive samples, rad
  Scalar min_fold_distance = 1;  ///< smallest general_fold_distance met along the path
};

namespace detail {
// general_track_path; own_lu as for general_inverse_trig.
template <class Scalar>
Result<TrackInfo<Scalar>> track_path(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>* uvw, int n,
                                     const Vector3<Scalar>& theta_start, Vector3<Scalar>* theta_out,
                                     const GeneralInverseOptions<Scalar>& opt, int max_substeps, Scalar max_jump,
                                     bool own_lu) {
  using std::fabs;
  using Out = Result<TrackInfo<Scalar>>;
  TrackInfo<Scalar> info;
  if (n <= 0 || !uvw || !theta_out)
    return make_error<TrackInfo<Scalar>>(ErrorCode::BoundsInvalid, "path must have n > 0 samples and output storage");
  if (max_substeps < 1 || max_substeps > kMaxTrackSubsteps)
    return make_error<TrackInfo<Scalar>>(ErrorCode::OptionInvalid, "max_substeps must be in [1, 1024]");
  if (!(max_jump > Scalar(0)) || !(max_jump < std::numeric_limits<Scalar>::infinity()))
    return make_error<TrackInfo<Scalar>>(ErrorCode::ToleranceInvalid, "max_jump must be finite and > 0 rad");
  Vector3<Scalar> prev = theta_start;
  detail::Trig3<Scalar> prev_trig = detail::trig3(prev), th_trig;  // sines and cosines of prev and th, reused
  Vector3<Scalar> prev_target = uvw[0];
  Scalar prev_det = detail::cartesian_jacobian_of(c, prev_trig).determinant();
  for (int k = 0; k < n; ++k) {
    Result<Vector3<Scalar>> sol;
    for (int nsub = 1; nsub <= max_substeps; nsub *= 2) {  // 1 + 2 + ... <= 2 max_substeps - 1 inverses (no overflow)
      Vector3<Scalar> th = prev;
      th_trig = prev_trig;
      bool ok = true;
      for (int s = 1; s <= nsub && ok; ++s) {
        const Vector3<Scalar> tgt =
            (k == 0) ? uvw[0] : Vector3<Scalar>(prev_target + (uvw[k] - prev_target) * (Scalar(s) / Scalar(nsub)));
        sol = detail::general_inverse_trig(c, tgt(0), tgt(1), tgt(2), th, &th_trig, opt, &th_trig, own_lu);
        ok = sol.ok();
        if (ok) th = sol.value;
        if (!ok && (sol.code() == ErrorCode::InverseOutOfDomain || sol.code() == ErrorCode::AngleNotFinite)) {
          info.solved = k;
          return Out{info, sol.status};
        }
      }
      if (ok) {
        sol.value = th;
        break;
      }
      if (k == 0) break;
    }
    if (!sol) {
      info.solved = k;
      return Out{info, sol.status};
    }
    const Matrix3<Scalar> Jc = detail::cartesian_jacobian_of(c, th_trig);  // th_trig: of sol.value
    const Scalar det = Jc.determinant();
    if ((det > Scalar(0)) != (prev_det > Scalar(0)) && k > 0) {
      info.solved = k;
      return Out{info, Status::error(ErrorCode::SingularJacobian,
                                     "the path crosses a fold of the transform (det d(u,v,w)/dtheta changed sign)")};
    }
    // The running minimum, as with general_fold_distance (the exact ratio only where it can be lower).
    const Scalar fd = detail::inverse_condition_or_bound(detail::scale_cartesian_rows(c, Jc), info.min_fold_distance);
    if (fd < info.min_fold_distance) info.min_fold_distance = fd;
    if (k > 0) {
      const Scalar jump = (sol.value - prev).cwiseAbs().maxCoeff();
      if (jump > info.max_jump) info.max_jump = jump;
      if (jump > max_jump) {
        info.solved = k;
        return Out{info, Status::error(ErrorCode::NoConvergence,
                                       "continuation jumped more than max_jump between samples (the path left the sheet"
                                       " of the previous sample, or the samples are too far apart)")};
      }
    }
    theta_out[k] = sol.value;
    prev = sol.value;
    prev_trig = th_trig;
    prev_target = uvw[k];
    prev_det = det;
    info.solved = k + 1;
  }
  return make_result(info);
}
}  // namespace detail

/// Inverse along a path by continuation (derived, docs/general_mount.md Sec. 4): sample k is solved by
/// general_inverse warm-started from sample k-1 (sample 0 from theta_start); a sample whose Newton fails is retried
/// through up to `max_substeps` evenly spaced intermediate targets. The path is rejected with SingularJacobian if
/// det d(u, X, Y)/dtheta changes sign between samples (the continuation jumped across a fold to the other sheet).
/// A sample more than max_jump (rad, infinity norm) away from its predecessor is rejected with NoConvergence.
/// theta_out must hold n entries. On failure info.solved is the index of the failing sample. OptionInvalid for
/// max_substeps outside [1, kMaxTrackSubsteps], ToleranceInvalid for a max_jump that is not finite and > 0 (and for
/// invalid opt, from general_inverse).
template <class Scalar>
Result<TrackInfo<Scalar>> general_track_path(const GeneralCoefficients<Scalar>& c, const Vector3<Scalar>* uvw, int n,
                                             const Vector3<Scalar>& theta_start, Vector3<Scalar>* theta_out,
                                             const GeneralInverseOptions<Scalar>& opt = GeneralInverseOptions<Scalar>{},
                                             int max_substeps = 16, Scalar max_jump = Scalar(0.5)) {
  return detail::track_path(c, uvw, n, theta_start, theta_out, opt, max_substeps, max_jump, false);
}

}  // namespace ffplan
