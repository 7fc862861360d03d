// ffplan: the polynomial planner of Section III (Eqs. 17, 28-31) for the CM-mounted arm:
// w = f(t) a quintic rest-to-rest law, u = g(w) a polynomial meeting the end conditions (Eq. 30),
// v = -g'(w), and the joint motion recovered through the inverse transform (Eq. 26).
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>

#include "ffplan/dynamics.hpp"
#include "ffplan/path.hpp"
#include "ffplan/timing.hpp"
#include "ffplan/polynomial.hpp"
#include "ffplan/status.hpp"
#include "ffplan/transform.hpp"

namespace ffplan {

/// Most free shape coefficients a plan can carry (u(w) of degree up to 3 + kMaxShape).
constexpr int kMaxShape = 8;
/// Coefficient capacity of the plan's polynomials.
constexpr int kPolyCap = 4 + kMaxShape;
/// Supported maneuver durations, s (below 1 us the rates and torques lose physical meaning).
constexpr double kMinDuration = 1e-6;
constexpr double kMaxDuration = 1e9;  ///< longest supported maneuver duration, s
/// Smallest travel of w = theta_1 the planner accepts, rad.
constexpr double kMinJointTravel = 1e-9;
/// Largest |h| a plan may reach (Eq. 27 with a margin of 1e-10): at |h| = 1 the joint rates of Eq. 26
/// are 0/0, and within rounding of it they are not representable.
constexpr double kHLimit = 1.0 - 1e-10;

/// The polynomial type of a plan's paths (kPolyCap coefficients).
template <class Scalar>
using PlanPoly = Polynomial<Scalar, kPolyCap>;

/// Largest |theta(T) - theta_fin|_inf (and |theta(0) - theta_in|_inf) a planner may return, rad: every plan is
/// checked against its goal before it is returned (GoalMissed otherwise).
constexpr double kGoalTolerance = 1e-9;

/// The end check's tolerance for Scalar, rad: kGoalTolerance for double; float keeps about 1e-4 rad on these
/// paths, so 1e-3 for it.
template <class Scalar>
constexpr Scalar goal_tolerance() {
  return sizeof(Scalar) >= sizeof(double) ? Scalar(kGoalTolerance) : Scalar(1e-3);
}

/// The geometric path of the CM-mount planner (Eqs. 28-31), without timing: w = theta_1 runs from w_in
/// to w_fin as s = (w - w_in) / (w_fin - w_in) runs over [0, 1], u = u_in + g_s(s), v = -du/dw, and the
/// joints follow from the inverse transform (Eq. 26). Plain data.
template <class Scalar>
struct CmPath {
  bool valid = false;  ///< true once made by a planner (a default-constructed path is not evaluable)
  SystemParams<Scalar> params;     ///< the robot the path was made for
  CmCoefficients<Scalar> alpha{};  ///< transform coefficients of params (Eq. 22)
  InertiaConstants<Scalar> k{};    ///< inertia constants of params (Eq. A1)
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< (theta_0, theta_1, theta_2) at s = 0
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< requested goal at s = 1
  Branch branch{};                                      ///< inverse branch used throughout
  Scalar w_in = 0 /**< w at s = 0, rad (Eq. 25) */, w_fin = 0 /**< w at s = 1, rad (Eq. 25) */,
      u_in = 0 /**< u at s = 0 (Eq. 25) */, u_fin = 0 /**< u at s = 1 (Eq. 25) */, v_in = 0 /**< v at s = 0 (Eq. 25) */,
      v_fin = 0;  ///< v at s = 1 (Eq. 25)
  Scalar phi_in = 0;   ///< sign * arccos(h_in): theta_2 - theta_1 - 2 pi turns at the start
  Scalar sin_phi_in = 0;  ///< sin(phi_in), kept for evaluate_path()
  Scalar shape[kMaxShape] = {};  ///< free coefficients; shape[0] is b_4 of Eq. 28
  int n_shape = 1;               ///< number of free coefficients in use (degree of u(w) = 3 + n_shape)
  PlanPoly<Scalar> g_s;  ///< u~ - u~_in in s, u~ = u + alpha1 w (relative to the start: u itself can be huge)
  PlanPoly<Scalar> h_s;  ///< h (Eq. 31) as a polynomial in s
  PlanPoly<Scalar> b;    ///< u = sum b_i w^i (Eq. 28): b_0..b_3 from Eq. 30, b_4 free (for display)
  Range<Scalar> h_range{};  ///< exact min / max of h over the path; arg_min / arg_max are w values

  /// Degree of u(w).
  int degree() const { return 3 + n_shape; }
  /// The paper's free coefficient b_4.
  Scalar b4() const { return shape[0]; }
  /// min over w of 1 - |h(w)|: how far the path stays from a stretched or folded arm.
  Scalar margin() const {
    using std::fabs;
    const Scalar a = fabs(h_range.min), c = fabs(h_range.max);
    return Scalar(1) - (a > c ? a : c);
  }
};

/// A planned rest-to-rest maneuver of the CM-mounted arm: a CmPath and the quintic timing law of
/// duration T. Plain data: copy it, store it, evaluate it anywhere.
template <class Scalar>
struct Plan : CmPath<Scalar> {
  Scalar T = Scalar(1);  ///< duration, s
  /// The timing law (quintic rest-to-rest, Eq. 17a).
  TimingLaw<Scalar> timing() const { return TimingLaw<Scalar>{TimingKind::Quintic, T}; }
};

namespace detail {

// Eq. 30 solved in closed form, relative to the start: the cubic Hermite interpolant of g(0) = 0,
// g(1) = dg_total and the end slopes dg/ds = gs_in, gs_fin, plus the free part
// (w - w_in)^2 (w - w_fin)^2 * sum_k e_k (w - w_mid)^k, which leaves all four end conditions untouched.
// Returned as a polynomial in s = (w - w_in) / dw. Callers pass dg_total from angle differences, so
// that no large u_in, u_fin cancel.
template <class Scalar>
PlanPoly<Scalar> g_in_s(Scalar dg_total, Scalar gs_in, Scalar gs_fin, Scalar dw, const Scalar* e, int n_e) {
  PlanPoly<Scalar> g;
  g.n = 4 + n_e;
  const Scalar gi = gs_in, gf = gs_fin, du_total = dg_total;
  g.c[0] = Scalar(0);
  g.c[1] = gi;
  g.c[2] = Scalar(3) * du_total - Scalar(2) * gi - gf;
  g.c[3] = Scalar(-2) * du_total + gi + gf;
  // bump(s) = s^2 (s - 1)^2 = s^2 - 2 s^3 + s^4, times (s - 1/2)^k
  PlanPoly<Scalar> basis;
  basis.n = 5;
  basis.c[2] = Scalar(1);
  basis.c[3] = Scalar(-2);
  basis.c[4] = Scalar(1);
  Scalar scale = dw * dw * dw * dw;
  for (int k = 0; k < n_e; ++k) {
    for (int i = 0; i < basis.n; ++i) g.c[i] += e[k] * scale * basis.c[i];
    if (k + 1 == n_e) break;  // the next basis term would not fit (and is not needed)
    // basis <- basis * (s - 1/2)
    basis.c[basis.n] = Scalar(0);
    for (int i = basis.n; i >= 1; --i) basis.c[i] = basis.c[i - 1] - Scalar(0.5) * basis.c[i];
    basis.c[0] = Scalar(-0.5) * basis.c[0];
    ++basis.n;
    scale *= dw;
  }
  return g;
}

// The change of u~ = u + alpha1 w along a CM path, from Eq. 25 written in differences:
// alpha0 d theta_0 + alpha1 d theta_1 + alpha2 d theta_2 - alpha3 d sin(theta_1 - theta_2). Since
// du~/dw = -(v - alpha1) = -2 alpha3 h (Eqs. 25b, 31), u~ carries h without the alpha1 offset.
template <class Scalar>
Scalar cm_dutilde(const CmCoefficients<Scalar>& a, const Vector3<Scalar>& th_in, const Vector3<Scalar>& th_fin) {
  using std::sin;
  return a.alpha0 * (th_fin(0) - th_in(0)) + a.alpha1 * (th_fin(1) - th_in(1)) + a.alpha2 * (th_fin(2) - th_in(2)) -
         a.alpha3 * (sin(th_fin(1) - th_fin(2)) - sin(th_in(1) - th_in(2)));
}

// Input checks shared by every CM planner entry point (parameters, angles, shape).
template <class Scalar>
Status cm_path_inputs(const Vector3<Scalar>& theta_in, const Vector3<Scalar>& theta_fin, const Scalar* e, int n_e) {
  using std::fabs;
  using std::isfinite;
  if (!all_finite(theta_in)) return Status::error(ErrorCode::AngleNotFinite, "theta_in must be finite");
  if (!all_finite(theta_fin)) return Status::error(ErrorCode::AngleNotFinite, "theta_fin must be finite");
  if (!angles_in_range(theta_in)) return Status::error(ErrorCode::AngleOutOfRange, "theta_in must be within +-1e4 rad");
  if (!angles_in_range(theta_fin))
    return Status::error(ErrorCode::AngleOutOfRange, "theta_fin must be within +-1e4 rad");
  if (n_e < 1 || n_e > kMaxShape)
    return Status::error(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11 (1..8 free coefficients)");
  for (int i = 0; i < n_e; ++i)
    if (!isfinite(e[i])) return Status::error(ErrorCode::ShapeNotFinite, "b4 (free shape coefficient) must be finite", i);
  if (!(fabs(theta_fin(1) - theta_in(1)) >= Scalar(kMinJointTravel)))
    return Status::error(ErrorCode::JointDoesNotMove,
                         "theta1_fin - theta1_in is below 1e-9 rad: w = theta1 must move for the polynomial planner "
                         "(Eq. 17a)");
  return Status::success();
}

// The path for given coefficients, with every check except feasibility (its exact h range is filled in).
template <class Scalar>
Result<CmPath<Scalar>> cm_path_unchecked(const CmCoefficients<Scalar>& alpha, const SystemParams<Scalar>& params,
                                         const Vector3<Scalar>& theta_in, const Vector3<Scalar>& theta_fin,
                                         const Scalar* e, int n_e) {
  using std::cos;
  using std::fabs;
  using std::sin;
  using P = CmPath<Scalar>;
  const Status si = cm_path_inputs(theta_in, theta_fin, e, n_e);
  if (!si) return forward_error<P>(si);
  P pl;
  pl.params = params;
  pl.alpha = alpha;
  pl.k = inertia_constants(params);
  pl.theta_in = theta_in;
  pl.theta_fin = theta_fin;
  pl.n_shape = n_e;
  for (int i = 0; i < n_e; ++i) pl.shape[i] = e[i];

  const Vector3<Scalar> uvw_in = cm_forward(pl.alpha, theta_in);    // Eq. 25
  const Vector3<Scalar> uvw_fin = cm_forward(pl.alpha, theta_fin);  // Eq. 25
  pl.u_in = uvw_in(0);
  pl.v_in = uvw_in(1);
  pl.w_in = uvw_in(2);
  pl.u_fin = uvw_fin(0);
  pl.v_fin = uvw_fin(1);
  pl.w_fin = uvw_fin(2);
  const Scalar h_in = cm_h(pl.alpha, pl.v_in), h_fin = cm_h(pl.alpha, pl.v_fin);
  if (!(fabs(h_in) < Scalar(kHLimit)) || !(fabs(h_fin) < Scalar(kHLimit)))
    return make_error<P>(ErrorCode::SingularEndpoint,
                         "start or goal has the arm fully stretched or folded (|h| = 1 within 1e-10, theta2 - theta1 = "
                         "k pi): the inverse branch is undefined there");
  pl.branch = branch_of(theta_in);
  if (branch_of(theta_fin) != pl.branch)
    return make_error<P>(ErrorCode::DifferentBranches,
                         "start and goal have theta2 - theta1 on different branches (sign of sin(theta2 - theta1) or "
                         "number of turns differ): the arm would have to pass through |h| = 1");
  pl.phi_in = theta_in(2) - theta_in(1) - Scalar(2) * pi<Scalar>() * Scalar(pl.branch.turns);
  pl.sin_phi_in = sin(pl.phi_in);

  const Scalar dw = pl.w_fin - pl.w_in;
  const Scalar k2 = Scalar(-2) * pl.alpha.alpha3 * dw;  // dg/ds = k2 h
  pl.g_s = g_in_s(cm_dutilde(pl.alpha, theta_in, theta_fin), k2 * cos(theta_in(1) - theta_in(2)),
                  k2 * cos(theta_fin(1) - theta_fin(2)), dw, e, n_e);  // Eqs. 28, 30 in u~ = u + alpha1 w
  // Eq. 31: h = (v - alpha_1) / (2 alpha_3) = -(du~/ds) / (2 alpha_3 dw) (Eq. 29).
  pl.h_s = pl.g_s.derivative();
  for (int i = 0; i < pl.h_s.n; ++i) pl.h_s.c[i] /= k2;
  // Eq. 28 coefficients in powers of w: u(w) = u_in + g_s((w - w_in) / dw) - alpha1 (w - w_in).
  pl.b = pl.g_s.compose_affine(-pl.w_in / dw, Scalar(1) / dw);
  pl.b.c[0] += pl.u_in + pl.alpha.alpha1 * pl.w_in;
  pl.b.c[1] -= pl.alpha.alpha1;
  // Eqs. 32-33, exactly: range of h over s in [0, 1].
  Range<Scalar> r = range_on(pl.h_s, Scalar(0), Scalar(1));
  r.arg_min = pl.w_in + dw * r.arg_min;
  r.arg_max = pl.w_in + dw * r.arg_max;
  pl.h_range = r;
  pl.valid = (r.max < Scalar(kHLimit)) && (r.min > -Scalar(kHLimit));  // evaluable only where Eq. 27 holds
  return make_result(pl);
}

}  // namespace detail

/// The CM path of these coefficients without the feasibility check, for diagnostics (its exact h_range
/// says where Eq. 27 fails) and analysis; `valid` (evaluable) only when |h| < 1 on the whole path.
/// Fails only on bad inputs (parameters, angles, shape, end points, branches).
template <class Scalar>
Result<CmPath<Scalar>> cm_path_unchecked(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                         const Vector3<Scalar>& theta_fin, const Scalar* e, int n_e) {
  const auto a = cm_coefficients(params);
  if (!a) return forward_error<CmPath<Scalar>>(a.status);
  return detail::cm_path_unchecked(a.value, params, theta_in, theta_fin, e, n_e);
}

namespace detail {

template <class Scalar>
Scalar clamp_unit(Scalar x) {
  return x < Scalar(0) ? Scalar(0) : (x > Scalar(1) ? Scalar(1) : x);
}

// Eq. 26 with phi = theta_2 - theta_1 - 2 pi turns = sign * arccos(h) (h clamped to [-1, 1]): phi and sin(phi).
template <class Scalar>
void cm_phi(const CmPath<Scalar>& pl, Scalar& h, Scalar& phi, Scalar& sphi) {
  using std::acos;
  using std::sqrt;
  if (h > Scalar(1)) h = Scalar(1);
  if (h < Scalar(-1)) h = Scalar(-1);
  const Scalar sg = Scalar(pl.branch.sign);
  phi = sg * acos(h);
  sphi = sg * sqrt((Scalar(1) - h) * (Scalar(1) + h));
}

// Eq. 26a relative to the start: alpha_0 d theta_0 = d u - alpha_2 d theta_2 - alpha_3 d sin(phi), with
// du = u - u_in and dth2 = theta_2 - theta_2,in.
template <class Scalar>
Scalar cm_theta0(const CmPath<Scalar>& pl, Scalar du, Scalar dth2, Scalar sphi) {
  const CmCoefficients<Scalar>& a = pl.alpha;
  return pl.theta_in(0) + (du - a.alpha2 * dth2 - a.alpha3 * (sphi - pl.sin_phi_in)) / a.alpha0;
}

}  // namespace detail

/// theta_0 alone of a CM path at s (clamped to [0, 1]): evaluate_path(pl, s).theta(0) by the same operations,
/// without the other angles and the derivatives (Eq. 26a).
template <class Scalar>
Scalar path_theta0(const CmPath<Scalar>& pl, Scalar s) {
  s = detail::clamp_unit(s);
  const Scalar dw = pl.w_fin - pl.w_in;
  Scalar h = pl.h_s(s), phi, sphi;
  detail::cm_phi(pl, h, phi, sphi);
  return detail::cm_theta0(pl, pl.g_s(s) - pl.alpha.alpha1 * dw * s, dw * s + (phi - pl.phi_in), sphi);  // Eq. 26a
}

/// The point of a CM path at s (clamped to [0, 1]): Eq. 26 along u(w), with derivatives in s.
template <class Scalar>
PathPoint<Scalar> evaluate_path(const CmPath<Scalar>& pl, Scalar s) {
  const CmCoefficients<Scalar>& a = pl.alpha;
  s = detail::clamp_unit(s);
  const Scalar dw = pl.w_fin - pl.w_in;
  Scalar G[3], Hh[3];
  pl.g_s.eval_derivatives(s, G);  // Eq. 28 and its s-derivatives
  pl.h_s.eval_derivatives(s, Hh);
  Scalar h = Hh[0], phi, sphi;
  detail::cm_phi(pl, h, phi, sphi);  // Eq. 26
  const Scalar h_s = Hh[1], h_ss = Hh[2];
  const Scalar cphi = h;
  // cos(phi) = h  =>  -sin(phi) phi_s = h_s,  -sin(phi) phi_ss - cos(phi) phi_s^2 = h_ss.
  const Scalar phi_s = -h_s / sphi;
  const Scalar phi_ss = -(h_ss + cphi * phi_s * phi_s) / sphi;
  PathPoint<Scalar> p;
  p.s = s;
  const Scalar du = G[0] - a.alpha1 * dw * s, du_s = G[1] - a.alpha1 * dw;  // u - u_in and du/ds
  p.u = pl.u_in + du;
  p.v = a.alpha1 + Scalar(2) * a.alpha3 * h;  // Eq. 17c: v = -du/dw (Eq. 31 inverted)
  p.w = pl.w_in + dw * s;
  p.h = h;
  const Scalar dth2 = dw * s + (phi - pl.phi_in);  // theta_2 - theta_2,in (Eq. 26c)
  const Scalar th2_s = dw + phi_s, th2_ss = phi_ss;
  const Scalar th0 = detail::cm_theta0(pl, du, dth2, sphi);  // Eq. 26a
  const Scalar th0_s = (du_s - a.alpha2 * th2_s - a.alpha3 * cphi * phi_s) / a.alpha0;
  const Scalar th0_ss = (G[2] - a.alpha2 * th2_ss - a.alpha3 * (cphi * phi_ss - sphi * phi_s * phi_s)) / a.alpha0;
  p.theta << th0, p.w, pl.theta_in(2) + dth2;  // Eq. 26b: theta_1 = w
  p.theta_s << th0_s, dw, th2_s;
  p.theta_ss << th0_ss, Scalar(0), th2_ss;
  return p;
}

namespace detail {

template <class Scalar>
Vector3<Scalar> theta_of(const PathPoint<Scalar>& p) {
  return p.theta;
}
template <class Scalar>
Vector3<Scalar> theta_of(const Result<PathPoint<Scalar>>& p) {
  return p ? p.value.theta : Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
}

// Every plan ends where it was asked to: the path at s = 0 and s = 1 against theta_in and theta_fin.
template <class PathT>
Status check_endpoints(const PathT& path) {
  using Scalar = typename std::decay<decltype(path.theta_in(0))>::type;
  const Scalar e0 = (theta_of(evaluate_path(path, Scalar(0))) - path.theta_in).cwiseAbs().maxCoeff();
  const Scalar e1 = (theta_of(evaluate_path(path, Scalar(1))) - path.theta_fin).cwiseAbs().maxCoeff();
  const Scalar tol = goal_tolerance<Scalar>();
  if (!(e0 <= tol) || !(e1 <= tol))
    return Status::error(ErrorCode::GoalMissed,
                         "the planned path misses its start or goal by more than 1e-9 rad (ill-conditioned parameters: "
                         "the transform loses the precision the goal needs)");
  return Status::success();
}

}  // namespace detail

/// The CM path for given free shape coefficients e[0..n_e) (e[0] = b_4), with feasibility
/// |h(w)| < 1 on the whole path decided exactly from the end points and the real roots of h'
/// (Eqs. 31-33), and the end points checked against theta_in and theta_fin.
template <class Scalar>
Result<CmPath<Scalar>> make_cm_path(const CmCoefficients<Scalar>& alpha, const SystemParams<Scalar>& params,
                                    const Vector3<Scalar>& theta_in, const Vector3<Scalar>& theta_fin,
                                    const Scalar* e, int n_e) {
  auto r = detail::cm_path_unchecked(alpha, params, theta_in, theta_fin, e, n_e);
  if (!r) return r;
  const Range<Scalar>& hr = r.value.h_range;
  if (!(hr.max < Scalar(kHLimit)) || !(hr.min > -Scalar(kHLimit)))
    return make_error<CmPath<Scalar>>(ErrorCode::HOutOfRange,
                                      "|h(w)| reaches 1 on the path (Eq. 27 violated, or within 1e-10 of it): the goal "
                                      "attitude is not reachable with this b4; see the b4 interval and the reachable "
                                      "attitudes of this goal");
  const Status se = detail::check_endpoints(r.value);
  if (!se) return forward_error<CmPath<Scalar>>(se);
  return r;
}

namespace detail {
template <class Scalar>
Status check_duration(Scalar T) {
  using std::isfinite;
  if (!isfinite(T) || !(T > Scalar(0))) return Status::error(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  if (!(T >= Scalar(kMinDuration) && T <= Scalar(kMaxDuration)))
    return Status::error(ErrorCode::DurationInvalid, "duration T must be in [1e-6, 1e9] s");
  return Status::success();
}
}  // namespace detail

/// A plan: the path for the given free shape coefficients e[0..n_e) (e[0] = b_4, see make_cm_path)
/// with the quintic timing law of duration T (Eqs. 17, 28-31).
template <class Scalar>
Result<Plan<Scalar>> plan_with_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                     const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e, int n_e) {
  using P = Plan<Scalar>;
  const auto a = cm_coefficients(params);
  if (!a) return forward_error<P>(a.status);
  const Status sd = detail::check_duration(T);
  if (!sd) return forward_error<P>(sd);
  const auto path = make_cm_path(a.value, params, theta_in, theta_fin, e, n_e);
  if (!path) return forward_error<P>(path.status);
  P pl;
  static_cast<CmPath<Scalar>&>(pl) = path.value;
  pl.T = T;
  return make_result(pl);
}

/// Eqs. 28-31 with the quartic u(w) of the paper (one free coefficient, b_4).
template <class Scalar>
Result<Plan<Scalar>> plan(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                          const Vector3<Scalar>& theta_fin, Scalar T, Scalar b4 = Scalar(1)) {
  return plan_with_shape(params, theta_in, theta_fin, T, &b4, 1);
}

/// State at time t (clamped to [0, T]: before and after the maneuver the system is at rest).
/// Everything is analytic: the path's s-derivatives (Eq. 26 along u = g(w)) through the timing law.
template <class Scalar>
Result<PlanState<Scalar>> evaluate(const Plan<Scalar>& pl, Scalar t) {
  using std::isfinite;
  if (!pl.valid) return make_error<PlanState<Scalar>>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  const TimingPoint<Scalar> tp = pl.timing().at(t);  // Eq. 17a: w = f(t)
  return make_result(state_from(pl.k, evaluate_path(pl, tp.s), tp, t));
}

/// Peak magnitudes over the maneuver, from n uniform samples of the analytic state.
template <class Scalar>
struct PlanPeaks {
  Vector2<Scalar> q_dot = Vector2<Scalar>::Zero();  ///< max |q1_dot|, |q2_dot|, rad/s
  Scalar theta0_dot = 0;                            ///< max |theta0_dot|, rad/s
  Vector2<Scalar> tau = Vector2<Scalar>::Zero();    ///< max |tau_1|, |tau_2|, N m
};

/// Most samples a peaks() or peaks_general() call takes (OptionInvalid above; the work is linear in n_samples).
constexpr int kMaxPeakSamples = 1000000;

/// The peaks of a plan from n_samples uniform samples on [0, T], n_samples in [2, kMaxPeakSamples]
/// (OptionInvalid otherwise); PlanInvalid for a plan not made by a planner.
template <class Scalar>
Result<PlanPeaks<Scalar>> peaks(const Plan<Scalar>& pl, int n_samples = 2001) {
  using std::fabs;
  PlanPeaks<Scalar> pk;
  if (n_samples < 2 || n_samples > kMaxPeakSamples)
    return make_error<PlanPeaks<Scalar>>(ErrorCode::OptionInvalid, "n_samples must be in [2, 1000000]");
  for (int i = 0; i < n_samples; ++i) {
    FFPLAN_WORK_HOOK();
    const Scalar t = pl.T * Scalar(i) / Scalar(n_samples - 1);
    const auto st = evaluate(pl, t);
    if (!st) return forward_error<PlanPeaks<Scalar>>(st.status);
    pk.q_dot = pk.q_dot.cwiseMax(st.value.q_dot.cwiseAbs());
    pk.tau = pk.tau.cwiseMax(st.value.tau.cwiseAbs());
    if (fabs(st.value.theta_dot(0)) > pk.theta0_dot) pk.theta0_dot = fabs(st.value.theta_dot(0));
  }
  return make_result(pk);
}

}  // namespace ffplan
