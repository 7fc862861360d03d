// ffplan._core: bindings of maneuver.hpp (maneuvers of several rest-to-rest segments, either mount) and of
// their re-timing under limits (RetimedManeuver).
#include "bind_limits.hpp"
#include "convert.hpp"

#include <memory>

#include <ffplan/maneuver.hpp>

namespace ffplan_py {

namespace {

using ManeuverD = ffplan::Maneuver<double>;
using GeneralManeuverD = ffplan::GeneralManeuver<double>;
using RetimedCmD = ffplan::RetimedManeuver<PlanD>;
using RetimedGenD = ffplan::RetimedManeuver<GeneralPlanD>;
using LimitsD = ffplan::Limits<double>;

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

int max_segments_arg(py::handle obj, int cap) {
  if (py::isinstance<py::bool_>(obj) || !PyIndex_Check(obj.ptr()))
    throw py::value_error("max_segments must be an integer between 1 and " + std::to_string(cap) + "; got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  int overflow = 0;
  const long n = PyLong_AsLongAndOverflow(py::reinterpret_steal<py::object>(PyNumber_Index(obj.ptr())).ptr(), &overflow);
  if (overflow) throw py::value_error("max_segments must be between 1 and " + std::to_string(cap) + "; got a huge integer");
  if (n < 1 || n > cap)
    throw py::value_error("max_segments must be between 1 and " + std::to_string(cap) +
                          (cap < ffplan::kMaxSegments ? " for the offset mount (r0 > 0)" : "") + "; got " + std::to_string(n));
  return static_cast<int>(n);
}

// The same call on either kind of maneuver (F returns a py::object or another common type).
template <class F>
auto visit(const ManeuverPy& m, F&& f) {
  return m.cm ? f(*m.cm) : f(*m.gen);
}

template <class MT>
py::array_t<double> waypoints_numpy(const MT& m) {
  py::array_t<double> out(std::vector<py::ssize_t>{m.n + 1, 3});
  for (int i = 0; i <= m.n; ++i) {
    const V3 w = m.waypoint(i);
    for (int j = 0; j < 3; ++j) out.mutable_data()[3 * i + j] = w(j);
  }
  return out;
}

// Per segment, the bound that sets its duration (None without limits).
template <class MT>
py::object active_list(const MT& m) {
  if (!m.has_limits) return py::none();
  py::list l;
  for (int i = 0; i < m.n; ++i) l.append(py::cast(active_py(m.limits, m.active[i], m.t_active[i], m.t_active[i], m.usage[i])));
  return l;
}

ManeuverResult plan_maneuver_py(const Params& p, ArrayLike theta_in_obj, ArrayLike theta_fin_obj, OptRanges q_range_obj,
                                Int max_segments_obj, OptFloat T_obj, bool wrap, OptLimits limits_obj) {
  ffplan::ManeuverRequest<double> rq;
  rq.theta_in = vec3_arg(theta_in_obj, "theta_in");
  rq.theta_fin = vec3_arg(theta_fin_obj, "theta_fin");
  q_range_arg(q_range_obj, rq);
  const bool cm = cm_mount(p);
  rq.max_segments = max_segments_arg(max_segments_obj, cm ? ffplan::kMaxSegments : ffplan::kMaxGeneralSegments);
  rq.wrap = wrap;
  if (!T_obj.is_none()) {
    rq.T = scalar_arg(T_obj, "T");
    if (!(rq.T > 0))
      throw py::value_error("T must be None (the example's pace, or the minimum durations under limits) or a total "
                            "duration > 0 s; got " + fmt(rq.T));
  }
  if (!limits_obj.is_none()) {
    if (!py::isinstance<LimitsD>(limits_obj))
      throw py::type_error("limits must be an ffplan.Limits or None; got " +
                           std::string(py::str(py::type::of(limits_obj).attr("__name__"))));
    rq.use_limits = true;
    rq.limits = limits_obj.cast<LimitsD>();
  }
  ffplan::ManeuverReport<double> rep;
  ffplan::Status st;
  ManeuverPy out;
  {
    py::gil_scoped_release release;
    const auto model = ffplan::make_model(p);
    if (!model) {
      st = model.status;
    } else if (cm) {
      const auto r = ffplan::plan_maneuver(model.value, rq, &rep);
      st = r.status;
      if (r) out.cm = std::make_shared<const ManeuverD>(r.value);
    } else {
      auto g = std::make_shared<GeneralManeuverD>();  // about 56 kB: on the heap, not the stack
      st = ffplan::plan_maneuver_general(model.value, rq, *g, &rep);
      if (st) out.gen = g;
    }
  }
  if (!st) {
    std::string msg = st.message;
    if (st.code == ErrorCode::SegmentBudget || st.code == ErrorCode::JointRangeViolated)
      msg += " (lower bound: " + std::to_string(rep.lower_bound_segments) + " segments; max_segments = " +
             std::to_string(rq.max_segments) + ")";
    if (st.code == ErrorCode::GoalOutsideJointRange || st.code == ErrorCode::LimitsInvalid) {
      const int j = st.index;
      if (j == 0 || j == 1) {
        const V2 qa = ffplan::relative_angles(rq.theta_in), qb = ffplan::relative_angles(rq.theta_fin);
        double lo = rq.q_lo(j), hi = rq.q_hi(j);
        if (rq.use_limits) {
          lo = std::max(lo, rq.limits.q_lo(j));
          hi = std::min(hi, rq.limits.q_hi(j));
        }
        msg += " (q" + std::to_string(j + 1) + " range [" + fmt(lo) + ", " + fmt(hi) + "] rad; start q" +
               std::to_string(j + 1) + " = " + fmt(qa(j)) + ", goal q" + std::to_string(j + 1) + " = " + fmt(qb(j)) + " rad)";
      }
    }
    raise_status(g_planning_error, st, msg, &p);
  }
  out.recipe = py::make_tuple(p, to_numpy(rq.theta_in), to_numpy(rq.theta_fin), q_range_obj, rq.max_segments, T_obj, wrap,
                              limits_obj);
  return py::cast(std::move(out));
}

// A RetimedManeuver: the re-timed segments and how to make them again (pickling).
struct RetimedManeuverPy {
  std::shared_ptr<const RetimedCmD> cm;
  std::shared_ptr<const RetimedGenD> gen;
  py::object source;  // the Maneuver
  LimitsD limits;
  std::string method;
  int n_knots = ffplan::kMaxToppKnots;
  double window = 0;
};

template <class F>
auto visit(const RetimedManeuverPy& m, F&& f) {
  return m.cm ? f(*m.cm) : f(*m.gen);
}

// Every segment of one kind of maneuver re-timed; raises with the failing segment named.
template <class PlanT>
std::shared_ptr<const ffplan::RetimedManeuver<PlanT>> retime_kind(const ffplan::ManeuverOf<PlanT>& m, const LimitsD& L,
                                                                  ffplan::TimingMethod tm, int n_knots, double window) {
  auto out = std::make_shared<ffplan::RetimedManeuver<PlanT>>();  // about 57 kB per segment: on the heap
  ffplan::RangeViolation<double> where;
  int seg = -1;
  ffplan::Status st;
  {
    py::gil_scoped_release release;
    const auto ws = std::make_unique<ffplan::ToppWorkspace<double>>();
    st = ffplan::retime_maneuver(m, L, tm, *ws, *out, n_knots, window, &where, &seg);
  }
  if (!st) {
    std::string msg = limits_message(st, &where);
    if (seg >= 0) msg += " (segment " + std::to_string(seg) + " of the maneuver)";
    raise_status(error_type(st.code), st, msg);
  }
  return out;
}

RetimedManeuverPy make_retimed(py::object source, const LimitsD& L, const std::string& method, int n_knots,
                               double window) {
  const ManeuverPy& m = source.cast<const ManeuverPy&>();
  const ffplan::TimingMethod tm = method == "quintic" ? ffplan::TimingMethod::Quintic
                                  : method == "smooth" ? ffplan::TimingMethod::Smooth
                                                       : ffplan::TimingMethod::TimeOptimal;
  RetimedManeuverPy r;
  if (m.cm) r.cm = retime_kind(*m.cm, L, tm, n_knots, window);
  else r.gen = retime_kind(*m.gen, L, tm, n_knots, window);
  r.source = source;
  r.limits = L;
  r.method = method;
  r.n_knots = n_knots;
  r.window = window;
  return r;
}

template <class MT>
py::object verify_with(const MT& mv, double rtol, double atol, int n_check, long max_steps) {
  ffplan::Result<ffplan::AttitudeCheck> r;
  const ffplan::VerifyOptions o = verify_options(rtol, atol, n_check, max_steps);
  {
    py::gil_scoped_release release;
    r = ffplan::verify_attitude(mv, o);
  }
  return py::cast(value_or_interrupt(r));
}

template <class MT>
py::object simulate_with(const MT& mv, const Params& true_params, double rtol, double atol, int n_out, bool full_model,
                         long max_steps, py::object theta_start) {
  ffplan::Result<ffplan::Simulation> r;
  const ffplan::SimOptions o = sim_options(rtol, atol, n_out, full_model, max_steps, theta_start);
  {
    py::gil_scoped_release release;
    r = ffplan::simulate(mv, true_params, o);
  }
  return py::cast(simulation_py(value_or_interrupt(r)));
}

// The methods a plan-like maneuver class shares (Maneuver and RetimedManeuver).
template <class Holder, class Cls>
void plan_like(Cls& c) {
  c.def_property_readonly("waypoints", [](const Holder& h) { return visit(h, [](const auto& m) { return waypoints_numpy(m); }); },
                          "configurations (theta0, theta1, theta2), rad, shape (k + 1, 3): the start, the k - 1\n"
                          "intermediate waypoints and the end (the goal, plus 2 pi turns in attitude with wrap)")
      .def_property_readonly("segment_times", [](const Holder& h) {
             return visit(h, [](const auto& m) { return to_numpy(m.t0, m.n + 1); }); },
           "start time of each segment and the end time T, s, shape (k + 1,)")
      .def_property_readonly("T", [](const Holder& h) { return visit(h, [](const auto& m) { return m.T; }); },
                             "total duration, s")
      .def_property_readonly("theta_in", [](const Holder& h) {
             return visit(h, [](const auto& m) { return to_numpy(m.theta_in); }); }, "start angles, rad (3,)")
      .def_property_readonly("theta_fin", [](const Holder& h) {
             return visit(h, [](const auto& m) { return to_numpy(m.theta_fin); }); },
           "end angles, rad (3,): the goal + 2 pi turns (1, 1, 1)")
      .def_property_readonly("turns", [](const Holder& h) { return visit(h, [](const auto& m) { return m.turns; }); },
                             "whole turns k added to the goal (theta_fin = goal + 2 pi k (1, 1, 1)); 0 with wrap=False")
      .def_property_readonly("lower_bound_segments", [](const Holder& h) {
             return visit(h, [](const auto& m) { return m.lower_bound_segments; }); },
           "no maneuver within the joint ranges has fewer segments (CM mount: any waypoints, any shape of u(w);\n"
           "offset mount: any waypoints, segments of the general-mount planner); see docs/maneuver.md")
      .def_property_readonly("params", [](const Holder& h) { return visit(h, [](const auto& m) { return m.params; }); },
                             "the SystemParams planned for")
      .def_property_readonly("mount", [](const Holder& h) { return std::string(h.cm ? "cm" : "offset"); },
                             "'cm' (r0 = 0: segments of the CM planner) or 'offset' (r0 > 0: general-mount segments)")
      .def_property_readonly("active", [](const Holder& h) { return visit(h, [](const auto& m) { return active_list(m); }); },
                             "per segment, the ActiveBound that sets its duration under the limits (maneuver times;\n"
                             "usage 1 at the minimum duration), or None when the maneuver was not timed under limits")
      .def("sample", [](const Holder& h, ArrayLike t) {
             return visit(h, [&](const auto& m) { return sample_plan(m, t); }); }, "t"_a,
           "The state at times t.\n\n"
           "Parameters\n----------\nt : float or numpy.ndarray\n    Times, s (scalar or shape (N,)); clamped to [0, T].\n\n"
           "Returns\n-------\nTrajectory\n    The fields of Plan.sample (theta, theta_dot, theta_ddot, q, q_dot, q_ddot, tau,\n"
           "    u, v, w, h), each segment's own state (torques by Eq. 1); at rest at every junction.")
      .def("__len__", [](const Holder& h) { return visit(h, [](const auto& m) { return m.n; }); })
      .def("_verify_with", [](const Holder& h, double rtol, double atol, int n_check, long max_steps) {
             return visit(h, [&](const auto& m) { return verify_with(m, rtol, atol, n_check, max_steps); });
           }, "rtol"_a, "atol"_a, "n_check"_a, "max_steps"_a, "verify_attitude() for this maneuver (the core's template)")
      .def("_simulate_with", [](const Holder& h, const Params& true_params, double rtol, double atol, int n_out,
                                bool full_model, long max_steps, py::object theta_start) {
             return visit(h, [&](const auto& m) {
               return simulate_with(m, true_params, rtol, atol, n_out, full_model, max_steps, theta_start); });
           }, "true_params"_a, "rtol"_a, "atol"_a, "n_out"_a, "full_model"_a, "max_steps"_a, "theta_start"_a,
           "simulate() for this maneuver (the core's template)");
}

}  // namespace

py::object retime_maneuver_py(const ManeuverPy& m, const ffplan::Limits<double>& L, const std::string& method,
                              int n_knots, double window) {
  return py::cast(make_retimed(py::cast(m), L, method, n_knots, window));
}

void bind_maneuver(py::module_& m) {
  py::class_<ManeuverPy> man(m, "Maneuver",
                             "A maneuver of several rest-to-rest segments, made by plan_maneuver(): each segment a plan\n"
                             "of the single planner of its mount (r0 = 0: a Plan, the paper's quartic, Eqs. 17, 28-31;\n"
                             "r0 > 0: a GeneralPlan of the general-mount analytic planner), each starting where the\n"
                             "previous one ends, at rest at every junction. Duration T = sum of the segments' T.");
  plan_like<ManeuverPy>(man);
  man.def_property_readonly("segments", [](const ManeuverPy& h) {
        py::list l;
        if (h.cm)
          for (int i = 0; i < h.cm->n; ++i) l.append(py::cast(h.cm->seg[i]));
        else
          for (int i = 0; i < h.gen->n; ++i) l.append(py::cast(GeneralPlanPy(h.gen->seg[i])));
        return l; }, "the segments, a list of Plan (r0 = 0) or GeneralPlan (r0 > 0)")
      .def_property_readonly("margin", [](const ManeuverPy& h) { return visit(h, [](const auto& mv) { return mv.margin(); }); },
                             "smallest min(1 - |h|) over the segments (Eq. 27; the v-annulus form for r0 > 0)")
      .def_property_readonly("limits", [](const ManeuverPy& h) {
             return visit(h, [](const auto& mv) { return mv.has_limits ? py::cast(mv.limits) : py::object(py::none()); }); },
           "the Limits the segments were timed under (plan_maneuver(..., limits=...)), or None")
      .def(py::pickle([](const ManeuverPy& h) { return h.recipe; },
                      [](const py::tuple& t) {
                        if (t.size() != 8) throw py::value_error("Maneuver: bad pickle state");
                        return plan_maneuver_py(t[0].cast<Params>(), t[1], t[2], t[3], t[4], t[5], t[6].cast<bool>(), t[7])
                            .cast<ManeuverPy>();
                      }))
      .def("__repr__", [](const ManeuverPy& h) {
        return visit(h, [&](const auto& mv) {
          return "Maneuver(mount='" + std::string(h.cm ? "cm" : "offset") + "', segments=" + std::to_string(mv.n) +
                 ", T=" + fmt(mv.T) + ", theta_in=" + tuple_str(mv.theta_in) + ", theta_fin=" + tuple_str(mv.theta_fin) +
                 ", turns=" + std::to_string(mv.turns) + ", lower_bound_segments=" +
                 std::to_string(mv.lower_bound_segments) + ", margin=" + fmt(mv.margin()) + ")";
        });
      });

  py::class_<RetimedManeuverPy> rm(m, "RetimedManeuver",
                                   "A maneuver whose segments have been re-timed under limits (made by retime()): the same\n"
                                   "paths, waypoints and final attitude (the momentum constraint does not involve time),\n"
                                   "each segment rest-to-rest with the method's law. Plan-like: T, theta_in, theta_fin,\n"
                                   "params, sample(t); verify_attitude and simulate accept it.");
  plan_like<RetimedManeuverPy>(rm);
  rm.def_property_readonly("method", [](const RetimedManeuverPy& r) { return r.method; },
                           "'time_optimal', 'smooth' or 'quintic'")
      .def_property_readonly("limits", [](const RetimedManeuverPy& r) { return r.limits; }, "the Limits it respects")
      .def_property_readonly("maneuver", [](const RetimedManeuverPy& r) { return r.source; },
                             "the Maneuver re-timed (its paths)")
      .def_property_readonly("segment_durations", [](const RetimedManeuverPy& r) {
             return visit(r, [](const auto& mv) {
               py::array_t<double> out(mv.n);
               for (int i = 0; i < mv.n; ++i) out.mutable_data()[i] = mv.seg[i].T;
               return out; }); },
           "duration of each segment, s, shape (k,)")
      .def(py::pickle(
          [](const RetimedManeuverPy& r) { return py::make_tuple(r.source, r.limits, r.method, r.n_knots, r.window); },
          [](const py::tuple& t) {
            if (t.size() != 5) throw py::value_error("RetimedManeuver: bad pickle state");
            return make_retimed(t[0], t[1].cast<LimitsD>(), t[2].cast<std::string>(), t[3].cast<int>(), t[4].cast<double>());
          }))
      .def("__repr__", [](const RetimedManeuverPy& r) {
        return visit(r, [&](const auto& mv) {
          return "RetimedManeuver(method='" + r.method + "', segments=" + std::to_string(mv.n) + ", T=" + fmt(mv.T, "%.9g") +
                 ", maneuver T=" + fmt(r.source.attr("T").cast<double>(), "%.9g") + ")";
        });
      });

  m.def("plan_maneuver", &plan_maneuver_py, "params"_a, "theta_in"_a, "theta_fin"_a, py::kw_only(),
        "q_range"_a = py::none(), "max_segments"_a = 4, "T"_a = py::none(), "wrap"_a = true, "limits"_a = py::none(),
        "Plans a maneuver of the fewest rest-to-rest segments from theta_in to theta_fin.\n\n"
        "Any final attitude, with the joints ending exactly at the goal's q, within the joint ranges. Per segment the\n"
        "attitude change lies in a set that does not depend on the attitude at its start (Eq. 25a with du + v dw = 0,\n"
        "Eq. 7; for r0 > 0 by rotation invariance), so the sets of chained segments add. r0 = 0: each segment is the\n"
        "paper's quartic (Eqs. 28-31) with b4 by maximum margin inside the band of h allowed by the q2 range;\n"
        "waypoints on a grid by dynamic programming, then refined towards short joint travel. r0 > 0: each segment a\n"
        "plan of the general-mount analytic planner, waypoint poses on a grid, exact v-domain sets, fold / sheet\n"
        "conditions screened and checked by planning, at most 4 segments. Among maneuvers with the fewest segments,\n"
        "larger margin and then shorter joint travel are preferred. docs/maneuver.md says what is exact.\n\n"
        "Parameters\n----------\n"
        "params : SystemParams\n    The robot (r0 = 0 or r0 > 0).\n"
        "theta_in, theta_fin : array_like, shape (3,)\n    Start and goal, absolute angles (theta0, theta1, theta2), rad.\n"
        "q_range : array_like, shape (2, 2), optional\n    ((q1_lo, q1_hi), (q2_lo, q2_hi)), rad (+-inf for no bound). r0 = 0:\n"
        "    q2 held exactly (a range of h), q1 = theta1 - theta0 checked densely; r0 > 0: both checked densely.\n"
        "    With limits, the limits' ranges hold as well (the intersection); None: the limits' ranges only.\n"
        "max_segments : int, default 4\n    1 to 8 (r0 = 0), 1 to 4 (r0 > 0).\n"
        "T : float, optional\n    None: each segment at the paper example's pace (10 s for |dq1| + |dq2| = 80 deg), or,\n"
        "    with limits, its minimum quintic duration under them. A float is the total: split in proportion to\n"
        "    joint travel, or, with limits, to the minimum durations (it must be at least their sum).\n"
        "wrap : bool, default True\n    The goal's attitude counts modulo 2 pi (theta_fin + 2 pi k (1, 1, 1)); False asks\n"
        "    for the exact theta_fin.\n"
        "limits : Limits, optional\n    Time every segment under these bounds (torque, rate, acceleration; Eq. 1).\n\n"
        "Returns\n-------\nManeuver\n    With .segments, .waypoints, .T, .sample(t), .lower_bound_segments and, with\n"
        "    limits, .active (per segment the bound that sets its duration).\n\n"
        "Raises\n------\nPlanningError\n    SegmentBudget (no maneuver within max_segments; the message gives the lower\n"
        "    bound), GoalOutsideJointRange, DifferentBranches (start and goal on different branches of the inverse),\n"
        "    JointRangeViolated, DurationInvalid (T below the sum of the minimum durations), LimitsInvalid, and the\n"
        "    input errors of plan().\n"
        "ValueError\n    Bad max_segments, T or q_range.\n"
        "TypeError\n    limits is not a Limits.");
}

}  // namespace ffplan_py
