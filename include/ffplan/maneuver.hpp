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
//
// The offset mount (r0 > 0, plan_maneuver_general) uses the same decomposition in relative joint
// coordinates: rotating the whole robot by d maps a plan onto a plan (u shifts by (e0 + e1 + e2) d, v is
// unchanged, w shifts by d), so the attitude changes that one segment between two relative poses q_a, q_b can
// make form a set that does not depend on the attitude at its start, and chained sets add. Each set's v-domain
// condition (v(w) inside the annulus, the analogue of |h| < 1) is decided exactly per attitude change (b_slice);
// the fold / sheet conditions are checked by planning the chosen segments. See docs/maneuver.md.
//
// Limits (limits.hpp, time_optimal.hpp): time_maneuver() gives every segment its minimum quintic duration under
// Limits (or scales them to a given total), retime_maneuver() re-times every segment (quintic, time-optimal,
// smooth); the path, hence every waypoint and the final attitude, does not change.
#pragma once

#include "ffplan/work.hpp"
#include <cmath>
#include <limits>

#include "ffplan/general_planner.hpp"
#include "ffplan/limits.hpp"
#include "ffplan/model.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/reachability.hpp"
#include "ffplan/time_optimal.hpp"

namespace ffplan {

/// Most segments a maneuver can have.
constexpr int kMaxSegments = 8;
/// Duration per unit of joint travel when no total T is given: the paper's example moves its joints by
/// |dq1| + |dq2| = 75 + 5 deg in 10 s.
constexpr double kManeuverPace = 10.0 / (80.0 * 3.141592653589793238462643383279502884 / 180.0);  // s/rad

/// Most segments of an offset-mount maneuver (plan_maneuver_general): its search and its segments cost far
/// more than the CM mount's (docs/maneuver.md).
constexpr int kMaxGeneralSegments = 4;

namespace detail {
template <class P>
bool segment_valid(const P& p) {
  return p.valid;
}
template <class P>
bool segment_valid(const RetimedPlan<P>& r) {
  return r.T > 0 && r.base.valid;
}
}  // namespace detail

/// A maneuver: up to kMaxSegments rest-to-rest plans of type SegT, each starting where the previous one ends.
/// SegT: `Plan<S>` (CM mount, Maneuver), `GeneralPlan<S>` (offset mount, GeneralManeuver) or a RetimedPlan of
/// either (RetimedManeuver). Plain data (no heap): about 6 kB for Plan, 56 kB for GeneralPlan and 460 kB for
/// RetimedPlan segments; keep the large kinds static or on the heap.
template <class SegT>
struct ManeuverOf {
  using Scalar = plan_scalar_t<SegT>;  ///< the scalar type of the segments
  bool valid = false;  ///< true once made by a planner (a default-constructed maneuver is not evaluable)
  int n = 0;                                    ///< number of segments
  SegT seg[kMaxSegments];                       ///< the segments
  Scalar t0[kMaxSegments + 1] = {};             ///< start time of each segment; t0[n] = T
  SystemParams<Scalar> params;                  ///< the robot the maneuver was planned for
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< start
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< where it ends (the goal + 2 pi turns)
  Scalar T = Scalar(0);                                 ///< total duration, sum of the segments' T
  int turns = 0;                                        ///< whole turns k added to the goal (wrap)
  int lower_bound_segments = 1;                         ///< no maneuver has fewer segments (see plan_maneuver)
  bool has_limits = false;     ///< timed under `limits` (time_maneuver, retime_maneuver)
  Limits<Scalar> limits{};     ///< the limits it was timed under (when has_limits)
  ActiveBound active[kMaxSegments] = {};  ///< per segment: the bound that sets its duration (when has_limits)
  Scalar t_active[kMaxSegments] = {};     ///< where that bound is reached, maneuver time, s
  Scalar usage[kMaxSegments] = {};        ///< its peak value / bound (1 at the minimum duration; < 1 when slower)

  /// Configuration i (0: start, n: end).
  Vector3<Scalar> waypoint(int i) const {
    if (n < 1 || i <= 0) return theta_in;
    return i < n ? seg[i].theta_in : seg[n - 1].theta_fin;
  }
  /// Smallest margin min(1 - |h|) over the segments (Plan and analytic GeneralPlan segments).
  Scalar margin() const {
    Scalar m = Scalar(1);
    for (int i = 0; i < n; ++i)
      if (seg[i].margin() < m) m = seg[i].margin();
    return m;
  }
};

/// A maneuver of CM-mount segments (plan_maneuver).
template <class Scalar>
using Maneuver = ManeuverOf<Plan<Scalar>>;
/// A maneuver of offset-mount segments (plan_maneuver_general), at most kMaxGeneralSegments of them.
template <class Scalar>
using GeneralManeuver = ManeuverOf<GeneralPlan<Scalar>>;
/// A maneuver whose segments have been re-timed (retime_maneuver).
template <class PlanT>
using RetimedManeuver = ManeuverOf<RetimedPlan<PlanT>>;

/// Fills m from given segments (each must start where the previous ends, within kGoalTolerance).
template <class SegT>
Status assemble_into(ManeuverOf<SegT>& m, const SegT* segs, int n, int lower_bound = 1, int turns = 0) {
  using Scalar = plan_scalar_t<SegT>;
  if (n < 1 || n > kMaxSegments) return Status::error(ErrorCode::OptionInvalid, "a maneuver has 1 to 8 segments");
  for (int i = 0; i < n; ++i) {
    if (!detail::segment_valid(segs[i])) return Status::error(ErrorCode::PlanInvalid, "a segment was not made by a planner", i);
    if (i > 0 && !((segs[i].theta_in - segs[i - 1].theta_fin).cwiseAbs().maxCoeff() <= goal_tolerance<Scalar>()))
      return Status::error(ErrorCode::OptionInvalid, "a segment does not start where the previous one ends", i);
  }
  m.valid = false;
  m.n = n;
  m.t0[0] = Scalar(0);
  for (int i = 0; i < n; ++i) {
    if (&m.seg[i] != &segs[i]) m.seg[i] = segs[i];
    m.t0[i + 1] = m.t0[i] + segs[i].T;
  }
  m.params = segs[0].params;
  m.theta_in = segs[0].theta_in;
  m.theta_fin = segs[n - 1].theta_fin;
  m.T = m.t0[n];
  m.turns = turns;
  m.lower_bound_segments = lower_bound;
  m.has_limits = false;
  m.valid = true;
  return Status::success();
}

/// A maneuver from given segments (each must start where the previous ends, within kGoalTolerance).
template <class SegT>
Result<ManeuverOf<SegT>> assemble_maneuver(const SegT* segs, int n, int lower_bound = 1, int turns = 0) {
  Result<ManeuverOf<SegT>> r;
  r.status = assemble_into(r.value, segs, n, lower_bound, turns);
  return r;
}

/// State of a maneuver at time t (clamped to [0, T]); at rest at every junction.
template <class SegT>
Result<PlanState<plan_scalar_t<SegT>>> evaluate(const ManeuverOf<SegT>& m, plan_scalar_t<SegT> t) {
  using Scalar = plan_scalar_t<SegT>;
  using std::isfinite;
  if (!m.valid) return make_error<PlanState<Scalar>>(ErrorCode::PlanInvalid, "the maneuver was not made by a planner");
  if (!isfinite(t)) return make_error<PlanState<Scalar>>(ErrorCode::TimeNotFinite, "time t must be finite");
  int i = 0;
  while (i + 1 < m.n && t >= m.t0[i + 1]) ++i;
  auto r = evaluate(m.seg[i], t - m.t0[i]);
  if (r) r.value.t = t < Scalar(0) ? Scalar(0) : (t > m.T ? m.T : t);
  return r;
}

/// Gives every segment of m its minimum quintic duration under lim (minimum_duration(), closed form from the
/// scaling laws), or, with T_total > 0, those durations scaled by one factor k = T_total / (their sum) >= 1
/// (rates then scale by 1/k, torques and accelerations by 1/k^2: every bound still holds). The path, the
/// waypoints and the final attitude do not change. Records per segment the bound that sets its duration
/// (m.active, m.t_active, m.usage). Errors: LimitsInvalid, JointRangeViolated (*where, *segment: which one),
/// DurationInvalid (T_total below the sum of the minimum durations), the segments' evaluation errors.
template <class SegT>
Status time_maneuver(ManeuverOf<SegT>& m, const Limits<plan_scalar_t<SegT>>& lim, plan_scalar_t<SegT> T_total = 0,
                     RangeViolation<plan_scalar_t<SegT>>* where = nullptr, int* segment = nullptr) {
  using Scalar = plan_scalar_t<SegT>;
  using std::isfinite;
  if (!m.valid) return Status::error(ErrorCode::PlanInvalid, "the maneuver was not made by a planner");
  if (!isfinite(T_total)) return Status::error(ErrorCode::DurationInvalid, "the total duration must be finite");
  Scalar Tmin[kMaxSegments], t_act[kMaxSegments], sum = 0;
  for (int i = 0; i < m.n; ++i) {
    const auto md = minimum_duration(m.seg[i], lim, where);
    if (!md) {
      if (segment) *segment = i;
      if (where) where->t += m.t0[i];
      return md.status;
    }
    Tmin[i] = md.value.T;
    t_act[i] = md.value.t_active;
    m.active[i] = md.value.active;
    sum += Tmin[i];
  }
  Scalar k = Scalar(1);
  if (T_total > Scalar(0)) {
    k = T_total / sum;
    if (!(k >= Scalar(1) - Scalar(1e-12)))
      return Status::error(ErrorCode::DurationInvalid,
                           "the given T is shorter than the sum of the segments' minimum durations within the limits");
    if (k < Scalar(1)) k = Scalar(1);
  }
  m.t0[0] = 0;
  for (int i = 0; i < m.n; ++i) {
    m.seg[i].T = k * Tmin[i];  // the path does not depend on T: only the timing changes
    m.t0[i + 1] = m.t0[i] + m.seg[i].T;
    m.t_active[i] = m.t0[i] + k * t_act[i];
    m.usage[i] = m.active[i].kind == BoundKind::Rate ? Scalar(1) / k : Scalar(1) / (k * k);
  }
  m.T = m.t0[m.n];
  m.has_limits = true;
  m.limits = lim;
  return Status::success();
}

/// Re-times every segment of m under lim with one method (TimingMethod::Quintic: retime_quintic,
/// TimeOptimal: retime_time_optimal, Smooth: retime_smooth with `window`, 0 for its default) into out: the same
/// path, so the same waypoints and final attitude, at rest at every junction. out is large (about 57 kB per
/// segment): keep it static or on the heap; ws is the shared TOPP-RA workspace. Per segment, out.active is the
/// bound that sets its duration (usage 1). Errors: as the single-plan methods (*segment: the failing one).
template <class PlanT>
Status retime_maneuver(const ManeuverOf<PlanT>& m, const Limits<plan_scalar_t<PlanT>>& lim, TimingMethod method,
                       ToppWorkspace<plan_scalar_t<PlanT>>& ws, RetimedManeuver<PlanT>& out,
                       int n_knots = kMaxToppKnots, plan_scalar_t<PlanT> window = 0,
                       RangeViolation<plan_scalar_t<PlanT>>* where = nullptr, int* segment = nullptr) {
  using Scalar = plan_scalar_t<PlanT>;
  out.valid = false;
  if (!m.valid) return Status::error(ErrorCode::PlanInvalid, "the maneuver was not made by a planner");
  if (method != TimingMethod::Quintic && method != TimingMethod::TimeOptimal && method != TimingMethod::Smooth)
    return Status::error(ErrorCode::OptionInvalid, "method must be Quintic, TimeOptimal or Smooth");
  out.t0[0] = Scalar(0);
  for (int i = 0; i < m.n; ++i) {
    const Status st = method == TimingMethod::Quintic ? retime_quintic(m.seg[i], lim, out.seg[i], where)
                      : method == TimingMethod::TimeOptimal
                          ? retime_time_optimal(m.seg[i], lim, ws, out.seg[i], n_knots, where)
                          : retime_smooth(m.seg[i], lim, ws, out.seg[i], window, n_knots, where);
    if (!st) {
      if (segment) *segment = i;
      if (where) where->t += m.t0[i];
      return st;
    }
    out.t0[i + 1] = out.t0[i] + out.seg[i].T;
    out.active[i] = out.seg[i].law.limiting;
    out.t_active[i] = out.t0[i] + out.seg[i].law.t_limiting;
    out.usage[i] = Scalar(1);
  }
  out.n = m.n;
  out.params = m.params;
  out.theta_in = m.theta_in;
  out.theta_fin = m.theta_fin;
  out.T = out.t0[m.n];
  out.turns = m.turns;
  out.lower_bound_segments = m.lower_bound_segments;
  out.has_limits = true;
  out.limits = lim;
  out.valid = true;
  return Status::success();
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
  /// Time the segments under `limits` (time_maneuver): T <= 0 gives each segment its minimum quintic duration,
  /// T > 0 scales those to the total. The limits' joint ranges hold as well as q_lo / q_hi (their intersection).
  bool use_limits = false;
  Limits<Scalar> limits{};  ///< with use_limits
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
  ErrorCode last_refusal = ErrorCode::Ok;  ///< the last refusal met by the search (a segment's plan or a range)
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

// Waypoints for n segments over layers of `width` candidates (layer 0: the start, layer n: the goal, one
// node each): the path maximising (dir = +1) the sum of the upper interval ends, or minimising (dir = -1) the
// sum of the lower ends, by dynamic programming. edge(layer, i, j, lo, hi): the interval of the segment from
// node i of `layer` to node j of layer + 1 (false: no segment).
template <class Scalar, int Width, class Edge>
bool best_path_dp(int n, int dir, const Edge& edge, int* path) {
  const Scalar ninf = -std::numeric_limits<Scalar>::infinity();
  Scalar best[Width], next[Width];
  int parent[kMaxSegments][Width] = {};
  auto score = [&](int layer, int i, int j, Scalar& out) {
    Scalar lo, hi;
    if (!edge(layer, i, j, lo, hi)) return false;
    out = dir > 0 ? hi : -lo;
    return true;
  };
  path[0] = 0;
  path[n] = 0;
  if (n == 1) {
    Scalar s;
    return score(0, 0, 0, s);
  }
  for (int j = 0; j < Width; ++j) {
    Scalar s;
    best[j] = score(0, 0, j, s) ? s : ninf;
  }
  for (int layer = 2; layer < n; ++layer) {
    for (int j = 0; j < Width; ++j) {
      next[j] = ninf;
      for (int i = 0; i < Width; ++i) {
        Scalar s;
        if (best[i] == ninf || !score(layer - 1, i, j, s)) continue;
        if (best[i] + s > next[j]) {
          next[j] = best[i] + s;
          parent[layer][j] = i;
        }
      }
    }
    for (int j = 0; j < Width; ++j) best[j] = next[j];
  }
  Scalar top = ninf;
  int arg = -1;
  for (int i = 0; i < Width; ++i) {
    Scalar s;
    if (best[i] == ninf || !score(n - 1, i, 0, s)) continue;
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

template <class Scalar>
bool best_path(const ManeuverSearch<Scalar>& S, int dir, int* path) {
  auto edge = [&S](int layer, int i, int j, Scalar& lo, Scalar& hi) {
    return S.edge(S.at(layer, i), S.at(layer + 1, j), lo, hi);
  };
  return best_path_dp<Scalar, kManeuverLayer>(S.n, dir, edge, path);
}

// Moves waypoints one grid step at a time (within their level of `grid` candidates) towards shorter joint
// travel while the goal stays at lam in [0.2, 0.8] of the summed interval. lam_of(path, lam), travel(path).
template <class Scalar, class LamOf, class Travel>
void shorten_path(int* path, int n, int grid, const LamOf& lam_of, const Travel& travel) {
  for (int pass = 0; pass < 4 * grid; ++pass) {
    bool moved = false;
    for (int i = 1; i < n; ++i) {
      const int lev = path[i] / grid, j = path[i] % grid;
      for (int step = -1; step <= 1; step += 2) {
        const int j2 = j + step;
        if (j2 < 0 || j2 >= grid) continue;
        int trial[kMaxSegments + 1];
        for (int q = 0; q <= n; ++q) trial[q] = path[q];
        trial[i] = lev * grid + j2;
        Scalar lt;
        if (!lam_of(trial, lt) || lt < Scalar(0.2) || lt > Scalar(0.8)) continue;
        if (travel(trial) < travel(path) - Scalar(1e-12)) {
          for (int q = 0; q <= n; ++q) path[q] = trial[q];
          moved = true;
          break;
        }
      }
    }
    if (!moved) break;
  }
}

// Joint travel of a segment a -> b for the default pace: max(|dq1| + |dq2|, |d theta1|), rad.
template <class Scalar>
Scalar segment_travel(const Vector3<Scalar>& a, const Vector3<Scalar>& b) {
  using std::fabs;
  const Vector2<Scalar> dq = relative_angles(b) - relative_angles(a);
  const Scalar tr = fabs(dq(0)) + fabs(dq(1));
  return fabs(b(1) - a(1)) > tr ? fabs(b(1) - a(1)) : tr;
}

// The band of h = cos q2 allowed by a q2 range on a branch of the inverse (h is monotone on it; Eq. 31).
template <class Scalar>
void h_band(const Branch& br, Scalar q2_lo, Scalar q2_hi, Scalar& mid, Scalar& half) {
  using std::cos;
  const Scalar base = Scalar(2) * pi<Scalar>() * Scalar(br.turns);
  Scalar lo2 = br.sign > 0 ? base : base - pi<Scalar>(), hi2 = br.sign > 0 ? base + pi<Scalar>() : base;
  if (q2_lo > lo2) lo2 = q2_lo;
  if (q2_hi < hi2) hi2 = q2_hi;
  Scalar h1 = cos(lo2), h2 = cos(hi2);
  if (h1 > h2) { const Scalar t = h1; h1 = h2; h2 = t; }
  if (h1 < Scalar(-1)) h1 = Scalar(-1);
  if (h2 > Scalar(1)) h2 = Scalar(1);
  mid = (h1 + h2) / Scalar(2);
  half = (h2 - h1) / Scalar(2);
}

// The checks every maneuver request gets (budget, duration, angles, ranges, limits, start and goal inside the
// ranges); q_lo / q_hi receive the ranges that hold (the request's and the limits', intersected).
template <class Scalar>
Status check_maneuver_request(const ManeuverRequest<Scalar>& rq, int max_budget, Vector2<Scalar>& q_lo,
                              Vector2<Scalar>& q_hi) {
  using std::isfinite;
  using std::isnan;
  if (rq.max_segments < 1 || rq.max_segments > max_budget)
    return Status::error(ErrorCode::OptionInvalid, max_budget == kMaxSegments
                                                       ? "max_segments must be between 1 and 8"
                                                       : "max_segments must be between 1 and 4 for the offset mount");
  if (isnan(rq.T) || !isfinite(rq.T) || (rq.T > Scalar(0) && !(rq.T >= Scalar(kMinDuration) && rq.T <= Scalar(kMaxDuration))))
    return Status::error(ErrorCode::DurationInvalid, "T must be in [1e-6, 1e9] s, or <= 0 for the example's pace");
  const Status si = check_angles(rq.theta_in);
  if (!si) return Status::error(si.code, "theta_in must be finite and within +-1e4 rad", si.index);
  const Status sf = check_angles(rq.theta_fin);
  if (!sf) return Status::error(sf.code, "theta_fin must be finite and within +-1e4 rad", sf.index);
  for (int j = 0; j < 2; ++j)
    if (isnan(rq.q_lo(j)) || isnan(rq.q_hi(j)) || !(rq.q_lo(j) < rq.q_hi(j)))
      return Status::error(ErrorCode::LimitsInvalid, j == 0 ? "q_range[0] (q1) must have lo < hi, neither NaN"
                                                            : "q_range[1] (q2) must have lo < hi, neither NaN", j);
  q_lo = rq.q_lo;
  q_hi = rq.q_hi;
  if (rq.use_limits) {
    const Status sl = rq.limits.validate();
    if (!sl) return sl;
    for (int j = 0; j < 2; ++j) {
      if (rq.limits.q_lo(j) > q_lo(j)) q_lo(j) = rq.limits.q_lo(j);
      if (rq.limits.q_hi(j) < q_hi(j)) q_hi(j) = rq.limits.q_hi(j);
      if (!(q_lo(j) < q_hi(j)))
        return Status::error(ErrorCode::LimitsInvalid,
                             j == 0 ? "q_range[0] (q1) and the limits' range of q1 do not overlap"
                                    : "q_range[1] (q2) and the limits' range of q2 do not overlap", j);
    }
  }
  const Vector2<Scalar> qa = relative_angles(rq.theta_in), qb = relative_angles(rq.theta_fin);
  for (int j = 0; j < 2; ++j) {
    if (!(qa(j) >= q_lo(j) && qa(j) <= q_hi(j)))
      return Status::error(ErrorCode::GoalOutsideJointRange,
                           j == 0 ? "the start's q1 = theta1 - theta0 is outside its range"
                                  : "the start's q2 = theta2 - theta1 is outside its range", j);
    if (!(qb(j) >= q_lo(j) && qb(j) <= q_hi(j)))
      return Status::error(ErrorCode::GoalOutsideJointRange,
                           j == 0 ? "the goal's q1 = theta1 - theta0 is outside its range"
                                  : "the goal's q2 = theta2 - theta1 is outside its range", j);
  }
  return Status::success();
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
Result<Maneuver<Scalar>> plan_maneuver(const Model<Scalar>& model, const ManeuverRequest<Scalar>& rq_in,
                                       ManeuverReport<Scalar>* report = nullptr) {
  using std::cos;
  using std::fabs;
  using std::floor;
  using std::isfinite;
  using std::sin;
  using M = Maneuver<Scalar>;
  ManeuverReport<Scalar> local;
  ManeuverReport<Scalar>& rep = report ? *report : local;
  rep = ManeuverReport<Scalar>{};
  if (model.mount != Mount::CenterOfMass)
    return make_error<M>(ErrorCode::MethodInvalid,
                         "plan_maneuver plans the CM mount (r0 = 0); for r0 > 0 use plan_maneuver_general");
  if (!model.has_alpha) return forward_error<M>(model.transform_status);
  ManeuverRequest<Scalar> rq = rq_in;  // with the ranges that hold (the request's and the limits')
  const Status sc = detail::check_maneuver_request(rq_in, kMaxSegments, rq.q_lo, rq.q_hi);
  if (!sc) return forward_error<M>(sc);
  const Vector2<Scalar> qa = relative_angles(rq.theta_in), qb = relative_angles(rq.theta_fin);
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
  detail::h_band(br, rq.q_lo(1), rq.q_hi(1), S.mid, S.half);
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
            const Scalar tr = detail::segment_travel(cur, nxt);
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
          FFPLAN_WORK_HOOK();
          place(n, pads[ip], shift);
          const bool found = detail::best_path(S, dir, path) && lam_of(path, lam) && lam > Scalar(0) && lam < Scalar(1);
          if (!found) {
            if (ip == 0 && it == 0) ip = 3;  // leave the pads of this direction
            break;
          }
          // Refine: move waypoints towards shorter joint travel while the goal stays well inside the sum.
          detail::shorten_path<Scalar>(path, n, detail::kManeuverGrid, lam_of,
                                       [&S](const int* p) { return S.travel(p); });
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
  if (!end || !((end.value.theta - best.theta_fin).cwiseAbs().maxCoeff() <= goal_tolerance<Scalar>()))
    return make_error<M>(ErrorCode::GoalMissed, "the maneuver does not end at its goal within 1e-9 rad");
  if (rq.use_limits) {
    const Status st = time_maneuver(best, rq.limits, rq.T);
    if (!st) return forward_error<M>(st);
  }
  rep.turns = best.turns;
  rep.margin = best_margin;
  rep.joint_travel = best_travel;
  rep.lambda = best_lambda;
  return make_result(best);
}

namespace detail {

constexpr int kGeneralGrid = 8;                  // q1 values per q2 level (offset mount)
constexpr int kGeneralLevels = 2;                // q2 levels: cos q2 at 0.6, 0, -0.6 of the band of the q2 range
constexpr int kGeneralNodes = kGeneralLevels * kGeneralGrid;  // waypoint candidates (relative poses)

// The absolute configuration with attitude th0 and relative joint angles q.
template <class Scalar>
Vector3<Scalar> pose(Scalar th0, const Vector2<Scalar>& q) {
  return Vector3<Scalar>(th0, th0 + q(0), th0 + q(0) + q(1));
}

// The v-domain slice of b4 for the segment (0, qa) -> (d, qb) (exact: h = (v - v_mid) / v_half is affine in b4,
// b_slice), and the affine h; false when no b4 keeps v in the annulus or the ends are refused.
template <class Scalar>
bool general_slice(const SystemParams<Scalar>& p, const Vector3<Scalar>& a, const Vector3<Scalar>& b, Scalar& L,
                   Scalar& U, AffineH<Scalar>* A_out = nullptr) {
  const auto A = general_affine_h(p, a, b);
  if (!A) return false;
  const BSlice<Scalar> s = b_slice(A.value, Scalar(0), B4Bounds<Scalar>::unbounded());
  if (!(s.mid_ok && s.L < s.U)) return false;
  L = s.L;
  U = s.U;
  if (A_out) *A_out = A.value;
  return true;
}

// A coarse screen of the fold / sheet conditions of the segment a -> b with the b4 of least peak |h| in its
// v-domain slice: the planner's (u, v, w) path tracked on kGeneralScreenKnots knots (the planner uses 256 and
// refines near folds), no change of the sign of det d(u, X, Y)/dtheta, ending at b.
constexpr int kGeneralScreenKnots = 32;
template <class Scalar>
bool general_screen(const SystemParams<Scalar>& p, const Vector3<Scalar>& a, const Vector3<Scalar>& b) {
  Scalar L, U;
  AffineH<Scalar> A;
  if (!general_slice(p, a, b, L, U, &A)) return false;
  const Scalar wd = U - L;
  const Scalar b4 = least_peak_b4(A.h0, A.hb, L + Scalar(0.05) * wd, U - Scalar(0.05) * wd);
  GeneralPlan<Scalar> pl;
  if (!general_setup(pl, p, a, b, Scalar(1), &b4, 1, 0)) return false;
  Vector3<Scalar> uvw[kGeneralScreenKnots], th[kGeneralScreenKnots];
  const Scalar dw = pl.w_fin - pl.w_in;
  for (int i = 0; i < kGeneralScreenKnots; ++i) {
    const Scalar s = Scalar(i) / Scalar(kGeneralScreenKnots - 1);
    uvw[i] = Vector3<Scalar>(pl.g_s(s), pl.v_s(s), pl.w_in + dw * s);
  }
  const auto tr = general_track_path(pl.c, uvw, kGeneralScreenKnots, a, th, GeneralInverseOptions<Scalar>{}, 16, Scalar(2));
  return tr.ok() && (th[kGeneralScreenKnots - 1] - b).cwiseAbs().maxCoeff() < Scalar(1e-6);
}

// A relative pose of the offset mount with what the search needs: v = |Z|^2 and phi = arg Z at attitude 0
// (general_transform.hpp), h = (v - v_mid) / v_half.
template <class Scalar>
struct GPose {
  Vector2<Scalar> q = Vector2<Scalar>::Zero();
  Scalar v = 0, phi = 0, h = 2;
};

template <class Scalar>
GPose<Scalar> gpose(const GeneralCoefficients<Scalar>& c, const Vector2<Scalar>& q) {
  using std::atan2;
  GPose<Scalar> g;
  g.q = q;
  const Vector2<Scalar> z = general_z(c, pose(Scalar(0), q));
  g.v = z.squaredNorm();
  g.phi = atan2(z(1), z(0));
  const Scalar vmid = (c.v_max() + c.v_min()) / Scalar(2), vhalf = (c.v_max() - c.v_min()) / Scalar(2);
  g.h = (g.v - vmid) / vhalf;
  return g;
}

// The exact v-domain set of attitude changes d of one segment from pose A to pose B (the analogue of the CM
// mount's interval; rotation invariance makes it independent of the start attitude). The planner's v(s) =
// -g'(w) / dw runs over all cubics with the end values v_A, v_B and the mean -du/dw (g is the quartic of
// Eqs. 28-30 with free b4), so with h = (v - v_mid) / v_half the mean of h must lie in the CM mount's
// mean(h) interval for these end values (mean_h_interval: it depends on them alone). With dw = x, the
// representative of d + phi_B - phi_A in (-pi, pi], and du = (e0 + e1 + e2) d + e1 dq1 + e2 d(q1 + q2):
//   v_lo < -du / dw < v_hi  <=>  |x| in (|c3| / (v_hi + esum), |c3| / (v_lo + esum)), sign x = -sign c3,
// c3 = e1 dq1 + e2 d(q1 + q2) - esum (phi_B - phi_A + 2 pi j) (esum + v > 0: the locked inertia). Of the
// components for j = -1, 0, 1, the widest within |d| < pi.
template <class Scalar>
bool general_vdomain(const GeneralCoefficients<Scalar>& c, const GPose<Scalar>& A, const GPose<Scalar>& B, Scalar& lo,
                     Scalar& hi) {
  using std::fabs;
  if (!(fabs(A.h) < Scalar(kHLimit) && fabs(B.h) < Scalar(kHLimit))) return false;
  static const SystemParams<Scalar> pcm = SystemParams<Scalar>::paper_example();  // the set is robot-independent
  static const CmCoefficients<Scalar> acm = cm_coefficients(pcm).value;
  Scalar mlo, mhi;
  if (!mean_h_interval(pcm, acm, A.h, B.h, mlo, mhi)) return false;
  const Scalar vmid = (c.v_max() + c.v_min()) / Scalar(2), vhalf = (c.v_max() - c.v_min()) / Scalar(2);
  const Scalar v_lo = vmid + vhalf * mlo, v_hi = vmid + vhalf * mhi;
  const Scalar esum = c.e0 + c.e1 + c.e2;
  const Scalar c1 = c.e1 * (B.q(0) - A.q(0)) + c.e2 * (B.q(0) + B.q(1) - A.q(0) - A.q(1));
  const Scalar P = pi<Scalar>();
  bool found = false;
  for (int j = -1; j <= 1; ++j) {
    const Scalar c2 = B.phi - A.phi + Scalar(2) * P * Scalar(j), c3 = c1 - esum * c2;
    if (c3 == Scalar(0)) continue;
    const Scalar r1 = fabs(c3) / (v_hi + esum), r2 = fabs(c3) / (v_lo + esum);
    Scalar xlo = c3 < Scalar(0) ? r1 : -r2, xhi = c3 < Scalar(0) ? r2 : -r1;
    if (xlo < -P) xlo = -P;
    if (xhi > P) xhi = P;
    Scalar dlo = xlo - c2, dhi = xhi - c2;
    if (dlo < -P) dlo = -P;
    if (dhi > P) dhi = P;
    if (dhi > dlo && (!found || dhi - dlo > hi - lo)) {
      lo = dlo;
      hi = dhi;
      found = true;
    }
  }
  return found;
}

// The part of a v-domain interval (lo, hi) of the segment A -> B that passes the coarse fold / sheet screen:
// 7 points, the longest passing run, its ends refined by bisection (6 steps each).
template <class Scalar>
bool general_fold_interval(const SystemParams<Scalar>& p, const GPose<Scalar>& A, const GPose<Scalar>& B, Scalar& lo,
                           Scalar& hi) {
  const Vector3<Scalar> a = pose(Scalar(0), A.q);
  auto ok = [&](Scalar d) { return general_screen(p, a, pose(d, B.q)); };
  constexpr int K = 7;
  auto x_of = [&](int i) { return lo + (hi - lo) * (Scalar(i) + Scalar(0.5)) / Scalar(K); };
  int f_lo = -1, f_hi = -2, run = -1;
  for (int i = 0; i < K; ++i) {
    if (ok(x_of(i))) {
      if (run < 0) run = i;
      if (i - run > f_hi - f_lo) { f_lo = run; f_hi = i; }
    } else {
      run = -1;
    }
  }
  if (f_lo < 0) return false;
  auto refine = [&](Scalar in, Scalar out) {
    for (int it = 0; it < 6; ++it) {
      FFPLAN_WORK_HOOK();
      const Scalar m = (in + out) / Scalar(2);
      if (ok(m)) in = m; else out = m;
    }
    return in;
  };
  const Scalar nlo = refine(x_of(f_lo), f_lo > 0 ? x_of(f_lo - 1) : lo);
  const Scalar nhi = refine(x_of(f_hi), f_hi < K - 1 ? x_of(f_hi + 1) : hi);
  lo = nlo;
  hi = nhi;
  return hi > lo;
}

constexpr int kGeneralPoses = kGeneralNodes + 2;  // the grid, the start pose and the goal pose as waypoints
constexpr int kGeneralCandidates = 12;            // node sequences tried, shortest joint travel first

// The interval tables of a search over poses 0 .. kGeneralPoses - 1 (+ the start S = kGeneralPoses and the
// goal G = kGeneralPoses + 1): v-domain exact, then fold-screened on demand.
template <class Scalar>
struct GeneralSearch {
  static constexpr int kAll = kGeneralPoses + 2;
  GPose<Scalar> ps[kAll];
  signed char vdone[kAll][kAll] = {}, fdone[kAll][kAll] = {};
  bool vok[kAll][kAll] = {}, fok[kAll][kAll] = {};
  Scalar v[kAll][kAll][2] = {}, f[kAll][kAll][2] = {};

  void reset() {  // forget every interval (no temporary copy of the tables)
    for (int i = 0; i < kAll; ++i)
      for (int j = 0; j < kAll; ++j) vdone[i][j] = fdone[i][j] = 0;
  }
  bool vdomain(const GeneralCoefficients<Scalar>& c, int i, int j, Scalar& lo, Scalar& hi) {
    if (!vdone[i][j]) {
      vok[i][j] = i != j && general_vdomain(c, ps[i], ps[j], v[i][j][0], v[i][j][1]);
      vdone[i][j] = 1;
    }
    lo = v[i][j][0];
    hi = v[i][j][1];
    return vok[i][j];
  }
  bool folded(const SystemParams<Scalar>& p, const GeneralCoefficients<Scalar>& c, int i, int j, Scalar& lo, Scalar& hi) {
    if (!fdone[i][j]) {
      fok[i][j] = vdomain(c, i, j, f[i][j][0], f[i][j][1]) && general_fold_interval(p, ps[i], ps[j], f[i][j][0], f[i][j][1]);
      fdone[i][j] = 1;
    }
    lo = f[i][j][0];
    hi = f[i][j][1];
    return fok[i][j];
  }
};

// q1 and q2 of any plan on a uniform grid of its path (a quick screen; check_joint_ranges decides).
template <class PlanT>
bool joints_within(const PlanT& pl, const Vector2<plan_scalar_t<PlanT>>& lo, const Vector2<plan_scalar_t<PlanT>>& hi,
                   int n_samples) {
  using Scalar = plan_scalar_t<PlanT>;
  for (int i = 0; i <= n_samples; ++i) {
    const auto p = path_at(pl, Scalar(i) / Scalar(n_samples));
    if (!p) return false;
    const Vector2<Scalar> q = relative_angles(p.value.theta);
    for (int j = 0; j < 2; ++j)
      if (!(q(j) >= lo(j) && q(j) <= hi(j))) return false;
  }
  return true;
}

// One offset-mount segment a -> b: b4 of the least peak |h| inside the exact v-domain slice (kept 5 % of its
// width from either end), then the planner's fold / sheet checks; on refusal the slice's 1/2, 1/4, 3/4.
template <class Scalar>
Result<GeneralPlan<Scalar>> general_segment(const SystemParams<Scalar>& p, const Vector3<Scalar>& a,
                                            const Vector3<Scalar>& b, Scalar T) {
  Scalar L, U;
  AffineH<Scalar> A;
  if (!general_slice(p, a, b, L, U, &A))
    return make_error<GeneralPlan<Scalar>>(ErrorCode::HOutOfRange, "no b4 keeps v in the annulus on this segment");
  const Scalar wd = U - L;
  const Scalar tries[4] = {least_peak_b4(A.h0, A.hb, L + Scalar(0.05) * wd, U - Scalar(0.05) * wd), L + wd / Scalar(2),
                           L + wd / Scalar(4), L + Scalar(3) * wd / Scalar(4)};
  Result<GeneralPlan<Scalar>> r;
  for (int i = 0; i < 4; ++i) {
    r = plan_general(p, a, b, T, tries[i]);
    if (r) return r;
  }
  return r;
}

}  // namespace detail

/// Plans a maneuver of the fewest rest-to-rest segments for the offset mount (r0 > 0), each segment a plan of
/// the general-mount analytic planner (plan_general: the quartic u(w) with the derived transform), into out
/// (about 56 kB: keep it static or on the heap). Waypoints are relative poses q on a grid (8 values of q1 over
/// its range times two q2 levels at +-0.9 of the band of cos q2 the q2 range allows); the attitude changes a
/// segment between two poses can make are the same from any attitude (rotation invariance), their v-domain
/// condition is exact per attitude change (detail::general_pair_interval), chained sets add, and the goal
/// (modulo 2 pi with rq.wrap) is reached where it lies inside their sum (dynamic programming over the layers
/// as for the CM mount). The fold / sheet conditions and both joint ranges are checked on the planned segments
/// (q1 and q2 on 129 points per segment, then check_joint_ranges). At most kMaxGeneralSegments = 4 segments.
/// rq.limits and rq.T as for plan_maneuver. Errors: as plan_maneuver; MethodInvalid for the CM mount or a
/// degenerate transform.
template <class Scalar>
Status plan_maneuver_general(const Model<Scalar>& model, const ManeuverRequest<Scalar>& rq_in, GeneralManeuver<Scalar>& out,
                             ManeuverReport<Scalar>* report = nullptr) {
  static_assert(kHasDoublePrecision<Scalar>,
                "the general-mount planners need Scalar = double (their Newton and fold tolerances are set for double)");
  using std::fabs;
  using std::floor;
  using std::isfinite;
  ManeuverReport<Scalar> local;
  ManeuverReport<Scalar>& rep = report ? *report : local;
  rep = ManeuverReport<Scalar>{};
  out.valid = false;
  if (model.mount != Mount::Offset)
    return Status::error(ErrorCode::MethodInvalid, "plan_maneuver_general plans the offset mount (r0 > 0); for r0 = 0 use plan_maneuver");
  if (!model.has_general) return model.transform_status;
  ManeuverRequest<Scalar> rq = rq_in;
  const Status sc = detail::check_maneuver_request(rq_in, kMaxGeneralSegments, rq.q_lo, rq.q_hi);
  if (!sc) return sc;
  const Vector2<Scalar> qa = relative_angles(rq.theta_in), qb = relative_angles(rq.theta_fin);
  const Branch br = branch_of(rq.theta_in);
  if (branch_of(rq.theta_fin) != br)
    return Status::error(ErrorCode::DifferentBranches,
                         "start and goal have q2 = theta2 - theta1 on different branches (sign of sin q2 or whole turns "
                         "differ): the waypoints are searched on the start's branch");
  const GeneralCoefficients<Scalar>& c = model.c;
  const Scalar two_pi = Scalar(2) * pi<Scalar>();
  const Scalar esum = c.e0 + c.e1 + c.e2;
  const Scalar vmid = (c.v_max() + c.v_min()) / Scalar(2), vhalf = (c.v_max() - c.v_min()) / Scalar(2);

  // The search tables live in static storage per thread (about 60 kB) to spare the stack.
  thread_local detail::GeneralSearch<Scalar> S;
  S.reset();
  constexpr int kS = detail::kGeneralPoses, kG = detail::kGeneralPoses + 1;
  Scalar mid, half;
  detail::h_band(br, rq.q_lo(1), rq.q_hi(1), mid, half);
  const bool r1 = isfinite(rq.q_lo(0)) && isfinite(rq.q_hi(0));
  const Scalar g_lo = r1 ? rq.q_lo(0) : qa(0) - pi<Scalar>(), g_hi = r1 ? rq.q_hi(0) : qa(0) + pi<Scalar>();
  const Scalar pad = Scalar(0.05) * (g_hi - g_lo);
  for (int lev = 0; lev < detail::kGeneralLevels; ++lev)
    for (int j = 0; j < detail::kGeneralGrid; ++j) {
      using std::acos;
      const Scalar q1 = g_lo + pad + (g_hi - g_lo - Scalar(2) * pad) * Scalar(j) / Scalar(detail::kGeneralGrid - 1);
      const Scalar hl = lev == 0 ? Scalar(0.6) : Scalar(-0.6);
      const Scalar q2 = Scalar(br.sign) * acos(mid + half * hl) + two_pi * Scalar(br.turns);
      S.ps[lev * detail::kGeneralGrid + j] = detail::gpose(c, Vector2<Scalar>(q1, q2));
    }
  S.ps[detail::kGeneralNodes] = S.ps[kS] = detail::gpose(c, qa);
  S.ps[detail::kGeneralNodes + 1] = S.ps[kG] = detail::gpose(c, qb);

  // Lower bound: per segment |du + v_mid dw| < v_half |dw| and |dw| <= pi (the planner's w_fin is the
  // representative of arg Z_fin nearest w_in); du telescopes to e.(theta_fin - theta_in), dw to
  // w_fin - w_in + 2 pi m for some whole m with |w_fin - w_in + 2 pi m| <= n pi.
  const Scalar du0 = c.e0 * (rq.theta_fin(0) - rq.theta_in(0)) + c.e1 * (rq.theta_fin(1) - rq.theta_in(1)) +
                     c.e2 * (rq.theta_fin(2) - rq.theta_in(2));
  const Scalar dw0 = general_forward(c, rq.theta_fin, general_forward(c, rq.theta_in)(2))(2) - general_forward(c, rq.theta_in)(2);
  auto lower_bound = [&](int k) {  // k: whole turns added to the goal (the whole robot turned by 2 pi k)
    for (int n = 1; n <= 1000; ++n) {
      bool possible = false;
      for (int m = -n - 2; m <= n + 2 && !possible; ++m) {
        const Scalar dw = dw0 + two_pi * Scalar(m);
        if (fabs(dw) > Scalar(n) * pi<Scalar>() + Scalar(1e-9)) continue;
        possible = fabs(du0 + esum * two_pi * Scalar(k) + vmid * dw) < Scalar(n) * vhalf * pi<Scalar>() + Scalar(1e-9);
      }
      if (possible) return n;
    }
    return 1001;
  };
  int ks[3], nk = 0;
  {
    const int kc = static_cast<int>(floor(-(rq.theta_fin(0) - rq.theta_in(0)) / two_pi + Scalar(0.5)));
    const int order[3] = {0, -1, 1};
    for (int i = 0; i < (rq.wrap ? 3 : 1); ++i) {
      const int k = rq.wrap ? kc + order[i] : 0;
      if (detail::angles_in_range(Vector3<Scalar>(rq.theta_fin + Vector3<Scalar>::Constant(two_pi * Scalar(k))))) ks[nk++] = k;
    }
  }
  int lb = 1001;
  for (int i = 0; i < nk; ++i)
    if (lower_bound(ks[i]) < lb) lb = lower_bound(ks[i]);
  rep.lower_bound_segments = lb;
  if (lb > rq.max_segments)
    return Status::error(ErrorCode::SegmentBudget,
                         "the goal needs more segments than max_segments: per segment |du + v_mid dw| < v_half pi "
                         "(the annulus of v, |dw| <= pi) gives a lower bound above it");

  Limits<Scalar> lim;
  lim.q_lo = rq.q_lo;
  lim.q_hi = rq.q_hi;
  const bool has_range = lim.has_range(0) || lim.has_range(1);
  GeneralPlan<Scalar> segs[kMaxGeneralSegments];
  Scalar best_margin = -1, best_travel = 0, best_lambda = 0;
  bool any_geometric = false;
  ErrorCode last_fail = ErrorCode::Ok;
  for (int n = lb; n <= rq.max_segments && !out.valid; ++n) {
    for (int ik = 0; ik < nk && !out.valid; ++ik) {
      const int k = ks[ik];
      if (lower_bound(k) > n) continue;
      const Vector3<Scalar> goal = rq.theta_fin + Vector3<Scalar>::Constant(two_pi * Scalar(k));
      const Scalar target = goal(0) - rq.theta_in(0);
      // The poses of a sequence: seq[0] = start, seq[n] = goal, waypoints between.
      auto pose_at = [&](const int* seq, int i) { return i == 0 ? kS : (i == n ? kG : seq[i]); };
      auto sum_of = [&](const int* seq, bool fold, Scalar& lam) {
        Scalar l = 0, h = 0;
        for (int i = 0; i < n; ++i) {
          Scalar a, b;
          const int x = pose_at(seq, i), y = pose_at(seq, i + 1);
          if (!(fold ? S.folded(model.params, c, x, y, a, b) : S.vdomain(c, x, y, a, b))) return false;
          l += a;
          h += b;
        }
        if (!(h > l)) return false;
        lam = (target - l) / (h - l);
        return lam > Scalar(0) && lam < Scalar(1);
      };
      auto travel_of = [&](const int* seq) {
        Scalar t = 0;
        for (int i = 0; i < n; ++i) {
          const Vector2<Scalar> d = S.ps[pose_at(seq, i + 1)].q - S.ps[pose_at(seq, i)].q;
          t += fabs(d(0)) + fabs(d(1));
        }
        return t;
      };
      // Every sequence of n - 1 waypoints whose exact v-domain sets sum around the goal; the kGeneralCandidates
      // with the goal nearest the middle of the sum (then shortest joint travel) are kept (insertion, no heap).
      int cand[detail::kGeneralCandidates][kMaxGeneralSegments + 1];
      Scalar cand_travel[detail::kGeneralCandidates];
      int n_cand = 0;
      int seq[kMaxGeneralSegments + 1] = {};
      int total_seq = 1;
      for (int i = 1; i < n; ++i) total_seq *= detail::kGeneralPoses;
      for (int code = 0; code < total_seq; ++code) {
        int x = code;
        for (int i = 1; i < n; ++i) {
          seq[i] = x % detail::kGeneralPoses;
          x /= detail::kGeneralPoses;
        }
        Scalar lam;
        if (!sum_of(seq, false, lam)) continue;
        // The goal near the middle of the summed sets first (the fold screen trims their ends), then short travel.
        const Scalar tr = fabs(lam - Scalar(0.5)) + Scalar(0.01) * travel_of(seq);
        int pos = n_cand < detail::kGeneralCandidates ? n_cand++ : detail::kGeneralCandidates;
        if (pos == detail::kGeneralCandidates) {
          if (!(tr < cand_travel[pos - 1])) continue;
          --pos;
        }
        for (; pos > 0 && cand_travel[pos - 1] > tr; --pos) {
          cand_travel[pos] = cand_travel[pos - 1];
          for (int i = 0; i <= n; ++i) cand[pos][i] = cand[pos - 1][i];
        }
        cand_travel[pos] = tr;
        for (int i = 0; i <= n; ++i) cand[pos][i] = seq[i];
      }
      for (int ci = 0; ci < n_cand && !out.valid; ++ci) {
        const int* sq = cand[ci];
        Scalar lam;
        if (!sum_of(sq, true, lam)) continue;  // the fold-screened sets must still hold the goal
        any_geometric = true;
        // The segments, each at the same relative place lam of its set; the last ends at the goal.
        Vector3<Scalar> ends[kMaxGeneralSegments];
        Scalar trv[kMaxGeneralSegments], total = 0;
        Vector3<Scalar> cur = rq.theta_in;
        for (int i = 0; i < n; ++i) {
          Scalar l = 0, h = 0;
          S.folded(model.params, c, pose_at(sq, i), pose_at(sq, i + 1), l, h);
          ends[i] = i == n - 1 ? goal : detail::pose(cur(0) + l + lam * (h - l), S.ps[pose_at(sq, i + 1)].q);
          trv[i] = detail::segment_travel(cur, ends[i]);
          total += trv[i];
          cur = ends[i];
        }
        bool ok = true;
        cur = rq.theta_in;
        for (int i = 0; i < n && ok; ++i) {
          Scalar Ti = rq.T > Scalar(0) ? rq.T * trv[i] / total : Scalar(kManeuverPace) * trv[i];
          if (Ti < Scalar(kMinDuration)) Ti = Scalar(kMinDuration);
          const auto r = detail::general_segment(model.params, cur, ends[i], Ti);
          if (!r) {
            ok = false;
            last_fail = r.code();
            break;
          }
          segs[i] = r.value;
          cur = ends[i];
          if (has_range && !detail::joints_within(segs[i], rq.q_lo, rq.q_hi, 128)) {
            ok = false;
            ++rep.rejected_q1;
            last_fail = ErrorCode::JointRangeViolated;
          }
        }
        ++rep.candidates;
        if (!ok) continue;
        Scalar mg = Scalar(1);
        for (int i = 0; i < n; ++i) mg = segs[i].margin() < mg ? segs[i].margin() : mg;
        if (assemble_into(out, segs, n, lb, k)) {
          best_margin = mg;
          best_travel = total;
          best_lambda = lam;
        }
      }
    }
  }
  rep.last_refusal = last_fail;
  if (!out.valid) {
    if (last_fail == ErrorCode::JointRangeViolated)
      return Status::error(ErrorCode::JointRangeViolated,
                           "every maneuver found within max_segments leaves a joint range (checked densely on the "
                           "plans); allow more segments or wider ranges");
    return Status::error(ErrorCode::SegmentBudget,
                         any_geometric ? "no maneuver within max_segments could be planned (the segments' plans were "
                                         "refused: folds or sheets of the transform); allow more segments"
                                       : "no maneuver within max_segments reaches the goal's attitude (the summed "
                                         "reachable sets of the waypoints searched miss it); allow more segments");
  }
  if (has_range)
    for (int i = 0; i < out.n; ++i)
      if (!check_joint_ranges(out.seg[i], lim)) {
        out.valid = false;
        return Status::error(ErrorCode::JointRangeViolated,
                             "the maneuver found leaves a joint range between the screening samples; allow more "
                             "segments or wider ranges");
      }
  const auto e = evaluate(out, out.T);
  if (!e || !((e.value.theta - out.theta_fin).cwiseAbs().maxCoeff() <= goal_tolerance<Scalar>())) {
    out.valid = false;
    return Status::error(ErrorCode::GoalMissed, "the maneuver does not end at its goal within 1e-9 rad");
  }
  if (rq.use_limits) {
    const Status st = time_maneuver(out, rq.limits, rq.T);
    if (!st) {
      out.valid = false;
      return st;
    }
  }
  rep.turns = out.turns;
  rep.margin = best_margin;
  rep.joint_travel = best_travel;
  rep.lambda = best_lambda;
  return Status::success();
}

}  // namespace ffplan
