// ffplan: reachability for u(w) of degree n = 3 + n_shape (n_shape free coefficients, e_0 = b_4), CM mount.
// The set of (theta_0_fin, e) with |h| <= 1 stays convex; its extremes in theta_0_fin are semi-infinite linear
// programs, solved by an exchange method: an LP over a finite set of path points (lp.hpp), then the exact range of
// h on the whole path (range_on) adds the worst point, until no point violates. Double only.
#pragma once

#include "ffplan/work.hpp"
#include <cmath>
#include <limits>

#include "ffplan/lp.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/reachability.hpp"

namespace ffplan {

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
  PlanPoly<Scalar> hc[kMaxShape];  ///< hc[k] = dh / de_k; the first n_shape are used
  int n_shape = 1;                 ///< number of shape coefficients e_k
};

/// AffineHN for fixed theta_in, theta_1_fin, theta_2_fin and n_shape (1..kMaxShape) shape coefficients.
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
constexpr int kLpRows = 280;  // 64 points x 4 rows (|h| band and the q2 band) + 20 box rows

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
  /// An extra band band_lo <= h(s) <= band_hi on the whole path (a box on q2 = sign arccos(h) + 2 pi turns,
  /// margin.hpp); +-inf: none. z0 must satisfy it strictly.
  Scalar band_lo = -std::numeric_limits<Scalar>::infinity();
  Scalar band_hi = std::numeric_limits<Scalar>::infinity();  ///< upper end of that band
  bool has_band() const { return band_lo > -Scalar(kHLimit) || band_hi < Scalar(kHLimit); }
  /// Rows per path point in the LP: +-h against the limit, then (with the band) h <= band_hi, -h <= -band_lo.
  int rows_per_point() const { return has_band() ? 4 : 2; }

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
  /// Worst violation of the band (h - band_hi, band_lo - h) over the path, and where; -inf without a band.
  Scalar band_violation(const Eigen::Matrix<Scalar, kLpDim, 1>& z, Scalar& s_hi, Scalar& v_hi, Scalar& s_lo,
                        Scalar& v_lo) const {
    v_hi = v_lo = -std::numeric_limits<Scalar>::infinity();
    s_hi = s_lo = Scalar(0);
    if (!has_band()) return v_hi;
    const Range<Scalar> r = range_on(h_of(z), Scalar(0), Scalar(1));
    if (band_hi < Scalar(kHLimit)) { v_hi = r.max - band_hi; s_hi = r.arg_max; }
    if (band_lo > -Scalar(kHLimit)) { v_lo = band_lo - r.min; s_lo = r.arg_min; }
    return v_hi > v_lo ? v_hi : v_lo;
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
    FFPLAN_WORK_HOOK();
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
      if (P.has_band()) {         // the q2 band (margin.hpp); rows with an infinite end are slack
        Vec bp = g, bm = -g;
        bp(kLpDim - 1) = bm(kLpDim - 1) = Scalar(0);
        lp.add_row(bp, P.band_hi < Scalar(kHLimit) ? P.band_hi - hv : big);   //  h(s) <= band_hi
        lp.add_row(bm, P.band_lo > -Scalar(kHLimit) ? hv - P.band_lo : big);  // -h(s) <= -band_lo
      }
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
    Scalar sp, vp, sm, vm, sbh, vbh, sbl, vbl;
    const Scalar viol = P.violation(z, sp, vp, sm, vm);
    const Scalar bviol = P.band_violation(z, sbh, vbh, sbl, vbl);
    const int rpp = P.rows_per_point();
    if (viol <= Scalar(1e-12) && !(bviol > Scalar(1e-12))) {
      out.ok = true;
      for (int i = 0; i < np && out.n_active < 4; ++i)
        for (int sg = 0; sg < 2; ++sg)
          if (lam(rpp * i + sg) > Scalar(0) && out.n_active < 4) {
            out.s_active[out.n_active] = pts[i];
            out.sign_active[out.n_active++] = sg == 0 ? 1 : -1;
          }
      return out;
    }
    // Keep the points whose rows are active, then add the worst points of the exact check.
    if (np >= 60) {
      int keep = 0;
      for (int i = 0; i < np; ++i) {
        bool active = false;
        for (int k = 0; k < rpp; ++k) active = active || lam(rpp * i + k) > Scalar(0);
        if (active) pts[keep++] = pts[i];
      }
      np = keep;
    }
    if (vp > Scalar(1e-12) && np < 64) pts[np++] = sp;
    if (vm > Scalar(1e-12) && np < 64) pts[np++] = sm;
    if (vbh > Scalar(1e-12) && np < 64) pts[np++] = sbh;
    if (vbl > Scalar(1e-12) && np < 64) pts[np++] = sbl;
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


}  // namespace ffplan
