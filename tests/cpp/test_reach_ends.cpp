// reachable_attitudes() (CM mount): its interval ends, found by tangent and chord steps on the concave b_4 window
// width, against (a) a brute force over b_4 with the planner itself (plan() decides |h| < 1 exactly from
// the h polynomial, a code path the interval search does not use) just inside and just outside each end,
// and (b) the previous search (golden section for the widest window, then bisection of {width > 0} from it),
// written out here, to 1e-9 rad.
#include <catch2/catch.hpp>

#include <random>

#include <ffplan/ffplan.hpp>

#include "support.hpp"

using namespace fftest;

namespace {
// The previous algorithm: golden-section maximum of the width, then bisection towards each end of [xa, xb].
std::pair<double, double> reference_ends(const Params& p, const Vec3& a, double th1, double th2,
                                         const ffplan::B4Bounds<double>& B, double xa, double xb) {
  const auto A = ffplan::affine_h(p, a, th1, th2).value;
  auto width = [&](double x) { return ffplan::detail::slice_width(A, x, B); };
  // a dense scan for the widest window (no golden section: the reference must not share the search)
  double xs = xa, best = -1e300;
  for (int i = 1; i < 4000; ++i) {
    const double x = xa + (xb - xa) * i / 4000.0;
    const double w = width(x);
    if (w > best) { best = w; xs = x; }
  }
  auto inside = [&](double x) { return width(x) > 0; };
  double lo = xs, out = xa, hi = xs, out2 = xb;
  for (int i = 0; i < 2000 && lo != out; ++i) {  // plain bisection to adjacent doubles
    const double m = lo + (out - lo) / 2;
    if (m == lo || m == out) break;
    (inside(m) ? lo : out) = m;
  }
  for (int i = 0; i < 2000 && hi != out2; ++i) {
    const double m = hi + (out2 - hi) / 2;
    if (m == hi || m == out2) break;
    (inside(m) ? hi : out2) = m;
  }
  return {lo, hi};
}

// Some b_4 within bounds plans the goal (theta0, th1, th2): a coarse grid over the bounds and a fine one about b_hint.
bool some_b4_plans(const Params& p, const Vec3& a, double x, double th1, double th2, double b_hint,
                   const ffplan::B4Bounds<double>& B) {
  const Vec3 g(x, th1, th2);
  for (int i = 0; i <= 4000; ++i) {
    const double b = B.lo + (B.hi - B.lo) * i / 4000.0;
    if (ffplan::plan(p, a, g, 10.0, b)) return true;
  }
  for (int i = -2000; i <= 2000; ++i) {
    const double b = b_hint + 1e-2 * i / 2000.0;
    if (b > B.lo && b < B.hi && ffplan::plan(p, a, g, 10.0, b)) return true;
  }
  return false;
}
}  // namespace

namespace {
// Random robots and goals with b4 within B: (a) and (b) below at each end of every reachable interval (the first 12).
// Returns how many intervals were checked; *bound_ends counts the ends where a b4 bound meets an h constraint.
int check_random_ends(const ffplan::B4Bounds<double>& B, int* bound_ends) {
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> U(-1, 1);
  int checked = 0;
  *bound_ends = 0;
  for (int k = 0; k < 40 && checked < 12; ++k) {
    Params p = Params::paper_example();
    p.m(0) *= 1 + 0.5 * U(rng);
    p.I(0) *= 1 + 0.5 * U(rng);
    p.l(2) *= 1 + 0.3 * U(rng);
    const Vec3 a(U(rng), U(rng) * 2, U(rng) * 2);
    const double th1 = a(1) + (k % 2 ? 1 : -1) * (0.2 + std::fabs(U(rng))), th2 = th1 + 0.1 + 2.9 * (0.5 + 0.5 * U(rng));
    const auto r = ffplan::reachable_attitudes(p, a, th1, th2, B);
    if (!r || r.value.empty) continue;
    const auto& R = r.value;
    INFO("case " << k << ", b4 in (" << B.lo << ", " << B.hi << "): (" << R.lo << ", " << R.hi << ")");
    // (a) brute force with the planner: reachable just inside each end, not just outside.
    const double d = 1e-5 * (R.hi - R.lo);
    CHECK(some_b4_plans(p, a, R.lo + d, th1, th2, R.at_lo.b4, B));
    CHECK(some_b4_plans(p, a, R.hi - d, th1, th2, R.at_hi.b4, B));
    CHECK_FALSE(some_b4_plans(p, a, R.lo - d, th1, th2, R.at_lo.b4, B));
    CHECK_FALSE(some_b4_plans(p, a, R.hi + d, th1, th2, R.at_hi.b4, B));
    // (b) the bisection reference on the same search range (the single-segment bound and h(w_mid) = +-1).
    const auto A = ffplan::affine_h(p, a, th1, th2).value;
    const double hx = A.hx(0.5), h0 = A.h0(0.5);
    double m1 = A.x_ref + (-ffplan::kHLimit - h0) / hx, m2 = A.x_ref + (ffplan::kHLimit - h0) / hx;
    if (m1 > m2) std::swap(m1, m2);
    const auto ref = reference_ends(p, a, th1, th2, B, std::max(R.bound_lo, m1), std::min(R.bound_hi, m2));
    CHECK(std::fabs(R.lo - ref.first) < 1e-9);
    CHECK(std::fabs(R.hi - ref.second) < 1e-9);
    for (const auto* e : {&R.at_lo, &R.at_hi}) {
      const auto is_bound = [](ffplan::Active k) { return k == ffplan::Active::B4Min || k == ffplan::Active::B4Max; };
      if (is_bound(e->lower.kind) != is_bound(e->upper.kind)) ++*bound_ends;
    }
    ++checked;
  }
  return checked;
}
}  // namespace

TEST_CASE("reachable_attitudes: ends agree with a brute force over b4 and with bisection, to 1e-9 rad", "[reach]") {
  int bound_ends = 0;
  REQUIRE(check_random_ends(ffplan::B4Bounds<double>::paper(), &bound_ends) >= 8);
}

TEST_CASE("reachable_attitudes: ends where a b4 bound meets an h constraint (inside the search range), to 1e-9 rad",
          "[reach]") {
  // With |b4| < 5 many ends are set by a b4 bound and h = +-1 at some w, not by h(w_mid) = +-1: the width's root
  // inside the search range (the tangent / chord search), not an end of it.
  int bound_ends = 0;
  REQUIRE(check_random_ends(ffplan::B4Bounds<double>{-5.0, 5.0}, &bound_ends) >= 8);
  CHECK(bound_ends >= 6);
}

TEST_CASE("reachable_attitudes: the paper's example, ends and active constraints", "[reach]") {
  const Params p = Params::paper_example();
  const Vec3 a = Vec3(10, 40, 45) * kDeg;
  const auto R = ffplan::reachable_attitudes(p, a, 60 * kDeg, 70 * kDeg).value;
  const auto ref = reference_ends(p, a, 60 * kDeg, 70 * kDeg, ffplan::B4Bounds<double>::paper(),
                                  std::max(R.bound_lo, -1e4), std::min(R.bound_hi, 1e4));
  CHECK(std::fabs(R.lo - ref.first) < 1e-9);
  CHECK(std::fabs(R.hi - ref.second) < 1e-9);
}
