// Appendix A, Eqs. 1-6 and the Coriolis terms against first-principles mechanics.
#include <catch2/catch.hpp>

#include <ffplan/ffplan.hpp>

#include "support.hpp"

using namespace fftest;

namespace {

// Parameter sets: the paper's Table 1 (r0 = 0), Table 1 with r0 = 0.5 m, and random sets with
// r0 = 0 and r0 != 0.
std::vector<Params> parameter_sets() {
  std::vector<Params> sets;
  Params p = Params::paper_example();
  sets.push_back(p);
  p.r(0) = 0.5;
  sets.push_back(p);
  RandomParams rp(12345);
  for (int i = 0; i < 4; ++i) sets.push_back(rp.draw(0.0));
  for (int i = 0; i < 6; ++i) sets.push_back(rp.draw(rp.uni(0.05, 2.0)));
  return sets;
}

}  // namespace

TEST_CASE("Appendix A: d_terms equal the first-principles kinetic-energy matrix", "[dynamics][appendixA]") {
  RandomParams rng(7);
  double worst = 0;
  for (const Params& p : parameter_sets()) {
    for (int n = 0; n < 20; ++n) {
      const Vec3 th = rng.angles(3.0);
      const Mat3 K = ke_matrix_fd(p, th);  // velocities from central-difference Jacobians
      const auto dt = ffplan::d_terms_absolute(p, th);
      const double e = rel_err(dt.d, K);
      worst = std::max(worst, e);
      INFO("r0 = " << p.r(0) << ", theta = " << th.transpose());
      REQUIRE(e < 1e-8);
      // Same through the relative-angle entry point.
      REQUIRE(rel_err(ffplan::d_terms(p, ffplan::relative_angles(th)).d, K) < 1e-8);
      // D_j are the column sums, D their total.
      REQUIRE(rel_err(dt.Dj, Vec3(K.colwise().sum().transpose())) < 1e-8);
      REQUIRE(std::abs(dt.D - K.sum()) < 1e-8 * (1 + std::abs(K.sum())));
    }
  }
  WARN("worst relative error of d_terms vs first-principles KE matrix: " << worst);
}

TEST_CASE("Appendix A: the KE matrix reproduces the body-by-body kinetic energy", "[dynamics][appendixA]") {
  // Guards the reference itself: 1/2 thd^T K thd equals sum 1/2 m |v|^2 + 1/2 I w^2 with v from
  // an independent finite difference of the positions along the motion.
  RandomParams rng(8);
  for (const Params& p : parameter_sets()) {
    const Vec3 th = rng.angles(), thd = rng.angles(2.0);
    const double h = 1e-4;
    auto pos = [&](double t) {
      const Vec3 a = th + t * thd;
      return cm_positions<double>(p, a(0), a(1), a(2));
    };
    double T = 0;
    for (int i = 0; i < 3; ++i) {
      const double vx = d5([&](double t) { return pos(t).x[i]; }, h);
      const double vy = d5([&](double t) { return pos(t).y[i]; }, h);
      T += 0.5 * p.m(i) * (vx * vx + vy * vy) + 0.5 * p.I(i) * thd(i) * thd(i);
    }
    const auto dt = ffplan::d_terms_absolute(p, th);
    REQUIRE(std::abs(0.5 * thd.dot(dt.d * thd) - T) < 1e-9 * (1 + T));
    REQUIRE(std::abs(kinetic_energy(p, th, thd) - T) < 1e-9 * (1 + T));
  }
}

TEST_CASE("Eq. A2: reduced_inertia equals the Schur complement of the first-principles KE matrix",
          "[dynamics][appendixA]") {
  RandomParams rng(9);
  for (const Params& p : parameter_sets()) {
    for (int n = 0; n < 20; ++n) {
      const Vec2 q = rng.vec2(3.0);
      const double th0 = rng.uni(-3, 3);  // H must not depend on the spacecraft attitude
      const Mat2 Href = schur_reduced(ke_matrix_fd(p, absolute(th0, q)));
      const Mat2 H = ffplan::reduced_inertia(p, q);
      INFO("r0 = " << p.r(0) << ", q = " << q.transpose());
      REQUIRE(rel_err(H, Href) < 1e-8);
      // Positive definite (Eq. 1 statement).
      REQUIRE(H(0, 0) > 0);
      REQUIRE(H.determinant() > 0);
      // The reduced KE equals the full KE when theta0_dot obeys Eq. 3.
      const Vec2 qd = rng.vec2(1.0);
      const double th0d = ffplan::spacecraft_rate(p, q, qd);
      const Vec3 thd(th0d, th0d + qd(0), th0d + qd(0) + qd(1));
      const double T = kinetic_energy(p, absolute(th0, q), thd);
      REQUIRE(std::abs(0.5 * qd.dot(H * qd) - T) < 1e-10 * (1 + T));
    }
  }
}

TEST_CASE("Eqs. 2-6: angular momentum, Pfaffian and spacecraft rate from first principles", "[dynamics][momentum]") {
  RandomParams rng(10);
  for (const Params& p : parameter_sets()) {
    for (int n = 0; n < 20; ++n) {
      const Vec3 th = rng.angles(), thd = rng.angles(2.0);
      const double Lfd = angular_momentum_fp(p, th, thd, /*use_ad=*/false);
      const double Lad = angular_momentum_fp(p, th, thd, /*use_ad=*/true);
      REQUIRE(std::abs(Lfd - Lad) < 1e-8 * (1 + std::abs(Lad)));
      INFO("r0 = " << p.r(0) << ", theta = " << th.transpose());
      // Eq. 4
      REQUIRE(std::abs(ffplan::angular_momentum(p, th, thd) - Lad) < 1e-11 * (1 + std::abs(Lad)));
      // Eq. 6: P, Q, R are the momentum coefficients dL/dtheta_dot_j.
      Vec3 coef;
      for (int j = 0; j < 3; ++j) coef(j) = angular_momentum_fp(p, th, Vec3::Unit(j));
      REQUIRE(rel_err(ffplan::pfaffian(p, th), coef) < 1e-12);
      REQUIRE(rel_err(ffplan::pfaffian(ffplan::inertia_constants(p), th), coef) < 1e-12);
      REQUIRE(rel_err(ffplan::d_terms_absolute(p, th).Dj, coef) < 1e-12);
      // Eq. 3: with this theta0_dot the first-principles momentum vanishes.
      const Vec2 q(th(1) - th(0), th(2) - th(1)), qd = rng.vec2(1.0);
      const double th0d = ffplan::spacecraft_rate(p, q, qd);
      const Vec3 thd3(th0d, th0d + qd(0), th0d + qd(0) + qd(1));
      REQUIRE(std::abs(angular_momentum_fp(p, th, thd3)) < 1e-12 * (1 + coef.cwiseAbs().sum()));
      // Eq. 4 solved for theta0_dot.
      const double th0d_abs =
          ffplan::spacecraft_rate_absolute(ffplan::inertia_constants(p), th, thd(1), thd(2));
      REQUIRE(std::abs(angular_momentum_fp(p, th, Vec3(th0d_abs, thd(1), thd(2)))) <
              1e-12 * (1 + coef.cwiseAbs().sum()));
    }
  }
}

namespace {
using AD2 = Eigen::AutoDiffScalar<Vec2>;

// dH/dq_k of ffplan::reduced_inertia by forward-mode AutoDiff (H itself is checked above).
std::array<Mat2, 2> dH_autodiff(const Params& p, const Vec2& q) {
  const ffplan::SystemParams<AD2> pa = p.cast<AD2>();
  const ffplan::Vector2<AD2> qa(AD2(q(0), 2, 0), AD2(q(1), 2, 1));
  const ffplan::Matrix2<AD2> H = ffplan::reduced_inertia(pa, qa);
  std::array<Mat2, 2> dH;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) dH[k](i, j) = H(i, j).derivatives()(k);
  return dH;
}

// Christoffel symbols of the first kind: C_ij = sum_k c_ijk q_dot_k,
// c_ijk = 1/2 (dH_ij/dq_k + dH_ik/dq_j - dH_jk/dq_i).
Mat2 christoffel_C(const std::array<Mat2, 2>& dH, const Vec2& qd) {
  Mat2 C = Mat2::Zero();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) C(i, j) += 0.5 * (dH[k](i, j) + dH[j](i, k) - dH[i](j, k)) * qd(k);
  return C;
}
}  // namespace

TEST_CASE("coriolis: Christoffel symbols of AutoDiff dH, and dH against the first-principles H", "[dynamics][coriolis]") {
  RandomParams rng(11);
  for (const Params& p : parameter_sets()) {
    for (int n = 0; n < 10; ++n) {
      const Vec2 q = rng.vec2(3.0), qd = rng.vec2(2.0);
      const auto dH = dH_autodiff(p, q);
      // The analytic partials of reduced_inertia_with_derivatives.
      const auto ri = ffplan::reduced_inertia_with_derivatives(ffplan::inertia_constants(p), q);
      INFO("r0 = " << p.r(0) << ", q = " << q.transpose());
      for (int k = 0; k < 2; ++k) {
        REQUIRE(rel_err(ri.dH[k], dH[k]) < 1e-12);
        // dH/dq_k of the independent H (five-point central differences).
        const Mat2 dHfp = d5(
            [&](double s) -> Mat2 {
              Vec2 qs = q;
              qs(k) += s;
              return H_fp(p, qs);
            },
            1e-3);
        REQUIRE(rel_err(dH[k], dHfp) < 1e-9);
      }
      const Mat2 Cref = christoffel_C(dH, qd);
      REQUIRE(rel_err(ffplan::coriolis(p, q, qd), Cref) < 1e-12);
      REQUIRE(rel_err(ffplan::coriolis(ri, qd), Cref) < 1e-12);
    }
  }
}

TEST_CASE("coriolis: H_dot - 2 C is skew-symmetric", "[dynamics][coriolis]") {
  RandomParams rng(12);
  int nontrivial = 0;
  for (const Params& p : parameter_sets()) {
    for (int n = 0; n < 10; ++n) {
      const Vec2 q = rng.vec2(3.0), qd = rng.vec2(2.0);
      // H_dot along q_dot by central differences of reduced_inertia.
      const Mat2 Hdot = d5([&](double t) -> Mat2 { return ffplan::reduced_inertia<double>(p, q + t * qd); }, 1e-3);
      const Mat2 N = Hdot - 2.0 * ffplan::coriolis(p, q, qd);
      const double scale = 1 + Hdot.cwiseAbs().maxCoeff();
      INFO("r0 = " << p.r(0) << ", q = " << q.transpose() << ", N = " << N);
      REQUIRE((N + N.transpose()).cwiseAbs().maxCoeff() < 1e-9 * scale);
      if (std::abs(N(0, 1)) > 1e-3 * scale) ++nontrivial;  // N itself is not zero in general
    }
  }
  REQUIRE(nontrivial > 10);
}

TEST_CASE("Eq. 1: joint_torques equal the Euler-Lagrange torques of the first-principles reduced KE",
          "[dynamics][torques]") {
  RandomParams rng(13);
  for (const Params& p : parameter_sets()) {
    for (int n = 0; n < 10; ++n) {
      const Vec2 q = rng.vec2(3.0), qd = rng.vec2(2.0), qdd = rng.vec2(3.0);
      const Vec2 tau_ref = torques_lagrange(p, q, qd, qdd);
      const Vec2 tau = ffplan::joint_torques(p, q, qd, qdd);
      INFO("r0 = " << p.r(0) << ", q = " << q.transpose() << ", tau = " << tau.transpose()
                   << ", ref = " << tau_ref.transpose());
      REQUIRE(rel_err(tau, tau_ref) < 1e-8);
      // The velocity part alone (q_ddot = 0) is the nonlinear term C q_dot.
      const Vec2 c_ref = torques_lagrange(p, q, qd, Vec2::Zero());
      REQUIRE(rel_err(ffplan::coriolis(p, q, qd) * qd, c_ref) < 1e-8);
      REQUIRE(c_ref.cwiseAbs().maxCoeff() > 1e-6);  // the test exercises a nonzero Coriolis term
    }
  }
}
