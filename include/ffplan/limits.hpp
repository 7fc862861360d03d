// ffplan: actuator and joint limits of the arm, and the shortest quintic timing that respects them.
//
// The zero-momentum constraint du + v dw = 0 does not involve time, so where the spacecraft ends
// depends only on the geometric path; a plan's timing can be changed freely. Along a fixed path with
// the quintic law s(t / T) of duration T, joint rates scale exactly as 1/T and joint accelerations and
// torques (Eq. 1: tau = H(q) q_ddot + C(q, q_dot) q_dot, both terms quadratic in 1/T) exactly as 1/T^2.
// minimum_duration() turns the peaks of one plan into the shortest T in closed form. Joint-angle ranges
// are a property of the path (no timing changes them): check_joint_ranges().
// Core rules: no heap, no exceptions, templated on Scalar.
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "ffplan/dynamics.hpp"
#include "ffplan/general_planner.hpp"
#include "ffplan/path.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/status.hpp"
#include "ffplan/timing.hpp"

namespace ffplan {

/// The scalar type of a plan-like type (`Plan<S>`, `GeneralPlan<S>`, `RetimedPlan<...>`): the type of its T.
template <class PlanT>
using plan_scalar_t = typename std::decay<decltype(std::declval<const PlanT&>().T)>::type;

/// Bounds of the two joints, relative joint angles q1 = theta1 - theta0, q2 = theta2 - theta1 (SI units).
/// |tau_j| <= tau_max(j) and |q_dot_j| <= q_dot_max(j) (both required: finite and > 0);
/// |q_ddot_j| <= q_ddot_max(j) (+inf: no bound); q_lo(j) <= q_j <= q_hi(j) (-inf / +inf: no bound).
template <class Scalar>
struct Limits {
  /// +infinity of Scalar (the "no bound" value).
  static Scalar inf() { return std::numeric_limits<Scalar>::infinity(); }
  Vector2<Scalar> tau_max = Vector2<Scalar>::Constant(inf());     ///< N m
  Vector2<Scalar> q_dot_max = Vector2<Scalar>::Constant(inf());   ///< rad/s
  Vector2<Scalar> q_ddot_max = Vector2<Scalar>::Constant(inf());  ///< rad/s^2; +inf: no bound
  Vector2<Scalar> q_lo = Vector2<Scalar>::Constant(-inf());       ///< rad; -inf: no bound
  Vector2<Scalar> q_hi = Vector2<Scalar>::Constant(inf());        ///< rad; +inf: no bound

  /// Joint j (0 or 1) has a finite acceleration bound.
  bool has_q_ddot_bound(int j) const { return q_ddot_max(j) < inf(); }
  /// Joint j (0 or 1) has a finite lower or upper angle bound.
  bool has_range(int j) const { return q_lo(j) > -inf() || q_hi(j) < inf(); }

  /// Checks every field; the first failure names the field (Status::index: the joint, 0 or 1). If bad is
  /// given, it receives the offending value (for messages that quote it).
  Status validate(Scalar* bad = nullptr) const;
};

namespace detail {
inline const char* const kLimitsMessages[8] = {
    "tau_max[0] (joint 1 torque bound) must be finite and > 0 N m",
    "tau_max[1] (joint 2 torque bound) must be finite and > 0 N m",
    "q_dot_max[0] (joint 1 rate bound) must be finite and > 0 rad/s",
    "q_dot_max[1] (joint 2 rate bound) must be finite and > 0 rad/s",
    "q_ddot_max[0] (joint 1 acceleration bound) must be > 0 rad/s^2 (+inf for no bound)",
    "q_ddot_max[1] (joint 2 acceleration bound) must be > 0 rad/s^2 (+inf for no bound)",
    "q_range[0] (range of q1 = theta1 - theta0) must have lo < hi, neither NaN (rad; -inf / +inf for no bound)",
    "q_range[1] (range of q2 = theta2 - theta1) must have lo < hi, neither NaN (rad; -inf / +inf for no bound)",
};
}  // namespace detail

template <class Scalar>
Status Limits<Scalar>::validate(Scalar* bad) const {
  using std::isfinite;
  using std::isnan;
  auto fail = [&](int msg, Scalar value) {
    if (bad) *bad = value;
    return Status::error(ErrorCode::LimitsInvalid, detail::kLimitsMessages[msg], msg % 2);
  };
  for (int j = 0; j < 2; ++j)
    if (!isfinite(tau_max(j)) || !(tau_max(j) > Scalar(0))) return fail(j, tau_max(j));
  for (int j = 0; j < 2; ++j)
    if (!isfinite(q_dot_max(j)) || !(q_dot_max(j) > Scalar(0))) return fail(2 + j, q_dot_max(j));
  for (int j = 0; j < 2; ++j)
    if (isnan(q_ddot_max(j)) || !(q_ddot_max(j) > Scalar(0))) return fail(4 + j, q_ddot_max(j));
  for (int j = 0; j < 2; ++j) {
    if (isnan(q_lo(j))) return fail(6 + j, q_lo(j));
    if (isnan(q_hi(j)) || !(q_lo(j) < q_hi(j))) return fail(6 + j, q_hi(j));
  }
  return Status::success();
}

/// Which kind of bound a result refers to.
enum class BoundKind : int { None = 0, Torque, Rate, Acceleration, JointRange };

/// Stable short name of a bound kind ("none", "torque", "rate", ...).
constexpr const char* to_string(BoundKind k) {
  switch (k) {
    case BoundKind::None: return "none";
    case BoundKind::Torque: return "torque";
    case BoundKind::Rate: return "rate";
    case BoundKind::Acceleration: return "acceleration";
    case BoundKind::JointRange: return "joint_range";
  }
  return "unknown";
}

/// A bound of one joint (joint 0 or 1 for q1 / tau_1 and q2 / tau_2).
struct ActiveBound {
  BoundKind kind = BoundKind::None;  ///< which bound (None: no bound is active)
  int joint = -1;                    ///< the joint, 0 or 1 (-1 with BoundKind::None)
};

/// Where a path leaves a joint-angle range (the diagnostic of ErrorCode::JointRangeViolated).
template <class Scalar>
struct RangeViolation {
  int joint = -1;      ///< 0: q1, 1: q2
  bool above = false;  ///< true: q_j > q_hi(j); false: q_j < q_lo(j)
  Scalar s = 0;        ///< path parameter of the worst point
  Scalar t = 0;        ///< its time in the plan that was checked, s
  Scalar value = 0;    ///< q_j there, rad
  Scalar bound = 0;    ///< the bound it crosses, rad
};

namespace detail {

// tau in [0, 1] with s(tau) = s for the quintic law of Eq. 17a (monotone): Newton safeguarded by bisection
// (detail::newton_bisect, whose iteration cap is a proven bound: polynomial.hpp), to relative accuracy also for tiny
// s. Start: s(tau) = 10 tau^3 - tau^4 (15 - 6 tau) <= 10 tau^3, so tau >= cbrt(s / 10), which is also the root to
// relative 1.5 tau; by the law's symmetry s(1 - tau) = 1 - s(tau) the same from 1 for s > 1/2.
template <class Scalar>
Scalar quintic_inverse(Scalar s) {
  using std::cbrt;
  if (!(s > Scalar(0))) return Scalar(0);
  if (!(s < Scalar(1))) return Scalar(1);
  const Scalar x0 = s <= Scalar(0.5) ? cbrt(s / Scalar(10)) : Scalar(1) - cbrt((Scalar(1) - s) / Scalar(10));
  return newton_bisect(
      [&](Scalar x, Scalar& f, Scalar& d) {
        Scalar q[4];
        QuinticTiming<Scalar>::eval(x, q);
        f = q[0] - s;
        d = q[1];
      },
      Scalar(0), Scalar(1), true, x0, std::numeric_limits<Scalar>::min());
}

/// The plan's own time at path parameter s (the inverse of its timing law).
template <class PlanT>
plan_scalar_t<PlanT> path_time(const PlanT& pl, plan_scalar_t<PlanT> s) {
  using Scalar = plan_scalar_t<PlanT>;
  if (s < Scalar(0)) s = Scalar(0);
  if (s > Scalar(1)) s = Scalar(1);
  return pl.T * (pl.timing().kind == TimingKind::Quintic ? quintic_inverse(s) : s);
}

// evaluate_path() of either plan kind as a Result (the CM path cannot fail once made).
template <class Scalar>
Result<PathPoint<Scalar>> path_at(const Plan<Scalar>& pl, Scalar s) {
  if (!pl.valid) return make_error<PathPoint<Scalar>>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  return make_result(evaluate_path(pl, s));
}
template <class Scalar>
Result<PathPoint<Scalar>> path_at(const GeneralPlan<Scalar>& pl, Scalar s) {
  return evaluate_path(pl, s);
}

// q2 = theta2 - theta1 = q2_in + phi(s) - phi_in on a CM path, phi = sign arccos(h) (Eq. 26c): its extremes
// follow from the exact range of h (Eqs. 31-33), so joint-2 ranges are decided exactly there. Not available
// for the general mount (false).
template <class Scalar>
bool q2_extremes_exact(const Plan<Scalar>& pl, Scalar& lo, Scalar& s_lo, Scalar& hi, Scalar& s_hi) {
  using std::acos;
  auto phi = [&](Scalar h) {
    if (h > Scalar(1)) h = Scalar(1);
    if (h < Scalar(-1)) h = Scalar(-1);
    return Scalar(pl.branch.sign) * acos(h);
  };
  const Scalar c = pl.theta_in(2) - pl.theta_in(1) - pl.phi_in, dw = pl.w_fin - pl.w_in;
  const Scalar at_hmin = c + phi(pl.h_range.min), at_hmax = c + phi(pl.h_range.max);
  const Scalar s_hmin = (pl.h_range.arg_min - pl.w_in) / dw, s_hmax = (pl.h_range.arg_max - pl.w_in) / dw;
  const bool up = pl.branch.sign > 0;  // arccos decreases: with sign +1, q2 is largest where h is smallest
  hi = up ? at_hmin : at_hmax;
  s_hi = up ? s_hmin : s_hmax;
  lo = up ? at_hmax : at_hmin;
  s_lo = up ? s_hmax : s_hmin;
  return true;
}
template <class Scalar>
bool q2_extremes_exact(const GeneralPlan<Scalar>&, Scalar&, Scalar&, Scalar&, Scalar&) {
  return false;
}

constexpr int kPeakCandidates = 8;
/// Uniform samples of the peak search (minimum_duration, joint ranges, the smoothed law's stretch).
constexpr int kPeakSamples = 2001;

template <class Scalar, int M>
struct Peaks {
  Scalar value[M];
  Scalar arg[M];
};

// Maximum of each of M signals f(x) -> v[M] on [a, b]: n uniform samples, then every sampled local maximum
// within 1 % of the largest (at most kPeakCandidates per signal) refined by golden-section search on its two
// neighbouring sample intervals down to rounding. f(x, v) returns false on failure. No heap.
template <int M, class Scalar, class F>
bool refined_peaks(F&& f, Scalar a, Scalar b, int n, Peaks<Scalar, M>& out) {
  using std::isfinite;
  struct Cand {
    Scalar v;
    int i;
  };
  Cand cand[M][kPeakCandidates];
  int nc[M] = {};
  if (n < 3) n = 3;
  auto x_of = [&](int i) { return i >= n - 1 ? b : a + (b - a) * Scalar(i) / Scalar(n - 1); };
  auto push = [&](int m, Scalar v, int i) {  // keep the kPeakCandidates largest, sorted largest first
    int k = nc[m];
    if (k == kPeakCandidates) {
      if (!(v > cand[m][k - 1].v)) return;
      --k;
    } else {
      ++nc[m];
    }
    cand[m][k] = Cand{v, i};
    for (; k > 0 && cand[m][k].v > cand[m][k - 1].v; --k) {
      const Cand t = cand[m][k];
      cand[m][k] = cand[m][k - 1];
      cand[m][k - 1] = t;
    }
  };
  Scalar v0[M], v1[M], v2[M];
  for (int i = 0; i < n; ++i) {
    FFPLAN_WORK_HOOK();
    if (!f(x_of(i), v2)) return false;
    for (int m = 0; m < M; ++m) {
      if (!isfinite(v2[m])) return false;
      if (i == 1 && v1[m] >= v2[m]) push(m, v1[m], 0);
      if (i >= 2 && v1[m] >= v0[m] && v1[m] >= v2[m]) push(m, v1[m], i - 1);
      if (i == n - 1 && v2[m] >= v1[m]) push(m, v2[m], n - 1);
      v0[m] = v1[m];
      v1[m] = v2[m];
    }
  }
  const Scalar g = Scalar(0.6180339887498949);
  for (int m = 0; m < M; ++m) {
    out.value[m] = cand[m][0].v;
    out.arg[m] = x_of(cand[m][0].i);
    const Scalar keep = cand[m][0].v - Scalar(0.01) * (cand[m][0].v < Scalar(0) ? -cand[m][0].v : cand[m][0].v);
    for (int c = 0; c < nc[m]; ++c) {
      if (cand[m][c].v < keep) break;
      Scalar lo = x_of(cand[m][c].i > 0 ? cand[m][c].i - 1 : 0), hi = x_of(cand[m][c].i < n - 1 ? cand[m][c].i + 1 : n - 1);
      Scalar v[M];
      auto fm = [&](Scalar x, Scalar& y) {
        if (!f(x, v) || !isfinite(v[m])) return false;
        y = v[m];
        if (y > out.value[m]) {
          out.value[m] = y;
          out.arg[m] = x;
        }
        return true;
      };
      Scalar xc = hi - g * (hi - lo), xd = lo + g * (hi - lo), fc, fd;
      if (!fm(xc, fc) || !fm(xd, fd)) return false;
      const Scalar tol = Scalar(4) * std::numeric_limits<Scalar>::epsilon() * (b - a);
      for (int it = 0; it < 120 && hi - lo > tol; ++it) {  // golden section: 0.618^120 < 4 eps, so tol ends it
        FFPLAN_WORK_HOOK();
        if (fc >= fd) {
          hi = xd;
          xd = xc;
          fd = fc;
          xc = hi - g * (hi - lo);
          if (!fm(xc, fc)) return false;
        } else {
          lo = xc;
          xc = xd;
          fc = fd;
          xd = lo + g * (hi - lo);
          if (!fm(xd, fd)) return false;
        }
      }
    }
  }
  return true;
}

}  // namespace detail

/// Joint-angle ranges along the plan's path: q1(s), q2(s) from kPeakSamples = 2001 uniform samples of s in
/// [0, 1] (s = (w - w_in) / (w_fin - w_in) for the analytic planners, t / T for the numeric one), each
/// sampled extreme within 1 % refined by golden section to rounding; for the CM planner's paths q2 exactly,
/// from the exact range of h (q2 = q2_in + sign (arccos h - arccos h_in), Eqs. 26c, 31-33). On JointRangeViolated,
/// *where (if given) receives the worst excess: the joint, s, the plan's time there, q_j and the bound.
template <class PlanT>
Status check_joint_ranges(const PlanT& pl, const Limits<plan_scalar_t<PlanT>>& lim,
                          RangeViolation<plan_scalar_t<PlanT>>* where = nullptr) {
  using Scalar = plan_scalar_t<PlanT>;
  if (!lim.has_range(0) && !lim.has_range(1)) return Status::success();
  Status fail = Status::success();
  auto f = [&](Scalar s, Scalar (&v)[4]) {
    const auto p = detail::path_at(pl, s);
    if (!p) {
      fail = p.status;
      return false;
    }
    const Vector2<Scalar> q = relative_angles(p.value.theta);
    v[0] = q(0);
    v[1] = -q(0);
    v[2] = q(1);
    v[3] = -q(1);
    return true;
  };
  detail::Peaks<Scalar, 4> pk;
  if (!detail::refined_peaks<4>(f, Scalar(0), Scalar(1), detail::kPeakSamples, pk))
    return fail.ok() ? Status::error(ErrorCode::AngleNotFinite, "the plan's joint angles are not finite") : fail;
  Scalar lo, s_lo, hi, s_hi;
  if (detail::q2_extremes_exact(pl, lo, s_lo, hi, s_hi)) {
    pk.value[2] = hi;
    pk.arg[2] = s_hi;
    pk.value[3] = -lo;
    pk.arg[3] = s_lo;
  }
  int worst = -1;
  Scalar excess = 0;
  for (int j = 0; j < 2; ++j) {
    const Scalar up = pk.value[2 * j] - lim.q_hi(j), down = lim.q_lo(j) + pk.value[2 * j + 1];
    if (up > excess) { excess = up; worst = 2 * j; }
    if (down > excess) { excess = down; worst = 2 * j + 1; }
  }
  if (worst < 0) return Status::success();
  const int j = worst / 2;
  if (where) {
    where->joint = j;
    where->above = worst % 2 == 0;
    where->s = pk.arg[worst];
    where->t = detail::path_time(pl, where->s);
    where->value = where->above ? pk.value[worst] : -pk.value[worst];
    where->bound = where->above ? lim.q_hi(j) : lim.q_lo(j);
  }
  static const char* const msg[2] = {
      "the path leaves the range of joint 1 (q1 = theta1 - theta0): joint ranges are a property of the path, no timing "
      "can meet them; choose another shape (b4, degree) or goal",
      "the path leaves the range of joint 2 (q2 = theta2 - theta1): joint ranges are a property of the path, no timing "
      "can meet them; choose another shape (b4, degree) or goal"};
  return Status::error(ErrorCode::JointRangeViolated, msg[j], j);
}

/// The shortest quintic timing of a plan's path under Limits (minimum_duration()).
template <class PlanT>
struct MinimumDuration {
  using Scalar = plan_scalar_t<PlanT>;  ///< the plan's scalar type
  Scalar T = 0;                 ///< shortest duration, s
  ActiveBound active{};         ///< the bound that sets T (reached once, at t_active)
  Scalar t_active = 0;          ///< time of that peak in `plan`, s
  Vector2<Scalar> usage_tau = Vector2<Scalar>::Zero();   ///< peak |tau_j| / tau_max(j) at T (<= 1)
  Vector2<Scalar> usage_rate = Vector2<Scalar>::Zero();  ///< peak |q_dot_j| / q_dot_max(j) at T
  Vector2<Scalar> usage_acc = Vector2<Scalar>::Zero();   ///< peak |q_ddot_j| / q_ddot_max(j) at T (0: no bound)
  PlanT plan{};                 ///< the same path with duration T
};

/// The shortest T for which the plan's path with the quintic law of Eq. 17a (or s = t / T for the numeric
/// planner) respects every bound, in closed form from the scaling laws: with P the peaks at the plan's own
/// T0 (rates P_r, accelerations P_a, torques P_tau of Eq. 1), T = max_j(P_r T0 / q_dot_max,
/// T0 sqrt(P_a / q_ddot_max), T0 sqrt(P_tau / tau_max)). The peaks come from 2001 uniform samples in time,
/// each sampled local maximum within 1 % refined by golden section to rounding (relative accuracy of T about
/// 1e-15 for smooth peaks). Joint ranges are checked first (check_joint_ranges(); *where receives the
/// violation). Errors: LimitsInvalid, JointRangeViolated, DurationInvalid (T outside [1e-6, 1e9] s), or the
/// plan's own evaluation errors.
template <class PlanT>
Result<MinimumDuration<PlanT>> minimum_duration(const PlanT& pl, const Limits<plan_scalar_t<PlanT>>& lim,
                                                RangeViolation<plan_scalar_t<PlanT>>* where = nullptr) {
  using Scalar = plan_scalar_t<PlanT>;
  using Out = MinimumDuration<PlanT>;
  using std::sqrt;
  const Status lv = lim.validate();
  if (!lv) return forward_error<Out>(lv);
  const Status rv = check_joint_ranges(pl, lim, where);
  if (!rv) return forward_error<Out>(rv);
  const Scalar T0 = pl.T;
  Status fail = Status::success();
  // Peaks scaled to T = 1: rates * T0, accelerations and torques * T0^2.
  auto f = [&](Scalar t, Scalar (&v)[6]) {
    const auto st = evaluate(pl, t);
    if (!st) {
      fail = st.status;
      return false;
    }
    using std::fabs;
    for (int j = 0; j < 2; ++j) {
      v[j] = fabs(st.value.tau(j)) * T0 * T0;
      v[2 + j] = fabs(st.value.q_dot(j)) * T0;
      v[4 + j] = fabs(st.value.q_ddot(j)) * T0 * T0;
    }
    return true;
  };
  detail::Peaks<Scalar, 6> pk;
  if (!detail::refined_peaks<6>(f, Scalar(0), T0, detail::kPeakSamples, pk))
    return fail.ok() ? make_error<Out>(ErrorCode::AngleNotFinite, "the plan's rates or torques are not finite")
                     : forward_error<Out>(fail);
  Out out;
  Scalar need[6];
  for (int j = 0; j < 2; ++j) {
    need[j] = sqrt(pk.value[j] / lim.tau_max(j));                                              // torque ~ 1/T^2
    need[2 + j] = pk.value[2 + j] / lim.q_dot_max(j);                                          // rate ~ 1/T
    need[4 + j] = lim.has_q_ddot_bound(j) ? sqrt(pk.value[4 + j] / lim.q_ddot_max(j)) : Scalar(0);  // ~ 1/T^2
  }
  int best = 0;
  for (int i = 1; i < 6; ++i)
    if (need[i] > need[best]) best = i;
  const Scalar T = need[best];
  if (!(T >= Scalar(kMinDuration) && T <= Scalar(kMaxDuration)))
    return make_error<Out>(ErrorCode::DurationInvalid,
                           "the shortest duration under these limits is outside the supported [1e-6, 1e9] s");
  static const BoundKind kinds[3] = {BoundKind::Torque, BoundKind::Rate, BoundKind::Acceleration};
  out.T = T;
  out.active = ActiveBound{kinds[best / 2], best % 2};
  out.t_active = pk.arg[best] * (T / T0);
  for (int j = 0; j < 2; ++j) {
    out.usage_tau(j) = pk.value[j] / (T * T) / lim.tau_max(j);
    out.usage_rate(j) = pk.value[2 + j] / T / lim.q_dot_max(j);
    out.usage_acc(j) = lim.has_q_ddot_bound(j) ? pk.value[4 + j] / (T * T) / lim.q_ddot_max(j) : Scalar(0);
  }
  out.plan = pl;  // the path does not depend on T: only the timing changes
  out.plan.T = T;
  return make_result(out);
}

}  // namespace ffplan
