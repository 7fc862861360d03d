// The previous reachable_attitudes_general (before #15 item 3), kept as the reference of
// tests/cpp/test_general_reach.cpp and the baseline of bench/bench_core.cpp: every probe plans the b4 fractions 1/2,
// 1/4, 3/4, 1/8, 7/8 of the exact v-slice with plan_general (passing if one passes), and every component end is
// bisected 60 times (to the last bit). Slow by design; not part of the library.
#pragma once

#include <cmath>

#include <ffplan/general_planner.hpp>

namespace ffplan_ref {

struct RefProbe {
  bool ok = false;
  double dw = 0;
  ffplan::GeneralLimit why = ffplan::GeneralLimit::None;
};

// The previous detail::reach_probe.
inline RefProbe ref_probe(const ffplan::SystemParams<double>& p, const ffplan::Vector3<double>& th_in, double th1f,
                          double th2f, double x, int level) {
  namespace d = ffplan::detail;
  RefProbe r;
  const ffplan::Vector3<double> tf(x, th1f, th2f);
  const auto A = d::general_affine_h(p, th_in, tf);
  if (!A) {
    r.why = d::limit_of<double>(A.code());
    return r;
  }
  r.dw = A.value.w_fin - A.value.w_in;
  const auto b = d::b_slice(A.value, 0.0, ffplan::B4Bounds<double>::paper());
  if (!(b.mid_ok && b.L < b.U)) {
    r.why = d::limit_of_active(b.mid_ok ? b.aU : b.aL).kind;
    return r;
  }
  if (level == 0) {
    r.ok = true;
    return r;
  }
  const double fr[5] = {0.5, 0.25, 0.75, 0.125, 0.875};
  ffplan::ErrorCode first = ffplan::ErrorCode::Ok;
  for (int i = 0; i < 5; ++i) {
    const ffplan::ErrorCode e = ffplan::plan_general(p, th_in, tf, 1.0, b.L + (b.U - b.L) * fr[i]).code();
    if (e == ffplan::ErrorCode::Ok) {
      r.ok = true;
      return r;
    }
    if (i == 0) first = e;
  }
  r.why = d::limit_of<double>(first);
  return r;
}

// The previous reachable_attitudes_general (n_grid = 384, paper b4 bounds).
inline ffplan::GeneralReachability<double> ref_reach(const ffplan::SystemParams<double>& p,
                                                    const ffplan::Vector3<double>& th_in, double th1f, double th2f) {
  const auto c = ffplan::general_coefficients(p).value;
  ffplan::GeneralReachability<double> R;
  const int n_grid = 384;
  const double u_in = ffplan::general_forward(c, th_in)(0);
  const double x0 = (u_in - c.e1 * th1f - c.e2 * th2f) / c.e0;
  const double half = ffplan::pi<double>() * c.v_max() / c.e0 * 1.02;
  R.scan_lo = x0 - half;
  R.scan_hi = x0 + half;
  for (int level = 0; level < 2; ++level) {
    int& nI = level == 0 ? R.n_v : R.n;
    auto* I = level == 0 ? R.v : R.ok;
    auto xg = [&](int i) { return R.scan_lo + (R.scan_hi - R.scan_lo) * i / (n_grid - 1); };
    auto refine = [&](double in, double out, ffplan::GeneralLimitAt<double>& lim) {
      RefProbe pin = ref_probe(p, th_in, th1f, th2f, in, level), pout = ref_probe(p, th_in, th1f, th2f, out, level);
      for (int it = 0; it < 60; ++it) {
        const double m = in + (out - in) / 2;
        if (m == in || m == out) break;
        const RefProbe pm = ref_probe(p, th_in, th1f, th2f, m, level);
        if (pm.ok) {
          in = m;
          pin = pm;
        } else {
          out = m;
          pout = pm;
        }
      }
      lim.kind = std::fabs(pout.dw - pin.dw) > ffplan::pi<double>() ? ffplan::GeneralLimit::WBranch : pout.why;
      return in;
    };
    bool prev_ok = false;
    int start = -1;
    for (int i = 0; i <= n_grid; ++i) {
      bool ok = false;
      if (i < n_grid) {
        bool inside_v = level == 0;
        for (int j = 0; level == 1 && j < R.n_v; ++j) inside_v = inside_v || (xg(i) > R.v[j].lo && xg(i) < R.v[j].hi);
        ok = inside_v && ref_probe(p, th_in, th1f, th2f, xg(i), level).ok;
      }
      if (ok && !prev_ok) start = i;
      if (!ok && prev_ok) {
        if (nI == ffplan::kMaxReachIntervals) {
          R.truncated = true;
        } else {
          auto& J = I[nI++];
          J.lo = start > 0 ? refine(xg(start), xg(start - 1), J.at_lo) : xg(0);
          J.hi = i < n_grid ? refine(xg(i - 1), xg(i), J.at_hi) : xg(n_grid - 1);
        }
      }
      prev_ok = ok;
    }
  }
  return R;
}

}  // namespace ffplan_ref

