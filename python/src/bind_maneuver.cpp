// ffplan._core: bindings of maneuver.hpp (maneuvers of several rest-to-rest segments, CM mount).
#include "convert.hpp"

#include <ffplan/maneuver.hpp>

namespace ffplan_py {

namespace {

using ManeuverD = ffplan::Maneuver<double>;

// q_range: None, or ((q1_lo, q1_hi), (q2_lo, q2_hi)) in rad (+-inf for no bound).
void q_range_arg(py::handle obj, ffplan::ManeuverRequest<double>& rq) {
  if (obj.is_none()) return;
  DArray a = as_float_array(obj, "q_range", "(2, 2)");
  if (a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != 2)
    throw py::value_error("q_range must be None or ((q1_lo, q1_hi), (q2_lo, q2_hi)) in rad, shape (2, 2); got shape " +
                          shape_str(a));
  for (int j = 0; j < 2; ++j) {
    rq.q_lo(j) = a.data()[2 * j];
    rq.q_hi(j) = a.data()[2 * j + 1];
  }
}

int max_segments_arg(py::handle obj) {
  if (py::isinstance<py::bool_>(obj) || !PyIndex_Check(obj.ptr()))
    throw py::value_error("max_segments must be an integer between 1 and " + std::to_string(ffplan::kMaxSegments) +
                          "; got " + std::string(py::str(py::type::of(obj).attr("__name__"))));
  int overflow = 0;
  const long n = PyLong_AsLongAndOverflow(py::reinterpret_steal<py::object>(PyNumber_Index(obj.ptr())).ptr(), &overflow);
  if (overflow) throw py::value_error("max_segments must be between 1 and 8; got a huge integer");
  if (n < 1 || n > ffplan::kMaxSegments)
    throw py::value_error("max_segments must be between 1 and " + std::to_string(ffplan::kMaxSegments) + "; got " +
                          std::to_string(n));
  return static_cast<int>(n);
}

ManeuverResult plan_maneuver_py(const Params& p, ArrayLike theta_in_obj, ArrayLike theta_fin_obj, OptRanges q_range_obj,
                            Int max_segments_obj, OptFloat T_obj, bool wrap) {
  ffplan::ManeuverRequest<double> rq;
  rq.theta_in = vec3_arg(theta_in_obj, "theta_in");
  rq.theta_fin = vec3_arg(theta_fin_obj, "theta_fin");
  q_range_arg(q_range_obj, rq);
  rq.max_segments = max_segments_arg(max_segments_obj);
  rq.wrap = wrap;
  if (!T_obj.is_none()) {
    rq.T = scalar_arg(T_obj, "T");
    if (!(rq.T > 0)) throw py::value_error("T must be None (the example's pace) or a total duration > 0 s; got " + fmt(rq.T));
  }
  ffplan::ManeuverReport<double> rep;
  ffplan::Result<ManeuverD> r;
  {
    py::gil_scoped_release release;
    const auto model = ffplan::make_model(p);
    r = model ? ffplan::plan_maneuver(model.value, rq, &rep) : ffplan::forward_error<ManeuverD>(model.status);
  }
  if (!r) {
    std::string msg = r.message();
    if (r.code() == ErrorCode::SegmentBudget || r.code() == ErrorCode::JointRangeViolated)
      msg += " (lower bound: " + std::to_string(rep.lower_bound_segments) + " segments; max_segments = " +
             std::to_string(rq.max_segments) + ")";
    if (r.code() == ErrorCode::GoalOutsideJointRange || r.code() == ErrorCode::LimitsInvalid) {
      const int j = r.status.index;
      if (j == 0 || j == 1) {
        const V2 qa = ffplan::relative_angles(rq.theta_in), qb = ffplan::relative_angles(rq.theta_fin);
        msg += " (q" + std::to_string(j + 1) + " range [" + fmt(rq.q_lo(j)) + ", " + fmt(rq.q_hi(j)) + "] rad; start q" +
               std::to_string(j + 1) + " = " + fmt(qa(j)) + ", goal q" + std::to_string(j + 1) + " = " + fmt(qb(j)) + " rad)";
      }
    }
    raise_status(g_planning_error, r.status, msg, &p);
  }
  return py::cast(r.value);
}

py::array_t<double> waypoints_numpy(const ManeuverD& m) {
  py::array_t<double> out(std::vector<py::ssize_t>{m.n + 1, 3});
  for (int i = 0; i <= m.n; ++i) {
    const V3 w = m.waypoint(i);
    for (int j = 0; j < 3; ++j) out.mutable_data()[3 * i + j] = w(j);
  }
  return out;
}

}  // namespace

void bind_maneuver(py::module_& m) {
  py::class_<ManeuverD>(m, "Maneuver",
                        "A maneuver of several rest-to-rest segments (CM mount), made by plan_maneuver(): each segment a\n"
                        "Plan of the paper's kind (Eqs. 17, 28-31; the quartic u(w)), each starting where the previous one\n"
                        "ends, at rest at every junction. Duration T = sum of the segments' T.")
      .def_property_readonly("segments", [](const ManeuverD& mv) {
             py::list l;
             for (int i = 0; i < mv.n; ++i) l.append(py::cast(mv.seg[i]));
             return l; }, "the segments, a list of Plan")
      .def_property_readonly("waypoints", &waypoints_numpy,
                             "configurations (theta0, theta1, theta2), rad, shape (k + 1, 3): the start, the k - 1\n"
                             "intermediate waypoints and the end (the goal, plus 2 pi turns in attitude with wrap)")
      .def_property_readonly("segment_times", [](const ManeuverD& mv) { return to_numpy(mv.t0, mv.n + 1); },
                             "start time of each segment and the end time T, s, shape (k + 1,)")
      .def_property_readonly("T", [](const ManeuverD& mv) { return mv.T; }, "total duration, s")
      .def_property_readonly("theta_in", [](const ManeuverD& mv) { return to_numpy(mv.theta_in); }, "start angles, rad (3,)")
      .def_property_readonly("theta_fin", [](const ManeuverD& mv) { return to_numpy(mv.theta_fin); },
                             "end angles, rad (3,): the goal + 2 pi turns (1, 1, 1)")
      .def_property_readonly("turns", [](const ManeuverD& mv) { return mv.turns; },
                             "whole turns k added to the goal (theta_fin = goal + 2 pi k (1, 1, 1)); 0 with wrap=False")
      .def_property_readonly("lower_bound_segments", [](const ManeuverD& mv) { return mv.lower_bound_segments; },
                             "no maneuver (any waypoints, any shape of u(w)) within the joint ranges has fewer segments:\n"
                             "per segment |d theta0 - centre| < 2 alpha3 |dw| / alpha0 (Eq. 25a), |dw| limited by the ranges")
      .def_property_readonly("margin", [](const ManeuverD& mv) { return mv.margin(); },
                             "smallest min(1 - |h|) over the segments (Eq. 27)")
      .def_property_readonly("params", [](const ManeuverD& mv) { return mv.params; }, "the SystemParams planned for")
      .def("sample", &sample_plan<ManeuverD>, "t"_a,
           "The state at times t, fields as Plan.sample: each segment's analytic state (Eq. 26, torques by Eq. 1).\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "t : float or array_like, shape (N,)\n"
           "    Times, s; clamped to [0, T].\n"
           "\n"
           "Returns\n"
           "-------\n"
           "Trajectory\n"
           "    Arrays with a leading N axis (dropped for a scalar t).")
      .def("__len__", [](const ManeuverD& mv) { return mv.n; })
      .def("_verify_with", [](const ManeuverD& mv, double rtol, double atol, int n_check, long max_steps) {
             ffplan::Result<ffplan::AttitudeCheck> r;
             const ffplan::VerifyOptions o = verify_options(rtol, atol, n_check, max_steps);
             {
               py::gil_scoped_release release;
               r = ffplan::verify_attitude(mv, o);
             }
             return value_or_interrupt(r);
           }, "rtol"_a, "atol"_a, "n_check"_a, "max_steps"_a, "verify_attitude() for a Maneuver (the core's template)")
      .def("_simulate_with", [](const ManeuverD& mv, const Params& true_params, double rtol, double atol, int n_out,
                                bool full_model, long max_steps, py::object theta_start) {
             ffplan::Result<ffplan::Simulation> r;
             const ffplan::SimOptions o = sim_options(rtol, atol, n_out, full_model, max_steps, theta_start);
             {
               py::gil_scoped_release release;
               r = ffplan::simulate(mv, true_params, o);
             }
             return simulation_py(value_or_interrupt(r));
           }, "true_params"_a, "rtol"_a, "atol"_a, "n_out"_a, "full_model"_a, "max_steps"_a, "theta_start"_a,
           "simulate() for a Maneuver (the core's template)")
      .def(py::pickle(
          [](const ManeuverD& mv) {
            py::list l;
            for (int i = 0; i < mv.n; ++i) l.append(py::cast(mv.seg[i]));
            return py::make_tuple(l, mv.lower_bound_segments, mv.turns);
          },
          [](const py::tuple& t) {
            if (t.size() != 3) throw py::value_error("Maneuver: bad pickle state");
            const py::list l = t[0].cast<py::list>();
            PlanD segs[ffplan::kMaxSegments];
            const int n = static_cast<int>(l.size());
            if (n < 1 || n > ffplan::kMaxSegments) throw py::value_error("Maneuver: bad pickle state");
            for (int i = 0; i < n; ++i) segs[i] = l[i].cast<PlanD>();
            return value_or_raise(ffplan::assemble_maneuver(segs, n, t[1].cast<int>(), t[2].cast<int>()));
          }))
      .def("__repr__", [](const ManeuverD& mv) {
        return "Maneuver(segments=" + std::to_string(mv.n) + ", T=" + fmt(mv.T) + ", theta_in=" + tuple_str(mv.theta_in) +
               ", theta_fin=" + tuple_str(mv.theta_fin) + ", turns=" + std::to_string(mv.turns) +
               ", lower_bound_segments=" + std::to_string(mv.lower_bound_segments) + ", margin=" + fmt(mv.margin()) + ")";
      });

  m.def("plan_maneuver", &plan_maneuver_py, "params"_a, "theta_in"_a, "theta_fin"_a, py::kw_only(),
        "q_range"_a = py::none(), "max_segments"_a = 4, "T"_a = py::none(), "wrap"_a = true,
        "Plans a maneuver of the fewest rest-to-rest segments (CM mount, r0 = 0) from theta_in to theta_fin.\n"
        "\n"
        "Any final attitude, with the joints ending exactly at the goal's q, within the joint ranges. Each segment\n"
        "is the paper's quartic (Eqs. 28-31) with b4 chosen by maximum margin inside the band of h allowed by the\n"
        "q2 range. Per segment the attitude change lies in an interval that does not depend on the attitude at\n"
        "its start (Eq. 25a with du + v dw = 0, Eq. 7), so the intervals of chained segments add; waypoints are\n"
        "searched on a grid (two h levels, q1 over its range) by dynamic programming, then refined towards short\n"
        "joint travel. Among maneuvers with the fewest segments, larger margin and then shorter joint travel are\n"
        "preferred.\n"
        "\n"
        "Parameters\n"
        "----------\n"
        "params : SystemParams\n"
        "    The robot (r0 = 0).\n"
        "theta_in, theta_fin : array_like, shape (3,)\n"
        "    Start and goal absolute angles, rad.\n"
        "q_range : tuple of (float, float), optional\n"
        "    ((q1_lo, q1_hi), (q2_lo, q2_hi)), rad (+-inf for no bound); q2 is held exactly (a range of h),\n"
        "    q1 = theta1 - theta0 is checked densely on the plans. None: no ranges.\n"
        "max_segments : int, default 4\n"
        "    1 to 8.\n"
        "T : float, optional\n"
        "    The total duration, s, split in proportion to the joint travel. None gives each segment a duration in\n"
        "    proportion to its joint travel at the paper's example pace (10 s for |dq1| + |dq2| = 80 deg).\n"
        "wrap : bool, default True\n"
        "    The goal's attitude counts modulo 2 pi (theta_fin + 2 pi k (1, 1, 1), the k needing fewest segments);\n"
        "    False asks for the exact theta_fin.\n"
        "\n"
        "Returns\n"
        "-------\n"
        "Maneuver\n"
        "    The segments, their plans and waypoints.\n"
        "\n"
        "Raises\n"
        "------\n"
        "PlanningError\n"
        "    SegmentBudget (no maneuver within max_segments; the message gives the lower bound),\n"
        "    GoalOutsideJointRange, DifferentBranches (start and goal on different branches of the inverse,\n"
        "    Eq. 26c), JointRangeViolated, MethodInvalid (r0 > 0), and the input errors of plan().");
}

}  // namespace ffplan_py
