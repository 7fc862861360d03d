// ffplan::verify: forward simulation of a plan's feed-forward torques (Eq. 1) on the free-floating
// system, starting at rest at theta_in, with two independent models integrated by CVODE:
//  - the reduced dynamics: H(q) q_ddot + C(q, q_dot) q_dot = tau (Eq. 1, App. A) with theta_0 from Eq. 3;
//  - the full three-body equations of motion in (x_0, y_0, theta_0, theta_1, theta_2), written from
//    the bodies' positions alone (no Appendix A): M(X) X_ddot + sum_i m_i J_i^T Jdot_i X_dot = Q(tau).
// The "true" parameters may differ from the planning ones (sensitivity studies).
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

#include "ffplan/verify.hpp"

namespace ffplan {

/// Tolerances, output grid, work budget and start state of a forward simulation.
struct SimOptions {
  double rtol = 1e-10;  ///< CVODE relative tolerance
  double atol = 1e-12;  ///< CVODE absolute tolerance, rad
  int n_out = 501;          ///< output samples, uniform on [0, T], in [2, kMaxOutputTimes]
  long max_steps = 500000;  ///< CVODE steps of each model's whole integration
  bool full_model = true;   ///< also integrate the full three-body model
  bool has_theta_start = false;         ///< start from theta_start (at rest) instead of the plan's theta_in
  Vector3<double> theta_start = Vector3<double>::Zero();  ///< initial state errors: absolute angles, rad
  CancelHook cancel{};      ///< optional: polled during the integration
};

/// Time series and error summary of a forward simulation.
struct Simulation {
  std::vector<double> t;                    ///< output times, s
  std::vector<Vector3<double>> theta;       ///< reduced model: (theta_0, theta_1, theta_2)
  std::vector<Vector3<double>> theta_full;  ///< full three-body model (empty if not run)
  std::vector<Vector3<double>> theta_plan;  ///< the plan at the same times
  std::vector<Vector2<double>> tau;         ///< the applied feed-forward torques
  std::vector<Vector2<double>> cm_full;     ///< system CM of the full model (stays at the origin)
  double max_tracking_error = 0;     ///< max over t of |q_sim - q_plan|_inf (reduced model), rad
  double final_attitude_error = 0;   ///< |theta_0(T) - theta_0_fin| (reduced model), rad
  double max_tracking_error_full = 0;    ///< the same for the full model, rad
  double final_attitude_error_full = 0;  ///< rad
  double max_model_difference = 0;   ///< max |theta_reduced - theta_full|_inf, rad
  double max_cm_drift = 0;           ///< max |system CM| of the full model, m
  bool has_full = false;             ///< the full model was run (its fields are meaningful)
  double final_joint_error = 0;      ///< max_j |q_j(T) - q_j,fin| (reduced model), rad
  long steps = 0 /**< CVODE steps of the reduced model */, steps_full = 0;  ///< CVODE steps of the full model
};

namespace detail {

inline Vector2<double> e_of(double a) { return Vector2<double>(std::cos(a), std::sin(a)); }
inline Vector2<double> eperp_of(double a) { return Vector2<double>(-std::sin(a), std::cos(a)); }

/// Positions of the three CMs from X = (x_0, y_0, theta_0, theta_1, theta_2) (paper Fig. 1).
inline void body_positions(const SystemParams<double>& p, const Eigen::Matrix<double, 5, 1>& X, Vector2<double> (&pos)[3]) {
  const BodyPoints<double> b = body_points(p, Vector3<double>(X(2), X(3), X(4)), Vector2<double>(X(0), X(1)));
  pos[0] = b.c0;
  pos[1] = b.c1;
  pos[2] = b.c2;
}

/// Full-model accelerations: M(X) X_ddot = Q - sum_i m_i J_i^T (Jdot_i X_dot).
inline bool full_accelerations(const SystemParams<double>& p, const Eigen::Matrix<double, 5, 1>& X,
                               const Eigen::Matrix<double, 5, 1>& Xd, const Vector2<double>& tau,
                               Eigen::Matrix<double, 5, 1>& Xdd) {
  using J = Eigen::Matrix<double, 2, 5>;
  J Jb[3];
  Vector2<double> bias[3];  // Jdot_i X_dot: centripetal terms
  const double a0 = X(2), a1 = X(3), a2 = X(4);
  const double w0 = Xd(2), w1 = Xd(3), w2 = Xd(4);
  for (int i = 0; i < 3; ++i) {
    Jb[i].setZero();
    Jb[i].block<2, 2>(0, 0).setIdentity();
    bias[i].setZero();
  }
  const double c1 = p.l(1), c2 = p.l(1) + p.r(1), c3 = p.l(2), r0 = p.r(0);
  Jb[1].col(2) = r0 * eperp_of(a0);
  Jb[1].col(3) = c1 * eperp_of(a1);
  bias[1] = -r0 * e_of(a0) * w0 * w0 - c1 * e_of(a1) * w1 * w1;
  Jb[2].col(2) = r0 * eperp_of(a0);
  Jb[2].col(3) = c2 * eperp_of(a1);
  Jb[2].col(4) = c3 * eperp_of(a2);
  bias[2] = -r0 * e_of(a0) * w0 * w0 - c2 * e_of(a1) * w1 * w1 - c3 * e_of(a2) * w2 * w2;
  Eigen::Matrix<double, 5, 5> M = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 1> rhs;
  // Generalised forces of the joint torques: virtual work tau_1 (d theta_1 - d theta_0) + tau_2 (d theta_2 - d theta_1).
  rhs << 0, 0, -tau(0), tau(0) - tau(1), tau(1);
  for (int i = 0; i < 3; ++i) {
    M += p.m(i) * Jb[i].transpose() * Jb[i];
    rhs -= p.m(i) * Jb[i].transpose() * bias[i];
  }
  M(2, 2) += p.I(0);
  M(3, 3) += p.I(1);
  M(4, 4) += p.I(2);
  Xdd = M.ldlt().solve(rhs);
  return Xdd.allFinite();
}

}  // namespace detail

/// Applies the plan's feed-forward torques (computed with the plan's parameters) to a system with
/// `true_params`, from rest at theta_in, and integrates both models over [0, T] with CVODE.
/// PlanT: `Plan<S>` (CM mount) or `GeneralPlan<S>` (any mount point; include general_planner.hpp).
template <class PlanT>
Result<Simulation> simulate(const PlanT& pl, const SystemParams<double>& true_params,
                            const SimOptions& opt = SimOptions{}) {
  using Scalar = typename std::decay<decltype(pl.T)>::type;
  const Status sp = true_params.validate();
  if (!sp) return {{}, sp};
  const double T = double(pl.T);
  VerifyOptions vo;
  vo.rtol = opt.rtol;
  vo.atol = opt.atol;
  vo.n_check = opt.n_out;
  vo.max_steps = opt.max_steps;
  vo.cancel = opt.cancel;
  const Status so = detail::check_verify_options(vo);
  if (!so) return forward_error<Simulation>(so);
  const auto probe = evaluate(pl, pl.T);
  if (!probe) return forward_error<Simulation>(probe.status);
  if (opt.has_theta_start && (!opt.theta_start.allFinite() || !detail::angles_in_range(opt.theta_start)))
    return make_error<Simulation>(ErrorCode::AngleOutOfRange, "theta_start must be finite and within +-1e4 rad");
  const InertiaConstants<double> k = inertia_constants(true_params);
  auto torque = [&](double t) {
    const auto st = evaluate(pl, static_cast<Scalar>(t)).value;
    return Vector2<double>(double(st.tau(0)), double(st.tau(1)));
  };
  auto plan_theta = [&](double t) { return evaluate(pl, static_cast<Scalar>(t)).value.theta.template cast<double>().eval(); };
  Simulation sim;
  const Vector3<double> th_in = opt.has_theta_start ? opt.theta_start : pl.theta_in.template cast<double>().eval();
  const Vector3<double> th_fin = pl.theta_fin.template cast<double>();

  // Reduced model, y = (theta_0, q_1, q_2, q1_dot, q2_dot).
  using V5 = Eigen::Matrix<double, 5, 1>;
  auto rhs_red = [&](double t, const V5& y, V5& dy) {
    const Vector2<double> q(y(1), y(2)), qd(y(3), y(4));
    const ReducedInertia<double> ri = reduced_inertia_with_derivatives(k, q);
    const Vector2<double> qdd = ri.H.ldlt().solve(torque(t) - coriolis(ri, qd) * qd);  // Eq. 1
    const DTerms<double> dt = d_terms(k, q);
    dy << -((dt.Dj(1) + dt.Dj(2)) * qd(0) + dt.Dj(2) * qd(1)) / dt.D,  // Eq. 3
        qd(0), qd(1), qdd(0), qdd(1);
    return true;
  };
  V5 y0;
  y0 << th_in(0), th_in(1) - th_in(0), th_in(2) - th_in(1), 0, 0;
  auto obs_red = [&](int, double t, const V5& y) {
    const Vector3<double> th(y(0), y(0) + y(1), y(0) + y(1) + y(2));
    const Vector3<double> tp = plan_theta(t);
    sim.t.push_back(t);
    sim.theta.push_back(th);
    sim.theta_plan.push_back(tp);
    sim.tau.push_back(torque(t));
    const Vector2<double> qe(y(1) - (tp(1) - tp(0)), y(2) - (tp(2) - tp(1)));
    sim.max_tracking_error = std::max(sim.max_tracking_error, qe.cwiseAbs().maxCoeff());
  };
  const auto r1 = integrate_system<5>(rhs_red, y0, T, vo, obs_red);
  if (!r1) return {{}, r1.status};
  sim.steps = r1.value.steps;
  sim.final_attitude_error = std::fabs(sim.theta.back()(0) - th_fin(0));
  sim.final_joint_error = (relative_angles(sim.theta.back()) - relative_angles(th_fin)).cwiseAbs().maxCoeff();

  if (opt.full_model) {
    // Full model, y = (X, X_dot), X = (x_0, y_0, theta_0, theta_1, theta_2); start at rest with the CM at 0.
    using V10 = Eigen::Matrix<double, 10, 1>;
    const SystemParams<double>& p = true_params;
    auto rhs_full = [&](double t, const V10& y, V10& dy) {
      const V5 X = y.head<5>(), Xd = y.tail<5>();
      V5 Xdd;
      if (!detail::full_accelerations(p, X, Xd, torque(t), Xdd)) return false;
      dy << Xd, Xdd;
      return true;
    };
    V5 X0;
    X0 << 0, 0, th_in(0), th_in(1), th_in(2);
    Vector2<double> pos[3];
    detail::body_positions(p, X0, pos);
    const Vector2<double> cm = (p.m(0) * pos[0] + p.m(1) * pos[1] + p.m(2) * pos[2]) / p.total_mass();
    X0(0) -= cm(0);
    X0(1) -= cm(1);
    V10 z0;
    z0 << X0, V5::Zero();
    int idx = 0;
    auto obs_full = [&](int, double t, const V10& y) {
      const Vector3<double> th(y(2), y(3), y(4));
      sim.theta_full.push_back(th);
      Vector2<double> ps[3];
      detail::body_positions(p, y.head<5>(), ps);
      const Vector2<double> c = (p.m(0) * ps[0] + p.m(1) * ps[1] + p.m(2) * ps[2]) / p.total_mass();
      sim.cm_full.push_back(c);
      sim.max_cm_drift = std::max(sim.max_cm_drift, c.norm());
      const Vector3<double> tp = plan_theta(t);
      const Vector2<double> qe(th(1) - th(0) - (tp(1) - tp(0)), th(2) - th(1) - (tp(2) - tp(1)));
      sim.max_tracking_error_full = std::max(sim.max_tracking_error_full, qe.cwiseAbs().maxCoeff());
      if (idx < static_cast<int>(sim.theta.size()))
        sim.max_model_difference = std::max(sim.max_model_difference, (th - sim.theta[idx]).cwiseAbs().maxCoeff());
      ++idx;
    };
    const auto r2 = integrate_system<10>(rhs_full, z0, T, vo, obs_full);
    if (!r2) return {{}, r2.status};
    sim.steps_full = r2.value.steps;
    sim.has_full = true;
    sim.final_attitude_error_full = std::fabs(sim.theta_full.back()(0) - th_fin(0));
  }
  return make_result(sim);
}

}  // namespace ffplan
