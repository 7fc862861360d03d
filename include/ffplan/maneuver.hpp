// ffplan: maneuvers of several rest-to-rest segments (CM mount, r0 = 0), reaching any final attitude
// with the arm back in a chosen pose, within joint-angle ranges.
//
// The structure used (Eqs. 7, 25, 31): with u~ = u + alpha1 w, du~/dw = -2 alpha3 h along any path, and
// Eq. 25a written in differences gives, for one segment from (w_a, q2_a) to (w_b, q2_b),
//   alpha0 d theta0 = -2 alpha3 dw mean(h) - (alpha1 + alpha2) dw - alpha2 d q2 - alpha3 d sin(q2),
// where mean(h) is the mean of h over s in [0, 1]. Neither the right-hand side nor the feasibility
// |h| < 1 involves theta0: a segment's attitude change lies in an interval that does not depend on the
// attitude at its start. For the paper's quartic, h(s) runs over all cubics with the end values
// h(0) = h_a, h(1) = h_b (theta0_fin and b4 are its two free coefficients, reachability.hpp), so the
// reachable set of mean(h) depends on (h_a, h_b) alone: it is read from reachable_attitudes() once per
// pair of end values. A waypoint's attitude is free, so the intervals of chained segments add
// (Minkowski sum of open intervals), and a goal is reachable through given waypoints iff its attitude
// change lies in the sum. A joint range on q2 is a band of h (exact: the band is mapped onto (-1, 1)
// affinely, which maps cubics to cubics); a range on q1 = theta1 - theta0 is checked densely on the final
// plans (check_joint_ranges, limits.hpp).
#pragma once

#include <cmath>
#include <limits>

#include "ffplan/limits.hpp"
#include "ffplan/model.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/reachability.hpp"

namespace ffplan {

/// Most segments a maneuver can have.
constexpr int kMaxSegments = 8;
/// Duration per unit of joint travel when no total T is given: the paper's example moves its joints by
/// |dq1| + |dq2| = 75 + 5 deg in 10 s.
constexpr double kManeuverPace = 10.0 / (80.0 * 3.141592653589793238462643383279502884 / 180.0);  // s/rad

/// A maneuver: up to kMaxSegments rest-to-rest plans, each starting where the previous one ends.
/// Plain data (no heap).
template <class Scalar>
struct Maneuver {
  bool valid = false;  ///< true once made by a planner (a default-constructed maneuver is not evaluable)
  int n = 0;                                    ///< number of segments
  Plan<Scalar> seg[kMaxSegments];               ///< the segments (CM quartic plans)
  Scalar t0[kMaxSegments + 1] = {};             ///< start time of each segment; t0[n] = T
  SystemParams<Scalar> params;                  ///< the robot the maneuver was planned for
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< start
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< where it ends (the goal + 2 pi turns)
  Scalar T = Scalar(0);                                 ///< total duration, sum of the segments' T
  int turns = 0;                                        ///< whole turns k added to the goal (wrap)
  int lower_bound_segments = 1;                         ///< no maneuver has fewer segments (see plan_maneuver)

  /// Configuration i (0: start, n: end).
  Vector3<Scalar> waypoint(int i) const {
    if (n < 1 || i <= 0) return theta_in;
    return i < n ? seg[i].theta_in : seg[n - 1].theta_fin;
  }
  /// Smallest margin min(1 - |h|) over the segments.
  Scalar margin() const {
    Scalar m = Scalar(1);
    for (int i = 0; i < n; ++i)
      if (seg[i].margin() < m) m = seg[i].margin();
    return m;
  }
};

/// A maneuver from given segments (each must start where the previous ends, within kGoalTolerance).
template <class Scalar>
Result<Maneuver<Scalar>> assemble_maneuver(const Plan<Scalar>* segs, int n, int lower_bound = 1, int turns = 0) {
  using M = Maneuver<Scalar>;
  if (n < 1 || n > kMaxSegments) return make_error<M>(ErrorCode::OptionInvalid, "a maneuver has 1 to 8 segments");
  M m;
  m.n = n;
  m.t0[0] = Scalar(0);
  for (int i = 0; i < n; ++i) {
    if (!segs[i].valid) return make_error<M>(ErrorCode::PlanInvalid, "a segment was not made by a planner", i);
    if (i > 0 && !((segs[i].theta_in - segs[i - 1].theta_fin).cwiseAbs().maxCoeff() <= Scalar(kGoalTolerance)))
      return make_error<M>(ErrorCode::OptionInvalid, "a segment does not start where the previous one ends", i);
    m.seg[i] = segs[i];
    m.t0[i + 1] = m.t0[i] + segs[i].T;
  }
  m.params = segs[0].params;
  m.theta_in = segs[0].theta_in;
  m.theta_fin = segs[n - 1].theta_fin;
  m.T = m.t0[n];
  m.turns = turns;
  m.lower_bound_segments = lower_bound;
  m.valid = true;
  return make_result(m);
}

/// State of a maneuver at time t (clamped to [0, T]); at rest at every junction.
template <class Scalar>
Result<PlanState<Scalar>> evaluate(const Maneuver<Scalar>& m, Scalar t) {
  using std::isfinite;
  if (!m.valid) return make_error<PlanState<Scalar>>(ErrorCode::PlanInvalid, "the maneuver was not made by a planner");
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  int i = 0;
  while (i + 1 < m.n && t >= m.t0[i + 1]) ++i;
  auto r = evaluate(m.seg[i], t - m.t0[i]);
  if (r) r.value.t = t < Scalar(0) ? Scalar(0) : (t > m.T ? m.T : t);
  return r;
}

/// What to plan: start and goal, joint ranges, segment budget, duration.
template <class Scalar>
struct ManeuverRequest {
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< start (theta0, theta1, theta2), rad
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< goal, rad
  /// Lower ends of the ranges of q1 = theta1 - theta0 and q2 = theta2 - theta1, rad (-inf: no bound).
  Vector2<Scalar> q_lo = Vector2<Scalar>::Constant(-std::numeric_limits<Scalar>::infinity());
  /// Upper ends of the ranges of q1 and q2, rad (+inf: no bound).
  Vector2<Scalar> q_hi = Vector2<Scalar>::Constant(std::numeric_limits<Scalar>::infinity());
  int max_segments = 4;  ///< 1..kMaxSegments
  bool wrap = true;      ///< the goal's attitude counts modulo 2 pi (theta_fin + 2 pi k (1, 1, 1))
  Scalar T = Scalar(0);  ///< total duration, s; <= 0: each segment at kManeuverPace per rad of joint travel
};

/// What plan_maneuver did.
template <class Scalar>
struct ManeuverReport {
  int lower_bound_segments = 1;  ///< fewer segments cannot reach the goal (any shape of u(w), any waypoints)
  int turns = 0;                 ///< whole turns k of the goal reached
  Scalar margin = 0;             ///< smallest min(1 - |h|) over the segments
  Scalar joint_travel = 0;       ///< sum over segments of |dq1| + |dq2| between their ends, rad
  Scalar lambda = 0;             ///< where in the summed interval the goal sits (0..1; 0.5: the middle)
  int candidates = 0;            ///< waypoint sequences built into plans and checked
  int rejected_q1 = 0;           ///< of them, refused by the dense check of the q1 range
};

namespace detail {

// mean(h) over s in [0, 1] of the quartic's h(s) (all cubics with these end values and |h| < 1):
// the open interval, from reachable_attitudes() on a segment with dw = 1 (the set depends on the end
// values alone, see the header comment; Eqs. 25a, 31).
template <class Scalar>
bool mean_h_interval_uncached(const SystemParams<Scalar>& p, const CmCoefficients<Scalar>& a, Scalar ha, Scalar hb,
                              Scalar& lo, Scalar& hi) {
  using std::acos;
  const Scalar pa = acos(ha), pb = acos(hb);
  const Vector3<Scalar> th_in(Scalar(0), Scalar(0), pa);
  const auto r = reachable_attitudes(p, th_in, Scalar(1), Scalar(1) + pb, B4Bounds<Scalar>::unbounded());
  if (!r || r.value.empty) return false;
  auto mean_of = [&](Scalar th0) {  // mean(h) = -du~ / (2 alpha3 dw), du~ from Eq. 25a in differences
    return -cm_dutilde(a, th_in, Vector3<Scalar>(th0, Scalar(1), Scalar(1) + pb)) / (Scalar(2) * a.alpha3);
  };
  lo = mean_of(r.value.hi);  // mean(h) decreases with theta0_fin (alpha0 > 0)
  hi = mean_of(r.value.lo);
  return lo < hi;
}

// The same through a small per-thread cache (fixed size, no heap): the set depends on (h_a, h_b) only and
// is symmetric in them (s -> 1 - s), so a map of maneuvers between the same arm poses computes it once.
template <class Scalar>
bool mean_h_interval(const SystemParams<Scalar>& p, const CmCoefficients<Scalar>& a, Scalar ha, Scalar hb,
                     Scalar& lo, Scalar& hi) {
  struct Entry {
    Scalar a = 2, b = 2, lo = 0, hi = 0;
    bool ok = false;
  };
  constexpr int kCache = 64;
  thread_local Entry cache[kCache];
  thread_local int next = 0;
  if (hb < ha) { const Scalar t = ha; ha = hb; hb = t; }
  for (int i = 0; i < kCache; ++i)
    if (cache[i].a == ha && cache[i].b == hb) {
      lo = cache[i].lo;
      hi = cache[i].hi;
      return cache[i].ok;
    }
  Entry e;
  e.a = ha;
  e.b = hb;
  e.ok = mean_h_interval_uncached(p, a, ha, hb, e.lo, e.hi);
  cache[next] = e;
  next = (next + 1) % kCache;
  lo = e.lo;
  hi = e.hi;
  return e.ok;
}

template <class Scalar>
struct MNode {
  Scalar w = 0, q2 = 0, q1 = 0;  ///< theta1; q2 = theta2 - theta1; q1 estimate (theta0 at interval centres)
  int hid = 0;                   ///< index of its h value in the table of mean(h) intervals
  Scalar sq2 = 0;                ///< sin(q2)
};

constexpr int kManeuverGrid = 24;                // q1 values per h level
constexpr int kManeuverLayer = 2 * kManeuverGrid;  // waypoint candidates per layer (two h levels)

template <class Scalar>
struct ManeuverSearch {
  CmCoefficients<Scalar> a{};
  Scalar mid = 0, half = 1;        // band of h allowed by the q2 range: (mid - half, mid + half)
  int sign = 1, turns = 0;         // branch of the start
  Scalar mlo[4][4] = {}, mhi[4][4] = {};  // mean(h) intervals between the h levels (band coordinates)
  bool mok[4][4] = {};
  int n = 1;                       // segments of the current search
  MNode<Scalar> start, goal;
  MNode<Scalar> wp[kMaxSegments][kManeuverLayer];  // candidates of waypoint 1..n-1

  const MNode<Scalar>& at(int layer, int idx) const { return layer == 0 ? start : (layer == n ? goal : wp[layer][idx]); }
  Scalar q2_of(Scalar hband) const {  // Eq. 26c on the start's branch
    using std::acos;
    return Scalar(sign) * acos(mid + half * hband) + Scalar(2) * pi<Scalar>() * Scalar(turns);
  }
  // The open interval of the attitude change of one segment x -> y (Eq. 25a with mean(h)).
  bool edge(const MNode<Scalar>& x, const MNode<Scalar>& y, Scalar& lo, Scalar& hi) const {
    using std::fabs;
    using std::sin;
    const Scalar dw = y.w - x.w;
    if (!(fabs(dw) >= Scalar(1e-3)) || !mok[x.hid][y.hid]) return false;
    const Scalar m0 = mid + half * mlo[x.hid][y.hid], m1 = mid + half * mhi[x.hid][y.hid];
    const Scalar base = -(a.alpha1 + a.alpha2) * dw - a.alpha2 * (y.q2 - x.q2) - a.alpha3 * (y.sq2 - x.sq2);
    const Scalar k = Scalar(-2) * a.alpha3 * dw;  // alpha0 d theta0 = k mean(h) + base
    const Scalar e0 = (k * m0 + base) / a.alpha0, e1 = (k * m1 + base) / a.alpha0;
    lo = e0 < e1 ? e0 : e1;
    hi = e0 < e1 ? e1 : e0;
    return true;
  }
  bool edge_at(int layer, const int* path, Scalar& lo, Scalar& hi) const {
    return edge(at(layer, path[layer]), at(layer + 1, path[layer + 1]), lo, hi);
  }
  // Sum of the intervals along a path (path[i]: candidate of waypoint i); false if an edge is invalid.
  bool sum(const int* path, Scalar& lo, Scalar& hi) const {
    lo = hi = Scalar(0);
    for (int i = 0; i < n; ++i) {
      Scalar l, h;
      if (!edge_at(i, path, l, h)) return false;
      lo += l;
      hi += h;
    }
    return true;
  }
  Scalar travel(const int* path) const {
    using std::fabs;
    Scalar t = 0;
    for (int i = 0; i < n; ++i) {
      const MNode<Scalar>&x = at(i, path[i]), &y = at(i + 1, path[i + 1]);
      t += fabs(y.q1 - x.q1) + fabs(y.q2 - x.q2);
    }
    return t;
  }
};

// Waypoints for n segments: the path maximising (dir = +1) the sum of the upper ends, or minimising
// (dir = -1) the sum of the lower ends (dynamic programming over the layers of candidates).
template <class Scalar>
bool best_path(const ManeuverSearch<Scalar>& S, int dir, int* path) {
  const int n = S.n;
  const Scalar ninf = -std::numeric_limits<Scalar>::infinity();
  Scalar best[kManeuverLayer], next[kManeuverLayer];
  int parent[kMaxSegments][kManeuverLayer];
  auto score = [&](const MNode<Scalar>& x, const MNode<Scalar>& y, Scalar& out) {
    Scalar lo, hi;
    if (!S.edge(x, y, lo, hi)) return false;
    out = dir > 0 ? hi : -lo;
    return true;
  };
  path[0] = 0;
  path[n] = 0;
  if (n == 1) {
    Scalar s;
    return score(S.start, S.goal, s);
  }
  for (int j = 0; j < kManeuverLayer; ++j) {
    Scalar s;
    best[j] = score(S.start, S.wp[1][j], s) ? s : ninf;
  }
  for (int layer = 2; layer < n; ++layer) {
    for (int j = 0; j < kManeuverLayer; ++j) {
      next[j] = ninf;
      for (int i = 0; i < kManeuverLayer; ++i) {
        Scalar s;
        if (best[i] == ninf || !score(S.wp[layer - 1][i], S.wp[layer][j], s)) continue;
        if (best[i] + s > next[j]) {
          next[j] = best[i] + s;
          parent[layer][j] = i;
        }
      }
    }
    for (int j = 0; j < kManeuverLayer; ++j) best[j] = next[j];
  }
  Scalar top = ninf;
  int arg = -1;
  for (int i = 0; i < kManeuverLayer; ++i) {
    Scalar s;
    if (best[i] == ninf || !score(S.wp[n - 1][i], S.goal, s)) continue;
    if (best[i] + s > top) {
      top = best[i] + s;
      arg = i;
    }
  }
  if (arg < 0) return false;
  path[n - 1] = arg;
  for (int layer = n - 1; layer >= 2; --layer) path[layer - 1] = parent[layer][path[layer]];
  return true;
}

// q1 = theta1 - theta0 of a plan on a uniform grid of the path (a quick screen; the chosen maneuver is
// checked by check_joint_ranges).
template <class Scalar>
bool q1_within(const Plan<Scalar>& pl, Scalar lo, Scalar hi, int n_samples) {
  for (int i = 0; i <= n_samples; ++i) {
    const PathPoint<Scalar> p = evaluate_path(pl, Scalar(i) / Scalar(n_samples));
    const Scalar q1 = p.theta(1) - p.theta(0);
    if (!(q1 >= lo && q1 <= hi)) return false;
  }
  return true;
}

// The b4 keeping h farthest inside the band (mid - half, mid + half): the least peak of |h - mid|.
template <class Scalar>
Result<Plan<Scalar>> band_segment(const SystemParams<Scalar>& p, const Vector3<Scalar>& a, const Vector3<Scalar>& b,
                                  Scalar T, Scalar mid) {
  const auto bi = b4_interval(p, a, b, B4Bounds<Scalar>::unbounded());
  if (!bi) return forward_error<Plan<Scalar>>(bi.status);
  if (bi.value.empty) return make_error<Plan<Scalar>>(ErrorCode::Unreachable, "no b4 keeps |h| < 1 for this segment");
  const auto A = affine_h(p, a, b(1), b(2));
  if (!A) return forward_error<Plan<Scalar>>(A.status);
  PlanPoly<Scalar> N = h_at(A.value, b(0));
  N.c[0] -= mid;
  const Scalar b4 = least_peak_b4(N, A.value.hb, bi.value.lo, bi.value.hi);
  return plan_with_shape(p, a, b, T, &b4, 1);
}

}  // namespace detail

/// Plans a maneuver of the fewest rest-to-rest segments (each the paper's quartic, Eqs. 28-31) from
/// rq.theta_in to rq.theta_fin (modulo 2 pi in attitude with rq.wrap), within the joint ranges, using at
/// most rq.max_segments segments. Among maneuvers with the fewest segments found, larger margin and then
/// shorter joint travel are preferred. The lower bound on the number of segments (reported with every
/// maneuver and every SegmentBudget refusal) holds for any waypoints and any shape of u(w): per
/// segment |alpha0 d theta0 + (alpha1 + alpha2) dw + alpha2 dq2 + alpha3 d sin q2| < 2 alpha3 |dw|, and
/// |dw| <= (alpha0 |range q1| + range of alpha2 q2 + alpha3 sin q2) / (alpha0 + alpha1 + alpha2 - 2 alpha3).
/// CM mount only (MethodInvalid for r0 > 0).
template <class Scalar>
Result<Maneuver<Scalar>> plan_maneuver(const Model<Scalar>& model, const ManeuverRequest<Scalar>& rq,
                                       ManeuverReport<Scalar>* report = nullptr) {
  using std::ceil;
  using std::cos;
  using std::fabs;
  using std::floor;
  using std::isfinite;
  using std::isnan;
  using std::sin;
  using M = Maneuver<Scalar>;
  ManeuverReport<Scalar> local;
  ManeuverReport<Scalar>& rep = report ? *report : local;
  rep = ManeuverReport<Scalar>{};
  if (model.mount != Mount::CenterOfMass)
    return make_error<M>(ErrorCode::MethodInvalid,
                         "maneuvers of several segments are planned for the CM mount (r0 = 0) only; for r0 > 0 plan "
                         "single segments with plan()");
  if (!model.has_alpha) return forward_error<M>(model.transform_status);
  if (rq.max_segments < 1 || rq.max_segments > kMaxSegments)
    return make_error<M>(ErrorCode::OptionInvalid, "max_segments must be between 1 and 8");
  if (isnan(rq.T) || !isfinite(rq.T) || (rq.T > Scalar(0) && !(rq.T >= Scalar(kMinDuration) && rq.T <= Scalar(kMaxDuration))))
    return make_error<M>(ErrorCode::DurationInvalid, "T must be in [1e-6, 1e9] s, or <= 0 for the example's pace");
  const Status si = check_angles(rq.theta_in);
  if (!si) return make_error<M>(si.code, "theta_in must be finite and within +-1e4 rad", si.index);
  const Status sf = check_angles(rq.theta_fin);
  if (!sf) return make_error<M>(sf.code, "theta_fin must be finite and within +-1e4 rad", sf.index);
  for (int j = 0; j < 2; ++j)
    if (isnan(rq.q_lo(j)) || isnan(rq.q_hi(j)) || !(rq.q_lo(j) < rq.q_hi(j)))
      return make_error<M>(ErrorCode::LimitsInvalid, j == 0 ? "q_range[0] (q1) must have lo < hi, neither NaN"
                                                            : "q_range[1] (q2) must have lo < hi, neither NaN", j);
  const Vector2<Scalar> qa = relative_angles(rq.theta_in), qb = relative_angles(rq.theta_fin);
  for (int j = 0; j < 2; ++j) {
    if (!(qa(j) >= rq.q_lo(j) && qa(j) <= rq.q_hi(j)))
      return make_error<M>(ErrorCode::GoalOutsideJointRange,
                           j == 0 ? "the start's q1 = theta1 - theta0 is outside its range"
                                  : "the start's q2 = theta2 - theta1 is outside its range", j);
    if (!(qb(j) >= rq.q_lo(j) && qb(j) <= rq.q_hi(j)))
      return make_error<M>(ErrorCode::GoalOutsideJointRange,
                           j == 0 ? "the goal's q1 = theta1 - theta0 is outside its range"
                                  : "the goal's q2 = theta2 - theta1 is outside its range", j);
  }
  const Branch br = branch_of(rq.theta_in);
  if (branch_of(rq.theta_fin) != br)
    return make_error<M>(ErrorCode::DifferentBranches,
                         "start and goal have q2 = theta2 - theta1 on different branches of the inverse (sign of sin q2 "
                         "or whole turns differ): no segment can cross a stretched or folded arm (|h| = 1)");
  const CmCoefficients<Scalar>& a = model.alpha;
  const Scalar two_pi = Scalar(2) * pi<Scalar>();

  detail::ManeuverSearch<Scalar> S;
  S.a = a;
  S.sign = br.sign;
  S.turns = br.turns;
  // The band of h from the q2 range on this branch (h = cos q2 is monotone on it; Eq. 31).
  {
    const Scalar base = two_pi * Scalar(br.turns);
    Scalar lo2 = br.sign > 0 ? base : base - pi<Scalar>(), hi2 = br.sign > 0 ? base + pi<Scalar>() : base;
    if (rq.q_lo(1) > lo2) lo2 = rq.q_lo(1);
    if (rq.q_hi(1) < hi2) hi2 = rq.q_hi(1);
    Scalar h1 = cos(lo2), h2 = cos(hi2);
    if (h1 > h2) { const Scalar t = h1; h1 = h2; h2 = t; }
    if (h1 < Scalar(-1)) h1 = Scalar(-1);
    if (h2 > Scalar(1)) h2 = Scalar(1);
    S.mid = (h1 + h2) / Scalar(2);
    S.half = (h2 - h1) / Scalar(2);
  }
  // h levels: start, goal, and two waypoint levels at +-0.9 of the band.
  const Scalar hl[4] = {(cos(qa(1)) - S.mid) / S.half, (cos(qb(1)) - S.mid) / S.half, Scalar(0.9), Scalar(-0.9)};
  for (int i = 0; i < 4; ++i)
    if (!(fabs(hl[i]) < Scalar(kHLimit)))
      return make_error<M>(ErrorCode::SingularEndpoint,
                           "the start or goal has q2 at the end of its range or the arm stretched or folded (|h| = 1)");
  // Segments run from the start (level 0) or a waypoint (2, 3) to a waypoint or the goal (1).
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      S.mok[i][j] = (i != 1 && j != 0) && detail::mean_h_interval(model.params, a, hl[i], hl[j], S.mlo[i][j], S.mhi[i][j]);

  // Waypoint candidates: two h levels, a grid of q1 values over the range. A waypoint's theta1 is placed
  // for its q1 assuming the attitude at the interval centres (which telescope: Eq. 25a) plus the layer's
  // share of the attitude the goal needs beyond them.
  const Scalar asum = a.alpha0 + a.alpha1 + a.alpha2;
  S.start = detail::MNode<Scalar>{rq.theta_in(1), qa(1), qa(0), 0, sin(qa(1))};
  const bool r1 = isfinite(rq.q_lo(0)) && isfinite(rq.q_hi(0));
  Scalar g_lo = r1 ? rq.q_lo(0) : qa(0) - pi<Scalar>(), g_hi = r1 ? rq.q_hi(0) : qa(0) + pi<Scalar>();
  // shift[layer]: the attitude at waypoint `layer` beyond what the interval centres give, rad.
  auto place = [&](int n, Scalar pad_frac, const Scalar* shift) {
    S.n = n;
    const Scalar pad = pad_frac * (g_hi - g_lo);
    for (int layer = 1; layer < n; ++layer)
      for (int lev = 0; lev < 2; ++lev)
        for (int j = 0; j < detail::kManeuverGrid; ++j) {
          const Scalar q1 = g_lo + pad + (g_hi - g_lo - Scalar(2) * pad) * Scalar(j) / Scalar(detail::kManeuverGrid - 1);
          const Scalar q2 = S.q2_of(hl[2 + lev]);
          const Scalar E = a.alpha2 * (q2 - qa(1)) + a.alpha3 * (sin(q2) - sin(qa(1)));
          const Scalar th0 = rq.theta_in(0) + shift[layer];
          const Scalar w = (a.alpha0 * (q1 + th0) + (a.alpha1 + a.alpha2) * rq.theta_in(1) - E) / asum;
          S.wp[layer][lev * detail::kManeuverGrid + j] = detail::MNode<Scalar>{w, q2, q1, 2 + lev, sin(q2)};
        }
  };
  auto theta0_predicted = [&](int layer, const detail::MNode<Scalar>& nd, const Scalar* shift) {
    const Scalar E = a.alpha2 * (nd.q2 - qa(1)) + a.alpha3 * (sin(nd.q2) - sin(qa(1)));
    return rq.theta_in(0) + shift[layer] - ((a.alpha1 + a.alpha2) * (nd.w - rq.theta_in(1)) + E) / a.alpha0;
  };

  // The lower bound (see above): |dw| per segment within the joint ranges.
  Scalar Wmax = std::numeric_limits<Scalar>::infinity();
  if (r1 && isfinite(rq.q_lo(1)) && isfinite(rq.q_hi(1))) {
    const int ns = 2048;
    const Scalar step = (rq.q_hi(1) - rq.q_lo(1)) / Scalar(ns);
    Scalar fmin = std::numeric_limits<Scalar>::infinity(), fmax = -fmin;
    for (int i = 0; i <= ns; ++i) {
      const Scalar q = rq.q_lo(1) + step * Scalar(i), f = a.alpha2 * q + a.alpha3 * sin(q);
      if (f < fmin) fmin = f;
      if (f > fmax) fmax = f;
    }
    const Scalar F = fmax - fmin + (a.alpha2 + a.alpha3) * step;  // + Lipschitz slack: an upper bound
    Wmax = (a.alpha0 * (rq.q_hi(0) - rq.q_lo(0)) + F) / (asum - Scalar(2) * a.alpha3);
  }
  auto D_of = [&](int k) {  // alpha0 (d theta0 - sum of the interval centres), Eq. 25a in differences
    const Scalar dth0 = rq.theta_fin(0) + two_pi * Scalar(k) - rq.theta_in(0);
    const Scalar dw = rq.theta_fin(1) + two_pi * Scalar(k) - rq.theta_in(1);
    return a.alpha0 * dth0 + (a.alpha1 + a.alpha2) * dw + a.alpha2 * (qb(1) - qa(1)) + a.alpha3 * (sin(qb(1)) - sin(qa(1)));
  };
  auto lower_bound = [&](int k) {
    const Scalar D = D_of(k);
    if (!isfinite(Wmax)) return 1;
    const Scalar r = fabs(D) / (Scalar(2) * a.alpha3 * Wmax);
    if (r > Scalar(1000)) return 1001;
    return static_cast<int>(floor(r)) + 1;
  };
  // Candidate turns: around the k that minimises |D(k)|.
  int ks[5], nk = 0;
  if (rq.wrap) {
    const Scalar D0 = a.alpha0 * (rq.theta_fin(0) - rq.theta_in(0)) + (a.alpha1 + a.alpha2) * (rq.theta_fin(1) - rq.theta_in(1));
    const int kc = static_cast<int>(floor(-D0 / (two_pi * asum) + Scalar(0.5)));
    const int order[5] = {0, -1, 1, -2, 2};
    for (int i = 0; i < 5; ++i) {
      const Vector3<Scalar> g = rq.theta_fin + Vector3<Scalar>::Constant(two_pi * Scalar(kc + order[i]));
      if (detail::angles_in_range(g)) ks[nk++] = kc + order[i];
    }
  } else {
    ks[nk++] = 0;
  }
  int lb = 1001;
  for (int i = 0; i < nk; ++i)
    if (lower_bound(ks[i]) < lb) lb = lower_bound(ks[i]);
  rep.lower_bound_segments = lb;
  if (lb > rq.max_segments)
    return make_error<M>(ErrorCode::SegmentBudget,
                         "the goal needs more segments than max_segments: the one-segment bound (4 alpha3 |dw| / alpha0 "
                         "of attitude per segment, |dw| limited by the joint ranges) gives a lower bound above it");

  Limits<Scalar> lim;
  lim.q_lo = rq.q_lo;
  lim.q_hi = rq.q_hi;
  const bool has_range = lim.has_range(0) || lim.has_range(1);

  M best;
  Scalar best_margin = -1, best_travel = 0, best_lambda = 0;
  bool any_geometric = false;
  ErrorCode last_fail = ErrorCode::Ok;
  for (int n = lb; n <= rq.max_segments && !best.valid; ++n) {
    for (int ik = 0; ik < nk; ++ik) {
      const int k = ks[ik];
      if (lower_bound(k) > n) continue;
      const Vector3<Scalar> goal = rq.theta_fin + Vector3<Scalar>::Constant(two_pi * Scalar(k));
      S.goal = detail::MNode<Scalar>{goal(1), qb(1), qb(0), 1, sin(qb(1))};
      const Scalar target = goal(0) - rq.theta_in(0);
      auto lam_of = [&](const int* p, Scalar& lam) {
        Scalar l, h;
        if (!S.sum(p, l, h) || !(h > l)) return false;
        lam = (target - l) / (h - l);
        return true;
      };
      const Scalar pads[3] = {Scalar(0.03), Scalar(0.1), Scalar(0.2)};
      for (int dir = 1; dir >= -1; dir -= 2)
      for (int ip = 0; ip < 3; ++ip) {
        // Without a chain containing the goal on the widest grid, narrower grids have none either.
        int path[kMaxSegments + 1];
        Scalar shift[kMaxSegments + 1], lam = 0;
        for (int layer = 0; layer <= n; ++layer) shift[layer] = D_of(k) / a.alpha0 * Scalar(layer) / Scalar(n);
        // Build the segments: each at the same relative place lam of its interval; false if a check fails.
        auto attempt = [&]() -> bool {
          // Build the segments: each at the same relative place lam of its interval.
          Plan<Scalar> segs[kMaxSegments];
          Vector3<Scalar> cur = rq.theta_in;
          Scalar travel[kMaxSegments], total_travel = 0;
          Vector3<Scalar> ends[kMaxSegments];
          for (int i = 0; i < n; ++i) {
            const detail::MNode<Scalar>& nb = S.at(i + 1, path[i + 1]);
            Scalar l = 0, h = 0;
            S.edge_at(i, path, l, h);
            Vector3<Scalar> nxt(cur(0) + l + lam * (h - l), nb.w, nb.w + nb.q2);
            if (i == n - 1) nxt = goal;
            ends[i] = nxt;
            const Vector2<Scalar> dq = relative_angles(nxt) - relative_angles(cur);
            Scalar tr = fabs(dq(0)) + fabs(dq(1));
            if (fabs(nxt(1) - cur(1)) > tr) tr = fabs(nxt(1) - cur(1));
            travel[i] = tr;
            total_travel += tr;
            cur = nxt;
          }
          bool ok = true;
          for (int i = 0; i + 1 < n && ok; ++i) {  // the waypoints themselves inside the q1 range
            const Scalar q1 = ends[i](1) - ends[i](0);
            ok = q1 >= rq.q_lo(0) && q1 <= rq.q_hi(0);
          }
          if (!ok) {
            ++rep.rejected_q1;
            last_fail = ErrorCode::JointRangeViolated;
            return false;
          }
          cur = rq.theta_in;
          for (int i = 0; i < n && ok; ++i) {
            Scalar Ti = rq.T > Scalar(0) ? rq.T * travel[i] / total_travel : Scalar(kManeuverPace) * travel[i];
            if (Ti < Scalar(kMinDuration)) Ti = Scalar(kMinDuration);
            const auto r = detail::band_segment(model.params, cur, ends[i], Ti, S.mid);
            if (!r) {
              ok = false;
              last_fail = r.code();
              break;
            }
            segs[i] = r.value;
            cur = r.value.theta_fin;
          }
          if (!ok) return false;
          ++rep.candidates;
          if (has_range) {
            // q2 exactly (the plan's exact h range inside the band), q1 on 257 points of each path.
            for (int i = 0; i < n && ok; ++i)
              ok = segs[i].h_range.min >= S.mid - S.half && segs[i].h_range.max <= S.mid + S.half &&
                   detail::q1_within(segs[i], rq.q_lo(0), rq.q_hi(0), 256);
            if (!ok) {
              ++rep.rejected_q1;
              last_fail = ErrorCode::JointRangeViolated;
              return false;
            }
          }
          auto m = assemble_maneuver(segs, n, lb, k);
          if (!m) return false;
          const Scalar mg = m.value.margin();
          const bool better = !best.valid || mg > best_margin + Scalar(0.02) ||
                              (mg > best_margin - Scalar(0.02) && total_travel < best_travel);
          if (better) {
            best = m.value;
            best_margin = mg;
            best_travel = total_travel;
            best_lambda = lam;
          }
          return true;
        };
        bool done = false;
        for (int it = 0; it < 6 && !done; ++it) {
          place(n, pads[ip], shift);
          const bool found = detail::best_path(S, dir, path) && lam_of(path, lam) && lam > Scalar(0) && lam < Scalar(1);
          if (!found) {
            if (ip == 0 && it == 0) ip = 3;  // leave the pads of this direction
            break;
          }
          // Refine: move waypoints towards shorter joint travel while the goal stays well inside the sum.
          for (int pass = 0; pass < 4 * detail::kManeuverGrid; ++pass) {
            bool moved = false;
            for (int i = 1; i < n; ++i) {
              const int lev = path[i] / detail::kManeuverGrid, j = path[i] % detail::kManeuverGrid;
              for (int step = -1; step <= 1; step += 2) {
                const int j2 = j + step;
                if (j2 < 0 || j2 >= detail::kManeuverGrid) continue;
                int trial[kMaxSegments + 1];
                for (int q = 0; q <= n; ++q) trial[q] = path[q];
                trial[i] = lev * detail::kManeuverGrid + j2;
                Scalar lt;
                if (!lam_of(trial, lt) || lt < Scalar(0.2) || lt > Scalar(0.8)) continue;
                if (S.travel(trial) < S.travel(path) - Scalar(1e-12)) {
                  for (int q = 0; q <= n; ++q) path[q] = trial[q];
                  moved = true;
                  break;
                }
              }
            }
            if (!moved) break;
          }
          const bool still = lam_of(path, lam) && lam > Scalar(0) && lam < Scalar(1);
          if (!still) break;
          any_geometric = true;
          done = attempt();
          if (done || n == 1) break;
          // The attitudes the waypoints actually get: place the candidates again with them.
          Scalar th0 = rq.theta_in(0);
          for (int i = 0; i + 1 < n; ++i) {
            Scalar l = 0, h = 0;
            S.edge_at(i, path, l, h);
            th0 += l + lam * (h - l);
            shift[i + 1] += th0 - theta0_predicted(i + 1, S.at(i + 1, path[i + 1]), shift);
          }
        }
        if (done) break;  // a narrower grid only helps where this one left the q1 range
      }
    }
  }
  if (!best.valid) {
    if (last_fail == ErrorCode::JointRangeViolated)
      return make_error<M>(ErrorCode::JointRangeViolated,
                           "every maneuver found within max_segments leaves the range of q1 = theta1 - theta0 (checked "
                           "densely on the plans); allow more segments or a wider q1 range");
    return make_error<M>(ErrorCode::SegmentBudget,
                         any_geometric ? "no maneuver within max_segments could be planned (the segments' plans were "
                                         "refused); allow more segments"
                                       : "no maneuver within max_segments reaches the goal's attitude (the summed "
                                         "reachable intervals of the waypoints searched miss it); allow more segments");
  }
  // The chosen maneuver's joint ranges once more, densely with refinement (limits.hpp: q2 exact, q1 on
  // 2001 points per segment, extremes refined by golden section).
  if (has_range)
    for (int i = 0; i < best.n; ++i)
      if (!check_joint_ranges(best.seg[i], lim))
        return make_error<M>(ErrorCode::JointRangeViolated,
                             "the maneuver found leaves the range of q1 = theta1 - theta0 between the screening "
                             "samples; allow more segments or a wider q1 range");
  // The end is the goal itself (the last segment's goal), checked once more on the assembled maneuver.
  const auto end = evaluate(best, best.T);
  if (!end || !((end.value.theta - best.theta_fin).cwiseAbs().maxCoeff() <= Scalar(kGoalTolerance)))
    return make_error<M>(ErrorCode::GoalMissed, "the maneuver does not end at its goal within 1e-9 rad");
  rep.turns = best.turns;
  rep.margin = best_margin;
  rep.joint_travel = best_travel;
  rep.lambda = best_lambda;
  return make_result(best);
}

}  // namespace ffplan
