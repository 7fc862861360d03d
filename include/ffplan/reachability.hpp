// ffplan: exact reachability for the CM-mount planner (Sections III.B and IV).
// For fixed end joint angles, h(w) of Eq. 31 is affine in the unknowns theta_0_fin and b_4:
//   h(s) = h0(s) + hx(s) theta_0_fin + hb(s) b_4,   s = (w - w_in) / (w_fin - w_in) in [0, 1],
// so the feasible set {(theta_0_fin, b_4) : |h(s)| < 1 for all s} is convex (an intersection of slabs).
// For one theta_0_fin the feasible b_4 form an interval whose ends are extremes of rational
// functions (a - h0 - hx x) / hb, found exactly from polynomial roots; the reachable theta_0_fin form
// an interval, found by bisection on the concave width of that b_4 interval. No grid scan.
#pragma once

#include <cmath>
#include <limits>

#include "ffplan/lp.hpp"
#include "ffplan/planner.hpp"

namespace ffplan {

/// Which constraint limits a reachable interval or a b_4 interval.
enum class Active : int {
  None = 0,
  HUpper,  ///< h(w) = +1 at w (arm stretched: theta_2 - theta_1 = 0)
  HLower,  ///< h(w) = -1 at w (arm folded: theta_2 - theta_1 = pi)
  B4Min,   ///< the lower bound on b_4
  B4Max,   ///< the upper bound on b_4
  AngleLimit,  ///< the supported angle range |theta_0_fin| <= kMaxAngle (1e4 rad)
};

constexpr const char* to_string(Active a) {
  switch (a) {
    case Active::None: return "none";
    case Active::HUpper: return "h=+1";
    case Active::HLower: return "h=-1";
    case Active::B4Min: return "b4_min";
    case Active::B4Max: return "b4_max";
    case Active::AngleLimit: return "angle_limit";
  }
  return "unknown";
}

template <class Scalar>
struct ActiveConstraint {
  Active kind = Active::None;
  Scalar w = 0;  ///< where on the path (w = theta_1, rad) an h constraint is active
};

/// h(s) = h0 + hx * (theta_0_fin - x_ref) + hb * b_4 for fixed theta_in, theta_1_fin, theta_2_fin.
/// The reference x_ref = theta_0_in keeps h0 and hx (x - x_ref) of the size of h itself, whatever the
/// size of theta_0 and of alpha_0 / alpha_3.
template <class Scalar>
struct AffineH {
  PlanPoly<Scalar> h0, hx, hb;
  Scalar x_ref = 0;  ///< theta_0_in, rad
  Scalar w_in = 0, w_fin = 0;
  CmCoefficients<Scalar> alpha{};
  Scalar u_in = 0;
  Scalar u_fin0 = 0;  ///< u_fin with theta_0_fin = 0 (u_fin = alpha0 theta_0_fin + u_fin0, Eq. 25a)
  Scalar du_ref = 0;  ///< u_fin - u_in with theta_0_fin = x_ref, from angle differences (Eq. 25a)
};

/// An interval (lo, hi) of feasible values; `empty` when there is none. The feasible set is open:
/// lo and hi are its limits, reached to rounding.
template <class Scalar>
struct Interval {
  bool empty = true;
  Scalar lo = 0, hi = 0;
  ActiveConstraint<Scalar> at_lo{}, at_hi{};
  bool contains(Scalar x) const { return !empty && x > lo && x < hi; }
};

/// Bounds on b_4 (use +-infinity for unbounded).
template <class Scalar>
struct B4Bounds {
  Scalar lo = -std::numeric_limits<Scalar>::infinity();
  Scalar hi = std::numeric_limits<Scalar>::infinity();
  static B4Bounds paper() { return B4Bounds{Scalar(-100), Scalar(100)}; }  // Section IV's scan range
  static B4Bounds unbounded() { return B4Bounds{}; }
};

/// One end of the reachable attitude interval: the attitude, a b_4 that (just) reaches it, and
/// the two constraints that meet there (the lower and the upper bound of the b_4 interval).
template <class Scalar>
struct ReachEnd {
  Scalar theta0 = 0;
  Scalar b4 = 0;
  ActiveConstraint<Scalar> lower{}, upper{};
};

/// The reachable final attitudes of one maneuver.
template <class Scalar>
struct Reachability {
  bool empty = true;
  Scalar lo = 0, hi = 0;  ///< reachable theta_0_fin in the open interval (lo, hi), rad
  ReachEnd<Scalar> at_lo{}, at_hi{};
  /// The physical limit of any single monotone segment in w (single_segment_bound): theta_0_fin in
  /// (bound_lo, bound_hi), width 4 alpha_3 |w_fin - w_in| / alpha_0, whatever the degree of u(w).
  Scalar bound_lo = 0, bound_hi = 0;
};

namespace detail {

template <class Scalar>
PlanPoly<Scalar> poly_mul(const PlanPoly<Scalar>& a, const PlanPoly<Scalar>& b) {
  PlanPoly<Scalar> c;
  c.n = a.n + b.n - 1;
  if (c.n > kPolyCap) c.n = kPolyCap;  // callers stay within capacity (degree <= 11)
  for (int i = 0; i < c.n; ++i) c.c[i] = Scalar(0);
  for (int i = 0; i < a.n; ++i)
    for (int j = 0; j < b.n && i + j < kPolyCap; ++j) c.c[i + j] += a.c[i] * b.c[j];
  return c;
}

template <class Scalar>
PlanPoly<Scalar> poly_axpy(Scalar alpha, const PlanPoly<Scalar>& x, const PlanPoly<Scalar>& y) {  // alpha x + y
  PlanPoly<Scalar> r;
  r.n = x.n > y.n ? x.n : y.n;
  for (int i = 0; i < r.n; ++i) r.c[i] = (i < x.n ? alpha * x.c[i] : Scalar(0)) + (i < y.n ? y.c[i] : Scalar(0));
  return r;
}

/// h(s) for theta_0_fin = x and b_4 = 0.
template <class Scalar>
PlanPoly<Scalar> h_at(const AffineH<Scalar>& A, Scalar x) {
  return poly_axpy(x - A.x_ref, A.hx, A.h0);
}

/// The b_4 interval for one theta_0_fin = x, with its limiting constraints. `L > U` means empty.
template <class Scalar>
struct BSlice {
  Scalar L, U;
  ActiveConstraint<Scalar> aL, aU;
  bool mid_ok;  ///< |h(w_mid)| < 1 (at s = 1/2, hb = 0 and b_4 has no influence)
};

template <class Scalar>
BSlice<Scalar> b_slice(const AffineH<Scalar>& A, Scalar x, const B4Bounds<Scalar>& bounds) {
  using std::fabs;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  BSlice<Scalar> r{-inf, inf, {}, {}, true};
  const PlanPoly<Scalar> N = h_at(A, x);
  const PlanPoly<Scalar>& C = A.hb;
  const Scalar dw = A.w_fin - A.w_in;
  auto w_of = [&](Scalar s) { return A.w_in + dw * s; };
  const Scalar lim = Scalar(kHLimit);
  const Scalar n_mid = N(Scalar(0.5));
  if (!(fabs(n_mid) < lim)) {
    r.mid_ok = false;
    r.L = inf;
    r.U = -inf;
    r.aL = r.aU = ActiveConstraint<Scalar>{n_mid > 0 ? Active::HUpper : Active::HLower, w_of(Scalar(0.5))};
    return r;
  }
  const PlanPoly<Scalar> dN = N.derivative(), dC = C.derivative();
  const PlanPoly<Scalar> dNC = poly_mul(dN, C), NdC = poly_mul(N, dC);
  // f_a(s) = (a - N) / C has f_a' = 0 where R_a = N' C + (a - N) C' = 0.
  for (int piece = 0; piece < 2; ++piece) {
    const Scalar s0 = piece == 0 ? Scalar(0) : Scalar(0.5), s1 = piece == 0 ? Scalar(0.5) : Scalar(1);
    const bool c_pos = C(s0 + (s1 - s0) / Scalar(2)) > Scalar(0);
    for (int ai = 0; ai < 2; ++ai) {
      const Scalar a = ai == 0 ? -lim : lim;
      // C > 0: b > f_{-1} (h = -1 limits from below), b < f_{+1}; C < 0: the roles swap.
      const bool is_lower = (a < Scalar(0)) == c_pos;
      PlanPoly<Scalar> R = poly_axpy(Scalar(-1), NdC, dNC);  // N'C - N C'
      R = poly_axpy(a, dC, R);                                // + a C'
      Scalar cand[kPolyCap + 2];
      int nc = real_roots_in(R, s0, s1, reinterpret_cast<Scalar(&)[kPolyCap]>(cand));
      cand[nc++] = s0 + (s1 - s0) / Scalar(4);  // any s gives a valid bound: two safe extras
      cand[nc++] = s0 + Scalar(3) * (s1 - s0) / Scalar(4);
      for (int i = 0; i < nc; ++i) {
        const Scalar s = cand[i];
        const Scalar c = C(s);
        if (c == Scalar(0)) continue;
        const Scalar f = (a - N(s)) / c;
        const ActiveConstraint<Scalar> act{a > 0 ? Active::HUpper : Active::HLower, w_of(s)};
        if (is_lower) {
          if (f > r.L) { r.L = f; r.aL = act; }
        } else {
          if (f < r.U) { r.U = f; r.aU = act; }
        }
      }
    }
  }
  if (bounds.lo >= r.L) { r.L = bounds.lo; r.aL = ActiveConstraint<Scalar>{Active::B4Min, Scalar(0)}; }
  if (bounds.hi <= r.U) { r.U = bounds.hi; r.aU = ActiveConstraint<Scalar>{Active::B4Max, Scalar(0)}; }
  return r;
}

template <class Scalar>
Scalar slice_width(const AffineH<Scalar>& A, Scalar x, const B4Bounds<Scalar>& bounds) {
  const BSlice<Scalar> b = b_slice(A, x, bounds);
  if (!b.mid_ok) return -std::numeric_limits<Scalar>::infinity();
  return b.U - b.L;
}

// Golden-section maximisation of a concave (or unimodal) function on [a, b].
template <class Scalar, class F>
Scalar golden_max(F f, Scalar a, Scalar b, int iters = 100) {
  const Scalar g = Scalar(0.6180339887498948482L);
  Scalar x1 = b - g * (b - a), x2 = a + g * (b - a);
  Scalar f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < iters && b - a > std::numeric_limits<Scalar>::epsilon() * (std::fabs(a) + std::fabs(b)); ++i) {
    if (f1 < f2) {
      a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); f2 = f(x2);
    } else {
      b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); f1 = f(x1);
    }
  }
  return f1 > f2 ? x1 : x2;
}

// Bisection for the boundary of {pred true} between a (true) and b (false).
template <class Scalar, class Pred>
Scalar bisect_boundary(Pred inside, Scalar a, Scalar b) {
  for (int i = 0; i < 200; ++i) {
    const Scalar m = a + (b - a) / Scalar(2);
    if (m == a || m == b) break;
    if (inside(m)) a = m; else b = m;
  }
  return a;
}

/// The b4 in [lo, hi] of the least peak |h| = max_s |h0(s) + hb(s) b4| (convex in b4): golden section,
/// then the middle of the flat top (a whole sub-interval attains the minimum when an end value of h sets it).
template <class Scalar>
Scalar least_peak_b4(const PlanPoly<Scalar>& h0, const PlanPoly<Scalar>& hb, Scalar lo, Scalar hi) {
  using std::fabs;
  auto peak = [&](Scalar b) {
    const Range<Scalar> r = range_on(poly_axpy(b, hb, h0), Scalar(0), Scalar(1));
    return fabs(r.min) > fabs(r.max) ? fabs(r.min) : fabs(r.max);
  };
  const Scalar bs = golden_max([&](Scalar b) { return -peak(b); }, lo, hi);
  const Scalar best = peak(bs);
  const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
  auto flat = [&](Scalar b) { return peak(b) <= best + tol; };
  const Scalar b1 = bisect_boundary(flat, bs, lo), b2 = bisect_boundary(flat, bs, hi);
  return (b1 + b2) / Scalar(2);
}

template <class Scalar>
Status check_bounds(const B4Bounds<Scalar>& b) {
  using std::isnan;
  if (isnan(b.lo) || isnan(b.hi) || !(b.lo < b.hi))
    return Status::error(ErrorCode::BoundsInvalid, "b4 bounds must satisfy lo < hi (use +-inf for no bound)");
  return Status::success();
}

}  // namespace detail

/// h(s) as an affine function of (theta_0_fin, b_4) for fixed start and final joint angles (Eq. 31).
template <class Scalar>
Result<AffineH<Scalar>> affine_h(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                 Scalar theta1_fin, Scalar theta2_fin) {
  // The planner's own checks (parameters, angles, branches, end points) on the path with
  // theta_0_fin = theta_0_in and b_4 = 0 (no duration: reachability is a property of paths).
  const Scalar zero = Scalar(0);
  const auto a = cm_coefficients(params);
  if (!a) return forward_error<AffineH<Scalar>>(a.status);
  if (!std::isfinite(theta_in(0)))
    return make_error<AffineH<Scalar>>(ErrorCode::AngleNotFinite, "theta_in must be finite");
  const Vector3<Scalar> ref_goal(theta_in(0), theta1_fin, theta2_fin);
  const auto base = detail::cm_path_unchecked(a.value, params, theta_in, ref_goal, &zero, 1);
  if (!base) return forward_error<AffineH<Scalar>>(base.status);
  const CmPath<Scalar>& p = base.value;
  AffineH<Scalar> A;
  A.alpha = p.alpha;
  A.x_ref = theta_in(0);
  A.w_in = p.w_in;
  A.w_fin = p.w_fin;
  A.u_in = p.u_in;
  A.u_fin0 = cm_forward(p.alpha, Vector3<Scalar>(zero, theta1_fin, theta2_fin))(0);
  A.du_ref = detail::cm_dutilde(p.alpha, theta_in, ref_goal) - p.alpha.alpha1 * (p.w_fin - p.w_in);
  A.h0 = p.h_s;
  const Scalar dw = p.w_fin - p.w_in, k = Scalar(-1) / (dw * Scalar(2) * p.alpha.alpha3);
  // d g / d u_fin = 3 s^2 - 2 s^3 (Eq. 30 via the Hermite form), d u_fin / d theta_0_fin = alpha_0 (Eq. 25a).
  A.hx.n = 3;
  A.hx.c[0] = Scalar(0);
  A.hx.c[1] = k * p.alpha.alpha0 * Scalar(6);
  A.hx.c[2] = k * p.alpha.alpha0 * Scalar(-6);
  // d g / d b_4 = dw^4 (s^2 - 2 s^3 + s^4).
  const Scalar dw4 = dw * dw * dw * dw;
  A.hb.n = 4;
  A.hb.c[0] = Scalar(0);
  A.hb.c[1] = k * dw4 * Scalar(2);
  A.hb.c[2] = k * dw4 * Scalar(-6);
  A.hb.c[3] = k * dw4 * Scalar(4);
  return make_result(A);
}

namespace detail {
// The single-segment physical bound: u_fin - u_in = -int v dw with v in (alpha1 - 2 alpha3, alpha1 + 2 alpha3).
template <class Scalar>
Interval<Scalar> single_segment_bound(const AffineH<Scalar>& A) {
  using std::fabs;
  const CmCoefficients<Scalar>& a = A.alpha;
  const Scalar dw = A.w_fin - A.w_in;
  const Scalar xc = A.x_ref + (-a.alpha1 * dw - A.du_ref) / a.alpha0;
  const Scalar half = Scalar(2) * a.alpha3 * fabs(dw) / a.alpha0;
  Interval<Scalar> out;
  out.empty = false;
  out.lo = xc - half;
  out.hi = xc + half;
  return out;
}
}  // namespace detail

/// The physical limit of any single rest-to-rest segment along which w = theta_1 moves monotonically
/// from theta_1_in to theta1_fin (CM mount), whatever the degree of u(w): theta_0_fin in the open
/// interval (lo, hi) of width 4 alpha_3 |w_fin - w_in| / alpha_0, edged by h = +-1 held throughout.
template <class Scalar>
Result<Interval<Scalar>> single_segment_bound(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                             Scalar theta1_fin, Scalar theta2_fin) {
  const auto A = affine_h(params, theta_in, theta1_fin, theta2_fin);
  if (!A) return forward_error<Interval<Scalar>>(A.status);
  return make_result(detail::single_segment_bound(A.value));
}

/// The feasible b_4 interval for one goal (Eqs. 31-33 decided exactly); empty when none.
template <class Scalar>
Result<Interval<Scalar>> b4_interval(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                     const Vector3<Scalar>& theta_fin,
                                     const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded()) {
  const Status sb = detail::check_bounds(bounds);
  if (!sb) return {{}, sb};
  const auto A = affine_h(params, theta_in, theta_fin(1), theta_fin(2));
  if (!A) return {{}, A.status};
  if (!std::isfinite(theta_fin(0)))
    return make_error<Interval<Scalar>>(ErrorCode::AngleNotFinite, "theta_fin must be finite");
  Interval<Scalar> out;
  // A goal beyond the supported angle range cannot be planned: no b_4 serves it (as reachable_attitudes).
  if (!(std::fabs(theta_fin(0)) <= Scalar(kMaxAngle))) return make_result(out);
  const detail::BSlice<Scalar> b = detail::b_slice(A.value, theta_fin(0), bounds);
  out.empty = !(b.mid_ok && b.L < b.U);
  out.lo = b.L;
  out.hi = b.U;
  out.at_lo = b.aL;
  out.at_hi = b.aU;
  return make_result(out);
}

/// The interval of reachable final spacecraft attitudes theta_0_fin for the quartic planner, for
/// given start and final joint angles, with b_4 within bounds; its ends to rounding, and which
/// constraints meet at each end.
template <class Scalar>
Result<Reachability<Scalar>> reachable_attitudes(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                                 Scalar theta1_fin, Scalar theta2_fin,
                                                 const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::paper()) {
  using std::fabs;
  const Status sb = detail::check_bounds(bounds);
  if (!sb) return {{}, sb};
  const auto Ar = affine_h(params, theta_in, theta1_fin, theta2_fin);
  if (!Ar) return {{}, Ar.status};
  const AffineH<Scalar>& A = Ar.value;
  const Scalar dw = A.w_fin - A.w_in;
  Reachability<Scalar> R;
  const Interval<Scalar> bound = detail::single_segment_bound(A);
  R.bound_lo = bound.lo;
  R.bound_hi = bound.hi;
  // At s = 1/2 the b_4 term vanishes: |h0 + hx x| < 1 there is a condition on x alone.
  const Scalar hx_mid = A.hx(Scalar(0.5)), h0_mid = A.h0(Scalar(0.5));
  Scalar m1 = A.x_ref + (-Scalar(kHLimit) - h0_mid) / hx_mid, m2 = A.x_ref + (Scalar(kHLimit) - h0_mid) / hx_mid;
  if (m1 > m2) { const Scalar t = m1; m1 = m2; m2 = t; }
  Scalar xa = R.bound_lo > m1 ? R.bound_lo : m1;
  Scalar xb = R.bound_hi < m2 ? R.bound_hi : m2;
  // Attitudes beyond the supported angle range are not reachable: no plan could be made for them.
  const Scalar amax = Scalar(kMaxAngle);
  const bool clip_lo = xa < -amax, clip_hi = xb > amax;
  if (clip_lo) xa = -amax;
  if (clip_hi) xb = amax;
  if (!(xa < xb)) return make_result(R);
  auto width = [&](Scalar x) { return detail::slice_width(A, x, bounds); };
  const Scalar xs = detail::golden_max(width, xa, xb);
  if (!(width(xs) > Scalar(0))) return make_result(R);
  auto inside = [&](Scalar x) { return width(x) > Scalar(0); };
  R.empty = false;
  R.lo = detail::bisect_boundary(inside, xs, xa);
  R.hi = detail::bisect_boundary(inside, xs, xb);
  const Scalar w_mid = A.w_in + dw / Scalar(2);
  for (int e = 0; e < 2; ++e) {
    ReachEnd<Scalar>& end = e == 0 ? R.at_lo : R.at_hi;
    end.theta0 = e == 0 ? R.lo : R.hi;
    const Scalar n_mid = detail::h_at(A, end.theta0)(Scalar(0.5));
    const Scalar tol = Scalar(1e-7);
    if (fabs(n_mid) > Scalar(1) - tol) {
      // Limited by h(w_mid) = +-1, which b_4 cannot change (its term vanishes at s = 1/2). The b_4
      // window shrinks like the square root of the distance to the end: take it a little inside.
      end.lower = end.upper = ActiveConstraint<Scalar>{n_mid > 0 ? Active::HUpper : Active::HLower, w_mid};
      Scalar x_in = end.theta0 + (e == 0 ? Scalar(1) : Scalar(-1)) * tol * (R.hi - R.lo);
      const detail::BSlice<Scalar> b = detail::b_slice(A, x_in, bounds);
      end.b4 = (b.L + b.U) / Scalar(2);
    } else {
      const detail::BSlice<Scalar> b = detail::b_slice(A, end.theta0, bounds);
      end.b4 = (b.L + b.U) / Scalar(2);
      end.lower = b.aL;
      end.upper = b.aU;
    }
  }
  const Scalar atol = Scalar(1e-9) * amax;
  if (clip_lo && R.lo <= -amax + atol) R.at_lo.lower = R.at_lo.upper = ActiveConstraint<Scalar>{Active::AngleLimit, Scalar(0)};
  if (clip_hi && R.hi >= amax - atol) R.at_hi.lower = R.at_hi.upper = ActiveConstraint<Scalar>{Active::AngleLimit, Scalar(0)};
  return make_result(R);
}

/// The b_4 that maximises the plan's margin min_w (1 - |h(w)|) for a goal, and that margin.
/// max_w |h| is convex in b_4; when the best margin is set by an end point (h_in or h_fin are fixed by
/// the goal) a whole sub-interval of b_4 attains it, and its midpoint is returned.
template <class Scalar>
struct MarginChoice {
  Scalar b4 = 0;
  Scalar margin = 0;
  Interval<Scalar> feasible{};  ///< the feasible b_4 interval it was chosen from
};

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
  mc.feasible = bi.value;
  return make_result(mc);
}

// ---------------------------------------------------------------------------------------------
// More freedom: u(w) of degree n = 3 + n_shape, n_shape free coefficients e_k (e_0 = b_4). The set of
// (theta_0_fin, e) with |h| <= 1 stays convex; its extremes in theta_0_fin are semi-infinite linear
// programs, solved by an exchange method: an LP over a finite set of path points (lp.hpp), then the
// exact range of h on the whole path (range_on) adds the worst point, until no point violates.
// ---------------------------------------------------------------------------------------------

/// h(s) = h0 + hx theta_0_fin + sum_k hc[k] e_k for u(w) of degree 3 + n_shape.
template <class Scalar>
struct AffineHN {
  AffineH<Scalar> base;  ///< h0, hx (and hb = hc[0])
  PlanPoly<Scalar> hc[kMaxShape];
  int n_shape = 1;
};

template <class Scalar>
Result<AffineHN<Scalar>> affine_h_n(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                    Scalar theta1_fin, Scalar theta2_fin, int n_shape) {
  if (n_shape < 1 || n_shape > kMaxShape)
    return make_error<AffineHN<Scalar>>(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  const auto A = affine_h(params, theta_in, theta1_fin, theta2_fin);
  if (!A) return {{}, A.status};
  AffineHN<Scalar> H;
  H.base = A.value;
  H.n_shape = n_shape;
  const Scalar dw = A.value.w_fin - A.value.w_in, k = Scalar(-1) / (dw * Scalar(2) * A.value.alpha.alpha3);
  for (int j = 0; j < n_shape; ++j) {
    Scalar e[kMaxShape] = {};
    e[j] = Scalar(1);
    // The free part of Eq. 30's solution alone (all end values zero), differentiated as in Eq. 31.
    PlanPoly<Scalar> g = detail::g_in_s(Scalar(0), Scalar(0), Scalar(0), dw, e, j + 1);
    PlanPoly<Scalar> d = g.derivative();
    for (int i = 0; i < d.n; ++i) d.c[i] *= k;
    H.hc[j] = d;
  }
  return make_result(H);
}

namespace detail {

constexpr int kLpDim = 2 + kMaxShape;  // theta_0_fin, e_0..e_7, t
constexpr int kLpRows = 160;

/// The semi-infinite LP  max obj^T z  s.t. for all s in [0, 1]:
///   |h(s; z)| <= 1                          (use_t false: the feasible set itself), or
///   |h(s; z)| <= 1 - (1 - t) phi(s)         (use_t true; phi = 4 s (1 - s), t in [0.05, ...]: t < 1 iff
///                                            feasible, and 1 - t is a margin the fixed end values never limit),
/// z = (x, e~_0.., t) with scaled shape variables e~_k = e_k * scale_k. Exchange method from z0,
/// which must satisfy the constraints strictly on the whole path.
template <class Scalar>
struct SipResult {
  bool ok = false;        ///< converged: z satisfies the constraints on the whole path
  bool relaxed = false;   ///< an LP over finitely many points was solved: z is its optimum (a bound)
  Eigen::Matrix<Scalar, kLpDim, 1> z;
  Scalar s_active[4] = {};
  int sign_active[4] = {};
  int n_active = 0;
};

template <class Scalar>
struct SipProblem {
  const AffineHN<Scalar>* H;
  Scalar scale[kMaxShape];
  bool x_free;
  Scalar x_fixed;
  bool use_t;
  bool plain = false;      ///< with use_t: the plain band |h| <= t (phi = 1) instead of the weighted one
  Scalar t_floor = Scalar(0.05);  ///< lower bound on t (see solve_sip)

  PlanPoly<Scalar> h_of(const Eigen::Matrix<Scalar, kLpDim, 1>& z) const {
    PlanPoly<Scalar> h = h_at(H->base, x_free ? z(0) : x_fixed);
    for (int k = 0; k < H->n_shape; ++k) h = poly_axpy(z(1 + k) / scale[k], H->hc[k], h);
    return h;
  }
  Scalar phi(Scalar s) const { return plain ? Scalar(1) : Scalar(4) * s * (Scalar(1) - s); }
  /// The limit L - (L - t) phi(s) on |h| as a polynomial in s (L = kHLimit; just L without t).
  PlanPoly<Scalar> limit(Scalar t) const {
    const Scalar L = Scalar(kHLimit);
    const Scalar a = use_t ? (L - t) : Scalar(0);
    PlanPoly<Scalar> lim;
    if (plain) {
      lim.n = 1;
      lim.c[0] = L - a;
      return lim;
    }
    lim.n = 3;
    lim.c[0] = L;
    lim.c[1] = Scalar(-4) * a;
    lim.c[2] = Scalar(4) * a;
    return lim;
  }
  /// Worst violation over the path of +h - lim and -h - lim, and where.
  Scalar violation(const Eigen::Matrix<Scalar, kLpDim, 1>& z, Scalar& s_plus, Scalar& v_plus, Scalar& s_minus,
                   Scalar& v_minus) const {
    const PlanPoly<Scalar> h = h_of(z);
    const PlanPoly<Scalar> lim = limit(z(kLpDim - 1));
    const Range<Scalar> rp = range_on(poly_axpy(Scalar(-1), lim, h), Scalar(0), Scalar(1));
    PlanPoly<Scalar> mh = h;
    for (int i = 0; i < mh.n; ++i) mh.c[i] = -mh.c[i];
    const Range<Scalar> rm = range_on(poly_axpy(Scalar(-1), lim, mh), Scalar(0), Scalar(1));
    s_plus = rp.arg_max;
    v_plus = rp.max;
    s_minus = rm.arg_max;
    v_minus = rm.max;
    return v_plus > v_minus ? v_plus : v_minus;
  }
};

template <class Scalar>
SipResult<Scalar> solve_sip(const SipProblem<Scalar>& P, const Eigen::Matrix<Scalar, kLpDim, 1>& obj,
                            const Eigen::Matrix<Scalar, kLpDim, 1>& z0, Scalar x_lo, Scalar x_hi,
                            const B4Bounds<Scalar>& b4b) {
  using Vec = Eigen::Matrix<Scalar, kLpDim, 1>;
  const int m = P.H->n_shape;
  const Scalar big = Scalar(1e6);
  auto grad_at = [&](Scalar s) {  // d h(s) / d z
    Vec g = Vec::Zero();
    if (P.x_free) g(0) = P.H->base.hx(s);
    for (int k = 0; k < m; ++k) g(1 + k) = P.H->hc[k](s) / P.scale[k];
    return g;
  };
  Scalar pts[64];
  int np = 0;
  for (int i = 0; i < 31; ++i) pts[np++] = (Scalar(i) + Scalar(0.5)) / Scalar(31);
  pts[np++] = Scalar(0.5);
  SipResult<Scalar> out;
  const PlanPoly<Scalar> h0 = P.h_of(z0);
  const Scalar t0 = z0(kLpDim - 1);
  for (int iter = 0; iter < 100; ++iter) {
    DenseLp<Scalar, kLpDim, kLpRows> lp;
    for (int i = 0; i < np; ++i) {
      const Scalar s = pts[i];
      const Vec g = grad_at(s);
      const Scalar hv = h0(s), ph = P.use_t ? P.phi(s) : Scalar(0);
      const Scalar lim0 = P.limit(t0)(s);  // the limit at z0
      Vec gp = g, gm = -g;
      gp(kLpDim - 1) = -ph;
      gm(kLpDim - 1) = -ph;
      lp.add_row(gp, lim0 - hv);  //  h(s) <= 1 - (1 - t) phi(s)
      lp.add_row(gm, lim0 + hv);  // -h(s) <= 1 - (1 - t) phi(s)
    }
    auto box = [&](int i, Scalar lo, Scalar hi) {
      const Vec e = Vec::Unit(i);
      lp.add_row(e, hi - z0(i));
      lp.add_row(-e, z0(i) - lo);
    };
    if (P.x_free) box(0, x_lo, x_hi);
    for (int k = 0; k < m; ++k) {
      Scalar lo = -big, hi = big;
      if (k == 0) {
        if (b4b.lo * P.scale[0] > lo) lo = b4b.lo * P.scale[0];
        if (b4b.hi * P.scale[0] < hi) hi = b4b.hi * P.scale[0];
      }
      box(1 + k, lo, hi);
    }
    // t >= 0.05: asking for more than a 0.95 margin would pinch the band to zero width at s = 1/2,
    // where the exchange could only converge in the limit.
    if (P.use_t) box(kLpDim - 1, P.t_floor, t0 + Scalar(1));
    Vec y;
    Eigen::Matrix<Scalar, kLpRows, 1> lam;
    if (solve_lp(lp, obj, y, lam) != LpStatus::Optimal) return out;
    const Vec z = z0 + y;
    out.relaxed = true;
    out.z = z;
    Scalar sp, vp, sm, vm;
    const Scalar viol = P.violation(z, sp, vp, sm, vm);
    if (viol <= Scalar(1e-12)) {
      out.ok = true;
      for (int i = 0; i < np && out.n_active < 4; ++i)
        for (int sg = 0; sg < 2; ++sg)
          if (lam(2 * i + sg) > Scalar(0) && out.n_active < 4) {
            out.s_active[out.n_active] = pts[i];
            out.sign_active[out.n_active++] = sg == 0 ? 1 : -1;
          }
      return out;
    }
    // Keep the points whose rows are active, then add the worst points of the exact check.
    if (np >= 60) {
      int keep = 0;
      for (int i = 0; i < np; ++i)
        if (lam(2 * i) > Scalar(0) || lam(2 * i + 1) > Scalar(0)) pts[keep++] = pts[i];
      np = keep;
    }
    if (vp > Scalar(1e-12) && np < 64) pts[np++] = sp;
    if (vm > Scalar(1e-12) && np < 64) pts[np++] = sm;
  }
  return out;
}

/// A t that makes z0 strictly feasible for the weighted problem (use_t), or a negative value if none found.
template <class Scalar>
Scalar strict_start_t(const SipProblem<Scalar>& P, Eigen::Matrix<Scalar, kLpDim, 1> z0) {
  using std::fabs;
  const PlanPoly<Scalar> h = P.h_of(z0);
  Scalar worst = Scalar(-1);
  for (int i = 1; i < 256; ++i) {
    const Scalar s = Scalar(i) / Scalar(256);
    const Scalar q = (fabs(h(s)) - Scalar(kHLimit)) / P.phi(s);
    if (q > worst) worst = q;
  }
  Scalar add = (worst > Scalar(0) ? worst : Scalar(0)) + Scalar(0.01);
  for (int k = 0; k < 60; ++k, add *= Scalar(2)) {
    z0(kLpDim - 1) = Scalar(1) + add;
    Scalar a, b, c, d;
    if (P.violation(z0, a, b, c, d) < Scalar(0)) return z0(kLpDim - 1);
  }
  return Scalar(-1);
}

template <class Scalar>
void shape_scales(const AffineHN<Scalar>& H, Scalar (&scale)[kMaxShape]) {
  using std::fabs;
  for (int k = 0; k < kMaxShape; ++k) scale[k] = Scalar(1);
  for (int k = 0; k < H.n_shape; ++k) {
    Scalar mx = 0;
    for (int i = 0; i <= 64; ++i) {
      const Scalar v = fabs(H.hc[k](Scalar(i) / Scalar(64)));
      if (v > mx) mx = v;
    }
    if (mx > Scalar(0)) scale[k] = mx;
  }
}

}  // namespace detail

/// Reachable theta_0_fin for u(w) of degree 3 + n_shape (n_shape = 1 is the paper's quartic; then the
/// bisection method above is used). bounds apply to e_0 = b_4; the other coefficients are free.
template <class Scalar>
Result<Reachability<Scalar>> reachable_attitudes_degree(const SystemParams<Scalar>& params,
                                                        const Vector3<Scalar>& theta_in, Scalar theta1_fin,
                                                        Scalar theta2_fin, int degree,
                                                        const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::paper()) {
  static_assert(kHasDoublePrecision<Scalar>, "u(w) of degree > 4 (the exchange LP) needs Scalar = double; the quartic "
                                             "(reachable_attitudes, max_margin_b4) serves float");
  using Vec = Eigen::Matrix<Scalar, detail::kLpDim, 1>;
  if (degree < 4 || degree > 3 + kMaxShape)
    return make_error<Reachability<Scalar>>(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  if (degree == 4) return reachable_attitudes(params, theta_in, theta1_fin, theta2_fin, bounds);
  const Status sb = detail::check_bounds(bounds);
  if (!sb) return {{}, sb};
  const auto Hr = affine_h_n(params, theta_in, theta1_fin, theta2_fin, degree - 3);
  if (!Hr) return {{}, Hr.status};
  const AffineHN<Scalar>& H = Hr.value;
  // Start from the quartic solution's centre (strictly feasible for every higher degree).
  const auto q = reachable_attitudes(params, theta_in, theta1_fin, theta2_fin, bounds);
  if (!q) return q;
  Reachability<Scalar> R = q.value;
  // The LP's box on theta_0_fin: the single-segment bound within the supported angle range.
  const Scalar x_lo = R.bound_lo > -Scalar(kMaxAngle) ? R.bound_lo : -Scalar(kMaxAngle);
  const Scalar x_hi = R.bound_hi < Scalar(kMaxAngle) ? R.bound_hi : Scalar(kMaxAngle);
  if (!(x_lo < x_hi)) return make_result(R);
  Scalar scale[kMaxShape];
  detail::shape_scales(H, scale);
  Vec z0 = Vec::Zero();
  if (!R.empty) {
    z0(0) = (R.lo + R.hi) / Scalar(2);
    const detail::BSlice<Scalar> b = detail::b_slice(H.base, z0(0), bounds);
    z0(1) = (b.L + b.U) / Scalar(2) * scale[0];
  } else {
    // Minimise the weighted peak of |h| over (x, e) first; a strictly feasible start exists iff t < 1.
    detail::SipProblem<Scalar> Pt{&H, {}, true, Scalar(0), true};
    for (int k = 0; k < kMaxShape; ++k) Pt.scale[k] = scale[k];
    Vec zt = Vec::Zero();
    zt(0) = (R.bound_lo + R.bound_hi) / Scalar(2);
    zt(detail::kLpDim - 1) = detail::strict_start_t(Pt, zt);
    if (!(zt(detail::kLpDim - 1) > Scalar(0))) return make_result(R);
    Vec obj = Vec::Zero();
    obj(detail::kLpDim - 1) = Scalar(-1);
    const auto mm = detail::solve_sip(Pt, obj, zt, x_lo, x_hi, bounds);
    if (!mm.relaxed || !(mm.z(detail::kLpDim - 1) < Scalar(1))) return make_result(R);
    if (!mm.ok) return make_error<Reachability<Scalar>>(ErrorCode::SolverFailure, "the reachability LP did not converge (exchange method)");
    z0 = mm.z;
    z0(detail::kLpDim - 1) = Scalar(0);
  }
  R.empty = false;
  for (int e = 0; e < 2; ++e) {
    Vec obj = Vec::Zero();
    obj(0) = e == 0 ? Scalar(-1) : Scalar(1);
    detail::SipProblem<Scalar> P{&H, {}, true, Scalar(0), false};
    for (int k = 0; k < kMaxShape; ++k) P.scale[k] = scale[k];
    const auto s = detail::solve_sip(P, obj, z0, x_lo, x_hi, bounds);
    if (!s.ok)
      return make_error<Reachability<Scalar>>(ErrorCode::SolverFailure,
                                              "the reachability LP did not converge (exchange method)");
    ReachEnd<Scalar>& end = e == 0 ? R.at_lo : R.at_hi;
    end.theta0 = s.z(0);
    end.b4 = s.z(1) / scale[0];
    const Scalar dw = H.base.w_fin - H.base.w_in;
    for (int i = 0; i < s.n_active && i < 2; ++i) {
      ActiveConstraint<Scalar>& a = i == 0 ? end.lower : end.upper;
      a.kind = s.sign_active[i] > 0 ? Active::HUpper : Active::HLower;
      a.w = H.base.w_in + dw * s.s_active[i];
    }
    (e == 0 ? R.lo : R.hi) = s.z(0);
  }
  return make_result(R);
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
  Scalar e[kMaxShape] = {};
  int n_shape = 1;
  Scalar margin = 0;
};

template <class Scalar>
Result<ShapeChoice<Scalar>> max_margin_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                             const Vector3<Scalar>& theta_fin, int degree,
                                             const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded()) {
  static_assert(kHasDoublePrecision<Scalar>, "u(w) of degree > 4 (the exchange LP) needs Scalar = double; the quartic "
                                             "(reachable_attitudes, max_margin_b4) serves float");
  using std::fabs;
  using Vec = Eigen::Matrix<Scalar, detail::kLpDim, 1>;
  if (degree < 4 || degree > 3 + kMaxShape)
    return make_error<ShapeChoice<Scalar>>(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  ShapeChoice<Scalar> sc;
  sc.n_shape = degree - 3;
  const auto quartic = max_margin_b4(params, theta_in, theta_fin, bounds);
  if (degree == 4 || (!quartic && quartic.code() != ErrorCode::Unreachable)) {
    if (!quartic) return {{}, quartic.status};
    sc.e[0] = quartic.value.b4;
    sc.margin = quartic.value.margin;
    return make_result(sc);
  }
  const auto Hr = affine_h_n(params, theta_in, theta_fin(1), theta_fin(2), degree - 3);
  if (!Hr) return {{}, Hr.status};
  Scalar scale[kMaxShape];
  detail::shape_scales(Hr.value, scale);
  auto exact_peak = [&](const Scalar* e) {
    PlanPoly<Scalar> h = detail::h_at(Hr.value.base, theta_fin(0));
    for (int k = 0; k < sc.n_shape; ++k) h = detail::poly_axpy(e[k], Hr.value.hc[k], h);
    const Range<Scalar> rr = range_on(h, Scalar(0), Scalar(1));
    return fabs(rr.min) > fabs(rr.max) ? fabs(rr.min) : fabs(rr.max);  // NaN if non-finite
  };
  Scalar best_peak = std::numeric_limits<Scalar>::infinity();
  if (quartic) {  // candidate 1: the quartic optimum, embedded
    sc.e[0] = quartic.value.b4;
    best_peak = exact_peak(sc.e);
  }
  bool proven_infeasible = false, any_lp = false;
  const PlanPoly<Scalar> h_goal = detail::h_at(Hr.value.base, theta_fin(0));
  const Scalar h_end = fabs(h_goal(Scalar(0))) > fabs(h_goal(Scalar(1))) ? fabs(h_goal(Scalar(0))) : fabs(h_goal(Scalar(1)));
  for (int variant = 0; variant < 2; ++variant) {  // candidates 2 and 3
    detail::SipProblem<Scalar> P{&Hr.value, {}, false, theta_fin(0), true};
    for (int k = 0; k < kMaxShape; ++k) P.scale[k] = scale[k];
    P.plain = variant == 0;
    P.t_floor = P.plain ? h_end : Scalar(0.05);
    Vec z0 = Vec::Zero();  // start: the zero shape, with a t large enough to be strictly feasible
    z0(detail::kLpDim - 1) = detail::strict_start_t(P, z0);
    if (!(z0(detail::kLpDim - 1) > Scalar(0))) continue;
    Vec obj = Vec::Zero();
    obj(detail::kLpDim - 1) = Scalar(-1);
    const auto s = detail::solve_sip(P, obj, z0, Scalar(0), Scalar(0), bounds);
    if (!s.relaxed) continue;
    any_lp = true;
    // The LP over finitely many points bounds the optimum from below: t >= L there proves infeasibility.
    if (!(s.z(detail::kLpDim - 1) < Scalar(kHLimit))) {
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
  return make_result(sc);
}

/// plan() with the free coefficients chosen by maximum margin (b4 = None in Python), for u(w) of
/// degree 4 (the paper's b_4) or higher (degree - 3 free coefficients).
template <class Scalar>
Result<Plan<Scalar>> plan_max_margin(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                     const Vector3<Scalar>& theta_fin, Scalar T, int degree = 4,
                                     const B4Bounds<Scalar>& bounds = B4Bounds<Scalar>::unbounded()) {
  // Input checks first, so that the caller sees the same errors as plan().
  const Scalar zero[kMaxShape] = {};
  if (degree < 4 || degree > 3 + kMaxShape)
    return make_error<Plan<Scalar>>(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  const auto pre = plan_with_shape(params, theta_in, theta_fin, T, zero, degree - 3);
  if (!pre && pre.code() != ErrorCode::HOutOfRange) return pre;
  if (degree == 4) {  // exact, any Scalar
    const auto mc = max_margin_b4(params, theta_in, theta_fin, bounds);
    if (!mc) return forward_error<Plan<Scalar>>(mc.status);
    return plan_with_shape(params, theta_in, theta_fin, T, &mc.value.b4, 1);
  }
  if constexpr (kHasDoublePrecision<Scalar>) {
    const auto sc = max_margin_shape(params, theta_in, theta_fin, degree, bounds);
    if (!sc) return forward_error<Plan<Scalar>>(sc.status);
    return plan_with_shape(params, theta_in, theta_fin, T, sc.value.e, sc.value.n_shape);
  } else {
    return make_error<Plan<Scalar>>(ErrorCode::DegreeInvalid,
                                    "u(w) of degree > 4 needs Scalar = double (the exchange LP's tolerances)");
  }
}

}  // namespace ffplan
