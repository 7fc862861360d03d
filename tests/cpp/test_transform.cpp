// The CM-mount transform of Section III.B (Eqs. 21-27): round trips on both branches and with
// extra turns, Eq. 8 against the first-principles momentum coefficients, and the domain of Eq. 27.
#include <catch2/catch.hpp>

#include <ffplan/ffplan.hpp>

#include "support.hpp"

using namespace fftest;

namespace {

std::vector<Params> cm_parameter_sets() {
  std::vector<Params> sets{Params::paper_example()};
  RandomParams rp(2024);
  for (int i = 0; i < 5; ++i) sets.push_back(rp.draw(0.0));
  return sets;
}

// Angle difference reduced to (-pi, pi].
double wrap(double a) { return std::remainder(a, 2 * kPi); }

}  // namespace

TEST_CASE("Eq. 22: alpha coefficients equal the constant entries of the first-principles KE matrix (r0 = 0)",
          "[transform]") {
  RandomParams rng(1);
  for (const Params& p : cm_parameter_sets()) {
    const auto a = ffplan::cm_coefficients(p);
    REQUIRE(a.ok());
    // With r0 = 0: K00, K11, K22 are constant and K12 = alpha3 cos(theta1 - theta2).
    for (int n = 0; n < 5; ++n) {
      const Vec3 th = rng.angles();
      const Mat3 K = ke_matrix_ad(p, th);
      REQUIRE(std::abs(a.value.alpha0 - K(0, 0)) < 1e-12 * K(0, 0));
      REQUIRE(std::abs(a.value.alpha1 - K(1, 1)) < 1e-12 * K(1, 1));
      REQUIRE(std::abs(a.value.alpha2 - K(2, 2)) < 1e-12 * K(2, 2));
      REQUIRE(std::abs(a.value.alpha3 * std::cos(th(1) - th(2)) - K(1, 2)) < 1e-12 * K(1, 1));
      REQUIRE(std::abs(K(0, 1)) < 1e-12);
      REQUIRE(std::abs(K(0, 2)) < 1e-12);
    }
  }
}

TEST_CASE("Eqs. 25-26: forward then inverse is the identity on both branches and with turns", "[transform]") {
  RandomParams rng(2);
  int count[2] = {0, 0};
  for (const Params& p : cm_parameter_sets()) {
    const auto a = ffplan::cm_coefficients(p).value;
    for (int n = 0; n < 400; ++n) {
      Vec3 th = rng.angles(4.0);
      const int turns = int(std::floor(rng.uni(-3, 3)));
      const double phi = rng.uni(0.02, kPi - 0.02) * (rng.uni(0, 1) < 0.5 ? -1 : 1);
      th(2) = th(1) + phi + 2 * kPi * turns;
      const ffplan::Branch br = ffplan::branch_of(th);
      REQUIRE(br.sign == (phi > 0 ? 1 : -1));
      REQUIRE(br.turns == turns);
      ++count[br.sign > 0 ? 0 : 1];
      const Vec3 uvw = ffplan::cm_forward(a, th);
      const auto inv = ffplan::cm_inverse(a, uvw(0), uvw(1), uvw(2), br);
      REQUIRE(inv.ok());
      INFO("theta = " << th.transpose() << ", branch " << br.sign << "/" << br.turns);
      REQUIRE((inv.value - th).cwiseAbs().maxCoeff() < 1e-9);
      // The other sign gives the mirror pose: same v, w, theta2 - theta1 negated (mod 2 pi).
      ffplan::Branch other = br;
      other.sign = -br.sign;
      const auto mir = ffplan::cm_inverse(a, uvw(0), uvw(1), uvw(2), other);
      REQUIRE(mir.ok());
      REQUIRE(std::abs(wrap((mir.value(2) - mir.value(1)) + (th(2) - th(1)))) < 1e-9);
      // ... and it maps forward to the same (u, v, w).
      REQUIRE(rel_err(ffplan::cm_forward(a, mir.value), uvw) < 1e-12);
      // Checked versions agree.
      const auto f2 = ffplan::transform_forward(p, th);
      REQUIRE(f2.ok());
      REQUIRE(rel_err(f2.value, uvw) < 1e-15);
      const auto i2 = ffplan::transform_inverse(p, uvw(0), uvw(1), uvw(2), br);
      REQUIRE(i2.ok());
      REQUIRE((i2.value - th).cwiseAbs().maxCoeff() < 1e-9);
    }
  }
  REQUIRE(count[0] > 100);
  REQUIRE(count[1] > 100);
}

TEST_CASE("Eqs. 25-26: stretched and folded arms (|h| = 1) survive forward then inverse", "[transform]") {
  // cm_forward rounds v; for theta2 - theta1 = k pi the inverse must still accept it.
  RandomParams rng(6);
  for (const Params& p : cm_parameter_sets()) {
    const auto a = ffplan::cm_coefficients(p).value;
    for (int n = 0; n < 200; ++n) {
      Vec3 th = rng.angles(4.0);
      const int k = int(std::floor(rng.uni(-4, 4)));
      th(2) = th(1) + k * kPi;
      const Vec3 uvw = ffplan::cm_forward(a, th);
      const auto inv = ffplan::cm_inverse(a, uvw(0), uvw(1), uvw(2), ffplan::branch_of(th));
      INFO("theta = " << th.transpose() << ", h - cos = " << ffplan::cm_h(a, uvw(1)) - std::cos(k * kPi));
      REQUIRE(inv.ok());
      REQUIRE(std::abs(wrap(inv.value(2) - th(2))) < 1e-7);  // acos is ill-conditioned at |h| = 1
      REQUIRE(rel_err(ffplan::cm_forward(a, inv.value), uvw) < 1e-12);
    }
  }
}

TEST_CASE("Eqs. 25-26: inverse then forward is the identity over the whole of Eq. 27", "[transform]") {
  RandomParams rng(3);
  for (const Params& p : cm_parameter_sets()) {
    const auto a = ffplan::cm_coefficients(p).value;
    for (int n = 0; n < 400; ++n) {
      const double h = rng.uni(-1, 1);
      const double v = a.alpha1 + 2 * a.alpha3 * h, u = rng.uni(-20, 20), w = rng.uni(-7, 7);
      ffplan::Branch br;
      br.sign = rng.uni(0, 1) < 0.5 ? -1 : 1;
      br.turns = int(std::floor(rng.uni(-3, 3)));
      const auto th = ffplan::cm_inverse(a, u, v, w, br);
      REQUIRE(th.ok());
      const Vec3 back = ffplan::cm_forward(a, th.value);
      INFO("u, v, w = " << u << ", " << v << ", " << w);
      REQUIRE(std::abs(back(0) - u) < 1e-11 * (1 + std::abs(u)));
      REQUIRE(std::abs(back(1) - v) < 1e-11 * (1 + std::abs(v)));
      REQUIRE(back(2) == w);
      // h at the configuration (Eq. 31) is cos(theta1 - theta2).
      REQUIRE(std::abs(std::cos(th.value(1) - th.value(2)) - h) < 1e-12);
    }
    // The boundary of Eq. 27 itself (|h| = 1) is in the domain and gives finite angles.
    for (double h : {-1.0, 1.0}) {
      const auto th = ffplan::cm_inverse(a, 1.0, a.alpha1 + 2 * a.alpha3 * h, 0.3);
      REQUIRE(th.ok());
      REQUIRE(th.value.allFinite());
    }
  }
}

TEST_CASE("Eq. 8: grad u + v grad w = (P, Q, R) to 1e-10 (AutoDiff of cm_forward)", "[transform][eq8]") {
  RandomParams rng(4);
  double worst = 0;
  for (const Params& p : cm_parameter_sets()) {
    const auto a = ffplan::cm_coefficients(p).value;
    const ffplan::CmCoefficients<AD3> aa{AD3(a.alpha0), AD3(a.alpha1), AD3(a.alpha2), AD3(a.alpha3)};
    for (int n = 0; n < 200; ++n) {
      const Vec3 th = rng.angles(6.0);
      const ffplan::Vector3<AD3> tha(AD3(th(0), 3, 0), AD3(th(1), 3, 1), AD3(th(2), 3, 2));
      const ffplan::Vector3<AD3> uvw = ffplan::cm_forward(aa, tha);
      const Vec3 grad_u = uvw(0).derivatives(), grad_w = uvw(2).derivatives();
      const double v = uvw(1).value();
      // (P, Q, R) from first principles: the coefficients of the angular momentum (Eq. 4).
      Vec3 pqr;
      for (int j = 0; j < 3; ++j) pqr(j) = angular_momentum_fp(p, th, Vec3::Unit(j));
      const Vec3 lhs = grad_u + v * grad_w;
      const double e = (lhs - pqr).cwiseAbs().maxCoeff();
      worst = std::max(worst, e);
      INFO("theta = " << th.transpose() << ", lhs = " << lhs.transpose() << ", PQR = " << pqr.transpose());
      REQUIRE(e < 1e-10);
      REQUIRE((lhs - ffplan::pfaffian(p, th)).cwiseAbs().maxCoeff() < 1e-10);
    }
  }
  WARN("worst |grad u + v grad w - (P, Q, R)| = " << worst << " kg m^2");
}

TEST_CASE("Eq. 8 also holds with central differences of cm_forward", "[transform][eq8]") {
  RandomParams rng(5);
  const Params p = Params::paper_example();
  const auto a = ffplan::cm_coefficients(p).value;
  for (int n = 0; n < 50; ++n) {
    const Vec3 th = rng.angles(3.0);
    Vec3 gu, gw;
    for (int k = 0; k < 3; ++k) {
      auto f = [&](double s) -> Vec3 {
        Vec3 x = th;
        x(k) += s;
        return ffplan::cm_forward(a, x);
      };
      const Vec3 d = d5(f, 1e-3);
      gu(k) = d(0);
      gw(k) = d(2);
    }
    const double v = ffplan::cm_forward(a, th)(1);
    Vec3 pqr;
    for (int j = 0; j < 3; ++j) pqr(j) = angular_momentum_fp(p, th, Vec3::Unit(j));
    REQUIRE((gu + v * gw - pqr).cwiseAbs().maxCoeff() < 1e-10);
  }
}

TEST_CASE("Eq. 27: the inverse outside [-1, 1] fails with InverseOutOfDomain, never NaN", "[transform][errors]") {
  const auto a = ffplan::cm_coefficients(Params::paper_example()).value;
  for (double h : {1.0 + 1e-12, 1.0001, 1.5, 10.0, -1.0 - 1e-12, -1.0001, -3.0, 1e300, -1e300}) {
    const double v = a.alpha1 + 2 * a.alpha3 * h;
    for (int sign : {1, -1}) {
      const auto r = ffplan::cm_inverse(a, 0.5, v, 0.2, ffplan::Branch{sign, 0});
      INFO("h = " << h << ", sign = " << sign);
      REQUIRE_FALSE(r.ok());
      REQUIRE(r.code() == ffplan::ErrorCode::InverseOutOfDomain);
      REQUIRE(std::string(r.message()).find("Eq. 27") != std::string::npos);
      REQUIRE_FALSE(r.value.hasNaN());
      const auto r2 = ffplan::transform_inverse(Params::paper_example(), 0.5, v, 0.2, ffplan::Branch{sign, 0});
      REQUIRE(r2.code() == ffplan::ErrorCode::InverseOutOfDomain);
      REQUIRE_FALSE(r2.value.hasNaN());
    }
  }
}
