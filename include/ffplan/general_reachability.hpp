// ffplan: reachability of the analytic general-mount planner (r_0 >= 0): the v-domain condition decided exactly
// with the CM machinery (h = (v - v_mid) / v_half, |h| < 1: detail::b_slice), then the fold / sheet conditions
// checked on the resulting plans; the b4 interval of a goal, the reachable attitudes, and b4 by maximum margin.
#pragma once

#include "ffplan/work.hpp"
#include <algorithm>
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

// The error plan_general gives for this b4 (T = 1: the path does not depend on T); *fold_distance (if given): the
// plan's min_fold_distance (as plan_general's where the plan passes; only that one is used). probe: general_continue's
// probe mode (the reachable set; b4_interval_general keeps plan_general's arithmetic under every compiler flag).
template <class Scalar>
ErrorCode general_try(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                      const Vector3<Scalar>& theta_fin, Scalar b4, Scalar* fold_distance = nullptr,
                      bool probe = true) {
  // plan_general_with_shape's stages, with the near-fold re-check nearest the fold first, skipping the intervals
  // where it provably passes without lowering the fold distance (the same outcome and, for a passing plan, the same
  // min_fold_distance; a failure near a fold is found sooner).
  GeneralPlan<Scalar> pl;
  Status st = general_setup(pl, params, theta_in, theta_fin, Scalar(1), &b4, 1, 0);
  if (st) st = general_continue(pl, true, probe);
  if (st) st = check_endpoints(pl);
  if (fold_distance) *fold_distance = pl.has_transform ? pl.min_fold_distance : Scalar(1);
  return st.code;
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
    const bool ok = detail::general_try(params, theta_in, theta_fin, b_at(i), static_cast<Scalar*>(nullptr), false) ==
                    ErrorCode::Ok;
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
      const ErrorCode e = detail::general_try(params, theta_in, theta_fin, m, static_cast<Scalar*>(nullptr), false);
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

/// Bisection of the ends of reachable_attitudes_general stops once they are bracketed to this width, rad: each
/// end lies within it of a theta_0_fin whose probe fails.
constexpr double kReachEndTolerance = 1e-10;
/// Most refinement steps per end of reachable_attitudes_general (bisection takes 30 from the grid step to
/// kReachEndTolerance, predicted fold ends fewer; a restart, when another b4 fraction passes where the first one
/// failed, takes another round). Beyond it the end is kept with a wider bracket.
constexpr int kReachRefineSteps = 240;

namespace detail {

// Feasibility of one theta_0_fin. level 0: v-domain only (exact per slice); level 1: also fold / sheet, passing if a
// plan with the b4 at 1/2, 1/4, 3/4, 1/8 or 7/8 of the slice (kReachFractions) passes. `first` (an index into
// kReachFractions) is tried first; the answer does not depend on it, only the b4 reported. With only_first, a
// failure of that one fraction returns at once with partial = true (the others not tried: undecided); given that
// partial probe of the same x and first as first_failed, the probe completes it without planning `first` again.
// With best, every fraction is planned and the passing one with the largest min_fold_distance reported.
template <class Scalar>
struct ReachProbe {
  bool ok = false;
  bool partial = false;  ///< failed only the fraction tried first (level 1, only_first): not decided
  int frac = -1;         ///< the passing fraction (index into kReachFractions), -1 if none / level 0
  Scalar b4 = 0;
  Scalar dw = 0;
  Scalar fd = 1;  ///< min_fold_distance of the passing plan (level 1)
  GeneralLimitAt<Scalar> why{};  ///< a failure's limit (level 1: the plan at the slice's midpoint)
  ErrorCode mid = ErrorCode::Ok;  ///< partial: the midpoint plan's error if that was the fraction tried
};

constexpr double kReachFractions[5] = {0.5, 0.25, 0.75, 0.125, 0.875};

template <class Scalar>
ReachProbe<Scalar> reach_probe(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in, Scalar th1f,
                               Scalar th2f, Scalar x, const B4Bounds<Scalar>& bounds, int level, int first = 0,
                               bool only_first = false, const ReachProbe<Scalar>* first_failed = nullptr,
                               bool best = false) {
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
  if (first < 0 || first > 4) first = 0;
  ErrorCode mid = ErrorCode::Ok;
  if (first_failed && !first_failed->partial) first_failed = nullptr;
  if (first_failed) mid = first_failed->mid;
  for (int n = first_failed ? 1 : 0; n < 5; ++n) {
    FFPLAN_WORK_HOOK();
    const int i = n == 0 ? first : (n - 1 < first ? n - 1 : n);  // first, then the others in order
    const Scalar b4 = b.L + (b.U - b.L) * Scalar(kReachFractions[i]);
    Scalar fd = 1;
    const ErrorCode e = general_try(params, theta_in, tf, b4, &fd);
    if (e == ErrorCode::Ok) {
      if (!p.ok || fd > p.fd) {
        p.b4 = b4;
        p.frac = i;
        p.fd = fd;
      }
      p.ok = true;
      if (!best) return p;
      continue;
    }
    if (i == 0) mid = e;
    if (only_first) {
      p.partial = true;
      p.mid = mid;
      p.why.kind = limit_of<Scalar>(e);
      return p;
    }
  }
  if (!p.ok) p.why.kind = limit_of<Scalar>(mid);
  return p;
}

}  // namespace detail

/// Reachable final attitudes of the analytic route (the quartic u(w), b4 within bounds, w_turns = 0). theta_0_fin
/// enters Z(theta_fin), hence v_fin, w_fin and dw, non-affinely, so the feasible set need not be an interval (unlike
/// the CM case): the range |u_fin - u_in| < pi rho_max^2 (|dw| <= pi) is scanned on n_grid points, the v-domain
/// condition is decided exactly at each point (b_slice), and the fold / sheet conditions are checked by planning (a
/// few b4 of the v-slice, at the grid points inside the v-domain set); every component's ends are refined by
/// bisection to kReachEndTolerance and labelled with the limit met just outside. In the bisection of a checked end
/// each step plans only the b4 fraction that passed last; the point found outside is then checked with all
/// fractions (and the bisection goes on past it if one passes), so the end brackets a change of the full probe.
/// Components narrower than the grid step can be missed; `ok` is an inner approximation (b4 sampled).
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
  using Probe = detail::ReachProbe<Scalar>;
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
  const Scalar tol = Scalar(kReachEndTolerance);
  for (int level = 0; level < 2; ++level) {
    int& nI = level == 0 ? R.n_v : R.n;
    GeneralReachInterval<Scalar>* I = level == 0 ? R.v : R.ok;
    auto probe = [&](Scalar x, int first, bool only_first, const Probe* first_failed = nullptr, bool best = false) {
      return detail::reach_probe(params, theta_in, theta1_fin, theta2_fin, x, bounds, level, first, only_first,
                                 first_failed, best);
    };
    auto xg = [&](int i) { return R.scan_lo + (R.scan_hi - R.scan_lo) * Scalar(i) / Scalar(n_grid - 1); };
    // in passes, out fails the full probe. Each step plans only pin's fraction. Where its plans approach a fold,
    // min_fold_distance^2 is close to affine in theta_0_fin (fd ~ sqrt of the distance to the touching point), so
    // its zero, extrapolated through the last two passing plans of that fraction, is tried (inside it by 4 times its
    // estimated error, then tol / 4 beyond it); otherwise, or when that has not halved the bracket within 6 steps,
    // bisection. A failure of that fraction near a fold (fd < kFoldRefineBelow), or once the bracket is down to tol,
    // is completed with the other fractions; if one passes there, the search goes on with it towards the nearest
    // point known to fail the full probe. Every step keeps a passing `in` and a failing `out`.
    auto refine = [&](Scalar in, Probe pin, Scalar out, Probe pout, GeneralLimitAt<Scalar>& lim) {
      Scalar out_all = out;  // the nearest point known to fail the full probe
      Probe p_all = pout;
      auto first = [&] { return pin.frac >= 0 ? pin.frac : 0; };
      bool have_a = false;  // a second passing point (x_a, q_a = fd^2) of pin's fraction, before `in`
      Scalar x_a = 0, q_a = 0;
      Scalar w_ref = fabs(out - in), back = tol;
      int slow = 0;  // steps since the bracket last halved; predictions stop at kSlow (bisection halves it)
      constexpr int kSlow = 6;
      bool overshot = false;  // the last step was a prediction that failed
      bool have_e = false;    // a previous prediction xe_p, made at distance d_p from its `in`
      Scalar xe_p = 0, d_p = 1;
      // Another fraction passes at `out` (pf, the full probe there): the component goes on towards out_all, with the
      // passing fraction of largest fold distance (the one likely to reach furthest), and a first prediction from
      // the slope of fd^2 found for the last one.
      auto go_on = [&](const Probe& pf) {
        const Scalar dir = out_all > out ? Scalar(1) : Scalar(-1);
        have_a = have_a && pin.fd * pin.fd < q_a;
        const Scalar k = have_a ? fabs((pin.fd * pin.fd - q_a) / (in - x_a)) : Scalar(0);
        in = out;
        pin = pf;
        out = out_all;
        pout = p_all;
        if (have_a) {  // (x_a, q_a) on the line of slope -k (towards out) through (in, fd^2)
          x_a = in - dir * fabs(out - in);
          q_a = pin.fd * pin.fd + k * fabs(out - in);
        }
        overshot = false;
        have_e = false;
        w_ref = fabs(out - in);
        slow = 0;
      };
      for (int it = 0; it < kReachRefineSteps; ++it) {
        FFPLAN_WORK_HOOK();
        Scalar m = in + (out - in) / Scalar(2);
        if (!(fabs(out - in) > tol) || m == in || m == out) {
          if (!pout.partial) break;
          const Probe pf = probe(out, first(), false, &pout, true);
          if (!pf.ok) {
            pout = pf;
            break;
          }
          go_on(pf);
          continue;
        }
        bool predicted = false;
        if (level == 1 && have_a && slow < kSlow) {
          const Scalar q_b = pin.fd * pin.fd;
          const Scalar slope = (q_b - q_a) / (in - x_a);
          const Scalar dir = out > in ? Scalar(1) : Scalar(-1);
          if (slope * dir < Scalar(0) && q_b < q_a) {
            const Scalar xe = in - q_b / slope, d = fabs(xe - in);
            Scalar c;
            if ((out - xe) * dir > tol / Scalar(2)) {
              // The prediction's error, from how far it moved since the last one (an error ~ d^2): aim inside by 4
              // times that (half-way when unknown), 4 times further after an aim that failed; just beyond xe
              // (tol / 4) once that is below tol / 4.
              Scalar margin = have_e ? Scalar(4) * fabs(xe - xe_p) * (d / d_p) * (d / d_p) : d / Scalar(4);
              if (overshot) margin = Scalar(4) * std::max({back, margin, tol / Scalar(8)});
              c = margin > tol / Scalar(4) ? xe - dir * margin : xe + dir * tol / Scalar(4);
              back = margin;
              if (!overshot) {
                have_e = true;
                xe_p = xe;
                d_p = d;
              }
            } else if (fabs(out - in) <= Scalar(64) * tol) {
              // The detection comes before fd reaches 0: the end is just inside `out`. Aim tol / 2 inside it, 4 times
              // further after an aim that failed.
              back = overshot ? Scalar(4) * std::max(back, tol / Scalar(8)) : tol / Scalar(2);
              c = out - dir * back;
            } else {
              c = m;  // xe beyond `out` with a wide bracket: the model is off, bisect
            }
            if (c != m && (c - in) * dir > Scalar(0) && (out - c) * dir > Scalar(0) && d > Scalar(0)) {
              m = c;
              predicted = true;
            }
          }
        }
        const Probe pm = probe(m, first(), true);
        overshot = predicted && !pm.ok;
        if (pm.ok) {
          if (pm.frac == pin.frac) {
            have_a = true;
            x_a = in;
            q_a = pin.fd * pin.fd;
          }
          in = m;
          pin = pm;
        } else {
          out = m;
          pout = pm;
          if (pm.partial && pin.fd < Scalar(kFoldRefineBelow)) {
            // Near a fold end: decide the full probe here at once, so that the end of a fraction that another one
            // outlasts is not refined further.
            const Probe pf = probe(m, first(), false, &pm, true);
            if (pf.ok) {
              go_on(pf);
              continue;
            }
            pout = pf;
          }
          if (!pout.partial) {
            out_all = m;
            p_all = pout;
          }
        }
        if (fabs(out - in) <= w_ref / Scalar(2)) {
          w_ref = fabs(out - in);
          slow = 0;
        } else {
          ++slow;
        }
      }
      if (pout.partial) {  // steps exhausted with `out` undecided: decide it (the bracket may then be wider than tol)
        const Probe pf = probe(out, first(), false, &pout);
        if (pf.ok) {
          in = out;
          pin = pf;
          pout = p_all;
        } else {
          pout = pf;
        }
      }
      lim = pout.why;
      if (fabs(pout.dw - pin.dw) > pi<Scalar>()) lim.kind = GeneralLimit::WBranch;
      return in;
    };
    bool prev_ok = false, prev_probed = false, start_out_probed = false;
    Probe prev{}, start_in{}, start_out{};
    int start = -1;
    for (int i = 0; i <= n_grid; ++i) {
      FFPLAN_WORK_HOOK();
      bool ok = false, probed = false;
      Probe cur{};
      if (i < n_grid) {
        // Level 1 only where level 0 holds (cheap prefilter).
        bool inside_v = level == 1 ? false : true;
        if (level == 1)
          for (int j = 0; j < R.n_v; ++j)
            if (xg(i) > R.v[j].lo && xg(i) < R.v[j].hi) inside_v = true;
        if (inside_v) {
          cur = probe(xg(i), prev_ok ? prev.frac : 0, false);
          probed = true;
          ok = cur.ok;
        }
      }
      if (ok && !prev_ok) {
        start = i;
        start_in = cur;
        start_out = prev;
        start_out_probed = prev_probed;
      }
      if (!ok && prev_ok) {
        if (nI == kMaxReachIntervals) {
          R.truncated = true;
        } else {
          GeneralReachInterval<Scalar>& J = I[nI++];
          J.lo = start > 0 ? refine(xg(start), start_in, xg(start - 1),
                                    start_out_probed ? start_out : probe(xg(start - 1), 0, false), J.at_lo)
                           : xg(0);
          J.hi = i < n_grid ? refine(xg(i - 1), prev, xg(i), probed ? cur : probe(xg(i), 0, false), J.at_hi)
                            : xg(n_grid - 1);
          J.b4_mid = probe((J.lo + J.hi) / Scalar(2), 0, false).b4;
        }
      }
      prev = cur;
      prev_probed = probed;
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
