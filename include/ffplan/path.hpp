// ffplan: a point of a geometric joint path and the state of a plan at one time.
// Paths are parametrised by s in [0, 1]; a timing law (timing.hpp) supplies s(t), and the chain rule
// turns path derivatives into rates and accelerations:
//   theta_dot = theta_s s_t,   theta_ddot = theta_ss s_t^2 + theta_s s_tt,
// after which the joint torques follow from Eq. 1.
#pragma once

#include "ffplan/dynamics.hpp"
#include "ffplan/timing.hpp"

namespace ffplan {

/// A point of a path: absolute angles and their first two derivatives with respect to s, and the
/// transform variables (u, v, w) and h there (NaN-free; 0 where a path kind has no transform).
template <class Scalar>
struct PathPoint {
  Scalar s = 0;  ///< path parameter, in [0, 1]
  Vector3<Scalar> theta = Vector3<Scalar>::Zero();     ///< (theta_0, theta_1, theta_2), rad
  Vector3<Scalar> theta_s = Vector3<Scalar>::Zero();   ///< d theta / ds, rad
  Vector3<Scalar> theta_ss = Vector3<Scalar>::Zero();  ///< d2 theta / ds2, rad
  Scalar u = 0 /**< transform variable u */, v = 0 /**< transform variable v = |Z|^2 */,
      w = 0 /**< transform variable w = arg Z, rad */, h = 0;  ///< h = (v - v_mid) / v_half (|h| < 1 in the annulus)
};

/// The state of a plan at one time: absolute and relative angles with two derivatives,
/// the transform variables, h and the joint torques of Eq. 1.
template <class Scalar>
struct PlanState {
  Scalar t = 0;  ///< time since the start of the plan, s
  Vector3<Scalar> theta = Vector3<Scalar>::Zero();       ///< absolute (theta_0, theta_1, theta_2), rad
  Vector3<Scalar> theta_dot = Vector3<Scalar>::Zero();   ///< rad/s
  Vector3<Scalar> theta_ddot = Vector3<Scalar>::Zero();  ///< rad/s^2
  Vector2<Scalar> q = Vector2<Scalar>::Zero();           ///< relative (q_1, q_2), rad
  Vector2<Scalar> q_dot = Vector2<Scalar>::Zero();       ///< rad/s
  Vector2<Scalar> q_ddot = Vector2<Scalar>::Zero();      ///< rad/s^2
  Vector2<Scalar> tau = Vector2<Scalar>::Zero();         ///< joint torques, N m (Eq. 1)
  Scalar u = 0 /**< transform variable u */, v = 0 /**< transform variable v = |Z|^2 */,
      w = 0 /**< transform variable w = arg Z, rad */, h = 0;  ///< h = (v - v_mid) / v_half (|h| < 1 in the annulus)
};

/// The state at time t of a path point p under timing point tp (chain rule; torques by Eq. 1).
template <class Scalar>
PlanState<Scalar> state_from(const InertiaConstants<Scalar>& k, const PathPoint<Scalar>& p,
                             const TimingPoint<Scalar>& tp, Scalar t) {
  PlanState<Scalar> st;
  st.t = t;
  st.theta = p.theta;
  st.theta_dot = p.theta_s * tp.s_t;
  st.theta_ddot = p.theta_ss * (tp.s_t * tp.s_t) + p.theta_s * tp.s_tt;
  st.q = relative_angles(st.theta);
  st.q_dot = relative_angles(st.theta_dot);
  st.q_ddot = relative_angles(st.theta_ddot);
  st.u = p.u;
  st.v = p.v;
  st.w = p.w;
  st.h = p.h;
  st.tau = joint_torques(k, st.q, st.q_dot, st.q_ddot);  // Eq. 1
  return st;
}

}  // namespace ffplan
