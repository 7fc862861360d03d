// ffplan._core: bindings of verify.hpp (the CVODE attitude check).
#include <memory>
#include <mutex>

#include "convert.hpp"

namespace ffplan_py {

void bind_verify(py::module_& m) {
  using AC = ffplan::AttitudeCheck;
  py::class_<AC>(m, "AttitudeCheck",
                 "What CVODE found when integrating zero momentum (Eq. 3) along a plan's joint motion: against the\n"
                 "plan's own theta0(t) and against the requested goal.")
      .def(py::init<>())
      .def_readonly("max_error", &AC::max_error, "max |theta0(CVODE) - theta0(plan)| over the check times, rad")
      .def_readonly("final_error", &AC::final_error, "|theta0(CVODE) - theta0(plan)| at t = T, rad")
      .def_readonly("goal_error", &AC::goal_error, "|theta0(CVODE, T) - theta0_fin|: CVODE against the requested goal, rad")
      .def_readonly("joint_goal_error", &AC::joint_goal_error,
                    "max_j |q_j(plan, T) - q_j,fin|: the plan's joints at T against the goal, rad")
      .def_readonly("theta0_final", &AC::theta0_final, "CVODE's theta0(T), rad")
      .def_readonly("steps", &AC::steps, "CVODE steps")
      .def_readonly("rhs_evals", &AC::rhs_evals, "right-hand side evaluations")
      .def(py::pickle(
          [](const AC& a) {
            return py::make_tuple(a.max_error, a.final_error, a.goal_error, a.joint_goal_error, a.theta0_final, a.steps,
                                  a.rhs_evals);
          },
          [](const py::tuple& t) {
            if (t.size() != 7) throw py::value_error("AttitudeCheck: bad pickle state");
            return AC{t[0].cast<double>(), t[1].cast<double>(), t[2].cast<double>(), t[3].cast<double>(),
                      t[4].cast<double>(), t[5].cast<long>(),   t[6].cast<long>()};
          }))
      .def("__repr__", [](const AC& a) {
        return "AttitudeCheck(max_error=" + fmt(a.max_error, "%.3e") + ", final_error=" + fmt(a.final_error, "%.3e") +
               ", goal_error=" + fmt(a.goal_error, "%.3e") + ", theta0_final=" + fmt(a.theta0_final, "%.10g") +
               ", steps=" + std::to_string(a.steps) + ", rhs_evals=" + std::to_string(a.rhs_evals) + ")";
      });

  // One check: a Plan or GeneralPlan through `run(plan, options)` (called with the GIL released), plan-like
  // objects (RetimedPlan, Maneuver) through their own _verify_with (the core's templates, the thread's verifier).
  auto verify_with = [](const Params* p, py::object plan_obj, double rtol, double atol, int n_check, long max_steps,
                        auto&& run) {
    const ffplan::VerifyOptions opt = verify_options(rtol, atol, n_check, max_steps);
    ffplan::Result<AC> r;
    if (py::isinstance<PlanD>(plan_obj)) {
      const PlanD& pl = plan_obj.cast<const PlanD&>();
      check_plan_params(p, pl.params);
      py::gil_scoped_release release;
      r = run(pl, opt);
    } else if (py::isinstance<GeneralPlanPy>(plan_obj)) {
      const GeneralPlanD& pl = plan_obj.cast<const GeneralPlanPy&>().pl;
      check_plan_params(p, pl.params);
      py::gil_scoped_release release;
      r = run(pl, opt);
    } else if (py::hasattr(plan_obj, "_verify_with")) {
      check_plan_params(p, plan_obj.attr("params").cast<Params>());
      return plan_obj.attr("_verify_with")(rtol, atol, n_check, max_steps).cast<AC>();
    } else {
      throw py::type_error(plan_type_message(plan_obj));
    }
    return value_or_interrupt(r);
  };
  // verify_attitude(): the calling thread's verifier (ffplan::verify_attitude keeps one per thread).
  auto verify = [verify_with](const Params* p, py::object plan_obj, double rtol, double atol, int n_check,
                              long max_steps) {
    return verify_with(p, plan_obj, rtol, atol, n_check, max_steps,
                       [](const auto& pl, const ffplan::VerifyOptions& o) { return ffplan::verify_attitude(pl, o); });
  };
  const char* doc =
      "Independent check of a plan's attitude: SUNDIALS CVODE integrates zero angular momentum in relative\n"
      "coordinates (Eq. 3), theta0_dot = -((D1 + D2) q1_dot + D2 q2_dot) / D, along the plan's joint motion\n"
      "(D > 0 for every configuration and mount point, so the check is regular everywhere), and compares with the\n"
      "plan's theta0(t) (Eq. 26a; for a GeneralPlan its Newton or quadrature theta0) at n_check uniform times and\n"
      "with the requested goal (goal_error, joint_goal_error). Call verify_attitude(plan) or\n"
      "verify_attitude(params, plan) (plan: a Plan or a GeneralPlan); params, if given,\n"
      "must be plan.params (a model mismatch is a question for simulate(true_params=...)). max_steps bounds the\n"
      "whole integration; Ctrl-C interrupts it. Returns an AttitudeCheck; FfplanError (ParamsMismatch,\n"
      "ToleranceInvalid, OptionInvalid, WorkLimit, SolverFailure).";
  m.def(
      "verify_attitude",
      [verify](py::object first, py::object plan_obj, double rtol, double atol, int n_check, long max_steps) {
        if (plan_obj.is_none()) return verify(nullptr, first, rtol, atol, n_check, max_steps);  // verify_attitude(plan)
        if (!py::isinstance<Params>(first))
          throw py::type_error("verify_attitude(plan) or verify_attitude(params, plan): params must be a SystemParams; got " +
                               std::string(py::str(py::type::of(first).attr("__name__"))));
        const Params& p = first.cast<const Params&>();
        return verify(&p, plan_obj, rtol, atol, n_check, max_steps);
      },
      "params"_a, "plan"_a = py::none(), "rtol"_a = 1e-10, "atol"_a = 1e-12, "n_check"_a = 1001,
      "max_steps"_a = 200000, doc);


  // ffplan.Verifier: a reusable check with fixed params and options; its CVODE memory is kept between calls.
  struct VerifierPy {
    Params params;
    double rtol, atol;
    int n_check;
    long max_steps;
    std::unique_ptr<ffplan::Verifier> v{new ffplan::Verifier};
    std::unique_ptr<std::mutex> mu{new std::mutex};  // one check at a time per object (the GIL is released)
  };
  py::class_<VerifierPy>(m, "Verifier",
                         "A reusable attitude check (verify_attitude) for plans of one system: the CVODE memory,\n"
                         "context and vectors are made once and kept, so that sweeps over many plans pay no set-up.\n"
                         "verify(plan) gives the same AttitudeCheck as verify_attitude(params, plan, rtol, atol,\n"
                         "n_check, max_steps). Calls from several threads on one Verifier take turns; give each\n"
                         "thread its own for parallel checks.")
      .def(py::init([](const Params& p, double rtol, double atol, int n_check, long max_steps) {
             // The options are checked here, once, with the core's own messages.
             ffplan::VerifyOptions o = verify_options(rtol, atol, n_check, max_steps);
             const ffplan::Status s = ffplan::detail::check_verify_options(o);
             if (!s) value_or_raise(ffplan::forward_error<AC>(s));
             VerifierPy v;
             v.params = p;
             v.rtol = rtol;
             v.atol = atol;
             v.n_check = n_check;
             v.max_steps = max_steps;
             return v;
           }),
           py::arg("params"), py::arg("rtol") = 1e-10, py::arg("atol") = 1e-12, py::arg("n_check") = 1001,
           py::arg("max_steps") = 200000,
           "Makes a verifier for plans of `params`.\n\n"
           "Parameters\n----------\n"
           "params : SystemParams\n    The system every verified plan must have been made for (plan.params).\n"
           "rtol : float\n    CVODE relative tolerance, > 0.\n"
           "atol : float\n    CVODE absolute tolerance, rad, > 0.\n"
           "n_check : int\n    Comparison times, uniform on [0, T], in [2, 1e6].\n"
           "max_steps : int\n    CVODE steps allowed for each whole check, >= 1.\n\n"
           "Raises\n------\n"
           "FfplanError\n    ToleranceInvalid or OptionInvalid for bad options.")
      .def_property_readonly("params", [](const VerifierPy& v) { return v.params; }, "the system of the plans, SystemParams")
      .def_property_readonly("rtol", [](const VerifierPy& v) { return v.rtol; }, "CVODE relative tolerance")
      .def_property_readonly("atol", [](const VerifierPy& v) { return v.atol; }, "CVODE absolute tolerance, rad")
      .def_property_readonly("n_check", [](const VerifierPy& v) { return v.n_check; }, "comparison times")
      .def_property_readonly("max_steps", [](const VerifierPy& v) { return v.max_steps; }, "CVODE steps per check")
      .def(
          "verify",
          [verify_with](VerifierPy& self, py::object plan) {
            return verify_with(&self.params, plan, self.rtol, self.atol, self.n_check, self.max_steps,
                               [&self](const auto& pl, const ffplan::VerifyOptions& o) {
                                 std::lock_guard<std::mutex> lock(*self.mu);
                                 return self.v->verify(pl, o);
                               });
          },
          py::arg("plan"),
          "Checks a plan's attitude with this verifier's options and kept CVODE memory (Eq. 3 integrated along\n"
          "the plan's joint motion, compared with its theta0(t) and goal).\n\n"
          "Parameters\n----------\n"
          "plan : Plan | GeneralPlan | RetimedPlan | Maneuver\n    A plan made for this verifier's params.\n\n"
          "Returns\n-------\n"
          "AttitudeCheck\n    The same as verify_attitude(params, plan, rtol, atol, n_check, max_steps).\n\n"
          "Raises\n------\n"
          "FfplanError\n    ParamsMismatch (the plan was made for other params), WorkLimit, SolverFailure.\n"
          "TypeError\n    plan is not a plan.\n"
          "KeyboardInterrupt\n    Ctrl-C during the integration.")
      .def("__repr__", [](const VerifierPy& v) {
        return "Verifier(rtol=" + fmt(v.rtol, "%.3g") + ", atol=" + fmt(v.atol, "%.3g") +
               ", n_check=" + std::to_string(v.n_check) + ", max_steps=" + std::to_string(v.max_steps) + ")";
      });
}

}  // namespace ffplan_py
