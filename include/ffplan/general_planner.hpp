// ffplan: planning for an arm mounted anywhere on the spacecraft (r_0 >= 0), with the derived transform of
// ffplan/general_transform.hpp (u = sum_k e_k theta_k, v = |Z|^2, w = arg Z; docs/general_mount.md).
//
// 1. Analytic route (plan_general): the polynomial scheme of Eqs. 17, 28-30 carried over: w = f(t) the quintic
//    rest-to-rest law, u = g(w) the Hermite + bump polynomial of planner.hpp (detail::g_in_s), v = -g'(w) (Eq. 17c).
//    Exact: v(w) strictly inside (rho_min^2, rho_max^2) on the whole path (range_on). Checked numerically: the
//    joint path, by Newton continuation on a fixed grid of kGeneralKnots knots in s (no fold crossed: the sign of
//    det d(u, X, Y)/dtheta is kept; and the continuation must end at theta_fin, not at another solution).
// Reachability of this route is in general_reachability.hpp, the numeric planner in numeric_planner.hpp,
// the plan type in general_plan.hpp; evaluation of either kind of GeneralPlan is here.
// Header-only, Eigen only, fixed-size storage, no heap, no exceptions.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "ffplan/general_plan.hpp"
#include "ffplan/numeric_planner.hpp"

namespace ffplan {

namespace detail {

// Stage 1 of the analytic plan: every check up to and including the exact v-domain test; fills the polynomials.
// On HOutOfRange the plan's polynomials and v_range are filled (diagnostics, reachability).
template <class Scalar>
Status general_setup(GeneralPlan<Scalar>& pl, const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                     const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e, int n_e, int w_turns) {
  using std::fabs;
  using std::isfinite;
  using std::sqrt;
  const auto cr = general_coefficients(params);
  if (!cr) return cr.status;
  const Status sc = general_common_checks(params, theta_in, theta_fin, T);
  if (!sc) return sc;
  if (n_e < 1 || n_e > kMaxShape)
    return Status::error(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11 (1..8 free coefficients)");
  for (int i = 0; i < n_e; ++i)
    if (!isfinite(e[i])) return Status::error(ErrorCode::ShapeNotFinite, "b4 (free shape coefficient) must be finite");
  if (w_turns < -1000 || w_turns > 1000)
    return Status::error(ErrorCode::AngleOutOfRange, "w_turns must be within +-1000");
  pl.method = PlanMethod::Analytic;
  pl.params = params;
  pl.c = cr.value;
  pl.has_transform = true;
  pl.k = inertia_constants(params);
  pl.theta_in = theta_in;
  pl.theta_fin = theta_fin;
  pl.T = T;
  pl.n_shape = n_e;
  pl.w_turns = w_turns;
  for (int i = 0; i < kMaxShape; ++i) pl.shape[i] = i < n_e ? e[i] : Scalar(0);
  const GeneralCoefficients<Scalar>& c = pl.c;
  const Scalar ztol = chart_boundary_tolerance<Scalar>() * c.rho_max;
  if (!(sqrt(general_z(c, theta_in).squaredNorm()) > ztol) || !(sqrt(general_z(c, theta_fin).squaredNorm()) > ztol))
    return Status::error(ErrorCode::ChartBoundary,
                         "|Z| ~ 0 at the start or the goal: w = arg Z is undefined there (chart boundary)");
  const Scalar stol = general_singular_tolerance<Scalar>();
  if (!(fold_distance_or_bound(c, theta_in, stol) > stol) || !(fold_distance_or_bound(c, theta_fin, stol) > stol))
    return Status::error(ErrorCode::SingularEndpoint,
                         "the start or the goal lies on a fold of the transform (det d(u,v,w)/dtheta = 0): the "
                         "sheet is undefined there");
  const Scalar det_in = general_cartesian_jacobian(c, theta_in).determinant();
  const Scalar det_fin = general_cartesian_jacobian(c, theta_fin).determinant();
  pl.det_sign = det_in > Scalar(0) ? 1 : -1;
  if ((det_fin > Scalar(0)) != (det_in > Scalar(0)))
    return Status::error(ErrorCode::DifferentBranches,
                         "start and goal lie on different sheets of the transform (det d(u,v,w)/dtheta has opposite "
                         "signs): every joint path between them crosses a fold");
  const Vector3<Scalar> a = general_forward(c, theta_in);
  // w_fin: the representative of arg Z(theta_fin) closest to w_in, plus w_turns full turns.
  const Vector3<Scalar> b = general_forward(c, theta_fin, a(2));
  pl.u_in = a(0);
  pl.v_in = a(1);
  pl.w_in = a(2);
  pl.u_fin = b(0);
  pl.v_fin = b(1);
  pl.w_fin = b(2) + Scalar(2) * pi<Scalar>() * Scalar(w_turns);
  const Scalar dw = pl.w_fin - pl.w_in;
  if (!(fabs(dw) >= Scalar(kMinJointTravel)))
    return Status::error(ErrorCode::JointDoesNotMove,
                         "arg Z of the start and the goal differ by less than 1e-9 rad (and w_turns = 0): w = arg Z "
                         "must move for the polynomial planner");
  // Eqs. 28, 30 (Hermite + bump), built relative to u_in with u_fin - u_in from angle differences.
  const Vector3<Scalar> dth = theta_fin - theta_in;
  pl.g_s = g_in_s(c.e0 * dth(0) + c.e1 * dth(1) + c.e2 * dth(2), -pl.v_in * dw, -pl.v_fin * dw, dw, e, n_e);
  pl.g_s.c[0] += pl.u_in;
  pl.v_s = pl.g_s.derivative();                                      // Eq. 17c: v = -dg/dw = -(dg/ds) / dw
  for (int i = 0; i < pl.v_s.n; ++i) pl.v_s.c[i] *= Scalar(-1) / dw;
  pl.v_mid = (c.v_max() + c.v_min()) / Scalar(2);
  pl.v_half = (c.v_max() - c.v_min()) / Scalar(2);
  pl.h_s = pl.v_s;
  for (int i = 0; i < pl.h_s.n; ++i) pl.h_s.c[i] /= pl.v_half;
  pl.h_s.c[0] -= pl.v_mid / pl.v_half;
  Range<Scalar> r = range_on(pl.v_s, Scalar(0), Scalar(1));  // exact: end points and roots of v'
  r.arg_min = pl.w_in + dw * r.arg_min;
  r.arg_max = pl.w_in + dw * r.arg_max;
  pl.v_range = r;
  if (!(r.min > c.v_min()) || !(r.max < c.v_max()))
    return Status::error(ErrorCode::HOutOfRange,
                         "v(w) = -du/dw leaves the open annulus (rho_min^2, rho_max^2) on the path: no configuration "
                         "has |Z|^2 = v there; see the b4 interval and the reachable attitudes of this goal");
  return Status::success();
}

// A proof that the near-fold re-check of knot interval k (general_continue) cannot fail and cannot lower a running
// minimum fd_floor of the fold distance: true when there is a continuous solution branch theta(s) of
// F(theta) = y(s) on [s_k, s_k + h] (h = 1 / (kGeneralKnots - 1); F = (u / su, X / sz, Y / sz), the scaled map whose
// Jacobian J is scaled_cartesian_jacobian; y the plan's scaled target) from the knot theta_k to the knot theta_k+1,
// on which det J keeps its sign and general_fold_distance stays above fd_floor. docs/general_mount.md, Sec. 8.1:
//  - J is Lipschitz, |J(a) - J(b)|_2 <= Lg |a - b|_2 with Lg = max g_j / sz (column j of its X, Y rows is
//    (g_j / sz)(-sin a_j, cos a_j); row u is constant). The second and third derivatives of F act row-wise on single
//    angles: |F2[a, b]| <= sqrt(2) sum_j (g_j / sz) |a_j b_j|, |F3[d, d, d]| <= sqrt(2) sum_j (g_j / sz) |d_j|^3.
//  - Quadratic predictor P(s) = theta_k + tau t + tau^2 t2 (tau = s - s_k), J_k t = y', J_k t2 = (y'' - F2[t, t]) / 2
//    at s_k: its residual |F(P(s)) - y(s)| <= eps is third order in h (the knot's Newton residual, the solves'
//    residuals, the F2 cross terms, the F3 remainder and |y3| h^3 / 6 with |y3| from Taylor bounds of u(s), v(s)).
//  - T(theta) = theta - J_k^-1 (F(theta) - y(s)) maps the ball B(P(s), r) into itself as a contraction when
//    kappa = Lg (h |t| + h^2 |t2| + r) / sigma < 1 and eps / sigma <= (1 - kappa) r (sigma <= sigma_min(J_k)): a
//    unique solution there, continuous in s; on the ball sigma_min(J) >= sigma (1 - kappa) > 0 (no fold, det sign
//    kept) and sigma_max(J) <= sigma_max(J_k) + sigma kappa, which bounds the fold distance from below. theta_k+1 lies
//    in the ball at s_k + h (checked), so it is that solution (F is injective on the ball).
// Rounding: eps is taken 1 % larger, the singular-value bounds carry relative margins of 1e-6, and the fold-distance
// bound must exceed fd_floor by a relative 1e-6 plus 1e-9 (far above the errors of inverse_condition_or_bound), so where
// this holds the re-check's answer (pass) and its effect on the minimum (none) are known.
template <class Scalar>
bool recheck_cannot_fail(const GeneralPlan<Scalar>& pl, int k, Scalar fd_floor) {
  using std::cos;
  using std::fabs;
  using std::sin;
  using std::sqrt;
  const GeneralCoefficients<Scalar>& c = pl.c;
  const Scalar su = fabs(c.e0) + fabs(c.e1) + fabs(c.e2), sz = c.rho_max;
  Scalar gmax = c.g0 > c.g1 ? c.g0 : c.g1;
  if (c.g2 > gmax) gmax = c.g2;
  const Scalar Lg = gmax / sz, h = Scalar(1) / Scalar(kGeneralKnots - 1), sk = Scalar(k) * h;
  const Scalar dw = pl.w_fin - pl.w_in, adw = fabs(dw);
  // u and v on [s_k, s_k + h] as polynomials in y in [0, 1]: coefficient i is p^(i)(s_k) h^i / i!; then
  // |p^(j)| <= sum_{i >= j} i! / (i - j)! |c_i| / h^j on the interval.
  const auto q = pl.g_s.compose_affine(sk, h), r = pl.v_s.compose_affine(sk, h);
  Scalar g3 = 0, v_dev = 0, v1 = 0, v2 = 0, v3 = 0;  // bounds times h^j
  for (int i = 3; i < q.n; ++i) g3 += Scalar(i * (i - 1) * (i - 2)) * fabs(q.c[i]);
  for (int i = 1; i < r.n; ++i) {
    v_dev += fabs(r.c[i]);
    v1 += Scalar(i) * fabs(r.c[i]);
    v2 += Scalar(i * (i - 1)) * fabs(r.c[i]);
    v3 += Scalar(i * (i - 1) * (i - 2)) * fabs(r.c[i]);
  }
  const Scalar v0 = r.c[0], vlo = v0 - v_dev;
  if (!(vlo > Scalar(0)) || q.n < 3 || r.n < 3) return false;
  const Scalar rho0 = sqrt(v0), rlo = sqrt(vlo), rhi = sqrt(v0 + v_dev);
  v1 /= h;
  v2 /= h * h;
  v3 /= h * h * h;
  // |rho'|, |rho''|, |rho'''| <= p1, p2, p3 (rho = sqrt(v)); the third derivative of Z = rho e^{iw} (w'' = 0) is
  // e^{iw} (rho''' - 3 rho' dw^2 + i (3 rho'' dw - rho dw^3)).
  const Scalar p1 = v1 / (Scalar(2) * rlo);
  const Scalar p2 = v2 / (Scalar(2) * rlo) + v1 * v1 / (Scalar(4) * rlo * rlo * rlo);
  const Scalar p3 = v3 / (Scalar(2) * rlo) + Scalar(3) * v1 * v2 / (Scalar(4) * rlo * rlo * rlo) +
                    Scalar(3) * v1 * v1 * v1 / (Scalar(8) * rlo * rlo * rlo * rlo * rlo);
  const Scalar zr = p3 + Scalar(3) * p1 * dw * dw, zi = Scalar(3) * p2 * adw + rhi * adw * adw * adw;
  const Scalar gb = g3 / (h * h * h) / su, zb = sqrt(zr * zr + zi * zi) / sz;
  const Scalar y3 = sqrt(gb * gb + zb * zb);
  // y' and y'' at s_k.
  const Scalar w = pl.w_in + dw * sk, cw = cos(w), sw = sin(w);
  const Scalar vp = r.c[1] / h, vpp = Scalar(2) * r.c[2] / (h * h);
  const Scalar rp = vp / (Scalar(2) * rho0), rpp = vpp / (Scalar(2) * rho0) - vp * vp / (Scalar(4) * rho0 * rho0 * rho0);
  const Scalar a1 = rp, b1 = rho0 * dw, a2 = rpp - rho0 * dw * dw, b2 = Scalar(2) * rp * dw;
  const Vector3<Scalar> yp(q.c[1] / h / su, (a1 * cw - b1 * sw) / sz, (a1 * sw + b1 * cw) / sz);
  const Vector3<Scalar> ypp(Scalar(2) * q.c[2] / (h * h) / su, (a2 * cw - b2 * sw) / sz, (a2 * sw + b2 * cw) / sz);
  const Trig3<Scalar> tk = trig3(pl.knots[k]);
  const Matrix3<Scalar> J = scale_cartesian_rows(c, cartesian_jacobian_of(c, tk));
  const Matrix3<Scalar> C = cofactor_columns(J);
  const Scalar det = J.col(0).dot(C.col(0));
  // sigma_min >= |det| / |C|_F (C's singular values are s1 s2, s1 s3, s2 s3), sigma_max from J^T J.
  const Scalar sig = fabs(det) / sqrt(C.squaredNorm()) * Scalar(1 - 1e-6);
  const Scalar sig1 = sqrt(sym3_max_eigenvalue(Matrix3<Scalar>(J.transpose() * J))) * Scalar(1 + 1e-6);
  if (!(sig > Scalar(0)) || !(sig1 > Scalar(0))) return false;
  auto f2 = [&](const Vector3<Scalar>& a, const Vector3<Scalar>& b) {  // F2[a, b] at theta_k
    Vector3<Scalar> o(Scalar(0), Scalar(0), Scalar(0));
    for (int j = 0; j < 3; ++j) {
      o(1) -= c.g(j) / sz * tk.c(j) * a(j) * b(j);
      o(2) -= c.g(j) / sz * tk.s(j) * a(j) * b(j);
    }
    return o;
  };
  const Eigen::PartialPivLU<Matrix3<Scalar>> lu(J);
  const Vector3<Scalar> t = lu.solve(yp);
  const Vector3<Scalar> rhs2 = (ypp - f2(t, t)) / Scalar(2);
  const Vector3<Scalar> t2 = lu.solve(rhs2);
  Scalar cross = 0, quart = 0, cube = 0;
  for (int j = 0; j < 3; ++j) {
    const Scalar gj = c.g(j) / sz, dj = h * fabs(t(j)) + h * h * fabs(t2(j));
    cross += gj * fabs(t(j) * t2(j));
    quart += gj * t2(j) * t2(j);
    cube += gj * dj * dj * dj;
  }
  const Scalar s2 = Scalar(1.4142135623730951), h3 = h * h * h;
  const Scalar e0 = Scalar(2) * Scalar(100) * default_inverse_tolerance<Scalar>();  // |r|_inf <= 100 tol, |r|_2 <= 2x
  const Scalar eps = Scalar(1.01) * (e0 + h * (J * t - yp).norm() + h * h * (J * t2 - rhs2).norm() +
                                     s2 * h3 * cross + s2 / Scalar(2) * h3 * h * quart + s2 / Scalar(6) * cube +
                                     y3 * h3 / Scalar(6)) +
                     Scalar(1e-15);
  // Radius r = x sigma / Lg: the contraction needs E = Lg eps / sigma^2 <= (1 - D - x) x, D = Lg |P - theta_k| / sigma.
  const Scalar D = Lg * (h * t.norm() + h * h * t2.norm()) / sig, E = Lg * eps / (sig * sig);
  if (!(D < Scalar(1)) || !(Scalar(4) * E < (Scalar(1) - D) * (Scalar(1) - D))) return false;
  const Scalar x0 = ((Scalar(1) - D) - sqrt((Scalar(1) - D) * (Scalar(1) - D) - Scalar(4) * E)) / Scalar(2);
  Scalar x = Scalar(2) * x0;  // the solution then lies well inside the ball (checked for theta_k+1 below)
  if (x > (Scalar(1) - D) / Scalar(2)) x = (Scalar(1) - D) / Scalar(2);
  if (!((Scalar(1) - D - x) * x >= E * Scalar(1.001))) return false;
  const Scalar rad = x * sig / Lg, kappa = D + x;
  if (!((pl.knots[k + 1] - pl.knots[k] - h * t - h * h * t2).norm() <= Scalar(0.9) * rad)) return false;
  const Scalar fd_lo = sig * (Scalar(1) - kappa) / (sig1 + sig * kappa);
  return fd_lo > fd_floor * Scalar(1 + 1e-6) + Scalar(1e-9);
}

// Stage 2: the joint path by Newton continuation on the fixed knot grid, from theta_in. nearest_first (the reachable
// set's probes): the knot intervals near a fold are re-checked in order of their knots' fold distance, smallest
// first, so that a plan grazing the fold fails after one re-check rather than after all those before it. The outcome
// and, for a passing plan, every field are the same in either order (min_fold_distance is the minimum of the exact
// values below it, whatever the order); a failing plan's min_fold_distance is then the part seen before the failure.
// probe (with nearest_first; the reachable set's probes): an interval is not re-checked where recheck_cannot_fail
// proves that its re-check would pass without lowering the minimum so far (the same outcome and min_fold_distance;
// checked bit-identical on 441 reachable sets), and the Newton steps use lu3_solve (own_lu of general_inverse_trig).
template <class Scalar>
Status general_continue(GeneralPlan<Scalar>& pl, bool nearest_first = false, bool probe = false) {
  const Scalar dw = pl.w_fin - pl.w_in;
  Vector3<Scalar> uvw[kGeneralKnots];
  for (int i = 0; i < kGeneralKnots; ++i) {
    const Scalar s = Scalar(i) / Scalar(kGeneralKnots - 1);
    uvw[i] = Vector3<Scalar>(pl.g_s(s), pl.v_s(s), pl.w_in + dw * s);
  }
  const auto tr = track_path(pl.c, uvw, kGeneralKnots, pl.theta_in, pl.knots, GeneralInverseOptions<Scalar>{}, 16,
                             Scalar(0.5), probe);
  pl.min_fold_distance = tr.value.min_fold_distance;
  pl.max_knot_jump = tr.value.max_jump;
  if (!tr) {
    if (tr.code() == ErrorCode::SingularJacobian)
      return Status::error(ErrorCode::SingularJacobian,
                           "the joint path would cross a fold of the transform (det d(u,v,w)/dtheta changes sign or "
                           "Newton meets a singular Jacobian): the (u, v, w) path has no continuous preimage on the "
                           "start's sheet");
    // With sub-stepping on a smooth path, a Newton failure means there is no solution near the previous knot: the
    // (u, v, w) path has left the image of the start's sheet, i.e. it crosses the fold image.
    return Status::error(ErrorCode::SingularJacobian,
                         "Newton continuation found no solution near the previous knot: the (u, v, w) path leaves the "
                         "image of the start's sheet (it crosses a fold of the transform)");
  }
  auto grazes = [] {
    return Status::error(ErrorCode::SingularJacobian,
                         "the (u, v, w) path grazes a fold of the transform between two knots (no solution on the "
                         "start's sheet there)");
  };
  // Between knots near a fold the (u, v, w) path can graze the fold image (no preimage on a short stretch that the
  // knots miss). Where a knot interval comes close to a fold, re-check it on kFoldRefine sub-points by continuation.
  // (fold_distance_or_bound: the exact fold distance only where it may be below the threshold.)
  const Scalar below = Scalar(kFoldRefineBelow);
  auto recheck = [&](int k) {  // knot interval (k, k + 1) on kFoldRefine sub-intervals; false: it grazes
    Vector3<Scalar> th = pl.knots[k];
    Trig3<Scalar> tr = trig3(th);  // of th, reused by the next inverse
    for (int j = 1; j < kFoldRefine; ++j) {  // (no work hook: plan_general's count as before; the inverse has one)
      const Scalar s = (Scalar(k) + Scalar(j) / Scalar(kFoldRefine)) / Scalar(kGeneralKnots - 1);
      const auto sol = general_inverse_trig(pl.c, pl.g_s(s), pl.v_s(s), pl.w_in + dw * s, th, &tr,
                                            GeneralInverseOptions<Scalar>{}, &tr, probe);
      if (!sol.ok()) return false;
      const Matrix3<Scalar> Jc = cartesian_jacobian_of(pl.c, tr);  // tr: of sol.value
      if ((Jc.determinant() > Scalar(0) ? 1 : -1) != pl.det_sign) return false;
      th = sol.value;
      const Scalar fd = inverse_condition_or_bound(scale_cartesian_rows(pl.c, Jc), pl.min_fold_distance);
      if (fd < pl.min_fold_distance) pl.min_fold_distance = fd;
    }
    return true;
  };
  int order[kGeneralKnots - 1];  // nearest_first: the intervals to re-check, sorted by their knots' fold distance
  Scalar key[kGeneralKnots - 1];
  int n_order = 0;
  Scalar fd_prev = fold_distance_or_bound(pl.c, pl.knots[0], below);
  for (int k = 0; k + 1 < kGeneralKnots; ++k) {
    const Scalar fd_next = fold_distance_or_bound(pl.c, pl.knots[k + 1], below);
    const Scalar fd_min = fd_prev < fd_next ? fd_prev : fd_next;
    if (fd_min < below) {
      if (!nearest_first) {
        if (!recheck(k)) return grazes();
      } else {  // insertion into the sorted list (at most kGeneralKnots - 1 entries)
        int i = n_order++;
        for (; i > 0 && key[i - 1] > fd_min; --i) {
          FFPLAN_WORK_HOOK();
          key[i] = key[i - 1];
          order[i] = order[i - 1];
        }
        key[i] = fd_min;
        order[i] = k;
      }
    }
    fd_prev = fd_next;
  }
  for (int i = 0; i < n_order; ++i) {
    FFPLAN_WORK_HOOK();
    if (probe && recheck_cannot_fail(pl, order[i], pl.min_fold_distance)) continue;
    if (!recheck(order[i])) return grazes();
  }
  pl.end_mismatch = (pl.knots[kGeneralKnots - 1] - pl.theta_fin).cwiseAbs().maxCoeff();
  if (!(pl.end_mismatch <= Scalar(kSheetTolerance)))
    return Status::error(ErrorCode::GoalOnOtherSheet,
                         "the continuation from theta_in ends at another configuration with the goal's (u, v, w): "
                         "the goal is not reachable with this shape on this sheet");
  pl.knots[kGeneralKnots - 1] = pl.theta_fin;  // equal to within kSheetTolerance; exact end value
  pl.valid = true;
  return Status::success();
}

}  // namespace detail

/// The polynomial planner (Eqs. 17, 28-30) for any mount point, with the derived transform. e[0..n_e) are the free
/// shape coefficients (e[0] = b4); w_fin is the representative of arg Z(theta_fin) closest to w_in = arg Z(theta_in)
/// in (-pi, pi], plus 2 pi w_turns. A failed Result carries no plan; what the planner found is written to *diag.
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_general_with_shape(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                                    const Vector3<Scalar>& theta_fin, Scalar T, const Scalar* e,
                                                    int n_e, int w_turns = 0,
                                                    GeneralDiagnostics<Scalar>* diag = nullptr) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  Result<GeneralPlan<Scalar>> out;
  out.status = detail::general_setup(out.value, params, theta_in, theta_fin, T, e, n_e, w_turns);
  if (out.status || out.code() == ErrorCode::HOutOfRange) {
    if (diag) {
      diag->has_v_range = true;
      diag->v_range = out.value.v_range;
      diag->v_min = out.value.c.v_min();
      diag->v_max = out.value.c.v_max();
    }
  }
  if (out.status) out.status = detail::general_continue(out.value);
  if (out.status) out.status = detail::check_endpoints(out.value);
  if (diag && out.value.has_transform) {
    diag->min_fold_distance = out.value.min_fold_distance;
    diag->end_mismatch = out.value.end_mismatch;
  }
  if (!out.status) out.value = GeneralPlan<Scalar>{};
  return out;
}

/// plan_general_with_shape with the quartic's single free coefficient b4 (the paper's u(w) of degree 4).
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_general(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                         const Vector3<Scalar>& theta_fin, Scalar T, Scalar b4 = Scalar(0),
                                         int w_turns = 0) {
  return plan_general_with_shape(params, theta_in, theta_fin, T, &b4, 1, w_turns);
}

/// State at time t (clamped to [0, T]). Analytic plans: w = f(t) (Eq. 17a), u = g(w), v = -g'(w) (Eq. 17c); theta
/// by Newton on (u, Re Z, Im Z) from the nearest knot; rates from the Cartesian form of the transform, which is
/// equivalent to theta_dot = J^-1 (u_dot, v_dot, w_dot) with J = d(u, v, w)/dtheta:
///   Jc theta_dot = (u_dot, X_dot, Y_dot),   Jc = d(u, X, Y)/dtheta (rows e_k, -g_k sin th_k, g_k cos th_k),
/// and, differentiating (dJc/dt theta_dot = (0, -sum g_k cos th_k th_k_dot^2, -sum g_k sin th_k th_k_dot^2)),
///   Jc theta_ddot = (u_ddot, X_ddot + sum g_k cos th_k th_k_dot^2, Y_ddot + sum g_k sin th_k th_k_dot^2),
/// with Z = rho e^{iw}, rho = sqrt(v): Z_dot = e^{iw} (rho_dot + i rho w_dot),
/// Z_ddot = e^{iw} (rho_ddot - rho w_dot^2 + i (2 rho_dot w_dot + rho w_ddot)). Torques by Eq. 1 (valid for any r0).
/// Numeric plans: q(t) analytic, theta_0 from the stored knot values plus a Gauss-Legendre sub-panel, rates from Eq. 3.
template <class Scalar>
Result<PathPoint<Scalar>> evaluate_path(const GeneralPlan<Scalar>& pl, Scalar s) {
  using std::cos;
  using std::isfinite;
  using std::sin;
  using std::sqrt;
  using Out = PathPoint<Scalar>;
  if (!pl.valid) return make_error<Out>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  if (!isfinite(s)) return make_error<Out>(ErrorCode::TimeNotFinite, "path parameter s must be finite");
  if (s < Scalar(0)) s = Scalar(0);
  if (s > Scalar(1)) s = Scalar(1);
  if (pl.method == PlanMethod::Numeric) return make_result(detail::evaluate_path_numeric(pl, s));
  const GeneralCoefficients<Scalar>& c = pl.c;
  // Derivatives with respect to s: w_s = dw, w_ss = 0 (Eq. 17a without its timing law).
  const Scalar dw = pl.w_fin - pl.w_in;
  const Scalar w = pl.w_in + dw * s, w_t = dw, w_tt = Scalar(0);
  Scalar G[4];
  pl.g_s.eval_derivatives(s, G);
  const Scalar u = G[0], v = -G[1] / dw;  // Eq. 17c
  const Scalar u_t = G[1], u_tt = G[2];
  const Scalar v_t = -G[2] / dw, v_tt = -G[3] / dw;
  int kk = static_cast<int>(s * Scalar(kGeneralKnots - 1) + Scalar(0.5));
  if (kk < 0) kk = 0;
  if (kk > kGeneralKnots - 1) kk = kGeneralKnots - 1;
  Vector3<Scalar> th;
  if (s <= Scalar(0)) {
    th = pl.theta_in;
  } else if (s >= Scalar(1)) {
    th = pl.theta_fin;
  } else {
    const auto sol = general_inverse(c, u, v, w, pl.knots[kk]);
    if (!sol) return forward_error<Out>(sol.status);
    th = sol.value;
    const Scalar det = general_cartesian_jacobian(c, th).determinant();
    if ((det > Scalar(0) ? 1 : -1) != pl.det_sign || (th - pl.knots[kk]).cwiseAbs().maxCoeff() > Scalar(0.5))
      return make_error<Out>(ErrorCode::NoConvergence,
                             "Newton from the nearest knot left the plan's sheet (plan data inconsistent)");
  }
  const Scalar rho = sqrt(v), rho_t = v_t / (Scalar(2) * rho);
  const Scalar rho_tt = (v_tt - Scalar(2) * rho_t * rho_t) / (Scalar(2) * rho);
  const Scalar cw = cos(w), sw = sin(w);
  const Scalar zr = rho_t, zi = rho * w_t;  // e^{-iw} Z_s
  const Scalar ar = rho_tt - rho * w_t * w_t, ai = Scalar(2) * rho_t * w_t + rho * w_tt;  // e^{-iw} Z_ss
  const Matrix3<Scalar> Jc = general_cartesian_jacobian(c, th);
  const Scalar stol = general_singular_tolerance<Scalar>();
  if (!(detail::inverse_condition_or_bound(detail::scale_cartesian_rows(c, Jc), stol) > stol))
    return make_error<Out>(ErrorCode::SingularJacobian, "the plan is on a fold here: rates undefined");
  const Eigen::PartialPivLU<Matrix3<Scalar>> lu(Jc);
  const Vector3<Scalar> rhs1(u_t, cw * zr - sw * zi, sw * zr + cw * zi);
  const Vector3<Scalar> thd = lu.solve(rhs1);
  Scalar cx = 0, cy = 0;
  for (int j = 0; j < 3; ++j) {
    cx += c.g(j) * cos(th(j)) * thd(j) * thd(j);
    cy += c.g(j) * sin(th(j)) * thd(j) * thd(j);
  }
  const Vector3<Scalar> rhs2(u_tt, cw * ar - sw * ai + cx, sw * ar + cw * ai + cy);
  const Vector3<Scalar> thdd = lu.solve(rhs2);
  PathPoint<Scalar> p;
  p.s = s;
  p.u = u;
  p.v = v;
  p.w = w;
  p.h = (v - pl.v_mid) / pl.v_half;
  p.theta = th;
  p.theta_s = thd;
  p.theta_ss = thdd;
  return make_result(p);
}

/// State at time t (clamped to [0, T]) of a GeneralPlan: its path through its timing law (quintic for the
/// analytic route, Eq. 17a; linear for the numeric route, whose joint path already starts and ends at rest).
template <class Scalar>
Result<PlanState<Scalar>> evaluate_general(const GeneralPlan<Scalar>& pl, Scalar t) {
  using std::isfinite;
  if (!pl.valid) return make_error<PlanState<Scalar>>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  const TimingPoint<Scalar> tp = pl.timing().at(t);
  const auto p = evaluate_path(pl, tp.s);
  if (!p) return forward_error<PlanState<Scalar>>(p.status);
  return make_result(state_from(pl.k, p.value, tp, t));
}

/// Peak magnitudes over a general plan, from n uniform samples (same struct as the CM planner's peaks()),
/// n_samples in [2, kMaxPeakSamples] (OptionInvalid otherwise).
template <class Scalar>
Result<PlanPeaks<Scalar>> peaks_general(const GeneralPlan<Scalar>& pl, int n_samples = 2001) {
  using std::fabs;
  PlanPeaks<Scalar> pk;
  if (n_samples < 2 || n_samples > kMaxPeakSamples)
    return make_error<PlanPeaks<Scalar>>(ErrorCode::OptionInvalid, "n_samples must be in [2, 1000000]");
  for (int i = 0; i < n_samples; ++i) {
    FFPLAN_WORK_HOOK();
    const auto st = evaluate_general(pl, pl.T * Scalar(i) / Scalar(n_samples - 1));
    if (!st) return {{}, st.status};
    pk.q_dot = pk.q_dot.cwiseMax(st.value.q_dot.cwiseAbs());
    pk.tau = pk.tau.cwiseMax(st.value.tau.cwiseAbs());
    if (fabs(st.value.theta_dot(0)) > pk.theta0_dot) pk.theta0_dot = fabs(st.value.theta_dot(0));
  }
  return make_result(pk);
}

/// evaluate() for a GeneralPlan (either method), so that generic code (verify_attitude, simulate)
/// serves every mount point.
template <class Scalar>
Result<PlanState<Scalar>> evaluate(const GeneralPlan<Scalar>& pl, Scalar t) {
  return evaluate_general(pl, t);
}

}  // namespace ffplan

#include "ffplan/general_reachability.hpp"
