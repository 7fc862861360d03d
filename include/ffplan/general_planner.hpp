// ffplan: planning for an arm mounted anywhere on the spacecraft (r_0 >= 0), with the derived transform of
// ffplan/general_transform.hpp (u = sum_k e_k theta_k, v = |Z|^2, w = arg Z; docs/general_mount.md).
//
// 1. Analytic route (plan_general): the polynomial scheme of Eqs. 17, 28-30 carried over: w = f(t) the quintic
//    rest-to-rest law, u = g(w) the Hermite + bump polynomial of planner.hpp (detail::g_in_s), v = -g'(w) (Eq. 17c).
//    Exact: v(w) strictly inside (rho_min^2, rho_max^2) on the whole path (range_on). Checked numerically: the
//    joint path, by Newton continuation on a fixed grid of kGeneralKnots knots in s (no fold crossed: the sign of
//    det d(u, X, Y)/dtheta is kept; and the continuation must end at theta_fin, not at another solution).
// 2. Reachability (b4_interval_general, reachable_attitudes_general): the v-domain condition with CM machinery
//    (h = (v - v_mid) / v_half, |h| < 1: detail::b_slice), then the fold / sheet conditions checked on the result.
// 3. Numeric fallback (plan_numeric): q(t) = quintic + shape terms, theta_0(T) by Gauss-Legendre quadrature of
//    Eq. 3, minimum-norm Gauss-Newton for theta_0(T) = theta_0_fin. Works for any r_0 and any goal it can reach.
// Header-only, Eigen only, fixed-size storage, no heap, no exceptions.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "ffplan/dynamics.hpp"
#include "ffplan/general_transform.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/polynomial.hpp"
#include "ffplan/reachability.hpp"
#include "ffplan/status.hpp"

namespace ffplan {

/// Which route made a GeneralPlan.
enum class PlanMethod : int {
  Analytic = 0,  ///< the (u, v, w) polynomial planner (plan_general)
  Numeric = 1,   ///< the shape-optimised joint path (plan_numeric)
};

constexpr const char* to_string(PlanMethod m) { return m == PlanMethod::Analytic ? "analytic" : "numeric"; }

/// Number of stored knots of a GeneralPlan (continuation grid in s for Analytic, time grid for Numeric).
constexpr int kGeneralKnots = 256;
/// Most free shape coefficients per joint of the numeric planner (Legendre degrees 0..3).
constexpr int kNumericMaxShape = 4;
/// |theta_end - theta_fin|_inf above which the continuation is said to have landed on another solution, rad.
constexpr double kSheetTolerance = 1e-8;
/// Knot intervals whose fold distance (general_fold_distance) falls below kFoldRefineBelow are re-checked on
/// kFoldRefine sub-intervals.
constexpr double kFoldRefineBelow = 0.05;
constexpr int kFoldRefine = 32;

/// A planned rest-to-rest maneuver for any mount point. Plain data (about 7 kB): copy, store, evaluate anywhere.
template <class Scalar>
struct GeneralPlan {
  bool valid = false;  ///< true once made by a planner (a default-constructed plan is not evaluable)
  PlanMethod method = PlanMethod::Analytic;
  SystemParams<Scalar> params;
  GeneralCoefficients<Scalar> c{};  ///< transform constants (valid when has_transform)
  bool has_transform = false;
  InertiaConstants<Scalar> k{};
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< absolute (theta_0, theta_1, theta_2) at t = 0
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< requested goal at t = T
  Scalar T = Scalar(1);

  // --- Analytic route ---
  Scalar w_in = 0, w_fin = 0, u_in = 0, u_fin = 0, v_in = 0, v_fin = 0;  ///< end values of the transform
  int w_turns = 0;          ///< extra turns of w added to the representative of arg Z_fin nearest w_in
  Scalar shape[kMaxShape] = {};  ///< shape[0] = b4 (coefficient of (w - w_in)^2 (w - w_fin)^2 in u(w))
  int n_shape = 1;
  PlanPoly<Scalar> g_s;     ///< u as a polynomial in s = (w - w_in) / (w_fin - w_in)
  PlanPoly<Scalar> v_s;     ///< v = -du/dw in s
  PlanPoly<Scalar> h_s;     ///< h = (v - v_mid) / v_half in s (|h| < 1 <=> v in the open annulus)
  Range<Scalar> v_range{};  ///< exact min / max of v on the path; arg_min / arg_max are w values
  Scalar v_mid = 0, v_half = 0;
  int det_sign = 1;              ///< sign of det d(u, X, Y)/dtheta on the sheet followed
  Scalar min_fold_distance = 1;  ///< smallest general_fold_distance at the knots
  Scalar max_knot_jump = 0;      ///< largest |theta_k - theta_{k-1}|_inf between knots, rad
  Scalar end_mismatch = 0;       ///< |theta(knot K-1) - theta_fin|_inf, rad

  // --- Numeric route ---
  int n_numeric = 0;                                ///< shape terms per joint
  Scalar coef[2][kNumericMaxShape] = {};            ///< c_ij, rad (basis 64 s^3 (1-s)^3 P_j(2s - 1))
  Scalar residual = 0;                              ///< theta_0(T) - theta_0_fin from the quadrature, rad
  int iterations = 0;

  /// theta at the knots: s_k = k / (K - 1) (Analytic: s = (w - w_in)/dw; Numeric: s = t / T).
  Vector3<Scalar> knots[kGeneralKnots];

  Scalar b4() const { return shape[0]; }
  /// The timing law: quintic for the analytic route (Eq. 17a), linear for the numeric one (its joint path in
  /// s = t / T starts and ends at rest by construction).
  TimingLaw<Scalar> timing() const {
    return TimingLaw<Scalar>{method == PlanMethod::Numeric ? TimingKind::Linear : TimingKind::Quintic, T};
  }
  /// min over the path of 1 - |h|: how far v stays from the annulus edges (Analytic only).
  Scalar margin() const {
    using std::fabs;
    const Scalar a = fabs((v_range.min - v_mid) / v_half), b = fabs((v_range.max - v_mid) / v_half);
    return Scalar(1) - (a > b ? a : b);
  }
};

namespace detail {

template <class Scalar>
Status general_common_checks(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                             const Vector3<Scalar>& theta_fin, Scalar T) {
  using std::isfinite;
  const Status sp = params.validate();
  if (!sp) return sp;
  if (!isfinite(T) || !(T > Scalar(0)))
    return Status::error(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  if (!(T >= Scalar(kMinDuration) && T <= Scalar(kMaxDuration)))
    return Status::error(ErrorCode::DurationInvalid, "duration T must be in [1e-6, 1e9] s");
  if (!all_finite(theta_in)) return Status::error(ErrorCode::AngleNotFinite, "theta_in must be finite");
  if (!all_finite(theta_fin)) return Status::error(ErrorCode::AngleNotFinite, "theta_fin must be finite");
  if (!angles_in_range(theta_in)) return Status::error(ErrorCode::AngleOutOfRange, "theta_in must be within +-1e4 rad");
  if (!angles_in_range(theta_fin))
    return Status::error(ErrorCode::AngleOutOfRange, "theta_fin must be within +-1e4 rad");
  return Status::success();
}

// Stage 1 of the analytic plan: every check up to and including the exact v-domain test; fills the polynomials.
// On HOutOfRange the plan's polynomials and v_range are filled (diagnostics, reachability).
template <class Scalar>
Status general_setup(GeneralPlan<Scalar>& pl, const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                     const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e, int n_e, int w_turns) {
  using std::fabs;
  using std::isfinite;
  using std::sqrt;
  const auto cr = general_coefficients(params);
  if (!cr) return cr.status;
  const Status sc = general_common_checks(params, theta_in, theta_fin, T);
  if (!sc) return sc;
  if (n_e < 1 || n_e > kMaxShape)
    return Status::error(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11 (1..8 free coefficients)");
  for (int i = 0; i < n_e; ++i)
    if (!isfinite(e[i])) return Status::error(ErrorCode::ShapeNotFinite, "b4 (free shape coefficient) must be finite");
  if (w_turns < -1000 || w_turns > 1000)
    return Status::error(ErrorCode::AngleOutOfRange, "w_turns must be within +-1000");
  pl.method = PlanMethod::Analytic;
  pl.params = params;
  pl.c = cr.value;
  pl.has_transform = true;
  pl.k = inertia_constants(params);
  pl.theta_in = theta_in;
  pl.theta_fin = theta_fin;
  pl.T = T;
  pl.n_shape = n_e;
  pl.w_turns = w_turns;
  for (int i = 0; i < kMaxShape; ++i) pl.shape[i] = i < n_e ? e[i] : Scalar(0);
  const GeneralCoefficients<Scalar>& c = pl.c;
  const Scalar ztol = chart_boundary_tolerance<Scalar>() * c.rho_max;
  if (!(sqrt(general_z(c, theta_in).squaredNorm()) > ztol) || !(sqrt(general_z(c, theta_fin).squaredNorm()) > ztol))
    return Status::error(ErrorCode::ChartBoundary,
                         "|Z| ~ 0 at the start or the goal: w = arg Z is undefined there (chart boundary)");
  if (!(general_fold_distance(c, theta_in) > general_singular_tolerance<Scalar>()) ||
      !(general_fold_distance(c, theta_fin) > general_singular_tolerance<Scalar>()))
    return Status::error(ErrorCode::SingularEndpoint,
                         "the start or the goal lies on a fold of the transform (det d(u,v,w)/dtheta = 0): the "
                         "sheet is undefined there");
  const Scalar det_in = general_cartesian_jacobian(c, theta_in).determinant();
  const Scalar det_fin = general_cartesian_jacobian(c, theta_fin).determinant();
  pl.det_sign = det_in > Scalar(0) ? 1 : -1;
  if ((det_fin > Scalar(0)) != (det_in > Scalar(0)))
    return Status::error(ErrorCode::DifferentBranches,
                         "start and goal lie on different sheets of the transform (det d(u,v,w)/dtheta has opposite "
                         "signs): every joint path between them crosses a fold");
  const Vector3<Scalar> a = general_forward(c, theta_in);
  // w_fin: the representative of arg Z(theta_fin) closest to w_in, plus w_turns full turns.
  const Vector3<Scalar> b = general_forward(c, theta_fin, a(2));
  pl.u_in = a(0);
  pl.v_in = a(1);
  pl.w_in = a(2);
  pl.u_fin = b(0);
  pl.v_fin = b(1);
  pl.w_fin = b(2) + Scalar(2) * pi<Scalar>() * Scalar(w_turns);
  const Scalar dw = pl.w_fin - pl.w_in;
  if (!(fabs(dw) >= Scalar(kMinJointTravel)))
    return Status::error(ErrorCode::JointDoesNotMove,
                         "arg Z of the start and the goal differ by less than 1e-9 rad (and w_turns = 0): w = arg Z "
                         "must move for the polynomial planner");
  // Eqs. 28, 30 (Hermite + bump), built relative to u_in with u_fin - u_in from angle differences.
  const Vector3<Scalar> dth = theta_fin - theta_in;
  pl.g_s = g_in_s(c.e0 * dth(0) + c.e1 * dth(1) + c.e2 * dth(2), -pl.v_in * dw, -pl.v_fin * dw, dw, e, n_e);
  pl.g_s.c[0] += pl.u_in;
  pl.v_s = pl.g_s.derivative();                                      // Eq. 17c: v = -dg/dw = -(dg/ds) / dw
  for (int i = 0; i < pl.v_s.n; ++i) pl.v_s.c[i] *= Scalar(-1) / dw;
  pl.v_mid = (c.v_max() + c.v_min()) / Scalar(2);
  pl.v_half = (c.v_max() - c.v_min()) / Scalar(2);
  pl.h_s = pl.v_s;
  for (int i = 0; i < pl.h_s.n; ++i) pl.h_s.c[i] /= pl.v_half;
  pl.h_s.c[0] -= pl.v_mid / pl.v_half;
  Range<Scalar> r = range_on(pl.v_s, Scalar(0), Scalar(1));  // exact: end points and roots of v'
  r.arg_min = pl.w_in + dw * r.arg_min;
  r.arg_max = pl.w_in + dw * r.arg_max;
  pl.v_range = r;
  if (!(r.min > c.v_min()) || !(r.max < c.v_max()))
    return Status::error(ErrorCode::HOutOfRange,
                         "v(w) = -du/dw leaves the open annulus (rho_min^2, rho_max^2) on the path: no configuration "
                         "has |Z|^2 = v there; see the b4 interval and the reachable attitudes of this goal");
  return Status::success();
}

// Stage 2: the joint path by Newton continuation on the fixed knot grid, from theta_in.
template <class Scalar>
Status general_continue(GeneralPlan<Scalar>& pl) {
  const Scalar dw = pl.w_fin - pl.w_in;
  Vector3<Scalar> uvw[kGeneralKnots];
  for (int i = 0; i < kGeneralKnots; ++i) {
    const Scalar s = Scalar(i) / Scalar(kGeneralKnots - 1);
    uvw[i] = Vector3<Scalar>(pl.g_s(s), pl.v_s(s), pl.w_in + dw * s);
  }
  const auto tr = general_track_path(pl.c, uvw, kGeneralKnots, pl.theta_in, pl.knots);
  pl.min_fold_distance = tr.value.min_fold_distance;
  pl.max_knot_jump = tr.value.max_jump;
  if (!tr) {
    if (tr.code() == ErrorCode::SingularJacobian)
      return Status::error(ErrorCode::SingularJacobian,
                           "the joint path would cross a fold of the transform (det d(u,v,w)/dtheta changes sign or "
                           "Newton meets a singular Jacobian): the (u, v, w) path has no continuous preimage on the "
                           "start's sheet");
    // With sub-stepping on a smooth path, a Newton failure means there is no solution near the previous knot: the
    // (u, v, w) path has left the image of the start's sheet, i.e. it crosses the fold image.
    return Status::error(ErrorCode::SingularJacobian,
                         "Newton continuation found no solution near the previous knot: the (u, v, w) path leaves the "
                         "image of the start's sheet (it crosses a fold of the transform)");
  }
  // Between knots near a fold the (u, v, w) path can graze the fold image (no preimage on a short stretch that the
  // knots miss). Where a knot interval comes close to a fold, re-check it on kFoldRefine sub-points by continuation.
  Scalar fd_prev = general_fold_distance(pl.c, pl.knots[0]);
  for (int k = 0; k + 1 < kGeneralKnots; ++k) {
    const Scalar fd_next = general_fold_distance(pl.c, pl.knots[k + 1]);
    if ((fd_prev < fd_next ? fd_prev : fd_next) < Scalar(kFoldRefineBelow)) {
      Vector3<Scalar> th = pl.knots[k];
      for (int j = 1; j < kFoldRefine; ++j) {
        const Scalar s = (Scalar(k) + Scalar(j) / Scalar(kFoldRefine)) / Scalar(kGeneralKnots - 1);
        const auto sol = general_inverse(pl.c, pl.g_s(s), pl.v_s(s), pl.w_in + dw * s, th);
        const bool same_sheet =
            sol.ok() && (general_cartesian_jacobian(pl.c, sol.value).determinant() > Scalar(0) ? 1 : -1) == pl.det_sign;
        if (!same_sheet)
          return Status::error(ErrorCode::SingularJacobian,
                               "the (u, v, w) path grazes a fold of the transform between two knots (no solution on the "
                               "start's sheet there)");
        th = sol.value;
        const Scalar fd = general_fold_distance(pl.c, th);
        if (fd < pl.min_fold_distance) pl.min_fold_distance = fd;
      }
    }
    fd_prev = fd_next;
  }
  pl.end_mismatch = (pl.knots[kGeneralKnots - 1] - pl.theta_fin).cwiseAbs().maxCoeff();
  if (!(pl.end_mismatch <= Scalar(kSheetTolerance)))
    return Status::error(ErrorCode::GoalOnOtherSheet,
                         "the continuation from theta_in ends at another configuration with the goal's (u, v, w): "
                         "the goal is not reachable with this shape on this sheet");
  pl.knots[kGeneralKnots - 1] = pl.theta_fin;  // equal to within kSheetTolerance; exact end value
  pl.valid = true;
  return Status::success();
}

}  // namespace detail

/// What a general-mount planner found on its way, success or not (the explicit diagnostics of a refusal).
template <class Scalar>
struct GeneralDiagnostics {
  bool has_v_range = false;     ///< v_range was computed (the path got as far as the v-domain test)
  Range<Scalar> v_range{};      ///< exact min / max of v on the path; arg_min / arg_max are w values
  Scalar v_min = 0, v_max = 0;  ///< the open annulus (rho_min^2, rho_max^2) v must stay in
  Scalar min_fold_distance = 1; ///< smallest general_fold_distance met by the continuation
  Scalar end_mismatch = 0;      ///< |theta(end of continuation) - theta_fin|_inf, rad
  Scalar residual = 0;          ///< numeric planner: theta_0(T) - theta_0_fin, rad
  int iterations = 0;           ///< numeric planner: Gauss-Newton iterations
};

// The polynomial planner (Eqs. 17, 28-30) for any mount point, with the derived transform. e[0..n_e) are the free
// shape coefficients (e[0] = b4); w_fin is the representative of arg Z(theta_fin) closest to w_in = arg Z(theta_in)
// in (-pi, pi], plus 2 pi w_turns. A failed Result carries no plan; what the planner found is written to *diag.
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_general_with_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                                    const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e,
                                                    int n_e, int w_turns = 0,
                                                    GeneralDiagnostics<Scalar>* diag = nullptr) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  Result<GeneralPlan<Scalar>> out;
  out.status = detail::general_setup(out.value, params, theta_in, theta_fin, T, e, n_e, w_turns);
  if (out.status || out.code() == ErrorCode::HOutOfRange) {
    if (diag) {
      diag->has_v_range = true;
      diag->v_range = out.value.v_range;
      diag->v_min = out.value.c.v_min();
      diag->v_max = out.value.c.v_max();
    }
  }
  if (out.status) out.status = detail::general_continue(out.value);
  if (out.status) out.status = detail::check_endpoints(out.value);
  if (diag && out.value.has_transform) {
    diag->min_fold_distance = out.value.min_fold_distance;
    diag->end_mismatch = out.value.end_mismatch;
  }
  if (!out.status) out.value = GeneralPlan<Scalar>{};
  return out;
}

/// plan_general_with_shape with the quartic's single free coefficient b4 (the paper's u(w) of degree 4).
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_general(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                         const Vector3<Scalar>& theta_fin, Scalar T, Scalar b4 = Scalar(0),
                                         int w_turns = 0) {
  return plan_general_with_shape(params, theta_in, theta_fin, T, &b4, 1, w_turns);
}

namespace detail {

// (a1, a2) = ((D1 + D2) / D, D2 / D) of Eq. 3 (theta0_dot = -(a1 q1_dot + a2 q2_dot)) and da(r, i) = d a_r / d q_i.
template <class Scalar>
void eq3_coefficients(const InertiaConstants<Scalar>& k, const Vector2<Scalar>& q, Vector2<Scalar>& a,
                      Matrix2<Scalar>& da) {
  using std::cos;
  using std::sin;
  const Scalar c1 = cos(q(0)), c12 = cos(q(0) + q(1)), c2 = cos(q(1));
  const Scalar s1 = sin(q(0)), s12 = sin(q(0) + q(1)), s2 = sin(q(1));
  const Scalar d01 = k.k01 * c1, d02 = k.k02 * c12, d12 = k.k12 * c2;
  const Scalar S = k.d11 + k.d22 + d01 + d02 + Scalar(2) * d12;  // D1 + D2 (Appendix A)
  const Scalar D2 = k.d22 + d02 + d12;
  const Scalar D = k.d00 + k.d11 + k.d22 + Scalar(2) * (d01 + d02 + d12);
  const Scalar dd01[2] = {-k.k01 * s1, Scalar(0)};
  const Scalar dd02[2] = {-k.k02 * s12, -k.k02 * s12};
  const Scalar dd12[2] = {Scalar(0), -k.k12 * s2};
  a << S / D, D2 / D;
  for (int i = 0; i < 2; ++i) {
    const Scalar dS = dd01[i] + dd02[i] + Scalar(2) * dd12[i];
    const Scalar dD2 = dd02[i] + dd12[i];
    const Scalar dD = Scalar(2) * (dd01[i] + dd02[i] + dd12[i]);
    da(0, i) = (dS * D - S * dD) / (D * D);
    da(1, i) = (dD2 * D - D2 * dD) / (D * D);
  }
}

// Basis of the numeric planner's shape terms: B_j(s) = 64 s^3 (1 - s)^3 P_j(2 s - 1) (shifted Legendre P_j); a
// unit coefficient moves q by up to 1 rad at mid-maneuver; B_j, B_j', B_j'' vanish at s = 0 and s = 1.
template <class Scalar>
PlanPoly<Scalar> numeric_basis(int j) {
  PlanPoly<Scalar> b;  // 64 (s^3 - 3 s^4 + 3 s^5 - s^6)
  b.n = 7;
  b.c[3] = Scalar(64);
  b.c[4] = Scalar(-192);
  b.c[5] = Scalar(192);
  b.c[6] = Scalar(-64);
  PlanPoly<Scalar> P;
  if (j == 0) { P.n = 1; P.c[0] = Scalar(1); }
  if (j == 1) { P.n = 2; P.c[0] = Scalar(-1); P.c[1] = Scalar(2); }
  if (j == 2) { P.n = 3; P.c[0] = Scalar(1); P.c[1] = Scalar(-6); P.c[2] = Scalar(6); }
  if (j == 3) { P.n = 4; P.c[0] = Scalar(-1); P.c[1] = Scalar(12); P.c[2] = Scalar(-30); P.c[3] = Scalar(20); }
  return poly_mul(b, P);
}

// 5-point Gauss-Legendre nodes and weights on [-1, 1].
template <class Scalar>
struct Gauss5 {
  static Scalar x(int i) {
    const Scalar a = Scalar(0.538469310105683091036314420700L), b = Scalar(0.906179845938663992797626878299L);
    const Scalar xs[5] = {-b, -a, Scalar(0), a, b};
    return xs[i];
  }
  static Scalar w(int i) {
    const Scalar w0 = Scalar(0.568888888888888888888888888889L), w1 = Scalar(0.478628670499366468041291514836L),
                 w2 = Scalar(0.236926885056189087514264040720L);
    const Scalar ws[5] = {w2, w1, w0, w1, w2};
    return ws[i];
  }
};

// Joint path of a numeric plan in s = t / T: q, q' = dq/ds, q'' and the basis values B_j, B_j' (for gradients).
template <class Scalar>
struct NumericPath {
  Vector2<Scalar> q_in, dq;
  int m = 0;
  Scalar coef[2][kNumericMaxShape] = {};
  PlanPoly<Scalar> B[kNumericMaxShape];

  void eval(Scalar s, Vector2<Scalar>& q, Vector2<Scalar>& q1, Vector2<Scalar>& q2, Scalar* Bv = nullptr,
            Scalar* Bd = nullptr) const {
    Scalar sg[4];
    QuinticTiming<Scalar>::eval(s, sg);
    q = q_in + dq * sg[0];
    q1 = dq * sg[1];
    q2 = dq * sg[2];
    for (int j = 0; j < m; ++j) {
      Scalar b[3];
      B[j].eval_derivatives(s, b);
      if (Bv) Bv[j] = b[0];
      if (Bd) Bd[j] = b[1];
      for (int i = 0; i < 2; ++i) {
        q(i) += coef[i][j] * b[0];
        q1(i) += coef[i][j] * b[1];
        q2(i) += coef[i][j] * b[2];
      }
    }
  }
};

// theta_0(1) - theta_0(0) = int_0^1 phi(s) ds, phi = -(a1 q1' + a2 q2') (Eq. 3 in s; independent of T), by composite
// 5-point Gauss-Legendre on the kGeneralKnots - 1 knot intervals; optional gradient w.r.t. coef (2 m entries, joint
// major) and the running integral at the knots.
template <class Scalar>
Scalar numeric_theta0_increment(const InertiaConstants<Scalar>& k, const NumericPath<Scalar>& P, Scalar* grad,
                                Scalar* at_knots) {
  const int panels = kGeneralKnots - 1;
  const Scalar h = Scalar(1) / Scalar(panels);
  Scalar total = 0;
  if (grad)
    for (int i = 0; i < 2 * P.m; ++i) grad[i] = Scalar(0);
  if (at_knots) at_knots[0] = Scalar(0);
  for (int p = 0; p < panels; ++p) {
    const Scalar s0 = h * Scalar(p);
    Scalar panel = 0;
    for (int g = 0; g < 5; ++g) {
      const Scalar s = s0 + h * (Gauss5<Scalar>::x(g) + Scalar(1)) / Scalar(2);
      const Scalar wg = h * Gauss5<Scalar>::w(g) / Scalar(2);
      Vector2<Scalar> q, q1, q2;
      Scalar Bv[kNumericMaxShape], Bd[kNumericMaxShape];
      P.eval(s, q, q1, q2, Bv, Bd);
      Vector2<Scalar> a;
      Matrix2<Scalar> da;
      eq3_coefficients(k, q, a, da);
      panel += wg * (-a.dot(q1));
      if (grad) {
        const Vector2<Scalar> dphi_dq = -(da.transpose() * q1);  // d phi / d q_i = -sum_r da_r/dq_i q_r'
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < P.m; ++j) grad[i * P.m + j] += wg * (dphi_dq(i) * Bv[j] - a(i) * Bd[j]);
      }
    }
    total += panel;
    if (at_knots) at_knots[p + 1] = total;
  }
  return total;
}

}  // namespace detail

/// Options of the numeric fallback planner.
template <class Scalar>
struct NumericOptions {
  int n_shape = 3;            ///< shape terms per joint (1..4): Legendre degrees 0..n_shape-1
  int max_iterations = 50;
  Scalar tolerance = Scalar(1e-12);  ///< on |theta_0(T) - theta_0_fin|, rad
  Scalar max_step = Scalar(2);       ///< largest change of any c_ij per iteration, rad
};

// Numeric fallback: q_i(t) = q_i_in + (q_i_fin - q_i_in) sigma(t/T) + sum_j c_ij B_j(t/T) (sigma the quintic
// rest-to-rest law, B_j = 64 s^3 (1-s)^3 P_j(2s - 1)), theta_0(T) = theta_0_in + int Eq. 3 dt by composite Gauss-Legendre
// quadrature (255 panels x 5 points; the integrand does not depend on theta_0), and the c of minimum norm with
// theta_0(T) = theta_0_fin by Gauss-Newton: c <- J^T (J J^T)^-1 (J c - r), backtracking on |r|. Any r_0 >= 0.
// theta_fin(0) is matched as an absolute angle (not mod 2 pi). NoConvergence when the goal is not met.
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_numeric(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                         const Vector3<Scalar>& theta_fin, Scalar T,
                                         const NumericOptions<Scalar>& opt = NumericOptions<Scalar>{},
                                         GeneralDiagnostics<Scalar>* diag = nullptr) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  using std::fabs;
  using std::isfinite;
  using R = Result<GeneralPlan<Scalar>>;
  const Status sc = detail::general_common_checks(params, theta_in, theta_fin, T);
  if (!sc) return R{{}, sc};
  if (opt.n_shape < 1 || opt.n_shape > kNumericMaxShape)
    return make_error<GeneralPlan<Scalar>>(ErrorCode::OptionInvalid, "NumericOptions::n_shape must be 1..4");
  if (opt.max_iterations < 1 || !(opt.tolerance > Scalar(0)) || !isfinite(opt.tolerance) ||
      !(opt.max_step > Scalar(0)) || !isfinite(opt.max_step))
    return make_error<GeneralPlan<Scalar>>(ErrorCode::ToleranceInvalid,
                                           "NumericOptions: max_iterations >= 1, tolerance and max_step finite and > 0");
  R out;
  GeneralPlan<Scalar>& pl = out.value;
  pl.method = PlanMethod::Numeric;
  pl.params = params;
  pl.k = inertia_constants(params);
  const auto cr = general_coefficients(params);
  pl.has_transform = cr.ok();
  if (cr) pl.c = cr.value;
  pl.theta_in = theta_in;
  pl.theta_fin = theta_fin;
  pl.T = T;
  pl.n_numeric = opt.n_shape;
  detail::NumericPath<Scalar> P;
  P.q_in = relative_angles(theta_in);
  P.dq = relative_angles(theta_fin) - P.q_in;
  P.m = opt.n_shape;
  for (int j = 0; j < P.m; ++j) P.B[j] = detail::numeric_basis<Scalar>(j);
  const int n = 2 * P.m;
  using Vec = Eigen::Matrix<Scalar, 2 * kNumericMaxShape, 1>;
  Vec c = Vec::Zero(), g = Vec::Zero();
  auto set = [&](const Vec& x) {
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < P.m; ++j) P.coef[i][j] = x(i * P.m + j);
  };
  auto resid = [&](const Vec& x, Scalar* grad) {
    set(x);
    return theta_in(0) + detail::numeric_theta0_increment<Scalar>(pl.k, P, grad, nullptr) - theta_fin(0);
  };
  Scalar gr[2 * kNumericMaxShape];
  Scalar r = resid(c, gr);
  int it = 0;
  // Restoration: Gauss-Newton steps normal to the level sets, -g r / |g|^2 (the minimum-norm solution of the
  // linearised constraint for the correction), with backtracking on |r|. Quadratic convergence near a solution.
  auto restore = [&](Vec& x, Scalar& rx, Scalar* gx, int max_it) {
    for (int i = 0; i < max_it && !(fabs(rx) <= opt.tolerance); ++i, ++it) {
      for (int j = 0; j < n; ++j) g(j) = gx[j];
      const Scalar gg = g.head(n).squaredNorm();
      if (!(gg > Scalar(0)) || !isfinite(gg)) return false;
      Vec step = Vec::Zero();
      step.head(n) = g.head(n) * (-rx / gg);
      const Scalar sn = step.cwiseAbs().maxCoeff();
      if (sn > opt.max_step) step *= opt.max_step / sn;
      Scalar lambda = Scalar(1);
      bool accepted = false;
      for (int ls = 0; ls < 30 && !accepted; ++ls, lambda /= Scalar(2)) {
        const Vec trial = x + lambda * step;
        Scalar gt[2 * kNumericMaxShape];
        const Scalar rt = resid(trial, gt);
        if (isfinite(rt) && fabs(rt) < fabs(rx)) {
          x = trial;
          rx = rt;
          for (int j = 0; j < n; ++j) gx[j] = gt[j];
          accepted = true;
        }
      }
      if (!accepted) return false;
    }
    return fabs(rx) <= opt.tolerance;
  };
  bool solved = restore(c, r, gr, opt.max_iterations);
  // Minimum norm: step to the projection of 0 on the tangent plane (removes the tangential part of c), restore,
  // keep if |c| decreased. Stops when the tangential part is negligible.
  for (int pass = 0; solved && pass < 40; ++pass) {
    for (int j = 0; j < n; ++j) g(j) = gr[j];
    const Scalar gg = g.head(n).squaredNorm();
    Vec tang = Vec::Zero();
    tang.head(n) = -(c.head(n) - g.head(n) * (g.head(n).dot(c.head(n)) / gg));
    if (!(tang.norm() > Scalar(1e-9) * (Scalar(1) + c.norm()))) break;
    bool improved = false;
    for (int ls = 0; ls < 12 && !improved; ++ls, tang /= Scalar(2)) {  // backtracking on |c| (curved level set)
      Vec x = c + tang;
      Scalar gx[2 * kNumericMaxShape];
      Scalar rx = resid(x, gx);
      if (restore(x, rx, gx, 10) && x.norm() < c.norm()) {
        c = x;
        r = rx;
        for (int j = 0; j < n; ++j) gr[j] = gx[j];
        improved = true;
      }
    }
    if (!improved) break;
  }
  // Final pass: theta_0 at the knots with the chosen shape.
  set(c);
  Scalar th0[kGeneralKnots];
  r = theta_in(0) + detail::numeric_theta0_increment<Scalar>(pl.k, P, nullptr, th0) - theta_fin(0);
  pl.iterations = it;
  pl.residual = r;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < kNumericMaxShape; ++j) pl.coef[i][j] = j < P.m ? P.coef[i][j] : Scalar(0);
  for (int kk = 0; kk < kGeneralKnots; ++kk) {
    const Scalar s = Scalar(kk) / Scalar(kGeneralKnots - 1);
    Vector2<Scalar> q, q1, q2;
    P.eval(s, q, q1, q2);
    const Scalar t0 = theta_in(0) + th0[kk];
    pl.knots[kk] = Vector3<Scalar>(t0, t0 + q(0), t0 + q(0) + q(1));
  }
  if (diag) {
    diag->residual = r;
    diag->iterations = it;
  }
  if (!(fabs(r) <= opt.tolerance))
    return make_error<GeneralPlan<Scalar>>(ErrorCode::NoConvergence,
                                           "the numeric planner did not reach theta0_fin (Gauss-Newton on the shape "
                                           "terms stalled or ran out of iterations): try more shape terms or a longer "
                                           "joint motion");
  pl.valid = true;
  const Status se = detail::check_endpoints(pl);
  if (!se) return forward_error<GeneralPlan<Scalar>>(se);
  return make_result(pl);
}

namespace detail {

template <class Scalar>
void numeric_path_of(const GeneralPlan<Scalar>& pl, NumericPath<Scalar>& P) {
  P.q_in = relative_angles(pl.theta_in);
  P.dq = relative_angles(pl.theta_fin) - P.q_in;
  P.m = pl.n_numeric;
  for (int j = 0; j < P.m; ++j) {
    P.B[j] = numeric_basis<Scalar>(j);
    P.coef[0][j] = pl.coef[0][j];
    P.coef[1][j] = pl.coef[1][j];
  }
}

template <class Scalar>
PathPoint<Scalar> evaluate_path_numeric(const GeneralPlan<Scalar>& pl, Scalar s) {
  NumericPath<Scalar> P;
  numeric_path_of(pl, P);
  int kk = static_cast<int>(s * Scalar(kGeneralKnots - 1));
  if (kk > kGeneralKnots - 2) kk = kGeneralKnots - 2;
  if (kk < 0) kk = 0;
  const Scalar s0 = Scalar(kk) / Scalar(kGeneralKnots - 1);
  // theta_0(s) = theta_0(knot) + int_{s0}^{s} phi (5-point Gauss-Legendre on a sub-panel: same accuracy class).
  Scalar th0 = pl.knots[kk](0);
  const Scalar hs = s - s0;
  if (hs > Scalar(0)) {
    for (int g = 0; g < 5; ++g) {
      const Scalar sg = s0 + hs * (Gauss5<Scalar>::x(g) + Scalar(1)) / Scalar(2);
      Vector2<Scalar> q, q1, q2, a;
      Matrix2<Scalar> da;
      P.eval(sg, q, q1, q2);
      eq3_coefficients(pl.k, q, a, da);
      th0 += hs * Gauss5<Scalar>::w(g) / Scalar(2) * (-a.dot(q1));
    }
  }
  Vector2<Scalar> q, q1, q2, a;
  Matrix2<Scalar> da;
  P.eval(s, q, q1, q2);
  eq3_coefficients(pl.k, q, a, da);
  const Scalar phi = -a.dot(q1);                          // d theta_0 / ds (Eq. 3)
  const Scalar dphi = -(q1.dot(da * q1)) - a.dot(q2);     // d phi / ds: -sum_ri da_r/dq_i q_i' q_r' - a . q''
  PathPoint<Scalar> p;
  p.s = s;
  p.theta << th0, th0 + q(0), th0 + q(0) + q(1);
  p.theta_s << phi, phi + q1(0), phi + q1(0) + q1(1);
  p.theta_ss << dphi, dphi + q2(0), dphi + q2(0) + q2(1);
  if (pl.has_transform) {
    const Vector3<Scalar> x = general_forward(pl.c, p.theta);
    p.u = x(0);
    p.v = x(1);
    p.w = x(2);
    const Scalar vm = (pl.c.v_max() + pl.c.v_min()) / Scalar(2), vh = (pl.c.v_max() - pl.c.v_min()) / Scalar(2);
    p.h = (p.v - vm) / vh;
  }
  return p;
}

}  // namespace detail

// State at time t (clamped to [0, T]). Analytic plans: w = f(t) (Eq. 17a), u = g(w), v = -g'(w) (Eq. 17c); theta
// by Newton on (u, Re Z, Im Z) from the nearest knot; rates from the Cartesian form of the transform, which is
// equivalent to theta_dot = J^-1 (u_dot, v_dot, w_dot) with J = d(u, v, w)/dtheta:
//   Jc theta_dot = (u_dot, X_dot, Y_dot),   Jc = d(u, X, Y)/dtheta (rows e_k, -g_k sin th_k, g_k cos th_k),
// and, differentiating (dJc/dt theta_dot = (0, -sum g_k cos th_k th_k_dot^2, -sum g_k sin th_k th_k_dot^2)),
//   Jc theta_ddot = (u_ddot, X_ddot + sum g_k cos th_k th_k_dot^2, Y_ddot + sum g_k sin th_k th_k_dot^2),
// with Z = rho e^{iw}, rho = sqrt(v): Z_dot = e^{iw} (rho_dot + i rho w_dot),
// Z_ddot = e^{iw} (rho_ddot - rho w_dot^2 + i (2 rho_dot w_dot + rho w_ddot)). Torques by Eq. 1 (valid for any r0).
// Numeric plans: q(t) analytic, theta_0 from the stored knot values plus a Gauss-Legendre sub-panel, rates from Eq. 3.
template <class Scalar>
Result<PathPoint<Scalar>> evaluate_path(const GeneralPlan<Scalar>& pl, Scalar s) {
  using std::cos;
  using std::isfinite;
  using std::sin;
  using std::sqrt;
  using Out = PathPoint<Scalar>;
  if (!pl.valid) return make_error<Out>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  if (!isfinite(s)) return make_error<Out>(ErrorCode::TimeNotFinite, "path parameter s must be finite");
  if (s < Scalar(0)) s = Scalar(0);
  if (s > Scalar(1)) s = Scalar(1);
  if (pl.method == PlanMethod::Numeric) return make_result(detail::evaluate_path_numeric(pl, s));
  const GeneralCoefficients<Scalar>& c = pl.c;
  // Derivatives with respect to s: w_s = dw, w_ss = 0 (Eq. 17a without its timing law).
  const Scalar dw = pl.w_fin - pl.w_in;
  const Scalar w = pl.w_in + dw * s, w_t = dw, w_tt = Scalar(0);
  Scalar G[4];
  pl.g_s.eval_derivatives(s, G);
  const Scalar u = G[0], v = -G[1] / dw;  // Eq. 17c
  const Scalar u_t = G[1], u_tt = G[2];
  const Scalar v_t = -G[2] / dw, v_tt = -G[3] / dw;
  int kk = static_cast<int>(s * Scalar(kGeneralKnots - 1) + Scalar(0.5));
  if (kk < 0) kk = 0;
  if (kk > kGeneralKnots - 1) kk = kGeneralKnots - 1;
  Vector3<Scalar> th;
  if (s <= Scalar(0)) {
    th = pl.theta_in;
  } else if (s >= Scalar(1)) {
    th = pl.theta_fin;
  } else {
    const auto sol = general_inverse(c, u, v, w, pl.knots[kk]);
    if (!sol) return forward_error<Out>(sol.status);
    th = sol.value;
    const Scalar det = general_cartesian_jacobian(c, th).determinant();
    if ((det > Scalar(0) ? 1 : -1) != pl.det_sign || (th - pl.knots[kk]).cwiseAbs().maxCoeff() > Scalar(0.5))
      return make_error<Out>(ErrorCode::NoConvergence,
                             "Newton from the nearest knot left the plan's sheet (plan data inconsistent)");
  }
  const Scalar rho = sqrt(v), rho_t = v_t / (Scalar(2) * rho);
  const Scalar rho_tt = (v_tt - Scalar(2) * rho_t * rho_t) / (Scalar(2) * rho);
  const Scalar cw = cos(w), sw = sin(w);
  const Scalar zr = rho_t, zi = rho * w_t;  // e^{-iw} Z_s
  const Scalar ar = rho_tt - rho * w_t * w_t, ai = Scalar(2) * rho_t * w_t + rho * w_tt;  // e^{-iw} Z_ss
  const Matrix3<Scalar> Jc = general_cartesian_jacobian(c, th);
  if (!(general_fold_distance(c, th) > general_singular_tolerance<Scalar>()))
    return make_error<Out>(ErrorCode::SingularJacobian, "the plan is on a fold here: rates undefined");
  const Eigen::PartialPivLU<Matrix3<Scalar>> lu(Jc);
  const Vector3<Scalar> rhs1(u_t, cw * zr - sw * zi, sw * zr + cw * zi);
  const Vector3<Scalar> thd = lu.solve(rhs1);
  Scalar cx = 0, cy = 0;
  for (int j = 0; j < 3; ++j) {
    cx += c.g(j) * cos(th(j)) * thd(j) * thd(j);
    cy += c.g(j) * sin(th(j)) * thd(j) * thd(j);
  }
  const Vector3<Scalar> rhs2(u_tt, cw * ar - sw * ai + cx, sw * ar + cw * ai + cy);
  const Vector3<Scalar> thdd = lu.solve(rhs2);
  PathPoint<Scalar> p;
  p.s = s;
  p.u = u;
  p.v = v;
  p.w = w;
  p.h = (v - pl.v_mid) / pl.v_half;
  p.theta = th;
  p.theta_s = thd;
  p.theta_ss = thdd;
  return make_result(p);
}

/// State at time t (clamped to [0, T]) of a GeneralPlan: its path through its timing law (quintic for the
/// analytic route, Eq. 17a; linear for the numeric route, whose joint path already starts and ends at rest).
template <class Scalar>
Result<PlanState<Scalar>> evaluate_general(const GeneralPlan<Scalar>& pl, Scalar t) {
  using std::isfinite;
  if (!pl.valid) return make_error<PlanState<Scalar>>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  const TimingPoint<Scalar> tp = pl.timing().at(t);
  const auto p = evaluate_path(pl, tp.s);
  if (!p) return forward_error<PlanState<Scalar>>(p.status);
  return make_result(state_from(pl.k, p.value, tp, t));
}

/// Peak magnitudes over a general plan, from n uniform samples (same struct as the CM planner's peaks()).
template <class Scalar>
Result<PlanPeaks<Scalar>> peaks_general(const GeneralPlan<Scalar>& pl, int n_samples = 2001) {
  using std::fabs;
  PlanPeaks<Scalar> pk;
  if (n_samples < 2) n_samples = 2;
  for (int i = 0; i < n_samples; ++i) {
    const auto st = evaluate_general(pl, pl.T * Scalar(i) / Scalar(n_samples - 1));
    if (!st) return {{}, st.status};
    pk.q_dot = pk.q_dot.cwiseMax(st.value.q_dot.cwiseAbs());
    pk.tau = pk.tau.cwiseMax(st.value.tau.cwiseAbs());
    if (fabs(st.value.theta_dot(0)) > pk.theta0_dot) pk.theta0_dot = fabs(st.value.theta_dot(0));
  }
  return make_result(pk);
}

// ------------------------------------------------------------------------------------------------------------------
// Reachability for the analytic route.

/// What limits a feasible set of the general planner.
enum class GeneralLimit : int {
  None = 0,
  VMax,        ///< v(w) reaches rho_max^2 at w (virtual manipulator stretched)
  VMin,        ///< v(w) reaches rho_min^2 at w
  B4Min,       ///< the lower bound on b4
  B4Max,       ///< the upper bound on b4
  Fold,        ///< the joint path would cross a fold (continuation: det sign change / singular Newton)
  OtherSheet,  ///< the continuation ends on another solution than theta_fin
  Endpoint,    ///< the goal itself is on a fold, on the other sheet, at |Z| = 0, or has arg Z = w_in
  WBranch,     ///< w_fin (representative of arg Z_fin nearest w_in) jumps by 2 pi here
  Solver,      ///< Newton continuation failed for another reason
};

constexpr const char* to_string(GeneralLimit a) {
  switch (a) {
    case GeneralLimit::None: return "none";
    case GeneralLimit::VMax: return "v=rho_max^2";
    case GeneralLimit::VMin: return "v=rho_min^2";
    case GeneralLimit::B4Min: return "b4_min";
    case GeneralLimit::B4Max: return "b4_max";
    case GeneralLimit::Fold: return "fold";
    case GeneralLimit::OtherSheet: return "other_sheet";
    case GeneralLimit::Endpoint: return "endpoint";
    case GeneralLimit::WBranch: return "w_branch";
    case GeneralLimit::Solver: return "solver";
  }
  return "unknown";
}

template <class Scalar>
struct GeneralLimitAt {
  GeneralLimit kind = GeneralLimit::None;
  Scalar w = 0;  ///< where on the path a v constraint is active (w = arg Z, rad)
};

/// The b4 of a goal: `v_domain` is the exact open interval of b4 keeping v(w) in the annulus (necessary); (lo, hi)
/// is the contiguous sub-interval, around the best sample, whose plans also pass the fold and sheet checks.
template <class Scalar>
struct GeneralB4Interval {
  bool v_empty = true;
  Scalar v_lo = 0, v_hi = 0;
  GeneralLimitAt<Scalar> v_at_lo{}, v_at_hi{};
  bool empty = true;
  Scalar lo = 0, hi = 0;
  GeneralLimitAt<Scalar> at_lo{}, at_hi{};
  int samples_ok = 0, samples = 0;  ///< how many of the sampled b4 of v_domain passed the fold / sheet checks
  bool contains(Scalar b) const { return !empty && b > lo && b < hi; }
};

namespace detail {

template <class Scalar>
GeneralLimit limit_of(ErrorCode e) {
  switch (e) {
    case ErrorCode::Ok: return GeneralLimit::None;
    case ErrorCode::SingularJacobian: return GeneralLimit::Fold;
    case ErrorCode::GoalOnOtherSheet: return GeneralLimit::OtherSheet;
    case ErrorCode::SingularEndpoint:
    case ErrorCode::DifferentBranches:
    case ErrorCode::ChartBoundary:
    case ErrorCode::JointDoesNotMove: return GeneralLimit::Endpoint;
    default: return GeneralLimit::Solver;
  }
}

template <class Scalar>
GeneralLimitAt<Scalar> limit_of_active(const ActiveConstraint<Scalar>& a) {
  GeneralLimitAt<Scalar> g;
  g.w = a.w;
  switch (a.kind) {
    case Active::HUpper: g.kind = GeneralLimit::VMax; break;
    case Active::HLower: g.kind = GeneralLimit::VMin; break;
    case Active::B4Min: g.kind = GeneralLimit::B4Min; break;
    case Active::B4Max: g.kind = GeneralLimit::B4Max; break;
    default: g.kind = GeneralLimit::None; break;
  }
  return g;
}

// h(s) = h0(s) + hb(s) b4 for one goal, in the CM machinery's AffineH (hx = 0: theta_0_fin enters non-affinely
// here, through Z(theta_fin), so it is fixed per slice). Fails with the setup's error (not HOutOfRange).
template <class Scalar>
Result<AffineH<Scalar>> general_affine_h(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                         const Vector3<Scalar>& theta_fin, GeneralPlan<Scalar>* base_out = nullptr) {
  GeneralPlan<Scalar> pl;
  const Scalar zero = Scalar(0);
  const Status st = general_setup(pl, params, theta_in, theta_fin, Scalar(1), &zero, 1, 0);
  if (!st && st.code != ErrorCode::HOutOfRange) return {{}, st};
  AffineH<Scalar> A;
  A.w_in = pl.w_in;
  A.w_fin = pl.w_fin;
  A.u_in = pl.u_in;
  A.u_fin0 = pl.u_fin;
  A.h0 = pl.h_s;
  A.hx.n = 1;
  A.hx.c[0] = Scalar(0);
  // d v / d b4 = -(d/ds) [dw^4 (s^2 - 2 s^3 + s^4)] / dw; h = (v - v_mid) / v_half.
  const Scalar dw = pl.w_fin - pl.w_in, k = -dw * dw * dw / pl.v_half;
  A.hb.n = 4;
  A.hb.c[0] = Scalar(0);
  A.hb.c[1] = k * Scalar(2);
  A.hb.c[2] = k * Scalar(-6);
  A.hb.c[3] = k * Scalar(4);
  if (base_out) *base_out = pl;
  return make_result(A);
}

template <class Scalar>
ErrorCode general_try(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                      const Vector3<Scalar>& theta_fin, Scalar b4) {
  return plan_general(params, theta_in, theta_fin, Scalar(1), b4).code();
}

}  // namespace detail

// Feasible b4 for one goal. The v-domain condition (v(w) in the open annulus on the whole path) is decided exactly as
// in the CM case (h = (v - v_mid)/v_half, detail::b_slice: extremes of rational functions from polynomial roots). The
// fold / sheet conditions are not convex in b4: they are checked by planning at n_samples b4 spread over the
// v-domain interval; the contiguous run of passing samples around the best one is refined by bisection at both ends,
// and the limit found there is reported (Fold, OtherSheet, or the v / b4 bounds when the run reaches them).
template <class Scalar>
Result<GeneralB4Interval<Scalar>> b4_interval_general(const SystemParams<Scalar>& params,
                                                      const Vector3<Scalar>& theta_in,
                                                      const Vector3<Scalar>& theta_fin,
                                                      const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded(),
                                                      int n_samples = 33) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  using std::isfinite;
  using Out = GeneralB4Interval<Scalar>;
  const Status sb = detail::check_bounds(bounds);
  if (!sb) return {{}, sb};
  if (n_samples < 3 || n_samples > 1025)
    return make_error<Out>(ErrorCode::OptionInvalid, "n_samples must be in [3, 1025]");
  const auto A = detail::general_affine_h(params, theta_in, theta_fin);
  if (!A) return {{}, A.status};
  const detail::BSlice<Scalar> b = detail::b_slice(A.value, Scalar(0), bounds);
  Out R;
  R.v_empty = !(b.mid_ok && b.L < b.U);
  R.v_lo = b.L;
  R.v_hi = b.U;
  R.v_at_lo = detail::limit_of_active(b.aL);
  R.v_at_hi = detail::limit_of_active(b.aU);
  if (R.v_empty) return make_result(R);
  if (!isfinite(b.L) || !isfinite(b.U))
    return make_error<Out>(ErrorCode::BoundsInvalid, "the v-domain b4 interval is unbounded: give finite b4 bounds");
  R.samples = n_samples;
  auto b_at = [&](int i) { return b.L + (b.U - b.L) * (Scalar(i) + Scalar(0.5)) / Scalar(n_samples); };
  // Longest run of passing samples.
  int best_lo = -1, best_hi = -2, run_lo = -1;
  for (int i = 0; i < n_samples; ++i) {
    const bool ok = detail::general_try(params, theta_in, theta_fin, b_at(i)) == ErrorCode::Ok;
    if (ok) {
      ++R.samples_ok;
      if (run_lo < 0) run_lo = i;
      if (i - run_lo > best_hi - best_lo) { best_lo = run_lo; best_hi = i; }
    } else {
      run_lo = -1;
    }
  }
  if (best_lo < 0) return make_result(R);
  R.empty = false;
  for (int side = 0; side < 2; ++side) {
    const int i_in = side == 0 ? best_lo : best_hi;
    const int i_out = side == 0 ? best_lo - 1 : best_hi + 1;
    Scalar in = b_at(i_in);
    Scalar outb = (i_out < 0) ? b.L : (i_out >= n_samples ? b.U : b_at(i_out));
    const bool at_v_end = (i_out < 0 || i_out >= n_samples);
    ErrorCode why = ErrorCode::Ok;
    for (int it = 0; it < 48; ++it) {
      const Scalar m = in + (outb - in) / Scalar(2);
      if (m == in || m == outb) break;
      const ErrorCode e = detail::general_try(params, theta_in, theta_fin, m);
      if (e == ErrorCode::Ok) in = m; else { outb = m; why = e; }
    }
    GeneralLimitAt<Scalar> lim;
    if (why == ErrorCode::Ok && at_v_end) {
      lim = side == 0 ? R.v_at_lo : R.v_at_hi;
    } else if (why == ErrorCode::HOutOfRange) {
      lim = side == 0 ? R.v_at_lo : R.v_at_hi;
    } else {
      lim.kind = detail::limit_of<Scalar>(why == ErrorCode::Ok ? ErrorCode::NoConvergence : why);
    }
    (side == 0 ? R.lo : R.hi) = in;
    (side == 0 ? R.at_lo : R.at_hi) = lim;
  }
  return make_result(R);
}

/// Most disjoint intervals reported by reachable_attitudes_general.
constexpr int kMaxReachIntervals = 4;

template <class Scalar>
struct GeneralReachInterval {
  Scalar lo = 0, hi = 0;                       ///< open interval of theta_0_fin, rad
  GeneralLimitAt<Scalar> at_lo{}, at_hi{};     ///< what fails just outside each end
  Scalar b4_mid = 0;                           ///< a b4 that passes at the interval's midpoint
};

/// Reachable theta_0_fin of the analytic route for fixed start and final joint angles.
template <class Scalar>
struct GeneralReachability {
  int n_v = 0;  ///< intervals where some b4 (within bounds) keeps v in the annulus (necessary condition)
  GeneralReachInterval<Scalar> v[kMaxReachIntervals];
  int n = 0;    ///< intervals that also pass the fold / sheet checks (for a b4 found by sampling the v-slice)
  GeneralReachInterval<Scalar> ok[kMaxReachIntervals];
  bool truncated = false;       ///< more than kMaxReachIntervals components were found
  Scalar scan_lo = 0, scan_hi = 0;  ///< the theta_0_fin range scanned (all |w_fin - w_in| <= pi fit in it)
  int n_grid = 0;
  bool empty() const { return n == 0; }
  /// Index in ok[] of the widest interval (0 when empty).
  int widest() const {
    int w = 0;
    for (int i = 1; i < n; ++i)
      if (ok[i].hi - ok[i].lo > ok[w].hi - ok[w].lo) w = i;
    return w;
  }
};

namespace detail {

// Feasibility of one theta_0_fin. level 0: v-domain only (exact per slice); level 1: also fold / sheet, trying the
// b4 at the slice's midpoint, then at 1/4, 3/4, 1/8, 7/8 of it.
template <class Scalar>
struct ReachProbe {
  bool ok = false;
  Scalar b4 = 0;
  Scalar dw = 0;
  GeneralLimitAt<Scalar> why{};
};

template <class Scalar>
ReachProbe<Scalar> reach_probe(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in, Scalar th1f,
                               Scalar th2f, Scalar x, const B4Bounds<Scalar>& bounds, int level) {
  ReachProbe<Scalar> p;
  const Vector3<Scalar> tf(x, th1f, th2f);
  const auto A = general_affine_h(params, theta_in, tf);
  if (!A) {
    p.why.kind = limit_of<Scalar>(A.code());
    return p;
  }
  p.dw = A.value.w_fin - A.value.w_in;
  const BSlice<Scalar> b = b_slice(A.value, Scalar(0), bounds);
  if (!(b.mid_ok && b.L < b.U)) {
    // Name the constraint that closes the slice (h(w_mid) or the meeting of both ends).
    p.why = limit_of_active(b.mid_ok ? b.aU : b.aL);
    return p;
  }
  p.b4 = (b.L + b.U) / Scalar(2);
  if (level == 0) {
    p.ok = true;
    return p;
  }
  const Scalar fr[5] = {Scalar(0.5), Scalar(0.25), Scalar(0.75), Scalar(0.125), Scalar(0.875)};
  ErrorCode first = ErrorCode::Ok;
  for (int i = 0; i < 5; ++i) {
    const Scalar b4 = b.L + (b.U - b.L) * fr[i];
    const ErrorCode e = general_try(params, theta_in, tf, b4);
    if (e == ErrorCode::Ok) {
      p.ok = true;
      p.b4 = b4;
      return p;
    }
    if (i == 0) first = e;
  }
  p.why.kind = limit_of<Scalar>(first);
  return p;
}

}  // namespace detail

// Reachable final attitudes of the analytic route (the quartic u(w), b4 within bounds, w_turns = 0). theta_0_fin
// enters Z(theta_fin), hence v_fin, w_fin and dw, non-affinely, so the feasible set need not be an interval (unlike
// the CM case): the range |u_fin - u_in| < pi rho_max^2 (|dw| <= pi) is scanned on n_grid points, the v-domain
// condition is decided exactly at each point (b_slice), and the fold / sheet conditions are checked by planning (a
// few b4 of the v-slice); every component's ends are refined by bisection and labelled with the limit met just
// outside. Components narrower than the grid step can be missed; `ok` is an inner approximation (b4 sampled).
template <class Scalar>
Result<GeneralReachability<Scalar>> reachable_attitudes_general(const SystemParams<Scalar>& params,
                                                                const Vector3<Scalar>& theta_in, Scalar theta1_fin,
                                                                Scalar theta2_fin,
                                                                const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::paper(),
                                                                int n_grid = 384) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  using std::fabs;
  using std::isfinite;
  using Out = GeneralReachability<Scalar>;
  const Status sb = detail::check_bounds(bounds);
  if (!sb) return {{}, sb};
  if (n_grid < 16 || n_grid > 20000) return make_error<Out>(ErrorCode::OptionInvalid, "n_grid must be in [16, 20000]");
  const auto cr = general_coefficients(params);
  if (!cr) return {{}, cr.status};
  const Status sc = detail::general_common_checks(params, theta_in, Vector3<Scalar>(Scalar(0), theta1_fin, theta2_fin),
                                                  Scalar(1));
  if (!sc) return {{}, sc};
  const GeneralCoefficients<Scalar>& c = cr.value;
  Out R;
  const Scalar u_in = general_forward(c, theta_in)(0);
  const Scalar x0 = (u_in - c.e1 * theta1_fin - c.e2 * theta2_fin) / c.e0;
  const Scalar half = pi<Scalar>() * c.v_max() / c.e0 * Scalar(1.02);
  R.scan_lo = x0 - half;
  R.scan_hi = x0 + half;
  R.n_grid = n_grid;
  for (int level = 0; level < 2; ++level) {
    int& nI = level == 0 ? R.n_v : R.n;
    GeneralReachInterval<Scalar>* I = level == 0 ? R.v : R.ok;
    auto probe = [&](Scalar x) { return detail::reach_probe(params, theta_in, theta1_fin, theta2_fin, x, bounds, level); };
    auto xg = [&](int i) { return R.scan_lo + (R.scan_hi - R.scan_lo) * Scalar(i) / Scalar(n_grid - 1); };
    auto refine = [&](Scalar in, Scalar out, GeneralLimitAt<Scalar>& lim) {
      detail::ReachProbe<Scalar> pin = probe(in), pout = probe(out);
      for (int it = 0; it < 60; ++it) {
        const Scalar m = in + (out - in) / Scalar(2);
        if (m == in || m == out) break;
        const detail::ReachProbe<Scalar> pm = probe(m);
        if (pm.ok) { in = m; pin = pm; } else { out = m; pout = pm; }
      }
      lim = pout.why;
      if (fabs(pout.dw - pin.dw) > pi<Scalar>()) lim.kind = GeneralLimit::WBranch;
      return in;
    };
    bool prev_ok = false;
    int start = -1;
    for (int i = 0; i <= n_grid; ++i) {
      bool ok = false;
      if (i < n_grid) {
        // Level 1 only where level 0 holds (cheap prefilter).
        bool inside_v = level == 1 ? false : true;
        if (level == 1)
          for (int j = 0; j < R.n_v; ++j)
            if (xg(i) > R.v[j].lo && xg(i) < R.v[j].hi) inside_v = true;
        ok = inside_v && probe(xg(i)).ok;
      }
      if (ok && !prev_ok) start = i;
      if (!ok && prev_ok) {
        if (nI == kMaxReachIntervals) {
          R.truncated = true;
        } else {
          GeneralReachInterval<Scalar>& J = I[nI++];
          J.lo = start > 0 ? refine(xg(start), xg(start - 1), J.at_lo) : xg(0);
          J.hi = i < n_grid ? refine(xg(i - 1), xg(i), J.at_hi) : xg(n_grid - 1);
          const detail::ReachProbe<Scalar> pm = probe((J.lo + J.hi) / Scalar(2));
          J.b4_mid = pm.b4;
        }
      }
      prev_ok = ok;
    }
  }
  return make_result(R);
}

/// plan_general() with b4 chosen by maximum margin min_s (1 - |h(s)|), h = (v - v_mid) / v_half, inside the
/// fold-checked interval of b4_interval_general (kept 5 % of its width away from either end, which are fold
/// crossings or v limits). h is affine in b4 for a fixed goal, so max |h| is convex in b4: golden section, then
/// the middle of the flat top (as max_margin_b4 of the CM mount). If the sampled fold check still refuses that
/// b4, the middle of the interval is tried.
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_general_max_margin(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                                    const Vector3<Scalar>& theta_fin, Scalar T) {
  using R = Result<GeneralPlan<Scalar>>;
  const auto iv = b4_interval_general(params, theta_in, theta_fin);
  if (!iv) return R{{}, iv.status};
  const auto& I = iv.value;
  if (I.empty) return R{{}, Status::error(ErrorCode::Unreachable, "no b4 passes the fold and sheet checks")};
  const auto A = detail::general_affine_h(params, theta_in, theta_fin);  // h(s) = h0(s) + hb(s) b4, exact
  if (!A) return R{{}, A.status};
  const Scalar width = I.hi - I.lo, lo = I.lo + Scalar(0.05) * width, hi = I.hi - Scalar(0.05) * width;
  R r = plan_general(params, theta_in, theta_fin, T, detail::least_peak_b4(A.value.h0, A.value.hb, lo, hi));
  if (r) return r;
  R r2 = plan_general(params, theta_in, theta_fin, T, (I.lo + I.hi) / Scalar(2));
  return r2 ? r2 : r;
}

/// evaluate() for a GeneralPlan (either method), so that generic code (verify_attitude, simulate)
/// serves every mount point.
template <class Scalar>
Result<PlanState<Scalar>> evaluate(const GeneralPlan<Scalar>& pl, Scalar t) {
  return evaluate_general(pl, t);
}

}  // namespace ffplan
