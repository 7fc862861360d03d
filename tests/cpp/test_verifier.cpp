// The reusable CVODE verifier (verify.hpp: Verifier, OdeIntegrator, the thread's verifier behind
// verify_attitude): reuse must not change a result, and the check stays error-controlled. The reference
// for theta_0(T) is computed here: Eq. 3 does not depend on theta_0, so theta_0(T) = theta_0(0) + the
// integral of its right-hand side, taken by composite Simpson on 2^16 intervals of the plan's q(t), q_dot(t).
#include <catch2/catch.hpp>

#include <random>
#include <thread>
#include <vector>

#include <nvector/nvector_serial.h>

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

// The fixed-size N_Vector (sundials_fixed.hpp) against SUNDIALS' own serial vector, operation by operation, on
// random data: the second implementation is the reference.
namespace {
template <int N>
void check_fixed_vector_ops() {
  SUNContext ctx = nullptr;
#if SUNDIALS_VERSION_MAJOR >= 7
  SUNContext_Create(SUN_COMM_NULL, &ctx);
#else
  SUNContext_Create(nullptr, &ctx);
#endif
  REQUIRE(ctx != nullptr);
  std::mt19937 rng(1234 + N);
  std::uniform_real_distribution<double> U(-2, 2);
  N_Vector F[4], S[4];
  F[0] = ffplan::detail::FixedNVector<N>::make(ctx);
  S[0] = N_VNew_Serial(N, ctx);
  for (int k = 1; k < 4; ++k) {
    F[k] = N_VClone(F[0]);
    S[k] = N_VClone(S[0]);
  }
  auto fill = [&] {
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < N; ++i) {
        double x = U(rng);
        if (k == 2 && i == 0) x = 0.0;  // a zero for inv_test / min_quotient / constr_mask
        N_VGetArrayPointer(F[k])[i] = x;
        N_VGetArrayPointer(S[k])[i] = x;
      }
  };
  auto same = [&](int k) {
    for (int i = 0; i < N; ++i) REQUIRE(N_VGetArrayPointer(F[k])[i] == Approx(N_VGetArrayPointer(S[k])[i]).margin(1e-15));
  };
  REQUIRE(N_VGetLength(F[0]) == N);
  for (int rep = 0; rep < 20; ++rep) {
    const double a = U(rng), b = U(rng);
    fill(); N_VLinearSum(a, F[0], b, F[1], F[3]); N_VLinearSum(a, S[0], b, S[1], S[3]); same(3);
    fill(); N_VLinearSum(a, F[0], b, F[1], F[1]); N_VLinearSum(a, S[0], b, S[1], S[1]); same(1);  // aliased
    fill(); N_VConst(a, F[3]); N_VConst(a, S[3]); same(3);
    fill(); N_VProd(F[0], F[1], F[3]); N_VProd(S[0], S[1], S[3]); same(3);
    fill(); N_VDiv(F[0], F[1], F[3]); N_VDiv(S[0], S[1], S[3]); same(3);
    fill(); N_VScale(a, F[0], F[3]); N_VScale(a, S[0], S[3]); same(3);
    fill(); N_VAbs(F[0], F[3]); N_VAbs(S[0], S[3]); same(3);
    fill(); N_VInv(F[1], F[3]); N_VInv(S[1], S[3]); same(3);
    fill(); N_VAddConst(F[0], b, F[3]); N_VAddConst(S[0], b, S[3]); same(3);
    fill(); N_VCompare(0.7, F[0], F[3]); N_VCompare(0.7, S[0], S[3]); same(3);
    fill();
    REQUIRE(N_VDotProd(F[0], F[1]) == Approx(N_VDotProd(S[0], S[1])).margin(1e-14));
    REQUIRE(N_VMaxNorm(F[0]) == N_VMaxNorm(S[0]));
    REQUIRE(N_VWrmsNorm(F[0], F[1]) == Approx(N_VWrmsNorm(S[0], S[1])).epsilon(1e-14));
    REQUIRE(N_VWrmsNormMask(F[0], F[1], F[2]) == Approx(N_VWrmsNormMask(S[0], S[1], S[2])).margin(1e-14));
    REQUIRE(N_VMin(F[0]) == N_VMin(S[0]));
    REQUIRE(N_VWL2Norm(F[0], F[1]) == Approx(N_VWL2Norm(S[0], S[1])).epsilon(1e-14));
    REQUIRE(N_VL1Norm(F[0]) == Approx(N_VL1Norm(S[0])).epsilon(1e-14));
    REQUIRE(N_VMinQuotient(F[0], F[2]) == N_VMinQuotient(S[0], S[2]));
    REQUIRE(N_VInvTest(F[2], F[3]) == N_VInvTest(S[2], S[3]));
    fill();
    for (int i = 0; i < N; ++i) {  // constraint codes -2, -1, 0, 1, 2
      N_VGetArrayPointer(F[2])[i] = N_VGetArrayPointer(S[2])[i] = double((i + rep) % 5 - 2);
    }
    REQUIRE(N_VConstrMask(F[2], F[0], F[3]) == N_VConstrMask(S[2], S[0], S[3]));
    same(3);
    // fused and array operations against the serial ones
    N_VEnableFusedOps_Serial(S[0], SUNTRUE);
    double c[3] = {a, b, 0.5};
    fill(); N_VLinearCombination(3, c, F, F[3]); N_VLinearCombination(3, c, S, S[3]); same(3);
    fill();
    N_Vector FY[2] = {F[1], F[2]}, SY[2] = {S[1], S[2]}, FZ[2] = {F[3], F[1]}, SZ[2] = {S[3], S[1]};
    N_VScaleAddMulti(2, c, F[0], FY, FZ); N_VScaleAddMulti(2, c, S[0], SY, SZ); same(3); same(1);
  }
  for (int k = 0; k < 4; ++k) {
    N_VDestroy(F[k]);
    N_VDestroy(S[k]);
  }
  SUNContext_Free(&ctx);
}
}  // namespace

TEST_CASE("FixedNVector: every operation agrees with SUNDIALS' serial N_Vector", "[verify]") {
  check_fixed_vector_ops<1>();
  check_fixed_vector_ops<5>();
  check_fixed_vector_ops<10>();
}

TEST_CASE("OdeIntegrator TimeOnly: one evaluation per step attempt, the same answer as fixed-point iteration", "[verify]") {
  // y' = cos(3 t) + t: y(t) = sin(3 t) / 3 + t^2 / 2 exactly.
  using V1 = Eigen::Matrix<double, 1, 1>;
  auto f = [](double t, const V1&, V1& dy) {
    dy(0) = std::cos(3 * t) + t;
    return true;
  };
  ffplan::VerifyOptions vo;
  vo.n_check = 101;
  double err_one = 0, err_fp = 0, y_one = 0, y_fp = 0;
  ffplan::OdeIntegrator<1, ffplan::OdeRhs::TimeOnly> one;
  ffplan::OdeIntegrator<1> fp;
  const auto r1 = one.integrate(f, V1(0.0), 10.0, vo, [&](int, double t, const V1& y) {
    err_one = std::max(err_one, std::fabs(y(0) - (std::sin(3 * t) / 3 + t * t / 2)));
    y_one = y(0);
  });
  const auto r2 = fp.integrate(f, V1(0.0), 10.0, vo, [&](int, double t, const V1& y) {
    err_fp = std::max(err_fp, std::fabs(y(0) - (std::sin(3 * t) / 3 + t * t / 2)));
    y_fp = y(0);
  });
  REQUIRE(r1);
  REQUIRE(r2);
  CHECK(err_one < 1e-7);  // global error of a 1e-10 local tolerance over 10 s
  CHECK(err_fp < 1e-7);
  CHECK(std::fabs(y_one - y_fp) < 1e-8);
  // Fixed-point iteration takes a second evaluation on most steps; the one-evaluation corrector never does
  // (CVODE's initial step estimate takes a few more).
  INFO("one-evaluation: " << r1.value.steps << " steps, " << r1.value.rhs_evals << " rhs; fixed point: " << r2.value.steps
                           << " steps, " << r2.value.rhs_evals << " rhs");
  CHECK(r1.value.rhs_evals < r1.value.steps + r1.value.steps / 4 + 8);
  CHECK(r2.value.rhs_evals > r1.value.rhs_evals);
}
