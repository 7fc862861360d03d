// ffplan: the polynomial planner of Section III (Eqs. 17, 28-31) for the CM-mounted arm:
// w = f(t) a quintic rest-to-rest law, u = g(w) a polynomial meeting the end conditions (Eq. 30),
// v = -g'(w), and the joint motion recovered through the inverse transform (Eq. 26).
#pragma once

#include <cmath>

#include "ffplan/dynamics.hpp"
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
constexpr double kMaxDuration = 1e9;
/// Smallest travel of w = theta_1 the planner accepts, rad.
constexpr double kMinJointTravel = 1e-9;
/// Largest |h| a plan may reach (Eq. 27 with a margin of 1e-10): at |h| = 1 the joint rates of Eq. 26
/// are 0/0, and within rounding of it they are not representable.
constexpr double kHLimit = 1.0 - 1e-10;

template <class Scalar>
using PlanPoly = Polynomial<Scalar, kPolyCap>;

/// A planned rest-to-rest maneuver. Plain data: copy it, store it, evaluate it anywhere.
template <class Scalar>
struct Plan {
  SystemParams<Scalar> params;
  CmCoefficients<Scalar> alpha{};
  InertiaConstants<Scalar> k{};
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< (theta_0, theta_1, theta_2) at t = 0
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< requested goal at t = T
  Scalar T = Scalar(1);                                 ///< duration, s
  Branch branch{};                                      ///< inverse branch used throughout
  Scalar w_in = 0, w_fin = 0, u_in = 0, u_fin = 0, v_in = 0, v_fin = 0;  ///< end values, Eq. 25
  Scalar shape[kMaxShape] = {};  ///< free coefficients; shape[0] is b_4 of Eq. 28
  int n_shape = 1;               ///< number of free coefficients in use (degree of u(w) = 3 + n_shape)
  PlanPoly<Scalar> g_s;  ///< u as a polynomial in s = (w - w_in) / (w_fin - w_in)
  PlanPoly<Scalar> h_s;  ///< h (Eq. 31) as a polynomial in s
  PlanPoly<Scalar> b;    ///< u = sum b_i w^i (Eq. 28): b_0..b_3 from Eq. 30, b_4 free
  Range<Scalar> h_range{};  ///< exact min / max of h over the path; arg_min / arg_max are w values

  int degree() const { return 3 + n_shape; }
  Scalar b4() const { return shape[0]; }
  /// min over w of 1 - |h(w)|: how far the path stays from a stretched or folded arm.
  Scalar margin() const {
    using std::fabs;
    const Scalar a = fabs(h_range.min), c = fabs(h_range.max);
    return Scalar(1) - (a > c ? a : c);
  }
};

/// The state of a plan at one time: absolute and relative angles with two derivatives,
/// the transform variables, h and the joint torques of Eq. 1.
template <class Scalar>
struct PlanState {
  Scalar t = 0;
  Vector3<Scalar> theta, theta_dot, theta_ddot;  ///< absolute (theta_0, theta_1, theta_2)
  Vector2<Scalar> q, q_dot, q_ddot;              ///< relative (q_1, q_2)
  Vector2<Scalar> tau;                           ///< joint torques, N m (Eq. 1)
  Scalar u = 0, v = 0, w = 0, h = 0;
};

namespace detail {

// Eq. 30 solved in closed form: the cubic Hermite interpolant of (u, du/dw = -v) at both ends,
// plus the free part (w - w_in)^2 (w - w_fin)^2 * sum_k e_k (w - w_mid)^k, which leaves all four
// end conditions untouched. Returned as a polynomial in s = (w - w_in) / dw.
template <class Scalar>
PlanPoly<Scalar> g_in_s(Scalar u_in, Scalar u_fin, Scalar v_in, Scalar v_fin, Scalar dw, const Scalar* e,
                        int n_e) {
  PlanPoly<Scalar> g;
  g.n = 4 + n_e;
  const Scalar gi = -v_in * dw, gf = -v_fin * dw;  // dg/ds at the ends
  g.c[0] = u_in;
  g.c[1] = gi;
  g.c[2] = Scalar(-3) * u_in - Scalar(2) * gi + Scalar(3) * u_fin - gf;
  g.c[3] = Scalar(2) * u_in + gi - Scalar(2) * u_fin + gf;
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

}  // namespace detail

/// Builds the plan for given free shape coefficients e[0..n_e) (e[0] = b_4). Checks every input
/// and the feasibility |h(w)| < 1 on the whole path, decided exactly from the end points and the
/// real roots of h' (Eqs. 31-33). On HOutOfRange the returned value still holds the plan (with
/// its h_range) for diagnostics.
template <class Scalar>
Result<Plan<Scalar>> plan_with_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                     const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e, int n_e) {
  using std::fabs;
  using std::isfinite;
  using P = Plan<Scalar>;
  const auto a = cm_coefficients(params);
  if (!a) return {{}, a.status};
  if (!isfinite(T) || !(T > Scalar(0)))
    return make_error<P>(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  if (!(T >= Scalar(kMinDuration) && T <= Scalar(kMaxDuration)))
    return make_error<P>(ErrorCode::DurationInvalid, "duration T must be in [1e-6, 1e9] s");
  if (!detail::all_finite(theta_in)) return make_error<P>(ErrorCode::AngleNotFinite, "theta_in must be finite");
  if (!detail::all_finite(theta_fin)) return make_error<P>(ErrorCode::AngleNotFinite, "theta_fin must be finite");
  if (!detail::angles_in_range(theta_in))
    return make_error<P>(ErrorCode::AngleOutOfRange, "theta_in must be within +-1e4 rad");
  if (!detail::angles_in_range(theta_fin))
    return make_error<P>(ErrorCode::AngleOutOfRange, "theta_fin must be within +-1e4 rad");
  if (n_e < 1 || n_e > kMaxShape)
    return make_error<P>(ErrorCode::ShapeNotFinite, "the number of free shape coefficients must be 1..8");
  for (int i = 0; i < n_e; ++i)
    if (!isfinite(e[i])) return make_error<P>(ErrorCode::ShapeNotFinite, "b4 (free shape coefficient) must be finite");
  if (!(fabs(theta_fin(1) - theta_in(1)) >= Scalar(kMinJointTravel)))
    return make_error<P>(ErrorCode::JointDoesNotMove,
                         "theta1_fin - theta1_in is below 1e-9 rad: w = theta1 must move for the polynomial planner "
                         "(Eq. 17a)");
  P pl;
  pl.params = params;
  pl.alpha = a.value;
  pl.k = inertia_constants(params);
  pl.theta_in = theta_in;
  pl.theta_fin = theta_fin;
  pl.T = T;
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

  const Scalar dw = pl.w_fin - pl.w_in;
  pl.g_s = detail::g_in_s(pl.u_in, pl.u_fin, pl.v_in, pl.v_fin, dw, e, n_e);  // Eqs. 28, 30
  // Eq. 31: h = (v - alpha_1) / (2 alpha_3), v = -du/dw = -(dg/ds) / dw (Eq. 29).
  pl.h_s = pl.g_s.derivative();
  const Scalar hs = Scalar(-1) / (dw * Scalar(2) * pl.alpha.alpha3);
  for (int i = 0; i < pl.h_s.n; ++i) pl.h_s.c[i] *= hs;
  pl.h_s.c[0] -= pl.alpha.alpha1 / (Scalar(2) * pl.alpha.alpha3);
  // Eq. 28 coefficients in powers of w: g(w) = g_s((w - w_in) / dw).
  pl.b = pl.g_s.compose_affine(-pl.w_in / dw, Scalar(1) / dw);
  // Eqs. 32-33, exactly: range of h over s in [0, 1].
  Range<Scalar> r = range_on(pl.h_s, Scalar(0), Scalar(1));
  r.arg_min = pl.w_in + dw * r.arg_min;
  r.arg_max = pl.w_in + dw * r.arg_max;
  pl.h_range = r;
  if (!(r.max < Scalar(kHLimit)) || !(r.min > -Scalar(kHLimit)))
    return Result<P>{pl, Status::error(ErrorCode::HOutOfRange,
                                       "|h(w)| reaches 1 on the path (Eq. 27 violated, or within 1e-10 of it): the goal attitude is not "
                                       "reachable with this b4; see reachable_attitudes() and b4_interval()")};
  return make_result(pl);
}

// Eqs. 28-31 with the quartic u(w) of the paper (one free coefficient, b_4).
template <class Scalar>
Result<Plan<Scalar>> plan(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                          const Vector3<Scalar>& theta_fin, Scalar T, Scalar b4 = Scalar(1)) {
  return plan_with_shape(params, theta_in, theta_fin, T, &b4, 1);
}

/// State at time t (clamped to [0, T]: before and after the maneuver the system is at rest).
/// Everything is analytic: chain rule through the timing law, u = g(w) and the inverse (Eq. 26).
template <class Scalar>
Result<PlanState<Scalar>> evaluate(const Plan<Scalar>& pl, Scalar t) {
  using std::acos;
  using std::isfinite;
  using std::sqrt;
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  const CmCoefficients<Scalar>& a = pl.alpha;
  Scalar tc = t < Scalar(0) ? Scalar(0) : (t > pl.T ? pl.T : t);
  Scalar sd[4];
  QuinticTiming<Scalar>::eval(tc / pl.T, sd);  // Eq. 17a: w = f(t)
  const Scalar dw = pl.w_fin - pl.w_in;
  const Scalar s = sd[0];
  const Scalar w = pl.w_in + dw * s;
  const Scalar w_t = dw * sd[1] / pl.T;
  const Scalar w_tt = dw * sd[2] / (pl.T * pl.T);
  Scalar G[3], Hh[3];
  pl.g_s.eval_derivatives(s, G);  // Eq. 28 and its w-derivatives
  pl.h_s.eval_derivatives(s, Hh);
  const Scalar g_w = G[1] / dw, g_ww = G[2] / (dw * dw);
  Scalar h = Hh[0];
  const Scalar h_w = Hh[1] / dw, h_ww = Hh[2] / (dw * dw);
  if (h > Scalar(1)) h = Scalar(1);
  if (h < Scalar(-1)) h = Scalar(-1);
  const Scalar h_t = h_w * w_t;
  const Scalar h_tt = h_ww * w_t * w_t + h_w * w_tt;
  // Eq. 26 with phi = theta_2 - theta_1 - 2 pi turns = sign * arccos(h).
  const Scalar sg = Scalar(pl.branch.sign);
  const Scalar phi = sg * acos(h);
  const Scalar sphi = sg * sqrt((Scalar(1) - h) * (Scalar(1) + h));
  const Scalar cphi = h;
  // cos(phi) = h  =>  -sin(phi) phi_t = h_t,  -sin(phi) phi_tt - cos(phi) phi_t^2 = h_tt.
  const Scalar phi_t = -h_t / sphi;
  const Scalar phi_tt = -(h_tt + cphi * phi_t * phi_t) / sphi;
  PlanState<Scalar> st;
  st.t = t;
  st.u = G[0];
  st.v = -g_w;  // Eq. 17c
  st.w = w;
  st.h = h;
  const Scalar th2 = w + phi + Scalar(2) * pi<Scalar>() * Scalar(pl.branch.turns);  // Eq. 26c
  const Scalar th2_t = w_t + phi_t, th2_tt = w_tt + phi_tt;
  const Scalar u_t = g_w * w_t, u_tt = g_ww * w_t * w_t + g_w * w_tt;
  const Scalar th0 = (st.u - a.alpha2 * th2 - a.alpha3 * sphi) / a.alpha0;  // Eq. 26a
  const Scalar th0_t = (u_t - a.alpha2 * th2_t - a.alpha3 * cphi * phi_t) / a.alpha0;
  const Scalar th0_tt = (u_tt - a.alpha2 * th2_tt - a.alpha3 * (cphi * phi_tt - sphi * phi_t * phi_t)) / a.alpha0;
  st.theta << th0, w, th2;  // Eq. 26b: theta_1 = w
  st.theta_dot << th0_t, w_t, th2_t;
  st.theta_ddot << th0_tt, w_tt, th2_tt;
  st.q << w - th0, th2 - w;
  st.q_dot << w_t - th0_t, phi_t;
  st.q_ddot << w_tt - th0_tt, phi_tt;
  st.tau = joint_torques(pl.k, st.q, st.q_dot, st.q_ddot);  // Eq. 1
  return make_result(st);
}

/// Peak magnitudes over the maneuver, from n uniform samples of the analytic state.
template <class Scalar>
struct PlanPeaks {
  Vector2<Scalar> q_dot = Vector2<Scalar>::Zero();  ///< max |q1_dot|, |q2_dot|, rad/s
  Scalar theta0_dot = 0;                            ///< max |theta0_dot|, rad/s
  Vector2<Scalar> tau = Vector2<Scalar>::Zero();    ///< max |tau_1|, |tau_2|, N m
};

template <class Scalar>
PlanPeaks<Scalar> peaks(const Plan<Scalar>& pl, int n_samples = 2001) {
  using std::fabs;
  PlanPeaks<Scalar> pk;
  if (n_samples < 2) n_samples = 2;
  for (int i = 0; i < n_samples; ++i) {
    const Scalar t = pl.T * Scalar(i) / Scalar(n_samples - 1);
    const auto st = evaluate(pl, t).value;
    pk.q_dot = pk.q_dot.cwiseMax(st.q_dot.cwiseAbs());
    pk.tau = pk.tau.cwiseMax(st.tau.cwiseAbs());
    if (fabs(st.theta_dot(0)) > pk.theta0_dot) pk.theta0_dot = fabs(st.theta_dot(0));
  }
  return pk;
}

}  // namespace ffplan
