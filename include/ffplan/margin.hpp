// ffplan: shapes of u(w) by maximum margin min_w (1 - |h(w)|) (CM mount): the quartic's b_4 exactly
// (max_margin_b4, any Scalar), all free coefficients of a higher degree by the exchange LP (max_margin_shape,
// double), and plan_max_margin, the planner with the shape so chosen.
#pragma once

#include <cmath>
#include <limits>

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
  Interval<Scalar> feasible{};  ///< the feasible b_4 interval it was chosen from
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
};

/// The shape of largest margin for a goal with u(w) of the given degree (4..11), b_4 within bounds (ShapeChoice).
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
