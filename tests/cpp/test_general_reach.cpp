// reachable_attitudes_general (include/ffplan/general_reachability.hpp) against the previous implementation, kept
// as the reference in general_reach_reference.hpp: every probe plans the b4 fractions 1/2, 1/4, 3/4, 1/8, 7/8 of the
// exact v-slice with plan_general (passing if one passes), every component end is bisected 60 times. The current
// one plans one fraction per step, predicts fold ends and stops at kReachEndTolerance; it must find the same
// components, with the same limits, and the same ends to 1e-7 rad (the bracket is 1e-10 rad, but near a fold that
// the path touches the fold detection itself flickers over up to ~2e-8 rad, measured: there either answer is a
// change of the probe). The physics (inside passes, just outside fails) is checked in test_general_planner.cpp.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <ffplan/general_planner.hpp>

#include "general_reach_reference.hpp"
#include "support.hpp"

using namespace fftest;

TEST_CASE("reachable_attitudes_general: the same components, limits and ends as the previous implementation",
          "[general][reachability]") {
  Params p = Params::paper_example();
  p.r(0) = 0.5;  // Table 1 with the arm mounted 0.5 m off the spacecraft's CM
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> U(-kPi, kPi);
  int components = 0, ends = 0, ends_at_tol = 0;
  double worst = 0;
  for (int k = 0; k < 32; ++k) {
    Vec3 a(U(rng), U(rng), U(rng));
    double t1 = U(rng), t2 = U(rng);
    if (k == 0) {  // the paper's start and final joint angles
      a = Vec3(10, 40, 45) * kDeg;
      t1 = 60 * kDeg;
      t2 = 70 * kDeg;
    }
    INFO("case " << k << ": theta_in " << a.transpose() << ", theta1_fin " << t1 << ", theta2_fin " << t2);
    const auto ref = ffplan_ref::ref_reach(p, a, t1, t2);
    const auto got = ffplan::reachable_attitudes_general(p, a, t1, t2);
    REQUIRE(got.ok());
    const auto& R = got.value;
    REQUIRE(R.n_v == ref.n_v);
    REQUIRE(R.n == ref.n);
    REQUIRE(R.truncated == ref.truncated);
    for (int level = 0; level < 2; ++level) {
      const int n = level == 0 ? R.n_v : R.n;
      for (int i = 0; i < n; ++i) {
        const auto& J = level == 0 ? R.v[i] : R.ok[i];
        const auto& K = level == 0 ? ref.v[i] : ref.ok[i];
        INFO("level " << level << ", component " << i << ": (" << J.lo << ", " << J.hi << ") against (" << K.lo
                      << ", " << K.hi << ")");
        REQUIRE(J.at_lo.kind == K.at_lo.kind);
        REQUIRE(J.at_hi.kind == K.at_hi.kind);
        for (const double e : {std::fabs(J.lo - K.lo), std::fabs(J.hi - K.hi)}) {
          REQUIRE(e <= 1e-7);
          worst = std::max(worst, e);
          ++ends;
          if (e <= 2 * ffplan::kReachEndTolerance) ++ends_at_tol;
        }
        if (level == 1) ++components;
      }
    }
  }
  WARN(components << " checked components; " << ends_at_tol << " of " << ends
                  << " ends within 2 kReachEndTolerance of the reference, worst " << worst << " rad");
  REQUIRE(components >= 8);              // the comparison is not vacuous
  REQUIRE(ends_at_tol >= ends * 9 / 10);  // the 1e-7 slack is for the rare flickering end only
}
