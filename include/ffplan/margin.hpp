// ffplan: shapes of u(w) by maximum margin min_w (1 - |h(w)|) (CM mount): the quartic's b_4 exactly
// (max_margin_b4, any Scalar), all free coefficients of a higher degree by the exchange LP (max_margin_shape,
// double), and plan_max_margin, the planner with the shape so chosen. With joint ranges (Limits::q_lo, q_hi):
// a box on q2 is a band on h, linear in the shape (exact, like |h| < 1); q1 = theta1 - theta0 is checked by
// check_joint_ranges' sampling and, when violated, the best passing shape is searched along lines on which the
// margin is concave (docs/limits.md, "Joint ranges and the shape choice").
#pragma once

#include "ffplan/work.hpp"
#include <cmath>
#include <limits>

#include "ffplan/limits.hpp"
#include "ffplan/lp.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/reachability.hpp"
#include "ffplan/reachability_degree.hpp"

namespace ffplan {

/// The b_4 that maximises the plan's margin min_w (1 - |h(w)|) for a goal, and that margin.
/// max_w |h| is convex in b_4; when the best margin is set by an end point (h_in or h_fin are fixed by
/// the goal) a whole sub-interval of b_4 attains it, and its midpoint is returned.
template <class Scalar>
struct MarginChoice {
  Scalar b4 = 0;      ///< the chosen b_4
  Scalar margin = 0;  ///< its margin min_w (1 - |h(w)|)
  Interval<Scalar> feasible{};  ///< the feasible b_4 interval it was chosen from (with a q2 range: inside its h band)
  Scalar margin_free = 0;  ///< the best margin ignoring joint ranges (= margin without ranges)
  int range_joint = -1;    ///< the joint whose range lowered the margin (0: q1, 1: q2), -1: none
};

/// The b_4 of largest margin for a goal, within bounds (MarginChoice; the paper's quartic u(w)).
template <class Scalar>
Result<MarginChoice<Scalar>> max_margin_b4(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                           const Vector3<Scalar>& theta_fin,
                                           const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded()) {
  using std::fabs;
  const auto bi = b4_interval(params, theta_in, theta_fin, bounds);
  if (!bi) return {{}, bi.status};
  if (bi.value.empty)
    return make_error<MarginChoice<Scalar>>(ErrorCode::Unreachable,
                                            "no b4 keeps |h(w)| < 1 on the whole path for this goal (Eq. 27): the goal "
                                            "attitude is outside the reachable interval");
  const auto A = affine_h(params, theta_in, theta_fin(1), theta_fin(2)).value;
  const PlanPoly<Scalar> N = detail::h_at(A, theta_fin(0));
  MarginChoice<Scalar> mc;
  mc.b4 = detail::least_peak_b4(N, A.hb, bi.value.lo, bi.value.hi);
  const Range<Scalar> r = range_on(detail::poly_axpy(mc.b4, A.hb, N), Scalar(0), Scalar(1));
  mc.margin = Scalar(1) - (fabs(r.min) > fabs(r.max) ? fabs(r.min) : fabs(r.max));
  mc.margin_free = mc.margin;
  mc.feasible = bi.value;
  return make_result(mc);
}

/// Free coefficients e_0..e_{n_shape-1} maximising the plan's margin min_w (1 - |h(w)|) for one goal,
/// for u(w) of degree 3 + n_shape; Unreachable when no shape keeps |h| < kHLimit.
/// Degree 4 is exact (max_margin_b4). Above, the margin is a semi-infinite LP whose optimum is often
/// set by the fixed end values h_in, h_fin, where the exchange method converges only in the limit; so
/// three candidates are computed and the one with the best exact margin (range_on) is returned:
/// the quartic's optimum (never worse than degree 4), the plain band |h| <= t with t >= max(|h_in|,
/// |h_fin|), and the weighted band |h| <= L - (L - t) 4 s (1 - s) that the end values never limit.
template <class Scalar>
struct ShapeChoice {
  Scalar e[kMaxShape] = {};  ///< the chosen shape coefficients (e[0] = b_4); the first n_shape are used
  int n_shape = 1;           ///< number of shape coefficients used
  Scalar margin = 0;         ///< the exact margin min_w (1 - |h(w)|) of the chosen shape
  Scalar margin_free = 0;    ///< the margin of the choice ignoring joint ranges (= margin without ranges)
  int range_joint = -1;      ///< the joint whose range lowered the margin (0: q1, 1: q2), -1: none
};

namespace detail {

/// How far inside a joint range the shape choice keeps the path, rad (0.1 sqrt(epsilon): 1.5e-9 in double):
/// a choice whose optimum sits on a range's edge then passes check_joint_ranges, whose bounds are closed.
template <class Scalar>
Scalar range_inset() {
  using std::sqrt;
  return Scalar(0.1) * sqrt(std::numeric_limits<Scalar>::epsilon());
}

/// The joint-range part of Limits::validate (plan() takes ranges without torque or rate bounds).
template <class Scalar>
Status check_ranges(const Limits<Scalar>& lim) {
  using std::isnan;
  for (int j = 0; j < 2; ++j)
    if (isnan(lim.q_lo(j)) || isnan(lim.q_hi(j)) || !(lim.q_lo(j) < lim.q_hi(j)))
      return Status::error(ErrorCode::LimitsInvalid, kLimitsMessages[6 + j], j);
  return Status::success();
}

/// A band lo < h < hi (+-inf: no end), or empty.
template <class Scalar>
struct HBand {
  bool empty = false;
  Scalar lo = -std::numeric_limits<Scalar>::infinity();
  Scalar hi = std::numeric_limits<Scalar>::infinity();
};

/// Eq. 26c: on a CM path q2 = theta2 - theta1 = 2 pi turns + sign arccos(h), sign and turns those of theta_in
/// (branch_of). So q_lo(1) <= q2 <= q_hi(1) iff arccos(h) in [a_lo, a_hi] = sign [q_lo - c, q_hi - c] (c = 2 pi
/// turns, ends sorted) within [0, pi], i.e. h in [cos(min(a_hi, pi)), cos(max(a_lo, 0))]: a band on h, which is
/// linear in the shape. Each end is first moved inward by inset rad.
template <class Scalar>
HBand<Scalar> q2_band(const Limits<Scalar>& lim, const Vector3<Scalar>& theta_in, Scalar inset) {
  using std::cos;
  const Branch br = branch_of(theta_in);
  const Scalar c = Scalar(2) * pi<Scalar>() * Scalar(br.turns);
  Scalar p_lo = lim.q_lo(1) + inset - c, p_hi = lim.q_hi(1) - inset - c;  // bounds on phi = sign arccos h
  if (br.sign < 0) {
    const Scalar t = p_lo;
    p_lo = -p_hi;
    p_hi = -t;
  }
  const Scalar a_lo = p_lo > Scalar(0) ? p_lo : Scalar(0), a_hi = p_hi < pi<Scalar>() ? p_hi : pi<Scalar>();
  HBand<Scalar> b;
  if (!(a_lo <= a_hi)) {
    b.empty = true;
    return b;
  }
  if (a_hi < pi<Scalar>()) b.lo = cos(a_hi);  // arccos decreases
  if (a_lo > Scalar(0)) b.hi = cos(a_lo);
  return b;
}

/// A with h mapped to h' = (h - mid) L / half, so that |h'| < L (= kHLimit) iff lo < h < hi (lo, hi clipped to
/// (-L, L)): b_slice of the result is the b_4 interval whose h stays inside the band.
template <class Scalar>
AffineH<Scalar> in_band(const AffineH<Scalar>& A, Scalar lo, Scalar hi) {
  const Scalar L = Scalar(kHLimit);
  if (lo < -L) lo = -L;
  if (hi > L) hi = L;
  const Scalar mid = (lo + hi) / Scalar(2), k = L / ((hi - lo) / Scalar(2));
  AffineH<Scalar> B = A;
  B.h0.c[0] -= mid;
  for (int i = 0; i < B.h0.n; ++i) B.h0.c[i] *= k;
  for (int i = 0; i < B.hx.n; ++i) B.hx.c[i] *= k;
  for (int i = 0; i < B.hb.n; ++i) B.hb.c[i] *= k;
  return B;
}

/// max |h| of a polynomial on [0, 1] (the margin is 1 minus this).
template <class Scalar>
Scalar peak_abs(const PlanPoly<Scalar>& h) {
  using std::fabs;
  const Range<Scalar> r = range_on(h, Scalar(0), Scalar(1));
  return fabs(r.min) > fabs(r.max) ? fabs(r.min) : fabs(r.max);
}

/// The joint ranges moved inward by range_inset (a range narrower than two insets keeps its ends).
template <class Scalar>
Limits<Scalar> inset_ranges(const Limits<Scalar>& lim) {
  Limits<Scalar> in = lim;
  const Scalar d = range_inset<Scalar>();
  for (int j = 0; j < 2; ++j)
    if (lim.q_hi(j) - lim.q_lo(j) > Scalar(4) * d) {
      in.q_lo(j) += d;  // -inf stays -inf
      in.q_hi(j) -= d;
    }
  return in;
}

/// The signed q1 slack of a shape's path: max(q1_max - q_hi(0), q_lo(0) - q1_min) in rad (<= 0: in range), the
/// extremes from kPeakSamples uniform samples of s refined by golden section (refined_peaks, as
/// check_joint_ranges); +inf when no plan exists for the shape, -inf without a q1 range.
template <class Scalar>
Scalar q1_slack(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in, const Vector3<Scalar>& theta_fin,
                const Scalar* e, int n_e, const Limits<Scalar>& lim) {
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  if (!lim.has_range(0)) return -inf;
  const auto pl = plan_with_shape(params, theta_in, theta_fin, Scalar(1), e, n_e);
  if (!pl) return inf;
  auto f = [&](Scalar s, Scalar (&v)[2]) {
    const Vector2<Scalar> q = relative_angles(evaluate_path(pl.value, s).theta);
    v[0] = q(0);
    v[1] = -q(0);
    return true;
  };
  Peaks<Scalar, 2> pk{};
  if (!refined_peaks<2>(f, Scalar(0), Scalar(1), kPeakSamples, pk)) return inf;
  const Scalar up = pk.value[0] - lim.q_hi(0), down = lim.q_lo(0) + pk.value[1];
  return up > down ? up : down;
}

/// Steps of the walk from the best shape towards the edge of the feasible set (walk_to_pass), and the
/// bisection / golden-section steps that refine it.
constexpr int kRangeWalkSteps = 64;
constexpr int kRangeBisections = 60;

template <class Scalar>
struct Walk {
  bool found = false;  ///< a passing point was found
  Scalar x = 0;        ///< the passing point nearest a
  Scalar least_x = 0;  ///< the point of smallest slack (for the report when none passes)
  Scalar least = std::numeric_limits<Scalar>::infinity();  ///< that slack
};

/// On the segment from a (which fails) to b: the passing point (slack(x) <= 0) nearest a. n uniform steps (the
/// last one at b if include_b, else just inside the open end b); at the first passing step, kRangeBisections
/// bisections back towards the last failing one. When no step passes, the slack is minimised by golden section
/// around the step of least slack (a passing window narrower than a step shows as a dip there), and a passing
/// minimum is bisected back towards a likewise. Where the margin is concave along the segment and largest at a,
/// the point found has the largest margin of the segment's passing points, unless a passing stretch lies
/// between two failing steps without showing as the least-slack dip.
template <class Scalar, class F>
Walk<Scalar> walk_to_pass(F slack, Scalar a, Scalar b, int n, bool include_b) {
  Walk<Scalar> w;
  w.least_x = a;
  auto x_of = [&](int i) {
    if (i >= n) return include_b ? b : b - (b - a) * Scalar(1e-9);
    return a + (b - a) * Scalar(i) / Scalar(n);
  };
  auto back = [&](Scalar f, Scalar p) {  // f fails, p passes: bisection towards f
    for (int k = 0; k < kRangeBisections; ++k) {
    FFPLAN_WORK_HOOK();
      FFPLAN_WORK_HOOK();
      const Scalar m = f + (p - f) / Scalar(2);
      if (m == f || m == p) break;
      if (slack(m) > Scalar(0)) f = m; else p = m;
    }
    w.found = true;
    w.x = p;
    return w;
  };
  int i_least = 0;
  for (int i = 1; i <= n; ++i) {
    FFPLAN_WORK_HOOK();
    const Scalar x = x_of(i);
    const Scalar g = slack(x);
    if (!(g > Scalar(0))) return back(x_of(i - 1), x);
    if (g < w.least) {
      w.least = g;
      w.least_x = x;
      i_least = i;
    }
  }
  if (i_least == 0) return w;
  // Golden section of the slack on the two step intervals around the least step.
  Scalar lo = x_of(i_least - 1), hi = x_of(i_least < n ? i_least + 1 : n);
  const Scalar gr = Scalar(0.6180339887498949);
  Scalar xc = hi - gr * (hi - lo), xd = lo + gr * (hi - lo), gc = slack(xc), gd = slack(xd);
  for (int k = 0; k < kRangeBisections; ++k) {
    FFPLAN_WORK_HOOK();
    if (!(gc > Scalar(0))) return back(x_of(i_least - 1), xc);
    if (!(gd > Scalar(0))) return back(x_of(i_least - 1), xd);
    if (gc <= gd) {
      hi = xd; xd = xc; gd = gc; xc = hi - gr * (hi - lo); gc = slack(xc);
    } else {
      lo = xc; xc = xd; gc = gd; xd = lo + gr * (hi - lo); gd = slack(xd);
    }
  }
  const Scalar xm = gc <= gd ? xc : xd, gm = gc <= gd ? gc : gd;
  if (gm < w.least) {
    w.least = gm;
    w.least_x = xm;
  }
  return w;
}

/// Evaluations of the compass search of the degree-n choice under a q1 range (a cap, not an error: the search
/// returns the best passing shape found so far).
constexpr int kRangeCompassEvals = 1500;

/// Stage 1 of the quartic with ranges (exact): the b_4 of largest margin whose h stays in the q2 band. On
/// success *band_empty is false; when no b_4 keeps q2 in range it is true and mc holds the unconstrained choice.
template <class Scalar>
Result<MarginChoice<Scalar>> quartic_q2(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                        const Vector3<Scalar>& theta_fin, const Limits<Scalar>& lim,
                                        const B4Bounds<Scalar>& bounds, bool* band_empty) {
  *band_empty = false;
  const auto free = max_margin_b4(params, theta_in, theta_fin, bounds);
  if (!free) return free;
  MarginChoice<Scalar> mc = free.value;
  mc.margin_free = mc.margin;
  if (!lim.has_range(1)) return make_result(mc);
  const HBand<Scalar> band = q2_band(lim, theta_in, range_inset<Scalar>());
  const Scalar L = Scalar(kHLimit);
  if (!band.empty && !(band.lo > -L) && !(band.hi < L)) return make_result(mc);  // the range allows every h
  const auto A = affine_h(params, theta_in, theta_fin(1), theta_fin(2)).value;  // succeeded in max_margin_b4
  BSlice<Scalar> b{};
  bool ok = !band.empty;
  if (ok) {
    b = b_slice(in_band(A, band.lo, band.hi), theta_fin(0), bounds);
    ok = b.mid_ok && b.L < b.U;
  }
  if (!ok) {
    *band_empty = true;
    return make_result(mc);
  }
  const PlanPoly<Scalar> N = h_at(A, theta_fin(0));
  mc.feasible.empty = false;
  mc.feasible.lo = b.L;
  mc.feasible.hi = b.U;
  mc.feasible.at_lo = b.aL;
  mc.feasible.at_hi = b.aU;
  mc.b4 = least_peak_b4(N, A.hb, b.L, b.U);
  mc.margin = Scalar(1) - peak_abs(poly_axpy(mc.b4, A.hb, N));
  if (mc.margin < mc.margin_free - Scalar(64) * std::numeric_limits<Scalar>::epsilon()) mc.range_joint = 1;
  return make_result(mc);
}

/// The report of a choice that found no shape: the ranges check of the plan with shape e (duration T).
template <class Scalar>
Status refuse_ranges(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                     const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e, int n_e, const Limits<Scalar>& lim,
                     RangeViolation<Scalar>* where) {
  const auto pl = plan_with_shape(params, theta_in, theta_fin, T, e, n_e);
  if (!pl) return pl.status;
  return check_joint_ranges(pl.value, lim, where);  // success: the shape passes the ranges after all
}

/// The quartic with ranges: stage 1 (q2 exact, quartic_q2), then q1 by sampling: if the stage-1 choice leaves
/// the q1 range, the passing b_4 nearest it on each side within the feasible interval (walk_to_pass; the margin
/// is concave in b_4), the better of the two. T only sets the times of a refusal's RangeViolation.
template <class Scalar>
Result<MarginChoice<Scalar>> max_margin_b4_ranged(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                                  const Vector3<Scalar>& theta_fin, const Limits<Scalar>& lim,
                                                  const B4Bounds<Scalar>& bounds, Scalar T,
                                                  RangeViolation<Scalar>* where) {
  using R = MarginChoice<Scalar>;
  const Status sr = check_ranges(lim);
  if (!sr) return forward_error<R>(sr);
  bool band_empty = false;
  auto r = quartic_q2(params, theta_in, theta_fin, lim, bounds, &band_empty);
  if (!r) return r;
  MarginChoice<Scalar>& mc = r.value;
  if (band_empty) {
    const Status st = refuse_ranges(params, theta_in, theta_fin, T, &mc.b4, 1, lim, where);
    if (!st) return forward_error<R>(st);
    return r;  // the unconstrained choice passes after all (to the inset)
  }
  if (!lim.has_range(0)) return r;
  const Limits<Scalar> in = inset_ranges(lim);
  auto excess = [&](Scalar b4) { return q1_slack(params, theta_in, theta_fin, &b4, 1, in); };
  if (!(excess(mc.b4) > Scalar(0))) return r;
  const auto A = affine_h(params, theta_in, theta_fin(1), theta_fin(2)).value;
  const PlanPoly<Scalar> N = h_at(A, theta_fin(0));
  const Walk<Scalar> down = walk_to_pass(excess, mc.b4, mc.feasible.lo, kRangeWalkSteps, false);
  const Walk<Scalar> up = walk_to_pass(excess, mc.b4, mc.feasible.hi, kRangeWalkSteps, false);
  if (!down.found && !up.found) {
    Scalar b = down.least < up.least ? down.least_x : up.least_x;
    const Status st = refuse_ranges(params, theta_in, theta_fin, T, &b, 1, lim, where);
    if (!st) return forward_error<R>(st);
    mc.b4 = b;  // passes the true ranges, within the inset
  } else {
    const Scalar pd = down.found ? peak_abs(poly_axpy(down.x, A.hb, N)) : std::numeric_limits<Scalar>::infinity();
    const Scalar pu = up.found ? peak_abs(poly_axpy(up.x, A.hb, N)) : std::numeric_limits<Scalar>::infinity();
    mc.b4 = pd < pu ? down.x : up.x;
  }
  mc.margin = Scalar(1) - peak_abs(poly_axpy(mc.b4, A.hb, N));
  mc.range_joint = 0;
  return r;
}

/// The margin LP for degree 3 + n_shape (see max_margin_shape), its shapes kept in the band lo < h < hi
/// (+-inf: no band), started from b_4 = b4_start (strictly inside the band), with the quartic's choice (if any)
/// as a candidate.
template <class Scalar>
Result<ShapeChoice<Scalar>> shape_lp(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                     const Vector3<Scalar>& theta_fin, int degree, const B4Bounds<Scalar>& bounds,
                                     const Result<MarginChoice<Scalar>>& quartic, const HBand<Scalar>& band,
                                     Scalar b4_start) {
  using std::fabs;
  using Vec = Eigen::Matrix<Scalar, kLpDim, 1>;
  ShapeChoice<Scalar> sc;
  sc.n_shape = degree - 3;
  const auto Hr = affine_h_n(params, theta_in, theta_fin(1), theta_fin(2), degree - 3);
  if (!Hr) return {{}, Hr.status};
  Scalar scale[kMaxShape];
  shape_scales(Hr.value, scale);
  auto exact_peak = [&](const Scalar* e) {
    PlanPoly<Scalar> h = h_at(Hr.value.base, theta_fin(0));
    for (int k = 0; k < sc.n_shape; ++k) h = poly_axpy(e[k], Hr.value.hc[k], h);
    const Range<Scalar> rr = range_on(h, Scalar(0), Scalar(1));
    if (rr.max > band.hi || rr.min < band.lo) return std::numeric_limits<Scalar>::infinity();  // leaves the band
    return fabs(rr.min) > fabs(rr.max) ? fabs(rr.min) : fabs(rr.max);  // NaN if non-finite
  };
  Scalar best_peak = std::numeric_limits<Scalar>::infinity();
  if (quartic) {  // candidate 1: the quartic optimum, embedded
    sc.e[0] = quartic.value.b4;
    best_peak = exact_peak(sc.e);
  }
  bool proven_infeasible = false, any_lp = false;
  const PlanPoly<Scalar> h_goal = h_at(Hr.value.base, theta_fin(0));
  const Scalar h_end = fabs(h_goal(Scalar(0))) > fabs(h_goal(Scalar(1))) ? fabs(h_goal(Scalar(0))) : fabs(h_goal(Scalar(1)));
  for (int variant = 0; variant < 2; ++variant) {  // candidates 2 and 3
    SipProblem<Scalar> P{&Hr.value, {}, false, theta_fin(0), true};
    for (int k = 0; k < kMaxShape; ++k) P.scale[k] = scale[k];
    P.plain = variant == 0;
    P.t_floor = P.plain ? h_end : Scalar(0.05);
    P.band_lo = band.lo;
    P.band_hi = band.hi;
    Vec z0 = Vec::Zero();  // start: the zero shape (or b4_start), with a t large enough to be strictly feasible
    z0(1) = b4_start * scale[0];
    z0(kLpDim - 1) = strict_start_t(P, z0);
    if (!(z0(kLpDim - 1) > Scalar(0))) continue;
    Vec obj = Vec::Zero();
    obj(kLpDim - 1) = Scalar(-1);
    const auto s = solve_sip(P, obj, z0, Scalar(0), Scalar(0), bounds);
    if (!s.relaxed) continue;
    any_lp = true;
    // The LP over finitely many points bounds the optimum from below: t >= L there proves infeasibility.
    if (!(s.z(kLpDim - 1) < Scalar(kHLimit))) {
      proven_infeasible = true;
      continue;
    }
    // Any iterate is a candidate: its margin is measured exactly.
    Scalar e[kMaxShape] = {};
    for (int k = 0; k < sc.n_shape; ++k) e[k] = s.z(1 + k) / scale[k];
    const Scalar pk = exact_peak(e);
    if (pk < best_peak) {
      best_peak = pk;
      for (int k = 0; k < kMaxShape; ++k) sc.e[k] = e[k];
    }
  }
  if (!(best_peak < Scalar(kHLimit))) {
    if (proven_infeasible || !quartic)
      return make_error<ShapeChoice<Scalar>>(ErrorCode::Unreachable,
                                             "no shape keeps |h(w)| < 1 on the whole path for this goal (Eq. 27)");
    return make_error<ShapeChoice<Scalar>>(ErrorCode::SolverFailure,
                                           any_lp ? "the margin LP did not converge (exchange method)"
                                                  : "the margin LP could not be solved");
  }
  sc.margin = Scalar(1) - best_peak;
  sc.margin_free = sc.margin;
  return make_result(sc);
}

}  // namespace detail

/// The b_4 of largest margin whose path keeps q1, q2 within the ranges of lim (q_lo, q_hi; the other limits are
/// not used): q2 exactly (a band on h, linear in b_4), q1 by check_joint_ranges' sampling after the choice, then
/// a 1-D search in the feasible b_4 interval (docs/limits.md). Without ranges, max_margin_b4 above. When no b_4
/// keeps the path in range: JointRangeViolated, *where (if given) the violation of the shape that comes closest
/// (times in a plan of duration 1 s: multiply by T). LimitsInvalid for a range with lo >= hi or NaN.
template <class Scalar>
Result<MarginChoice<Scalar>> max_margin_b4(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                           const Vector3<Scalar>& theta_fin, const Limits<Scalar>& lim,
                                           const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded(),
                                           RangeViolation<Scalar>* where = nullptr) {
  return detail::max_margin_b4_ranged(params, theta_in, theta_fin, lim, bounds, Scalar(1), where);
}

/// Free coefficients e_0..e_{n_shape-1} maximising the plan's margin min_w (1 - |h(w)|) for one goal,
/// for u(w) of degree 3 + n_shape; Unreachable when no shape keeps |h| < kHLimit.
/// Degree 4 is exact (max_margin_b4). Above, the margin is a semi-infinite LP whose optimum is often
/// set by the fixed end values h_in, h_fin, where the exchange method converges only in the limit; so
/// three candidates are computed and the one with the best exact margin (range_on) is returned:
/// the quartic's optimum (never worse than degree 4), the plain band |h| <= t with t >= max(|h_in|,
/// |h_fin|), and the weighted band |h| <= L - (L - t) 4 s (1 - s) that the end values never limit.
template <class Scalar>
Result<ShapeChoice<Scalar>> max_margin_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                             const Vector3<Scalar>& theta_fin, int degree,
                                             const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded()) {
  static_assert(kHasDoublePrecision<Scalar>, "u(w) of degree > 4 (the exchange LP) needs Scalar = double; the quartic "
                                             "(reachable_attitudes, max_margin_b4) serves float");
  if (degree < 4 || degree > 3 + kMaxShape)
    return make_error<ShapeChoice<Scalar>>(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  const auto quartic = max_margin_b4(params, theta_in, theta_fin, bounds);
  if (degree == 4 || (!quartic && quartic.code() != ErrorCode::Unreachable)) {
    if (!quartic) return {{}, quartic.status};
    ShapeChoice<Scalar> sc;
    sc.e[0] = quartic.value.b4;
    sc.margin = sc.margin_free = quartic.value.margin;
    return make_result(sc);
  }
  return detail::shape_lp(params, theta_in, theta_fin, degree, bounds, quartic, detail::HBand<Scalar>{}, Scalar(0));
}

namespace detail {
// max_margin_shape with joint ranges (see the public overload); T only sets the times of a refusal.
template <class Scalar>
Result<ShapeChoice<Scalar>> max_margin_shape_ranged(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                                    const Vector3<Scalar>& theta_fin, int degree,
                                                    const Limits<Scalar>& lim, const B4Bounds<Scalar>& bounds, Scalar T,
                                                    RangeViolation<Scalar>* where) {
  using R = ShapeChoice<Scalar>;
  const Status sr = check_ranges(lim);
  if (!sr) return forward_error<R>(sr);
  const auto free = max_margin_shape(params, theta_in, theta_fin, degree, bounds);
  if (!free) return free;
  if (!lim.has_range(0) && !lim.has_range(1)) return free;
  const int n = degree - 3;
  // The unconstrained optimum is the answer when it is in range.
  {
    const auto pf = plan_with_shape(params, theta_in, theta_fin, Scalar(1), free.value.e, n);
    if (pf && check_joint_ranges(pf.value, lim).ok()) return free;
  }
  auto to_shape = [&](const MarginChoice<Scalar>& m) {
    ShapeChoice<Scalar> sc;
    sc.e[0] = m.b4;
    sc.n_shape = n;
    sc.margin = m.margin;
    sc.margin_free = free.value.margin;
    sc.range_joint = m.range_joint;
    return sc;
  };
  if (degree == 4) {
    const auto q = max_margin_b4_ranged(params, theta_in, theta_fin, lim, bounds, T, where);
    if (!q) return forward_error<R>(q.status);
    return make_result(to_shape(q.value));
  }
  // Stage 1: q2 exactly, the LP with the q2 band started inside the quartic's band interval.
  bool band_empty = false;
  const auto q2 = quartic_q2(params, theta_in, theta_fin, lim, bounds, &band_empty);
  if (!q2) return forward_error<R>(q2.status);
  if (band_empty) {  // no quartic keeps q2 in range; the higher degree is not searched then (docs/limits.md)
    const Status st = refuse_ranges(params, theta_in, theta_fin, T, free.value.e, n, lim, where);
    if (!st) return forward_error<R>(st);
    return free;
  }
  Result<ShapeChoice<Scalar>> r = free;
  if (lim.has_range(1)) {
    const HBand<Scalar> band = q2_band(lim, theta_in, range_inset<Scalar>());
    const Interval<Scalar>& iv = q2.value.feasible;
    r = shape_lp(params, theta_in, theta_fin, degree, bounds, q2, band, (iv.lo + iv.hi) / Scalar(2));
    if (!r) return r;
    r.value.margin_free = free.value.margin;
    if (r.value.margin < free.value.margin - Scalar(64) * std::numeric_limits<Scalar>::epsilon()) r.value.range_joint = 1;
  }
  if (!lim.has_range(0)) return r;
  // Stage 2: q1 by sampling. Along the segment from the stage-1 shape e* to the quartic's ranged choice c
  // (both inside the q2 band and |h| < 1, which are convex), the margin is concave: the passing point nearest e*;
  // then a compass search from there (the margin is not concave on the q1-feasible set, which is not convex).
  const Limits<Scalar> in = inset_ranges(lim);
  ShapeChoice<Scalar>& sc = r.value;
  auto slack = [&](const Scalar* e) { return q1_slack(params, theta_in, theta_fin, e, n, in); };
  if (!(slack(sc.e) > Scalar(0))) return r;
  const auto qc = max_margin_b4_ranged<Scalar>(params, theta_in, theta_fin, lim, bounds, T, nullptr);
  Scalar c[kMaxShape] = {};
  c[0] = qc ? qc.value.b4 : q2.value.b4;
  Scalar e0[kMaxShape];
  for (int k = 0; k < kMaxShape; ++k) e0[k] = sc.e[k];
  auto at = [&](Scalar lam, Scalar (&e)[kMaxShape]) {
    for (int k = 0; k < kMaxShape; ++k) e[k] = e0[k] + lam * (c[k] - e0[k]);
  };
  auto seg_slack = [&](Scalar lam) {
    Scalar e[kMaxShape];
    at(lam, e);
    return slack(e);
  };
  const Walk<Scalar> w = walk_to_pass(seg_slack, Scalar(0), Scalar(1), kRangeWalkSteps, static_cast<bool>(qc));
  Scalar cur[kMaxShape];
  at(w.found ? w.x : w.least_x, cur);
  if (!w.found) {
    const Status st = refuse_ranges(params, theta_in, theta_fin, T, cur, n, lim, where);
    if (!st) return forward_error<R>(st);
  }
  const auto Hr = affine_h_n(params, theta_in, theta_fin(1), theta_fin(2), n);
  if (!Hr) return forward_error<R>(Hr.status);
  const HBand<Scalar> band = lim.has_range(1) ? q2_band(lim, theta_in, range_inset<Scalar>()) : HBand<Scalar>{};
  Scalar scale[kMaxShape];
  shape_scales(Hr.value, scale);
  auto margin_of = [&](const Scalar* e) {  // exact; -inf outside |h| < kHLimit, the q2 band or the b4 bounds
    const Scalar none = -std::numeric_limits<Scalar>::infinity();
    if (!(e[0] > bounds.lo && e[0] < bounds.hi)) return none;
    PlanPoly<Scalar> h = h_at(Hr.value.base, theta_fin(0));
    for (int k = 0; k < n; ++k) h = poly_axpy(e[k], Hr.value.hc[k], h);
    const Range<Scalar> rr = range_on(h, Scalar(0), Scalar(1));
    const Scalar top = rr.max, bot = rr.min;
    if (!(top < band.hi && bot > band.lo && top < Scalar(kHLimit) && bot > -Scalar(kHLimit))) return none;
    return Scalar(1) - (-bot > top ? -bot : top);
  };
  Scalar m_cur = margin_of(cur);
  // Compass search: steps of `step` in h along each coefficient (scaled) and towards e*, halved when none
  // improves the margin while passing; at most kRangeCompassEvals q1 checks.
  int evals = 0;
  for (Scalar step = Scalar(0.125); step > Scalar(1e-7) && evals < kRangeCompassEvals;) {
    bool moved = false;
    for (int d = 0; d <= 2 * n && !moved && evals < kRangeCompassEvals; ++d) {
      FFPLAN_WORK_HOOK();
      Scalar t[kMaxShape];
      for (int k = 0; k < kMaxShape; ++k) t[k] = cur[k];
      if (d < 2 * n) {
        t[d / 2] += (d % 2 == 0 ? step : -step) / scale[d / 2];
      } else {
        const Scalar f = step * Scalar(4) < Scalar(1) ? step * Scalar(4) : Scalar(1);
        for (int k = 0; k < n; ++k) t[k] += f * (e0[k] - cur[k]);
      }
      const Scalar m = margin_of(t);
      if (!(m > m_cur + Scalar(1e-12))) continue;
      ++evals;
      if (slack(t) > Scalar(0)) continue;
      for (int k = 0; k < kMaxShape; ++k) cur[k] = t[k];
      m_cur = m;
      moved = true;
    }
    if (!moved) step /= Scalar(2);
  }
  for (int k = 0; k < kMaxShape; ++k) sc.e[k] = cur[k];
  sc.margin = m_cur;
  sc.range_joint = 0;
  return r;
}
}  // namespace detail

/// The shape of largest margin (degree 4..11) whose path keeps q1, q2 within the ranges of lim: q2 exactly (the
/// LP of max_margin_shape with the band on h that the q2 range is, started inside the quartic's band interval;
/// refused when no quartic keeps q2 in range), then q1 by sampling: when the LP's shape leaves the q1 range, the
/// passing shape nearest it on the segment to the quartic's ranged choice (max_margin_b4 with lim), on which the
/// margin is concave (so never a smaller margin than degree 4 with the same ranges), improved by a compass
/// search over the coefficients (a local search: the q1-feasible set is not convex). JointRangeViolated as
/// max_margin_b4 with lim (*where: times in a plan of 1 s).
template <class Scalar>
Result<ShapeChoice<Scalar>> max_margin_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                             const Vector3<Scalar>& theta_fin, int degree, const Limits<Scalar>& lim,
                                             const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded(),
                                             RangeViolation<Scalar>* where = nullptr) {
  static_assert(kHasDoublePrecision<Scalar>, "u(w) of degree > 4 (the exchange LP) needs Scalar = double; the quartic "
                                             "(reachable_attitudes, max_margin_b4) serves float");
  return detail::max_margin_shape_ranged(params, theta_in, theta_fin, degree, lim, bounds, Scalar(1), where);
}

/// plan() with the free coefficients chosen by maximum margin (b4 = None in Python), for u(w) of
/// degree 4 (the paper's b_4) or higher (degree - 3 free coefficients). With lim (its joint ranges q_lo, q_hi;
/// the other fields are not used), the shape of largest margin whose path stays in range (max_margin_b4 /
/// max_margin_shape with lim); JointRangeViolated when none does, *where (if given) receiving the joint, time
/// (in this plan of duration T), value and bound of the shape that comes closest.
template <class Scalar>
Result<Plan<Scalar>> plan_max_margin(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                     const Vector3<Scalar>& theta_fin, Scalar T, int degree = 4,
                                     const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded(),
                                     const Limits<Scalar>* lim = nullptr, RangeViolation<Scalar>* where = nullptr) {
  // Input checks first, so that the caller sees the same errors as plan().
  const Scalar zero[kMaxShape] = {};
  if (degree < 4 || degree > 3 + kMaxShape)
    return make_error<Plan<Scalar>>(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  const auto pre = plan_with_shape(params, theta_in, theta_fin, T, zero, degree - 3);
  if (!pre && pre.code() != ErrorCode::HOutOfRange) return pre;
  const bool ranged = lim && (lim->has_range(0) || lim->has_range(1));
  if (lim) {
    const Status sr = detail::check_ranges(*lim);
    if (!sr) return forward_error<Plan<Scalar>>(sr);
  }
  if (degree == 4) {  // exact, any Scalar
    const auto mc = ranged ? detail::max_margin_b4_ranged(params, theta_in, theta_fin, *lim, bounds, T, where)
                           : max_margin_b4(params, theta_in, theta_fin, bounds);
    if (!mc) return forward_error<Plan<Scalar>>(mc.status);
    return plan_with_shape(params, theta_in, theta_fin, T, &mc.value.b4, 1);
  }
  if constexpr (kHasDoublePrecision<Scalar>) {
    const auto sc = ranged ? detail::max_margin_shape_ranged(params, theta_in, theta_fin, degree, *lim, bounds, T, where)
                           : max_margin_shape(params, theta_in, theta_fin, degree, bounds);
    if (!sc) return forward_error<Plan<Scalar>>(sc.status);
    return plan_with_shape(params, theta_in, theta_fin, T, sc.value.e, sc.value.n_shape);
  } else {
    return make_error<Plan<Scalar>>(ErrorCode::DegreeInvalid,
                                    "u(w) of degree > 4 needs Scalar = double (the exchange LP's tolerances)");
  }
}


}  // namespace ffplan
