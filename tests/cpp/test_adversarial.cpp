// Families of inputs behind the wrong answers found by adversarial testing: plans that missed their
// goal on ill-conditioned parameters, a verifier singular for r0 > 0, reachable sets outside the angle
// range, values that escaped the range policy, degree overflow, and low-margin plans. Expected values
// come from the requested inputs themselves and from an independent first-principles integration of
// zero angular momentum (body positions and AutoDiff Jacobians, not Appendix A).
#include <catch2/catch.hpp>

#include <climits>
#include <cmath>
#include <random>

#include <ffplan/ffplan.hpp>
#include <ffplan/simulate.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;
using ffplan::ErrorCode;

namespace {

double log_uniform(std::mt19937& g, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(g));
}

// Parameters spread over many decades (all inside the supported ranges), CM mount.
Params wide_params(std::mt19937& g, double r0 = 0.0) {
  Params p;
  for (int i = 0; i < 3; ++i) {
    p.m(i) = log_uniform(g, 1e-6, 1e6);
    p.I(i) = log_uniform(g, 1e-6, 1e6);
    p.l(i) = log_uniform(g, 1e-3, 10);
    p.r(i) = log_uniform(g, 1e-3, 10);
  }
  p.r(0) = r0;
  return p;
}

// theta_0(T) by RK4 on zero angular momentum written from first principles: with theta = theta_0 (1, 1, 1) +
// (0, q1, q1 + q2), L = theta0_dot L(theta, (1, 1, 1)) + L(theta, (0, q1_dot, q1_dot + q2_dot)) = 0, where
// L(theta, (1, 1, 1)) is the locked system's inertia about its CM (> 0 for every configuration).
template <class PlanT>
double theta0_first_principles(const Params& p, const PlanT& pl, int n) {
  auto rate = [&](double t, double th0) {
    const auto st = ffplan::evaluate(pl, t).value;
    const Vec3 th = absolute(th0, st.q);
    const Vec3 rel(0, st.q_dot(0), st.q_dot(0) + st.q_dot(1));
    return -angular_momentum_fp(p, th, rel) / angular_momentum_fp(p, th, Vec3(1, 1, 1));
  };
  double th0 = pl.theta_in(0);
  const double h = pl.T / n;
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    const double k1 = rate(t, th0), k2 = rate(t + h / 2, th0 + h / 2 * k1), k3 = rate(t + h / 2, th0 + h / 2 * k2),
                 k4 = rate(t + h, th0 + h * k3);
    th0 += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return th0;
}

}  // namespace

TEST_CASE("every plan ends at its goal, over parameters spread across twelve decades", "[adversarial][planner]") {
  std::mt19937 g(20261216);
  int planned = 0, planned_mm = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Params p = wide_params(g);
    const auto model = ffplan::make_model(p);
    if (!model || !model.value.has_alpha) continue;
    std::uniform_real_distribution<double> ang(-3, 3);
    const Vec3 a(ang(g), ang(g), ang(g));
    Vec3 goal(0, ang(g), ang(g));
    const auto reach = ffplan::reachable_attitudes(p, a, goal(1), goal(2), ffplan::B4Bounds<double>::unbounded());
    if (!reach || reach.value.empty) continue;
    goal(0) = 0.5 * (reach.value.lo + reach.value.hi);
    INFO("trial " << trial << " m = " << p.m.transpose() << " I = " << p.I.transpose() << " l = " << p.l.transpose()
                  << " r = " << p.r.transpose());
    for (int mode = 0; mode < 2; ++mode) {
      auto rq = mode == 0 ? ffplan::PlanRequest<double>::max_margin(a, goal, 10.0)
                          : ffplan::PlanRequest<double>::with_b4(a, goal, 10.0, reach.value.at_lo.b4 * 0.5 + reach.value.at_hi.b4 * 0.5);
      const auto r = ffplan::plan(model.value, rq);
      if (!r) {
        // Refusals must say why in the core's categories; a numerical failure is never silent.
        CHECK((r.category() == ffplan::ErrorCategory::Infeasible || r.category() == ffplan::ErrorCategory::Numerical));
        continue;
      }
      const auto end = ffplan::evaluate(r.value, 10.0).value;
      REQUIRE((end.theta - goal).cwiseAbs().maxCoeff() <= ffplan::kGoalTolerance);
      const auto start = ffplan::evaluate(r.value, 0.0).value;
      REQUIRE((start.theta - a).cwiseAbs().maxCoeff() <= ffplan::kGoalTolerance);
      REQUIRE(end.theta_dot.cwiseAbs().maxCoeff() == 0.0);  // at rest at the end
      ++(mode == 0 ? planned_mm : planned);
    }
  }
  WARN("planned " << planned_mm << " (max margin) and " << planned << " (given b4) of 400 wide-range systems");
  REQUIRE(planned_mm > 40);
  REQUIRE(planned > 40);
}

TEST_CASE("the issue's reproducer: a max-margin plan on ill-conditioned parameters ends at its goal", "[adversarial]") {
  Params q;
  q.m << 1.0752946676745456e-06, 5.1588435921754675e-05, 4.737338690464759e-05;
  q.I << 21835.520610968113, 0.000304038875810088, 139913.13422740359;
  q.l << 0.8920849379776938, 9.326311514818912, 0.0035656872786404884;
  q.r << 0, 0.026789168513125454, 0.004586615772648635;
  const Vec3 a(-0.10988939676734466, -1.9768351823039545, -1.8380377929335217);
  const Vec3 goal(2.0055794579953043, -2.681918362528479, -2.1681880947996452);
  const auto r = ffplan::plan_max_margin(q, a, goal, 10.0);
  REQUIRE(r.ok());
  const auto end = ffplan::evaluate(r.value, 10.0).value;
  CHECK((end.theta - goal).cwiseAbs().maxCoeff() < 1e-12);
  const auto chk = ffplan::verify_attitude(r.value);
  REQUIRE(chk.ok());
  CHECK(chk.value.goal_error < 1e-8);
  CHECK(chk.value.joint_goal_error < 1e-12);
}

TEST_CASE("verify_attitude is regular for r0 > 0 and agrees with a first-principles integration", "[adversarial][cvode]") {
  // The system: the absolute-angle form of Eq. 4 is singular on this path (its theta0_dot coefficient
  // changes sign); Eq. 3 in relative coordinates is not.
  Params p;
  p.m << 18.918015201709917, 1.7661745639275794, 3.3420285524529336;
  p.I << 1.3245290705795272, 0.24021789360936469, 1.0070322996226064;
  p.l << 1.6850748919122531, 1.617701719844102, 0.20965466447881398;
  p.r << 0.919085413793169, 0.4234202592617004, 0.27285927829488016;
  const Vec3 a(-2.265466272775447, 1.8532974123975565, 2.885024882791609);
  const Vec3 goal(-2.1308494878312536, 1.9140194970767928, 2.5355860627824276);
  const auto model = ffplan::make_model(p);
  REQUIRE(model.ok());
  const auto r = ffplan::plan(model.value, ffplan::PlanRequest<double>::max_margin(a, goal, 10.0));
  REQUIRE(r.ok());
  const auto chk = ffplan::verify_attitude(r.value);
  REQUIRE(chk.ok());
  CHECK(chk.value.max_error < 1e-7);
  CHECK(chk.value.goal_error < 1e-7);
  CHECK(std::abs(theta0_first_principles(p, r.value, 4000) - goal(0)) < 1e-7);

  // And over random offset mounts.
  RandomParams rp(77);
  int checked = 0;
  for (int trial = 0; trial < 40 && checked < 12; ++trial) {
    const Params ps = rp.draw(rp.uni(0.1, 1.0));
    const Vec3 s = rp.angles();
    Vec3 e = s + Vec3(rp.uni(-0.3, 0.3), rp.uni(-0.6, 0.6), rp.uni(-0.6, 0.6));
    const auto m = ffplan::make_model(ps);
    if (!m) continue;
    auto rq = ffplan::PlanRequest<double>::max_margin(s, e, 10.0);
    rq.method = ffplan::MethodChoice::Numeric;  // plans any goal: the verifier is what is tested here
    const auto pl = ffplan::plan(m.value, rq);
    if (!pl) continue;
    const auto c = ffplan::verify_attitude(pl.value);
    INFO("trial " << trial);
    REQUIRE(c.ok());
    CHECK(c.value.max_error < 1e-7);
    CHECK(c.value.goal_error < 1e-7);
    CHECK(std::abs(theta0_first_principles(ps, pl.value, 2000) - c.value.theta0_final) < 1e-6);
    ++checked;
  }
  REQUIRE(checked >= 8);
}

TEST_CASE("reachable attitudes stay inside the supported angle range", "[adversarial][reach]") {
  // The system: a tiny spacecraft spun by a large arm; the physical interval lies near -5.4e5 rad.
  Params q;
  q.m << 3.3854251e-04, 7.91682994, 7.46902247e-03;
  q.I << 2.3873421e-05, 35.1518868, 0.163466936;
  q.l << 543.275528, 0.201685579, 8.24973621e-03;
  q.r << 0.0, 0.74513057, 0.05470749;
  const Vec3 a(-0.4800079294748998, 1.2935801896913794, 1.6649448262184094);
  const auto r = ffplan::reachable_attitudes(q, a, 1.6590943476929856, 1.9944167822922103,
                                             ffplan::B4Bounds<double>::unbounded());
  REQUIRE(r.ok());
  CHECK(r.value.empty);
  // Its single-segment bound (a physical statement) is still reported, outside the range.
  CHECK(r.value.bound_hi < -ffplan::kMaxAngle);
  // Over wide random systems: every reported interval lies within the range and its midpoint plans.
  std::mt19937 g(5);
  int n = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Params p = wide_params(g);
    std::uniform_real_distribution<double> ang(-3, 3);
    const Vec3 s(ang(g), ang(g), ang(g));
    const double t1 = ang(g), t2 = ang(g);
    const auto R = ffplan::reachable_attitudes(p, s, t1, t2, ffplan::B4Bounds<double>::unbounded());
    if (!R || R.value.empty) continue;
    INFO("trial " << trial);
    REQUIRE(R.value.lo >= -ffplan::kMaxAngle);
    REQUIRE(R.value.hi <= ffplan::kMaxAngle);
    const auto pl = ffplan::plan_max_margin(p, s, Vec3(0.5 * (R.value.lo + R.value.hi), t1, t2), 10.0);
    CHECK((pl.ok() || pl.category() == ffplan::ErrorCategory::Numerical));
    CHECK(pl.code() != ErrorCode::AngleOutOfRange);
    ++n;
  }
  REQUIRE(n > 20);
}

TEST_CASE("one range policy: no infinite or out-of-range value leaves the core", "[adversarial][ranges]") {
  const Params p = Params::paper_example();
  const auto a = ffplan::cm_coefficients(p).value;
  // u so large that theta_0 of the inverse is beyond the angle range (or infinite).
  for (double u : {1e300, -1e300, 1e6, 1e12}) {
    const auto r = ffplan::cm_inverse(a, u, 6.4, 1.0);
    INFO("u = " << u);
    REQUIRE(r.code() == ErrorCode::AngleOutOfRange);
  }
  // Tiny masses: alpha_0 tiny, the inverse's theta_0 overflows.
  Params t = p;
  t.m << 1e-12, 1e-12, 1e-12;
  t.I << 1e-12, 1e-12, 1e-12;
  const auto at = ffplan::cm_coefficients(t).value;
  const auto rt = ffplan::cm_inverse(at, 1e6, at.alpha1, 0.5);
  REQUIRE(!rt.ok());
  // Rates and accelerations.
  REQUIRE(ffplan::check_rates(Vec2(1e200, 0)).code == ErrorCode::RateOutOfRange);
  REQUIRE(ffplan::check_rates(Vec2(0, std::nan(""))).index == 1);
  REQUIRE(ffplan::check_rates(Vec2(1e6, -1e6)).ok());
  REQUIRE(ffplan::check_accelerations(Vec2(0, 2e12)).code == ErrorCode::RateOutOfRange);
  REQUIRE(ffplan::check_angles(Vec3(0, 1e300, 0)).code == ErrorCode::AngleOutOfRange);
  REQUIRE(ffplan::check_angles(Vec3(0, 0, INFINITY)).code == ErrorCode::AngleNotFinite);
  // A default plan is not evaluable: an error, not NaN.
  REQUIRE(ffplan::evaluate(ffplan::Plan<double>{}, 0.5).code() == ErrorCode::PlanInvalid);
  REQUIRE(ffplan::evaluate(ffplan::GeneralPlan<double>{}, 0.5).code() == ErrorCode::PlanInvalid);
  REQUIRE(ffplan::verify_attitude(ffplan::Plan<double>{}).code() == ErrorCode::PlanInvalid);
  REQUIRE(ffplan::simulate(ffplan::Plan<double>{}, p).code() == ErrorCode::PlanInvalid);
}

TEST_CASE("degrees at the ends of int are refused before any arithmetic", "[adversarial][reach]") {
  const Params p = Params::paper_example();
  const Vec3 a(10 * kDeg, 40 * kDeg, 45 * kDeg), b(-45 * kDeg, 60 * kDeg, 70 * kDeg);
  for (int degree : {INT_MIN, INT_MIN + 1, -1, 0, 3, 12, INT_MAX - 1, INT_MAX}) {
    INFO("degree " << degree);
    CHECK(ffplan::reachable_attitudes_degree(p, a, b(1), b(2), degree).code() == ErrorCode::DegreeInvalid);
    CHECK(ffplan::max_margin_shape(p, a, b, degree).code() == ErrorCode::DegreeInvalid);
    CHECK(ffplan::plan_max_margin(p, a, b, 10.0, degree).code() == ErrorCode::DegreeInvalid);
    auto rq = ffplan::PlanRequest<double>::max_margin(a, b, 10.0, degree);
    CHECK(ffplan::plan(ffplan::make_model(p).value, rq).code() == ErrorCode::DegreeInvalid);
  }
}

TEST_CASE("plans near a stretched arm carry a low-margin warning, and min_margin refuses them", "[adversarial]") {
  const Params p = Params::paper_example();
  const auto model = ffplan::make_model(p).value;
  const Vec3 a(10 * kDeg, 40 * kDeg, 45 * kDeg);
  const auto R = ffplan::reachable_attitudes(p, a, 60 * kDeg, 70 * kDeg, ffplan::B4Bounds<double>::unbounded()).value;
  // Just inside the upper end of the reachable interval, with the b4 found there: margin ~ 1e-7.
  const Vec3 goal(R.hi - 1e-7 * (R.hi - R.lo), 60 * kDeg, 70 * kDeg);
  ffplan::PlanReport<double> rep;
  const auto r = ffplan::plan(model, ffplan::PlanRequest<double>::max_margin(a, goal, 10.0), &rep);
  REQUIRE(r.ok());
  REQUIRE(rep.has_margin);
  CHECK(rep.margin < 1e-3);
  CHECK(rep.low_margin);
  // Independent margin: 1 - max |cos(theta_1 - theta_2)| on a dense grid of the plan.
  double worst = 0;
  for (int i = 0; i <= 4000; ++i) {
    const auto st = ffplan::evaluate(r.value, 10.0 * i / 4000).value;
    worst = std::max(worst, std::abs(std::cos(st.theta(1) - st.theta(2))));
  }
  CHECK(1 - worst >= rep.margin - 1e-9);
  auto rq = ffplan::PlanRequest<double>::max_margin(a, goal, 10.0);
  rq.min_margin = 1e-3;
  const auto refused = ffplan::plan(model, rq, &rep);
  CHECK(refused.code() == ErrorCode::MarginTooSmall);
  CHECK(refused.category() == ffplan::ErrorCategory::Infeasible);
  // The paper's example is not low-margin.
  const auto ex = ffplan::plan(model, ffplan::PlanRequest<double>::with_b4(a, Vec3(-45 * kDeg, 60 * kDeg, 70 * kDeg), 10.0, 1.0), &rep);
  REQUIRE(ex.ok());
  CHECK(!rep.low_margin);
}
