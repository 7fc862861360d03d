// Tests of the general-mount (r0 != 0) transform (include/ffplan/general_transform.hpp, docs/general_mount.md).
// Expected values come from independent computations: Eigen AutoDiff of the forward map against pfaffian() (Eq. 6),
// inertia_constants() for the factorisation, central differences for the printed Eqs. 19b/19c, known ground-truth
// configurations for the inverse, and the CM transform (Eq. 25) for the r0 = 0 limit.
// Standalone: build with
//   g++ -std=c++17 -O2 -Wall -Wextra -I include -I/usr/include/eigen3 tests/cpp/test_general_transform.cpp -o /tmp/tgt
// (define FFPLAN_TEST_SEPARATE_MAIN to link with tests/cpp/catch_main.cpp instead).
#ifndef FFPLAN_TEST_SEPARATE_MAIN
#define CATCH_CONFIG_MAIN
#endif
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <unsupported/Eigen/AutoDiff>

#include <ffplan/dynamics.hpp>
#include <ffplan/general_transform.hpp>
#include <ffplan/transform.hpp>

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Params = ffplan::SystemParams<double>;
using Coeffs = ffplan::GeneralCoefficients<double>;
using AD = Eigen::AutoDiffScalar<Eigen::Vector3d>;
using ADVec3 = Eigen::Matrix<AD, 3, 1>;
using ffplan::ErrorCode;
const double kPi = 3.141592653589793;

Params table1_r0(double r0) {
  Params p = Params::paper_example();
  p.r(0) = r0;
  return p;
}

Params random_params(std::mt19937& rng) {
  std::uniform_real_distribution<double> um(1.0, 60.0), uI(0.05, 3.0), ul(0.1, 1.0), ur0(0.05, 1.5);
  Params p;
  p.m << um(rng), um(rng) / 5, um(rng) / 5;
  p.I << uI(rng), uI(rng) / 3, uI(rng) / 3;
  p.l << 0.0, ul(rng), ul(rng);
  p.r << ur0(rng), ul(rng), ul(rng);
  return p;
}

std::vector<Params> parameter_sets() {
  std::vector<Params> sets = {table1_r0(0.5), table1_r0(0.0), table1_r0(1.2), table1_r0(0.05)};
  std::mt19937 rng(20240611u);
  for (int i = 0; i < 6; ++i) sets.push_back(random_params(rng));
  return sets;
}

Vec3 random_theta(std::mt19937& rng) {
  std::uniform_real_distribution<double> ua(-kPi, kPi);
  return Vec3(ua(rng), ua(rng), ua(rng));
}

ADVec3 ad_theta(const Vec3& th) {
  ADVec3 x;
  for (int k = 0; k < 3; ++k) x(k) = AD(th(k), 3, k);
  return x;
}

ffplan::GeneralCoefficients<AD> ad_coeffs(const Coeffs& c) {
  ffplan::GeneralCoefficients<AD> a;
  a.g0 = AD(c.g0); a.g1 = AD(c.g1); a.g2 = AD(c.g2);
  a.e0 = AD(c.e0); a.e1 = AD(c.e1); a.e2 = AD(c.e2);
  a.rho_min = AD(c.rho_min); a.rho_max = AD(c.rho_max);
  for (AD* s : {&a.g0, &a.g1, &a.g2, &a.e0, &a.e1, &a.e2, &a.rho_min, &a.rho_max}) s->derivatives() = Vec3::Zero();
  return a;
}

// Forward map and its exact Jacobian by automatic differentiation (rows: grad u, grad v, grad w).
void forward_autodiff(const Coeffs& c, const Vec3& th, Vec3& uvw, Mat3& J) {
  const ADVec3 y = ffplan::general_forward(ad_coeffs(c), ad_theta(th));
  for (int i = 0; i < 3; ++i) {
    uvw(i) = y(i).value();
    J.row(i) = y(i).derivatives().transpose();
  }
}

ffplan::InertiaConstants<AD> ad_constants(const ffplan::InertiaConstants<double>& k) {
  ffplan::InertiaConstants<AD> a{AD(k.d00), AD(k.d11), AD(k.d22), AD(k.k01), AD(k.k02), AD(k.k12)};
  for (AD* s : {&a.d00, &a.d11, &a.d22, &a.k01, &a.k02, &a.k12}) s->derivatives() = Vec3::Zero();
  return a;
}

// Sampling filter only (keeps random points away from folds): sigma_min / sigma_max of the scaled d(u,X,Y)/dtheta.
double fold_distance(const Coeffs& c, const Vec3& th) { return ffplan::general_fold_distance(c, th); }

// ---- the printed Eqs. 19a-19c with Appendix B, transcribed from the paper -----------------------------------
struct Printed19 {
  double a[14], b[14], c0, c1, c2, M;
  explicit Printed19(const Params& p) {
    const double m0 = p.m(0), m1 = p.m(1), m2 = p.m(2), I0 = p.I(0), I1 = p.I(1), I2 = p.I(2);
    const double l1 = p.l(1), l2 = p.l(2), r0 = p.r(0), r1 = p.r(1);
    M = m0 + m1 + m2;
    const double L = l1 * m0 + (m0 + m1) * r1, Rr = r1 * m2 + (m1 + m2) * l1;
    a[0] = 0;
    a[1] = (m0 * m1 * r0 * r0 * r1 + I0 * L) / L;
    a[2] = (l1 * l2 * l2 * m1 * m2 + I2 * Rr) / Rr;
    a[3] = -I1 + l1 * m1 * r1;
    a[4] = -I1 + l1 * m1 * r1;
    a[5] = -m0 * r0 * Rr / M;
    a[6] = -L * Rr / M;
    a[7] = -l2 * m2 * L / M;
    a[8] = m0 * m0 * r0 * r0 * Rr / (M * L);
    a[9] = L * Rr / M;
    a[10] = l2 * l2 * m2 * m2 * L / (M * Rr);
    a[11] = m0 * r0 * Rr / M;
    a[12] = l2 * m0 * m2 * r0 / M;
    a[13] = l2 * m2 * L / M;
    const double n = l1 * m0 * (l2 * m2 + (m1 + m2) * r0) + m2 * r1 * (m0 * r0 + (m0 + m1) * l2);
    const double M2 = M * M;
    b[0] = (-I1 + l1 * m1 * r1) / M;
    b[1] = m0 * r0 * n / (M2 * L);
    b[2] = -m0 * m0 * r0 * r0 * Rr / (M2 * L);
    b[3] = n / M2;
    b[4] = -2 * m0 * r0 * Rr / M2;
    b[5] = -L * Rr / M2;
    b[6] = l2 * m2 * n / (M2 * L);
    b[7] = 2 * l2 * m0 * m2 * r0 / M2;
    b[8] = -2 * l2 * m2 * L / M2;
    b[9] = -l2 * l2 * m2 * m2 * L / (M2 * Rr);
    b[10] = L * Rr / M2;
    b[11] = -2 * m0 * r0 * Rr / M2;
    b[12] = -2 * L * Rr / M2;
    b[13] = -2 * l2 * m2 * L / M2;
    c0 = m0 * r0 / L + l2 * m2 / Rr;
    c1 = -m0 * r0 / L;
    c2 = -l2 * m2 / Rr;
    w_coef[0] = M * m0 * r0 / (m0 * l1 + r1 * (m0 + m1));
    w_coef[1] = M;
    w_coef[2] = M * m2 * l2 / (m2 * r1 + l1 * (m1 + m2));
  }
  double w_coef[3];
  double s(const Vec3& t) const { return c0 + c1 * std::cos(t(0)) - std::cos(t(1)) + c2 * std::cos(t(2)); }
  double w(const Vec3& t) const {  // Eq. 19a
    return w_coef[0] * std::cos(t(0)) + w_coef[1] * std::cos(t(1)) + w_coef[2] * std::cos(t(2));
  }
  double u(const Vec3& t) const {  // Eq. 19b
    using std::asin; using std::cos; using std::sin; using std::sqrt;
    const double sa = s(t), root = sqrt(1 - sa * sa);
    return a[1] * t(0) + a[2] * t(2) + a[3] * asin(cos(t(1))) + a[4] * asin(sa) +
           (a[5] * cos(t(0)) + a[6] * cos(t(1)) + a[7] * cos(t(2))) * root + a[8] * sin(2 * t(0)) +
           a[9] * sin(2 * t(1)) + a[10] * sin(2 * t(2)) + a[11] * sin(t(0) + t(1)) + a[12] * sin(t(0) + t(2)) +
           a[13] * sin(t(1) + t(2));
  }
  double v(const Vec3& t) const {  // Eq. 19c
    using std::cos; using std::sin; using std::sqrt;
    const double sa = s(t), root = sqrt(1 - sa * sa);
    const double c0_ = cos(t(0)), c1_ = cos(t(1)), c2_ = cos(t(2));
    const double num = b[0] + b[1] * c0_ + b[2] * c0_ * c0_ + b[3] * c1_ + b[4] * c0_ * c1_ + b[5] * c1_ * c1_ +
                       b[6] * c2_ + b[7] * c0_ * c2_ + b[8] * c1_ * c2_ + b[9] * c2_ * c2_;
    return num / root + b[10] * root + b[11] * sin(t(0)) + b[12] * sin(t(1)) + b[13] * sin(t(2));
  }
};

template <class F>
Vec3 central_gradient(F f, const Vec3& t, double h) {
  Vec3 g;
  for (int k = 0; k < 3; ++k) {
    Vec3 a = t, b = t;
    a(k) += h;
    b(k) -= h;
    g(k) = (f(a) - f(b)) / (2 * h);
  }
  return g;
}

}  // namespace

TEST_CASE("general_coefficients: K_jk = g_j g_k and e_k = d_kk - g_k^2 (against inertia_constants)", "[general]") {
  for (const Params& p : parameter_sets()) {
    const auto r = ffplan::general_coefficients(p);
    REQUIRE(r.ok());
    const Coeffs& c = r.value;
    const auto k = ffplan::inertia_constants(p);
    const double s = k.d00 + k.d11 + k.d22;
    CHECK(std::abs(c.g0 * c.g1 - k.k01) <= 1e-13 * s);
    CHECK(std::abs(c.g0 * c.g2 - k.k02) <= 1e-13 * s);
    CHECK(std::abs(c.g1 * c.g2 - k.k12) <= 1e-13 * s);
    CHECK(std::abs(c.e0 - (k.d00 - c.g0 * c.g0)) <= 1e-13 * s);
    CHECK(std::abs(c.e1 - (k.d11 - c.g1 * c.g1)) <= 1e-13 * s);
    CHECK(std::abs(c.e2 - (k.d22 - c.g2 * c.g2)) <= 1e-13 * s);
    CHECK(c.rho_max == Approx(c.g0 + c.g1 + c.g2));
    CHECK(c.rho_min >= 0.0);
  }
}

TEST_CASE("general_coefficients: annulus of |Z| against a brute-force grid", "[general]") {
  for (double r0 : {0.0, 0.5, 1.2}) {
    const Coeffs c = ffplan::general_coefficients(table1_r0(r0)).value;
    double lo = 1e300, hi = 0;
    const int n = 120;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {  // theta0 = 0 by rotation invariance of |Z|
        const Vec3 th(0, 2 * kPi * i / n, 2 * kPi * j / n);
        const double z = ffplan::general_z(c, th).norm();
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
    CHECK(hi == Approx(c.rho_max).epsilon(1e-9));
    CHECK(lo >= c.rho_min - 1e-12);
    CHECK(lo <= c.rho_min + 0.01 * c.rho_max);  // the grid comes within 1 % of the bound
  }
  CHECK(ffplan::general_coefficients(table1_r0(0.5)).value.rho_min > 0.4);  // Table 1, r0 = 0.5: Z never vanishes
  CHECK(ffplan::general_coefficients(table1_r0(1.2)).value.rho_min == 0.0);
}

TEST_CASE("Eq. 8 holds for the derived transform: grad u + v grad w = (P, Q, R) (AutoDiff)", "[general][eq8]") {
  std::mt19937 rng(7u);
  double worst = 0;
  for (const Params& p : parameter_sets()) {
    const Coeffs c = ffplan::general_coefficients(p).value;
    for (int i = 0; i < 300; ++i) {
      const Vec3 th = random_theta(rng) * 3.0;  // beyond one turn too
      if (ffplan::general_z(c, th).norm() < 1e-3 * c.rho_max) continue;
      Vec3 uvw;
      Mat3 J;
      forward_autodiff(c, th, uvw, J);
      const Vec3 pqr = ffplan::pfaffian(p, th);
      const Vec3 res = J.row(0).transpose() + uvw(1) * J.row(2).transpose() - pqr;
      worst = std::max(worst, res.cwiseAbs().maxCoeff());
      REQUIRE(res.cwiseAbs().maxCoeff() < 1e-10);
      // analytic Jacobian against AutoDiff
      const auto Ja = ffplan::general_jacobian(c, th);
      REQUIRE(Ja.ok());
      REQUIRE((Ja.value - J).cwiseAbs().maxCoeff() < 1e-10 * (1 + J.cwiseAbs().maxCoeff()));
    }
  }
  WARN("max |grad u + v grad w - (P,Q,R)| over all sets: " << worst << " kg m^2");
}

TEST_CASE("det d(u,v,w)/dtheta = -(P P' + Q Q' + R R') (Eqs. 9, 12) and = 2 det d(u,X,Y)/dtheta", "[general]") {
  std::mt19937 rng(11u);
  for (const Params& p : parameter_sets()) {
    const Coeffs c = ffplan::general_coefficients(p).value;
    const auto kad = ad_constants(ffplan::inertia_constants(p));
    for (int i = 0; i < 50; ++i) {
      const Vec3 th = random_theta(rng);
      if (ffplan::general_z(c, th).norm() < 1e-3 * c.rho_max) continue;
      const auto F = ffplan::pfaffian(kad, ad_theta(th));  // P, Q, R with exact gradients
      const Vec3 dP = F(0).derivatives(), dQ = F(1).derivatives(), dR = F(2).derivatives();
      const double Pp = dQ(2) - dR(1), Qp = dR(0) - dP(2), Rp = dP(1) - dQ(0);  // Eq. 9
      const double nonint = F(0).value() * Pp + F(1).value() * Qp + F(2).value() * Rp;
      const Mat3 J = ffplan::general_jacobian(c, th).value;
      CHECK(J.determinant() == Approx(-nonint).margin(1e-10));
      CHECK(J.determinant() == Approx(2 * ffplan::general_cartesian_jacobian(c, th).determinant()).margin(1e-10));
    }
  }
}

TEST_CASE("the printed Eqs. 19b/19c (Appendix B) FAIL Eq. 8: why they are not used", "[general][eq8][paper]") {
  const Params p = table1_r0(0.5);
  const Printed19 pr(p);
  const Coeffs c = ffplan::general_coefficients(p).value;
  std::mt19937 rng(12345u);
  std::vector<double> res19, res_ours;
  for (int i = 0; i < 2000 && res19.size() < 300; ++i) {
    const Vec3 th = random_theta(rng);
    if (!(std::abs(pr.s(th)) < 0.99)) continue;  // Eq. 20 (with margin for the differences)
    const double h = 1e-6;
    const Vec3 gu = central_gradient([&](const Vec3& t) { return pr.u(t); }, th, h);
    const Vec3 gw = central_gradient([&](const Vec3& t) { return pr.w(t); }, th, h);
    const Vec3 pqr = ffplan::pfaffian(p, th);
    res19.push_back((gu + pr.v(th) * gw - pqr).norm());
    // The same finite-difference machinery applied to the derived transform (so the test can tell them apart).
    const double w0 = ffplan::general_forward(c, th)(2);
    const Vec3 gu2 = central_gradient([&](const Vec3& t) { return ffplan::general_forward(c, t)(0); }, th, h);
    const Vec3 gw2 = central_gradient([&](const Vec3& t) { return ffplan::general_forward(c, t, w0)(2); }, th, h);
    res_ours.push_back((gu2 + ffplan::general_forward(c, th)(1) * gw2 - pqr).norm());
  }
  REQUIRE(res19.size() >= 100);
  std::sort(res19.begin(), res19.end());
  std::sort(res_ours.begin(), res_ours.end());
  const double med = res19[res19.size() / 2], mx = res19.back(), mn = res19.front();
  WARN("printed 19b/19c, Table 1 with r0 = 0.5 m, " << res19.size() << " random points inside Eq. 20: |grad u + v grad w"
       " - (P,Q,R)| min " << mn << ", median " << med << ", max " << mx << " kg m^2; derived transform by the same"
       " differences: max " << res_ours.back());
  CHECK(med > 1.0);    // of the size of P, Q, R themselves
  CHECK(mx > 4.0);
  CHECK(mn > 0.1);     // nowhere correct
  CHECK(res_ours.back() < 1e-6);
}

TEST_CASE("general_forward with w_ref returns the branch of arg Z nearest to w_ref", "[general]") {
  const Coeffs c = ffplan::general_coefficients(table1_r0(0.5)).value;
  const Vec3 th(0.3, 2.9, 3.0);
  const double w = ffplan::general_forward(c, th)(2);
  REQUIRE(w > -kPi);
  REQUIRE(w <= kPi);
  for (int n : {-3, -1, 0, 2, 5}) {
    const double ref = w + 2 * kPi * n + 0.4;
    CHECK(ffplan::general_forward(c, th, ref)(2) == Approx(w + 2 * kPi * n).margin(1e-12));
  }
  // continuity along a path that winds Z around the origin twice (rho_min > 0 here: |Z| never vanishes)
  double wprev = ffplan::general_forward(c, Vec3(0, 0, 0))(2);
  for (int i = 1; i <= 400; ++i) {
    const double s = 4 * kPi * i / 400;
    const double wn = ffplan::general_forward(c, Vec3(s, s, s), wprev)(2);
    REQUIRE(std::abs(wn - wprev) < 0.1);
    wprev = wn;
  }
  CHECK(wprev == Approx(4 * kPi).margin(1e-9));  // all links aligned: arg Z = theta exactly, unwrapped
}

TEST_CASE("general_inverse: forward then inverse returns the configuration (warm start)", "[general][inverse]") {
  std::mt19937 rng(99u);
  std::normal_distribution<double> nd(0.0, 0.01);
  int tested = 0;
  double worst = 0;
  for (const Params& p : parameter_sets()) {
    const Coeffs c = ffplan::general_coefficients(p).value;
    for (int i = 0; i < 100; ++i) {
      const Vec3 th = random_theta(rng);
      if (fold_distance(c, th) < 5e-2) continue;  // keep away from folds, where two solutions merge
      const Vec3 x = ffplan::general_forward(c, th);
      const Vec3 guess = th + Vec3(nd(rng), nd(rng), nd(rng));
      const auto r = ffplan::general_inverse(c, x(0), x(1), x(2), guess);
      REQUIRE(r.ok());
      worst = std::max(worst, (r.value - th).cwiseAbs().maxCoeff());
      REQUIRE((r.value - th).cwiseAbs().maxCoeff() < 1e-9);
      ++tested;
    }
  }
  REQUIRE(tested > 300);
  WARN("inverse round trip: " << tested << " points, max |theta - theta_true| = " << worst << " rad");
}

TEST_CASE("general_inverse: v = 0 is solvable (Z = 0, Cartesian Newton) when rho_min = 0", "[general][inverse]") {
  const Params p = table1_r0(1.2);
  const Coeffs c = ffplan::general_coefficients(p).value;
  REQUIRE(c.rho_min == 0.0);
  // A closed triangle g0 e^{i0} + g1 e^{i t1} + g2 e^{i t2} = 0 by the law of cosines.
  const double cphi = (c.g0 * c.g0 - c.g1 * c.g1 - c.g2 * c.g2) / (2 * c.g1 * c.g2);
  const double phi = std::acos(cphi);
  const double t1 = kPi - std::atan2(c.g2 * std::sin(phi), c.g1 + c.g2 * std::cos(phi));
  const Vec3 th(0.0, t1, t1 + phi);
  REQUIRE(ffplan::general_z(c, th).norm() < 1e-12);
  const double u = c.e0 * th(0) + c.e1 * th(1) + c.e2 * th(2);
  const auto r = ffplan::general_inverse(c, u, 0.0, 0.7, Vec3(th + Vec3(0.03, -0.02, 0.04)));
  REQUIRE(r.ok());
  CHECK((r.value - th).cwiseAbs().maxCoeff() < 1e-9);
  // and the forward map refuses it
  const auto f = ffplan::transform_forward_general(p, th);
  CHECK(f.code() == ErrorCode::ChartBoundary);
  CHECK(ffplan::general_jacobian(c, th).code() == ErrorCode::ChartBoundary);
  CHECK(ffplan::general_rates(c, th, Vec3(1, 0, 0)).code() == ErrorCode::ChartBoundary);
}

TEST_CASE("general_track_path: continuation along random smooth paths", "[general][inverse][path]") {
  std::mt19937 rng(2024u);
  std::uniform_real_distribution<double> ua(-1.0, 1.0);
  int paths = 0, attempts = 0;
  const int n = 201;
  std::vector<Vec3> truth(n), uvw(n), out(n);
  for (const Params& p : {table1_r0(0.5), table1_r0(0.8), random_params(rng)}) {
    const Coeffs c = ffplan::general_coefficients(p).value;
    int good = 0;
    while (good < 4 && attempts < 400) {
      ++attempts;
      const Vec3 a0 = random_theta(rng), a1(ua(rng), ua(rng), ua(rng)), a2(ua(rng), ua(rng), ua(rng));
      bool usable = true;
      double det0 = 0;
      for (int k = 0; k < n && usable; ++k) {
        const double s = double(k) / (n - 1);
        truth[k] = a0 + 2.0 * s * a1 + 0.5 * std::sin(2 * kPi * s) * a2;
        const double det = ffplan::general_cartesian_jacobian(c, truth[k]).determinant();
        if (k == 0) det0 = det;
        // the ground-truth path must stay on one sheet, away from folds and from Z = 0
        usable = (det > 0) == (det0 > 0) && fold_distance(c, truth[k]) > 2e-2 &&
                 ffplan::general_z(c, truth[k]).norm() > 0.05 * c.rho_max;
        const double wref = k == 0 ? 0.0 : uvw[k - 1](2);
        uvw[k] = k == 0 ? ffplan::general_forward(c, truth[k]) : ffplan::general_forward(c, truth[k], wref);
      }
      if (!usable) continue;
      const auto r = ffplan::general_track_path(c, uvw.data(), n, Vec3(truth[0] + Vec3(0.01, -0.01, 0.01)), out.data());
      REQUIRE(r.ok());
      REQUIRE(r.value.solved == n);
      double err = 0;
      for (int k = 0; k < n; ++k) err = std::max(err, (out[k] - truth[k]).cwiseAbs().maxCoeff());
      REQUIRE(err < 1e-8);
      ++good;
      ++paths;
    }
  }
  REQUIRE(paths >= 8);
}

TEST_CASE("general_track_path: a path that leaves the image of its sheet across a fold is rejected", "[general][path]") {
  // det d(u, X, Y)/dtheta = e0 K12 sin(t2 - t1) + e1 K02 sin(t0 - t2) + e2 K01 sin(t1 - t0) vanishes when all
  // theta_j are equal mod pi (collinear virtual manipulator).
  const Coeffs c = ffplan::general_coefficients(table1_r0(0.5)).value;
  auto G = [&](const Vec3& th) {  // (u, X, Y), computed here from the definitions
    return Vec3(c.e0 * th(0) + c.e1 * th(1) + c.e2 * th(2),
                c.g0 * std::cos(th(0)) + c.g1 * std::cos(th(1)) + c.g2 * std::cos(th(2)),
                c.g0 * std::sin(th(0)) + c.g1 * std::sin(th(1)) + c.g2 * std::sin(th(2)));
  };
  // collinear with the forearm reversed: a fold point (det = 0 exactly) with |Z| = g0 + g1 - g2 strictly inside the
  // annulus (the all-aligned fold would coincide with the boundary v = rho_max^2).
  const Vec3 thf(0.4, 0.4, 0.4 + kPi);
  REQUIRE(ffplan::general_z(c, thf).norm() > c.rho_min + 0.5);
  REQUIRE(ffplan::general_z(c, thf).norm() < c.rho_max - 0.5);
  // Right and left null vectors of the Jacobian at the fold, by central differences of G.
  Mat3 J;
  for (int k = 0; k < 3; ++k) {
    Vec3 a = thf, b = thf;
    a(k) += 1e-6;
    b(k) -= 1e-6;
    J.col(k) = (G(a) - G(b)) / 2e-6;
  }
  Eigen::JacobiSVD<Mat3> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  REQUIRE(svd.singularValues()(2) < 1e-8 * svd.singularValues()(0));
  const Vec3 rnull = svd.matrixV().col(2), lnull = svd.matrixU().col(2);
  const double a = 0.15;
  const double q = lnull.dot(G(thf + a * rnull) + G(thf - a * rnull) - 2 * G(thf)) / (a * a);  // curvature across
  REQUIRE(std::abs(q) > 1e-3);
  // Start at the image of thf + a r (on the sheet), move along -sign(q) lnull, ending well past the fold image.
  const int n = 81;
  std::vector<Vec3> uvw(n), out(n);
  const Vec3 y0 = G(thf + a * rnull);
  const double dist = 1.5 * std::abs(q) * a * a;
  double wprev = std::atan2(y0(2), y0(1));
  for (int k = 0; k < n; ++k) {
    const Vec3 y = y0 - (q > 0 ? 1.0 : -1.0) * dist * double(k) / (n - 1) * lnull;
    double w = std::atan2(y(2), y(1));
    w += 2 * kPi * std::floor((wprev - w) / (2 * kPi) + 0.5);
    uvw[k] = Vec3(y(0), y(1) * y(1) + y(2) * y(2), w);
    wprev = w;
  }
  const auto r = ffplan::general_track_path(c, uvw.data(), n, Vec3(thf + a * rnull), out.data());
  REQUIRE(!r.ok());
  CHECK((r.code() == ErrorCode::SingularJacobian || r.code() == ErrorCode::NoConvergence));
  CHECK(r.value.solved > 0);
  CHECK(r.value.solved < n);
  for (int k = 0; k < r.value.solved; ++k) CHECK(out[k].allFinite());
  for (int k = 0; k < n; ++k) REQUIRE(uvw[k](1) > c.v_min());  // the failure is not a domain (annulus) failure
  for (int k = 0; k < n; ++k) REQUIRE(uvw[k](1) < c.v_max());
  WARN("fold test: tracker stopped at sample " << r.value.solved << " of " << n << " (" << ffplan::to_string(r.code())
       << "), min fold distance met " << r.value.min_fold_distance);
}

TEST_CASE("general_rates: theta_dot = J^-1 (u_dot, v_dot, w_dot) and Eq. 5 holds when u_dot + v w_dot = 0",
          "[general]") {
  std::mt19937 rng(5u);
  const Params p = table1_r0(0.5);
  const Coeffs c = ffplan::general_coefficients(p).value;
  int tested = 0;
  for (int i = 0; i < 100; ++i) {
    const Vec3 th = random_theta(rng);
    if (fold_distance(c, th) < 1e-2) continue;
    Vec3 x;
    Mat3 J;
    forward_autodiff(c, th, x, J);
    const double wd = 0.3, vd = -0.2, ud = -x(1) * wd;  // Eq. 7: du + v dw = 0
    const auto r = ffplan::general_rates(c, th, Vec3(ud, vd, wd));
    REQUIRE(r.ok());
    CHECK((J * r.value - Vec3(ud, vd, wd)).cwiseAbs().maxCoeff() < 1e-10);
    CHECK(std::abs(ffplan::pfaffian(p, th).dot(r.value)) < 1e-10);  // Eq. 5: zero angular momentum
    ++tested;
  }
  REQUIRE(tested > 30);
  // collinear configuration: all sines of differences vanish, det = 0 exactly
  CHECK(ffplan::general_rates(c, Vec3(0.3, 0.3, 0.3), Vec3(1, 0, 0)).code() == ErrorCode::SingularJacobian);
}

TEST_CASE("domain and input errors", "[general][errors]") {
  const Params p = table1_r0(0.5);
  const Coeffs c = ffplan::general_coefficients(p).value;
  const Vec3 g(0.1, 0.2, 0.3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(ffplan::general_inverse(c, 0.0, c.v_max() * 1.01, 0.0, g).code() == ErrorCode::InverseOutOfDomain);
  CHECK(ffplan::general_inverse(c, 0.0, c.v_min() * 0.9, 0.0, g).code() == ErrorCode::InverseOutOfDomain);
  CHECK(ffplan::general_inverse(c, 0.0, -1.0, 0.0, g).code() == ErrorCode::InverseOutOfDomain);
  CHECK(ffplan::general_inverse(c, nan, 1.0, 0.0, g).code() == ErrorCode::AngleNotFinite);
  CHECK(ffplan::general_inverse(c, 0.0, 1.0, 0.0, Vec3(nan, 0, 0)).code() == ErrorCode::AngleNotFinite);
  CHECK(ffplan::transform_forward_general(p, Vec3(nan, 0, 0)).code() == ErrorCode::AngleNotFinite);
  // a start on the collinear fold: singular Jacobian at the first Newton step, reported, not NaN
  const Vec3 th(0.4, 0.4, 0.4);
  const Vec3 x = ffplan::general_forward(c, Vec3(0.5, 0.1, 0.9));
  const auto r = ffplan::general_inverse(c, x(0), x(1), x(2), th);
  CHECK(r.code() == ErrorCode::SingularJacobian);
  CHECK(r.value.allFinite());
  // unreachable target from a start: (u, v, w) with v on the annulus edge but u far off: never NaN
  ffplan::GeneralInverseOptions<double> opt;
  opt.max_iterations = 20;
  const auto r2 = ffplan::general_inverse(c, 1e3, c.v_max(), 0.0, g, opt);
  if (r2.ok()) {
    CHECK(std::abs(ffplan::general_forward(c, r2.value)(0) - 1e3) < 1e-8);
  } else {
    CHECK((r2.code() == ErrorCode::NoConvergence || r2.code() == ErrorCode::SingularJacobian));
  }
  CHECK(r2.value.allFinite());
  // parameters
  Params bad = p;
  bad.m(0) = -1;
  CHECK(ffplan::general_coefficients(bad).code() == ErrorCode::MassNotPositive);
  CHECK(ffplan::transform_forward_general(bad, g).code() == ErrorCode::MassNotPositive);
  Params no_upper = p;
  no_upper.l(1) = 0;
  no_upper.r(1) = 0;
  CHECK(ffplan::general_coefficients(no_upper).code() == ErrorCode::DegenerateCoupling);
  Params integrable = p;
  integrable.r(0) = 0;
  integrable.l(2) = 0;
  CHECK(ffplan::general_coefficients(integrable).code() == ErrorCode::DegenerateCoupling);
  Params mirror = p;  // l2 = 0 but r0 > 0: g2 = 0, a valid two-link virtual manipulator
  mirror.l(2) = 0;
  CHECK(ffplan::general_coefficients(mirror).ok());
  CHECK(std::string(ffplan::to_string(ErrorCode::ChartBoundary)) == "ChartBoundary");
  CHECK(std::string(ffplan::to_string(ErrorCode::NoConvergence)) == "NoConvergence");
  CHECK(std::string(ffplan::to_string(ErrorCode::SingularJacobian)) == "SingularJacobian");
}

// ---------------------------------------------------------------------------------------------------------------
// Bounded work: inverse_condition is a closed form (no SVD sweeps). Reference: Eigen's JacobiSVD.

namespace {
double svd_ratio(const Mat3& J, double* s2_over_s1 = nullptr) {
  const Vec3 s = Eigen::JacobiSVD<Mat3>(J).singularValues();
  if (s2_over_s1) *s2_over_s1 = s(1) / s(0);
  return s(0) > 0 ? s(2) / s(0) : 0.0;
}
Mat3 random_orthogonal(std::mt19937_64& rng) {
  std::normal_distribution<double> n01;
  Mat3 A;
  for (int i = 0; i < 9; ++i) A(i) = n01(rng);
  return Eigen::HouseholderQR<Mat3>(A).householderQ();
}
}  // namespace

TEST_CASE("inverse_condition: closed form against Eigen's JacobiSVD", "[general][bounded]") {
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> u11(-1, 1), u01(0, 1);
  double worst_random = 0, worst_fold = 0;
  // Random matrices, entries in [-1, 1], and the same scaled by 1e150 and 1e-150 (scale-free).
  for (int it = 0; it < 20000; ++it) {
    Mat3 J;
    for (int i = 0; i < 9; ++i) J(i) = u11(rng);
    const double ref = svd_ratio(J), got = ffplan::detail::inverse_condition(J);
    worst_random = std::max(worst_random, std::abs(got - ref) / ref);
    REQUIRE(std::abs(got - ref) <= 1e-7 * ref + 1e-13);
    REQUIRE(std::abs(ffplan::detail::inverse_condition(Mat3(J * 1e150)) - got) <= 1e-12 * got + 1e-15);
    REQUIRE(std::abs(ffplan::detail::inverse_condition(Mat3(J * 1e-150)) - got) <= 1e-12 * got + 1e-15);
  }
  // Prescribed singular values U diag(1, s2, s3) V^T: near-singular (s3 down to 1e-16 and exactly 0), repeated and
  // nearly repeated values, both orders.
  for (int it = 0; it < 20000; ++it) {
    const Mat3 U = random_orthogonal(rng), V = random_orthogonal(rng);
    const double s2 = it % 4 == 0 ? 1.0 - std::pow(10.0, -16 * u01(rng)) : std::pow(10.0, -3 * u01(rng));
    double s3 = s2 * std::pow(10.0, -16 * u01(rng));
    if (it % 7 == 0) s3 = 0;
    if (it % 11 == 0) s3 = s2 * (1 - 1e-9 * u01(rng));  // the two smaller nearly equal
    const Mat3 J = U * Vec3(1.0, s2, s3).asDiagonal() * V.transpose();
    const double ref = svd_ratio(J), got = ffplan::detail::inverse_condition(J);
    // both are exact up to rounding of J itself: a few eps absolute (s2 >= 1e-3 here) and 1e-7 relative
    worst_fold = std::max(worst_fold, std::abs(got - ref));
    INFO("s = 1, " << s2 << ", " << s3 << ": svd " << ref << ", closed form " << got);
    REQUIRE(std::abs(got - ref) <= 1e-7 * ref + 5e-15 / s2);
  }
  // Two small singular values: never above s2 / s1 (a rank-1 matrix is not reported well conditioned).
  for (int it = 0; it < 5000; ++it) {
    const Mat3 U = random_orthogonal(rng), V = random_orthogonal(rng);
    const double s2 = std::pow(10.0, -3 - 13 * u01(rng)), s3 = it % 2 ? 0.0 : s2 * u01(rng);
    const Mat3 J = U * Vec3(1.0, s2, s3).asDiagonal() * V.transpose();
    double ref_s2 = 0;
    const double ref = svd_ratio(J, &ref_s2), got = ffplan::detail::inverse_condition(J);
    INFO("s = 1, " << s2 << ", " << s3 << ": svd " << ref << ", closed form " << got);
    REQUIRE(got <= 1.01 * ref_s2 + 1e-15);
    REQUIRE(std::abs(got - ref) <= std::min(1e-14 / s2, 1.01 * ref_s2) + 1e-7 * ref + 1e-15);
  }
  WARN("inverse_condition vs JacobiSVD: worst relative difference on random matrices " << worst_random
       << ", worst absolute difference with s2 >= 1e-3 " << worst_fold);
  // Exact cases: identity, diagonal, rank 1, zero, non-finite.
  CHECK(ffplan::detail::inverse_condition(Mat3(Mat3::Identity())) == Approx(1.0).epsilon(1e-15));
  CHECK(ffplan::detail::inverse_condition(Mat3(Vec3(4.0, 2.0, 1.0).asDiagonal())) == Approx(0.25).epsilon(1e-15));
  CHECK(ffplan::detail::inverse_condition(Mat3(Vec3(1, 2, 3) * Vec3(-1, 0.5, 2).transpose())) <= 1e-15);
  CHECK(ffplan::detail::inverse_condition(Mat3(Mat3::Zero())) == 0.0);
  Mat3 bad = Mat3::Identity();
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(ffplan::detail::inverse_condition(bad) == 0.0);
  bad(1, 2) = std::numeric_limits<double>::infinity();
  CHECK(ffplan::detail::inverse_condition(bad) == 0.0);
  // float: the same closed form, against double's SVD of the rounded matrix
  for (int it = 0; it < 2000; ++it) {
    Mat3 J;
    for (int i = 0; i < 9; ++i) J(i) = double(float(u11(rng)));
    const double ref = svd_ratio(J);
    const float got = ffplan::detail::inverse_condition(ffplan::Matrix3<float>(J.cast<float>()));
    REQUIRE(std::abs(double(got) - ref) <= 1e-3 * ref + 1e-6);
  }
}

TEST_CASE("bounded work: the inverse's options and the continuation's sub-steps are checked", "[general][bounded]") {
  const Params p = table1_r0(0.5);
  const Coeffs c = ffplan::general_coefficients(p).value;
  const Vec3 th(0.5, 0.1, 0.9), g(0.52, 0.12, 0.88);
  const Vec3 x = ffplan::general_forward(c, th);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  using Opt = ffplan::GeneralInverseOptions<double>;
  REQUIRE(ffplan::general_inverse(c, x(0), x(1), x(2), g).ok());
  const auto with = [&](void (*set)(Opt&)) {
    Opt o;
    set(o);
    return ffplan::general_inverse(c, x(0), x(1), x(2), g, o);
  };
  CHECK(with([](Opt& o) { o.max_iterations = 0; }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.max_iterations = 1001; }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.max_iterations = 1000; }).ok());
  CHECK(with([](Opt& o) { o.tolerance = std::numeric_limits<double>::quiet_NaN(); }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.tolerance = 0; }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.max_step = std::numeric_limits<double>::infinity(); }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.max_step = -1; }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.domain_slack = -1e-12; }).code() == ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.domain_slack = std::numeric_limits<double>::quiet_NaN(); }).code() ==
        ErrorCode::ToleranceInvalid);
  CHECK(with([](Opt& o) { o.domain_slack = 0; }).ok());
  CHECK(std::string(with([](Opt& o) { o.max_iterations = 5000; }).message()).find("[1, 1000]") != std::string::npos);
  // The default tolerance suits the Scalar: float reaches it (1e-13 would be out of float's reach).
  CHECK(Opt{}.tolerance == 1e-13);
  const auto cf = ffplan::general_coefficients(p.cast<float>()).value;
  const ffplan::Vector3<float> xf = ffplan::general_forward(cf, ffplan::Vector3<float>(th.cast<float>()));
  const auto rf = ffplan::general_inverse(cf, xf(0), xf(1), xf(2), ffplan::Vector3<float>(g.cast<float>()));
  REQUIRE(rf.ok());
  CHECK((rf.value.cast<double>() - th).cwiseAbs().maxCoeff() < 1e-4);
  // general_track_path: max_substeps in [1, 1024], max_jump finite and > 0
  std::vector<Vec3> uvw(3, x), out(3);
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 0).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 1025).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 1 << 30).code() == ErrorCode::OptionInvalid);
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 1024).ok());
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 1).ok());
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 16, nan).code() == ErrorCode::ToleranceInvalid);
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 16, inf).code() == ErrorCode::ToleranceInvalid);
  CHECK(ffplan::general_track_path(c, uvw.data(), 3, g, out.data(), Opt{}, 16, 0.0).code() == ErrorCode::ToleranceInvalid);
}

TEST_CASE("r0 -> 0: coefficients and forward map are continuous; r0 = 0 relates to the CM transform (Eq. 25)",
          "[general][limit]") {
  const Coeffs c0 = ffplan::general_coefficients(table1_r0(0.0)).value;
  CHECK(c0.g0 == 0.0);
  for (double r0 : {1e-2, 1e-4, 1e-6, 1e-8}) {
    const Coeffs c = ffplan::general_coefficients(table1_r0(r0)).value;
    // independent: g0 = sqrt(K01 K02 / K12) from inertia_constants, which scales like r0
    const auto k = ffplan::inertia_constants(table1_r0(r0));
    CHECK(c.g0 == Approx(std::sqrt(k.k01 * k.k02 / k.k12)).epsilon(1e-12));
    CHECK(c.g0 < 3.0 * r0);
    CHECK(std::abs(c.g1 - c0.g1) <= 1e-14);
    CHECK(std::abs(c.g2 - c0.g2) <= 1e-14);
    CHECK(std::abs(c.e0 - c0.e0) <= 10.0 * r0 * r0);
    CHECK(std::abs(c.e1 - c0.e1) <= 1e-14);
    CHECK(std::abs(c.e2 - c0.e2) <= 1e-14);
    std::mt19937 rng(3u);
    for (int i = 0; i < 20; ++i) {
      const Vec3 th = random_theta(rng);
      const Vec3 a = ffplan::general_forward(c, th), b = ffplan::general_forward(c0, th, a(2));
      CHECK((a - b).cwiseAbs().maxCoeff() < 100.0 * r0);
    }
  }
  // At r0 = 0 (CM mount): g1 g2 = alpha3 and v_CM = v + (alpha1 - g1^2 - g2^2),
  // u_CM = u - (alpha1 - g1^2 - g2^2) theta1 + g2^2 (theta2 - theta1) + alpha3 sin(theta2 - theta1).
  const auto a = ffplan::cm_coefficients(table1_r0(0.0)).value;
  CHECK(c0.g1 * c0.g2 == Approx(a.alpha3).epsilon(1e-14));
  const double kap = a.alpha1 - c0.g1 * c0.g1 - c0.g2 * c0.g2;
  std::mt19937 rng(4u);
  for (int i = 0; i < 50; ++i) {
    const Vec3 th = random_theta(rng);
    const Vec3 cm = ffplan::cm_forward(a, th);
    const Vec3 gm = ffplan::general_forward(c0, th);
    CHECK(cm(1) == Approx(gm(1) + kap).margin(1e-12));
    CHECK(cm(0) == Approx(gm(0) - kap * th(1) + c0.g2 * c0.g2 * (th(2) - th(1)) + a.alpha3 * std::sin(th(2) - th(1)))
                       .margin(1e-12));
    const double wexp = th(1) + std::atan2(c0.g2 * std::sin(th(2) - th(1)), c0.g1 + c0.g2 * std::cos(th(2) - th(1)));
    CHECK(std::remainder(gm(2) - wexp, 2 * kPi) == Approx(0.0).margin(1e-12));
  }
}
