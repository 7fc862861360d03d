// Actuator and joint limits (limits.hpp) and time laws (time_optimal.hpp). Every bound is checked on
// 1 kHz samples with torques from the first-principles Lagrangian of support.hpp (torques_lagrange:
// the three bodies' kinetic energy from their positions, finite differences), not from dynamics.hpp;
// the final attitude of a re-timed plan is checked by CVODE; durations against bounds that do not use
// the code under test (fresh plans at nearby T, a rate-only lower bound by quadrature).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include <ffplan/ffplan.hpp>
#include <ffplan/limits.hpp>
#include <ffplan/simulate.hpp>
#include <ffplan/time_optimal.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;

namespace {

const Vec3 kIn = Vec3(10, 40, 45) * kDeg;
const Vec3 kFin = Vec3(-45, 60, 70) * kDeg;
using PlanD = ffplan::Plan<double>;
using LimitsD = ffplan::Limits<double>;

PlanD paper_plan(double T = 10.0) {
  const auto r = ffplan::plan(Params::paper_example(), kIn, kFin, T, 1.0);
  REQUIRE(r.ok());
  return r.value;
}

// The README example: |tau_i| <= 1 N m, |q_dot_i| <= 0.5 rad/s.
LimitsD readme_limits() {
  LimitsD L;
  L.tau_max << 1.0, 1.0;
  L.q_dot_max << 0.5, 0.5;
  return L;
}

// Large, so static (the core keeps them off the heap; 1001-knot laws are ~60 kB each).
ffplan::ToppWorkspace<double> g_ws;
ffplan::RetimedPlan<PlanD> g_r, g_r2;
ffplan::RetimedPlan<ffplan::GeneralPlan<double>> g_rg;

// Largest usage of each bound over 1 kHz samples (and t = T): independent torques (Lagrangian of the
// three bodies), the plan's rates and accelerations. Also the largest torque change between samples.
struct Usage {
  double tau[2] = {0, 0}, rate[2] = {0, 0}, acc[2] = {0, 0};
  double max_tau_step = 0;   // max over samples of |tau(t_k) - tau(t_k-1)|_inf, N m
  double model_gap = 0;      // max |tau_lagrange - tau_plan|, N m (the plan's own Eq. 1 against physics)
  double worst() const {
    return std::max({tau[0], tau[1], rate[0], rate[1], acc[0], acc[1]});
  }
};

template <class PlanT>
Usage usage_1khz(const PlanT& pl, const LimitsD& L) {
  Usage u;
  const Params p = pl.params;
  const int n = static_cast<int>(std::ceil(pl.T * 1000.0));
  Vec2 prev = Vec2::Zero();
  for (int k = 0; k <= n; ++k) {
    const double t = std::min(k * 1e-3, pl.T);
    const auto st = ffplan::evaluate(pl, t);
    REQUIRE(st.ok());
    const Vec2 tau = torques_lagrange(p, st.value.q, st.value.q_dot, st.value.q_ddot);
    u.model_gap = std::max(u.model_gap, (tau - st.value.tau).cwiseAbs().maxCoeff());
    for (int j = 0; j < 2; ++j) {
      u.tau[j] = std::max(u.tau[j], std::fabs(tau(j)) / L.tau_max(j));
      u.rate[j] = std::max(u.rate[j], std::fabs(st.value.q_dot(j)) / L.q_dot_max(j));
      if (L.has_q_ddot_bound(j)) u.acc[j] = std::max(u.acc[j], std::fabs(st.value.q_ddot(j)) / L.q_ddot_max(j));
    }
    if (k > 0) u.max_tau_step = std::max(u.max_tau_step, (tau - prev).cwiseAbs().maxCoeff());
    prev = tau;
  }
  return u;
}

// Brute-force extremes of q_j over the path (100001 uniform times of the plan).
template <class PlanT>
void q_extremes(const PlanT& pl, Vec2& lo, Vec2& hi) {
  lo = Vec2::Constant(1e300);
  hi = Vec2::Constant(-1e300);
  for (int k = 0; k <= 100000; ++k) {
    const Vec2 q = ffplan::evaluate(pl, pl.T * k / 100000.0).value.q;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
}

}  // namespace

TEST_CASE("Limits::validate names the field and returns the offending value", "[limits]") {
  LimitsD ok = readme_limits();
  CHECK(ok.validate().ok());
  ok.q_ddot_max << 2.0, std::numeric_limits<double>::infinity();
  ok.q_lo << -1.0, -std::numeric_limits<double>::infinity();
  ok.q_hi << 1.0, 3.0;
  CHECK(ok.validate().ok());
  struct Bad {
    void (*edit)(LimitsD&);
    const char* field;
    double value;
  };
  const double nan = std::nan("");
  const Bad cases[] = {
      {[](LimitsD& L) { L.tau_max(0) = -1; }, "tau_max[0]", -1},
      {[](LimitsD& L) { L.tau_max(1) = 0; }, "tau_max[1]", 0},
      {[](LimitsD& L) { L.tau_max(1) = std::numeric_limits<double>::infinity(); }, "tau_max[1]",
       std::numeric_limits<double>::infinity()},
      {[](LimitsD& L) { L.q_dot_max(0) = -0.5; }, "q_dot_max[0]", -0.5},
      {[](LimitsD& L) { L.q_ddot_max(1) = -2; }, "q_ddot_max[1]", -2},
      {[](LimitsD& L) { L.q_lo(0) = 1; L.q_hi(0) = 1; }, "q_range[0]", 1},
      {[](LimitsD& L) { L.q_lo(1) = 2; L.q_hi(1) = -2; }, "q_range[1]", -2},
  };
  for (const Bad& b : cases) {
    LimitsD L = readme_limits();
    b.edit(L);
    double got = 12345;
    const ffplan::Status st = L.validate(&got);
    INFO(b.field);
    CHECK(st.code == ffplan::ErrorCode::LimitsInvalid);
    CHECK(std::string(st.message).find(b.field) == 0);
    CHECK((got == b.value || (std::isinf(got) && std::isinf(b.value))));
  }
  LimitsD L = readme_limits();
  L.q_dot_max(1) = nan;
  double got = 0;
  CHECK(L.validate(&got).code == ffplan::ErrorCode::LimitsInvalid);
  CHECK(std::isnan(got));
  CHECK(std::string(ffplan::to_string(ffplan::ErrorCode::RetimingStalled)) == "RetimingStalled");
  CHECK(ffplan::minimum_duration(paper_plan(), LimitsD{}).code() == ffplan::ErrorCode::LimitsInvalid);
}

TEST_CASE("minimum_duration: the shortest quintic, checked with fresh plans and first-principles torques",
          "[limits]") {
  const Params p = Params::paper_example();
  const LimitsD L = readme_limits();
  // The same answer from plans of very different T (the scaling laws are exact).
  const auto md = ffplan::minimum_duration(paper_plan(10.0), L);
  REQUIRE(md.ok());
  const auto md2 = ffplan::minimum_duration(paper_plan(37.0), L);
  REQUIRE(md2.ok());
  CHECK(md.value.T == Approx(md2.value.T).epsilon(1e-12));
  WARN("minimum-T quintic: T = " << md.value.T << " s, active " << ffplan::to_string(md.value.active.kind)
                                 << " of joint " << md.value.active.joint + 1 << " at t = " << md.value.t_active);
  CHECK(md.value.active.kind == ffplan::BoundKind::Rate);
  CHECK(md.value.active.joint == 0);
  // A fresh plan at T (not a copy): every bound holds at 1 kHz, and the active one is reached.
  const Usage at = usage_1khz(ffplan::plan(p, kIn, kFin, md.value.T, 1.0).value, L);
  CHECK(at.worst() <= 1 + 1e-9);
  CHECK(at.rate[0] >= 1 - 1e-6);
  CHECK(at.model_gap < 1e-8);
  CHECK(at.tau[0] == Approx(md.value.usage_tau(0)).epsilon(1e-6));
  CHECK(at.rate[1] == Approx(md.value.usage_rate(1)).epsilon(1e-6));
  // 1e-5 shorter: the active bound is exceeded.
  const Usage below = usage_1khz(ffplan::plan(p, kIn, kFin, md.value.T * (1 - 1e-5), 1.0).value, L);
  CHECK(below.rate[0] > 1 + 5e-6);
  // A torque-limited case: T scales as sqrt(peak torque / bound).
  LimitsD Lt = L;
  Lt.tau_max << 0.05, 1.0;
  Lt.q_dot_max << 10, 10;
  const auto mt = ffplan::minimum_duration(paper_plan(), Lt);
  REQUIRE(mt.ok());
  CHECK(mt.value.active.kind == ffplan::BoundKind::Torque);
  CHECK(mt.value.active.joint == 0);
  const Usage ut = usage_1khz(mt.value.plan, Lt);
  CHECK(ut.worst() <= 1 + 1e-9);
  CHECK(ut.tau[0] >= 1 - 1e-6);
  const Usage ut2 = usage_1khz(ffplan::plan(p, kIn, kFin, mt.value.T * (1 - 1e-5), 1.0).value, Lt);
  CHECK(ut2.tau[0] > 1 + 1e-5);
  // An acceleration bound.
  LimitsD La = L;
  La.q_ddot_max << 0.01, 0.01;
  const auto ma = ffplan::minimum_duration(paper_plan(), La);
  REQUIRE(ma.ok());
  CHECK(ma.value.active.kind == ffplan::BoundKind::Acceleration);
  CHECK(usage_1khz(ma.value.plan, La).worst() <= 1 + 1e-9);
}

TEST_CASE("joint ranges: the path is rejected with the joint, the time and the value", "[limits]") {
  const PlanD pl = paper_plan();
  Vec2 lo, hi;
  q_extremes(pl, lo, hi);
  LimitsD L = readme_limits();
  L.q_lo = lo - Vec2::Constant(1e-6);
  L.q_hi = hi + Vec2::Constant(1e-6);
  CHECK(ffplan::check_joint_ranges(pl, L).ok());
  CHECK(ffplan::minimum_duration(pl, L).ok());
  L.q_hi(1) = hi(1) - 0.01;
  ffplan::RangeViolation<double> where;
  const auto md = ffplan::minimum_duration(pl, L, &where);
  CHECK(md.code() == ffplan::ErrorCode::JointRangeViolated);
  CHECK(std::string(md.message()).find("joint 2") != std::string::npos);
  CHECK(where.joint == 1);
  CHECK(where.above);
  CHECK(where.bound == L.q_hi(1));
  CHECK(where.value >= hi(1) - 1e-12);           // the refined maximum is at least the brute-force one
  CHECK(where.value == Approx(hi(1)).margin(1e-8));
  CHECK(ffplan::evaluate(pl, where.t).value.q(1) == Approx(where.value).margin(1e-12));
  // q2 of a CM path is decided exactly (from the exact h range): the brute-force maximum, 1e-7 either side.
  L.q_hi(1) = hi(1) + 1e-7;
  CHECK(ffplan::check_joint_ranges(pl, L).ok());
  L.q_hi(1) = hi(1) - 1e-7;
  CHECK(ffplan::check_joint_ranges(pl, L).code == ffplan::ErrorCode::JointRangeViolated);
  L.q_hi(1) = hi(1) + 1;
  L.q_lo(0) = lo(0) + 0.02;
  CHECK(ffplan::check_joint_ranges(pl, L, &where).code == ffplan::ErrorCode::JointRangeViolated);
  CHECK(where.joint == 0);
  CHECK(!where.above);
  CHECK(where.value == Approx(lo(0)).margin(1e-8));
  CHECK(ffplan::retime_time_optimal(pl, L, g_ws, g_r).code == ffplan::ErrorCode::JointRangeViolated);
  WARN("paper path: q1 in [" << lo(0) / kDeg << ", " << hi(0) / kDeg << "] deg, q2 in [" << lo(1) / kDeg << ", "
                             << hi(1) / kDeg << "] deg");
}

TEST_CASE("time-optimal re-timing: every bound at 1 kHz (first-principles torques), shorter than the quintic",
          "[limits][topp]") {
  const PlanD pl = paper_plan();
  const LimitsD L = readme_limits();
  REQUIRE(ffplan::retime_time_optimal(pl, L, g_ws, g_r).ok());
  const auto& law = g_r.law;
  const double Tq = ffplan::minimum_duration(pl, L).value.T;
  WARN("paper path, |tau| <= 1 N m, |q_dot| <= 0.5 rad/s: minimum-T quintic " << Tq << " s, time-optimal " << g_r.T
                                                                               << " s (stretch - 1 = " << law.stretch - 1
                                                                               << ")");
  CHECK(g_r.T < 0.85 * Tq);
  const Usage u = usage_1khz(g_r, L);
  CHECK(u.worst() <= 1 + 1e-9);
  CHECK(u.worst() >= 1 - 1e-6);  // something is active (the time law is not slack)
  CHECK(u.model_gap < 1e-8);
  CHECK(u.max_tau_step > 0.5);   // bang-bang torques
  // A lower bound that does not use the code under test: along any timing s_dot <= q_dot_max / |q_s|, so
  // T >= int max_j |q_j_dot(t)| / q_dot_max_j dt over the base plan (reparametrisation-invariant).
  double lb = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const auto a = ffplan::evaluate(pl, pl.T * k / n).value, b = ffplan::evaluate(pl, pl.T * (k + 1) / n).value;
    const double fa = std::max(std::fabs(a.q_dot(0)) / L.q_dot_max(0), std::fabs(a.q_dot(1)) / L.q_dot_max(1));
    const double fb = std::max(std::fabs(b.q_dot(0)) / L.q_dot_max(0), std::fabs(b.q_dot(1)) / L.q_dot_max(1));
    lb += 0.5 * (fa + fb) * pl.T / n;
  }
  WARN("rate-only lower bound " << lb << " s");
  CHECK(g_r.T >= lb);
  CHECK(g_r.T <= 1.2 * lb);
  // The per-interval report: rate-limited cruise and torque-limited ends.
  int n_rate = 0, n_tau = 0;
  for (int i = 0; i + 1 < law.n; ++i) {
    n_rate += law.active[i].kind == ffplan::BoundKind::Rate;
    n_tau += law.active[i].kind == ffplan::BoundKind::Torque;
    CHECK(law.usage[i] <= 1 + 1e-12);
  }
  CHECK(n_rate > 100);
  CHECK(n_tau > 10);
  CHECK(n_rate + n_tau == law.n - 1);
  // Rest to rest, the same end points.
  const auto s0 = ffplan::evaluate(g_r, 0.0).value, s1 = ffplan::evaluate(g_r, g_r.T).value;
  CHECK((s0.theta - ffplan::evaluate(pl, 0.0).value.theta).cwiseAbs().maxCoeff() == 0);
  CHECK((s1.theta - ffplan::evaluate(pl, pl.T).value.theta).cwiseAbs().maxCoeff() == 0);
  CHECK(s0.q_dot.cwiseAbs().maxCoeff() == 0);
  CHECK(s1.q_dot.cwiseAbs().maxCoeff() == 0);
}

TEST_CASE("time-optimal re-timing: rates and accelerations are the derivatives of the angles; t(s) inverts s(t)",
          "[limits][topp]") {
  const PlanD pl = paper_plan();
  REQUIRE(ffplan::retime_time_optimal(pl, readme_limits(), g_ws, g_r).ok());
  RandomParams rng(7);
  double e1 = 0, e2 = 0, e3 = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = rng.uni(0.01, g_r.T - 0.01), h = 1e-5;
    const auto a = ffplan::evaluate(g_r, t - h).value, b = ffplan::evaluate(g_r, t + h).value, c = ffplan::evaluate(g_r, t).value;
    e1 = std::max(e1, ((b.theta - a.theta) / (2 * h) - c.theta_dot).cwiseAbs().maxCoeff());
    e3 = std::max(e3, std::fabs(ffplan::time_at(g_r.law, ffplan::law_at(g_r.law, t).s) - t));
  }
  for (int i = 0; i + 1 < g_r.law.n; i += 7) {  // accelerations inside intervals (s_ddot jumps at the knots)
    const double t = g_r.law.stretch * 0.5 * (g_r.law.t[i] + g_r.law.t[i + 1]), h = 1e-7;
    const auto a = ffplan::evaluate(g_r, t - h).value, b = ffplan::evaluate(g_r, t + h).value, c = ffplan::evaluate(g_r, t).value;
    e2 = std::max(e2, ((b.theta_dot - a.theta_dot) / (2 * h) - c.theta_ddot).cwiseAbs().maxCoeff());
  }
  CHECK(e1 < 1e-5);  // O(h * jump of theta_ddot) where a knot falls inside [t - h, t + h]
  CHECK(e2 < 1e-6);
  CHECK(e3 < 1e-9);
}

TEST_CASE("time-optimal re-timing: the final attitude is unchanged (CVODE on Eq. 4, 1e-10 rad)", "[limits][topp][cvode]") {
  const PlanD pl = paper_plan();
  REQUIRE(ffplan::retime_time_optimal(pl, readme_limits(), g_ws, g_r).ok());
  ffplan::VerifyOptions o;
  o.rtol = 1e-14;  // the re-timed rates have 1000 kinks (s_ddot jumps): CVODE needs tight tolerances there
  o.atol = 1e-16;
  o.max_steps = 2000000;
  const auto v = ffplan::verify_attitude(g_r, o);
  REQUIRE(v.ok());
  const double theta0_end = ffplan::evaluate(pl, pl.T).value.theta(0);
  WARN("CVODE on the re-timed plan: final error " << v.value.final_error << " rad, theta0(T) - theta0 of the quintic plan "
                                                  << v.value.theta0_final - theta0_end);
  CHECK(v.value.final_error < 1e-10);
  CHECK(std::fabs(v.value.theta0_final - theta0_end) < 1e-10);
  CHECK(v.value.max_error < 1e-10);
  // Forward simulation of the bang-bang feed-forward torques on the full three-body model.
  ffplan::SimOptions so;
  so.rtol = 1e-12;
  so.atol = 1e-14;
  so.max_steps = 5000000;
  const auto sim = ffplan::simulate(g_r, Params::paper_example(), so);
  REQUIRE(sim.ok());
  WARN("simulate: tracking " << sim.value.max_tracking_error_full << " rad, final attitude "
                             << sim.value.final_attitude_error_full << " rad");
  CHECK(sim.value.max_tracking_error_full < 1e-6);
}

TEST_CASE("time-optimal re-timing: grid refinement and the other time laws", "[limits][topp]") {
  const PlanD pl = paper_plan();
  const LimitsD L = readme_limits();
  double T[3];
  const int ns[3] = {251, 501, 1001};
  for (int k = 0; k < 3; ++k) {
    REQUIRE(ffplan::retime_time_optimal(pl, L, g_ws, g_r, ns[k]).ok());
    T[k] = g_r.T;
    CHECK(usage_1khz(g_r, L).worst() <= 1 + 1e-9);
  }
  WARN("time-optimal T on 251 / 501 / 1001 knots: " << T[0] << " " << T[1] << " " << T[2]);
  CHECK(T[0] > T[1]);  // the discretisation is conservative: first order in the knot spacing
  CHECK(T[1] > T[2]);
  CHECK(T[1] - T[2] < 0.7 * (T[0] - T[1]));
  CHECK(T[1] - T[2] < 5e-3 * T[2]);
  // The quintic as a RetimedPlan is the minimum-duration plan.
  REQUIRE(ffplan::retime_quintic(pl, L, g_r2).ok());
  const auto md = ffplan::minimum_duration(pl, L).value;
  CHECK(g_r2.T == md.T);
  CHECK((ffplan::evaluate(g_r2, 3.0).value.tau - ffplan::evaluate(md.plan, 3.0).value.tau).cwiseAbs().maxCoeff() == 0);
  CHECK(ffplan::law_at(g_r2.law, 3.0).s == Approx(10 * std::pow(3.0 / md.T, 3) - 15 * std::pow(3.0 / md.T, 4) + 6 * std::pow(3.0 / md.T, 5)));
  // Options.
  CHECK(ffplan::retime_time_optimal(pl, L, g_ws, g_r, 1).code == ffplan::ErrorCode::OptionInvalid);
  CHECK(ffplan::retime_time_optimal(pl, L, g_ws, g_r, ffplan::kMaxToppKnots + 1).code == ffplan::ErrorCode::OptionInvalid);
  CHECK(ffplan::retime_smooth(pl, L, g_ws, g_r, -1.0).code == ffplan::ErrorCode::OptionInvalid);
  CHECK(ffplan::retime_smooth(pl, L, g_ws, g_r, std::nan("")).code == ffplan::ErrorCode::OptionInvalid);
  LimitsD bad = L;
  bad.tau_max(0) = 0;
  CHECK(ffplan::retime_time_optimal(pl, bad, g_ws, g_r).code == ffplan::ErrorCode::LimitsInvalid);
}

TEST_CASE("smoothed time law: continuous torques within the bounds, a little slower", "[limits][smooth]") {
  const PlanD pl = paper_plan();
  const LimitsD L = readme_limits();
  REQUIRE(ffplan::retime_time_optimal(pl, L, g_ws, g_r).ok());
  const Usage uo = usage_1khz(g_r, L);
  const ffplan::Status ss = ffplan::retime_smooth(pl, L, g_ws, g_r2, 0.0);  // window 0: 5 % of the time-optimal T
  INFO(ss.message);
  REQUIRE(ss.ok());
  const double Tq = ffplan::minimum_duration(pl, L).value.T;
  WARN("smoothed (window " << g_r2.law.window << " s): T = " << g_r2.T << " s against " << g_r.T << " s time-optimal, "
                           << Tq << " s quintic");
  CHECK(g_r2.law.window == Approx(0.05 * g_r.law.t_raw));
  CHECK(g_r2.T > g_r.T);
  CHECK(g_r2.T < Tq);
  const Usage us = usage_1khz(g_r2, L);
  CHECK(us.worst() <= 1 + 1e-9);
  CHECK(us.worst() >= 1 - 1e-6);
  WARN("largest torque change between 1 kHz samples: " << us.max_tau_step << " N m smoothed, " << uo.max_tau_step
                                                       << " N m time-optimal");
  CHECK(us.max_tau_step < 0.01);
  ffplan::VerifyOptions o;
  o.rtol = 1e-13;
  o.atol = 1e-15;
  const auto v = ffplan::verify_attitude(g_r2, o);
  REQUIRE(v.ok());
  CHECK(std::fabs(v.value.theta0_final - ffplan::evaluate(pl, pl.T).value.theta(0)) < 1e-10);
}

TEST_CASE("re-timing a general-mount plan (numeric and analytic) keeps its bounds and end", "[limits][general]") {
  Params p = Params::paper_example();
  p.r(0) = 0.5;
  const LimitsD L = readme_limits();
  const auto num = ffplan::plan_numeric(p, kIn, kFin, 10.0);
  REQUIRE(num.ok());
  const auto ana = ffplan::plan_general(p, kIn, Vec3(-25 * kDeg, kFin(1), kFin(2)), 10.0, 1.0);
  REQUIRE(ana.ok());
  for (const auto* pl : {&num.value, &ana.value}) {
    INFO(ffplan::to_string(pl->method));
    REQUIRE(ffplan::retime_time_optimal(*pl, L, g_ws, g_rg, 501).ok());
    CHECK(g_rg.T < ffplan::minimum_duration(*pl, L).value.T);
    CHECK(usage_1khz(g_rg, L).worst() <= 1 + 1e-9);
    ffplan::VerifyOptions o;
    o.rtol = 1e-14;
    o.atol = 1e-16;
    o.max_steps = 2000000;
    const auto v = ffplan::verify_attitude(g_rg, o);
    REQUIRE(v.ok());
    CHECK(v.value.final_error < 1e-9);
  }
}

TEST_CASE("float: the time-optimal law of the float plan follows the double one", "[limits][float]") {
  static ffplan::ToppWorkspace<float> ws;
  static ffplan::RetimedPlan<ffplan::Plan<float>> rf;
  const auto pf = ffplan::plan(ffplan::SystemParams<float>::paper_example(), kIn.cast<float>().eval(),
                               kFin.cast<float>().eval(), 10.0f, 1.0f);
  REQUIRE(pf.ok());
  ffplan::Limits<float> L;
  L.tau_max << 1, 1;
  L.q_dot_max << 0.5f, 0.5f;
  REQUIRE(ffplan::retime_time_optimal(pf.value, L, ws, rf, 201).ok());
  REQUIRE(ffplan::retime_time_optimal(paper_plan(), readme_limits(), g_ws, g_r, 201).ok());
  CHECK(double(rf.T) == Approx(g_r.T).epsilon(1e-4));
  const auto mf = ffplan::minimum_duration(pf.value, L);
  REQUIRE(mf.ok());
  CHECK(double(mf.value.T) == Approx(ffplan::minimum_duration(paper_plan(), readme_limits()).value.T).epsilon(1e-4));
}

TEST_CASE("random robots, goals and limits: every law within its bounds at 1 kHz", "[limits][random]") {
  RandomParams rng(2024);
  int planned = 0;
  for (int trial = 0; trial < 400 && planned < 6; ++trial) {
    const Params p = rng.draw(0.0);
    const Vec3 a = rng.angles(1.0), b = a + Vec3(rng.uni(-1, 1), rng.uni(-0.6, 0.6), rng.uni(-0.6, 0.6));
    const auto pl = ffplan::plan(p, a, b, 10.0, rng.uni(-5, 5));
    if (!pl.ok()) continue;
    ++planned;
    LimitsD L;
    L.tau_max << rng.uni(0.2, 5), rng.uni(0.2, 5);
    L.q_dot_max << rng.uni(0.1, 1), rng.uni(0.1, 1);
    if (planned % 2) L.q_ddot_max << rng.uni(0.05, 1), rng.uni(0.05, 1);
    INFO("trial " << trial);
    const auto md = ffplan::minimum_duration(pl.value, L);
    REQUIRE(md.ok());
    REQUIRE(ffplan::retime_time_optimal(pl.value, L, g_ws, g_r, 401).ok());
    REQUIRE(ffplan::retime_smooth(pl.value, L, g_ws, g_r2, 0.0, 401).ok());
    CHECK(g_r.T <= md.value.T);
    CHECK(g_r.T <= g_r2.T);
    const Usage uq = usage_1khz(md.value.plan, L), uo = usage_1khz(g_r, L), us = usage_1khz(g_r2, L);
    CHECK(uq.worst() <= 1 + 1e-9);
    CHECK(uo.worst() <= 1 + 1e-9);
    CHECK(us.worst() <= 1 + 1e-9);
    CHECK(uo.worst() >= 1 - 1e-3);
  }
  CHECK(planned == 6);
}
