// ffplan._core: bindings of dynamics.
#include "convert.hpp"

namespace ffplan_py {

void bind_dynamics(py::module_& m) {
  m.def(
      "pfaffian",
      [](const Params& p, ArrayLike theta_obj) {
        const Rows th = as_rows(theta_obj, "theta", 3);
        const Batch b = common_batch({{"theta", bs(th)}});
        auto out = make_out(b, {3});
        const auto k = ffplan::inertia_constants(p);
        double* o = out.mutable_data();
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 pqr = ffplan::pfaffian(k, vec<3>(th, i));  // Eq. 6
          for (int j = 0; j < 3; ++j) o[3 * i + j] = pqr(j);
        }
        return out;
      },
      "params"_a, "theta"_a,
      "[P, Q, R] of the Pfaffian form P dtheta0 + Q dtheta1 + R dtheta2 = 0 (Eqs. 5, 6).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot (masses, inertias, lengths, mount point).\n"
      "theta : array_like, shape (3,) or (N, 3)\n"
      "    Absolute angles (theta0, theta1, theta2), rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (3,) or (N, 3)\n"
      "    P, Q, R, kg m^2.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When theta has the wrong shape or is not finite.");

  m.def(
      "angular_momentum",
      [](const Params& p, ArrayLike theta_obj, ArrayLike theta_dot_obj) -> FloatOrArray {
        const Rows th = as_rows(theta_obj, "theta", 3);
        const Rows thd = as_rows(theta_dot_obj, "theta_dot", 3, Quantity::Rate);
        const Batch b = common_batch({{"theta", bs(th)}, {"theta_dot", bs(thd)}});
        const auto k = ffplan::inertia_constants(p);
        auto eval = [&](py::ssize_t i) { return ffplan::pfaffian(k, vec<3>(th, i)).dot(vec<3>(thd, i)); };  // Eq. 4
        if (b.single) return py::float_(eval(0));
        py::array_t<double> out(b.n);
        for (py::ssize_t i = 0; i < b.n; ++i) out.mutable_data()[i] = eval(i);
        return std::move(out);
      },
      "params"_a, "theta"_a, "theta_dot"_a,
      "Angular momentum about the system CM, D0 theta0_dot + D1 theta1_dot + D2 theta2_dot (Eq. 4).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta : array_like, shape (3,) or (N, 3)\n"
      "    Absolute angles, rad.\n"
      "theta_dot : array_like, shape (3,) or (N, 3)\n"
      "    Absolute rates, rad/s.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "float or numpy.ndarray, shape (N,)\n"
      "    The angular momentum, kg m^2/s (a float for a single configuration).\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When an argument has the wrong shape or is not finite, or the batch sizes differ.");

  m.def(
      "d_terms",
      [](const Params& p, ArrayLike q_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Batch b = common_batch({{"q", bs(q)}});
        auto d = make_out(b, {3, 3});
        auto Dj = make_out(b, {3});
        auto D = make_out(b, {});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const auto t = ffplan::d_terms(k, vec<2>(q, i));  // Eq. A1
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) d.mutable_data()[9 * i + 3 * r + c] = t.d(r, c);
            Dj.mutable_data()[3 * i + r] = t.Dj(r);
          }
          D.mutable_data()[i] = t.D;
        }
        return py::make_tuple(d, Dj, D);
      },
      "params"_a, "q"_a,
      "The D-terms of Appendix A (Eq. A1) at the relative joint angles q.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "q : array_like, shape (2,) or (N, 2)\n"
      "    Relative joint angles (q1, q2), rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "d : numpy.ndarray, shape (3, 3) or (N, 3, 3)\n"
      "    The symmetric matrix 0d_ij, kg m^2.\n"
      "D_j : numpy.ndarray, shape (3,) or (N, 3)\n"
      "    D_j = sum_i 0d_ij, kg m^2.\n"
      "D : float or numpy.ndarray, shape (N,)\n"
      "    D = sum_j D_j, kg m^2.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When q has the wrong shape or is not finite.");

  m.def(
      "reduced_inertia",
      [](const Params& p, ArrayLike q_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Batch b = common_batch({{"q", bs(q)}});
        auto out = make_out(b, {2, 2});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const M2 H = ffplan::reduced_inertia_with_derivatives(k, vec<2>(q, i)).H;  // Eq. A2
          for (int r = 0; r < 2; ++r)
            for (int c = 0; c < 2; ++c) out.mutable_data()[4 * i + 2 * r + c] = H(r, c);
        }
        return out;
      },
      "params"_a, "q"_a,
      "Reduced system inertia matrix H(q) of Eq. 1 (Appendix A, Eq. A2).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "q : array_like, shape (2,) or (N, 2)\n"
      "    Relative joint angles (q1, q2), rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (2, 2) or (N, 2, 2)\n"
      "    H(q), kg m^2.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When q has the wrong shape or is not finite.");

  m.def(
      "coriolis",
      [](const Params& p, ArrayLike q_obj, ArrayLike qd_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Rows qd = as_rows(qd_obj, "q_dot", 2, Quantity::Rate);
        const Batch b = common_batch({{"q", bs(q)}, {"q_dot", bs(qd)}});
        auto out = make_out(b, {2, 2});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const M2 C = ffplan::coriolis(ffplan::reduced_inertia_with_derivatives(k, vec<2>(q, i)), vec<2>(qd, i));
          for (int r = 0; r < 2; ++r)
            for (int c = 0; c < 2; ++c) out.mutable_data()[4 * i + 2 * r + c] = C(r, c);
        }
        return out;
      },
      "params"_a, "q"_a, "q_dot"_a,
      "Coriolis/centrifugal matrix C(q, q_dot) of Eq. 1.\n"
      "\n"
      "Not printed in the paper: derived from H(q) of Eq. A2 by Christoffel symbols, so that dH/dt - 2C is skew.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "q : array_like, shape (2,) or (N, 2)\n"
      "    Relative joint angles, rad.\n"
      "q_dot : array_like, shape (2,) or (N, 2)\n"
      "    Joint rates, rad/s.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (2, 2) or (N, 2, 2)\n"
      "    C(q, q_dot), kg m^2/s.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When an argument has the wrong shape or is not finite, or the batch sizes differ.");

  m.def(
      "joint_torques",
      [](const Params& p, ArrayLike q_obj, ArrayLike qd_obj, ArrayLike qdd_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Rows qd = as_rows(qd_obj, "q_dot", 2, Quantity::Rate);
        const Rows qdd = as_rows(qdd_obj, "q_ddot", 2, Quantity::Acceleration);
        const Batch b = common_batch({{"q", bs(q)}, {"q_dot", bs(qd)}, {"q_ddot", bs(qdd)}});
        auto out = make_out(b, {2});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V2 tau = ffplan::joint_torques(k, vec<2>(q, i), vec<2>(qd, i), vec<2>(qdd, i));  // Eq. 1
          out.mutable_data()[2 * i] = tau(0);
          out.mutable_data()[2 * i + 1] = tau(1);
        }
        return out;
      },
      "params"_a, "q"_a, "q_dot"_a, "q_ddot"_a,
      "Joint torques tau = H(q) q_ddot + C(q, q_dot) q_dot (Eq. 1).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "q : array_like, shape (2,) or (N, 2)\n"
      "    Relative joint angles, rad.\n"
      "q_dot : array_like, shape (2,) or (N, 2)\n"
      "    Joint rates, rad/s.\n"
      "q_ddot : array_like, shape (2,) or (N, 2)\n"
      "    Joint accelerations, rad/s^2.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (2,) or (N, 2)\n"
      "    tau_1 (upper arm) and tau_2 (forearm), N m.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When an argument has the wrong shape or is not finite, or the batch sizes differ.");

  m.def(
      "spacecraft_rate",
      [](const Params& p, ArrayLike q_obj, ArrayLike qd_obj) -> FloatOrArray {
        const Rows q = as_rows(q_obj, "q", 2);
        const Rows qd = as_rows(qd_obj, "q_dot", 2, Quantity::Rate);
        const Batch b = common_batch({{"q", bs(q)}, {"q_dot", bs(qd)}});
        auto eval = [&](py::ssize_t i) { return ffplan::spacecraft_rate(p, vec<2>(q, i), vec<2>(qd, i)); };  // Eq. 3
        if (b.single) return py::float_(eval(0));
        py::array_t<double> out(b.n);
        for (py::ssize_t i = 0; i < b.n; ++i) out.mutable_data()[i] = eval(i);
        return std::move(out);
      },
      "params"_a, "q"_a, "q_dot"_a,
      "Spacecraft rate theta0_dot that keeps the angular momentum zero (Eqs. 2-3).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "q : array_like, shape (2,) or (N, 2)\n"
      "    Relative joint angles, rad.\n"
      "q_dot : array_like, shape (2,) or (N, 2)\n"
      "    Joint rates, rad/s.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "float or numpy.ndarray, shape (N,)\n"
      "    theta0_dot, rad/s (a float for a single configuration).\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When an argument has the wrong shape or is not finite, or the batch sizes differ.");

  m.def(
      "relative_angles",
      [](ArrayLike theta_obj) -> FloatArray {
        const Rows th = as_rows(theta_obj, "theta", 3);
        auto out = make_out(Batch{th.single, th.n}, {2});
        for (py::ssize_t i = 0; i < th.n; ++i) {
          const V2 q = ffplan::relative_angles(vec<3>(th, i));
          out.mutable_data()[2 * i] = q(0);
          out.mutable_data()[2 * i + 1] = q(1);
        }
        return std::move(out);
      },
      "theta"_a,
      "Relative joint angles q1 = theta1 - theta0, q2 = theta2 - theta1 of absolute angles.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "theta : array_like, shape (3,) or (N, 3)\n"
      "    Absolute angles (theta0, theta1, theta2), rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (2,) or (N, 2)\n"
      "    (q1, q2), rad.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When theta has the wrong shape or is not finite.");

  m.def(
      "body_positions",
      [](const Params& p, ArrayLike theta_obj) {
        const Rows th = as_rows(theta_obj, "theta", 3);
        const Batch b{th.single, th.n};
        const char* names[6] = {"c0", "j1", "c1", "j2", "c2", "ee"};
        std::vector<py::array_t<double>> arrs;
        for (int k = 0; k < 6; ++k) arrs.push_back(make_out(b, {2}));
        for (py::ssize_t i = 0; i < th.n; ++i) {
          const auto bp = ffplan::body_positions(p, vec<3>(th, i));
          const V2* pts[6] = {&bp.c0, &bp.j1, &bp.c1, &bp.j2, &bp.c2, &bp.ee};
          for (int k = 0; k < 6; ++k)
            for (int j = 0; j < 2; ++j) arrs[k].mutable_data()[2 * i + j] = (*pts[k])(j);
        }
        py::dict d;
        for (int k = 0; k < 6; ++k) d[names[k]] = arrs[k];
        return d;
      },
      "params"_a, "theta"_a,
      "The points of the robot (paper Fig. 1), with the system CM at the origin.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta : array_like, shape (3,) or (N, 3)\n"
      "    Absolute angles, rad.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "dict of str to numpy.ndarray\n"
      "    c0, c1, c2 (body CMs), j1, j2 (joints) and ee (end effector), each of shape (2,) or (N, 2), m.\n"
      "\n"
      "Raises\n"
      "------\n"
      "ValueError\n"
      "    When theta has the wrong shape or is not finite.");
}

}  // namespace ffplan_py
