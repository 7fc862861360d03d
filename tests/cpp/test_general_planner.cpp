// Tests of the general-mount planner (include/ffplan/general_planner.hpp): the analytic (u, v, w) route, its
// reachability, and the numeric fallback. Expected values come from independent computations: the first-principles
// momentum and Lagrangian of support.hpp, CVODE on the momentum constraint written from first principles, central
// differences of evaluate_general, dense LU + brute-force grids for the v-domain, and an independent inverse
// kinematics of the virtual manipulator for the "other sheet" goal.
// Build by hand:
//   g++ -std=c++17 -O2 -Wall -Wextra -I include -I tests/cpp -I/usr/include/eigen3 tests/cpp/test_general_planner.cpp
//       tests/cpp/catch_main.cpp -o /tmp/tgp -lsundials_cvode -lsundials_nvecserial && /tmp/tgp
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <ffplan/general_planner.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;
using ffplan::ErrorCode;
using GPlan = ffplan::GeneralPlan<double>;
using GState = ffplan::PlanState<double>;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

Params table1_r0(double r0) {
  Params p = Params::paper_example();
  p.r(0) = r0;
  return p;
}

// A second, unrelated parameter set (heavier spacecraft, offset mount, unequal links).
Params other_params() {
  Params p;
  p.m << 120, 6, 4;
  p.I << 12, 0.8, 0.5;
  p.l << 0, 0.7, 0.6;
  p.r << 0.8, 0.5, 0.3;
  return p;
}

const Vec3 kThetaIn = Vec3(10, 40, 45) * kDeg;
const Vec3 kThetaFinPaper = Vec3(-45, 60, 70) * kDeg;
constexpr double kT = 10.0;

GState at(const GPlan& pl, double t) {
  const auto s = ffplan::evaluate_general(pl, t);
  REQUIRE(s.ok());
  return s.value;
}

struct Goal {
  Vec3 theta_fin;
  double b4;
};

// A goal in the middle of the widest reachable interval (inputs may come from the code under test; the expected
// values of the tests below do not).
Goal middle_goal(const Params& p, const Vec3& th_in, double th1f, double th2f) {
  const auto R = ffplan::reachable_attitudes_general(p, th_in, th1f, th2f);
  REQUIRE(R.ok());
  REQUIRE(R.value.n >= 1);
  int best = 0;
  for (int i = 1; i < R.value.n; ++i)
    if (R.value.ok[i].hi - R.value.ok[i].lo > R.value.ok[best].hi - R.value.ok[best].lo) best = i;
  const auto& I = R.value.ok[best];
  return Goal{Vec3((I.lo + I.hi) / 2, th1f, th2f), I.b4_mid};
}

struct Case {
  const char* name;
  Params p;
  Vec3 th_in;
  double th1f, th2f;
};

std::vector<Case> cases() {
  return {{"Table 1, r0 = 0.5 m", table1_r0(0.5), kThetaIn, 60 * kDeg, 70 * kDeg},
          {"other set, r0 = 0.8 m", other_params(), Vec3(0.2, -0.5, 0.6), 0.4, 1.5}};
}

GPlan plan_of(const Case& c, Goal* g_out = nullptr) {
  const Goal g = middle_goal(c.p, c.th_in, c.th1f, c.th2f);
  if (g_out) *g_out = g;
  const auto r = ffplan::plan_general(c.p, c.th_in, g.theta_fin, kT, g.b4);
  INFO(c.name << ": " << r.message());
  REQUIRE(r.ok());
  REQUIRE(r.value.method == ffplan::PlanMethod::Analytic);
  return r.value;
}

// dtheta0/dt from zero momentum written from first principles (support.hpp), given the joint-link rates:
// L = sum_k L_k theta_k_dot with L_k = L(theta, e_k).
double theta0_rate_fp(const Params& p, const Vec3& th, double th1d, double th2d) {
  const double L0 = angular_momentum_fp(p, th, Vec3::UnitX());
  const double L1 = angular_momentum_fp(p, th, Vec3::UnitY());
  const double L2 = angular_momentum_fp(p, th, Vec3::UnitZ());
  return -(L1 * th1d + L2 * th2d) / L0;
}

struct CvodeCheck {
  double max_error = 0, theta0_final = 0;
};

// CVODE on the momentum constraint along the plan's theta_1(t), theta_2(t); compared with the plan's theta_0(t).
CvodeCheck cvode_check(const Params& p, const GPlan& pl) {
  using V1 = Eigen::Matrix<double, 1, 1>;
  ffplan::VerifyOptions opt;
  opt.rtol = 1e-12;
  opt.atol = 1e-14;
  opt.n_check = 201;
  auto rhs = [&](double t, const V1& y, V1& dy) {
    const auto st = ffplan::evaluate_general(pl, t);
    if (!st) return false;
    dy(0) = theta0_rate_fp(p, Vec3(y(0), st.value.theta(1), st.value.theta(2)), st.value.theta_dot(1),
                           st.value.theta_dot(2));
    return true;
  };
  CvodeCheck out;
  auto observe = [&](int, double t, const V1& y) {
    out.max_error = std::max(out.max_error, std::abs(y(0) - at(pl, t).theta(0)));
    out.theta0_final = y(0);
  };
  const auto r = ffplan::integrate_system<1>(rhs, V1(pl.theta_in(0)), pl.T, opt, observe);
  REQUIRE(r.ok());
  return out;
}

void check_boundary_and_rest(const GPlan& pl, const Vec3& th_in, const Vec3& th_fin) {
  const auto s0 = at(pl, 0), s1 = at(pl, pl.T);
  REQUIRE((s0.theta - th_in).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((s1.theta - th_fin).cwiseAbs().maxCoeff() < 1e-12);
  for (const auto& s : {s0, s1}) {
    REQUIRE(s.theta_dot.cwiseAbs().maxCoeff() < 1e-12);
    REQUIRE(s.theta_ddot.cwiseAbs().maxCoeff() < 1e-12);
    REQUIRE(s.q_dot.cwiseAbs().maxCoeff() < 1e-12);
    REQUIRE(s.tau.cwiseAbs().maxCoeff() < 1e-10);
  }
  // Clamped outside [0, T].
  REQUIRE((at(pl, -1.0).theta - th_in).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((at(pl, pl.T + 3).theta - th_fin).cwiseAbs().maxCoeff() < 1e-12);
  // Not trivial mid-way.
  REQUIRE(at(pl, pl.T / 2).theta_dot.cwiseAbs().maxCoeff() > 1e-3);
}

double max_momentum(const Params& p, const GPlan& pl, double* scale) {
  double worst = 0;
  *scale = 0;
  for (int i = 0; i <= 1000; ++i) {
    const auto s = at(pl, pl.T * i / 1000.0);
    worst = std::max(worst, std::abs(angular_momentum_fp(p, s.theta, s.theta_dot)));
    *scale = std::max(*scale, std::abs(angular_momentum_fp(p, s.theta, Vec3(s.theta_dot(0), 0, 0))));
  }
  return worst;
}

void check_rates_fd(const GPlan& pl, bool check_uvw) {
  const double h = 1e-3;
  double wd1 = 0, wd2 = 0;
  for (int i = 1; i < 80; ++i) {
    const double t = pl.T * i / 80.0;
    const auto s = at(pl, t);
    const Vec3 thd = d5([&](double e) -> Vec3 { return at(pl, t + e).theta; }, h);
    const Vec3 thdd = d5([&](double e) -> Vec3 { return at(pl, t + e).theta_dot; }, h);
    const Vec2 qdd = d5([&](double e) -> Vec2 { return at(pl, t + e).q_dot; }, h);
    INFO("t = " << t);
    wd1 = std::max(wd1, (s.theta_dot - thd).cwiseAbs().maxCoeff());
    wd2 = std::max(wd2, (s.theta_ddot - thdd).cwiseAbs().maxCoeff());
    REQUIRE((s.theta_dot - thd).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((s.theta_ddot - thdd).cwiseAbs().maxCoeff() < 1e-9);
    REQUIRE((s.q_ddot - qdd).cwiseAbs().maxCoeff() < 1e-9);
    if (check_uvw) {  // Eq. 7 along the path: du + v dw = 0
      const double ud = d5([&](double e) { return at(pl, t + e).u; }, h);
      const double wdt = d5([&](double e) { return at(pl, t + e).w; }, h);
      REQUIRE(std::abs(ud + s.v * wdt) < 1e-9);
    }
  }
  WARN("worst |theta_dot - FD| = " << wd1 << ", |theta_ddot - FD| = " << wd2);
}

void check_torques(const Params& p, const GPlan& pl) {
  double peak = 0;
  for (int i = 0; i <= 40; ++i) {
    const auto s = at(pl, pl.T * i / 40.0);
    const Vec2 ref = torques_lagrange(p, s.q, s.q_dot, s.q_ddot);
    INFO("t = " << s.t << " tau = " << s.tau.transpose() << " ref = " << ref.transpose());
    REQUIRE((s.tau - ref).cwiseAbs().maxCoeff() < 1e-8 * (1 + ref.cwiseAbs().maxCoeff()));
    peak = std::max(peak, ref.cwiseAbs().maxCoeff());
  }
  REQUIRE(peak > 1e-3);
}

// The polynomial u(w) of degree 4 from Eq. 30 by dense LU in the variable x = w - w_in: u, du/dw = -v at both ends
// and the w^4 coefficient... expressed as b4 (w - w_in)^2 (w - w_fin)^2 added to the Hermite cubic; v on a grid.
struct VScan {
  double min = 1e300, max = -1e300;
};
VScan v_scan_lu(double u_in, double u_fin, double v_in, double v_fin, double dw, double b4, int n = 20001) {
  Eigen::Matrix4d A;
  Vec4 rhs;
  A << 1, 0, 0, 0, 1, dw, dw * dw, dw * dw * dw, 0, 1, 0, 0, 0, 1, 2 * dw, 3 * dw * dw;
  rhs << u_in, u_fin, -v_in, -v_fin;
  const Vec4 a = A.partialPivLu().solve(rhs);
  VScan s;
  for (int i = 0; i < n; ++i) {
    const double x = dw * i / (n - 1);
    // d/dx of b4 x^2 (x - dw)^2 = b4 (2 x (x - dw)^2 + 2 x^2 (x - dw))
    const double du = a(1) + 2 * a(2) * x + 3 * a(3) * x * x + b4 * (2 * x * (x - dw) * (x - dw) + 2 * x * x * (x - dw));
    s.min = std::min(s.min, -du);
    s.max = std::max(s.max, -du);
  }
  return s;
}

}  // namespace

TEST_CASE("general plan: six boundary values, rest at both ends, zero momentum", "[general][planner]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    Goal g;
    const GPlan pl = plan_of(c, &g);
    check_boundary_and_rest(pl, c.th_in, g.theta_fin);
    double scale = 0;
    const double L = max_momentum(c.p, pl, &scale);
    WARN(c.name << ": max |L| = " << L << " (largest single term " << scale << "), min fold distance "
                << pl.min_fold_distance << ", margin " << pl.margin());
    REQUIRE(L < 1e-9);
    REQUIRE(scale > 1e-3);
    REQUIRE(pl.margin() > 0);
  }
}

TEST_CASE("general plan: theta0(t) agrees with CVODE on the first-principles momentum to 1e-8 rad",
          "[general][planner][cvode]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    Goal g;
    const GPlan pl = plan_of(c, &g);
    const CvodeCheck k = cvode_check(c.p, pl);
    WARN(c.name << ": CVODE max error " << k.max_error << " rad, theta0(T) - goal " << k.theta0_final - g.theta_fin(0));
    REQUIRE(k.max_error < 1e-8);
    REQUIRE(std::abs(k.theta0_final - g.theta_fin(0)) < 1e-8);
  }
}

TEST_CASE("general plan: analytic rates and accelerations equal central differences", "[general][planner]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    check_rates_fd(plan_of(c), true);
  }
}

TEST_CASE("general plan: torques equal the Euler-Lagrange torques of the first-principles reduced KE",
          "[general][planner][torques]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    check_torques(c.p, plan_of(c));
  }
}

TEST_CASE("general plan: r0 -> 0 converges to the r0 = 0 general plan, both verified", "[general][planner][cvode]") {
  const Params p0 = table1_r0(0.0);
  const Goal g = middle_goal(p0, kThetaIn, 60 * kDeg, 70 * kDeg);
  const auto a = ffplan::plan_general(p0, kThetaIn, g.theta_fin, kT, g.b4);
  REQUIRE(a.ok());
  auto dist = [&](double r0) {
    const auto b = ffplan::plan_general(table1_r0(r0), kThetaIn, g.theta_fin, kT, g.b4);
    REQUIRE(b.ok());
    double d = 0;
    for (int i = 0; i <= 200; ++i) {
      const auto sa = at(a.value, kT * i / 200.0), sb = at(b.value, kT * i / 200.0);
      d = std::max({d, (sa.theta - sb.theta).cwiseAbs().maxCoeff(), (sa.theta_dot - sb.theta_dot).cwiseAbs().maxCoeff(),
                    (sa.tau - sb.tau).cwiseAbs().maxCoeff()});
    }
    return std::make_pair(d, b.value);
  };
  const auto d6 = dist(1e-6), d4 = dist(1e-4);
  WARN("max state difference to r0 = 0: " << d4.first << " at r0 = 1e-4, " << d6.first << " at r0 = 1e-6");
  REQUIRE(d6.first < 1e-5);
  REQUIRE(d6.first < d4.first / 20);  // shrinks with r0 (linearly: g0 ~ r0)
  REQUIRE(d4.first > 0);
  for (const GPlan* pl : {&a.value, &d6.second}) {
    const CvodeCheck k = cvode_check(pl->params, *pl);
    REQUIRE(k.max_error < 1e-8);
  }
}

TEST_CASE("b4_interval_general: v-domain ends against LU + a brute-force grid; fold limits by planning",
          "[general][reachability]") {
  const Case c = cases()[0];
  const Goal g = middle_goal(c.p, c.th_in, c.th1f, c.th2f);
  const auto B = ffplan::b4_interval_general(c.p, c.th_in, g.theta_fin);
  REQUIRE(B.ok());
  const auto& I = B.value;
  REQUIRE(!I.v_empty);
  REQUIRE(!I.empty);
  REQUIRE(I.v_lo <= I.lo);
  REQUIRE(I.hi <= I.v_hi);
  // The v-domain ends: just inside, v stays in the annulus; just outside, it leaves (dense grid, own LU solution).
  const auto pl = ffplan::plan_general(c.p, c.th_in, g.theta_fin, kT, (I.lo + I.hi) / 2);
  REQUIRE(pl.ok());
  const double vmin = pl.value.c.v_min(), vmax = pl.value.c.v_max();
  const double dw = pl.value.w_fin - pl.value.w_in;
  for (int side = 0; side < 2; ++side) {
    const double b = side == 0 ? I.v_lo : I.v_hi, width = I.v_hi - I.v_lo;
    const double sg = side == 0 ? -1 : 1;
    const VScan in = v_scan_lu(pl.value.u_in, pl.value.u_fin, pl.value.v_in, pl.value.v_fin, dw, b - sg * 1e-6 * width);
    const VScan out = v_scan_lu(pl.value.u_in, pl.value.u_fin, pl.value.v_in, pl.value.v_fin, dw, b + sg * 1e-6 * width);
    REQUIRE(in.min > vmin);
    REQUIRE(in.max < vmax);
    REQUIRE((out.min < vmin || out.max > vmax));
  }
  // The fold-limited ends: planning just inside succeeds (and conserves momentum), just outside fails at a fold.
  WARN("b4: v-domain (" << I.v_lo << ", " << I.v_hi << ") [" << to_string(I.v_at_lo.kind) << ", "
                        << to_string(I.v_at_hi.kind) << "], fold/sheet-checked (" << I.lo << ", " << I.hi << ") ["
                        << to_string(I.at_lo.kind) << ", " << to_string(I.at_hi.kind) << "], " << I.samples_ok << "/"
                        << I.samples << " samples pass");
  for (int side = 0; side < 2; ++side) {
    const double b = side == 0 ? I.lo : I.hi, width = I.hi - I.lo, sg = side == 0 ? -1 : 1;
    const auto kind = side == 0 ? I.at_lo.kind : I.at_hi.kind;
    const auto inside = ffplan::plan_general(c.p, c.th_in, g.theta_fin, kT, b - sg * 1e-6 * width);
    REQUIRE(inside.ok());
    double scale;
    REQUIRE(max_momentum(c.p, inside.value, &scale) < 1e-9);
    const auto outside = ffplan::plan_general(c.p, c.th_in, g.theta_fin, kT, b + sg * 1e-6 * width);
    REQUIRE(!outside.ok());
    if (kind == ffplan::GeneralLimit::Fold) REQUIRE(outside.code() == ErrorCode::SingularJacobian);
    if (kind == ffplan::GeneralLimit::VMax || kind == ffplan::GeneralLimit::VMin)
      REQUIRE(outside.code() == ErrorCode::HOutOfRange);
  }
}

TEST_CASE("reachable_attitudes_general: inside passes (momentum-checked), just outside nothing passes",
          "[general][reachability]") {
  const Case c = cases()[0];
  const auto R = ffplan::reachable_attitudes_general(c.p, c.th_in, c.th1f, c.th2f);
  REQUIRE(R.ok());
  REQUIRE(R.value.n >= 1);
  for (int i = 0; i < R.value.n; ++i) {
    const auto& J = R.value.ok[i];
    WARN("reachable theta0_fin (" << J.lo / kDeg << ", " << J.hi / kDeg << ") deg, limits "
                                  << to_string(J.at_lo.kind) << " / " << to_string(J.at_hi.kind));
    for (double f : {0.02, 0.5, 0.98}) {
      const Vec3 tf(J.lo + f * (J.hi - J.lo), c.th1f, c.th2f);
      const auto B = ffplan::b4_interval_general(c.p, c.th_in, tf, ffplan::B4Bounds<double>::paper());
      REQUIRE(B.ok());
      REQUIRE(!B.value.empty);
      const auto pl = ffplan::plan_general(c.p, c.th_in, tf, kT, (B.value.lo + B.value.hi) / 2);
      REQUIRE(pl.ok());
      double scale;
      REQUIRE(max_momentum(c.p, pl.value, &scale) < 1e-9);
      REQUIRE((at(pl.value, kT).theta - tf).cwiseAbs().maxCoeff() < 1e-12);
    }
    // Just outside (by 1e-3 rad): a denser b4 sampling finds no plan either.
    for (double x : {J.lo - 1e-3, J.hi + 1e-3}) {
      const auto B = ffplan::b4_interval_general(c.p, c.th_in, Vec3(x, c.th1f, c.th2f), ffplan::B4Bounds<double>::paper(),
                                                 129);
      REQUIRE(B.ok());
      REQUIRE(B.value.empty);
    }
  }
  // The paper's goal (theta0_fin = -45 deg) is outside for r0 = 0.5 m.
  bool inside = false;
  for (int i = 0; i < R.value.n; ++i) inside = inside || (kThetaFinPaper(0) > R.value.ok[i].lo && kThetaFinPaper(0) < R.value.ok[i].hi);
  REQUIRE(!inside);
  const auto B = ffplan::b4_interval_general(c.p, c.th_in, kThetaFinPaper, ffplan::B4Bounds<double>::paper(), 129);
  REQUIRE(B.ok());
  REQUIRE(B.value.empty);
}

namespace {

// The numeric planner's joint path, written here from its documented definition.
Vec2 q_numeric(const GPlan& pl, double s, int deriv) {
  const Vec2 qi(pl.theta_in(1) - pl.theta_in(0), pl.theta_in(2) - pl.theta_in(1));
  const Vec2 qf(pl.theta_fin(1) - pl.theta_fin(0), pl.theta_fin(2) - pl.theta_fin(1));
  auto f = [&](double x) -> Vec2 {
    const double sig = 10 * std::pow(x, 3) - 15 * std::pow(x, 4) + 6 * std::pow(x, 5);
    Vec2 q = qi + (qf - qi) * sig;
    const double y = 2 * x - 1;
    const double P[4] = {1, y, (3 * y * y - 1) / 2, (5 * y * y * y - 3 * y) / 2};
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < pl.n_numeric; ++j) q(i) += pl.coef[i][j] * 64 * std::pow(x * (1 - x), 3) * P[j];
    return q;
  };
  if (deriv == 0) return f(s);
  return d5([&](double e) -> Vec2 { return f(s + e); }, 1e-4);
}

// theta0(T) by CVODE on the first-principles constraint, for the numeric plan's joint path with coefficients c.
double theta0_T_cvode(const Params& p, GPlan pl, const Eigen::Matrix<double, 6, 1>& c) {
  using V1 = Eigen::Matrix<double, 1, 1>;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) pl.coef[i][j] = c(3 * i + j);
  ffplan::VerifyOptions opt;
  opt.rtol = 1e-12;
  opt.atol = 1e-14;
  opt.n_check = 2;
  auto rhs = [&](double t, const V1& y, V1& dy) {
    const double s = std::min(std::max(t / pl.T, 1e-4), 1 - 1e-4);  // d5 stencil stays inside [0, 1]
    const Vec2 q = q_numeric(pl, t / pl.T, 0), qd = q_numeric(pl, s, 1) / pl.T;
    const Vec3 th = absolute(y(0), q);
    const double L0 = angular_momentum_fp(p, th, Vec3::UnitX()), L1 = angular_momentum_fp(p, th, Vec3::UnitY()),
                 L2 = angular_momentum_fp(p, th, Vec3::UnitZ());
    dy(0) = -((L1 + L2) * qd(0) + L2 * qd(1)) / (L0 + L1 + L2);
    return true;
  };
  double last = 0;
  auto observe = [&](int, double, const V1& y) { last = y(0); };
  REQUIRE(ffplan::integrate_system<1>(rhs, V1(pl.theta_in(0)), pl.T, opt, observe).ok());
  return last;
}

}  // namespace

TEST_CASE("plan_numeric: hits a goal the analytic route refuses, verified by CVODE", "[general][numeric][cvode]") {
  const Params p = table1_r0(0.5);
  // The analytic route refuses the paper's goal for every b4 tried.
  for (double b4 : {-100.0, -10.0, 0.0, 10.0, 100.0}) REQUIRE(!ffplan::plan_general(p, kThetaIn, kThetaFinPaper, kT, b4).ok());
  const auto r = ffplan::plan_numeric(p, kThetaIn, kThetaFinPaper, kT);
  INFO(r.message());
  REQUIRE(r.ok());
  const GPlan& pl = r.value;
  REQUIRE(pl.method == ffplan::PlanMethod::Numeric);
  check_boundary_and_rest(pl, kThetaIn, kThetaFinPaper);
  const CvodeCheck k = cvode_check(p, pl);
  double cnorm = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < ffplan::kNumericMaxShape; ++j) cnorm += pl.coef[i][j] * pl.coef[i][j];
  WARN("numeric plan: " << pl.iterations << " Gauss-Newton iterations, |c| = " << std::sqrt(cnorm) << ", CVODE max error " << k.max_error << " rad, theta0(T) - goal "
                        << k.theta0_final - kThetaFinPaper(0));
  REQUIRE(k.max_error < 1e-8);
  REQUIRE(std::abs(k.theta0_final - kThetaFinPaper(0)) < 1e-8);
  double scale;
  REQUIRE(max_momentum(p, pl, &scale) < 1e-9);
  check_rates_fd(pl, false);
  check_torques(p, pl);
  // The joint path is the documented one.
  for (int i = 0; i <= 20; ++i) REQUIRE((at(pl, kT * i / 20).q - q_numeric(pl, i / 20.0, 0)).cwiseAbs().maxCoeff() < 1e-12);
  // Minimum norm: c is parallel to the gradient of theta0(T) (KKT), the gradient from CVODE by central differences.
  Eigen::Matrix<double, 6, 1> c, grad;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) c(3 * i + j) = pl.coef[i][j];
  REQUIRE(c.norm() > 0.1);
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix<double, 6, 1> a = c, b = c;
    a(i) += 1e-4;
    b(i) -= 1e-4;
    grad(i) = (theta0_T_cvode(p, pl, a) - theta0_T_cvode(p, pl, b)) / 2e-4;
  }
  const double cosang = std::abs(c.dot(grad)) / (c.norm() * grad.norm());
  WARN("numeric plan: |cos(c, grad theta0(T))| = " << cosang);
  REQUIRE(cosang > 1 - 1e-6);
}

TEST_CASE("plan_numeric: a pure reorientation loop (joints end where they started), verified by CVODE",
          "[general][numeric][cvode]") {
  const Params p = table1_r0(0.5);
  const Vec3 tf = kThetaIn + Vec3(0.5, 0.5, 0.5);  // q_fin = q_in: theta0 changes by 0.5 rad through a shape loop
  const auto r = ffplan::plan_numeric(p, kThetaIn, tf, kT);
  INFO(r.message());
  REQUIRE(r.ok());
  check_boundary_and_rest(r.value, kThetaIn, tf);
  const CvodeCheck k = cvode_check(p, r.value);
  REQUIRE(k.max_error < 1e-8);
  REQUIRE(std::abs(k.theta0_final - tf(0)) < 1e-8);
}

TEST_CASE("plan_numeric works for the other parameter set and for r0 = 0", "[general][numeric][cvode]") {
  for (const Params& p : {other_params(), table1_r0(0.0)}) {
    const Vec3 tf(1.0, 0.3, 1.2);
    const auto r = ffplan::plan_numeric(p, Vec3(0.2, -0.5, 0.6), tf, 5.0);
    INFO(r.message());
    REQUIRE(r.ok());
    const CvodeCheck k = cvode_check(p, r.value);
    REQUIRE(k.max_error < 1e-8);
    REQUIRE(std::abs(k.theta0_final - tf(0)) < 1e-8);
  }
}

TEST_CASE("general plan: a goal with the same (u, v, w) on another solution gives GoalOnOtherSheet",
          "[general][planner][errors]") {
  const Case c = cases()[0];
  Goal g;
  const GPlan pl = plan_of(c, &g);
  const Vec3 tf = g.theta_fin;
  // Independent inverse kinematics of the virtual manipulator (g from the docs' closed forms): for theta2 given,
  // g0 e^{i th0} + g1 e^{i th1} = Z - g2 e^{i th2} (two elbows), plus lattice shifts of th0, th1; u = e . theta.
  const Params& p = c.p;
  const double m0 = p.m(0), m1 = p.m(1), m2 = p.m(2), M = m0 + m1 + m2;
  const double A = p.l(1) * (m1 + m2) + p.r(1) * m2, C = m1 * p.r(1) + m0 * (p.l(1) + p.r(1));
  const double g0 = m0 * p.r(0) * std::sqrt(A / (M * C)), g1 = std::sqrt(A * C / M), g2 = m2 * p.l(2) * std::sqrt(C / (M * A));
  const Mat3 K = ke_matrix_ad(p, tf);  // d_kk are the diagonal of the KE matrix
  const Vec3 e(K(0, 0) - g0 * g0, K(1, 1) - g1 * g1, K(2, 2) - g2 * g2);
  const double Zx = g0 * std::cos(tf(0)) + g1 * std::cos(tf(1)) + g2 * std::cos(tf(2));
  const double Zy = g0 * std::sin(tf(0)) + g1 * std::sin(tf(1)) + g2 * std::sin(tf(2));
  const double uf = e.dot(tf);
  auto detc = [&](const Vec3& th) {  // det d(u, X, Y)/dtheta
    Mat3 J;
    for (int k = 0; k < 3; ++k) {
      const double gk = k == 0 ? g0 : (k == 1 ? g1 : g2);
      J(0, k) = e(k);
      J(1, k) = -gk * std::sin(th(k));
      J(2, k) = gk * std::cos(th(k));
    }
    return J.determinant();
  };
  auto branch = [&](double th2, int br, int n0, int n1, Vec3& th) {
    const double X = Zx - g2 * std::cos(th2), Y = Zy - g2 * std::sin(th2), r = std::hypot(X, Y);
    const double ca = (r * r + g0 * g0 - g1 * g1) / (2 * g0 * r);
    if (std::abs(ca) > 1) return kNaN;
    const double th0 = std::atan2(Y, X) + br * std::acos(ca);
    th << th0 + 2 * kPi * n0, std::atan2(Y - g0 * std::sin(th0), X - g0 * std::cos(th0)) + 2 * kPi * n1, th2;
    return e.dot(th) - uf;
  };
  bool found = false;
  Vec3 alt;
  for (int br = -1; br <= 1 && !found; br += 2)
    for (int n0 = -2; n0 <= 2 && !found; ++n0)
      for (int n1 = -2; n1 <= 2 && !found; ++n1) {
        Vec3 th;
        double a = -4 * kPi, fa = branch(a, br, n0, n1, th);
        for (int i = 1; i <= 8000 && !found; ++i) {
          const double b = -4 * kPi + 8 * kPi * i / 8000, fb = branch(b, br, n0, n1, th);
          if (std::isfinite(fa) && std::isfinite(fb) && fa * fb < 0) {
            double lo = a, hi = b, flo = fa;
            for (int it = 0; it < 200; ++it) {
              const double m = (lo + hi) / 2, fm = branch(m, br, n0, n1, th);
              if (fm * flo > 0) { lo = m; flo = fm; } else hi = m;
            }
            branch(lo, br, n0, n1, th);
            if (detc(th) * detc(tf) > 0 && (th - tf).cwiseAbs().maxCoeff() > 1e-2) {
              alt = th;
              found = true;
            }
          }
          a = b;
          fa = fb;
        }
      }
  REQUIRE(found);
  ffplan::GeneralDiagnostics<double> diag;
  const double b4_alt = g.b4;
  const auto r = ffplan::plan_general_with_shape(c.p, c.th_in, alt, kT, &b4_alt, 1, 0, &diag);
  REQUIRE(r.code() == ErrorCode::GoalOnOtherSheet);
  REQUIRE(!r.value.valid);  // a failed Result carries no plan; the diagnostics say how far off it ended
  REQUIRE(diag.end_mismatch > 1e-2);
  // Sanity: the plan to the original goal exists and ends there.
  REQUIRE(pl.end_mismatch < 1e-10);
}

TEST_CASE("general planner: every error path", "[general][errors]") {
  const Params p = table1_r0(0.5);
  const Goal g = middle_goal(p, kThetaIn, 60 * kDeg, 70 * kDeg);
  const Vec3& tf = g.theta_fin;
  auto code = [&](const Params& pp, const Vec3& a, const Vec3& b, double T, double b4, int turns = 0) {
    return ffplan::plan_general(pp, a, b, T, b4, turns).code();
  };
  REQUIRE(code(p, kThetaIn, tf, kT, g.b4) == ErrorCode::Ok);
  Params bad = p;
  bad.m(0) = -1;
  REQUIRE(code(bad, kThetaIn, tf, kT, 0) == ErrorCode::MassNotPositive);
  Params degen = p;
  degen.l(1) = 0;
  degen.r(1) = 0;
  REQUIRE(code(degen, kThetaIn, tf, kT, 0) == ErrorCode::DegenerateCoupling);
  REQUIRE(code(p, kThetaIn, tf, 0.0, 0) == ErrorCode::DurationInvalid);
  REQUIRE(code(p, kThetaIn, tf, kNaN, 0) == ErrorCode::DurationInvalid);
  REQUIRE(code(p, kThetaIn, tf, 1e10, 0) == ErrorCode::DurationInvalid);
  REQUIRE(code(p, Vec3(kNaN, 0, 0), tf, kT, 0) == ErrorCode::AngleNotFinite);
  REQUIRE(code(p, kThetaIn, Vec3(0, kInf, 0), kT, 0) == ErrorCode::AngleNotFinite);
  REQUIRE(code(p, Vec3(2e4, 0, 0), tf, kT, 0) == ErrorCode::AngleOutOfRange);
  REQUIRE(code(p, kThetaIn, tf, kT, kNaN) == ErrorCode::ShapeNotFinite);
  REQUIRE(code(p, kThetaIn, tf, kT, 0, 5000) == ErrorCode::AngleOutOfRange);
  const double zero[1] = {0};
  REQUIRE(ffplan::plan_general_with_shape(p, kThetaIn, tf, kT, zero, 0).code() == ErrorCode::DegreeInvalid);
  // Chart boundary: Z = 0 at the start (possible when rho_min = 0: Table 1 with r0 = 1.2 m).
  {
    const Params p12 = table1_r0(1.2);
    const auto c12 = ffplan::general_coefficients(p12);
    REQUIRE(c12.ok());
    REQUIRE(c12.value.rho_min == 0);
    const auto z0 = ffplan::general_inverse(c12.value, 0.3, 0.0, 0.0, Vec3(0.0, 2.0, 4.0));
    REQUIRE(z0.ok());
    REQUIRE(ffplan::general_z(c12.value, z0.value).norm() < 1e-12);  // the start really has Z = 0
    REQUIRE(code(p12, z0.value, Vec3(0.1, 0.5, 0.9), kT, 0) == ErrorCode::ChartBoundary);
  }
  // A start on a fold: all links collinear.
  REQUIRE(code(p, Vec3(0.3, 0.3, 0.3), tf, kT, 0) == ErrorCode::SingularEndpoint);
  // Mirror image of the goal: det d(u,X,Y)/dtheta changes sign under theta -> -theta.
  REQUIRE(code(p, kThetaIn, -kThetaIn + Vec3(0.01, 0, 0), kT, 0) == ErrorCode::DifferentBranches);
  // arg Z does not move: the goal is the start with theta0 shifted by a full turn.
  REQUIRE(code(p, kThetaIn, kThetaIn + Vec3(2 * kPi, 0, 0), kT, 0) == ErrorCode::JointDoesNotMove);
  // v leaves the annulus: far outside the reachable set.
  {
    const auto r = ffplan::plan_general(p, kThetaIn, kThetaFinPaper, kT, 0.0);
    REQUIRE(r.code() == ErrorCode::HOutOfRange);
    REQUIRE(!(r.value.v_range.max < r.value.c.v_max() && r.value.v_range.min > r.value.c.v_min()));  // diagnostics
  }
  // Fold crossed: just below the reachable set (v stays in the annulus there, the sheet does not).
  {
    const auto R = ffplan::reachable_attitudes_general(p, kThetaIn, 60 * kDeg, 70 * kDeg);
    REQUIRE(R.ok());
    const auto& J = R.value.ok[0];
    bool saw_fold = false;
    for (int side = 0; side < 2; ++side) {
      const double x = side == 0 ? J.lo - 1e-3 : J.hi + 1e-3;
      if ((side == 0 ? J.at_lo.kind : J.at_hi.kind) != ffplan::GeneralLimit::Fold) continue;
      const auto B = ffplan::b4_interval_general(p, kThetaIn, Vec3(x, 60 * kDeg, 70 * kDeg));
      REQUIRE(B.ok());
      REQUIRE(!B.value.v_empty);
      REQUIRE(code(p, kThetaIn, Vec3(x, 60 * kDeg, 70 * kDeg), kT, (B.value.v_lo + B.value.v_hi) / 2) ==
              ErrorCode::SingularJacobian);
      saw_fold = true;
    }
    REQUIRE(saw_fold);
  }
  // evaluate_general
  const auto pl = ffplan::plan_general(p, kThetaIn, tf, kT, g.b4);
  REQUIRE(ffplan::evaluate_general(pl.value, kNaN).code() == ErrorCode::TimeNotFinite);
  REQUIRE(ffplan::evaluate_general(pl.value, kInf).code() == ErrorCode::TimeNotFinite);
  // reachability inputs
  const ffplan::B4Bounds<double> inverted{1.0, -1.0};
  REQUIRE(ffplan::b4_interval_general(p, kThetaIn, tf, inverted).code() == ErrorCode::BoundsInvalid);
  REQUIRE(ffplan::b4_interval_general(p, kThetaIn, tf, ffplan::B4Bounds<double>::unbounded(), 1).code() ==
          ErrorCode::OptionInvalid);
  REQUIRE(ffplan::b4_interval_general(bad, kThetaIn, tf).code() == ErrorCode::MassNotPositive);
  REQUIRE(ffplan::reachable_attitudes_general(p, kThetaIn, 0.1, 0.2, inverted).code() == ErrorCode::BoundsInvalid);
  REQUIRE(ffplan::reachable_attitudes_general(p, kThetaIn, 0.1, 0.2, ffplan::B4Bounds<double>::paper(), 3).code() ==
          ErrorCode::OptionInvalid);
  REQUIRE(ffplan::reachable_attitudes_general(degen, kThetaIn, 0.1, 0.2).code() == ErrorCode::DegenerateCoupling);
  REQUIRE(ffplan::reachable_attitudes_general(p, kThetaIn, kNaN, 0.2).code() == ErrorCode::AngleNotFinite);
  // plan_numeric
  ffplan::NumericOptions<double> o;
  REQUIRE(ffplan::plan_numeric(bad, kThetaIn, tf, kT).code() == ErrorCode::MassNotPositive);
  REQUIRE(ffplan::plan_numeric(p, kThetaIn, tf, -1.0).code() == ErrorCode::DurationInvalid);
  REQUIRE(ffplan::plan_numeric(p, Vec3(kNaN, 0, 0), tf, kT).code() == ErrorCode::AngleNotFinite);
  o.n_shape = 0;
  REQUIRE(ffplan::plan_numeric(p, kThetaIn, tf, kT, o).code() == ErrorCode::OptionInvalid);
  o = ffplan::NumericOptions<double>{};
  o.tolerance = 0;
  REQUIRE(ffplan::plan_numeric(p, kThetaIn, tf, kT, o).code() == ErrorCode::ToleranceInvalid);
  o = ffplan::NumericOptions<double>{};
  o.max_iterations = 1;
  REQUIRE(ffplan::plan_numeric(p, kThetaIn, kThetaFinPaper, kT, o).code() == ErrorCode::NoConvergence);
  REQUIRE(std::string(ffplan::to_string(ErrorCode::GoalOnOtherSheet)) == "GoalOnOtherSheet");
}
