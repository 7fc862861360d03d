// ffplan._core: bindings of transform.
#include "convert.hpp"

namespace ffplan_py {

void bind_transform(py::module_& m) {
  m.def(
      "cm_coefficients",
      [](const Params& p) {
        const auto a = value_or_raise(ffplan::cm_coefficients(p));  // Eq. 22
        const double x[4] = {a.alpha0, a.alpha1, a.alpha2, a.alpha3};
        return to_numpy(x, 4);
      },
      "params"_a,
      "alpha0..alpha3 of Eq. 22 (the CM-mount Pfaffian, Eq. 21).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot, with the arm on the spacecraft CM (r0 = 0).\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (4,)\n"
      "    alpha0, alpha1, alpha2, alpha3, kg m^2.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    MountNotAtCM when r0 != 0.");

  m.def(
      "transform_forward",
      [](const Params& p, ArrayLike theta_obj, OptArrayLike w_ref_obj) -> UvwResult {
        const Rows th = as_rows(theta_obj, "theta", 3);
        if (!cm_mount(p)) return general_forward_py(p, th, w_ref_obj);
        if (!w_ref_obj.is_none())
          throw py::value_error("w_ref applies to the general transform (r0 > 0), where w = arg Z is multivalued; "
                                "with r0 = 0, w = theta1 (Eq. 25c) and w_ref must be None");
        const Batch b = common_batch({{"theta", bs(th)}});
        if (b.single) {
          const V3 uvw = value_or_raise(ffplan::transform_forward(p, vec<3>(th, 0)));  // Eq. 25
          return py::make_tuple(uvw(0), uvw(1), uvw(2));
        }
        py::array_t<double> u(b.n), v(b.n), w(b.n);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 uvw = value_or_raise(ffplan::transform_forward(p, vec<3>(th, i)));  // Eq. 25
          u.mutable_data()[i] = uvw(0);
          v.mutable_data()[i] = uvw(1);
          w.mutable_data()[i] = uvw(2);
        }
        return py::make_tuple(u, v, w);
      },
      "params"_a, "theta"_a, "w_ref"_a = py::none(),
      "(u, v, w) mapping the momentum constraint (Eq. 5) to du + v dw = 0 (Eq. 7).\n"
      "\n"
      "That is, du + v dw = P dtheta0 + Q dtheta1 + R dtheta2 (Eq. 8).\n"
      "r0 = 0 (CM mount): Eq. 25, w = theta1; w_ref must be None.\n"
      "r0 > 0: the corrected Eq. 19 (the printed Eqs. 19b/19c fail Eq. 8; docs/general_mount.md), with the\n"
      "virtual manipulator Z = g0 e^{i theta0} + g1 e^{i theta1} + g2 e^{i theta2}: u = sum e_k theta_k (kg m^2),\n"
      "v = |Z|^2 in [rho_min^2, rho_max^2], w = arg Z, in (-pi, pi] or, with w_ref, the representative closest\n"
      "to w_ref (per row; np.unwrap(w) makes a sampled path continuous).\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "theta : array_like, shape (3,) or (N, 3)\n"
      "    Absolute angles, rad.\n"
      "w_ref : float or array_like, shape (N,), optional\n"
      "    r0 > 0 only: the branch of w = arg Z closest to w_ref (rad); None for (-pi, pi].\n"
      "\n"
      "Returns\n"
      "-------\n"
      "u, v, w : float or numpy.ndarray, shape (N,)\n"
      "    u (kg m^2 rad), v (kg m^2) and w (rad): three floats, or three (N,) arrays.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    For non-finite angles, ChartBoundary where |Z| ~ 0 (w undefined), DegenerateCoupling.\n"
      "ValueError\n"
      "    When w_ref is given with r0 = 0, or an argument has the wrong shape.");

  m.def(
      "transform_inverse",
      [](const Params& p, ArrayLike u_obj, ArrayLike v_obj, ArrayLike w_obj, int branch, int turns,
         OptArrayLike guess_obj) {
        const Values u = as_values(u_obj, "u"), v = as_values(v_obj, "v"), w = as_values(w_obj, "w");
        const Batch b = common_batch({{"u", bs(u)}, {"v", bs(v)}, {"w", bs(w)}});
        if (!cm_mount(p)) {
          if (guess_obj.is_none())
            throw py::value_error(
                "theta_guess is required for r0 > 0: the general inverse has many solutions (a self-motion of the "
                "virtual manipulator per (u, v, w)) and Newton's method returns the one on theta_guess's sheet");
          if (branch != 1 || turns != 0)
            throw py::value_error("branch and turns select the solution of the CM inverse (Eq. 26, r0 = 0); for "
                                  "r0 > 0 the solution is selected by theta_guess");
          return general_inverse_py(p, u, v, w, b, vec3_arg(guess_obj, "theta_guess"));
        }
        if (!guess_obj.is_none())
          throw py::value_error("theta_guess applies to the general inverse (r0 > 0); with r0 = 0 the solution of "
                                "Eq. 26 is selected by branch and turns, and theta_guess must be None");
        if (branch != 1 && branch != -1) raise_core(g_ffplan_error, ErrorCode::BranchInvalid, "branch must be +1 or -1");
        auto out = make_out(b, {3});
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 th =
              value_or_raise(ffplan::transform_inverse(p, u.at(i), v.at(i), w.at(i), ffplan::Branch{branch, turns}));  // Eq. 26
          for (int j = 0; j < 3; ++j) out.mutable_data()[3 * i + j] = th(j);
        }
        return out;
      },
      "params"_a, "u"_a, "v"_a, "w"_a, "branch"_a = 1, "turns"_a = 0, "theta_guess"_a = py::none(),
      "Absolute angles from (u, v, w): the inverse of transform_forward.\n"
      "\n"
      "r0 = 0: Eq. 26 on the given branch: theta2 - theta1 = branch * arccos(h) + 2 pi turns, h = (v - alpha1) /\n"
      "(2 alpha3) (Eq. 31).\n"
      "r0 > 0: the inverse of the corrected Eq. 19 (see transform_forward) by damped Newton on Z(theta) =\n"
      "sqrt(v) e^{iw}, sum e_k theta_k = u from theta_guess: the solution on the guess's sheet. (N,) inputs are\n"
      "tracked by continuation, each sample warm-started from the previous solution, so the rows form a\n"
      "continuous joint path.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The robot.\n"
      "u, v, w : float or array_like, shape (N,)\n"
      "    The transformed coordinates (kg m^2 rad, kg m^2, rad).\n"
      "branch : int, default 1\n"
      "    r0 = 0: +1 when sin(theta2 - theta1) >= 0, -1 for the mirror pose (Eq. 26c).\n"
      "turns : int, default 0\n"
      "    r0 = 0: whole turns of theta2 - theta1 (Eq. 26c).\n"
      "theta_guess : array_like, shape (3,), optional\n"
      "    r0 > 0 (required there): absolute angles (rad) near the wanted solution; None for r0 = 0.\n"
      "\n"
      "Returns\n"
      "-------\n"
      "numpy.ndarray, shape (3,) or (N, 3)\n"
      "    Absolute angles (theta0, theta1, theta2), rad.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    r0 = 0: InverseOutOfDomain where |h| > 1 (Eq. 27 violated), BranchInvalid. r0 > 0: SingularJacobian,\n"
      "    NoConvergence, InverseOutOfDomain (v outside [rho_min^2, rho_max^2]), naming the failing sample.\n"
      "ValueError\n"
      "    When theta_guess is missing for r0 > 0 or given for r0 = 0, or branch / turns are changed for r0 > 0.");
}

}  // namespace ffplan_py
