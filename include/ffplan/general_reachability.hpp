// ffplan: reachability of the analytic general-mount planner (r_0 >= 0): the v-domain condition decided exactly
// with the CM machinery (h = (v - v_mid) / v_half, |h| < 1: detail::b_slice), then the fold / sheet conditions
// checked on the resulting plans; the b4 interval of a goal, the reachable attitudes, and b4 by maximum margin.
#pragma once

#include "ffplan/work.hpp"
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "ffplan/general_planner.hpp"
#include "ffplan/reachability.hpp"

namespace ffplan {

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

/// Stable short name of a general-mount limit ("none", "fold", ...).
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

/// What fails just outside one end of a b4 or theta_0_fin interval, and where on the path.
template <class Scalar>
struct GeneralLimitAt {
  GeneralLimit kind = GeneralLimit::None;  ///< the failing condition (None: no limit found)
  Scalar w = 0;  ///< where on the path a v constraint is active (w = arg Z, rad)
};

/// The b4 of a goal: `v_domain` is the exact open interval of b4 keeping v(w) in the annulus (necessary); (lo, hi)
/// is the contiguous sub-interval, around the best sample, whose plans also pass the fold and sheet checks.
template <class Scalar>
struct GeneralB4Interval {
  bool v_empty = true;  ///< v_domain is empty: no b4 keeps v in the annulus
  Scalar v_lo = 0 /**< lower end of v_domain */, v_hi = 0;  ///< upper end of v_domain
  GeneralLimitAt<Scalar> v_at_lo{} /**< what fails just below v_lo */, v_at_hi{};  ///< what fails just above v_hi
  bool empty = true;  ///< (lo, hi) is empty: no sampled b4 passed the fold / sheet checks
  Scalar lo = 0 /**< lower end of the checked sub-interval */, hi = 0;  ///< upper end of the checked sub-interval
  GeneralLimitAt<Scalar> at_lo{} /**< what fails just below lo */, at_hi{};  ///< what fails just above hi
  int samples_ok = 0 /**< sampled b4 of v_domain that passed the fold / sheet checks */,
      samples = 0;  ///< b4 sampled in v_domain
  /// b lies in the open interval (lo, hi).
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

/// Feasible b4 for one goal. The v-domain condition (v(w) in the open annulus on the whole path) is decided exactly as
/// in the CM case (h = (v - v_mid)/v_half, detail::b_slice: extremes of rational functions from polynomial roots). The
/// fold / sheet conditions are not convex in b4: they are checked by planning at n_samples b4 spread over the
/// v-domain interval; the contiguous run of passing samples around the best one is refined by bisection at both ends,
/// and the limit found there is reported (Fold, OtherSheet, or the v / b4 bounds when the run reaches them).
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
      FFPLAN_WORK_HOOK();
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

/// One open interval (lo, hi) of reachable theta_0_fin.
template <class Scalar>
struct GeneralReachInterval {
  Scalar lo = 0 /**< lower end of the open interval of theta_0_fin, rad */, hi = 0;  ///< upper end, rad
  GeneralLimitAt<Scalar> at_lo{} /**< what fails just below lo */, at_hi{};  ///< what fails just above hi
  Scalar b4_mid = 0;                           ///< a b4 that passes at the interval's midpoint
};

/// Reachable theta_0_fin of the analytic route for fixed start and final joint angles.
template <class Scalar>
struct GeneralReachability {
  int n_v = 0;  ///< intervals where some b4 (within bounds) keeps v in the annulus (necessary condition)
  GeneralReachInterval<Scalar> v[kMaxReachIntervals];   ///< the first n_v of them: the v-domain intervals
  int n = 0;    ///< intervals that also pass the fold / sheet checks (for a b4 found by sampling the v-slice)
  GeneralReachInterval<Scalar> ok[kMaxReachIntervals];  ///< the first n of them: the checked intervals
  bool truncated = false;       ///< more than kMaxReachIntervals components were found
  Scalar scan_lo = 0 /**< lower end of the theta_0_fin range scanned, rad */,
      scan_hi = 0;  ///< upper end of the theta_0_fin range scanned, rad (all |w_fin - w_in| <= pi fit in it)
  int n_grid = 0;  ///< grid points of the scan
  /// No interval passed the fold / sheet checks (n == 0).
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

/// Reachable final attitudes of the analytic route (the quartic u(w), b4 within bounds, w_turns = 0). theta_0_fin
/// enters Z(theta_fin), hence v_fin, w_fin and dw, non-affinely, so the feasible set need not be an interval (unlike
/// the CM case): the range |u_fin - u_in| < pi rho_max^2 (|dw| <= pi) is scanned on n_grid points, the v-domain
/// condition is decided exactly at each point (b_slice), and the fold / sheet conditions are checked by planning (a
/// few b4 of the v-slice); every component's ends are refined by bisection and labelled with the limit met just
/// outside. Components narrower than the grid step can be missed; `ok` is an inner approximation (b4 sampled).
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
        FFPLAN_WORK_HOOK();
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

}  // namespace ffplan
