// ffplan: the numeric planner for any mount point (r_0 >= 0): q(t) = quintic + shape terms, theta_0(T) by
// Gauss-Legendre quadrature of Eq. 3, minimum-norm Gauss-Newton for theta_0(T) = theta_0_fin. Plans any goal it
// can reach; the front door (plan_request.hpp) falls back to it when the analytic planner refuses.
// Header-only, Eigen only, fixed-size storage, no heap, no exceptions.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "ffplan/general_plan.hpp"

namespace ffplan {

namespace detail {

// (a1, a2) = ((D1 + D2) / D, D2 / D) of Eq. 3 (theta0_dot = -(a1 q1_dot + a2 q2_dot)) and da(r, i) = d a_r / d q_i.
template <class Scalar>
void eq3_coefficients(const InertiaConstants<Scalar>& k, const Vector2<Scalar>& q, Vector2<Scalar>& a,
                      Matrix2<Scalar>& da) {
  using std::cos;
  using std::sin;
  const Scalar c1 = cos(q(0)), c12 = cos(q(0) + q(1)), c2 = cos(q(1));
  const Scalar s1 = sin(q(0)), s12 = sin(q(0) + q(1)), s2 = sin(q(1));
  const Scalar d01 = k.k01 * c1, d02 = k.k02 * c12, d12 = k.k12 * c2;
  const Scalar S = k.d11 + k.d22 + d01 + d02 + Scalar(2) * d12;  // D1 + D2 (Appendix A)
  const Scalar D2 = k.d22 + d02 + d12;
  const Scalar D = k.d00 + k.d11 + k.d22 + Scalar(2) * (d01 + d02 + d12);
  const Scalar dd01[2] = {-k.k01 * s1, Scalar(0)};
  const Scalar dd02[2] = {-k.k02 * s12, -k.k02 * s12};
  const Scalar dd12[2] = {Scalar(0), -k.k12 * s2};
  a << S / D, D2 / D;
  for (int i = 0; i < 2; ++i) {
    const Scalar dS = dd01[i] + dd02[i] + Scalar(2) * dd12[i];
    const Scalar dD2 = dd02[i] + dd12[i];
    const Scalar dD = Scalar(2) * (dd01[i] + dd02[i] + dd12[i]);
    da(0, i) = (dS * D - S * dD) / (D * D);
    da(1, i) = (dD2 * D - D2 * dD) / (D * D);
  }
}

// Basis of the numeric planner's shape terms: B_j(s) = 64 s^3 (1 - s)^3 P_j(2 s - 1) (shifted Legendre P_j); a
// unit coefficient moves q by up to 1 rad at mid-maneuver; B_j, B_j', B_j'' vanish at s = 0 and s = 1.
template <class Scalar>
PlanPoly<Scalar> numeric_basis(int j) {
  PlanPoly<Scalar> b;  // 64 (s^3 - 3 s^4 + 3 s^5 - s^6)
  b.n = 7;
  b.c[3] = Scalar(64);
  b.c[4] = Scalar(-192);
  b.c[5] = Scalar(192);
  b.c[6] = Scalar(-64);
  PlanPoly<Scalar> P;
  if (j == 0) { P.n = 1; P.c[0] = Scalar(1); }
  if (j == 1) { P.n = 2; P.c[0] = Scalar(-1); P.c[1] = Scalar(2); }
  if (j == 2) { P.n = 3; P.c[0] = Scalar(1); P.c[1] = Scalar(-6); P.c[2] = Scalar(6); }
  if (j == 3) { P.n = 4; P.c[0] = Scalar(-1); P.c[1] = Scalar(12); P.c[2] = Scalar(-30); P.c[3] = Scalar(20); }
  return poly_mul(b, P);
}

// 5-point Gauss-Legendre nodes and weights on [-1, 1].
template <class Scalar>
struct Gauss5 {
  static Scalar x(int i) {
    const Scalar a = Scalar(0.538469310105683091036314420700L), b = Scalar(0.906179845938663992797626878299L);
    const Scalar xs[5] = {-b, -a, Scalar(0), a, b};
    return xs[i];
  }
  static Scalar w(int i) {
    const Scalar w0 = Scalar(0.568888888888888888888888888889L), w1 = Scalar(0.478628670499366468041291514836L),
                 w2 = Scalar(0.236926885056189087514264040720L);
    const Scalar ws[5] = {w2, w1, w0, w1, w2};
    return ws[i];
  }
};

// Joint path of a numeric plan in s = t / T: q, q' = dq/ds, q'' and the basis values B_j, B_j' (for gradients).
template <class Scalar>
struct NumericPath {
  Vector2<Scalar> q_in, dq;
  int m = 0;
  Scalar coef[2][kNumericMaxShape] = {};
  PlanPoly<Scalar> B[kNumericMaxShape];

  void eval(Scalar s, Vector2<Scalar>& q, Vector2<Scalar>& q1, Vector2<Scalar>& q2, Scalar* Bv = nullptr,
            Scalar* Bd = nullptr) const {
    Scalar sg[4];
    QuinticTiming<Scalar>::eval(s, sg);
    q = q_in + dq * sg[0];
    q1 = dq * sg[1];
    q2 = dq * sg[2];
    for (int j = 0; j < m; ++j) {
      Scalar b[3];
      B[j].eval_derivatives(s, b);
      if (Bv) Bv[j] = b[0];
      if (Bd) Bd[j] = b[1];
      for (int i = 0; i < 2; ++i) {
        q(i) += coef[i][j] * b[0];
        q1(i) += coef[i][j] * b[1];
        q2(i) += coef[i][j] * b[2];
      }
    }
  }
};

// theta_0(1) - theta_0(0) = int_0^1 phi(s) ds, phi = -(a1 q1' + a2 q2') (Eq. 3 in s; independent of T), by composite
// 5-point Gauss-Legendre on the kGeneralKnots - 1 knot intervals; optional gradient w.r.t. coef (2 m entries, joint
// major) and the running integral at the knots.
template <class Scalar>
Scalar numeric_theta0_increment(const InertiaConstants<Scalar>& k, const NumericPath<Scalar>& P, Scalar* grad,
                                Scalar* at_knots) {
  const int panels = kGeneralKnots - 1;
  const Scalar h = Scalar(1) / Scalar(panels);
  Scalar total = 0;
  if (grad)
    for (int i = 0; i < 2 * P.m; ++i) grad[i] = Scalar(0);
  if (at_knots) at_knots[0] = Scalar(0);
  for (int p = 0; p < panels; ++p) {
    FFPLAN_WORK_HOOK();
    const Scalar s0 = h * Scalar(p);
    Scalar panel = 0;
    for (int g = 0; g < 5; ++g) {
      const Scalar s = s0 + h * (Gauss5<Scalar>::x(g) + Scalar(1)) / Scalar(2);
      const Scalar wg = h * Gauss5<Scalar>::w(g) / Scalar(2);
      Vector2<Scalar> q, q1, q2;
      Scalar Bv[kNumericMaxShape], Bd[kNumericMaxShape];
      P.eval(s, q, q1, q2, Bv, Bd);
      Vector2<Scalar> a;
      Matrix2<Scalar> da;
      eq3_coefficients(k, q, a, da);
      panel += wg * (-a.dot(q1));
      if (grad) {
        const Vector2<Scalar> dphi_dq = -(da.transpose() * q1);  // d phi / d q_i = -sum_r da_r/dq_i q_r'
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < P.m; ++j) grad[i * P.m + j] += wg * (dphi_dq(i) * Bv[j] - a(i) * Bd[j]);
      }
    }
    total += panel;
    if (at_knots) at_knots[p + 1] = total;
  }
  return total;
}

}  // namespace detail

/// Largest NumericOptions::max_iterations accepted (ToleranceInvalid above).
constexpr int kMaxNumericIterations = 1000;

/// Options of the numeric fallback planner.
template <class Scalar>
struct NumericOptions {
  int n_shape = 3;            ///< shape terms per joint (1..4): Legendre degrees 0..n_shape-1
  int max_iterations = 50;    ///< iterations of the shooting solve before giving up, 1..kMaxNumericIterations
  Scalar tolerance = Scalar(1e-12);  ///< on |theta_0(T) - theta_0_fin|, rad
  Scalar max_step = Scalar(2);       ///< largest change of any c_ij per iteration, rad
};

/// Numeric fallback: q_i(t) = q_i_in + (q_i_fin - q_i_in) sigma(t/T) + sum_j c_ij B_j(t/T) (sigma the quintic
/// rest-to-rest law, B_j = 64 s^3 (1-s)^3 P_j(2s - 1)), theta_0(T) = theta_0_in + int Eq. 3 dt by composite
/// Gauss-Legendre quadrature (255 panels x 5 points; the integrand does not depend on theta_0), and the c of
/// minimum norm with theta_0(T) = theta_0_fin by Gauss-Newton: c <- J^T (J J^T)^-1 (J c - r), backtracking on
/// |r|. Any r_0 >= 0. theta_fin(0) is matched as an absolute angle (not mod 2 pi). NoConvergence when the goal
/// is not met.
template <class Scalar>
Result<GeneralPlan<Scalar>> plan_numeric(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                                         const Vector3<Scalar>& theta_fin, Scalar T,
                                         const NumericOptions<Scalar>& opt = NumericOptions<Scalar>{},
                                         GeneralDiagnostics<Scalar>* diag = nullptr) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  using std::fabs;
  using std::isfinite;
  using R = Result<GeneralPlan<Scalar>>;
  const Status sc = detail::general_common_checks(params, theta_in, theta_fin, T);
  if (!sc) return R{{}, sc};
  if (opt.n_shape < 1 || opt.n_shape > kNumericMaxShape)
    return make_error<GeneralPlan<Scalar>>(ErrorCode::OptionInvalid, "NumericOptions::n_shape must be 1..4");
  if (opt.max_iterations < 1 || opt.max_iterations > kMaxNumericIterations || !(opt.tolerance > Scalar(0)) ||
      !isfinite(opt.tolerance) || !(opt.max_step > Scalar(0)) || !isfinite(opt.max_step))
    return make_error<GeneralPlan<Scalar>>(ErrorCode::ToleranceInvalid,
                                           "NumericOptions: max_iterations must be in [1, 1000], tolerance and "
                                           "max_step finite and > 0");
  R out;
  GeneralPlan<Scalar>& pl = out.value;
  pl.method = PlanMethod::Numeric;
  pl.params = params;
  pl.k = inertia_constants(params);
  const auto cr = general_coefficients(params);
  pl.has_transform = cr.ok();
  if (cr) pl.c = cr.value;
  pl.theta_in = theta_in;
  pl.theta_fin = theta_fin;
  pl.T = T;
  pl.n_numeric = opt.n_shape;
  detail::NumericPath<Scalar> P;
  P.q_in = relative_angles(theta_in);
  P.dq = relative_angles(theta_fin) - P.q_in;
  P.m = opt.n_shape;
  for (int j = 0; j < P.m; ++j) P.B[j] = detail::numeric_basis<Scalar>(j);
  const int n = 2 * P.m;
  using Vec = Eigen::Matrix<Scalar, 2 * kNumericMaxShape, 1>;
  Vec c = Vec::Zero(), g = Vec::Zero();
  auto set = [&](const Vec& x) {
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < P.m; ++j) P.coef[i][j] = x(i * P.m + j);
  };
  auto resid = [&](const Vec& x, Scalar* grad) {
    set(x);
    return theta_in(0) + detail::numeric_theta0_increment<Scalar>(pl.k, P, grad, nullptr) - theta_fin(0);
  };
  Scalar gr[2 * kNumericMaxShape];
  Scalar r = resid(c, gr);
  int it = 0;
  // Restoration: Gauss-Newton steps normal to the level sets, -g r / |g|^2 (the minimum-norm solution of the
  // linearised constraint for the correction), with backtracking on |r|. Quadratic convergence near a solution.
  auto restore = [&](Vec& x, Scalar& rx, Scalar* gx, int max_it) {
    for (int i = 0; i < max_it && !(fabs(rx) <= opt.tolerance); ++i, ++it) {
      for (int j = 0; j < n; ++j) g(j) = gx[j];
      const Scalar gg = g.head(n).squaredNorm();
      if (!(gg > Scalar(0)) || !isfinite(gg)) return false;
      Vec step = Vec::Zero();
      step.head(n) = g.head(n) * (-rx / gg);
      const Scalar sn = step.cwiseAbs().maxCoeff();
      if (sn > opt.max_step) step *= opt.max_step / sn;
      Scalar lambda = Scalar(1);
      bool accepted = false;
      for (int ls = 0; ls < 30 && !accepted; ++ls, lambda /= Scalar(2)) {
        const Vec trial = x + lambda * step;
        Scalar gt[2 * kNumericMaxShape];
        const Scalar rt = resid(trial, gt);
        if (isfinite(rt) && fabs(rt) < fabs(rx)) {
          x = trial;
          rx = rt;
          for (int j = 0; j < n; ++j) gx[j] = gt[j];
          accepted = true;
        }
      }
      if (!accepted) return false;
    }
    return fabs(rx) <= opt.tolerance;
  };
  bool solved = restore(c, r, gr, opt.max_iterations);
  // Minimum norm: step to the projection of 0 on the tangent plane (removes the tangential part of c), restore,
  // keep if |c| decreased. Stops when the tangential part is negligible.
  for (int pass = 0; solved && pass < 40; ++pass) {
    for (int j = 0; j < n; ++j) g(j) = gr[j];
    const Scalar gg = g.head(n).squaredNorm();
    Vec tang = Vec::Zero();
    tang.head(n) = -(c.head(n) - g.head(n) * (g.head(n).dot(c.head(n)) / gg));
    if (!(tang.norm() > Scalar(1e-9) * (Scalar(1) + c.norm()))) break;
    bool improved = false;
    for (int ls = 0; ls < 12 && !improved; ++ls, tang /= Scalar(2)) {  // backtracking on |c| (curved level set)
      Vec x = c + tang;
      Scalar gx[2 * kNumericMaxShape];
      Scalar rx = resid(x, gx);
      if (restore(x, rx, gx, 10) && x.norm() < c.norm()) {
        c = x;
        r = rx;
        for (int j = 0; j < n; ++j) gr[j] = gx[j];
        improved = true;
      }
    }
    if (!improved) break;
  }
  // Final pass: theta_0 at the knots with the chosen shape.
  set(c);
  Scalar th0[kGeneralKnots];
  r = theta_in(0) + detail::numeric_theta0_increment<Scalar>(pl.k, P, nullptr, th0) - theta_fin(0);
  pl.iterations = it;
  pl.residual = r;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < kNumericMaxShape; ++j) pl.coef[i][j] = j < P.m ? P.coef[i][j] : Scalar(0);
  for (int kk = 0; kk < kGeneralKnots; ++kk) {
    const Scalar s = Scalar(kk) / Scalar(kGeneralKnots - 1);
    Vector2<Scalar> q, q1, q2;
    P.eval(s, q, q1, q2);
    const Scalar t0 = theta_in(0) + th0[kk];
    pl.knots[kk] = Vector3<Scalar>(t0, t0 + q(0), t0 + q(0) + q(1));
  }
  if (diag) {
    diag->residual = r;
    diag->iterations = it;
  }
  if (!(fabs(r) <= opt.tolerance))
    return make_error<GeneralPlan<Scalar>>(ErrorCode::NoConvergence,
                                           "the numeric planner did not reach theta0_fin (Gauss-Newton on the shape "
                                           "terms stalled or ran out of iterations): try more shape terms or a longer "
                                           "joint motion");
  pl.valid = true;
  const Status se = detail::check_endpoints(pl);
  if (!se) return forward_error<GeneralPlan<Scalar>>(se);
  return make_result(pl);
}

namespace detail {

template <class Scalar>
void numeric_path_of(const GeneralPlan<Scalar>& pl, NumericPath<Scalar>& P) {
  P.q_in = relative_angles(pl.theta_in);
  P.dq = relative_angles(pl.theta_fin) - P.q_in;
  P.m = pl.n_numeric;
  for (int j = 0; j < P.m; ++j) {
    P.B[j] = numeric_basis<Scalar>(j);
    P.coef[0][j] = pl.coef[0][j];
    P.coef[1][j] = pl.coef[1][j];
  }
}

template <class Scalar>
PathPoint<Scalar> evaluate_path_numeric(const GeneralPlan<Scalar>& pl, Scalar s) {
  NumericPath<Scalar> P;
  numeric_path_of(pl, P);
  int kk = static_cast<int>(s * Scalar(kGeneralKnots - 1));
  if (kk > kGeneralKnots - 2) kk = kGeneralKnots - 2;
  if (kk < 0) kk = 0;
  const Scalar s0 = Scalar(kk) / Scalar(kGeneralKnots - 1);
  // theta_0(s) = theta_0(knot) + int_{s0}^{s} phi (5-point Gauss-Legendre on a sub-panel: same accuracy class).
  Scalar th0 = pl.knots[kk](0);
  const Scalar hs = s - s0;
  if (hs > Scalar(0)) {
    for (int g = 0; g < 5; ++g) {
      const Scalar sg = s0 + hs * (Gauss5<Scalar>::x(g) + Scalar(1)) / Scalar(2);
      Vector2<Scalar> q, q1, q2, a;
      Matrix2<Scalar> da;
      P.eval(sg, q, q1, q2);
      eq3_coefficients(pl.k, q, a, da);
      th0 += hs * Gauss5<Scalar>::w(g) / Scalar(2) * (-a.dot(q1));
    }
  }
  Vector2<Scalar> q, q1, q2, a;
  Matrix2<Scalar> da;
  P.eval(s, q, q1, q2);
  eq3_coefficients(pl.k, q, a, da);
  const Scalar phi = -a.dot(q1);                          // d theta_0 / ds (Eq. 3)
  const Scalar dphi = -(q1.dot(da * q1)) - a.dot(q2);     // d phi / ds: -sum_ri da_r/dq_i q_i' q_r' - a . q''
  PathPoint<Scalar> p;
  p.s = s;
  p.theta << th0, th0 + q(0), th0 + q(0) + q(1);
  p.theta_s << phi, phi + q1(0), phi + q1(0) + q1(1);
  p.theta_ss << dphi, dphi + q2(0), dphi + q2(0) + q2(1);
  if (pl.has_transform) {
    const Vector3<Scalar> x = general_forward(pl.c, p.theta);
    p.u = x(0);
    p.v = x(1);
    p.w = x(2);
    const Scalar vm = (pl.c.v_max() + pl.c.v_min()) / Scalar(2), vh = (pl.c.v_max() - pl.c.v_min()) / Scalar(2);
    p.h = (p.v - vm) / vh;
  }
  return p;
}

}  // namespace detail

}  // namespace ffplan
