// Forward simulation of the feed-forward torques (simulate.hpp), checked against physics computed
// here: the system CM and the angular momentum of the full model from body positions, and the
// CM-mount identity I0 theta0_ddot = -tau_1 (the joint-1 reaction is the only torque on the spacecraft).
#include <catch2/catch.hpp>

#include <ffplan/ffplan.hpp>
#include <ffplan/simulate.hpp>

#include "support.hpp"

using namespace fftest;

namespace {
const Vec3 kIn = Vec3(10, 40, 45) * kDeg;
const Vec3 kFin = Vec3(-45, 60, 70) * kDeg;
}  // namespace

TEST_CASE("simulating the plan's torques on the same system tracks the plan", "[simulate]") {
  const Params p = Params::paper_example();
  const auto pl = ffplan::plan(p, kIn, kFin, 10.0, 1.0);
  REQUIRE(pl.ok());
  const auto s = ffplan::simulate(pl.value, p);
  REQUIRE(s.ok());
  CHECK(s.value.max_tracking_error < 1e-7);
  CHECK(s.value.final_attitude_error < 1e-8);
  CHECK(s.value.max_tracking_error_full < 1e-7);
  CHECK(s.value.final_attitude_error_full < 1e-8);
  CHECK(s.value.max_model_difference < 1e-7);
  CHECK(s.value.max_cm_drift < 1e-8);
  REQUIRE(s.value.t.size() == 501);
  CHECK(s.value.t.back() == Approx(10.0));
}

TEST_CASE("full model keeps zero angular momentum (first-principles check)", "[simulate]") {
  // Angular momentum of the full model's theta history: finite differences of the sampled angles,
  // momentum from support.hpp's first-principles positions.
  const Params p = Params::paper_example();
  const auto pl = ffplan::plan(p, kIn, kFin, 10.0, 1.0).value;
  ffplan::SimOptions o;
  o.n_out = 2001;
  const auto s = ffplan::simulate(pl, p, o).value;
  const double dt = s.t[1] - s.t[0];
  double worst = 0;
  for (size_t i = 1; i + 1 < s.t.size(); ++i) {
    const Vec3 thd = (s.theta_full[i + 1] - s.theta_full[i - 1]) / (2 * dt);
    worst = std::max(worst, std::fabs(angular_momentum_fp(p, s.theta_full[i], thd)));
  }
  CHECK(worst < 1e-4);  // limited by the central differences of the samples (O(dt^2))
}

TEST_CASE("CM mount: the final attitude depends on I0 only, as I0 theta0_ddot = -tau_1 demands", "[simulate]") {
  const Params p = Params::paper_example();
  const auto pl = ffplan::plan(p, kIn, kFin, 10.0, 1.0).value;
  ffplan::SimOptions o;
  o.full_model = true;
  for (double f : {0.9, 0.95, 1.05, 1.1}) {
    for (int which = 0; which < 4; ++which) {
      Params t = p;
      if (which == 0) t.m(0) *= f;
      if (which == 1) t.I(0) *= f;
      if (which == 2) t.m(2) *= f;
      if (which == 3) t.I(2) *= f;
      const auto s = ffplan::simulate(pl, t, o);
      REQUIRE(s.ok());
      // theta0(T) - theta0_in = -(1/I0_true) int int tau_1 = (I0_plan / I0_true) (theta0_fin - theta0_in).
      const double expected = which == 1 ? std::fabs((kFin(0) - kIn(0)) * (1 - 1 / f)) : 0.0;
      CHECK(s.value.final_attitude_error == Approx(expected).margin(1e-7));
      CHECK(s.value.final_attitude_error_full == Approx(expected).margin(1e-7));
      if (which != 1) CHECK(s.value.max_tracking_error > 1e-4);  // the joints do miss their path
    }
  }
}

TEST_CASE("simulate reports bad input as errors", "[simulate][errors]") {
  const Params p = Params::paper_example();
  const auto pl = ffplan::plan(p, kIn, kFin, 10.0, 1.0).value;
  Params bad = p;
  bad.m(1) = -1;
  CHECK(ffplan::simulate(pl, bad).code() == ffplan::ErrorCode::MassNotPositive);
  ffplan::SimOptions o;
  o.rtol = 0;
  CHECK(ffplan::simulate(pl, p, o).code() == ffplan::ErrorCode::ToleranceInvalid);
}
