// reachable_attitudes_general (include/ffplan/general_reachability.hpp) against the previous implementation, kept
// as the reference in general_reach_reference.hpp: every probe plans the b4 fractions 1/2, 1/4, 3/4, 1/8, 7/8 of the
// exact v-slice with plan_general (passing if one passes), every component end is bisected 60 times. The current
// one plans one fraction per step, predicts fold ends and stops at kReachEndTolerance; it must find the same
// components, with the same limits, and the same ends to 1e-7 rad (the bracket is 1e-10 rad, but near a fold that
// the path touches the fold detection itself flickers over up to ~2e-8 rad, measured: there either answer is a
// change of the probe). The physics (inside passes, just outside fails) is checked in test_general_planner.cpp.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include <Eigen/LU>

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

// The Newton inverse's two speed-ups, each meant to leave every result bit-identical: detail::lu3_solve (the reachable
// set's probes) against Eigen's PartialPivLU, and the skipped line-search trials (detail::TrialBound) against the
// previous Newton loop, written out here: every trial evaluated, Eigen's LU.
namespace {

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

// The previous general_inverse loop (default options), from a finite guess, v inside the annulus.
ffplan::Result<Vec3> ref_inverse(const ffplan::GeneralCoefficients<double>& c, double u, double v, double w, Vec3 th) {
  namespace d = ffplan::detail;
  const double rho = std::sqrt(v), su = std::fabs(c.e0) + std::fabs(c.e1) + std::fabs(c.e2), sz = c.rho_max;
  const ffplan::Vector2<double> zt(rho * std::cos(w), rho * std::sin(w));
  const ffplan::GeneralInverseOptions<double> opt;
  d::Trig3<double> tr = d::trig3(th);
  Vec3 r = d::inverse_residual(c, th, tr, u, zt, su, sz);
  double f = r.squaredNorm();
  using R = ffplan::Result<Vec3>;
  for (int it = 0; it < opt.max_iterations; ++it) {
    if (r.cwiseAbs().maxCoeff() <= opt.tolerance) return R{th, ffplan::Status::success()};
    Mat3 J = d::cartesian_jacobian_of(c, tr);
    J.row(0) /= su;
    J.row(1) /= sz;
    J.row(2) /= sz;
    if (!(d::inverse_condition_or_bound(J, ffplan::general_singular_tolerance<double>()) >
          ffplan::general_singular_tolerance<double>()))
      return R{{}, ffplan::Status::error(ffplan::ErrorCode::SingularJacobian, "singular")};
    Vec3 step = J.partialPivLu().solve(-r);
    const double sn = step.cwiseAbs().maxCoeff();
    if (!std::isfinite(sn)) return R{{}, ffplan::Status::error(ffplan::ErrorCode::SingularJacobian, "step")};
    if (sn > opt.max_step) step *= opt.max_step / sn;
    double lambda = 1;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      const Vec3 trial = th + lambda * step;
      const d::Trig3<double> tt = d::trig3(trial);
      const Vec3 rt = d::inverse_residual(c, trial, tt, u, zt, su, sz);
      const double ft = rt.squaredNorm();
      if (ft <= (1 - 1e-4 * lambda) * f || ft == 0) {
        th = trial;
        tr = tt;
        r = rt;
        f = ft;
        accepted = true;
        break;
      }
      lambda /= 2;
    }
    if (!accepted) {
      if (r.cwiseAbs().maxCoeff() <= 100 * opt.tolerance) return R{th, ffplan::Status::success()};
      return R{{}, ffplan::Status::error(ffplan::ErrorCode::NoConvergence, "stalled")};
    }
  }
  if (r.cwiseAbs().maxCoeff() <= opt.tolerance) return R{th, ffplan::Status::success()};
  return R{{}, ffplan::Status::error(ffplan::ErrorCode::NoConvergence, "iterations")};
}

}  // namespace

TEST_CASE("lu3_solve: bit-identical to Eigen's PartialPivLU", "[general][transform]") {
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0, 1);
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    Mat3 A;
    for (int i = 0; i < 9; ++i) A(i) = N(rng);
    if (k % 5 == 1) A.col(0) << 1, -1, 1;                   // ties for the first pivot
    if (k % 5 == 2) A.row(2) = A.row(0) * 0.5 + A.row(1);  // near-singular
    if (k % 5 == 3) A *= 1e-150;                           // tiny scale
    const Vec3 b(N(rng), N(rng), N(rng));
    const Vec3 x = ffplan::detail::lu3_solve(A, b);
    const Vec3 y = A.partialPivLu().solve(b);
    INFO("A =\n" << A << "\nb = " << b.transpose());
    REQUIRE(same_bits(x, y));
    ++checked;
  }
  REQUIRE(checked == 20000);
}

TEST_CASE("TrialBound: a true lower bound on the trial residual, and the Newton inverse bit-identical to the "
          "previous loop", "[general][transform]") {
  namespace d = ffplan::detail;
  Params p = Params::paper_example();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-kPi, kPi), S(0, 1);
  int proven = 0, failing_trials = 0, results = 0, failures = 0;
  for (int k = 0; k < 4000; ++k) {
    p.r(0) = 0.8 * S(rng);
    const auto c = ffplan::general_coefficients(p).value;
    const Vec3 th(U(rng), U(rng), U(rng));
    // A target inside the annulus: often beyond a fold from th (the Newton then crawls along it and fails).
    const double v = c.v_min() + (c.v_max() - c.v_min()) * (0.02 + 0.96 * S(rng)), w = U(rng);
    const double u = ffplan::general_forward(c, th)(0) + 0.5 * U(rng);
    // The bound at th, for the first Newton step, against the evaluated trials.
    const double su = std::fabs(c.e0) + std::fabs(c.e1) + std::fabs(c.e2), sz = c.rho_max;
    const ffplan::Vector2<double> zt(std::sqrt(v) * std::cos(w), std::sqrt(v) * std::sin(w));
    const d::Trig3<double> tr = d::trig3(th);
    const Vec3 r = d::inverse_residual(c, th, tr, u, zt, su, sz);
    Mat3 J = d::scaled_cartesian_jacobian(c, th);
    Vec3 step = J.partialPivLu().solve(-r);
    const double sn = step.cwiseAbs().maxCoeff();
    if (std::isfinite(sn)) {
      if (sn > 0.5) step *= 0.5 / sn;
      const d::TrialBound<double> B(c, th, tr, step, J, r, u, zt, su, sz);
      double lambda = 1;
      for (int ls = 0; ls < 40; ++ls, lambda /= 2) {
        const Vec3 trial = th + lambda * step;
        const Vec3 rt = d::inverse_residual(c, trial, d::trig3(trial), u, zt, su, sz);
        INFO("case " << k << ", lambda " << lambda);
        REQUIRE(B.lower(lambda) <= rt.norm());
        const bool fails = !(rt.squaredNorm() <= (1 - 1e-4 * lambda) * r.squaredNorm());
        if (fails) ++failing_trials;
        if (B.fails(lambda, r.squaredNorm())) {
          ++proven;
          REQUIRE(fails);
        }
      }
    }
    // The whole inverse from th, against the previous loop.
    const auto got = ffplan::general_inverse(c, u, v, w, th);
    const auto ref = ref_inverse(c, u, v, w, th);
    REQUIRE(got.ok() == ref.ok());
    if (got.ok()) {
      REQUIRE(same_bits(got.value, ref.value));
    } else {
      REQUIRE(got.code() == ref.code());
      ++failures;
    }
#ifndef __FMA__  // lu3_solve and Eigen's LU may contract a * b + c differently into FMAs
    const auto own = d::general_inverse_trig(c, u, v, w, th, static_cast<const d::Trig3<double>*>(nullptr),
                                             ffplan::GeneralInverseOptions<double>{},
                                             static_cast<d::Trig3<double>*>(nullptr), true);
    REQUIRE(own.ok() == ref.ok());
    if (own.ok()) REQUIRE(same_bits(own.value, ref.value));
#endif
    ++results;
  }
  WARN(results << " inverses (" << failures << " failing) bit-identical to the previous loop; " << proven << " of "
               << failing_trials << " failing first-step trials proven by the bound");
  REQUIRE(failures >= 100);                  // the crawling failures, where trials are skipped, are covered
  REQUIRE(proven >= failing_trials / 4);     // the bound is not vacuous
}
