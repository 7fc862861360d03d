// Exact reachability (reachability.hpp) against brute force: h(w) is rebuilt here independently
// (alpha from the first-principles kinetic energy, Eq. 25 written out, Eq. 30 solved as a dense
// Vandermonde system in the monomial basis, |h| sampled densely), and scanned on grids.
#include <catch2/catch.hpp>

#include <ffplan/ffplan.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;

namespace {

const Vec3 kIn = Vec3(10, 40, 45) * kDeg;
constexpr double kT = 10.0;

struct Alpha {
  double a0, a1, a2, a3;
};
Alpha alpha_fp(const Params& p) {
  const Mat3 K = ke_matrix_ad(p, Vec3(0.3, 0.2, 0.2));  // r0 = 0: K00 = a0, K11 = a1, K22 = a2, K12(c=1) = a3
  return {K(0, 0), K(1, 1), K(2, 2), K(1, 2)};
}

// Max |h| over the path, sampled at n points, for u(w) = sum_i b_i w^i of degree 3 + free.size(),
// the top coefficients given (monomial basis) and b_0..b_3 from Eq. 30 by dense LU.
double peak_h(const Params& p, const Vec3& a, const Vec3& g, const std::vector<double>& free, int n = 4001) {
  const Alpha al = alpha_fp(p);
  auto u = [&](const Vec3& th) { return al.a0 * th(0) + al.a2 * th(2) - al.a3 * std::sin(th(1) - th(2)); };
  auto v = [&](const Vec3& th) { return al.a1 + 2 * al.a3 * std::cos(th(1) - th(2)); };
  const double wi = a(1), wf = g(1);
  Eigen::Matrix4d M;
  M << 1, wi, wi * wi, wi * wi * wi, 1, wf, wf * wf, wf * wf * wf, 0, 1, 2 * wi, 3 * wi * wi, 0, 1, 2 * wf, 3 * wf * wf;
  Eigen::Vector4d rhs(u(a), u(g), -v(a), -v(g));
  for (size_t k = 0; k < free.size(); ++k) {
    const int e = 4 + int(k);
    rhs(0) -= free[k] * std::pow(wi, e);
    rhs(1) -= free[k] * std::pow(wf, e);
    rhs(2) -= free[k] * e * std::pow(wi, e - 1);
    rhs(3) -= free[k] * e * std::pow(wf, e - 1);
  }
  const Eigen::Vector4d b = M.partialPivLu().solve(rhs);
  double peak = 0;
  for (int i = 0; i < n; ++i) {
    const double w = wi + (wf - wi) * i / (n - 1);
    double du = b(1) + 2 * b(2) * w + 3 * b(3) * w * w;
    for (size_t k = 0; k < free.size(); ++k) du += (4 + int(k)) * free[k] * std::pow(w, 3 + int(k));
    peak = std::max(peak, std::fabs((-du - al.a1) / (2 * al.a3)));  // Eq. 31 with v = -u'(w)
  }
  return peak;
}

Vec3 goal(double th0_deg) { return Vec3(th0_deg * kDeg, 60 * kDeg, 70 * kDeg); }

}  // namespace

TEST_CASE("b4_interval matches a brute-force scan of b4 (paper example, theta0_fin = -45 deg)", "[reach]") {
  const Params p = Params::paper_example();
  const auto r = ffplan::b4_interval(p, kIn, goal(-45));
  REQUIRE(r.ok());
  REQUIRE_FALSE(r.value.empty);
  double lo = 1e9, hi = -1e9;
  const double step = 0.05;
  for (double b4 = -150; b4 <= 150; b4 += step)
    if (peak_h(p, kIn, goal(-45), {b4}, 801) < 1) {
      lo = std::min(lo, b4);
      hi = std::max(hi, b4);
    }
  CHECK(r.value.lo == Approx(lo).margin(step));
  CHECK(r.value.hi == Approx(hi).margin(step));
  // Just inside is feasible, just outside is not (dense independent check).
  CHECK(peak_h(p, kIn, goal(-45), {r.value.lo + 1e-3}) < 1);
  CHECK(peak_h(p, kIn, goal(-45), {r.value.lo - 1e-3}) > 1);
  CHECK(peak_h(p, kIn, goal(-45), {r.value.hi - 1e-3}) < 1);
  CHECK(peak_h(p, kIn, goal(-45), {r.value.hi + 1e-3}) > 1);
  // The paper: b4 in (-108, 0) U (0, 110). Ours to the paper's integer precision:
  CHECK(r.value.lo == Approx(-109.0).margin(0.01));
  CHECK(r.value.hi == Approx(110.5).margin(0.01));
}

TEST_CASE("reachable_attitudes matches a brute-force (theta0_fin, b4) grid", "[reach]") {
  const Params p = Params::paper_example();
  for (const bool bounded : {true, false}) {
    const auto bounds = bounded ? ffplan::B4Bounds<double>::paper() : ffplan::B4Bounds<double>::unbounded();
    const auto r = ffplan::reachable_attitudes(p, kIn, 60 * kDeg, 70 * kDeg, bounds);
    REQUIRE(r.ok());
    REQUIRE_FALSE(r.value.empty);
    const double xs = 0.25, bs = 0.05;
    double lo = 1e9, hi = -1e9;
    for (double x = -100; x <= -20; x += xs)
      for (double b4 = -3; b4 <= 3; b4 += bs)  // the ends need b4 near 0.7 (bounds never bind here)
        if (peak_h(p, kIn, goal(x), {b4}, 401) < 1) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
          break;
        }
    CHECK(r.value.lo / kDeg == Approx(lo).margin(xs));
    CHECK(r.value.hi / kDeg == Approx(hi).margin(xs));
    // Inside the single-segment physical bound (docs/theory.md, Sec. 3).
    CHECK(r.value.lo > r.value.bound_lo);
    CHECK(r.value.hi < r.value.bound_hi);
    // The b4 reported at each end nearly reaches it: at 1e-6 rad inside, that b4's neighbourhood is feasible.
    for (const auto* e : {&r.value.at_lo, &r.value.at_hi}) {
      const double x = e->theta0 + (e == &r.value.at_lo ? 1e-6 : -1e-6);
      const auto bi = ffplan::b4_interval(p, kIn, Vec3(x, 60 * kDeg, 70 * kDeg), bounds);
      REQUIRE(bi.ok());
      CHECK_FALSE(bi.value.empty);
      CHECK(bi.value.contains(e->b4));
    }
  }
}

TEST_CASE("plans just inside each end verify with CVODE; just outside they are refused", "[reach][cvode]") {
  const Params p = Params::paper_example();
  const auto r = ffplan::reachable_attitudes(p, kIn, 60 * kDeg, 70 * kDeg);
  REQUIRE(r.ok());
  ffplan::VerifyOptions vo;
  vo.rtol = 1e-12;
  vo.atol = 1e-14;
  for (int end = 0; end < 2; ++end) {
    const double x = end == 0 ? r.value.lo : r.value.hi;
    const double inward = end == 0 ? 1 : -1;
    const Vec3 in_goal(x + inward * 1e-3, 60 * kDeg, 70 * kDeg), out_goal(x - inward * 1e-3, 60 * kDeg, 70 * kDeg);
    const auto pl = ffplan::plan_max_margin(p, kIn, in_goal, kT);
    REQUIRE(pl.ok());
    CHECK(peak_h(p, kIn, in_goal, {pl.value.b4()}) < 1);
    const auto v = ffplan::verify_attitude(pl.value, vo);
    REQUIRE(v.ok());
    CHECK(v.value.max_error < 1e-8);
    CHECK(std::fabs(v.value.theta0_final - in_goal(0)) < 1e-8);
    const auto refused = ffplan::plan_max_margin(p, kIn, out_goal, kT);
    CHECK(refused.code() == ffplan::ErrorCode::Unreachable);
    const auto bi = ffplan::b4_interval(p, kIn, out_goal);
    REQUIRE(bi.ok());
    CHECK(bi.value.empty);
    for (double b4 = -200; b4 <= 200; b4 += 0.5) CHECK_FALSE(ffplan::plan(p, kIn, out_goal, kT, b4).ok());
  }
}

TEST_CASE("the reported active constraints hold with equality at the ends", "[reach]") {
  const Params p = Params::paper_example();
  const auto r = ffplan::reachable_attitudes(p, kIn, 60 * kDeg, 70 * kDeg);
  REQUIRE(r.ok());
  for (const auto* e : {&r.value.at_lo, &r.value.at_hi}) {
    const auto pl = ffplan::cm_path_unchecked(p, kIn, Vec3(e->theta0, 60 * kDeg, 70 * kDeg), &e->b4, 1);
    REQUIRE(pl.ok());
    for (const auto* a : {&e->lower, &e->upper}) {
      REQUIRE((a->kind == ffplan::Active::HUpper || a->kind == ffplan::Active::HLower));
      const double s = (a->w - pl.value.w_in) / (pl.value.w_fin - pl.value.w_in);
      const double target = a->kind == ffplan::Active::HUpper ? 1.0 : -1.0;
      CHECK(pl.value.h_s(s) == Approx(target).margin(1e-6));
    }
  }
}

TEST_CASE("max_margin_b4: no b4 on a fine grid has a larger margin", "[reach]") {
  const Params p = Params::paper_example();
  for (double x : {-45.0, -60.0, -80.0}) {
    const auto m = ffplan::max_margin_b4(p, kIn, goal(x));
    REQUIRE(m.ok());
    CHECK(1 - peak_h(p, kIn, goal(x), {m.value.b4}) == Approx(m.value.margin).margin(1e-6));
    const auto bi = ffplan::b4_interval(p, kIn, goal(x)).value;
    for (int i = 1; i < 400; ++i) {
      const double b4 = bi.lo + (bi.hi - bi.lo) * i / 400.0;
      CHECK(1 - peak_h(p, kIn, goal(x), {b4}, 801) <= m.value.margin + 1e-6);
    }
  }
}

TEST_CASE("higher degree u(w): intervals grow with n, stay inside the physical bound, and are exact", "[reach][degree]") {
  const Params p = Params::paper_example();
  const auto unb = ffplan::B4Bounds<double>::unbounded();
  double prev_lo = 1e9, prev_hi = -1e9;
  double bound_lo = 0, bound_hi = 0;
  for (int n = 4; n <= 8; ++n) {
    const auto r = ffplan::reachable_attitudes_degree(p, kIn, 60 * kDeg, 70 * kDeg, n, unb);
    REQUIRE(r.ok());
    REQUIRE_FALSE(r.value.empty);
    CHECK(r.value.lo <= prev_lo + 1e-9);
    CHECK(r.value.hi >= prev_hi - 1e-9);
    CHECK(r.value.lo > r.value.bound_lo);
    CHECK(r.value.hi < r.value.bound_hi);
    prev_lo = r.value.lo;
    prev_hi = r.value.hi;
    bound_lo = r.value.bound_lo;
    bound_hi = r.value.bound_hi;
  }
  CHECK(prev_hi > -30 * kDeg);  // n = 8 reaches well past the quartic's -43 deg
  (void)bound_lo;
  (void)bound_hi;
  // Degree 5, independently: just inside the upper end a (b4, b5) in the monomial basis exists
  // (found from the library's shape, converted by the dense solve here), just outside none on a grid.
  const auto r5 = ffplan::reachable_attitudes_degree(p, kIn, 60 * kDeg, 70 * kDeg, 5, unb).value;
  const Vec3 in_goal(r5.hi - 2e-3, 60 * kDeg, 70 * kDeg), out_goal(r5.hi + 2e-3, 60 * kDeg, 70 * kDeg);
  const auto pl = ffplan::plan_max_margin(p, kIn, in_goal, kT, 5);
  REQUIRE(pl.ok());
  REQUIRE(pl.value.degree() == 5);
  // The plan's u(w) in powers of w: its b4, b5 are free coefficients of the monomial parametrisation.
  const double b4 = pl.value.b.c[4], b5 = pl.value.b.c[5];
  CHECK(peak_h(p, kIn, in_goal, {b4, b5}) < 1);
  const auto v = ffplan::verify_attitude(pl.value);
  REQUIRE(v.ok());
  CHECK(v.value.max_error < 1e-7);
  bool any = false;
  for (double c4 = b4 - 20; c4 <= b4 + 20 && !any; c4 += 0.25)
    for (double c5 = b5 - 20; c5 <= b5 + 20 && !any; c5 += 0.25) any = peak_h(p, kIn, out_goal, {c4, c5}, 201) < 1;
  CHECK_FALSE(any);
  CHECK(ffplan::plan_max_margin(p, kIn, out_goal, kT, 5).code() == ffplan::ErrorCode::Unreachable);
}

TEST_CASE("reachability errors", "[reach][errors]") {
  const Params p = Params::paper_example();
  const ffplan::B4Bounds<double> bad{5.0, -5.0};
  CHECK(ffplan::reachable_attitudes(p, kIn, 60 * kDeg, 70 * kDeg, bad).code() == ffplan::ErrorCode::BoundsInvalid);
  CHECK(ffplan::b4_interval(p, kIn, goal(-45), bad).code() == ffplan::ErrorCode::BoundsInvalid);
  const ffplan::B4Bounds<double> nanb{std::nan(""), 1.0};
  CHECK(ffplan::b4_interval(p, kIn, goal(-45), nanb).code() == ffplan::ErrorCode::BoundsInvalid);
  CHECK(ffplan::b4_interval(p, kIn, Vec3(std::nan(""), 1, 1.1)).code() == ffplan::ErrorCode::AngleNotFinite);
  CHECK(ffplan::reachable_attitudes(p, kIn, 40 * kDeg, 70 * kDeg).code() == ffplan::ErrorCode::JointDoesNotMove);
  CHECK(ffplan::reachable_attitudes(p, kIn, 60 * kDeg, 50 * kDeg).code() == ffplan::ErrorCode::DifferentBranches);
  CHECK(ffplan::reachable_attitudes_degree(p, kIn, 60 * kDeg, 70 * kDeg, 12).code() == ffplan::ErrorCode::DegreeInvalid);
  CHECK(ffplan::plan_max_margin(p, kIn, goal(-45), kT, 3).code() == ffplan::ErrorCode::DegreeInvalid);
  CHECK(ffplan::plan_max_margin(p, kIn, goal(-45), -1.0).code() == ffplan::ErrorCode::DurationInvalid);
  // A goal far outside: the exact answer says so, and no plan is returned.
  CHECK(ffplan::plan_max_margin(p, kIn, goal(90), kT).code() == ffplan::ErrorCode::Unreachable);
  Params off = p;
  off.r(0) = 0.5;
  CHECK(ffplan::reachable_attitudes(off, kIn, 60 * kDeg, 70 * kDeg).code() == ffplan::ErrorCode::MountNotAtCM);
}
