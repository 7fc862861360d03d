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

// detail::recheck_cannot_fail (the reachable set's probes skip the near-fold re-check of a knot interval where it
// proves that the re-check passes and does not lower the plan's fold distance) against brute force: each near-fold
// interval of plans inside, at and beyond the ends of the Table 1 (r0 = 0.5 m) component is continued on 512
// sub-points by Newton from its first knot. Wherever the proof holds for a floor, the brute-force continuation must
// solve every sub-point on the start's sheet, reach the next knot, and stay above that floor; it must not hold for
// the floor equal to the brute-force minimum; grazing intervals (found by the brute force) must not be certified.
TEST_CASE("recheck_cannot_fail: certified knot intervals pass a 512-point continuation above the floor",
          "[general][reachability]") {
  namespace d = ffplan::detail;
  Params p = Params::paper_example();
  p.r(0) = 0.5;
  const Vec3 a = Vec3(10, 40, 45) * kDeg;
  const double t1 = 60 * kDeg, t2 = 70 * kDeg;
  const auto R = ffplan::reachable_attitudes_general(p, a, t1, t2);
  REQUIRE(R.ok());
  REQUIRE(R.value.n == 1);
  const double lo = R.value.ok[0].lo, hi = R.value.ok[0].hi;
  const double h = 1.0 / (ffplan::kGeneralKnots - 1);
  int certified = 0, candidates = 0, grazing = 0;
  for (const double x : {lo + 1e-9, lo + 1e-6, lo + 1e-3, (lo + hi) / 2, hi - 1e-3, hi - 1e-6, hi - 1e-9, lo - 1e-6,
                         hi + 1e-6, lo - 1e-4, hi + 1e-4}) {
    const Vec3 tf(x, t1, t2);
    const auto A = d::general_affine_h(p, a, tf);
    REQUIRE(A.ok());
    const auto b = d::b_slice(A.value, 0.0, ffplan::B4Bounds<double>::paper());
    if (!(b.mid_ok && b.L < b.U)) continue;
    for (const double fr : d::kReachFractions) {
      ffplan::GeneralPlan<double> pl;
      const double b4 = b.L + (b.U - b.L) * fr;
      if (!d::general_setup(pl, p, a, tf, 1.0, &b4, 1, 0)) continue;
      // The knots by continuation (general_continue's first stage, without its re-check).
      ffplan::Vector3<double> uvw[ffplan::kGeneralKnots];
      for (int i = 0; i < ffplan::kGeneralKnots; ++i) {
        const double s = i * h;
        uvw[i] = ffplan::Vector3<double>(pl.g_s(s), pl.v_s(s), pl.w_in + (pl.w_fin - pl.w_in) * s);
      }
      if (!ffplan::general_track_path(pl.c, uvw, ffplan::kGeneralKnots, pl.theta_in, pl.knots)) continue;
      for (int k = 0; k + 1 < ffplan::kGeneralKnots; ++k) {
        if (std::min(ffplan::general_fold_distance(pl.c, pl.knots[k]),
                     ffplan::general_fold_distance(pl.c, pl.knots[k + 1])) >= ffplan::kFoldRefineBelow)
          continue;
        ++candidates;
        // Brute force: 512 sub-points, each from the previous one.
        bool ok = true;
        double fd_min = 1;
        Vec3 th = pl.knots[k];
        for (int j = 1; j <= 512 && ok; ++j) {
          const double s = (k + j / 512.0) * h;
          const auto sol = ffplan::general_inverse(pl.c, pl.g_s(s), pl.v_s(s), pl.w_in + (pl.w_fin - pl.w_in) * s, th);
          ok = sol.ok() && (ffplan::general_cartesian_jacobian(pl.c, sol.value).determinant() > 0 ? 1 : -1) == pl.det_sign;
          if (!ok) break;
          th = sol.value;
          fd_min = std::min(fd_min, ffplan::general_fold_distance(pl.c, th));
        }
        ok = ok && (th - pl.knots[k + 1]).cwiseAbs().maxCoeff() < 1e-8;
        if (!ok) ++grazing;
        for (const double floor : {0.0, 1e-4, 1e-3, 0.5 * fd_min}) {
          if (!d::recheck_cannot_fail(pl, k, floor)) continue;
          INFO("x " << x << ", fraction " << fr << ", interval " << k << ", floor " << floor);
          ++certified;
          REQUIRE(ok);
          REQUIRE(fd_min > floor);
        }
        if (ok) REQUIRE_FALSE(d::recheck_cannot_fail(pl, k, fd_min));
      }
    }
  }
  WARN(candidates << " near-fold intervals, " << grazing << " grazing (brute force), " << certified
                  << " (interval, floor) pairs certified");
  REQUIRE(grazing >= 1);                     // the proof met intervals where it must not hold
  REQUIRE(certified >= candidates);           // and holds for a good share of the others (4 floors each)
}
