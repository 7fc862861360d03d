// ffplan: time laws for a plan's geometric path under actuator limits: the minimum-duration quintic
// (limits.hpp), the time-optimal law by the reachability analysis of TOPP-RA (H. Pham and Q.-C. Pham,
// "A new approach to time-optimal path parameterization based on reachability analysis", IEEE T-RO 2018),
// and a smoothed (bounded-jerk) variant of it. A RetimedPlan is the path of a plan with one of these laws;
// evaluate(RetimedPlan, t) gives the same PlanState as the planners, so verify_attitude and simulate
// accept it unchanged.
//
// Along a path q(s), s in [0, 1], with x = s_dot^2 and u = s_ddot (reduced dynamics, Eq. 1):
//   q_dot = q_s s_dot,  q_ddot = q_s u + q_ss x,  tau = a(s) u + b(s) x,
//   a = H(q) q_s,  b = H(q) q_ss + C(q, q_s) q_s   (C is linear in its rate argument).
// Core rules: no heap, no exceptions, templated on Scalar; all storage is fixed-size (the workspace and
// the RetimedPlan are large: keep them static or on a big enough stack).
#pragma once

#include <cmath>
#include <limits>

#include "ffplan/dynamics.hpp"
#include "ffplan/limits.hpp"
#include "ffplan/path.hpp"
#include "ffplan/status.hpp"
#include "ffplan/timing.hpp"

namespace ffplan {

/// Most knots of a time-optimal grid (1000 intervals).
constexpr int kMaxToppKnots = 1001;

/// Which time law a RetimedPlan follows.
enum class TimingMethod : int {
  Quintic = 0,  ///< s(t / T) of Eq. 17a with the shortest T (minimum_duration())
  TimeOptimal,  ///< TOPP-RA on a grid of s: piecewise-constant s_ddot, bang-bang torques
  Smooth,       ///< the time-optimal law averaged over a sliding window (continuous torques, bounded jerk)
};

/// Stable short name of a timing method.
constexpr const char* to_string(TimingMethod m) {
  switch (m) {
    case TimingMethod::Quintic: return "quintic";
    case TimingMethod::TimeOptimal: return "time_optimal";
    case TimingMethod::Smooth: return "smooth";
  }
  return "unknown";
}

/// A tabulated time law s(t) on [0, T] (TimeOptimal, Smooth) or the quintic of duration T (Quintic).
/// TimeOptimal: on the knots s[0] = 0 < s[1] < ... < s[n-1] = 1 the raw law has s_dot = s_d[i] at raw time
/// t[i] and the constant s_ddot = s_dd[i] on interval i (so s_dot^2 is linear in s there); the law is the raw
/// one stretched in time: s(t) = s_raw(t / stretch). Smooth: s(t) = (1/w) int_{tau - w}^{tau} s_raw,
/// tau = t / stretch.
template <class Scalar>
struct RetimingLaw {
  TimingMethod method = TimingMethod::Quintic;  ///< the kind of law (Quintic, TimeOptimal or Smooth)
  int n = 0;                           ///< knots of the raw law (0 for Quintic)
  Scalar s[kMaxToppKnots];             ///< the knots in s (path_grid())
  Scalar s_d[kMaxToppKnots];           ///< s_dot of the raw law at the knots
  Scalar t[kMaxToppKnots];             ///< raw time at the knots, t[0] = 0
  Scalar s_dd[kMaxToppKnots];          ///< constant s_ddot of the raw law on interval i (n - 1 used)
  Scalar S1[kMaxToppKnots];            ///< int_0^{t[i]} s_raw dt (the smoothed law)
  ActiveBound active[kMaxToppKnots];   ///< TimeOptimal: the bound nearest its limit on interval i
  Scalar usage[kMaxToppKnots];         ///< its peak value / limit on interval i (1: active)
  Scalar t_raw = 0;                    ///< duration of the raw law, t[n - 1]
  Scalar window = 0;                   ///< Smooth: averaging window w, raw seconds
  Scalar stretch = 1;                  ///< time scale k of the raw (or smoothed) law
  Scalar T = 0;                        ///< total duration: Quintic its T; else stretch * (t_raw + window)
  ActiveBound limiting{};              ///< the bound that sets the duration (usage exactly 1)
  Scalar t_limiting = 0;               ///< where it is reached, s
};

/// The geometric path of a plan with another time law. Plain data (about 60 kB + the plan).
template <class PlanT>
struct RetimedPlan {
  using Scalar = plan_scalar_t<PlanT>;  ///< the plan's scalar type
  PlanT base{};                          ///< the path (Quintic: the plan with T = law.T)
  RetimingLaw<Scalar> law{};             ///< the time law s(t)
  SystemParams<Scalar> params{};         ///< base.params (for verify_attitude and simulate)
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< base.theta_in, rad
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< base.theta_fin, rad
  Scalar T = 0;                          ///< = law.T
};

/// Storage of the time-optimal passes for up to kMaxToppKnots knots (about 110 kB; keep it static).
template <class Scalar>
struct ToppWorkspace {
  Scalar a[kMaxToppKnots][2] /**< a of tau = a u + b x at the knots */,
      b[kMaxToppKnots][2];  ///< b of tau = a u + b x at the knots
  Scalar q_s[kMaxToppKnots][2] /**< dq / ds at the knots */, q_ss[kMaxToppKnots][2];  ///< d2q / ds2 at the knots
  Scalar s[kMaxToppKnots];   ///< the knots
  Scalar pilot[4 * (kMaxToppKnots - 1) + 1];  ///< the knot placement's integral (path_grid())
  Scalar hi[kMaxToppKnots];  ///< controllable sets K_i = [0, hi[i]] of x = s_dot^2
  Scalar x[kMaxToppKnots];   ///< the forward pass
};

namespace detail {

// Raw law (piecewise-constant s_ddot), extended by rest before 0 and after t_raw.
template <class Scalar>
int law_interval(const RetimingLaw<Scalar>& L, Scalar tau) {
  int lo = 0, hi = L.n - 1;  // t[lo] <= tau < t[hi]
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    if (L.t[mid] <= tau) lo = mid; else hi = mid;
  }
  return lo;
}

template <class Scalar>
TimingPoint<Scalar> raw_at(const RetimingLaw<Scalar>& L, Scalar tau) {
  TimingPoint<Scalar> p;
  if (!(tau > Scalar(0))) return p;
  if (!(tau < L.t_raw)) {
    p.s = Scalar(1);
    return p;
  }
  const int i = law_interval(L, tau);
  const Scalar dt = tau - L.t[i], u = L.s_dd[i];
  p.s = L.s[i] + dt * (L.s_d[i] + Scalar(0.5) * u * dt);
  p.s_t = L.s_d[i] + u * dt;
  p.s_tt = u;
  if (p.s > Scalar(1)) p.s = Scalar(1);
  return p;
}

// int_0^tau s_raw (the raw law extended by s = 0 before 0 and s = 1 after t_raw).
template <class Scalar>
Scalar raw_integral(const RetimingLaw<Scalar>& L, Scalar tau) {
  if (!(tau > Scalar(0))) return Scalar(0);
  if (!(tau < L.t_raw)) return L.S1[L.n - 1] + (tau - L.t_raw);
  const int i = law_interval(L, tau);
  const Scalar dt = tau - L.t[i];
  return L.S1[i] + dt * (L.s[i] + dt * (L.s_d[i] / Scalar(2) + dt * L.s_dd[i] / Scalar(6)));
}

// The smoothed law before the stretch: s_f(tau) = (S(tau) - S(tau - w)) / w; its derivatives are
// differences of the raw law: s_f' = (s(tau) - s(tau - w)) / w, s_f'' = (s_dot(tau) - s_dot(tau - w)) / w.
template <class Scalar>
TimingPoint<Scalar> smooth_at(const RetimingLaw<Scalar>& L, Scalar tau) {
  const Scalar w = L.window;
  const TimingPoint<Scalar> p1 = raw_at(L, tau), p0 = raw_at(L, tau - w);
  TimingPoint<Scalar> p;
  p.s = (raw_integral(L, tau) - raw_integral(L, tau - w)) / w;
  p.s_t = (p1.s - p0.s) / w;
  p.s_tt = (p1.s_t - p0.s_t) / w;
  if (p.s < Scalar(0)) p.s = Scalar(0);
  if (p.s > Scalar(1)) p.s = Scalar(1);
  return p;
}

}  // namespace detail

/// s, s_dot, s_ddot of the law at time t (clamped to [0, T]: at rest before and after).
template <class Scalar>
TimingPoint<Scalar> law_at(const RetimingLaw<Scalar>& L, Scalar t) {
  TimingPoint<Scalar> p;
  if (!(t > Scalar(0))) return p;
  if (!(t < L.T)) {
    p.s = Scalar(1);
    return p;
  }
  if (L.method == TimingMethod::Quintic) return TimingLaw<Scalar>{TimingKind::Quintic, L.T}.at(t);  // Eq. 17a
  const Scalar k = L.stretch, tau = t / k;
  p = L.method == TimingMethod::Smooth ? detail::smooth_at(L, tau) : detail::raw_at(L, tau);
  p.s_t /= k;
  p.s_tt /= k * k;
  return p;
}

/// The inverse of the law: the time at which it reaches path parameter s in [0, 1].
template <class Scalar>
Scalar time_at(const RetimingLaw<Scalar>& L, Scalar s) {
  using std::sqrt;
  if (!(s > Scalar(0))) return Scalar(0);
  if (!(s < Scalar(1))) return L.T;
  if (L.method == TimingMethod::Quintic) return L.T * detail::quintic_inverse(s);
  if (L.method == TimingMethod::TimeOptimal) {
    int i = 0, hi = L.n - 1;  // s[i] <= s < s[hi]
    while (hi - i > 1) {
      const int mid = (i + hi) / 2;
      if (L.s[mid] <= s) i = mid; else hi = mid;
    }
    const Scalar ds = s - L.s[i], v = L.s_d[i], u = L.s_dd[i];
    Scalar disc = v * v + Scalar(2) * u * ds;
    if (disc < Scalar(0)) disc = Scalar(0);
    const Scalar den = v + sqrt(disc);
    const Scalar dt = den > Scalar(0) ? Scalar(2) * ds / den : Scalar(0);
    return L.stretch * (L.t[i] + dt);
  }
  // Smoothed law: monotone, bisection on [0, H] down to the width 4 eps H. Each step halves the width (up to a
  // rounding of half an ulp of H), so 3 - log2(eps) steps end it (55 for double, 26 for float): the cap of 200 is
  // never reached.
  Scalar lo = 0, hi = L.t_raw + L.window;
  const Scalar width = Scalar(4) * std::numeric_limits<Scalar>::epsilon() * hi;
  for (int it = 0; it < 200 && hi - lo > width; ++it) {
    FFPLAN_WORK_HOOK();
    const Scalar mid = (lo + hi) / Scalar(2);
    if (detail::smooth_at(L, mid).s < s) lo = mid; else hi = mid;
  }
  return L.stretch * (lo + hi) / Scalar(2);
}

/// State of a retimed plan at time t (clamped to [0, T]): the base plan's path at s(t), with
/// theta_dot = theta_s s_dot, theta_ddot = theta_ss s_dot^2 + theta_s s_ddot and the torques of Eq. 1.
/// u, v, w, h are the base plan's at the same path point.
template <class PlanT>
Result<PlanState<plan_scalar_t<PlanT>>> evaluate(const RetimedPlan<PlanT>& r, plan_scalar_t<PlanT> t) {
  using Scalar = plan_scalar_t<PlanT>;
  using std::isfinite;
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  if (r.law.method == TimingMethod::Quintic) return evaluate(r.base, t);
  const TimingPoint<Scalar> tp = law_at(r.law, t);
  const auto p = detail::path_at(r.base, tp.s);
  if (!p) return forward_error<PlanState<Scalar>>(p.status);
  return make_result(state_from(r.base.k, p.value, tp, t));  // chain rule and Eq. 1
}

namespace detail {

template <class Scalar>
struct Lin {  // c0 + c1 x
  Scalar c0, c1;
};

// The constraints of one TOPP-RA stage (interval i, unknowns x = x_i and u = u_i, x_{i+1} = x + 2 delta u)
// as bounds on u that are linear in x: max_p lo_p(x) <= u <= min_q up_q(x), and x <= x_cap.
template <class Scalar>
struct Stage {
  Lin<Scalar> lo[9], up[9];
  int n_lo = 0, n_up = 0;
  Scalar x_cap = std::numeric_limits<Scalar>::infinity();

  // |A u + B x| <= c (c = +inf: no constraint).
  void add(Scalar A, Scalar B, Scalar c) {
    using std::fabs;
    if (!(c < std::numeric_limits<Scalar>::infinity())) return;
    if (A == Scalar(0)) {
      if (B != Scalar(0) && c / fabs(B) < x_cap) x_cap = c / fabs(B);
      return;
    }
    const Lin<Scalar> l{-c / A, -B / A}, h{c / A, -B / A};
    lo[n_lo++] = A > Scalar(0) ? l : h;
    up[n_up++] = A > Scalar(0) ? h : l;
  }
  // 0 <= x + 2 delta u <= x_next_max: reachability of the next controllable set.
  void add_next(Scalar two_delta, Scalar x_next_max) {
    lo[n_lo++] = Lin<Scalar>{Scalar(0), Scalar(-1) / two_delta};
    up[n_up++] = Lin<Scalar>{x_next_max / two_delta, Scalar(-1) / two_delta};
  }
  // Largest x with a feasible u: Fourier-Motzkin on the pairs lo_p(x) <= up_q(x) (exact for this 2-D LP).
  Scalar x_max() const {
    Scalar xm = x_cap;
    for (int p = 0; p < n_lo; ++p)
      for (int q = 0; q < n_up; ++q) {
        const Scalar d = lo[p].c1 - up[q].c1, c = up[q].c0 - lo[p].c0;
        if (d > Scalar(0) && c / d < xm) xm = c / d;
      }
    return xm > Scalar(0) ? xm : Scalar(0);
  }
  // Largest u feasible at x (the greedy forward step); 1-D in u.
  Scalar u_max(Scalar x) const {
    Scalar um = std::numeric_limits<Scalar>::infinity();
    for (int q = 0; q < n_up; ++q) {
      const Scalar v = up[q].c0 + up[q].c1 * x;
      if (v < um) um = v;
    }
    return um;
  }
};

// The knots: uniform in sigma = (1 - lambda) int max_j |q_j_dot| / q_dot_max_j dt / (its total) + lambda t / T
// over the base plan (lambda = 0.1), i.e. about uniform in the time a rate-limited traversal takes, with a
// floor on the density in the plan's own time. (The analytic planners' s = (w - w_in) / dw crowds most of the
// joint motion into the ends of [0, 1]: on the paper's path |q_s| is 122 at s = 0 and 0.8 at s = 1/2.)
// sigma is integrated by the trapezoidal rule on 4 (n - 1) uniform plan times and inverted linearly.
template <class PlanT>
Status path_grid(const PlanT& pl, const Limits<plan_scalar_t<PlanT>>& lim, int n, plan_scalar_t<PlanT>* s,
                 plan_scalar_t<PlanT>* pilot) {
  using Scalar = plan_scalar_t<PlanT>;
  using std::fabs;
  const int m = 4 * (n - 1);
  const bool quintic = pl.timing().kind == TimingKind::Quintic;
  const Scalar lambda = Scalar(0.1);
  // pilot[k] = int_0^{tau_k} max_j |dq_j/dtau| / q_dot_max_j, tau_k = k / m (the plan's normalised time).
  Scalar prev = 0;
  for (int k = 0; k <= m; ++k) {
    const Scalar tau = Scalar(k) / Scalar(m);
    Scalar q5[4] = {tau, Scalar(1), 0, 0};
    if (quintic) QuinticTiming<Scalar>::eval(tau, q5);
    const auto p = path_at(pl, q5[0]);
    if (!p) return p.status;
    const Vector2<Scalar> q_tau = relative_angles(p.value.theta_s) * q5[1];
    Scalar f = 0;
    for (int j = 0; j < 2; ++j) {
      const Scalar r = fabs(q_tau(j)) / lim.q_dot_max(j);
      if (r > f) f = r;
    }
    pilot[k] = k == 0 ? Scalar(0) : pilot[k - 1] + (f + prev) / Scalar(2 * m);
    prev = f;
  }
  const Scalar total = pilot[m];
  const Scalar cr = total > Scalar(0) ? (Scalar(1) - lambda) / total : Scalar(0);
  const Scalar ct = total > Scalar(0) ? lambda : Scalar(1);  // no joint motion: uniform in the plan's time
  s[0] = 0;
  int next = 1;
  for (int k = 1; k <= m && next < n - 1; ++k) {
    const Scalar sig0 = cr * pilot[k - 1] + ct * Scalar(k - 1) / Scalar(m);
    const Scalar d = cr * (pilot[k] - pilot[k - 1]) + ct / Scalar(m);  // d sigma on this pilot step
    while (next < n - 1 && Scalar(next) / Scalar(n - 1) <= sig0 + d) {
      const Scalar z = (Scalar(next) / Scalar(n - 1) - sig0) / d;
      const Scalar tk = (Scalar(k - 1) + z) / Scalar(m);
      Scalar q5[4] = {tk, 0, 0, 0};
      if (quintic) QuinticTiming<Scalar>::eval(tk, q5);
      s[next++] = q5[0];
    }
  }
  s[n - 1] = 1;
  for (int i = 1; i < n; ++i)
    if (!(s[i] > s[i - 1]))
      return Status::error(ErrorCode::OptionInvalid, "too many knots for this path: two knots coincide in s");
  return Status::success();
}

// Stage i on the grid: torque (Eq. 1 along the path) and acceleration bounds at knot i with (u, x) and at
// knot i + 1 with (u, x + 2 delta u) (the "first-order interpolation" discretisation of TOPP-RA), the rate
// bounds at knot i, and reachability of K_{i+1}.
template <class Scalar>
Stage<Scalar> make_stage(const ToppWorkspace<Scalar>& ws, const Limits<Scalar>& lim, int i) {
  using std::fabs;
  Stage<Scalar> st;
  const Scalar two_delta = Scalar(2) * (ws.s[i + 1] - ws.s[i]);
  const int k0 = i, k1 = i + 1;
  for (int j = 0; j < 2; ++j) {
    st.add(ws.a[k0][j], ws.b[k0][j], lim.tau_max(j));
    st.add(ws.a[k1][j] + two_delta * ws.b[k1][j], ws.b[k1][j], lim.tau_max(j));
    st.add(ws.q_s[k0][j], ws.q_ss[k0][j], lim.q_ddot_max(j));
    st.add(ws.q_s[k1][j] + two_delta * ws.q_ss[k1][j], ws.q_ss[k1][j], lim.q_ddot_max(j));
    if (ws.q_s[k0][j] != Scalar(0)) {
      const Scalar r = lim.q_dot_max(j) / fabs(ws.q_s[k0][j]);
      if (r * r < st.x_cap) st.x_cap = r * r;
    }
  }
  st.add_next(two_delta, ws.hi[i + 1]);
  return st;
}

// max |g| over [0, 1] of the quartic through g(z_m), z_m = m / 4 (exact range of the interpolant, Eq. 32's
// range_on), and where (*z).
template <class Scalar>
Scalar quartic_peak(const Scalar (&g)[5], Scalar* z = nullptr) {
  using std::fabs;
  // Newton divided differences on z = 0, 1/4, ..., 1, then the monomial coefficients.
  Scalar d[5] = {g[0], g[1], g[2], g[3], g[4]};
  for (int k = 1; k < 5; ++k)
    for (int m = 4; m >= k; --m) d[m] = (d[m] - d[m - 1]) / (Scalar(k) / Scalar(4));
  Polynomial<Scalar, 5> p;
  p.n = 1;
  p.c[0] = d[4];
  for (int m = 3; m >= 0; --m) {  // p <- p (z - z_m) + d[m]
    const Scalar zm = Scalar(m) / Scalar(4);
    p.c[p.n] = Scalar(0);
    for (int i = p.n; i >= 1; --i) p.c[i] = p.c[i - 1] - zm * p.c[i];
    p.c[0] = -zm * p.c[0] + d[m];
    ++p.n;
  }
  const Range<Scalar> r = range_on(p, Scalar(0), Scalar(1));
  const bool lo = fabs(r.min) > fabs(r.max);
  if (z) *z = lo ? r.arg_min : r.arg_max;
  const Scalar m = lo ? fabs(r.min) : fabs(r.max);
  return m == m ? m : std::numeric_limits<Scalar>::infinity();
}

template <class PlanT>
void copy_plan_fields(const PlanT& pl, RetimedPlan<PlanT>& out) {
  out.base = pl;
  out.params = pl.params;
  out.theta_in = pl.theta_in;
  out.theta_fin = pl.theta_fin;
}

}  // namespace detail

/// The path with the minimum-duration quintic law (minimum_duration()) as a RetimedPlan.
template <class PlanT>
Status retime_quintic(const PlanT& pl, const Limits<plan_scalar_t<PlanT>>& lim, RetimedPlan<PlanT>& out,
                      RangeViolation<plan_scalar_t<PlanT>>* where = nullptr) {
  const auto md = minimum_duration(pl, lim, where);
  if (!md) return md.status;
  detail::copy_plan_fields(md.value.plan, out);
  out.law.method = TimingMethod::Quintic;
  out.law.n = 0;
  out.law.T = md.value.T;
  out.law.t_raw = md.value.T;
  out.law.limiting = md.value.active;
  out.law.t_limiting = md.value.t_active;
  out.T = md.value.T;
  return Status::success();
}

/// The time-optimal rest-to-rest law of the plan's path under Limits, by the reachability analysis of
/// TOPP-RA on n_knots knots of s (2 ... kMaxToppKnots; placed by path_grid()): x = s_dot^2, u = s_ddot,
/// x_{i+1} = x_i + 2 delta_i u_i; a backward pass computes the controllable sets K_i = [0, hi_i] (K_{n-1} =
/// {0}: rest at the end) and a forward greedy pass from x_0 = 0 takes the largest u that keeps x_{i+1} in
/// K_{i+1}; each stage is a 2-variable LP solved in closed form. The passes enforce the torque and
/// acceleration bounds at both ends of every interval (TOPP-RA's first-order interpolation) and the rate
/// bounds at the knots; between knots each bounded quantity is evaluated at 3 more points, and near its
/// bound at the peak of its quartic interpolant as well; the law is then stretched in time so that the
/// largest of these peaks meets its bound exactly (stretch - 1 is the price of the grid: 4.8e-4 on the
/// paper's example with 1001 knots). Per interval: the bound nearest its limit (usage = peak / bound).
/// Errors: LimitsInvalid, OptionInvalid, JointRangeViolated (*where), RetimingStalled,
/// or the path's evaluation errors.
template <class PlanT>
Status retime_time_optimal(const PlanT& pl, const Limits<plan_scalar_t<PlanT>>& lim,
                           ToppWorkspace<plan_scalar_t<PlanT>>& ws, RetimedPlan<PlanT>& out,
                           int n_knots = kMaxToppKnots, RangeViolation<plan_scalar_t<PlanT>>* where = nullptr) {
  using Scalar = plan_scalar_t<PlanT>;
  using std::sqrt;
  const Status lv = lim.validate();
  if (!lv) return lv;
  if (n_knots < 2 || n_knots > kMaxToppKnots)
    return Status::error(ErrorCode::OptionInvalid, "the number of knots must be in [2, 1001]");
  const Status rv = check_joint_ranges(pl, lim, where);
  if (!rv) return rv;
  const int n = n_knots;
  const InertiaConstants<Scalar> K = inertia_constants(pl.params);
  // The path at the knots: a = H q_s, b = H q_ss + C(q, q_s) q_s (Eq. 1 along the path).
  struct Along {
    Vector2<Scalar> a, b, q_s, q_ss;
  };
  auto along = [&](Scalar s, Along& o) -> Status {
    const auto pp = detail::path_at(pl, s);
    if (!pp) return pp.status;
    const ReducedInertia<Scalar> ri = reduced_inertia_with_derivatives(K, relative_angles(pp.value.theta));
    o.q_s = relative_angles(pp.value.theta_s);
    o.q_ss = relative_angles(pp.value.theta_ss);
    o.a = ri.H * o.q_s;
    o.b = ri.H * o.q_ss + coriolis(ri, o.q_s) * o.q_s;
    return Status::success();
  };
  const Status gs = detail::path_grid(pl, lim, n, ws.s, ws.pilot);
  if (!gs) return gs;
  for (int k = 0; k < n; ++k) {
    Along o;
    const Status r = along(ws.s[k], o);
    if (!r) return r;
    for (int j = 0; j < 2; ++j) {
      ws.a[k][j] = o.a(j);
      ws.b[k][j] = o.b(j);
      ws.q_s[k][j] = o.q_s(j);
      ws.q_ss[k][j] = o.q_ss(j);
    }
  }
  // Backward pass: controllable sets.
  ws.hi[n - 1] = 0;
  for (int i = n - 2; i >= 0; --i) ws.hi[i] = detail::make_stage(ws, lim, i).x_max();
  // Forward pass: greedy largest s_ddot.
  ws.x[0] = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const detail::Stage<Scalar> st = detail::make_stage(ws, lim, i);
    Scalar xn = ws.x[i] + Scalar(2) * (ws.s[i + 1] - ws.s[i]) * st.u_max(ws.x[i]);
    if (!(xn < ws.hi[i + 1])) xn = ws.hi[i + 1];
    if (!(xn > Scalar(0))) xn = Scalar(0);
    ws.x[i + 1] = xn;
  }
  detail::copy_plan_fields(pl, out);
  RetimingLaw<Scalar>& L = out.law;
  L.method = TimingMethod::TimeOptimal;
  L.n = n;
  L.window = 0;
  L.t[0] = 0;
  L.S1[0] = 0;
  for (int i = 0; i < n; ++i) {
    L.s[i] = ws.s[i];
    L.s_d[i] = sqrt(ws.x[i]);
  }
  for (int i = 0; i + 1 < n; ++i) {
    const Scalar vs = L.s_d[i] + L.s_d[i + 1];
    if (!(vs > Scalar(0)))
      return Status::error(ErrorCode::RetimingStalled,
                           "the time-optimal profile needs s_dot = 0 on a whole interval of the path: the limits "
                           "cannot be met at a finite duration");
    const Scalar delta = L.s[i + 1] - L.s[i];
    const Scalar dt = Scalar(2) * delta / vs;
    const Scalar u = (ws.x[i + 1] - ws.x[i]) / (Scalar(2) * delta);
    L.s_dd[i] = u;
    L.t[i + 1] = L.t[i] + dt;
    L.S1[i + 1] = L.S1[i] + dt * (L.s[i] + dt * (L.s_d[i] / Scalar(2) + dt * u / Scalar(6)));
  }
  L.t_raw = L.t[n - 1];
  // Certification between knots and the active bound per interval: on interval i, u is constant and x is
  // linear in s, so tau_j = a u + b x, q_ddot_j = q_s u + q_ss x and q_dot_j^2 = q_s^2 x are smooth in s; each
  // is evaluated at the ends and 3 interior points and its quartic interpolant's peak is taken.
  Scalar need[3] = {0, 0, 0};  // peak usage of the raw law: torque, rate, acceleration
  int need_at[3][2] = {{0, 0}, {0, 0}, {0, 0}};
  for (int i = 0; i + 1 < n; ++i) {
    const Scalar u = L.s_dd[i];
    Along pts[5];
    for (int e = 0; e < 5; ++e) {
      if (e == 0 || e == 4) {
        const int k = i + e / 4;
        for (int j = 0; j < 2; ++j) {
          pts[e].a(j) = ws.a[k][j];
          pts[e].b(j) = ws.b[k][j];
          pts[e].q_s(j) = ws.q_s[k][j];
          pts[e].q_ss(j) = ws.q_ss[k][j];
        }
      } else {
        const Status r = along(L.s[i] + (L.s[i + 1] - L.s[i]) * Scalar(e) / Scalar(4), pts[e]);
        if (!r) return r;
      }
    }
    Scalar best = -1;
    for (int kind = 0; kind < 3; ++kind)
      for (int j = 0; j < 2; ++j) {
        const Scalar c = kind == 0 ? lim.tau_max(j) : (kind == 1 ? lim.q_dot_max(j) : lim.q_ddot_max(j));
        if (!(c < std::numeric_limits<Scalar>::infinity())) continue;
        auto value = [&](const Along& P, Scalar z) {
          const Scalar x = ws.x[i] + (ws.x[i + 1] - ws.x[i]) * z;
          return kind == 0 ? P.a(j) * u + P.b(j) * x
                           : (kind == 1 ? P.q_s(j) * P.q_s(j) * x : P.q_s(j) * u + P.q_ss(j) * x);
        };
        Scalar g[5];
        for (int e = 0; e < 5; ++e) g[e] = value(pts[e], Scalar(e) / Scalar(4));
        // Near the bound (where it sets the stretch): the peak of the quartic interpolant, and the exact value
        // where that peak is (the interpolant locates the maximum to O(delta^5), so the exact value there is
        // the maximum to O(delta^10)). Elsewhere the largest of the 5 values is the reported usage.
        Scalar peak = 0;
        for (int e = 0; e < 5; ++e) peak = fabs(g[e]) > peak ? fabs(g[e]) : peak;
        const Scalar cc = kind == 1 ? c * c : c;
        if (peak > Scalar(0.99) * cc) {
          Scalar z = 0;
          const Scalar qp = detail::quartic_peak(g, &z);
          if (z > Scalar(0) && z < Scalar(1)) {
            Along P;
            const Status r = along(L.s[i] + (L.s[i + 1] - L.s[i]) * z, P);
            if (!r) return r;
            const Scalar exact = fabs(value(P, z));
            peak = exact > qp ? exact : qp;
          } else {
            peak = qp > peak ? qp : peak;
          }
        }
        const Scalar r = kind == 1 ? sqrt(peak) / c : peak / c;
        if (r > need[kind]) {
          need[kind] = r;
          need_at[kind][0] = i;
          need_at[kind][1] = j;
        }
        // Compare kinds by the stretch each would need (torque and acceleration scale as 1/k^2).
        const Scalar rk = kind == 1 ? r : sqrt(r);
        if (rk > best) {
          best = rk;
          L.active[i] = ActiveBound{kind == 0 ? BoundKind::Torque : (kind == 1 ? BoundKind::Rate : BoundKind::Acceleration), j};
          L.usage[i] = r;
        }
      }
  }
  const Scalar k_tau = sqrt(need[0]), k_rate = need[1], k_acc = sqrt(need[2]);
  int lk = 0;
  Scalar k = k_tau;
  if (k_rate > k) { k = k_rate; lk = 1; }
  if (k_acc > k) { k = k_acc; lk = 2; }
  if (!(k > Scalar(0))) k = Scalar(1);
  L.stretch = k;
  for (int i = 0; i + 1 < n; ++i) L.usage[i] /= L.active[i].kind == BoundKind::Rate ? k : k * k;
  L.T = k * L.t_raw;
  L.limiting = ActiveBound{lk == 0 ? BoundKind::Torque : (lk == 1 ? BoundKind::Rate : BoundKind::Acceleration), need_at[lk][1]};
  L.t_limiting = k * (L.t[need_at[lk][0]] + L.t[need_at[lk][0] + 1]) / Scalar(2);
  out.T = L.T;
  return Status::success();
}

/// Default smoothing window of retime_smooth(), as a fraction of the time-optimal duration.
constexpr double kSmoothWindowFraction = 0.05;

/// The time-optimal law smoothed by a moving average of width `window` (raw seconds, > 0; 0: the default
/// kSmoothWindowFraction of the time-optimal duration): s_f(tau) =
/// (1/w) int_{tau - w}^{tau} s_opt, so s_f_dot and s_f_ddot are differences of the time-optimal s and s_dot
/// over the window: s_ddot is continuous (so are the torques) and the jerk is bounded by
/// 2 max |s_ddot_opt| / w. It is then scaled in time so that its largest usage of a bound is exactly 1
/// (peaks over 4 (n_knots - 1) + 1 uniform times, refined by golden section). The duration is
/// stretch * (t_opt + w); docs/limits.md has what it costs on the paper's example.
template <class PlanT>
Status retime_smooth(const PlanT& pl, const Limits<plan_scalar_t<PlanT>>& lim, ToppWorkspace<plan_scalar_t<PlanT>>& ws,
                     RetimedPlan<PlanT>& out, plan_scalar_t<PlanT> window, int n_knots = kMaxToppKnots,
                     RangeViolation<plan_scalar_t<PlanT>>* where = nullptr) {
  using Scalar = plan_scalar_t<PlanT>;
  using std::isfinite;
  using std::sqrt;
  if (!isfinite(window) || !(window >= Scalar(0)))
    return Status::error(ErrorCode::OptionInvalid, "the smoothing window must be finite and >= 0 s (0: default)");
  const Status st = retime_time_optimal(pl, lim, ws, out, n_knots, where);
  if (!st) return st;
  RetimingLaw<Scalar>& L = out.law;
  if (window == Scalar(0)) window = Scalar(kSmoothWindowFraction) * L.t_raw;
  if (!(window <= Scalar(1e3) * L.t_raw))
    return Status::error(ErrorCode::OptionInvalid,
                         "the smoothing window must be at most 1000 times the time-optimal duration");
  L.method = TimingMethod::Smooth;
  L.window = window;
  L.stretch = 1;
  L.T = L.t_raw + window;
  out.T = L.T;
  Status fail = Status::success();
  auto f = [&](Scalar t, Scalar (&v)[6]) {
    using std::fabs;
    const auto s = evaluate(out, t);
    if (!s) {
      fail = s.status;
      return false;
    }
    for (int j = 0; j < 2; ++j) {
      v[j] = fabs(s.value.tau(j)) / lim.tau_max(j);
      v[2 + j] = fabs(s.value.q_dot(j)) / lim.q_dot_max(j);
      v[4 + j] = lim.has_q_ddot_bound(j) ? fabs(s.value.q_ddot(j)) / lim.q_ddot_max(j) : Scalar(0);
    }
    return true;
  };
  detail::Peaks<Scalar, 6> pk;
  if (!detail::refined_peaks<6>(f, Scalar(0), L.T, 4 * (n_knots - 1) + 1, pk))
    return fail.ok() ? Status::error(ErrorCode::AngleNotFinite, "the smoothed law's rates or torques are not finite")
                     : fail;
  int best = 0;
  Scalar k = 0;
  for (int i = 0; i < 6; ++i) {
    const Scalar ki = (i / 2 == 1) ? pk.value[i] : sqrt(pk.value[i]);
    if (ki > k) {
      k = ki;
      best = i;
    }
  }
  static const BoundKind kinds[3] = {BoundKind::Torque, BoundKind::Rate, BoundKind::Acceleration};
  L.stretch = k;
  L.T = k * (L.t_raw + window);
  L.limiting = ActiveBound{kinds[best / 2], best % 2};
  L.t_limiting = k * pk.arg[best];
  out.T = L.T;
  return Status::success();
}

}  // namespace ffplan
