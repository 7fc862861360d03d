// ffplan: exact reachability for the CM-mount planner (Sections III.B and IV).
// For fixed end joint angles, h(w) of Eq. 31 is affine in the unknowns theta_0_fin and b_4:
//   h(s) = h0(s) + hx(s) theta_0_fin + hb(s) b_4,   s = (w - w_in) / (w_fin - w_in) in [0, 1],
// so the feasible set {(theta_0_fin, b_4) : |h(s)| < 1 for all s} is convex (an intersection of slabs).
// For one theta_0_fin the feasible b_4 form an interval whose ends are extremes of rational
// functions (a - h0 - hx x) / hb, found exactly from polynomial roots; the reachable theta_0_fin form
// an interval, found by a safeguarded root search on the concave width of that b_4 interval. No grid scan.
#pragma once

#include "ffplan/work.hpp"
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

/// Stable short name of an active constraint ("none", "h=+1", ...).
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

/// The constraint that is active at one end of a feasible interval, and where on the path.
template <class Scalar>
struct ActiveConstraint {
  Active kind = Active::None;  ///< which constraint (None: none found)
  Scalar w = 0;  ///< where on the path (w = theta_1, rad) an h constraint is active
};

/// h(s) = h0 + hx * (theta_0_fin - x_ref) + hb * b_4 for fixed theta_in, theta_1_fin, theta_2_fin.
/// The reference x_ref = theta_0_in keeps h0 and hx (x - x_ref) of the size of h itself, whatever the
/// size of theta_0 and of alpha_0 / alpha_3.
template <class Scalar>
struct AffineH {
  PlanPoly<Scalar> h0 /**< h at theta_0_fin = x_ref, b_4 = 0 */, hx /**< dh / dtheta_0_fin, 1/rad */,
      hb;  ///< dh / db_4
  Scalar x_ref = 0;  ///< theta_0_in, rad
  Scalar w_in = 0 /**< w = theta_1 at the start, rad */, w_fin = 0;  ///< w = theta_1 at the goal, rad
  CmCoefficients<Scalar> alpha{};  ///< transform coefficients (Eq. 22)
  Scalar u_in = 0;                 ///< u at the start (Eq. 25a)
  Scalar u_fin0 = 0;  ///< u_fin with theta_0_fin = 0 (u_fin = alpha0 theta_0_fin + u_fin0, Eq. 25a)
  Scalar du_ref = 0;  ///< u_fin - u_in with theta_0_fin = x_ref, from angle differences (Eq. 25a)
};

/// An interval (lo, hi) of feasible values; `empty` when there is none. The feasible set is open:
/// lo and hi are its limits, reached to rounding.
template <class Scalar>
struct Interval {
  bool empty = true;  ///< there is no feasible value
  Scalar lo = 0 /**< lower limit */, hi = 0;  ///< upper limit
  ActiveConstraint<Scalar> at_lo{} /**< the constraint active at lo */, at_hi{};  ///< the constraint active at hi
  /// x lies in the open interval (lo, hi).
  bool contains(Scalar x) const { return !empty && x > lo && x < hi; }
};

/// Bounds on b_4 (use +-infinity for unbounded).
template <class Scalar>
struct B4Bounds {
  Scalar lo = -std::numeric_limits<Scalar>::infinity();  ///< lower bound on b_4
  Scalar hi = std::numeric_limits<Scalar>::infinity();   ///< upper bound on b_4
  /// -100 <= b_4 <= 100, Section IV's scan range.
  static B4Bounds paper() { return B4Bounds{Scalar(-100), Scalar(100)}; }
  /// No bounds.
  static B4Bounds unbounded() { return B4Bounds{}; }
};

/// One end of the reachable attitude interval: the attitude, a b_4 that (just) reaches it, and
/// the two constraints that meet there (the lower and the upper bound of the b_4 interval).
template <class Scalar>
struct ReachEnd {
  Scalar theta0 = 0;  ///< the attitude theta_0_fin, rad
  Scalar b4 = 0;      ///< a b_4 that reaches it
  ActiveConstraint<Scalar> lower{} /**< the lower bound of the b_4 interval */,
      upper{};  ///< the upper bound of the b_4 interval
};

/// The reachable final attitudes of one maneuver.
template <class Scalar>
struct Reachability {
  bool empty = true;  ///< no theta_0_fin is reachable
  Scalar lo = 0 /**< lower end of the reachable theta_0_fin, rad */,
      hi = 0;  ///< upper end: reachable theta_0_fin in the open interval (lo, hi), rad
  ReachEnd<Scalar> at_lo{} /**< the end at lo */, at_hi{};  ///< the end at hi
  /// The physical limit of any single monotone segment in w (single_segment_bound): theta_0_fin in
  /// (bound_lo, bound_hi), width 4 alpha_3 |w_fin - w_in| / alpha_0, whatever the degree of u(w).
  Scalar bound_lo = 0, bound_hi = 0;  ///< upper end of that bound, rad
};

namespace detail {

/// h(s) for theta_0_fin = x and b_4 = 0.
template <class Scalar>
PlanPoly<Scalar> h_at(const AffineH<Scalar>& A, Scalar x) {
  return poly_axpy(x - A.x_ref, A.hx, A.h0);
}

/// |h(w_mid)| < 1 for theta_0_fin = x (at s = 1/2 the b_4 term vanishes): b_slice's first test, in closed form.
template <class Scalar>
bool mid_ok(const AffineH<Scalar>& A, Scalar x, Scalar* n_mid = nullptr) {
  const Scalar n = h_at(A, x)(Scalar(0.5));
  if (n_mid) *n_mid = n;
  return std::fabs(n) < Scalar(kHLimit);
}

/// The b_4 interval for one theta_0_fin = x, with its limiting constraints. `L > U` means empty.
template <class Scalar>
struct BSlice {
  Scalar L = 0, U = 0;  ///< the b_4 window (L > U: empty)
  ActiveConstraint<Scalar> aL, aU;
  bool mid_ok = false;  ///< |h(w_mid)| < 1 (at s = 1/2, hb = 0 and b_4 has no influence)
  /// dL / dx and dU / dx: the slope of the active bound (an affine function of x, as every bound (a - N(s)) / C(s)
  /// is), so a subgradient of the convex L and a supergradient of the concave U; 0 where a b_4 bound is active.
  Scalar dL = 0, dU = 0;
};

template <class Scalar>
BSlice<Scalar> b_slice(const AffineH<Scalar>& A, Scalar x, const B4Bounds<Scalar>& bounds) {
  using std::fabs;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  BSlice<Scalar> r{-inf, inf, {}, {}, true, Scalar(0), Scalar(0)};
  const PlanPoly<Scalar> N = h_at(A, x);
  const PlanPoly<Scalar>& C = A.hb;
  const Scalar dw = A.w_fin - A.w_in;
  auto w_of = [&](Scalar s) { return A.w_in + dw * s; };
  const Scalar lim = Scalar(kHLimit);
  Scalar n_mid;
  if (!mid_ok(A, x, &n_mid)) {
    r.mid_ok = false;
    r.L = inf;
    r.U = -inf;
    r.aL = r.aU = ActiveConstraint<Scalar>{n_mid > 0 ? Active::HUpper : Active::HLower, w_of(Scalar(0.5))};
    return r;
  }
  const PlanPoly<Scalar> dN = N.derivative(), dC = C.derivative();
  const PlanPoly<Scalar> dNC = poly_mul(dN, C), NdC = poly_mul(N, dC);
  const PlanPoly<Scalar> R0 = poly_axpy(Scalar(-1), NdC, dNC);  // N'C - N C'
  Scalar sL = -1, sU = -1;  // s of the active h bounds (-1: none)
  // f_a(s) = (a - N) / C has f_a' = 0 where R_a = N' C + (a - N) C' = 0.
  for (int piece = 0; piece < 2; ++piece) {
    const Scalar s0 = piece == 0 ? Scalar(0) : Scalar(0.5), s1 = piece == 0 ? Scalar(0.5) : Scalar(1);
    const bool c_pos = C(s0 + (s1 - s0) / Scalar(2)) > Scalar(0);
    for (int ai = 0; ai < 2; ++ai) {
      const Scalar a = ai == 0 ? -lim : lim;
      // C > 0: b > f_{-1} (h = -1 limits from below), b < f_{+1}; C < 0: the roles swap.
      const bool is_lower = (a < Scalar(0)) == c_pos;
      const PlanPoly<Scalar> R = poly_axpy(a, dC, R0);  // N'C - N C' + a C'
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
          if (f > r.L) { r.L = f; r.aL = act; sL = s; }
        } else {
          if (f < r.U) { r.U = f; r.aU = act; sU = s; }
        }
      }
    }
  }
  if (bounds.lo >= r.L) { r.L = bounds.lo; r.aL = ActiveConstraint<Scalar>{Active::B4Min, Scalar(0)}; sL = -1; }
  if (bounds.hi <= r.U) { r.U = bounds.hi; r.aU = ActiveConstraint<Scalar>{Active::B4Max, Scalar(0)}; sU = -1; }
  if (sL >= Scalar(0)) r.dL = -A.hx(sL) / C(sL);  // d/dx of (a - h0 - hx (x - x_ref)) / hb at s = sL
  if (sU >= Scalar(0)) r.dU = -A.hx(sU) / C(sU);
  return r;
}

template <class Scalar>
Scalar slice_width(const AffineH<Scalar>& A, Scalar x, const B4Bounds<Scalar>& bounds) {
  const BSlice<Scalar> b = b_slice(A, x, bounds);
  if (!b.mid_ok) return -std::numeric_limits<Scalar>::infinity();
  return b.U - b.L;
}

// Golden-section maximisation of a concave (or unimodal) function on [a, b], to rounding (relative) or
// to 1e-18 of the starting width (absolute, for a maximum at 0), which 0.618^iters reaches for iters >= 87.
// Hitting the cap `iters` first (only with NaN ends or values) sets *capped.
template <class Scalar, class F>
Scalar golden_max(F f, Scalar a, Scalar b, int iters = 100, bool* capped = nullptr) {
  const Scalar g = Scalar(0.6180339887498948482L);
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Scalar abs_tol = (b - a) * Scalar(1e-18);
  Scalar x1 = b - g * (b - a), x2 = a + g * (b - a);
  Scalar f1 = f(x1), f2 = f(x2);
  int i = 0;
  for (; i < iters; ++i) {
    FFPLAN_WORK_HOOK();
    if (!(b - a > eps * (std::fabs(a) + std::fabs(b)) && b - a > abs_tol)) break;
    if (f1 < f2) {
      a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); f2 = f(x2);
    } else {
      b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); f1 = f(x1);
    }
  }
  if (i == iters && capped) *capped = true;
  return f1 > f2 ? x1 : x2;
}

// Bisection for the boundary of {pred true} between a (true) and b (false), to adjacent doubles or to
// 2^-110 of the starting width (absolute, for a boundary at 0), which 200 halvings always reach for
// finite ends; hitting the cap first (NaN ends) sets *capped.
template <class Scalar, class Pred>
Scalar bisect_boundary(Pred inside, Scalar a, Scalar b, bool* capped = nullptr) {
  using std::fabs;
  const Scalar abs_tol = fabs(b - a) * Scalar(7.7037197775489434e-34);  // 2^-110
  int i = 0;
  for (; i < 200; ++i) {
    FFPLAN_WORK_HOOK();
    const Scalar m = a + (b - a) / Scalar(2);
    if (m == a || m == b || !(fabs(b - a) > abs_tol)) break;
    if (inside(m)) a = m; else b = m;
  }
  if (i == 200 && capped) *capped = true;
  return a;
}

// The boundary of {f > 0} between a (f(a) = fa > 0, supergradient ga) and b (f(b) <= 0 or -inf), for f concave
// where finite (the b_4 window width); f(x, g) also sets a supergradient g at x. By concavity every tangent meets 0
// at or beyond the boundary (Newton from either end gives an outside point, quadratically close once near it), and
// the chord from a to b meets 0 inside: the steps alternate between the nearer tangent root and the chord, so both
// ends close in. Bisection where neither step falls inside the bracket or two steps in a row do not halve it.
// Ends when the bracket is 2 eps |x| wide (2 to 4 ulps, where rounding decides the sign of f anyway) or 2^-110 of
// the starting width; at most 200 evaluations (*capped beyond, only with NaN ends or values). Returns the last
// point with f > 0.
template <class Scalar, class F>
Scalar boundary_root(F f, Scalar a, Scalar fa, Scalar ga, Scalar b, bool* capped = nullptr) {
  using std::fabs;
  using std::isfinite;
  const Scalar abs_tol = fabs(b - a) * Scalar(7.7037197775489434e-34);  // 2^-110
  Scalar gb = 0;
  Scalar fb = f(b, gb);
  Scalar w_ref = fabs(b - a);
  int stalled = 0;  // steps since the bracket last halved
  bool newton = true;  // the next step is a tangent (else the chord)
  const Scalar eps2 = Scalar(2) * std::numeric_limits<Scalar>::epsilon();
  auto strictly_in = [&](Scalar m) { return a < b ? (m > a && m < b) : (m < a && m > b); };
  int i = 0;
  for (; i < 200; ++i) {
    FFPLAN_WORK_HOOK();
    const Scalar mid = a + (b - a) / Scalar(2);
    if (mid == a || mid == b || !(fabs(b - a) > abs_tol) || fabs(b - a) <= eps2 * fabs(mid)) break;
    Scalar m = mid;
    if (stalled < 2) {
      // tangent roots from a and from b: both at or beyond the boundary; the one nearer a is the better bound
      bool has_t = false;
      Scalar t = mid;
      if (ga != Scalar(0)) {
        const Scalar n = a - fa / ga;
        if (strictly_in(n)) { t = n; has_t = true; }
      }
      if (isfinite(fb) && gb != Scalar(0)) {
        const Scalar n = b - fb / gb;
        if (strictly_in(n) && (!has_t || fabs(n - a) < fabs(t - a))) { t = n; has_t = true; }
      }
      bool has_c = false;
      Scalar c = mid;
      if (isfinite(fb) && fb < fa) {
        c = a + fa / (fa - fb) * (b - a);
        has_c = strictly_in(c);
      }
      if (has_t && (newton || !has_c)) m = t;
      else if (has_c) m = c;
    }
    newton = !newton;
    Scalar gm = 0;
    const Scalar fm = f(m, gm);
    if (fm > Scalar(0)) {
      a = m;
      fa = fm;
      ga = gm;
    } else {
      b = m;
      fb = fm;
      gb = gm;
    }
    if (fabs(b - a) <= w_ref / Scalar(2)) {
      w_ref = fabs(b - a);
      stalled = 0;
    } else {
      ++stalled;
    }
  }
  if (i == 200 && capped) *capped = true;
  return a;
}

/// The b4 in [lo, hi] of the least peak |h| = max_s |h0(s) + hb(s) b4| (convex in b4): golden section,
/// then the middle of the flat top (a whole sub-interval attains the minimum when an end value of h sets it).
template <class Scalar>
Scalar least_peak_b4(const PlanPoly<Scalar>& h0, const PlanPoly<Scalar>& hb, Scalar lo, Scalar hi,
                     bool* capped = nullptr) {
  using std::fabs;
  auto peak = [&](Scalar b) {
    const Range<Scalar> r = range_on(poly_axpy(b, hb, h0), Scalar(0), Scalar(1));
    return fabs(r.min) > fabs(r.max) ? fabs(r.min) : fabs(r.max);
  };
  const Scalar bs = golden_max([&](Scalar b) { return -peak(b); }, lo, hi, 100, capped);
  const Scalar best = peak(bs);
  const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
  auto flat = [&](Scalar b) { return peak(b) <= best + tol; };
  const Scalar b1 = bisect_boundary(flat, bs, lo, capped), b2 = bisect_boundary(flat, bs, hi, capped);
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
  // The width of the b_4 window is concave in x: find one x inside (the middle of [xa, xb] usually is; else
  // golden-section search for the widest, stopping at the first positive width), then each end by a
  // safeguarded Newton / false-position search on the width.
  // The width, keeping the b_4 window of the last positive one: the searches below end on their last positive
  // point, so the window at an end found by them is not computed again.
  Scalar last_x = std::numeric_limits<Scalar>::quiet_NaN();
  detail::BSlice<Scalar> last{};
  auto width_slope = [&](Scalar x, Scalar& g) {
    const detail::BSlice<Scalar> b = detail::b_slice(A, x, bounds);
    g = b.dU - b.dL;  // a supergradient of the concave width
    if (!b.mid_ok) return -std::numeric_limits<Scalar>::infinity();
    if (b.U - b.L > Scalar(0)) { last_x = x; last = b; }
    return b.U - b.L;
  };
  auto width = [&](Scalar x) {
    Scalar g;
    return width_slope(x, g);
  };
  bool capped = false;
  Scalar xs = xa + (xb - xa) / Scalar(2);
  Scalar gs = 0;  // the width's slope at xs
  Scalar ws = width_slope(xs, gs);
  if (!(ws > Scalar(0))) {
    // golden_max's steps, ending at the first positive width (the rest of the search could not change the answer)
    Scalar a = xa, b = xb;
    const Scalar g = Scalar(0.6180339887498948482L);
    Scalar x1 = b - g * (b - a), x2 = a + g * (b - a);
    Scalar g1 = 0, g2 = 0;
    Scalar f1 = width_slope(x1, g1), f2 = width_slope(x2, g2);
    const Scalar eps = std::numeric_limits<Scalar>::epsilon(), abs_tol = (b - a) * Scalar(1e-18);
    int it = 0;
    for (; it < 100 && !(f1 > Scalar(0)) && !(f2 > Scalar(0)); ++it) {
      FFPLAN_WORK_HOOK();
      if (!(b - a > eps * (fabs(a) + fabs(b)) && b - a > abs_tol)) break;
      if (f1 < f2) {
        a = x1; x1 = x2; f1 = f2; g1 = g2; x2 = a + g * (b - a); f2 = width_slope(x2, g2);
      } else {
        b = x2; x2 = x1; f2 = f1; g2 = g1; x1 = b - g * (b - a); f1 = width_slope(x1, g1);
      }
    }
    if (f1 > Scalar(0) || f2 > Scalar(0)) {
      xs = f1 > f2 ? x1 : x2;
      ws = f1 > f2 ? f1 : f2;
      gs = f1 > f2 ? g1 : g2;
    } else if (it == 100) {
      return make_error<Reachability<Scalar>>(ErrorCode::WorkLimit,
                                              "reachable_attitudes: the search for a reachable attitude did not end in "
                                              "100 golden-section steps");
    } else {
      return make_result(R);
    }
  }
  R.empty = false;
  // An end set by the search range itself (h(w_mid) = +-1, the single-segment bound or the angle limit, known
  // in closed form) is recognised by a positive width a few ulps inside it. Within those ulps only the closed-form
  // test mid_ok can still change (a positive width there is positive up to e, by concavity), so they are bisected
  // with mid_ok alone: no b_slice per step. The point found is the one a bisection of {width > 0} finds wherever
  // the two tests agree, and within the ulps in any case (16 eps max(1, |e|)). Otherwise the end is the width's
  // root: the safeguarded tangent / chord search of boundary_root from xs.
  auto end_of = [&](Scalar e) {
    const Scalar e_in = e + (xs > e ? Scalar(1) : Scalar(-1)) * Scalar(16) * std::numeric_limits<Scalar>::epsilon() *
                                (fabs(e) > Scalar(1) ? fabs(e) : Scalar(1));
    if ((xs > e ? e_in < xs : e_in > xs) && width(e_in) > Scalar(0))
      return detail::bisect_boundary([&](Scalar x) { return detail::mid_ok(A, x); }, e_in, e, &capped);
    return detail::boundary_root(width_slope, xs, ws, gs, e, &capped);
  };
  // The last positive-width window of each end's search (reused below when the end is that point).
  Scalar end_x[2];
  detail::BSlice<Scalar> end_b[2];
  R.lo = end_of(xa);
  end_x[0] = last_x;
  end_b[0] = last;
  R.hi = end_of(xb);
  end_x[1] = last_x;
  end_b[1] = last;
  if (capped)
    return make_error<Reachability<Scalar>>(ErrorCode::WorkLimit,
                                            "reachable_attitudes: an end of the interval did not converge in 200 steps");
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
      const detail::BSlice<Scalar> b = end.theta0 == end_x[e] ? end_b[e] : detail::b_slice(A, end.theta0, bounds);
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


}  // namespace ffplan

