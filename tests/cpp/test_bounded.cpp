// Bounded work (issue #14, docs/flight.md "Every loop in the core and its cap"): the iteration caps are checked
// arguments, reached caps are error codes, and the loops whose caps are "proven" end well before them even on the
// inputs that drove the old caps (tiny path parameters, multiple roots, huge brackets). This translation unit defines
// FFPLAN_WORK_HOOK() to count iterations (as the fuzz target does), so the tests read the work each call took.
// Reference values: closed forms ((s / 10)^(1/3) for the quintic law near 0, its symmetry s(1 - tau) = 1 - s(tau),
// roots of polynomials built from their roots), never the code under test.
#include <cstdint>
namespace work {
inline std::uint64_t units = 0;
}
#define FFPLAN_WORK_HOOK() static_cast<void>(++work::units)

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <ffplan/ffplan.hpp>

#include "support.hpp"

using ffplan::ErrorCode;

namespace {
const fftest::Vec3 kStart(10 * fftest::kDeg, 40 * fftest::kDeg, 45 * fftest::kDeg);  // the paper's example
const fftest::Vec3 kGoal(-45 * fftest::kDeg, 60 * fftest::kDeg, 70 * fftest::kDeg);

template <class F>
std::uint64_t units_of(const F& f) {
  work::units = 0;
  f();
  return work::units;
}
}  // namespace

TEST_CASE("bounded: quintic_inverse is exact and quick for any s, also s near 0 and 1", "[bounded]") {
  std::uint64_t worst = 0;
  for (double s : {1e-300, 1e-200, 1e-100, 1e-60, 1e-30, 1e-10, 1e-3, 0.25, 0.5, 0.75, 1 - 1e-3, 1 - 1e-10}) {
    double tau = 0;
    const std::uint64_t n = units_of([&] { tau = ffplan::detail::quintic_inverse(s); });
    worst = n > worst ? n : worst;
    INFO("s = " << s << ": tau = " << tau << " after " << n << " iterations");
    if (s < 1e-10) {
      // s = 10 tau^3 (1 - 1.5 tau + 0.6 tau^2): tau = (s / 10)^(1/3) to relative 1e-3 at s = 1e-10 and exactly below
      CHECK(tau == Approx(std::cbrt(s / 10)).epsilon(1e-14 + 2 * std::cbrt(s / 10)));
    } else {
      double q[4];
      ffplan::QuinticTiming<double>::eval(tau, q);
      CHECK(q[0] == Approx(s).epsilon(1e-14));
      // symmetry of Eq. 17a's law: 1 - s is reached at 1 - tau
      CHECK(ffplan::detail::quintic_inverse(1 - s) == Approx(1 - tau).margin(1e-14));
    }
    CHECK(n <= 12);  // the old Newton from tau = s needed > 200 steps (its silent cap) below s ~ 1e-100
  }
  WARN("quintic_inverse: at most " << worst << " iterations over s in [1e-300, 1 - 1e-10]");
  CHECK(ffplan::detail::newton_bisect_cap<double>() == 37782);  // the number docs/flight.md gives
}

TEST_CASE("bounded: real_roots_in on multiple roots, clustered roots and huge brackets", "[bounded]") {
  using P = ffplan::Polynomial<double, ffplan::kPolyCap>;
  auto from_roots = [](std::initializer_list<double> r) {
    P p;
    p.n = 1;
    p.c[0] = 1;
    for (double x : r) {  // p <- p (x - r)
      P q;
      q.n = p.n + 1;
      for (int i = 0; i < q.n; ++i) q.c[i] = (i > 0 ? p.c[i - 1] : 0.0) - x * (i < p.n ? p.c[i] : 0.0);
      p = q;
    }
    return p;
  };
  double roots[ffplan::kPolyCap];
  std::uint64_t worst = 0;
  // (x - 0.3)^k, k odd: one root of multiplicity k (Newton converges only linearly there)
  for (int k = 1; k <= 11; k += 2) {
    P p;
    p.n = 1;
    p.c[0] = 1;
    for (int i = 0; i < k; ++i) {
      P q;
      q.n = p.n + 1;
      for (int m = 0; m < q.n; ++m) q.c[m] = (m > 0 ? p.c[m - 1] : 0.0) - 0.3 * (m < p.n ? p.c[m] : 0.0);
      p = q;
    }
    int nr = 0;
    const std::uint64_t n = units_of([&] { nr = ffplan::real_roots_in(p, 0.0, 1.0, roots); });
    worst = n > worst ? n : worst;
    INFO("(x - 0.3)^" << k << ": " << nr << " roots, " << n << " units");
    REQUIRE(nr >= 1);
    // a root of multiplicity k is determined only to about eps^(1/k) (p is flat there)
    CHECK(std::abs(roots[0] - 0.3) <= 4 * std::pow(std::numeric_limits<double>::epsilon(), 1.0 / k) + 1e-15);
    CHECK(n <= 3000);
  }
  // 11 clustered simple roots
  const P w = from_roots({0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99});
  int nr = 0;
  const std::uint64_t nw = units_of([&] { nr = ffplan::real_roots_in(w, 0.0, 1.0, roots); });
  REQUIRE(nr == 11);
  const double expect[11] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99};
  for (int i = 0; i < 11; ++i) CHECK(roots[i] == Approx(expect[i]).margin(1e-9));
  // huge bracket: a root at 1e-20 searched on (-1e300, 1e300), and a root at 1e250
  const P lin1 = from_roots({1e-20, 3.0, 5.0}), lin2 = from_roots({1e250});
  const std::uint64_t nh = units_of([&] {
    nr = ffplan::real_roots_in(lin1, -1e300, 1e300, roots);
  });
  REQUIRE(nr == 3);
  CHECK(roots[0] == Approx(1e-20).epsilon(1e-12));
  CHECK(roots[1] == Approx(3.0).epsilon(1e-14));
  CHECK(roots[2] == Approx(5.0).epsilon(1e-14));
  const std::uint64_t nh2 = units_of([&] { nr = ffplan::detail::bracketed_root(lin2, -1e308, 1e308, lin2(-1e308)) > 0; });
  CHECK(nr == 1);
  WARN("real_roots_in: (x - 0.3)^k at most " << worst << " units, 11 clustered roots " << nw << ", huge brackets " << nh
                                              << " and " << nh2);
  CHECK(nh + nh2 <= 6000);
}

TEST_CASE("bounded: time_at of the smoothed law ends on the bracket width", "[bounded]") {
  const auto p = fftest::Params::paper_example();
  const auto pl = ffplan::plan(p, kStart, kGoal, 10.0, 1.0).value;
  ffplan::Limits<double> lim;
  lim.tau_max << 1, 1;
  lim.q_dot_max << 0.5, 0.5;
  static ffplan::ToppWorkspace<double> ws;
  ffplan::RetimedPlan<ffplan::Plan<double>> rp;
  REQUIRE(ffplan::retime_smooth(pl, lim, ws, rp, 0.0).ok());
  for (double s : {1e-300, 1e-100, 1e-20, 1e-6, 0.5, 1 - 1e-12}) {
    double t = 0;
    const std::uint64_t n = units_of([&] { t = ffplan::time_at(rp.law, s); });
    INFO("s = " << s << ": t = " << t << ", " << n << " bisection steps");
    CHECK(n <= 55);
    CHECK(t >= 0.0);
    CHECK(t <= rp.T);
    // the time found: the law's s is within the bracket's resolution 4 eps T of it (s is monotone in t)
    const double tol = 8 * std::numeric_limits<double>::epsilon() * rp.T;
    CHECK(ffplan::law_at(rp.law, t > tol ? t - tol : 0.0).s <= s * (1 + 1e-12));
    CHECK(ffplan::law_at(rp.law, t + tol).s >= s * (1 - 1e-12));
  }
}

TEST_CASE("bounded: caps given by the caller are checked, never silently clamped", "[bounded]") {
  const auto p = fftest::Params::paper_example();
  const auto pl = ffplan::plan(p, kStart, kGoal, 10.0, 1.0).value;
  CHECK(ffplan::peaks(pl, 1).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::peaks(pl, -5).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::peaks(pl, ffplan::kMaxPeakSamples + 1).code() == ErrorCode::OptionInvalid);
  CHECK(std::string(ffplan::peaks(pl, 0).message()) == "n_samples must be in [2, 1000000]");
  CHECK(ffplan::peaks(ffplan::Plan<double>{}, 11).code() == ErrorCode::PlanInvalid);
  const auto pk = ffplan::peaks(pl, 2);
  REQUIRE(pk.ok());
  CHECK(units_of([&] { (void)ffplan::peaks(pl, 101); }) >= 101);  // one unit per sample at least
  // The numeric planner: max_iterations in [1, 1000].
  auto offset = p;
  offset.r(0) = 0.5;
  ffplan::NumericOptions<double> o;
  o.max_iterations = 1001;
  CHECK(ffplan::plan_numeric(offset, kStart, kGoal, 10.0, o).code() ==
        ErrorCode::ToleranceInvalid);
  o.max_iterations = 0;
  CHECK(ffplan::plan_numeric(offset, kStart, kGoal, 10.0, o).code() ==
        ErrorCode::ToleranceInvalid);
  o.max_iterations = 1000;
  const auto nr = ffplan::plan_numeric(offset, kStart, kGoal, 10.0, o);
  CHECK(nr.ok());
  const auto nd = ffplan::plan_numeric(offset, kStart, kGoal, 10.0);
  REQUIRE(nd.ok());
  CHECK(nr.value.iterations == nd.value.iterations);  // the cap is not what ends a converging solve
  // peaks_general: the same range
  CHECK(ffplan::peaks_general(nd.value, 1).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::peaks_general(nd.value, ffplan::kMaxPeakSamples + 1).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::peaks_general(nd.value, 3).ok());
}
