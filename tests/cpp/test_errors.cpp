// Every error path: each bad input gets its own code and a message naming what is wrong.
#include <catch2/catch.hpp>

#include <limits>
#include <string>

#include <ffplan/ffplan.hpp>
#ifdef FFPLAN_TEST_HAVE_VERIFY
#include <ffplan/verify.hpp>
#include <ffplan/simulate.hpp>
#endif

#include "support.hpp"

using namespace fftest;
using ffplan::ErrorCode;

namespace {

const Vec3 kThetaIn = Vec3(10, 40, 45) * kDeg;
const Vec3 kThetaFin = Vec3(-45, 60, 70) * kDeg;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

bool contains(const char* msg, const std::string& what) {
  return msg != nullptr && std::string(msg).find(what) != std::string::npos;
}

// Field g (0 = m, 1 = I, 2 = l, 3 = r), index i.
double& field(Params& p, int g, int i) {
  Eigen::Vector3d* v[4] = {&p.m, &p.I, &p.l, &p.r};
  return (*v[g])(i);
}
const char* kGroup = "mIlr";

}  // namespace

TEST_CASE("SystemParams::validate: the defaults and Table 1 are valid", "[errors][params]") {
  REQUIRE(Params::paper_example().validate().ok());
  REQUIRE(std::string(Params::paper_example().validate().message) == "ok");
}

TEST_CASE("SystemParams::validate: each field, each kind of bad value, its own code and name", "[errors][params]") {
  for (int g = 0; g < 4; ++g) {
    for (int i = 0; i < 3; ++i) {
      const std::string name = std::string(1, kGroup[g]) + std::to_string(i);
      struct Case {
        double value;
        ErrorCode code;
      };
      std::vector<Case> cases = {{kNaN, ErrorCode::ParamNotFinite},
                                 {kInf, ErrorCode::ParamNotFinite},
                                 {-kInf, ErrorCode::ParamNotFinite}};
      const ErrorCode range = g == 0 ? ErrorCode::MassNotPositive
                                     : g == 1 ? ErrorCode::InertiaNotPositive : ErrorCode::LengthNegative;
      cases.push_back({-1.0, range});
      cases.push_back({-1e-300, range});
      if (g < 2) cases.push_back({0.0, range});  // zero mass or inertia is invalid; zero length is fine
      for (const Case& c : cases) {
        Params p = Params::paper_example();
        field(p, g, i) = c.value;
        const ffplan::Status st = p.validate();
        INFO(name << " = " << c.value << ": " << st.message);
        REQUIRE_FALSE(st.ok());
        REQUIRE(st.code == c.code);
        REQUIRE(contains(st.message, name + " ("));
        // Propagated unchanged by every entry point that takes parameters.
        const auto pl = ffplan::plan(p, kThetaIn, kThetaFin, 10.0, 1.0);
        REQUIRE(pl.code() == c.code);
        REQUIRE(std::string(pl.message()) == st.message);
        REQUIRE(ffplan::cm_coefficients(p).code() == c.code);
        REQUIRE(ffplan::transform_forward(p, kThetaIn).code() == c.code);
        REQUIRE(ffplan::transform_inverse(p, 1.0, 2.0, 0.5).code() == c.code);
      }
      if (g >= 2) {  // zero lengths are accepted by validate()
        Params p = Params::paper_example();
        field(p, g, i) = 0.0;
        REQUIRE(p.validate().ok());
      }
    }
  }
}

TEST_CASE("l2 = 0 (no forearm coupling): DegenerateCoupling", "[errors][params]") {
  Params p = Params::paper_example();
  p.l(2) = 0;
  const auto a = ffplan::cm_coefficients(p);
  REQUIRE(a.code() == ErrorCode::DegenerateCoupling);
  REQUIRE(contains(a.message(), "alpha3"));
  REQUIRE(ffplan::plan(p, kThetaIn, kThetaFin, 10.0).code() == ErrorCode::DegenerateCoupling);
}

TEST_CASE("r0 != 0: the CM transform and planner refuse with MountNotAtCM", "[errors][mount]") {
  Params p = Params::paper_example();
  for (double r0 : {0.5, 1e-12}) {
    p.r(0) = r0;
    REQUIRE(p.validate().ok());
    const auto pl = ffplan::plan(p, kThetaIn, kThetaFin, 10.0, 1.0);
    REQUIRE(pl.code() == ErrorCode::MountNotAtCM);
    REQUIRE(contains(pl.message(), "r0"));
    REQUIRE(ffplan::cm_coefficients(p).code() == ErrorCode::MountNotAtCM);
    REQUIRE(ffplan::transform_forward(p, kThetaIn).code() == ErrorCode::MountNotAtCM);
    REQUIRE(ffplan::transform_inverse(p, 1.0, 2.0, 0.5).code() == ErrorCode::MountNotAtCM);
  }
}

TEST_CASE("plan: T <= 0, NaN or inf gives DurationInvalid", "[errors][planner]") {
  const Params p = Params::paper_example();
  for (double T : {0.0, -0.0, -1.0, -1e-300, kNaN, kInf, -kInf}) {
    const auto r = ffplan::plan(p, kThetaIn, kThetaFin, T, 1.0);
    INFO("T = " << T);
    REQUIRE(r.code() == ErrorCode::DurationInvalid);
    REQUIRE(contains(r.message(), "duration T"));
  }
  REQUIRE(ffplan::plan(p, kThetaIn, kThetaFin, 1e-3, 1.0).ok());  // short but valid
}

TEST_CASE("plan: non-finite angles give AngleNotFinite naming theta_in or theta_fin", "[errors][planner]") {
  const Params p = Params::paper_example();
  for (int which = 0; which < 2; ++which) {
    for (int k = 0; k < 3; ++k) {
      for (double bad : {kNaN, kInf, -kInf}) {
        Vec3 a = kThetaIn, b = kThetaFin;
        (which == 0 ? a : b)(k) = bad;
        const auto r = ffplan::plan(p, a, b, 10.0, 1.0);
        INFO("which = " << which << ", k = " << k << ", value = " << bad);
        REQUIRE(r.code() == ErrorCode::AngleNotFinite);
        REQUIRE(contains(r.message(), which == 0 ? "theta_in" : "theta_fin"));
      }
    }
  }
  REQUIRE(ffplan::transform_forward(p, Vec3(kNaN, 0, 0)).code() == ErrorCode::AngleNotFinite);
  const auto a = ffplan::cm_coefficients(p).value;
  for (int k = 0; k < 3; ++k) {
    double uvw[3] = {1.0, a.alpha1, 0.5};
    uvw[k] = kNaN;
    REQUIRE(ffplan::cm_inverse(a, uvw[0], uvw[1], uvw[2]).code() == ErrorCode::AngleNotFinite);
    uvw[k] = kInf;
    REQUIRE(ffplan::cm_inverse(a, uvw[0], uvw[1], uvw[2]).code() == ErrorCode::AngleNotFinite);
  }
}

TEST_CASE("plan: non-finite b4 gives ShapeNotFinite", "[errors][planner]") {
  const Params p = Params::paper_example();
  for (double b4 : {kNaN, kInf, -kInf}) {
    const auto r = ffplan::plan(p, kThetaIn, kThetaFin, 10.0, b4);
    REQUIRE(r.code() == ErrorCode::ShapeNotFinite);
    REQUIRE(contains(r.message(), "b4"));
  }
  const double e[2] = {1.0, kNaN};
  REQUIRE(ffplan::plan_with_shape(p, kThetaIn, kThetaFin, 10.0, e, 2).code() == ErrorCode::ShapeNotFinite);
  REQUIRE(ffplan::plan_with_shape(p, kThetaIn, kThetaFin, 10.0, e, 0).code() == ErrorCode::DegreeInvalid);
  const double many[ffplan::kMaxShape + 1] = {};
  REQUIRE(ffplan::plan_with_shape(p, kThetaIn, kThetaFin, 10.0, many, ffplan::kMaxShape + 1).code() ==
          ErrorCode::DegreeInvalid);
}

TEST_CASE("plan: theta1_in == theta1_fin gives JointDoesNotMove", "[errors][planner]") {
  Vec3 b = kThetaFin;
  b(1) = kThetaIn(1);
  const auto r = ffplan::plan(Params::paper_example(), kThetaIn, b, 10.0, 1.0);
  REQUIRE(r.code() == ErrorCode::JointDoesNotMove);
  REQUIRE(contains(r.message(), "theta1"));
}

TEST_CASE("plan: start and goal on different branches give DifferentBranches", "[errors][planner]") {
  const Params p = Params::paper_example();
  // Goal with theta2 - theta1 = -10 deg (mirror pose) while the start has +5 deg.
  const auto r = ffplan::plan(p, kThetaIn, Vec3(Vec3(-45, 60, 50) * kDeg), 10.0, 1.0);
  REQUIRE(r.code() == ErrorCode::DifferentBranches);
  REQUIRE(contains(r.message(), "branch"));
  // Same sign but one more turn of theta2.
  const auto r2 = ffplan::plan(p, kThetaIn, Vec3(kThetaFin + Vec3(0, 0, 2 * kPi)), 10.0, 1.0);
  REQUIRE(r2.code() == ErrorCode::DifferentBranches);
}

TEST_CASE("plan: a stretched or folded arm at an end point gives SingularEndpoint", "[errors][planner]") {
  const Params p = Params::paper_example();
  REQUIRE(ffplan::plan(p, Vec3(0.1, 0.7, 0.7), kThetaFin, 10.0).code() == ErrorCode::SingularEndpoint);
  REQUIRE(ffplan::plan(p, kThetaIn, Vec3(0.1, 0.7, 0.7 + kPi), 10.0).code() == ErrorCode::SingularEndpoint);
}

TEST_CASE("plan: a goal far outside the reachable range gives HOutOfRange with diagnostics", "[errors][planner]") {
  const Params p = Params::paper_example();
  for (double th0_deg : {-200.0, 120.0, -45.0 - 720.0}) {
    Vec3 goal = kThetaFin;
    goal(0) = th0_deg * kDeg;
    const auto r = ffplan::plan(p, kThetaIn, goal, 10.0, 1.0);
    INFO("theta0_fin = " << th0_deg << " deg");
    REQUIRE(r.code() == ErrorCode::HOutOfRange);
    REQUIRE(contains(r.message(), "Eq. 27"));
    REQUIRE(!r.value.valid);  // a failed Result carries no plan
    // The diagnostic path's h range really leaves [-1, 1] (checked on a dense grid of the path's own h).
    const double b4 = 1.0;
    const auto d = ffplan::cm_path_unchecked(p, kThetaIn, goal, &b4, 1);
    REQUIRE(d.ok());
    REQUIRE(!d.value.valid);
    double worst = 0;
    for (int i = 0; i <= 10000; ++i) worst = std::max(worst, std::abs(d.value.h_s(i / 10000.0)));
    REQUIRE(worst > 1.0);
    REQUIRE(std::max(std::abs(d.value.h_range.min), std::abs(d.value.h_range.max)) >= worst - 1e-12);
  }
}

TEST_CASE("evaluate: NaN or infinite t gives TimeNotFinite", "[errors][planner]") {
  const auto pl = ffplan::plan(Params::paper_example(), kThetaIn, kThetaFin, 10.0, 1.0);
  REQUIRE(pl.ok());
  for (double t : {kNaN, kInf, -kInf}) {
    const auto s = ffplan::evaluate(pl.value, t);
    REQUIRE(s.code() == ErrorCode::TimeNotFinite);
    REQUIRE(contains(s.message(), "time t"));
  }
}

TEST_CASE("cm_inverse: a branch sign other than +-1 gives BranchInvalid", "[errors][transform]") {
  const auto a = ffplan::cm_coefficients(Params::paper_example()).value;
  for (int s : {0, 2, -2}) {
    const auto r = ffplan::cm_inverse(a, 1.0, a.alpha1, 0.5, ffplan::Branch{s, 0});
    REQUIRE(r.code() == ErrorCode::BranchInvalid);
    REQUIRE(contains(r.message(), "branch"));
  }
}

TEST_CASE("to_string names every code distinctly", "[errors]") {
  std::vector<std::string> names;
  for (int c = 0; c <= int(ErrorCode::SolverFailure); ++c) {
    const std::string n = ffplan::to_string(static_cast<ErrorCode>(c));
    REQUIRE(n != "Unknown");
    for (const auto& m : names) REQUIRE(m != n);
    names.push_back(n);
  }
  REQUIRE(std::string(ffplan::to_string(static_cast<ErrorCode>(999))) == "Unknown");
}

#ifdef FFPLAN_TEST_HAVE_VERIFY
TEST_CASE("verify_attitude: bad tolerances give ToleranceInvalid", "[errors][cvode]") {
  const auto pl = ffplan::plan(Params::paper_example(), kThetaIn, kThetaFin, 10.0, 1.0);
  REQUIRE(pl.ok());
  for (double bad : {0.0, -1e-8, kNaN, kInf, -kInf}) {
    for (int which = 0; which < 2; ++which) {
      ffplan::VerifyOptions o;
      (which == 0 ? o.rtol : o.atol) = bad;
      const auto r = ffplan::verify_attitude(pl.value, o);
      INFO((which == 0 ? "rtol = " : "atol = ") << bad);
      REQUIRE(r.code() == ErrorCode::ToleranceInvalid);
      REQUIRE(contains(r.message(), "rtol and atol"));
    }
  }
}

TEST_CASE("verify_attitude: a step budget too small gives WorkLimit, for the whole call", "[errors][cvode]") {
  const auto pl = ffplan::plan(Params::paper_example(), kThetaIn, kThetaFin, 10.0, 1.0);
  ffplan::VerifyOptions o;
  o.n_check = 2;
  o.max_steps = 3;
  REQUIRE(ffplan::verify_attitude(pl.value, o).code() == ErrorCode::WorkLimit);
  // The example needs about 280 steps in all: 100 is too few even spread over 1000 output intervals
  // (a per-interval limit would have allowed 100 steps in each).
  o.n_check = 1001;
  o.max_steps = 100;
  const auto r = ffplan::verify_attitude(pl.value, o);
  REQUIRE(r.code() == ErrorCode::WorkLimit);
  REQUIRE(ffplan::category(r.code()) == ffplan::ErrorCategory::Numerical);
  o.max_steps = 100000;
  REQUIRE(ffplan::verify_attitude(pl.value, o).ok());
  o.n_check = ffplan::kMaxOutputTimes + 1;
  REQUIRE(ffplan::verify_attitude(pl.value, o).code() == ErrorCode::OptionInvalid);
  o.n_check = 1;
  REQUIRE(ffplan::verify_attitude(pl.value, o).code() == ErrorCode::OptionInvalid);
}

TEST_CASE("verify_attitude and simulate: the cancel hook stops the integration with Interrupted", "[errors][cvode]") {
  const auto pl = ffplan::plan(Params::paper_example(), kThetaIn, kThetaFin, 10.0, 1.0);
  int polls = 0;
  ffplan::VerifyOptions o;
  o.cancel.data = &polls;
  o.cancel.fn = [](void* d) { return ++*static_cast<int*>(d) > 3; };
  const auto r = ffplan::verify_attitude(pl.value, o);
  REQUIRE(r.code() == ErrorCode::Interrupted);
  REQUIRE(ffplan::category(r.code()) == ffplan::ErrorCategory::Interrupted);
  REQUIRE(polls == 4);  // stopped at the first poll that asked
  polls = 0;
  ffplan::SimOptions so;
  so.cancel = o.cancel;
  REQUIRE(ffplan::simulate(pl.value, Params::paper_example(), so).code() == ErrorCode::Interrupted);
}

TEST_CASE("integrate_system: bad duration, non-finite start and a failing right-hand side", "[errors][cvode]") {
  using V1 = Eigen::Matrix<double, 1, 1>;
  auto rhs = [](double, const V1& y, V1& dy) {
    dy(0) = -y(0);
    return true;
  };
  auto none = [](int, double, const V1&) {};
  for (double T : {0.0, -1.0, kNaN, kInf})
    REQUIRE(ffplan::integrate_system<1>(rhs, V1(1.0), T, ffplan::VerifyOptions{}, none).code() ==
            ErrorCode::DurationInvalid);
  REQUIRE(ffplan::integrate_system<1>(rhs, V1(kNaN), 1.0, ffplan::VerifyOptions{}, none).code() ==
          ErrorCode::AngleNotFinite);
  ffplan::VerifyOptions bad_tol;
  bad_tol.rtol = -1;
  REQUIRE(ffplan::integrate_system<1>(rhs, V1(1.0), 1.0, bad_tol, none).code() == ErrorCode::ToleranceInvalid);
  auto bad = [](double, const V1&, V1& dy) {  // cannot be evaluated anywhere
    dy(0) = 0;
    return false;
  };
  const auto r = ffplan::integrate_system<1>(bad, V1(1.0), 1.0, ffplan::VerifyOptions{}, none);
  REQUIRE(r.code() == ErrorCode::SolverFailure);
  REQUIRE(contains(r.message(), "right-hand side"));
  auto nan_rhs = [](double, const V1&, V1& dy) {  // returns a non-finite derivative
    dy(0) = std::numeric_limits<double>::quiet_NaN();
    return true;
  };
  REQUIRE(ffplan::integrate_system<1>(nan_rhs, V1(1.0), 1.0, ffplan::VerifyOptions{}, none).code() ==
          ErrorCode::SolverFailure);
}
#endif
