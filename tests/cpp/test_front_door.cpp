// The seams of the core: the error table and its categories, the validated model, paths apart from
// timing (path derivatives against central differences; the timing law only re-times), and the front
// door with its numeric fallback for r0 > 0.
#include <catch2/catch.hpp>

#include <cstring>
#include <set>
#include <string>

#include <ffplan/ffplan.hpp>
#include <ffplan/verify.hpp>

#include "support.hpp"

using namespace fftest;
using ffplan::ErrorCategory;
using ffplan::ErrorCode;

namespace {
const Vec3 kIn(10 * kDeg, 40 * kDeg, 45 * kDeg), kFin(-45 * kDeg, 60 * kDeg, 70 * kDeg);
}

TEST_CASE("error table: every code has a unique name, a description and a category", "[front][errors]") {
  std::set<std::string> names;
  for (int c = 0; c < ffplan::kErrorCodeCount; ++c) {
    const auto code = static_cast<ErrorCode>(c);
    const std::string name = ffplan::to_string(code);
    INFO("code " << c << " " << name);
    REQUIRE(name != "Unknown");
    REQUIRE(names.insert(name).second);
    REQUIRE(std::strlen(ffplan::describe(code)) > 5);
    const ErrorCategory cat = ffplan::category(code);
    REQUIRE((c == 0) == (cat == ErrorCategory::None));
  }
  REQUIRE(std::string(ffplan::to_string(static_cast<ErrorCode>(ffplan::kErrorCodeCount))) == "Unknown");
  // The numbering is stable: codes exposed before the table keep their values.
  REQUIRE(static_cast<int>(ErrorCode::HOutOfRange) == 15);
  REQUIRE(static_cast<int>(ErrorCode::GoalOnOtherSheet) == 26);
  // Categories by meaning.
  REQUIRE(ffplan::category(ErrorCode::MassNotPositive) == ErrorCategory::Input);
  REQUIRE(ffplan::category(ErrorCode::DegenerateCoupling) == ErrorCategory::Input);
  REQUIRE(ffplan::category(ErrorCode::HOutOfRange) == ErrorCategory::Infeasible);
  REQUIRE(ffplan::category(ErrorCode::Unreachable) == ErrorCategory::Infeasible);
  REQUIRE(ffplan::category(ErrorCode::SolverFailure) == ErrorCategory::Numerical);
  REQUIRE(ffplan::category(ErrorCode::GoalMissed) == ErrorCategory::Numerical);
  // The offending component travels with the Status.
  Params p = Params::paper_example();
  p.I(1) = -1;
  const auto st = p.validate();
  REQUIRE(st.code == ErrorCode::InertiaNotPositive);
  REQUIRE(st.index == 4);
  REQUIRE(st.category() == ErrorCategory::Input);
  p = Params::paper_example();
  p.l(2) = 0;
  const auto deg = ffplan::cm_coefficients(p);
  REQUIRE(deg.code() == ErrorCode::DegenerateCoupling);
  REQUIRE(deg.status.index == 8);
}

TEST_CASE("model: validated once, with the constants of its mount", "[front][model]") {
  const auto m = ffplan::make_model(Params::paper_example());
  REQUIRE(m.ok());
  REQUIRE(m.value.mount == ffplan::Mount::CenterOfMass);
  REQUIRE(m.value.has_alpha);
  REQUIRE(m.value.alpha.alpha0 == Approx(1.667).epsilon(1e-12));  // Eq. 22a: I0 with r0 = 0
  Params o = Params::paper_example();
  o.r(0) = 0.5;
  const auto mo = ffplan::make_model(o);
  REQUIRE(mo.ok());
  REQUIRE(mo.value.mount == ffplan::Mount::Offset);
  REQUIRE(!mo.value.has_alpha);
  REQUIRE(mo.value.has_general);
  Params bad = Params::paper_example();
  bad.m(0) = 0;
  REQUIRE(ffplan::make_model(bad).code() == ErrorCode::MassNotPositive);
  Params degen = Params::paper_example();
  degen.l(2) = 0;
  const auto md = ffplan::make_model(degen);
  REQUIRE(md.ok());  // the dynamics and the numeric planner still serve it
  REQUIRE(md.value.transform_status.code == ErrorCode::DegenerateCoupling);
  REQUIRE(ffplan::plan(md.value, ffplan::PlanRequest<double>::with_b4(kIn, kFin, 10.0, 1.0)).code() ==
          ErrorCode::DegenerateCoupling);
}

TEST_CASE("paths apart from timing: path derivatives against central differences, timing re-times only",
          "[front][path]") {
  const auto pl = ffplan::plan(Params::paper_example(), kIn, kFin, 10.0, 1.0);
  REQUIRE(pl.ok());
  const double h = 1e-5;
  for (double s : {0.05, 0.3, 0.5, 0.77, 0.95}) {
    const auto p0 = ffplan::evaluate_path(pl.value, s);
    const auto pp = ffplan::evaluate_path(pl.value, s + h), pm = ffplan::evaluate_path(pl.value, s - h);
    INFO("s = " << s);
    REQUIRE(rel_err(p0.theta_s, Vec3((pp.theta - pm.theta) / (2 * h))) < 1e-8);
    REQUIRE(rel_err(p0.theta_ss, Vec3((pp.theta_s - pm.theta_s) / (2 * h))) < 1e-7);
  }
  // The same path with another duration: identical angles at equal s, rates scaled by T0 / T.
  auto longer = pl.value;
  longer.T = 25.0;
  for (double tau : {0.1, 0.4, 0.6, 0.9}) {
    const auto a = ffplan::evaluate(pl.value, 10.0 * tau).value, b = ffplan::evaluate(longer, 25.0 * tau).value;
    REQUIRE((a.theta - b.theta).cwiseAbs().maxCoeff() < 1e-14);
    REQUIRE(rel_err(Vec3(b.theta_dot * 2.5), a.theta_dot) < 1e-13);
    REQUIRE(rel_err(Vec2(b.tau * 6.25), a.tau) < 1e-12);  // torques exactly as 1/T^2
  }
  // The quintic law itself.
  const ffplan::TimingLaw<double> law{ffplan::TimingKind::Quintic, 4.0};
  const auto tp = law.at(2.0);
  REQUIRE(tp.s == Approx(0.5));
  REQUIRE(tp.s_t == Approx(1.875 / 4.0));
  REQUIRE(law.at(-1.0).s == 0.0);
  REQUIRE(law.at(9.0).s == 1.0);
  REQUIRE(law.at(9.0).s_t == 0.0);
}

TEST_CASE("front door: the CM planner for r0 = 0, exact, with its report", "[front]") {
  const auto model = ffplan::make_model(Params::paper_example()).value;
  ffplan::PlanReport<double> rep;
  const auto r = ffplan::plan(model, ffplan::PlanRequest<double>::with_b4(kIn, kFin, 10.0, 1.0), &rep);
  REQUIRE(r.ok());
  REQUIRE(r.value.is_cm);
  REQUIRE(r.value.cm.b4() == 1.0);
  REQUIRE(rep.method == ffplan::PlanMethod::Analytic);
  REQUIRE(!rep.fell_back);
  REQUIRE(rep.margin == Approx(1 - std::cos(5 * kDeg)).epsilon(1e-6));  // set by h_in = cos 5 deg
  REQUIRE(rep.end_error < 1e-12);
  // The same as the direct call.
  const auto direct = ffplan::plan(Params::paper_example(), kIn, kFin, 10.0, 1.0).value;
  REQUIRE((ffplan::evaluate(r.value, 3.3).value.tau - ffplan::evaluate(direct, 3.3).value.tau).norm() == 0.0);
  // A refusal keeps the diagnostics: the exact h range of the refused path (brute force on a grid).
  Vec3 far = kFin;
  far(0) = -120 * kDeg;
  const auto no = ffplan::plan(model, ffplan::PlanRequest<double>::with_b4(kIn, far, 10.0, 1.0), &rep);
  REQUIRE(no.code() == ErrorCode::HOutOfRange);
  REQUIRE(!no.value.valid);
  REQUIRE(rep.has_h_range);
  const double b4 = 1.0;
  const auto d = ffplan::cm_path_unchecked(Params::paper_example(), kIn, far, &b4, 1).value;
  double hmax = -2;
  for (int i = 0; i <= 2000; ++i) hmax = std::max(hmax, d.h_s(i / 2000.0));
  REQUIRE(rep.h_range.max >= hmax - 1e-12);
  REQUIRE(rep.h_range.max > 1);
  // The CM planner never falls back.
  REQUIRE(!rep.fell_back);
  // Verification accepts the front door's plan.
  const auto chk = ffplan::verify_attitude(r.value);
  REQUIRE(chk.ok());
  REQUIRE(chk.value.max_error < 1e-8);
  REQUIRE(chk.value.goal_error < 1e-8);
}

TEST_CASE("front door: r0 > 0 falls back to the numeric planner when the analytic one refuses", "[front]") {
  Params o = Params::paper_example();
  o.r(0) = 0.5;
  const auto model = ffplan::make_model(o).value;
  ffplan::PlanReport<double> rep;
  // The paper's goal is outside the analytic route's reachable set for r0 = 0.5 m.
  const auto r = ffplan::plan(model, ffplan::PlanRequest<double>::with_b4(kIn, kFin, 10.0, 0.0), &rep);
  REQUIRE(r.ok());
  REQUIRE(!r.value.is_cm);
  REQUIRE(r.value.method == ffplan::PlanMethod::Numeric);
  REQUIRE(rep.fell_back);
  REQUIRE(ffplan::category(rep.fallback_code) == ErrorCategory::Infeasible);
  REQUIRE(std::strlen(rep.fallback_message) > 10);
  REQUIRE(rep.end_error < 1e-9);
  const auto chk = ffplan::verify_attitude(r.value);
  REQUIRE(chk.ok());
  REQUIRE(chk.value.goal_error < 1e-8);
  // Analytic only: the refusal itself, with the v range of the refused path.
  auto rq = ffplan::PlanRequest<double>::with_b4(kIn, kFin, 10.0, 0.0);
  rq.method = ffplan::MethodChoice::Analytic;
  const auto a = ffplan::plan(model, rq, &rep);
  REQUIRE(!a.ok());
  REQUIRE(a.category() == ErrorCategory::Infeasible);
  REQUIRE(!rep.fell_back);
  // Input errors never fall back.
  auto bad = ffplan::PlanRequest<double>::with_b4(kIn, kFin, -1.0, 0.0);
  REQUIRE(ffplan::plan(model, bad, &rep).code() == ErrorCode::DurationInvalid);
  REQUIRE(!rep.fell_back);
  // A reachable goal plans analytically.
  Vec3 g2 = kFin;
  g2(0) = -24.34 * kDeg;
  const auto an = ffplan::plan(model, ffplan::PlanRequest<double>::max_margin(kIn, g2, 10.0), &rep);
  REQUIRE(an.ok());
  REQUIRE(an.value.method == ffplan::PlanMethod::Analytic);
  REQUIRE(!rep.fell_back);
  REQUIRE(rep.has_margin);
  // The numeric method takes no shape.
  auto num = ffplan::PlanRequest<double>::with_b4(kIn, kFin, 10.0, 3.0);
  num.method = ffplan::MethodChoice::Numeric;
  REQUIRE(ffplan::plan(model, num).code() == ErrorCode::MethodInvalid);
  // Max margin with degree > 4 is CM-only.
  REQUIRE(ffplan::plan(model, ffplan::PlanRequest<double>::max_margin(kIn, g2, 10.0, 5)).code() ==
          ErrorCode::MethodInvalid);
}
