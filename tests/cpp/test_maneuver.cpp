// Maneuvers of several segments (maneuver.hpp): every maneuver ends at its goal (CVODE and an
// independent first-principles integration of zero angular momentum along the sampled joint motion),
// rests at every junction, holds its joint ranges on a dense grid and never has fewer segments than its
// reported lower bound; the structure the planner relies on (a segment's attitude interval does not
// depend on the attitude at its start) is checked against reachable_attitudes(); refusals name their bound.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <map>

#include <ffplan/ffplan.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;
using ffplan::ErrorCode;

namespace {

const Vec3 kStart(10 * kDeg, 40 * kDeg, 45 * kDeg);  // the paper's example start, q = (30, 5) deg

ffplan::ManeuverRequest<double> request_to(double theta0_fin, double range_deg, int max_segments = 8) {
  ffplan::ManeuverRequest<double> rq;
  rq.theta_in = kStart;
  rq.theta_fin = absolute(theta0_fin, Vec2(30 * kDeg, 5 * kDeg));  // the arm back in its start pose
  rq.q_lo = Vec2::Constant(-range_deg * kDeg);
  rq.q_hi = Vec2::Constant(range_deg * kDeg);
  rq.max_segments = max_segments;
  return rq;
}

// theta0 at the end of the maneuver by RK4 on zero angular momentum written from body positions
// (support.hpp), driven by the maneuver's sampled joint motion q(t), q_dot(t) only.
template <class MT>
double theta0_first_principles(const Params& p, const MT& m, int steps_per_segment) {
  auto rate = [&](double t, double th0) {
    const auto st = ffplan::evaluate(m, t).value;
    const Vec3 th = absolute(th0, st.q);
    const Vec3 rel(0, st.q_dot(0), st.q_dot(0) + st.q_dot(1));
    return -angular_momentum_fp(p, th, rel) / angular_momentum_fp(p, th, Vec3(1, 1, 1));
  };
  double th0 = m.theta_in(0);
  for (int s = 0; s < m.n; ++s) {
    const double h = (m.t0[s + 1] - m.t0[s]) / steps_per_segment;
    for (int i = 0; i < steps_per_segment; ++i) {
      const double t = m.t0[s] + i * h;
      const double k1 = rate(t, th0), k2 = rate(t + h / 2, th0 + h / 2 * k1), k3 = rate(t + h / 2, th0 + h / 2 * k2),
                   k4 = rate(t + h, th0 + h * k3);
      th0 += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  return th0;
}

double wrap_pi(double x) { return std::remainder(x, 2 * kPi); }

// Everything a maneuver must satisfy, from independent computations.
template <class MT>
void check_maneuver(const Params& p, const ffplan::ManeuverRequest<double>& rq, const MT& m,
                    const ffplan::ManeuverReport<double>& rep, bool integrate) {
  REQUIRE(m.valid);
  REQUIRE(m.n >= 1);
  REQUIRE(m.n <= rq.max_segments);
  REQUIRE(m.n >= rep.lower_bound_segments);
  REQUIRE(m.lower_bound_segments == rep.lower_bound_segments);
  // The end: the goal's joints exactly, its attitude modulo 2 pi (exactly without wrap).
  const auto end = ffplan::evaluate(m, m.T).value;
  const Vec2 dq = end.q - ffplan::relative_angles(rq.theta_fin);
  REQUIRE(dq.cwiseAbs().maxCoeff() < 1e-9);
  if (rq.wrap) REQUIRE(std::fabs(wrap_pi(end.theta(0) - rq.theta_fin(0))) < 1e-9);
  else REQUIRE(std::fabs(end.theta(0) - rq.theta_fin(0)) < 1e-9);
  REQUIRE((m.waypoint(0) - rq.theta_in).cwiseAbs().maxCoeff() < 1e-12);
  // Rest at every junction (and at both ends), and continuity across it.
  for (int i = 0; i <= m.n; ++i) {
    const auto st = ffplan::evaluate(m, m.t0[i]).value;
    REQUIRE(st.theta_dot.cwiseAbs().maxCoeff() < 1e-12);
    REQUIRE(st.q_ddot.cwiseAbs().maxCoeff() < 1e-9);
    if (i > 0 && i < m.n) {
      const auto before = ffplan::evaluate(m, m.t0[i] - 1e-9).value;
      REQUIRE((before.theta - st.theta).cwiseAbs().maxCoeff() < 1e-9);
      REQUIRE((st.theta - m.waypoint(i)).cwiseAbs().maxCoeff() < 1e-12);
    }
  }
  // Joint ranges on a dense grid of the whole maneuver.
  const int N = 20000;
  for (int i = 0; i <= N; ++i) {
    const auto st = ffplan::evaluate(m, m.T * i / N).value;
    for (int j = 0; j < 2; ++j) {
      INFO("t = " << m.T * i / N << " joint " << j << " q = " << st.q(j) / kDeg << " deg");
      REQUIRE(st.q(j) >= rq.q_lo(j) - 1e-9);
      REQUIRE(st.q(j) <= rq.q_hi(j) + 1e-9);
    }
  }
  if (!integrate) return;
  // CVODE on Eq. 3 against the reached goal (maneuvers last minutes and turn by radians: tight tolerances).
  ffplan::VerifyOptions vo;
  vo.rtol = 1e-12;
  vo.atol = 1e-14;
  vo.max_steps = 2000000;
  const auto vc = ffplan::verify_attitude(m, vo);
  REQUIRE(vc.ok());
  CHECK(vc.value.goal_error < 1e-8);
  CHECK(vc.value.joint_goal_error < 1e-9);
  // First principles: body positions, zero angular momentum, RK4.
  const double th0 = theta0_first_principles(p, m, 1500);
  CHECK(std::fabs(th0 - m.theta_fin(0)) < 1e-6);
  std::printf("  %d segments, T = %.1f s: CVODE goal error %.2e rad, first-principles RK4 %.2e rad\n", m.n, m.T,
              vc.value.goal_error, std::fabs(th0 - m.theta_fin(0)));
}

}  // namespace

TEST_CASE("maneuver: a segment's attitude interval does not depend on the attitude at its start", "[maneuver]") {
  const Params p = Params::paper_example();
  const Vec3 goal_joints(0, 60 * kDeg, 70 * kDeg);
  const auto r0 = ffplan::reachable_attitudes(p, kStart, goal_joints(1), goal_joints(2), ffplan::B4Bounds<double>::unbounded());
  REQUIRE(r0.ok());
  REQUIRE_FALSE(r0.value.empty);
  for (double shift : {-2.5, 0.7, 3.0}) {
    const Vec3 s = kStart + Vec3(shift, 0, 0);
    const auto r = ffplan::reachable_attitudes(p, s, goal_joints(1), goal_joints(2), ffplan::B4Bounds<double>::unbounded());
    REQUIRE(r.ok());
    CHECK(std::fabs((r.value.lo - shift) - r0.value.lo) < 1e-9);
    CHECK(std::fabs((r.value.hi - shift) - r0.value.hi) < 1e-9);
  }
  // And mean(h) over the path (the quantity the planner tabulates) depends on the end values of h only:
  // the same end values of h with another travel of w give the same interval of mean(h).
  const auto a = ffplan::cm_coefficients(p).value;
  double lo1, hi1, lo2, hi2;
  REQUIRE(ffplan::detail::mean_h_interval_uncached(p, a, 0.3, -0.6, lo1, hi1));
  Params q = p;
  q.m(0) = 7.0;  // another robot: the set is the same
  REQUIRE(ffplan::detail::mean_h_interval_uncached(q, ffplan::cm_coefficients(q).value, 0.3, -0.6, lo2, hi2));
  CHECK(std::fabs(lo1 - lo2) < 1e-9);
  CHECK(std::fabs(hi1 - hi2) < 1e-9);
  CHECK(lo1 > -1.0);
  CHECK(hi1 < 1.0);
}

TEST_CASE("maneuver: the paper's start, arm back in its start pose, verified end to end", "[maneuver]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  // The case: the single quartic segment cannot leave (-85.93, -43.05) deg with the arm at (60, 70).
  for (double deg = -180; deg < 180; deg += 45) {
    for (double range : {170.0, 150.0}) {
      const auto rq = request_to((deg + 7) * kDeg, range);
      ffplan::ManeuverReport<double> rep;
      const auto m = ffplan::plan_maneuver(model, rq, &rep);
      INFO("theta0_fin = " << deg + 7 << " deg, range +-" << range << " deg: " << m.message());
      if (!m) {
        // Only the segment budget may refuse a goal inside the ranges.
        REQUIRE((m.code() == ErrorCode::SegmentBudget || m.code() == ErrorCode::JointRangeViolated));
        continue;
      }
      check_maneuver(p, rq, m.value, rep, true);
    }
  }
}

TEST_CASE("maneuver: every final attitude on a 1 deg grid, |q| <= 170 deg, at most 8 segments", "[maneuver][sweep]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  std::map<int, int> hist;
  for (int deg = -180; deg < 180; ++deg) {
    const auto rq = request_to(deg * kDeg, 170.0);
    ffplan::ManeuverReport<double> rep;
    const auto m = ffplan::plan_maneuver(model, rq, &rep);
    INFO("theta0_fin = " << deg << " deg: " << m.message());
    REQUIRE(m.ok());
    REQUIRE(m.value.n >= rep.lower_bound_segments);
    const auto end = ffplan::evaluate(m.value, m.value.T).value;
    REQUIRE(std::fabs(wrap_pi(end.theta(0) - rq.theta_fin(0))) < 1e-9);
    REQUIRE((end.q - Vec2(30 * kDeg, 5 * kDeg)).cwiseAbs().maxCoeff() < 1e-9);
    ++hist[m.value.n];
  }
  for (const auto& kv : hist) std::printf("segments %d: %d attitudes\n", kv.first, kv.second);
}

TEST_CASE("maneuver: wrap=false reaches the exact attitude, not just modulo 2 pi", "[maneuver]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  auto rq = request_to(370 * kDeg, 170.0);
  rq.wrap = false;
  ffplan::ManeuverReport<double> rep;
  const auto m = ffplan::plan_maneuver(model, rq, &rep);
  if (m) {
    REQUIRE(m.value.turns == 0);
    check_maneuver(p, rq, m.value, rep, false);
  } else {
    REQUIRE(m.code() == ErrorCode::SegmentBudget);
  }
  rq.wrap = true;
  const auto mw = ffplan::plan_maneuver(model, rq, &rep);
  REQUIRE(mw.ok());
  REQUIRE(mw.value.turns == -1);  // 370 deg is 10 deg, one turn down
  if (m) REQUIRE(mw.value.n <= m.value.n);
  check_maneuver(p, rq, mw.value, rep, false);
}

TEST_CASE("maneuver: the lower bound is a bound: budgets below it are refused with SegmentBudget", "[maneuver]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  int far_refused = 0;
  for (double deg : {120.0, 150.0, -150.0, 175.0}) {
    auto rq = request_to(deg * kDeg, 120.0, 8);
    ffplan::ManeuverReport<double> rep;
    const auto m = ffplan::plan_maneuver(model, rq, &rep);
    INFO("deg " << deg << ": " << m.message());
    const int lb = rep.lower_bound_segments;
    REQUIRE(lb >= 1);
    if (m) REQUIRE(m.value.n >= lb);
    if (lb > 1) {
      rq.max_segments = lb - 1;
      const auto r = ffplan::plan_maneuver(model, rq, &rep);
      REQUIRE(r.code() == ErrorCode::SegmentBudget);
      REQUIRE(r.category() == ffplan::ErrorCategory::Infeasible);
      ++far_refused;
    }
  }
  REQUIRE(far_refused > 0);
  // One segment of the paper's kind cannot turn the spacecraft by 150 deg with the arm back in place.
  auto rq = request_to(160 * kDeg, 170.0, 1);
  const auto r = ffplan::plan_maneuver(model, rq);
  REQUIRE(r.code() == ErrorCode::SegmentBudget);
}

TEST_CASE("maneuver: refusals name what blocks", "[maneuver][errors]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  auto rq = request_to(50 * kDeg, 170.0);
  rq.max_segments = 0;
  REQUIRE(ffplan::plan_maneuver(model, rq).code() == ErrorCode::OptionInvalid);
  rq.max_segments = 9;
  REQUIRE(ffplan::plan_maneuver(model, rq).code() == ErrorCode::OptionInvalid);
  rq = request_to(50 * kDeg, 20.0);  // q1 = 30 deg is outside +-20 deg
  const auto out = ffplan::plan_maneuver(model, rq);
  REQUIRE(out.code() == ErrorCode::GoalOutsideJointRange);
  REQUIRE(out.category() == ffplan::ErrorCategory::Input);
  REQUIRE(out.status.index == 0);
  rq = request_to(50 * kDeg, 170.0);
  rq.theta_fin = absolute(50 * kDeg, Vec2(30 * kDeg, -5 * kDeg));  // the mirror branch
  REQUIRE(ffplan::plan_maneuver(model, rq).code() == ErrorCode::DifferentBranches);
  rq = request_to(50 * kDeg, 170.0);
  rq.q_lo(1) = 1.0;
  rq.q_hi(1) = 0.5;
  REQUIRE(ffplan::plan_maneuver(model, rq).code() == ErrorCode::LimitsInvalid);
  rq = request_to(50 * kDeg, 170.0);
  rq.theta_fin(0) = std::nan("");
  REQUIRE(ffplan::plan_maneuver(model, rq).code() == ErrorCode::AngleNotFinite);
  rq = request_to(50 * kDeg, 170.0);
  rq.T = 1e12;
  REQUIRE(ffplan::plan_maneuver(model, rq).code() == ErrorCode::DurationInvalid);
  Params off = p;
  off.r(0) = 0.3;
  const auto r = ffplan::plan_maneuver(ffplan::make_model(off).value, request_to(50 * kDeg, 170.0));
  REQUIRE(r.code() == ErrorCode::MethodInvalid);
  REQUIRE(std::string(r.message()).find("CM mount") != std::string::npos);
  static ffplan::GeneralManeuver<double> g;
  REQUIRE(ffplan::plan_maneuver_general(model, request_to(50 * kDeg, 170.0), g).code == ErrorCode::MethodInvalid);
  auto rq5 = request_to(50 * kDeg, 170.0);
  rq5.max_segments = 5;  // the offset mount's budget is 4
  REQUIRE(ffplan::plan_maneuver_general(ffplan::make_model(off).value, rq5, g).code == ErrorCode::OptionInvalid);
  REQUIRE_FALSE(g.valid);
}

TEST_CASE("maneuver: a given total T is split over the segments; default pace is the paper's", "[maneuver]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  auto rq = request_to(60 * kDeg, 170.0);
  rq.T = 42.0;
  const auto m = ffplan::plan_maneuver(model, rq);
  REQUIRE(m.ok());
  REQUIRE(m.value.T == Approx(42.0).epsilon(1e-12));
  double sum = 0;
  for (int i = 0; i < m.value.n; ++i) sum += m.value.seg[i].T;
  REQUIRE(sum == Approx(42.0).epsilon(1e-12));
  // The paper's own maneuver as a one-segment request: 10 s for its 80 deg of joint travel.
  ffplan::ManeuverRequest<double> one;
  one.theta_in = kStart;
  one.theta_fin = Vec3(-45 * kDeg, 60 * kDeg, 70 * kDeg);  // Section IV
  one.max_segments = 1;
  const auto m1 = ffplan::plan_maneuver(model, one);
  REQUIRE(m1.ok());
  REQUIRE(m1.value.n == 1);
  REQUIRE(m1.value.T == Approx(10.0).epsilon(1e-9));
  // Assembling refuses segments that do not chain.
  ffplan::Plan<double> two[2] = {m1.value.seg[0], m1.value.seg[0]};
  REQUIRE(ffplan::assemble_maneuver(two, 2).code() == ErrorCode::OptionInvalid);
  REQUIRE(ffplan::evaluate(ffplan::Maneuver<double>{}, 0.0).code() == ErrorCode::PlanInvalid);
}

namespace {

// The largest |tau_j| / tau_max and |q_dot_j| / q_dot_max of a maneuver-like object on a 1 kHz grid, the torques
// from the Lagrangian of first principles (support.hpp), not from the code under test.
template <class MT>
std::pair<double, double> usage_1khz(const Params& p, const MT& m, const ffplan::Limits<double>& L) {
  double ut = 0, ur = 0;
  const int N = static_cast<int>(m.T * 1000.0);
  for (int i = 0; i <= N; ++i) {
    const auto st = ffplan::evaluate(m, m.T * i / N).value;
    const Vec2 tau = torques_lagrange(p, st.q, st.q_dot, st.q_ddot);
    for (int j = 0; j < 2; ++j) {
      ut = std::max(ut, std::fabs(tau(j)) / L.tau_max(j));
      ur = std::max(ur, std::fabs(st.q_dot(j)) / L.q_dot_max(j));
    }
  }
  return {ut, ur};
}

}  // namespace

TEST_CASE("maneuver: limits give each segment its minimum duration; re-timing keeps the path", "[maneuver][limits]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  ffplan::Limits<double> L;
  L.tau_max = Vec2(1.0, 1.0);  // the example bounds
  L.q_dot_max = Vec2(0.5, 0.5);
  L.q_lo = Vec2::Constant(-170 * kDeg);
  L.q_hi = Vec2::Constant(170 * kDeg);
  auto rq = request_to(100 * kDeg, 1e9);  // no q_range of its own: the limits' ranges hold
  rq.use_limits = true;
  rq.limits = L;
  ffplan::ManeuverReport<double> rep;
  const auto m = ffplan::plan_maneuver(model, rq, &rep);
  REQUIRE(m.ok());
  REQUIRE(m.value.has_limits);
  rq.q_lo = L.q_lo;
  rq.q_hi = L.q_hi;
  check_maneuver(p, rq, m.value, rep, true);
  // Every bound held at 1 kHz (first-principles torques), and one of them reached in every segment: shorter
  // durations would break it (the scaling laws: rates ~ 1/T, torques ~ 1/T^2).
  const auto u = usage_1khz(p, m.value, L);
  CHECK(u.first <= 1 + 1e-4);
  CHECK(u.second <= 1 + 1e-9);
  for (int i = 0; i < m.value.n; ++i) {
    const auto& s = m.value.seg[i];
    double ut = 0, ur = 0;
    for (int k = 0; k <= 2000; ++k) {
      const auto st = ffplan::evaluate(s, s.T * k / 2000).value;
      const Vec2 tau = torques_lagrange(p, st.q, st.q_dot, st.q_ddot);
      for (int j = 0; j < 2; ++j) {
        ut = std::max(ut, std::fabs(tau(j)) / L.tau_max(j));
        ur = std::max(ur, std::fabs(st.q_dot(j)) / L.q_dot_max(j));
      }
    }
    INFO("segment " << i << ": torque usage " << ut << ", rate usage " << ur);
    CHECK(std::max(ut, ur) > 0.999);
    CHECK(m.value.usage[i] == 1.0);
    CHECK((m.value.active[i].kind == ffplan::BoundKind::Torque || m.value.active[i].kind == ffplan::BoundKind::Rate));
  }
  // A total T: the same paths, scaled; below the sum of the minimum durations it is refused.
  auto rqT = rq;
  rqT.T = 2 * m.value.T;
  const auto m2 = ffplan::plan_maneuver(model, rqT);
  REQUIRE(m2.ok());
  CHECK(m2.value.T == Approx(2 * m.value.T).epsilon(1e-9));
  rqT.T = 0.5 * m.value.T;
  CHECK(ffplan::plan_maneuver(model, rqT).code() == ErrorCode::DurationInvalid);
  // Re-timed: time-optimal, smooth and quintic; the final attitude unchanged to 1e-10, CVODE on the re-timed motion.
  static ffplan::ToppWorkspace<double> ws;
  static ffplan::RetimedManeuver<ffplan::Plan<double>> r;
  double T_of[3] = {0, 0, 0};
  const ffplan::TimingMethod methods[3] = {ffplan::TimingMethod::Quintic, ffplan::TimingMethod::TimeOptimal,
                                           ffplan::TimingMethod::Smooth};
  for (int k = 0; k < 3; ++k) {
    REQUIRE(ffplan::retime_maneuver(m.value, L, methods[k], ws, r).ok());
    T_of[k] = r.T;
    const auto end = ffplan::evaluate(r, r.T).value;
    CHECK(std::fabs(end.theta(0) - m.value.theta_fin(0)) < 1e-10);
    for (int i = 0; i <= r.n; ++i) CHECK(ffplan::evaluate(r, r.t0[i]).value.theta_dot.cwiseAbs().maxCoeff() < 1e-9);
    const auto uu = usage_1khz(p, r, L);
    CHECK(uu.first <= 1 + 1e-3);
    CHECK(uu.second <= 1 + 1e-6);
    ffplan::VerifyOptions vo;
    vo.rtol = 1e-12;
    vo.atol = 1e-14;
    vo.max_steps = 4000000;
    const auto vc = ffplan::verify_attitude(r, vo);
    REQUIRE(vc.ok());
    CHECK(vc.value.goal_error < 1e-8);
    std::printf("  retimed %s: T = %.2f s, CVODE goal error %.2e rad\n", ffplan::to_string(methods[k]), r.T,
                vc.value.goal_error);
  }
  CHECK(T_of[0] == Approx(m.value.T).epsilon(1e-12));  // quintic re-timing = the minimum durations
  CHECK(T_of[1] < T_of[0]);                              // the time-optimal law is faster than the quintic
  CHECK(T_of[2] > T_of[1]);                              // and smoothing costs time
  std::printf("  %d segments: minimum-T quintic %.2f s, time-optimal %.2f s, smooth %.2f s\n", m.value.n, T_of[0],
              T_of[1], T_of[2]);
}

TEST_CASE("maneuver: the offset mount, beyond the one-segment set, verified end to end", "[maneuver][general]") {
  Params p = Params::paper_example();
  p.r(0) = 0.5;  // Table 1 with the arm mounted 0.5 m from the spacecraft CM
  const auto model = ffplan::make_model(p).value;
  const Vec2 pose(30 * kDeg, 90 * kDeg);
  static ffplan::GeneralManeuver<double> m;
  int planned = 0;
  for (double deg : {0.0, 15.0, 30.0}) {
    ffplan::ManeuverRequest<double> rq;
    rq.theta_in = absolute(10 * kDeg, pose);
    rq.theta_fin = absolute(deg * kDeg, pose);  // the arm back in its start pose
    rq.q_lo = Vec2::Constant(-170 * kDeg);
    rq.q_hi = Vec2::Constant(170 * kDeg);
    ffplan::ManeuverReport<double> rep;
    const auto st = ffplan::plan_maneuver_general(model, rq, m, &rep);
    INFO("theta0_fin = " << deg << " deg: " << st.message);
    if (!st) {
      REQUIRE((st.code == ErrorCode::SegmentBudget || st.code == ErrorCode::JointRangeViolated));
      continue;
    }
    ++planned;
    // One segment of the general-mount planner cannot end there (its reachable set for the goal's arm angles,
    // general_reachability.hpp, excludes the goal's attitude).
    const auto one = ffplan::reachable_attitudes_general(p, rq.theta_in, rq.theta_fin(1), rq.theta_fin(2),
                                                         ffplan::B4Bounds<double>::unbounded());
    REQUIRE(one.ok());
    for (int i = 0; i < one.value.n; ++i)
      CHECK_FALSE((rq.theta_fin(0) > one.value.ok[i].lo && rq.theta_fin(0) < one.value.ok[i].hi));
    for (int i = 0; i < one.value.n_v; ++i)
      CHECK_FALSE((rq.theta_fin(0) > one.value.v[i].lo && rq.theta_fin(0) < one.value.v[i].hi));
    REQUIRE(m.n >= 2);
    check_maneuver(p, rq, m, rep, true);
  }
  REQUIRE(planned >= 2);
}

TEST_CASE("maneuver: float plans the same number of segments as double and ends at the goal to 1e-3 rad", "[maneuver][float]") {
  const auto rq = request_to(97 * kDeg, 170);
  const auto md = ffplan::plan_maneuver(ffplan::make_model(Params::paper_example()).value, rq);
  REQUIRE(md.ok());
  ffplan::ManeuverRequest<float> rf;
  rf.theta_in = rq.theta_in.cast<float>();
  rf.theta_fin = rq.theta_fin.cast<float>();
  rf.q_lo = rq.q_lo.cast<float>();
  rf.q_hi = rq.q_hi.cast<float>();
  rf.max_segments = rq.max_segments;
  const auto model_f = ffplan::make_model(ffplan::SystemParams<float>::paper_example());
  REQUIRE(model_f.ok());
  const auto mf = ffplan::plan_maneuver(model_f.value, rf);
  REQUIRE(mf.ok());
  CHECK(mf.value.n == md.value.n);
  const auto end = ffplan::evaluate(mf.value, mf.value.T);
  REQUIRE(end.ok());
  // the goal's attitude modulo 2 pi (wrap), the joints exactly
  const double d0 = std::remainder(double(end.value.theta(0)) - rq.theta_fin(0), 2 * M_PI);
  CHECK(std::fabs(d0) < 1e-3);
  for (int j = 1; j < 3; ++j)
    CHECK(std::fabs(std::remainder(double(end.value.theta(j)) - rq.theta_fin(j) - (double(end.value.theta(0)) - rq.theta_fin(0)), 2 * M_PI)) < 1e-3);
  for (int i = 0; i < mf.value.n; ++i) {  // at rest at every junction
    const auto s = ffplan::evaluate(mf.value.seg[i], mf.value.seg[i].T);
    REQUIRE(s.ok());
    CHECK(s.value.theta_dot.cwiseAbs().maxCoeff() < 1e-4f);
  }
}
