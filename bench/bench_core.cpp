// ffplan C++ benchmarks. Each line prints the median time per call of ffplan's way and of a
// baseline measured in the same run (what a user would otherwise write), and their ratio.
// Not a test: nothing here asserts a time.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Dense>
#include <ffplan/ffplan.hpp>
#include <ffplan/limits.hpp>
#include <ffplan/time_optimal.hpp>
#include <ffplan/verify.hpp>

#include "../tests/cpp/general_reach_reference.hpp"  // the previous general-mount reachable set (row 8)

using namespace ffplan;
using Clock = std::chrono::steady_clock;

static volatile double g_sink = 0;  // keeps results alive

// Median over `reps` batches of the per-call time of f(), in seconds; each batch runs long enough.
template <class F>
double median_time(F f, int reps = 15) {
  int inner = 1;
  for (;;) {  // calibrate: a batch of at least ~2 ms
    const auto t0 = Clock::now();
    for (int i = 0; i < inner; ++i) f();
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (dt > 2e-3 || inner > (1 << 24)) break;
    inner *= 2;
  }
  std::vector<double> v;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < inner; ++i) f();
    v.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / inner);
  }
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

static void row(const char* what, double t_ffplan, const char* base, double t_base, const char* note = "") {
  auto fmt = [](double t, char* buf) {
    if (t < 1e-6) std::snprintf(buf, 32, "%8.1f ns", t * 1e9);
    else if (t < 1e-3) std::snprintf(buf, 32, "%8.2f us", t * 1e6);
    else std::snprintf(buf, 32, "%8.2f ms", t * 1e3);
  };
  char a[32], b[32];
  fmt(t_ffplan, a);
  fmt(t_base, b);
  std::printf("%-44s %s | %-38s %s | ratio %8.1fx %s\n", what, a, base, b, t_base / t_ffplan, note);
}

int main() {
  const double d = pi<double>() / 180;
  const SystemParams<double> p = SystemParams<double>::paper_example();
  const Vector3<double> a(10 * d, 40 * d, 45 * d), g(-45 * d, 60 * d, 70 * d);
  const double T = 10;
  std::printf("ffplan %s C++ benchmarks (median of 15 batches; ratio = baseline / ffplan)\n", FFPLAN_VERSION_STRING);
  std::printf("SUNDIALS %s from %s\n\n", SUNDIALS_VERSION, FFPLAN_BENCH_SUNDIALS_DIR);

  // 1. Plan construction with exact feasibility vs a straightforward dense solve of Eq. 30
  //    (4x4 Vandermonde system by LU) plus h' roots by the quadratic formula and end-point checks.
  const double t_plan = median_time([&] { g_sink = g_sink + plan(p, a, g, T, 1.0).value.h_range.min; });
  const auto naive_plan = [&] {
    const auto c = cm_coefficients(p).value;
    const Vector3<double> i = cm_forward(c, a), f = cm_forward(c, g);
    Eigen::Matrix4d M;
    Eigen::Vector4d rhs;
    const double wi = i(2), wf = f(2), b4 = 1.0;
    M << 1, wi, wi * wi, wi * wi * wi, 1, wf, wf * wf, wf * wf * wf, 0, 1, 2 * wi, 3 * wi * wi, 0, 1, 2 * wf, 3 * wf * wf;
    rhs << i(0) - b4 * std::pow(wi, 4), f(0) - b4 * std::pow(wf, 4), -i(1) - 4 * b4 * std::pow(wi, 3),
        -f(1) - 4 * b4 * std::pow(wf, 3);
    const Eigen::Vector4d b = M.partialPivLu().solve(rhs);
    // h(w) = (-(b1 + 2 b2 w + 3 b3 w^2 + 4 b4 w^3) - a1) / (2 a3); h'(w) = -(2 b2 + 6 b3 w + 12 b4 w^2) / (2 a3)
    const double A = 12 * b4, B = 6 * b(3), C = 2 * b(2);
    double hmin = 1e300;
    auto h = [&](double w) { return (-(b(1) + 2 * b(2) * w + 3 * b(3) * w * w + 4 * b4 * w * w * w) - c.alpha1) / (2 * c.alpha3); };
    hmin = std::min(h(wi), h(wf));
    const double disc = B * B - 4 * A * C;
    if (disc >= 0)
      for (double s : {-1.0, 1.0}) {
        const double w = (-B + s * std::sqrt(disc)) / (2 * A);
        if (w > std::min(wi, wf) && w < std::max(wi, wf)) hmin = std::min(hmin, h(w));
      }
    g_sink = g_sink + hmin;
  };
  const double t_naive_plan = median_time(naive_plan);
  row("plan() with exact feasibility", t_plan, "dense LU of Eq. 30 + quadratic roots", t_naive_plan,
      "(goal: < 1 us)");
  {  // the cost of each step of plan(), so that the slowest is visible
    const auto c = cm_coefficients(p).value;
    const Plan<double> pl0 = plan(p, a, g, T, 1.0).value;
    const double b4 = 1.0;
    const double t_val = median_time([&] { g_sink = g_sink + double(p.validate().ok()); });
    const double t_coef = median_time([&] { g_sink = g_sink + cm_coefficients(p).value.alpha3; });
    const double t_fwd = median_time([&] { g_sink = g_sink + cm_forward(c, a)(0) + cm_forward(c, g)(0); });
    const double t_herm = median_time([&] {
      const double dw = pl0.w_fin - pl0.w_in, k2 = -2 * c.alpha3 * dw;
      g_sink = g_sink + detail::g_in_s(detail::cm_dutilde(c, a, g), k2 * std::cos(a(1) - a(2)), k2 * std::cos(g(1) - g(2)),
                                       dw, &b4, 1).c[3];
    });
    const double t_range = median_time([&] { g_sink = g_sink + range_on(pl0.h_s, 0.0, 1.0).min; });
    const double t_mono = median_time([&] { g_sink = g_sink + pl0.g_s.compose_affine(-pl0.w_in / 0.35, 1 / 0.35).c[2]; });
    std::printf("    steps: validate %.0f ns, cm_coefficients (incl. validate) %.0f ns, 2 x cm_forward %.0f ns, "
                "Eq. 30 Hermite form %.0f ns, exact h range %.0f ns, b_i in powers of w %.0f ns\n",
                t_val * 1e9, t_coef * 1e9, t_fwd * 1e9, t_herm * 1e9, t_range * 1e9, t_mono * 1e9);
  }

  // 2. Evaluating theta, theta_dot, theta_ddot and tau at 1000 times vs central differences of
  //    the analytic angles (what one does without the chain rule).
  const Plan<double> pl = plan(p, a, g, T, 1.0).value;
  const double t_eval = median_time([&] {
    double acc = 0;
    for (int k = 0; k < 1000; ++k) acc += evaluate(pl, T * k / 999.0).value.tau(0);
    g_sink = g_sink + acc;
  });
  const double t_fd = median_time([&] {
    double acc = 0;
    const double hstep = 1e-4;
    for (int k = 0; k < 1000; ++k) {
      const double t = T * k / 999.0;
      const Vector3<double> x0 = evaluate(pl, t - hstep).value.theta, x1 = evaluate(pl, t).value.theta,
                            x2 = evaluate(pl, t + hstep).value.theta;
      const Vector3<double> xd = (x2 - x0) / (2 * hstep), xdd = (x2 - 2 * x1 + x0) / (hstep * hstep);
      const Vector2<double> q(x1(1) - x1(0), x1(2) - x1(1)), qd(xd(1) - xd(0), xd(2) - xd(1)),
          qdd(xdd(1) - xdd(0), xdd(2) - xdd(1));
      acc += joint_torques(p, q, qd, qdd)(0);
    }
    g_sink = g_sink + acc;
  });
  row("evaluate() x1000 (analytic chain rule)", t_eval, "x1000 by central differences", t_fd);
  // cost of each step of one evaluation
  const double t_tau = median_time([&] {
    g_sink = g_sink + joint_torques(p, Vector2<double>(0.3, 0.2), Vector2<double>(0.1, 0.1), Vector2<double>(0.0, 0.1))(0);
  });
  std::printf("    of which joint_torques() (Eq. 1 with Christoffel C): %.1f ns per call\n", t_tau * 1e9);

  // 3. Exact reachable interval vs the paper's grid scan (theta0_fin over [-360, 360] deg, b4 over
  //    (-100, 100)), step 0.5 deg x 0.5.
  const double t_reach = median_time([&] { g_sink = g_sink + reachable_attitudes(p, a, 60 * d, 70 * d).value.lo; });
  double glo = 1e9, ghi = -1e9;
  const auto grid = [&] {
    glo = 1e9;
    ghi = -1e9;
    for (double x = -360; x <= 360; x += 0.5)
      for (double b4 = -100; b4 <= 100; b4 += 0.5)
        if (plan(p, a, Vector3<double>(x * d, 60 * d, 70 * d), T, b4)) {
          glo = std::min(glo, x);
          ghi = std::max(ghi, x);
          break;
        }
  };
  const double t_grid = median_time(grid, 3);
  const auto R = reachable_attitudes(p, a, 60 * d, 70 * d).value;
  char note[160];
  std::snprintf(note, sizeof note, "exact (%.4f, %.4f) deg, grid [%.1f, %.1f] deg", R.lo / d, R.hi / d, glo, ghi);
  row("reachable_attitudes() exact", t_reach, "grid scan 0.5 deg x 0.5 (1441x401)", t_grid, note);
  {  // the previous search on the same problem: golden section for the widest b4 window, bisection to each end
    const auto prev = [&] {
      const auto A = affine_h(p, a, 60 * d, 70 * d).value;
      const B4Bounds<double> B = B4Bounds<double>::paper();
      const double hx = A.hx(0.5), h0 = A.h0(0.5);
      double m1 = A.x_ref + (-kHLimit - h0) / hx, m2 = A.x_ref + (kHLimit - h0) / hx;
      if (m1 > m2) std::swap(m1, m2);
      const auto sb = detail::single_segment_bound(A);
      const double xa = std::max(sb.lo, m1), xb = std::min(sb.hi, m2);
      auto width = [&](double x) { return detail::slice_width(A, x, B); };
      auto inside = [&](double x) { return width(x) > 0; };
      const double xs = detail::golden_max(width, xa, xb);
      return std::make_pair(detail::bisect_boundary(inside, xs, xa), detail::bisect_boundary(inside, xs, xb));
    };
    const double t_prev = median_time([&] { g_sink = g_sink + prev().first; });
    const auto pe = prev();
    std::snprintf(note, sizeof note, "ends differ by %.1e, %.1e rad (goal: < 20 us)", std::fabs(pe.first - R.lo),
                  std::fabs(pe.second - R.hi));
    row("reachable_attitudes() exact", t_reach, "golden section + bisection (previous)", t_prev, note);
  }

  // 4. Exact b4 interval vs a scan of b4 over (-200, 200) step 0.01.
  const double t_bi = median_time([&] { g_sink = g_sink + b4_interval(p, a, g).value.lo; });
  double blo = 1e9, bhi = -1e9;
  const double t_bgrid = median_time(
      [&] {
        blo = 1e9;
        bhi = -1e9;
        for (double b4 = -200; b4 <= 200; b4 += 0.01)
          if (plan(p, a, g, T, b4)) {
            blo = std::min(blo, b4);
            bhi = std::max(bhi, b4);
          }
      },
      3);
  const auto BI = b4_interval(p, a, g).value;
  std::snprintf(note, sizeof note, "exact (%.4f, %.4f), grid [%.2f, %.2f]", BI.lo, BI.hi, blo, bhi);
  row("b4_interval() exact", t_bi, "grid scan step 0.01 (40001 plans)", t_bgrid, note);
  for (int n : {5, 7, 9}) {
    const double t_n = median_time(
        [&] { g_sink = g_sink + reachable_attitudes_degree(p, a, 60 * d, 70 * d, n, B4Bounds<double>::unbounded()).value.hi; }, 5);
    std::printf("    reachable_attitudes_degree(n = %d): %.2f ms per call\n", n, t_n * 1e3);
  }

  // 5. CVODE attitude verification (rtol 1e-10) vs fixed-step RK4 at a step giving a similar error.
  VerifyOptions vo;
  const auto chk = verify_attitude(pl, vo).value;
  const double t_cv = median_time([&] { g_sink = g_sink + verify_attitude(pl, vo).value.max_error; }, 5);
  const InertiaConstants<double> k = inertia_constants(p);
  auto f = [&](double t, double th0) {
    const auto s = evaluate(pl, t).value;
    return spacecraft_rate_absolute(k, Vector3<double>(th0, s.theta(1), s.theta(2)), s.theta_dot(1), s.theta_dot(2));
  };
  int nsteps = 250;
  double rk_err = 1;
  auto rk4 = [&](int n) {
    double y = pl.theta_in(0), t = 0, h = T / n, err = 0;
    for (int i = 0; i < n; ++i) {
      const double k1 = f(t, y), k2 = f(t + h / 2, y + h / 2 * k1), k3 = f(t + h / 2, y + h / 2 * k2), k4 = f(t + h, y + h * k3);
      y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      t += h;
      err = std::max(err, std::fabs(y - evaluate(pl, t).value.theta(0)));
    }
    return err;
  };
  while ((rk_err = rk4(nsteps)) > chk.max_error && nsteps < (1 << 20)) nsteps *= 2;
  const double t_rk = median_time([&] { g_sink = g_sink + rk4(nsteps); }, 5);
  std::snprintf(note, sizeof note, "CVODE %ld steps, %ld rhs, err %.1e; RK4 %d steps, err %.1e", chk.steps, chk.rhs_evals,
                chk.max_error, nsteps, rk_err);
  row("verify_attitude() CVODE Adams rtol 1e-10", t_cv, "fixed-step RK4, same error or better", t_rk, note);
  {  // the kept CVODE memory against a fresh one per call (context, memory, vectors made and freed each time)
    Verifier ver(vo);
    const double t_keep = median_time([&] { g_sink = g_sink + ver.verify(pl).value.max_error; }, 5);
    const double t_fresh = median_time([&] { g_sink = g_sink + Verifier(vo).verify(pl).value.max_error; }, 5);
    row("Verifier::verify() (CVODE memory kept)", t_keep, "a fresh Verifier per call (CVODE set-up)", t_fresh);
  }

  // 6. Time-optimal re-timing (TOPP-RA, 1001 knots) of the example's path under |tau| <= 1 N m, |q_dot| <= 0.5
  //    rad/s, against the closed-form minimum-duration quintic and against the path evaluations it needs
  //    (knot placement, knots, 3 certification points per interval: 8001 evaluate_path calls).
  //    toppra on the same path: bench/bench_limits.py.
  {
    static ToppWorkspace<double> ws;
    static RetimedPlan<Plan<double>> out;
    Limits<double> L;
    L.tau_max << 1, 1;
    L.q_dot_max << 0.5, 0.5;
    const double t_topp = median_time([&] { g_sink = g_sink + (retime_time_optimal(pl, L, ws, out).ok() ? out.T : 0.0); }, 7);
    const double t_md = median_time([&] { g_sink = g_sink + minimum_duration(pl, L).value.T; }, 7);
    const double t_path = median_time([&] {
      for (int i = 0; i < 8001; ++i) g_sink = g_sink + evaluate_path(pl, i / 8000.0).theta(0);
    }, 7);
    std::snprintf(note, sizeof note, "T = %.4f s time-optimal, %.4f s quintic", out.T, minimum_duration(pl, L).value.T);
    row("retime_time_optimal() 1001 knots", t_topp, "minimum_duration() (quintic, closed form)", t_md, note);
    row("retime_time_optimal() 1001 knots", t_topp, "8001 evaluate_path() calls", t_path);
  }

  // 7. A maneuver of several segments (maneuver.hpp): the paper's start, the arm back in its start pose
  //    (q1, q2) = (30, 5) deg, |q1|, |q2| <= 170 deg, final attitude 60 deg (3 segments), against a brute-force
  //    waypoint search: every waypoint pair on a 24 x 2 grid (theta1 over +-pi about the start, h = +-0.9),
  //    each segment's interval from reachable_attitudes() (exact), fewest segments first, up to 3.
  {
    const auto model = make_model(p).value;
    ManeuverRequest<double> rq;
    rq.theta_in = a;
    rq.theta_fin = Vector3<double>(60 * d, 90 * d, 95 * d);
    rq.q_lo << -170 * d, -170 * d;
    rq.q_hi << 170 * d, 170 * d;
    rq.max_segments = 8;
    const auto t_cold0 = Clock::now();
    const auto first = plan_maneuver(model, rq);
    const double t_cold = std::chrono::duration<double>(Clock::now() - t_cold0).count();
    const double t_warm = median_time([&] { g_sink = g_sink + plan_maneuver(model, rq).value.T; }, 7);
    auto brute = [&](int& n_found) {
      const int G = 24, NW = 2 * G;
      Vector3<double> wp[NW];
      for (int lev = 0; lev < 2; ++lev)
        for (int j = 0; j < G; ++j) {
          const double w = a(1) - pi<double>() + 2 * pi<double>() * j / (G - 1);
          const double q2 = std::acos(lev == 0 ? 0.9 : -0.9);
          wp[lev * G + j] = Vector3<double>(0, w, w + q2);
        }
      auto interval = [&](const Vector3<double>& x, const Vector3<double>& y, double& lo, double& hi) {
        const auto r = reachable_attitudes(p, x, y(1), y(2), B4Bounds<double>::unbounded());
        if (!r || r.value.empty) return false;
        lo = r.value.lo - x(0);
        hi = r.value.hi - x(0);
        return true;
      };
      const double target = rq.theta_fin(0) - a(0);
      Limits<double> lim;
      lim.q_lo = rq.q_lo;
      lim.q_hi = rq.q_hi;
      // A candidate chain counts only if its plans (each segment at the same place lam of its interval, b4 by
      // maximum margin) keep the joint ranges (check_joint_ranges).
      auto feasible = [&](const Vector3<double>* chain, int n) {
        double lo[3], hi[3], sl = 0, sh = 0;
        for (int i = 0; i < n; ++i) {
          if (!interval(chain[i], chain[i + 1], lo[i], hi[i])) return false;
          sl += lo[i];
          sh += hi[i];
        }
        if (!(sl < target && target < sh)) return false;
        const double lam = (target - sl) / (sh - sl);
        Vector3<double> cur = a;
        for (int i = 0; i < n; ++i) {
          Vector3<double> nxt = chain[i + 1];
          nxt(0) = i + 1 == n ? rq.theta_fin(0) : cur(0) + lo[i] + lam * (hi[i] - lo[i]);
          const auto pl = plan_max_margin(p, cur, nxt, 10.0);
          if (!pl || !check_joint_ranges(pl.value, lim)) return false;
          cur = pl.value.theta_fin;
        }
        return true;
      };
      n_found = 0;
      Vector3<double> chain[4] = {a, rq.theta_fin, rq.theta_fin, rq.theta_fin};
      if (feasible(chain, 1)) return (n_found = 1);
      for (int i = 0; i < NW; ++i) {
        chain[1] = wp[i];
        chain[2] = rq.theta_fin;
        if (feasible(chain, 2)) return (n_found = 2);
      }
      for (int i = 0; i < NW; ++i)
        for (int j = 0; j < NW; ++j) {
          if (i == j) continue;
          chain[1] = wp[i];
          chain[2] = wp[j];
          chain[3] = rq.theta_fin;
          if (feasible(chain, 3)) return (n_found = 3);
        }
      return 0;
    };
    int n_brute = 0;
    const auto t_b0 = Clock::now();
    brute(n_brute);
    const double t_brute = std::chrono::duration<double>(Clock::now() - t_b0).count();
    std::snprintf(note, sizeof note, "%d segments (brute force: %d); first call %.2f ms (mean(h) table cold)",
                  first.ok() ? first.value.n : 0, n_brute, t_cold * 1e3);
    row("plan_maneuver() to 60 deg, |q| <= 170 deg", t_warm, "brute-force waypoints, reachable_attitudes()", t_brute, note);
  }

  // 8. The general-mount reachable set (#15 item 3): Table 1 with r0 = 0.5 m, the paper's start, (60, 70) deg, against
  //    the previous search (tests/cpp/general_reach_reference.hpp: all five b4 fractions planned at every probe, every
  //    end bisected 60 times). Both run today's plan_general, so the ratio is the search's share only; the speed-up
  //    of plan_general itself (fold-distance bounds, shared sines) comes on top of it.
  {
    SystemParams<double> po = p;
    po.r(0) = 0.5;
    const auto R = reachable_attitudes_general(po, a, 60 * d, 70 * d).value;
    const double t_new = median_time([&] { g_sink = g_sink + reachable_attitudes_general(po, a, 60 * d, 70 * d).value.ok[0].lo; }, 5);
    const auto Q = ffplan_ref::ref_reach(po, a, 60 * d, 70 * d);
    const double t_old = median_time([&] { g_sink = g_sink + ffplan_ref::ref_reach(po, a, 60 * d, 70 * d).ok[0].lo; }, 3);
    double dmax = 0;
    for (int i = 0; i < R.n && i < Q.n; ++i) dmax = std::max({dmax, std::fabs(R.ok[i].lo - Q.ok[i].lo), std::fabs(R.ok[i].hi - Q.ok[i].hi)});
    std::snprintf(note, sizeof note, "(%.4f, %.4f) deg, %s / %s; %d / %d components, ends differ by %.1e rad (goal: < 20 ms)",
                  R.ok[0].lo / d, R.ok[0].hi / d, to_string(R.ok[0].at_lo.kind), to_string(R.ok[0].at_hi.kind), R.n, Q.n, dmax);
    row("reachable_attitudes_general() r0 = 0.5 m", t_new, "previous search (5 b4 per probe, 60 bisections)", t_old, note);
  }
  return 0;
}
