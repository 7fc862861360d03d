// ffplan's joint_torques() (Eq. 1, closed form) against Pinocchio's RNEA in C++, on the paper's robot built in
// Pinocchio from its description (the model of tests/python/pinocchio_model.py: PX, PY, RZ base, then two RZ
// joints) at 200 states along the paper's plan. Pinocchio needs the base motion that keeps the linear and
// angular momentum zero (from its centroidal map, as free_floating_motion() there); it is timed both with that
// set-up and with the full (q, v, a) given. The torques must agree to 1e-12 N m: this program exits with 1 if
// not. Built by `make bench` against the headers of the `pin` wheel (header-only use), skipped without it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <ffplan/ffplan.hpp>

using Clock = std::chrono::steady_clock;
static volatile double g_sink = 0;

template <class F>
double median_time(F f, int reps = 15) {
  int inner = 1;
  for (;;) {
    const auto t0 = Clock::now();
    for (int i = 0; i < inner; ++i) f();
    if (std::chrono::duration<double>(Clock::now() - t0).count() > 2e-3 || inner > (1 << 24)) break;
    inner *= 2;
  }
  std::vector<double> v;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < inner; ++i) f();
    v.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / inner);
  }
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

namespace {
pinocchio::Inertia body(double mass, double cm_x, double izz) {
  return pinocchio::Inertia(mass, Eigen::Vector3d(cm_x, 0, 0), Eigen::Matrix3d::Identity() * izz);
}

pinocchio::Model build_model(const ffplan::SystemParams<double>& p) {
  using namespace pinocchio;
  Model model;
  model.gravity.setZero();
  const auto jx = model.addJoint(0, JointModelPX(), SE3::Identity(), "base_x");
  const auto jy = model.addJoint(jx, JointModelPY(), SE3::Identity(), "base_y");
  const auto j0 = model.addJoint(jy, JointModelRZ(), SE3::Identity(), "base_theta0");
  model.appendBodyToJoint(j0, body(p.m(0), 0, p.I(0)), SE3::Identity());
  const auto j1 = model.addJoint(j0, JointModelRZ(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(p.r(0), 0, 0)), "joint1");
  model.appendBodyToJoint(j1, body(p.m(1), p.l(1), p.I(1)), SE3::Identity());
  const auto j2 = model.addJoint(j1, JointModelRZ(),
                                 SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(p.l(1) + p.r(1), 0, 0)), "joint2");
  model.appendBodyToJoint(j2, body(p.m(2), p.l(2), p.I(2)), SE3::Identity());
  return model;
}

struct Full {
  Eigen::VectorXd q, v, a;
};

// free_floating_motion(): the CM at the origin, and base rates / accelerations that keep the centroidal
// linear (x, y) and angular (z) momentum zero.
Full free_floating(const pinocchio::Model& model, pinocchio::Data& data, double th0, const Eigen::Vector2d& qj,
                   const Eigen::Vector2d& qjd, const Eigen::Vector2d& qjdd) {
  Full f;
  f.q.setZero(5);
  f.q << 0, 0, th0, qj(0), qj(1);
  const Eigen::Vector3d c = pinocchio::centerOfMass(model, data, f.q);
  f.q(0) = -c(0);
  f.q(1) = -c(1);
  const int rows[3] = {0, 1, 5};
  auto pick = [&](const Eigen::Matrix<double, 6, Eigen::Dynamic>& Ag, Eigen::Matrix3d& Ab, Eigen::Matrix<double, 3, 2>& Aj) {
    for (int i = 0; i < 3; ++i) {
      Ab.row(i) = Ag.row(rows[i]).head<3>();
      Aj.row(i) = Ag.row(rows[i]).tail<2>();
    }
  };
  Eigen::Matrix3d Ab;
  Eigen::Matrix<double, 3, 2> Aj;
  pick(pinocchio::computeCentroidalMap(model, data, f.q), Ab, Aj);
  f.v.setZero(5);
  f.v.tail<2>() = qjd;
  f.v.head<3>() = Ab.partialPivLu().solve(-(Aj * qjd));
  const Eigen::Matrix<double, 6, Eigen::Dynamic> dAg = pinocchio::computeCentroidalMapTimeVariation(model, data, f.q, f.v);
  pick(data.Ag, Ab, Aj);
  Eigen::Vector3d dAv;
  for (int i = 0; i < 3; ++i) dAv(i) = dAg.row(rows[i]).dot(f.v);
  f.a.setZero(5);
  f.a.tail<2>() = qjdd;
  f.a.head<3>() = Ab.partialPivLu().solve(-(Aj * qjdd + dAv));
  return f;
}
}  // namespace

int main() {
  const double d = ffplan::pi<double>() / 180;
  const auto p = ffplan::SystemParams<double>::paper_example();
  const auto pl = ffplan::plan(p, Eigen::Vector3d(10 * d, 40 * d, 45 * d), Eigen::Vector3d(-45 * d, 60 * d, 70 * d), 10.0, 1.0).value;
  const int n = 200;
  std::vector<ffplan::PlanState<double>> st;
  for (int k = 0; k < n; ++k) st.push_back(ffplan::evaluate(pl, 10.0 * (k + 0.5) / n).value);
  const pinocchio::Model model = build_model(p);
  pinocchio::Data data(model);
  std::vector<Full> full;
  double agree = 0;
  for (const auto& s : st) {
    full.push_back(free_floating(model, data, s.theta(0), s.q, s.q_dot, s.q_ddot));
    const Eigen::VectorXd tau = pinocchio::rnea(model, data, full.back().q, full.back().v, full.back().a);
    const Eigen::Vector2d ours = ffplan::joint_torques(p, s.q, s.q_dot, s.q_ddot);
    agree = std::max(agree, (tau.tail<2>() - ours).cwiseAbs().maxCoeff());
  }
  const double t_ff = median_time([&] {
    double acc = 0;
    for (const auto& s : st) acc += ffplan::joint_torques(p, s.q, s.q_dot, s.q_ddot)(0);
    g_sink = g_sink + acc;
  });
  const double t_rnea = median_time([&] {
    double acc = 0;
    for (const auto& f : full) acc += pinocchio::rnea(model, data, f.q, f.v, f.a)(3);
    g_sink = g_sink + acc;
  });
  const double t_all = median_time([&] {
    double acc = 0;
    for (const auto& s : st) {
      const Full f = free_floating(model, data, s.theta(0), s.q, s.q_dot, s.q_ddot);
      acc += pinocchio::rnea(model, data, f.q, f.v, f.a)(3);
    }
    g_sink = g_sink + acc;
  });
  std::printf("ffplan vs Pinocchio %d.%d.%d in C++ (%d states of the paper's plan; median of 15 batches)\n",
              PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION, n);
  std::printf("%-44s %8.2f us | %-38s %8.2f us | ratio %8.1fx (agree to %.1e N m)\n", "joint_torques() x200 (Eq. 1)", t_ff * 1e6,
              "Pinocchio rnea() x200, (q, v, a) given", t_rnea * 1e6, t_rnea / t_ff, agree);
  std::printf("%-44s %8.2f us | %-38s %8.2f us | ratio %8.1fx\n", "joint_torques() x200 (Eq. 1)", t_ff * 1e6,
              "base motion (centroidal map) + rnea() x200", t_all * 1e6, t_all / t_ff);
  if (!(agree <= 1e-12)) {
    std::printf("FAILED: the torques differ by %.3e N m (> 1e-12)\n", agree);
    return 1;
  }
  return 0;
}
