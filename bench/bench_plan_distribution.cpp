// Distribution of plan() run time over random feasible goals (issue 14, item 4): so that a worst-case time budget
// can be set. Not a test: nothing here asserts a time.
//
// Goals: the paper's start (10, 40, 45) deg, T = 10 s; theta_1_fin - theta_1_in uniform in [10, 120] deg (either
// direction), theta_2_fin - theta_1_fin kept in the start's branch cell (uniform in (5, 175) deg), theta_0_fin uniform
// in the exact reachable interval (reachable_attitudes, b4 in [-100, 100]) shrunk by 1 % at each end, b4 the middle
// of that goal's feasible b4 interval (b4_interval): every goal plans. Each goal is timed 5 times (single calls,
// steady_clock); the per-goal minimum is the algorithmic cost, the raw samples include preemption. The baseline,
// measured in the same run, is one evaluate() of the paper's plan; times are also printed as multiples of it.
// The same goals through the front door (plan(Model, PlanRequest::with_b4)) and with b4 by maximum margin.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <ffplan/ffplan.hpp>

using namespace ffplan;
using Clock = std::chrono::steady_clock;

static volatile double g_sink = 0;

static double ns_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::nano>(Clock::now() - t0).count();
}

static double pct(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

static void report(const char* what, const std::vector<double>& per_goal_min, const std::vector<double>& raw, double base) {
  const double med = pct(per_goal_min, 0.5), p99 = pct(per_goal_min, 0.99), mx = pct(per_goal_min, 1.0);
  std::printf("%-34s median %8.0f ns  p99 %8.0f ns  max %8.0f ns  | raw single calls: p99 %8.0f ns  max %9.0f ns"
              "  | in evaluate() units: median %.1f  p99 %.1f  max %.1f\n",
              what, med, p99, mx, pct(raw, 0.99), pct(raw, 1.0), med / base, p99 / base, mx / base);
}

int main(int argc, char** argv) {
  const int n_goals = argc > 1 ? std::atoi(argv[1]) : 10000;
  const double d = pi<double>() / 180;
  const SystemParams<double> p = SystemParams<double>::paper_example();
  const Vector3<double> a(10 * d, 40 * d, 45 * d);
  const double T = 10;
  std::mt19937_64 rng(20260214);
  std::uniform_real_distribution<double> U(0, 1);
  struct Goal {
    Vector3<double> g;
    double b4;
  };
  std::vector<Goal> goals;
  int tries = 0;
  while (int(goals.size()) < n_goals && tries < 50 * n_goals) {
    ++tries;
    const double d1 = (10 + 110 * U(rng)) * d * (U(rng) < 0.5 ? -1 : 1);
    const double th1 = a(1) + d1, th2 = th1 + (5 + 170 * U(rng)) * d;
    const auto R = reachable_attitudes(p, a, th1, th2);
    if (!R || R.value.empty) continue;
    const double w = R.value.hi - R.value.lo;
    const Vector3<double> g(R.value.lo + w * (0.01 + 0.98 * U(rng)), th1, th2);
    const auto I = b4_interval(p, a, g);
    if (!I || I.value.empty) continue;
    const double lo = std::isfinite(I.value.lo) ? I.value.lo : I.value.hi - 200;
    const double hi = std::isfinite(I.value.hi) ? I.value.hi : I.value.lo + 200;
    const double b4 = (lo + hi) / 2;
    if (!plan(p, a, g, T, b4)) continue;
    goals.push_back({g, b4});
  }
  std::printf("plan() run time over %zu random feasible goals (%d candidates drawn; g++ -O3 -DNDEBUG, this host)\n",
              goals.size(), tries);

  // Baseline: one evaluate() of the paper's plan (median of many single calls).
  const Plan<double> paper = plan(p, a, Vector3<double>(-45 * d, 60 * d, 70 * d), T, 1.0).value;
  std::vector<double> eb;
  for (int i = 0; i < 20000; ++i) {
    const auto t0 = Clock::now();
    g_sink = g_sink + evaluate(paper, 0.0005 * i).value.tau(0);
    eb.push_back(ns_since(t0));
  }
  const double base = pct(eb, 0.5);
  std::vector<double> ob;  // the cost of the timing itself (two steady_clock reads), included in every number
  for (int i = 0; i < 20000; ++i) {
    const auto t0 = Clock::now();
    ob.push_back(ns_since(t0));
  }
  std::printf("baseline: evaluate() median %.0f ns per call; an empty timed call: median %.0f ns\n", base, pct(ob, 0.5));

  auto run = [&](const char* what, auto call) {
    std::vector<double> mins, raw;
    for (const Goal& G : goals) {
      double m = 1e300;
      for (int r = 0; r < 5; ++r) {
        const auto t0 = Clock::now();
        g_sink = g_sink + call(G);
        const double t = ns_since(t0);
        raw.push_back(t);
        m = std::min(m, t);
      }
      mins.push_back(m);
    }
    report(what, mins, raw, base);
  };
  run("plan() (quartic, given b4)", [&](const Goal& G) { return plan(p, a, G.g, T, G.b4).value.h_range.max; });
  const Model<double> model = make_model(p).value;
  run("front door plan(Model, with_b4)", [&](const Goal& G) {
    return plan(model, PlanRequest<double>::with_b4(a, G.g, T, G.b4)).value.cm.h_range.max;
  });
  run("plan_max_margin() (degree 4)", [&](const Goal& G) { return plan_max_margin(p, a, G.g, T).value.h_range.max; });
  return 0;
}
