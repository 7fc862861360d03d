// The reusable CVODE verifier (verify.hpp: Verifier, OdeIntegrator, the thread's verifier behind
// verify_attitude): reuse must not change a result, and the check stays error-controlled. The reference
// for theta_0(T) is computed here: Eq. 3 does not depend on theta_0, so theta_0(T) = theta_0(0) + the
// integral of its right-hand side, taken by composite Simpson on 2^16 intervals of the plan's q(t), q_dot(t).
#include <catch2/catch.hpp>

#include <thread>
#include <vector>

#include <ffplan/ffplan.hpp>
#include <ffplan/general_planner.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;

namespace {
const Vec3 kIn = Vec3(10, 40, 45) * kDeg;

// theta_0(T) of Eq. 3 along the plan by Simpson's rule (first principles: D terms of Eq. A1 from the masses).
template <class PlanT>
double theta0_simpson(const PlanT& pl, int n) {
  const Params& p = pl.params;
  const double M = p.m.sum();
  auto rate = [&](double t) {
    const auto st = ffplan::evaluate(pl, t).value;
    const double q1 = st.q(0), q2 = st.q(1);
    // Eq. A1 for a CM-mounted or offset arm: the D_ij of the three-body system about its CM.
    const double m0 = p.m(0), m1 = p.m(1), m2 = p.m(2);
    const double d11 = p.I(1) + m0 * m1 / M * p.l(1) * p.l(1) + m1 * m2 / M * p.r(1) * p.r(1) +
                       m0 * m2 / M * (p.l(1) + p.r(1)) * (p.l(1) + p.r(1));
    const double d22 = p.I(2) + m2 * (m0 + m1) / M * p.l(2) * p.l(2);
    const double d00 = p.I(0) + m0 * (m1 + m2) / M * p.r(0) * p.r(0);
    const double k01 = m0 * p.r(0) / M * (p.l(1) * (m1 + m2) + p.r(1) * m2);
    const double k02 = m0 * m2 / M * p.r(0) * p.l(2);
    const double k12 = m2 * p.l(2) / M * (m1 * p.r(1) + m0 * (p.l(1) + p.r(1)));
    const double d01 = k01 * std::cos(q1), d02 = k02 * std::cos(q1 + q2), d12 = k12 * std::cos(q2);
    const double D0 = d00 + d01 + d02, D1 = d01 + d11 + d12, D2 = d02 + d12 + d22;
    return -((D1 + D2) * st.q_dot(0) + D2 * st.q_dot(1)) / (D0 + D1 + D2);  // Eq. 3
  };
  const double h = pl.T / n;
  double s = rate(0) + rate(pl.T);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * rate(i * h);
  return pl.theta_in(0) + s * h / 3;
}

void require_same(const ffplan::AttitudeCheck& a, const ffplan::AttitudeCheck& b) {
  REQUIRE(a.max_error == b.max_error);
  REQUIRE(a.final_error == b.final_error);
  REQUIRE(a.goal_error == b.goal_error);
  REQUIRE(a.joint_goal_error == b.joint_goal_error);
  REQUIRE(a.theta0_final == b.theta0_final);
  REQUIRE(a.steps == b.steps);
  REQUIRE(a.rhs_evals == b.rhs_evals);
}
}  // namespace

TEST_CASE("Verifier: theta0(T) agrees with an independent quadrature of Eq. 3 within the tolerance", "[verify]") {
  const Params p = Params::paper_example();
  ffplan::Verifier v;
  for (const Vec3& fin : {Vec3(-45, 60, 70), Vec3(-60, 60, 70), Vec3(-80, 60, 70)}) {
    const auto pl = ffplan::plan_max_margin(p, kIn, Vec3(fin * kDeg), 10.0);
    REQUIRE(pl.ok());
    const auto c = v.verify(pl.value);
    REQUIRE(c.ok());
    const double ref = theta0_simpson(pl.value, 1 << 16);
    INFO("goal " << fin.transpose() << ": CVODE " << c.value.theta0_final << ", Simpson " << ref);
    REQUIRE(std::fabs(c.value.theta0_final - ref) < 1e-8);
    // final_error is CVODE against the plan: the plan's own theta0(T) is the goal within 1e-9.
    REQUIRE(std::fabs(c.value.final_error - std::fabs(ref - pl.value.theta_fin(0))) < 2e-8);
    REQUIRE(c.value.max_error >= c.value.final_error);
  }
}

TEST_CASE("Verifier: reusing the CVODE memory gives the results of a fresh verifier, bit for bit", "[verify]") {
  const Params p = Params::paper_example();
  const auto a = ffplan::plan(p, kIn, Vec3(Vec3(-45, 60, 70) * kDeg), 10.0, 1.0).value;
  const auto b = ffplan::plan_max_margin(p, kIn, Vec3(Vec3(-80, 60, 70) * kDeg), 3.0).value;
  Params po = p;
  po.r(0) = 0.1;  // arm mounted off the CM: a GeneralPlan through the generic evaluate()
  const auto g = ffplan::plan_general(po, kIn, Vec3(Vec3(-45, 60, 70) * kDeg), 10.0, 1.0);
  REQUIRE(g.ok());
  ffplan::Verifier v;
  ffplan::VerifyOptions loose;
  loose.rtol = 1e-6;
  loose.atol = 1e-8;
  loose.n_check = 17;
  ffplan::VerifyOptions tiny;
  tiny.max_steps = 5;
  for (int round = 0; round < 2; ++round) {
    require_same(v.verify(a).value, ffplan::Verifier().verify(a).value);
    require_same(v.verify(b, loose).value, ffplan::Verifier().verify(b, loose).value);
    REQUIRE(v.verify(a, tiny).code() == ffplan::ErrorCode::WorkLimit);  // a failed call leaves nothing behind
    require_same(v.verify(g.value).value, ffplan::Verifier().verify(g.value).value);
    require_same(ffplan::verify_attitude(a).value, ffplan::Verifier().verify(a).value);
  }
  // loose tolerances are looser: fewer steps, a larger but still small error
  const auto cl = v.verify(a, loose).value, ct = v.verify(a).value;
  REQUIRE(cl.steps < ct.steps);
  REQUIRE(ct.max_error < 1e-8);
  REQUIRE(cl.max_error < 1e-4);
}

TEST_CASE("verify_attitude from several threads: each has its own verifier, results as in one thread", "[verify]") {
  const Params p = Params::paper_example();
  std::vector<ffplan::Plan<double>> plans;
  for (double x : {-45.0, -50.0, -60.0, -70.0})
    plans.push_back(ffplan::plan(p, kIn, Vec3(Vec3(x, 60, 70) * kDeg), 10.0, 1.0).value);
  std::vector<ffplan::AttitudeCheck> serial, par(2 * plans.size());
  for (const auto& pl : plans) serial.push_back(ffplan::Verifier().verify(pl).value);
  std::vector<std::thread> th;
  for (int k = 0; k < 2; ++k)
    th.emplace_back([&, k] {
      for (size_t i = 0; i < plans.size(); ++i) par[k * plans.size() + i] = ffplan::verify_attitude(plans[i]).value;
    });
  for (auto& t : th) t.join();
  for (size_t i = 0; i < par.size(); ++i) require_same(par[i], serial[i % plans.size()]);
}
