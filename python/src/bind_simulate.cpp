// ffplan._core: bindings of simulate.hpp (forward simulation of the feed-forward torques).
#include "convert.hpp"

namespace ffplan_py {

void bind_simulate(py::module_& m) {
  using S = SimulationPy;
  py::class_<S>(m, "Simulation",
                "A forward simulation of a plan's feed-forward torques (Eq. 1) by CVODE, from rest at theta_in (or\n"
                "theta_start), with the reduced model (Eq. 1 + Eq. 3) and the full three-body model. Arrays over the N\n"
                "output times; the full model's summary fields are None when it was not run.")
      .def_readonly("t", &S::t, "times, s (N,)")
      .def_readonly("theta", &S::theta, "absolute angles of the reduced model (Eq. 1 + Eq. 3), rad (N, 3)")
      .def_readonly("theta_full", &S::theta_full,
                    "absolute angles of the full three-body model (from body positions, no Appendix A), rad (N, 3);\n"
                    "shape (0, 3) with full_model=False")
      .def_readonly("theta_plan", &S::theta_plan, "the plan's angles at the same times (Eq. 26), rad (N, 3)")
      .def_readonly("tau", &S::tau, "the applied feed-forward torques tau_1, tau_2 (Eq. 1, planning model), N m (N, 2)")
      .def_readonly("cm_full", &S::cm_full, "system CM of the full model, m (N, 2) (stays at the origin)")
      .def_readonly("max_tracking_error", &S::max_tracking_error,
                    "max over t of max_j |q_j(sim) - q_j(plan)| (reduced model), rad")
      .def_readonly("final_attitude_error", &S::final_attitude_error, "|theta0(T) - theta0_fin| (reduced model), rad")
      .def_readonly("final_joint_error", &S::final_joint_error,
                    "max_j |q_j(T) - q_j,fin| (reduced model; q1 = theta1 - theta0, q2 = theta2 - theta1), rad")
      .def_readonly("max_tracking_error_full", &S::max_tracking_error_full, "the same for the full model, rad (None if not run)")
      .def_readonly("final_attitude_error_full", &S::final_attitude_error_full, "full model, rad (None if not run)")
      .def_readonly("max_model_difference", &S::max_model_difference,
                    "max |theta(reduced) - theta(full)|_inf, rad (None if the full model was not run)")
      .def_readonly("max_cm_drift", &S::max_cm_drift, "max |system CM| of the full model, m (None if not run)")
      .def_readonly("steps", &S::steps, "CVODE steps, reduced model")
      .def_readonly("steps_full", &S::steps_full, "CVODE steps, full model (0 if not run)")
      .def(py::pickle(
          [](const S& s) {
            return py::make_tuple(s.t, s.theta, s.theta_full, s.theta_plan, s.tau, s.cm_full, s.max_tracking_error,
                                  s.final_attitude_error, s.final_joint_error, s.max_tracking_error_full,
                                  s.final_attitude_error_full, s.max_model_difference, s.max_cm_drift, s.steps,
                                  s.steps_full);
          },
          [](const py::tuple& t) {
            if (t.size() != 15) throw py::value_error("Simulation: bad pickle state");
            S s;
            s.t = t[0]; s.theta = t[1]; s.theta_full = t[2]; s.theta_plan = t[3]; s.tau = t[4]; s.cm_full = t[5];
            s.max_tracking_error = t[6].cast<double>();
            s.final_attitude_error = t[7].cast<double>();
            s.final_joint_error = t[8].cast<double>();
            s.max_tracking_error_full = t[9]; s.final_attitude_error_full = t[10];
            s.max_model_difference = t[11]; s.max_cm_drift = t[12];
            s.steps = t[13].cast<long>();
            s.steps_full = t[14].cast<long>();
            return s;
          }))
      .def("__repr__", [](const S& s) {
        return "Simulation(" + std::to_string(py::array(s.t).size()) + " samples, max_tracking_error=" +
               fmt(s.max_tracking_error, "%.3e") + ", final_attitude_error=" + fmt(s.final_attitude_error, "%.3e") +
               (s.max_model_difference.is_none() ? std::string()
                                                 : ", max_model_difference=" + fmt(s.max_model_difference.cast<double>(), "%.3e")) +
               ")";
      });

  m.def(
      "simulate",
      [](const Params& p, PlanLike plan_obj, OptParams true_obj, double rtol, double atol, int n_out, bool full_model,
         long max_steps, OptArrayLike start_obj) {
        const bool is_cm_plan = py::isinstance<PlanD>(plan_obj);
        if (!is_cm_plan && !py::isinstance<GeneralPlanPy>(plan_obj)) {
          if (!py::hasattr(plan_obj, "_simulate_with")) throw py::type_error(plan_type_message(plan_obj));
          check_plan_params(&p, plan_obj.attr("params").cast<Params>());
          if (!true_obj.is_none() && !py::isinstance<Params>(true_obj))
            throw py::type_error("true_params must be a SystemParams or None; got " +
                                 std::string(py::str(py::type::of(true_obj).attr("__name__"))));
          return plan_obj.attr("_simulate_with")(true_obj.is_none() ? py::cast(p) : true_obj, rtol, atol, n_out,
                                                 full_model, max_steps, start_obj)
              .cast<SimulationPy>();
        }
        const Params& plan_params =
            is_cm_plan ? plan_obj.cast<const PlanD&>().params : plan_obj.cast<const GeneralPlanPy&>().pl.params;
        check_plan_params(&p, plan_params);
        if (!true_obj.is_none() && !py::isinstance<Params>(true_obj))
          throw py::type_error("true_params must be a SystemParams or None; got " +
                               std::string(py::str(py::type::of(true_obj).attr("__name__"))));
        const Params tp = true_obj.is_none() ? p : true_obj.cast<Params>();
        const ffplan::SimOptions opt = sim_options(rtol, atol, n_out, full_model, max_steps, start_obj);
        ffplan::Result<ffplan::Simulation> r;
        if (is_cm_plan) {
          const PlanD& pl = plan_obj.cast<const PlanD&>();
          py::gil_scoped_release release;
          r = ffplan::simulate(pl, tp, opt);
        } else {
          const GeneralPlanD& pl = plan_obj.cast<const GeneralPlanPy&>().pl;
          py::gil_scoped_release release;
          r = ffplan::simulate(pl, tp, opt);
        }
        return simulation_py(value_or_interrupt(r));
      },
      "params"_a, "plan"_a, "true_params"_a = py::none(), "rtol"_a = 1e-10, "atol"_a = 1e-12, "n_out"_a = 501,
      "full_model"_a = true, "max_steps"_a = 500000, py::kw_only(), "theta_start"_a = py::none(),
      "Forward simulation of the plan's feed-forward joint torques (Eq. 1) with SUNDIALS CVODE.\n"
      "\n"
      "The torques (computed with params = plan.params) are applied from rest at theta_in (or at theta_start) to\n"
      "the system true_params; CVODE integrates the reduced dynamics H(q) q_ddot + C q_dot = tau (Eq. 1, App. A)\n"
      "with theta0 from zero momentum (Eq. 3) and, if full_model, the full three-body equations of motion\n"
      "written from the bodies' positions. Ctrl-C interrupts.\n"
      "\n"
      "Parameters\n"
      "----------\n"
      "params : SystemParams\n"
      "    The planning model; must be plan.params.\n"
      "plan : Plan or GeneralPlan or Maneuver or RetimedPlan\n"
      "    The plan whose torques are applied (any mount point).\n"
      "true_params : SystemParams, optional\n"
      "    The simulated system (None: params; differ for sensitivity studies).\n"
      "rtol, atol : float, default 1e-10, 1e-12\n"
      "    CVODE's relative and absolute tolerances.\n"
      "n_out : int, default 501\n"
      "    Uniform output times on [0, T], 2 to 1e6.\n"
      "full_model : bool, default True\n"
      "    Also integrate the full three-body equations of motion.\n"
      "max_steps : int, default 500000\n"
      "    Bound on each model's whole integration.\n"
      "theta_start : array_like, shape (3,), optional\n"
      "    Initial absolute angles, rad, for initial-state errors (None: plan.theta_in).\n"
      "\n"
      "Returns\n"
      "-------\n"
      "Simulation\n"
      "    The simulated motion and its errors.\n"
      "\n"
      "Raises\n"
      "------\n"
      "FfplanError\n"
      "    ParamsMismatch when params is not plan.params, ToleranceInvalid, OptionInvalid, WorkLimit, SolverFailure.\n"
      "TypeError\n"
      "    When plan is of another type.");
}

}  // namespace ffplan_py
