// The core instantiated with float: the paper's example plans and evaluates, with tolerances set
// by float rounding, and its attitude agrees with CVODE (run in double on the float plan).
#include <catch2/catch.hpp>

#include <ffplan/ffplan.hpp>
#ifdef FFPLAN_TEST_HAVE_VERIFY
#include <ffplan/verify.hpp>
#endif

#include "support.hpp"

using namespace fftest;

namespace {
using Vec3f = ffplan::Vector3<float>;
const float kDegF = float(kDeg);
const Vec3f kThetaInF = Vec3f(10, 40, 45) * kDegF;
const Vec3f kThetaFinF = Vec3f(-45, 60, 70) * kDegF;

ffplan::Plan<float> float_plan() {
  const auto r = ffplan::plan(ffplan::SystemParams<float>::paper_example(), kThetaInF, kThetaFinF, 10.0f, 1.0f);
  REQUIRE(r.ok());
  return r.value;
}
}  // namespace

TEST_CASE("float: parameters validate, coefficients match the double computation", "[float]") {
  const auto pf = ffplan::SystemParams<float>::paper_example();
  REQUIRE(pf.validate().ok());
  const auto af = ffplan::cm_coefficients(pf);
  REQUIRE(af.ok());
  // alpha from the first-principles KE matrix in double.
  const Mat3 K = ke_matrix_ad(Params::paper_example(), Vec3(0, 0.4, 0.4));
  REQUIRE(std::abs(af.value.alpha0 - K(0, 0)) < 1e-5 * K(0, 0));
  REQUIRE(std::abs(af.value.alpha1 - K(1, 1)) < 1e-5 * K(1, 1));
  REQUIRE(std::abs(af.value.alpha2 - K(2, 2)) < 1e-5 * K(2, 2));
  REQUIRE(std::abs(af.value.alpha3 - K(1, 2)) < 1e-5 * K(1, 1));
  ffplan::SystemParams<float> bad = pf;
  bad.m(1) = -1.0f;
  REQUIRE(bad.validate().code == ffplan::ErrorCode::MassNotPositive);
}

TEST_CASE("float: the paper example plans, evaluates, meets its end points and keeps zero momentum", "[float]") {
  const auto pl = float_plan();
  const auto r0 = ffplan::evaluate(pl, 0.0f), r1 = ffplan::evaluate(pl, 10.0f);
  REQUIRE(r0.ok());
  REQUIRE(r1.ok());
  REQUIRE((r0.value.theta - kThetaInF).cwiseAbs().maxCoeff() < 1e-5f);
  REQUIRE((r1.value.theta - kThetaFinF).cwiseAbs().maxCoeff() < 1e-5f);
  REQUIRE(r0.value.theta_dot.cwiseAbs().maxCoeff() < 1e-6f);
  REQUIRE(r1.value.theta_dot.cwiseAbs().maxCoeff() < 1e-6f);
  REQUIRE(std::abs(r0.value.h - std::cos(5 * kDeg)) < 1e-6);
  REQUIRE(std::abs(r1.value.h - std::cos(10 * kDeg)) < 1e-6);
  REQUIRE(ffplan::evaluate(pl, std::numeric_limits<float>::quiet_NaN()).code() == ffplan::ErrorCode::TimeNotFinite);
  const Params p = Params::paper_example();
  double worst_L = 0, worst_tau = 0;
  for (int i = 0; i <= 500; ++i) {
    const float t = 10.0f * float(i) / 500.0f;
    const auto s = ffplan::evaluate(pl, t);
    REQUIRE(s.ok());
    REQUIRE(s.value.theta.allFinite());
    REQUIRE(s.value.tau.allFinite());
    const Vec3 th = s.value.theta.cast<double>(), thd = s.value.theta_dot.cast<double>();
    worst_L = std::max(worst_L, std::abs(angular_momentum_fp(p, th, thd)));
    // Against torques from the first-principles Lagrangian at the float state.
    const Vec2 ref = torques_lagrange(p, s.value.q.cast<double>(), s.value.q_dot.cast<double>(),
                                      s.value.q_ddot.cast<double>());
    worst_tau = std::max(worst_tau, (s.value.tau.cast<double>() - ref).cwiseAbs().maxCoeff());
  }
  WARN("float plan: max |L| = " << worst_L << ", max |tau - Lagrange| = " << worst_tau);
  REQUIRE(worst_L < 1e-5);
  REQUIRE(worst_tau < 1e-4);
}

TEST_CASE("float: the float plan follows the double plan", "[float]") {
  const auto pf = float_plan();
  const auto rd = ffplan::plan(Params::paper_example(), Vec3(Vec3(10, 40, 45) * kDeg), Vec3(Vec3(-45, 60, 70) * kDeg),
                               10.0, 1.0);
  REQUIRE(rd.ok());
  double worst = 0, worst_rate = 0;
  for (int i = 0; i <= 200; ++i) {
    const double t = 10.0 * i / 200.0;
    const auto sf = ffplan::evaluate(pf, float(t)).value;
    const auto sd = ffplan::evaluate(rd.value, t).value;
    worst = std::max(worst, (sf.theta.cast<double>() - sd.theta).cwiseAbs().maxCoeff());
    worst_rate = std::max(worst_rate, (sf.theta_dot.cast<double>() - sd.theta_dot).cwiseAbs().maxCoeff());
  }
  WARN("float vs double plan: max |theta diff| = " << worst << " rad, |theta_dot diff| = " << worst_rate);
  // float rounding of h near 1 is amplified by acos (1 / sin(theta2 - theta1) ~ 11 here).
  REQUIRE(worst < 5e-4);
  REQUIRE(worst_rate < 5e-4);
}

#ifdef FFPLAN_TEST_HAVE_VERIFY
TEST_CASE("float: verify_attitude on the float plan agrees to a loose tolerance", "[float][cvode]") {
  const auto pl = float_plan();
  ffplan::VerifyOptions o;
  o.rtol = 1e-8;
  o.atol = 1e-10;
  const auto c = ffplan::verify_attitude(pl, o);
  REQUIRE(c.ok());
  WARN("CVODE on the float plan: max error " << c.value.max_error << " rad (" << c.value.steps << " steps)");
  REQUIRE(c.value.max_error < 5e-4);
  REQUIRE(std::abs(c.value.theta0_final - (-45 * kDeg)) < 5e-4);
}
#endif

TEST_CASE("float: the front door serves the CM mount and refuses the offset mount by code", "[float]") {
  const auto model = ffplan::make_model(ffplan::SystemParams<float>::paper_example());
  REQUIRE(model.ok());
  const auto rq = ffplan::PlanRequest<float>::with_b4(kThetaInF, kThetaFinF, 10.0f, 1.0f);
  ffplan::PlanReport<float> rep;
  const auto r = ffplan::plan(model.value, rq, &rep);
  REQUIRE(r.ok());
  REQUIRE(r.value.is_cm);
  const auto end = ffplan::evaluate(r.value.cm, 10.0f);
  REQUIRE(end.ok());
  CHECK((end.value.theta - kThetaFinF).cwiseAbs().maxCoeff() < 1e-5f);
  // the same plan as the direct float planner, coefficient by coefficient
  const auto direct = float_plan();
  for (int i = 0; i < 5; ++i) CHECK(std::fabs(r.value.cm.b.c[i] - direct.b.c[i]) <= 1e-5f * (1.0f + std::fabs(direct.b.c[i])));
  auto off = ffplan::SystemParams<float>::paper_example();
  off.r(0) = 0.5f;
  const auto model_off = ffplan::make_model(off);
  REQUIRE(model_off.ok());
  const auto ro = ffplan::plan(model_off.value, rq);
  CHECK_FALSE(ro.ok());
}
