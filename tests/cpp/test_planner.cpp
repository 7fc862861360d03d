// The paper's example (Section IV, Table 1, T = 10 s, (10, 40, 45) deg -> (-45, 60, 70) deg, b4 = 1)
// and the planner's contract, each number checked against an independent computation.
#include <catch2/catch.hpp>

#include <ffplan/ffplan.hpp>
#ifdef FFPLAN_TEST_HAVE_VERIFY
#include <ffplan/verify.hpp>
#endif

#include "support.hpp"

using namespace fftest;

namespace {

const Vec3 kThetaIn = Vec3(10, 40, 45) * kDeg;
const Vec3 kThetaFin = Vec3(-45, 60, 70) * kDeg;
constexpr double kT = 10.0;

ffplan::Plan<double> example_plan(double b4 = 1.0) {
  const auto r = ffplan::plan(Params::paper_example(), kThetaIn, kThetaFin, kT, b4);
  REQUIRE(r.ok());
  return r.value;
}

ffplan::PlanState<double> at(const ffplan::Plan<double>& pl, double t) {
  const auto s = ffplan::evaluate(pl, t);
  REQUIRE(s.ok());
  return s.value;
}

// Eq. 25 as transcribed here, with alpha from the first-principles KE matrix (r0 = 0):
// alpha0 = K00, alpha1 = K11, alpha2 = K22, alpha3 = K12 at theta1 = theta2.
struct Alpha {
  double a0, a1, a2, a3;
};
Alpha alpha_fp(const Params& p) {
  const Mat3 K = ke_matrix_ad(p, Vec3(0.3, 0.2, 0.2));
  return {K(0, 0), K(1, 1), K(2, 2), K(1, 2)};
}
double u_of(const Alpha& a, const Vec3& th) { return a.a0 * th(0) + a.a2 * th(2) - a.a3 * std::sin(th(1) - th(2)); }
double v_of(const Alpha& a, const Vec3& th) { return a.a1 + 2 * a.a3 * std::cos(th(1) - th(2)); }

// Eq. 30 solved with Eigen's dense LU: b0..b3 of u(w) = sum_{i<=4} b_i w^i from u and du/dw = -v at
// both ends, for the given b4.
Eigen::Matrix<double, 5, 1> eq30_lu(const Params& p, const Vec3& th_in, const Vec3& th_fin, double b4) {
  const Alpha a = alpha_fp(p);
  const double wi = th_in(1), wf = th_fin(1);
  Eigen::Matrix4d A;
  Vec4 rhs;
  A << 1, wi, wi * wi, wi * wi * wi,  //
      1, wf, wf * wf, wf * wf * wf,   //
      0, 1, 2 * wi, 3 * wi * wi,      //
      0, 1, 2 * wf, 3 * wf * wf;
  rhs << u_of(a, th_in) - b4 * std::pow(wi, 4), u_of(a, th_fin) - b4 * std::pow(wf, 4),
      -v_of(a, th_in) - 4 * b4 * std::pow(wi, 3), -v_of(a, th_fin) - 4 * b4 * std::pow(wf, 3);
  const Vec4 b03 = A.partialPivLu().solve(rhs);
  Eigen::Matrix<double, 5, 1> b;
  b << b03, b4;
  return b;
}

// h(w) = (v - alpha1) / (2 alpha3) with v = -du/dw (Eq. 31), on a dense uniform grid of w.
struct Scan {
  double min = 1e300, max = -1e300;
};
Scan brute_force_h(const Params& p, const Eigen::Matrix<double, 5, 1>& b, double wi, double wf, int n = 100001) {
  const Alpha a = alpha_fp(p);
  Scan s;
  for (int i = 0; i < n; ++i) {
    const double w = wi + (wf - wi) * i / (n - 1);
    const double du = b(1) + 2 * b(2) * w + 3 * b(3) * w * w + 4 * b(4) * w * w * w;
    const double h = (-du - a.a1) / (2 * a.a3);
    s.min = std::min(s.min, h);
    s.max = std::max(s.max, h);
  }
  return s;
}

}  // namespace

TEST_CASE("paper example: h_in and h_fin as printed (0.996, 0.984)", "[planner][paper]") {
  const auto pl = example_plan();
  const double h_in = at(pl, 0).h, h_fin = at(pl, kT).h;
  // h = cos(theta1 - theta2) at the end points (Eq. 31).
  REQUIRE(std::abs(h_in - std::cos(5 * kDeg)) < 1e-12);
  REQUIRE(std::abs(h_fin - std::cos(10 * kDeg)) < 1e-12);
  REQUIRE(std::abs(pl.h_s(0.0) - std::cos(5 * kDeg)) < 1e-12);
  REQUIRE(std::abs(pl.h_s(1.0) - std::cos(10 * kDeg)) < 1e-12);
  // The paper prints three digits (truncated): 0.996 and 0.984.
  REQUIRE(std::floor(h_in * 1000) / 1000 == Approx(0.996).margin(1e-12));
  REQUIRE(std::floor(h_fin * 1000) / 1000 == Approx(0.984).margin(1e-12));
}

TEST_CASE("paper example: boundary values, rest to rest", "[planner][paper]") {
  const auto pl = example_plan();
  const auto s0 = at(pl, 0), s1 = at(pl, kT);
  REQUIRE((s0.theta - kThetaIn).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((s1.theta - kThetaFin).cwiseAbs().maxCoeff() < 1e-12);
  for (const auto& s : {s0, s1}) {
    REQUIRE(s.theta_dot.cwiseAbs().maxCoeff() < 1e-14);
    REQUIRE(s.theta_ddot.cwiseAbs().maxCoeff() < 1e-14);
    REQUIRE(s.q_dot.cwiseAbs().maxCoeff() < 1e-14);
    REQUIRE(s.q_ddot.cwiseAbs().maxCoeff() < 1e-14);
    REQUIRE(s.tau.cwiseAbs().maxCoeff() < 1e-12);
  }
  // Relative angles are consistent with the absolute ones.
  REQUIRE(std::abs(s1.q(0) - (kThetaFin(1) - kThetaFin(0))) < 1e-12);
  REQUIRE(std::abs(s1.q(1) - (kThetaFin(2) - kThetaFin(1))) < 1e-12);
  // Clamped outside [0, T]: at rest before and after.
  const auto sb = at(pl, -3.0), sa = at(pl, kT + 5);
  REQUIRE((sb.theta - kThetaIn).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((sa.theta - kThetaFin).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE(sa.theta_dot.cwiseAbs().maxCoeff() < 1e-14);
  // The motion is not trivial: the spacecraft turns 55 deg and theta0 moves monotonically enough
  // to be visible mid-way.
  const auto sm = at(pl, kT / 2);
  REQUIRE(sm.theta_dot.cwiseAbs().maxCoeff() > 1e-2);
}

TEST_CASE("paper example: zero angular momentum over the whole motion (first principles)", "[planner][paper]") {
  const Params p = Params::paper_example();
  const auto pl = example_plan();
  double worst = 0, scale = 0;
  const int n = 4001;
  for (int i = 0; i < n; ++i) {
    const auto s = at(pl, kT * i / (n - 1));
    const double L = angular_momentum_fp(p, s.theta, s.theta_dot);
    worst = std::max(worst, std::abs(L));
    // Size of the individual momentum terms, to show the cancellation is not trivial.
    Vec3 coef;
    for (int j = 0; j < 3; ++j) coef(j) = angular_momentum_fp(p, s.theta, Vec3::Unit(j));
    scale = std::max(scale, std::abs(coef(0) * s.theta_dot(0)));
  }
  WARN("max |L| over the example = " << worst << " kg m^2/s (largest single term " << scale << ")");
  REQUIRE(worst < 1e-10);
  REQUIRE(scale > 1e-2);
}

TEST_CASE("paper example: analytic rates and accelerations equal central differences of evaluate()",
          "[planner][paper]") {
  const auto pl = example_plan();
  const double h = 1e-3;
  double worst_d = 0, worst_dd = 0;
  for (int i = 1; i < 200; ++i) {
    const double t = kT * i / 200.0;
    const auto s = at(pl, t);
    const Vec3 thd = d5([&](double e) -> Vec3 { return at(pl, t + e).theta; }, h);
    const Vec3 thdd = d5([&](double e) -> Vec3 { return at(pl, t + e).theta_dot; }, h);
    const Vec2 qd = d5([&](double e) -> Vec2 { return at(pl, t + e).q; }, h);
    const Vec2 qdd = d5([&](double e) -> Vec2 { return at(pl, t + e).q_dot; }, h);
    const double ud = d5([&](double e) { return at(pl, t + e).u; }, h);
    const double wd = d5([&](double e) { return at(pl, t + e).w; }, h);
    INFO("t = " << t);
    worst_d = std::max(worst_d, (s.theta_dot - thd).cwiseAbs().maxCoeff());
    worst_dd = std::max(worst_dd, (s.theta_ddot - thdd).cwiseAbs().maxCoeff());
    REQUIRE((s.theta_dot - thd).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((s.theta_ddot - thdd).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((s.q_dot - qd).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((s.q_ddot - qdd).cwiseAbs().maxCoeff() < 1e-9);
    // Eq. 7 along the path: du + v dw = 0.
    REQUIRE(std::abs(ud + s.v * wd) < 1e-9);
  }
  WARN("worst |theta_dot - FD| = " << worst_d << ", |theta_ddot - FD| = " << worst_dd);
}

TEST_CASE("paper example: torques equal the Euler-Lagrange torques of the first-principles reduced KE",
          "[planner][paper][torques]") {
  const Params p = Params::paper_example();
  const auto pl = example_plan();
  double peak = 0;
  for (int i = 0; i <= 100; ++i) {
    const auto s = at(pl, kT * i / 100.0);
    const Vec2 ref = torques_lagrange(p, s.q, s.q_dot, s.q_ddot);
    INFO("t = " << s.t << ", tau = " << s.tau.transpose() << ", ref = " << ref.transpose());
    REQUIRE((s.tau - ref).cwiseAbs().maxCoeff() < 1e-9 * (1 + ref.cwiseAbs().maxCoeff()));
    peak = std::max(peak, ref.cwiseAbs().maxCoeff());
  }
  REQUIRE(peak > 1e-3);  // the torques are not trivially zero
  // Along the planned trajectory itself: tau = d/dt (H q_dot) - dL/dq with q(t) from the plan.
  for (int i = 1; i < 20; ++i) {
    const double t = kT * i / 20.0, h = 1e-3;
    const auto s = at(pl, t);
    const Vec2 dp = d5(
        [&](double e) -> Vec2 {
          const auto se = at(pl, t + e);
          return H_fp(p, se.q) * se.q_dot;
        },
        h);
    Vec2 dLdq;
    for (int k = 0; k < 2; ++k)
      dLdq(k) = d5(
          [&](double e) {
            Vec2 qe = s.q;
            qe(k) += e;
            return 0.5 * s.q_dot.dot(H_fp(p, qe) * s.q_dot);
          },
          h);
    REQUIRE((s.tau - (dp - dLdq)).cwiseAbs().maxCoeff() < 1e-8);
  }
}

TEST_CASE("paper example: Eq. 30 coefficients match a dense LU solve", "[planner][paper][eq30]") {
  const Params p = Params::paper_example();
  for (double b4 : {1.0, -50.0, 0.0, 37.5}) {
    const auto r = ffplan::plan(p, kThetaIn, kThetaFin, kT, b4);
    REQUIRE((r.ok() || r.code() == ffplan::ErrorCode::HOutOfRange));
    const auto& pl = r.value;
    const auto b = eq30_lu(p, kThetaIn, kThetaFin, b4);
    REQUIRE(pl.b.n >= 5);
    INFO("b4 = " << b4 << ", LU b = " << b.transpose());
    for (int i = 0; i < 5; ++i) REQUIRE(std::abs(pl.b.c[i] - b(i)) < 1e-9 * (1 + std::abs(b(i))));
    for (int i = 5; i < pl.b.n; ++i) REQUIRE(std::abs(pl.b.c[i]) < 1e-9);
    // And u(w) of the plan is this polynomial.
    for (int i = 0; i <= 10; ++i) {
      const auto s = at(pl, kT * i / 10.0);
      const double w = s.w;
      const double u = b(0) + w * (b(1) + w * (b(2) + w * (b(3) + w * b(4))));
      REQUIRE(std::abs(s.u - u) < 1e-9 * (1 + std::abs(u)));
    }
  }
}

TEST_CASE("feasibility (Eq. 27 on the path) agrees with a dense brute-force scan of h(w)", "[planner][feasibility]") {
  const Params p = Params::paper_example();
  int n_ok = 0, n_bad = 0;
  for (double b4 = -400; b4 <= 400; b4 += 4.7) {
    const auto r = ffplan::plan(p, kThetaIn, kThetaFin, kT, b4);
    const auto d = ffplan::cm_path_unchecked(p, kThetaIn, kThetaFin, &b4, 1);  // the exact h range, feasible or not
    REQUIRE(d.ok());
    const auto b = eq30_lu(p, kThetaIn, kThetaFin, b4);
    const Scan sc = brute_force_h(p, b, kThetaIn(1), kThetaFin(1));
    const double worst = std::max(std::abs(sc.min), std::abs(sc.max));
    INFO("b4 = " << b4 << ": brute force h in [" << sc.min << ", " << sc.max << "], plan code "
                 << ffplan::to_string(r.code()));
    REQUIRE((r.ok() || r.code() == ffplan::ErrorCode::HOutOfRange));
    // The exact range brackets the grid (and is within grid resolution of it).
    REQUIRE(d.value.h_range.min <= sc.min + 1e-12);
    REQUIRE(d.value.h_range.max >= sc.max - 1e-12);
    REQUIRE(std::abs(d.value.h_range.min - sc.min) < 1e-8);
    REQUIRE(std::abs(d.value.h_range.max - sc.max) < 1e-8);
    if (r) REQUIRE(r.value.h_range.min == d.value.h_range.min);
    if (std::abs(worst - 1) < 1e-6) continue;  // too close to call on a grid
    const bool feasible = worst < 1;
    REQUIRE(r.ok() == feasible);
    (feasible ? n_ok : n_bad)++;
  }
  WARN("b4 scan: " << n_ok << " feasible, " << n_bad << " infeasible");
  REQUIRE(n_ok > 5);
  REQUIRE(n_bad > 5);
}

TEST_CASE("feasibility over goal attitudes agrees with a dense brute-force scan (both sides of Eq. 27)",
          "[planner][feasibility]") {
  // With b4 fixed, moving theta0_fin shifts u_fin: far on one side h(w) exceeds +1, on the other it
  // drops below -1, so both inequalities of Eq. 27 are exercised.
  const Params p = Params::paper_example();
  int n_ok = 0, n_hi = 0, n_lo = 0;
  for (double b4 : {1.0, -60.0, 80.0}) {
    for (double t0 = -130; t0 <= 20; t0 += 1.3) {
      Vec3 goal = kThetaFin;
      goal(0) = t0 * kDeg;
      const auto r = ffplan::plan(p, kThetaIn, goal, kT, b4);
      const auto d = ffplan::cm_path_unchecked(p, kThetaIn, goal, &b4, 1);
      REQUIRE(d.ok());
      const Scan sc = brute_force_h(p, eq30_lu(p, kThetaIn, goal, b4), kThetaIn(1), goal(1));
      INFO("theta0_fin = " << t0 << " deg, b4 = " << b4 << ": brute force h in [" << sc.min << ", " << sc.max
                           << "], plan code " << ffplan::to_string(r.code()));
      REQUIRE((r.ok() || r.code() == ffplan::ErrorCode::HOutOfRange));
      REQUIRE(std::abs(d.value.h_range.min - sc.min) < 1e-8);
      REQUIRE(std::abs(d.value.h_range.max - sc.max) < 1e-8);
      if (std::abs(std::max(std::abs(sc.min), std::abs(sc.max)) - 1) < 1e-6) continue;
      const bool feasible = sc.max < 1 && sc.min > -1;
      REQUIRE(r.ok() == feasible);
      if (feasible) ++n_ok;
      if (sc.max > 1) ++n_hi;
      if (sc.min < -1) ++n_lo;
    }
  }
  WARN("theta0_fin scan: " << n_ok << " feasible, " << n_hi << " with h > 1, " << n_lo << " with h < -1");
  REQUIRE(n_ok > 5);
  REQUIRE(n_hi > 5);
  REQUIRE(n_lo > 5);
}

TEST_CASE("mirror and extra-turn plans: symmetry of the example", "[planner][branch]") {
  // Mirroring every angle (theta -> -theta) maps the example to the sign = -1 branch; u is odd in
  // theta, so the mirrored plan uses b4 -> -b4 and must be the exact mirror image.
  const Params p = Params::paper_example();
  const auto pl = example_plan();
  const auto rm = ffplan::plan(p, Vec3(-kThetaIn), Vec3(-kThetaFin), kT, -1.0);
  REQUIRE(rm.ok());
  REQUIRE(rm.value.branch.sign == -1);
  // theta2 + 2 pi at both ends: the same physical motion on turns = 1.
  const Vec3 turn(0, 0, 2 * kPi);
  const auto rt = ffplan::plan(p, Vec3(kThetaIn + turn), Vec3(kThetaFin + turn), kT, 1.0);
  // u depends on theta2 linearly (alpha2 theta2), so u shifts by 2 pi alpha2 at both ends and
  // the cubic part of Eq. 30 is unchanged: the same motion, shifted.
  REQUIRE(rt.ok());
  REQUIRE(rt.value.branch.turns == 1);
  for (int i = 0; i <= 50; ++i) {
    const double t = kT * i / 50.0;
    const auto s = at(pl, t), sm = at(rm.value, t), st = at(rt.value, t);
    REQUIRE((sm.theta + s.theta).cwiseAbs().maxCoeff() < 1e-10);
    REQUIRE((sm.theta_dot + s.theta_dot).cwiseAbs().maxCoeff() < 1e-10);
    REQUIRE((sm.tau + s.tau).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((st.theta - turn - s.theta).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((st.theta_dot - s.theta_dot).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE(std::abs(angular_momentum_fp(p, sm.theta, sm.theta_dot)) < 1e-10);
    REQUIRE(std::abs(angular_momentum_fp(p, st.theta, st.theta_dot)) < 1e-10);
  }
}

TEST_CASE("plan_with_shape: more free coefficients keep the end conditions and zero momentum", "[planner][shape]") {
  const Params p = Params::paper_example();
  const double e[3] = {1.0, 20.0, -30.0};
  const auto r = ffplan::plan_with_shape(p, kThetaIn, kThetaFin, kT, e, 3);
  REQUIRE(r.ok());
  REQUIRE(r.value.degree() == 6);
  const auto s0 = at(r.value, 0), s1 = at(r.value, kT);
  REQUIRE((s0.theta - kThetaIn).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((s1.theta - kThetaFin).cwiseAbs().maxCoeff() < 1e-12);
  double worst = 0;
  for (int i = 0; i <= 1000; ++i) {
    const auto s = at(r.value, kT * i / 1000.0);
    worst = std::max(worst, std::abs(angular_momentum_fp(p, s.theta, s.theta_dot)));
  }
  REQUIRE(worst < 1e-10);
  // It differs from the quartic plan in the middle (the extra coefficients do something).
  REQUIRE(std::abs(at(r.value, kT / 3).theta(2) - at(example_plan(), kT / 3).theta(2)) > 1e-4);
}

TEST_CASE("path_theta0 and eval_derivatives: the numbers of evaluate_path and of derivative(), bit for bit",
          "[planner][path]") {
  // The verifier compares with path_theta0 (theta_0 alone); evaluate_path takes its derivatives with
  // eval_derivatives. Both must give exactly what the long way gives: evaluate_path's theta(0), and
  // derivative() applied k times then Horner. theta_0 is also checked against the forward transform
  // (Eq. 25: u of the path's angles is the path's u), which shares no code with either.
  const Params p = Params::paper_example();
  const double e[3] = {1.0, 20.0, -30.0};
  const auto shaped = ffplan::plan_with_shape(p, kThetaIn, kThetaFin, kT, e, 3);
  const auto mirrored = ffplan::plan(p, Vec3(-kThetaIn), Vec3(-kThetaFin), kT, -1.0);
  REQUIRE(shaped.ok());
  REQUIRE(mirrored.ok());
  const ffplan::Plan<double> plans[3] = {example_plan(), shaped.value, mirrored.value};
  const auto alpha = ffplan::cm_coefficients(p).value;
  for (const auto& pl : plans) {
    for (int i = -2; i <= 402; ++i) {
      const double s = i / 400.0 + (i % 7) * 1e-4;  // a little outside [0, 1] at both ends: clamped alike
      const auto pt = ffplan::evaluate_path(pl, s);
      REQUIRE(ffplan::path_theta0(pl, s) == pt.theta(0));
      REQUIRE(std::abs(ffplan::cm_forward(alpha, pt.theta)(0) - pt.u) < 1e-12);
      for (const auto* poly : {&pl.g_s, &pl.h_s}) {
        double d[4];
        poly->eval_derivatives(s, d);
        auto q = *poly;
        for (int k = 0; k < 4; ++k) {
          REQUIRE(d[k] == q(s));
          q = q.derivative();
        }
      }
    }
  }
}

#ifdef FFPLAN_TEST_HAVE_VERIFY
TEST_CASE("paper example: CVODE attitude error below 1e-8 rad", "[planner][paper][cvode]") {
  const auto pl = example_plan();
  const auto c = ffplan::verify_attitude(pl);
  REQUIRE(c.ok());
  WARN("CVODE: max error " << c.value.max_error << " rad, final " << c.value.final_error << " rad, "
                           << c.value.steps << " steps");
  REQUIRE(c.value.max_error < 1e-8);
  REQUIRE(c.value.final_error <= c.value.max_error);
  REQUIRE(std::abs(c.value.theta0_final - kThetaFin(0)) < 1e-8);
  REQUIRE(c.value.steps > 10);
}

TEST_CASE("verify_attitude detects a plan whose attitude does not follow Eq. 4", "[planner][cvode]") {
  // The verifier integrates Eq. 4 with the plan's params; perturbing I0 there (but not the plan's
  // alpha) makes the plan's theta0(t) wrong for those params: the check must see it.
  auto pl = example_plan();
  pl.params.I(0) *= 1.2;
  const auto c = ffplan::verify_attitude(pl);
  REQUIRE(c.ok());
  REQUIRE(c.value.max_error > 1e-3);
}

TEST_CASE("integrate_system: CVODE reproduces closed-form ODE solutions", "[cvode]") {
  using V1 = Eigen::Matrix<double, 1, 1>;
  // y' = -2 t y, y(0) = 1: y = exp(-t^2).
  double worst = 0;
  auto rhs = [](double t, const V1& y, V1& dy) {
    dy(0) = -2 * t * y(0);
    return true;
  };
  auto obs = [&](int, double t, const V1& y) { worst = std::max(worst, std::abs(y(0) - std::exp(-t * t))); };
  const auto r = ffplan::integrate_system<1>(rhs, V1(1.0), 2.0, ffplan::VerifyOptions{}, obs);
  REQUIRE(r.ok());
  REQUIRE(worst < 1e-8);
  REQUIRE(r.value.steps > 10);
  // Two states: x'' = -x, x(0) = 1, x'(0) = 0: x = cos t.
  double worst2 = 0, last_t = 0;
  auto osc = [](double, const Vec2& y, Vec2& dy) {
    dy << y(1), -y(0);
    return true;
  };
  auto obs2 = [&](int, double t, const Vec2& y) {
    worst2 = std::max(worst2, std::max(std::abs(y(0) - std::cos(t)), std::abs(y(1) + std::sin(t))));
    last_t = t;
  };
  REQUIRE(ffplan::integrate_system<2>(osc, Vec2(1.0, 0.0), 6.0, ffplan::VerifyOptions{}, obs2).ok());
  REQUIRE(worst2 < 1e-8);
  REQUIRE(last_t == 6.0);
}
#endif
