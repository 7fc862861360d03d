// ffplan._core: actuator and joint limits and time laws (ffplan/limits.hpp, ffplan/time_optimal.hpp).
// Limits, ActiveBound, MinimumDuration, RetimedPlan, minimum_duration() and retime(). The physics and the
// algorithms are in the core; this file converts arguments and results and formats error messages.
//
// For the lead (until the bindings are split and share a conversion header):
//  - GeneralPlan inputs: retime_any() / minimum_duration_any() take a Plan only; a GeneralPlan branch needs
//    the C++ GeneralPlan of the Python object (GeneralPlanPy::pl) and is otherwise the same template.
//  - verify_attitude / simulate reach a RetimedPlan through its _verify_with / _simulate_with methods
//    (the core templates accept ffplan::RetimedPlan unchanged).
#include "bind_limits.hpp"
#include "convert.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <ffplan/ffplan.hpp>
#include <ffplan/limits.hpp>
#include <ffplan/simulate.hpp>
#include <ffplan/time_optimal.hpp>
#include <ffplan/verify.hpp>

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

using Params = ffplan::SystemParams<double>;
using PlanD = ffplan::Plan<double>;
using LimitsD = ffplan::Limits<double>;
using V2 = ffplan::Vector2<double>;
using V3 = ffplan::Vector3<double>;
using RetimedD = ffplan::RetimedPlan<PlanD>;
using ffplan::ErrorCode;

const double kInf = std::numeric_limits<double>::infinity();

using ffplan_py::fmt;  // convert.hpp

std::string type_name(py::handle obj) { return py::str(py::type::of(obj).attr("__name__")); }

const char* joint_q(int j) { return j == 0 ? "q1" : "q2"; }

}  // namespace

namespace ffplan_py {
std::string limits_message(const ffplan::Status& st, const ffplan::RangeViolation<double>* where) {
  std::string msg = st.message;
  if (st.code == ErrorCode::JointRangeViolated && where && where->joint >= 0) {
    const double deg = 180.0 / ffplan::pi<double>();
    msg += "; " + std::string(joint_q(where->joint)) + " = " + fmt(where->value, "%.6g") + " rad (" +
           fmt(where->value * deg, "%.4g") + " deg) at t = " + fmt(where->t, "%.6g") + " s of the given plan (s = " +
           fmt(where->s, "%.4g") + ") is " + (where->above ? "above its upper" : "below its lower") + " bound " +
           fmt(where->bound, "%.6g") + " rad";
  }
  return msg;
}
}  // namespace ffplan_py

namespace {

using ffplan_py::ActiveBoundPy;
using ffplan_py::active_py;

// convert.hpp's raise_status with the exception type of the code (PlanningError for Infeasible, FfplanError
// otherwise) and the joint-range details in the message.
[[noreturn]] void raise_limits(const ffplan::Status& st, const ffplan::RangeViolation<double>* where = nullptr) {
  ffplan_py::raise_status(ffplan_py::error_type(st.code), st, ffplan_py::limits_message(st, where));
}

// ---------------------------------------------------------------------------------------------
// Limits
// ---------------------------------------------------------------------------------------------
// A pair of real numbers (joint 1, joint 2); ValueError naming the argument otherwise.
V2 pair_arg(py::handle obj, const std::string& name) {
  const std::string expected = name + " must be a pair (joint 1, joint 2) of real numbers";
  py::array a = py::array::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::value_error(expected + "; got " + type_name(obj));
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(expected + "; got " +
                          (py::isinstance<py::array>(obj) ? "dtype " + std::string(py::str(a.dtype())) : type_name(obj)));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (d.ndim() != 1 || d.shape(0) != 2) throw py::value_error(expected + "; got " + std::to_string(d.size()) + " values");
  return V2(d.data()[0], d.data()[1]);
}

// Checks the assembled limits in the core; LimitsInvalid quotes the offending value.
void check_limits(const LimitsD& L) {
  double bad = 0;
  const ffplan::Status st = L.validate(&bad);
  if (!st) ffplan_py::raise_status(ffplan_py::error_type(st.code), st, std::string(st.message) + "; got " + fmt(bad, "%.6g"));
}

LimitsD make_limits(py::object tau_max, py::object q_dot_max, py::object q_ddot_max, py::object q_range) {
  LimitsD L;
  L.tau_max = pair_arg(tau_max, "tau_max");
  L.q_dot_max = pair_arg(q_dot_max, "q_dot_max");
  if (!q_ddot_max.is_none()) L.q_ddot_max = pair_arg(q_ddot_max, "q_ddot_max");
  if (!q_range.is_none()) {
    const std::string expected =
        "q_range must be None or a pair of (lo, hi) ranges for q1, q2 (each a pair of numbers or None), rad";
    if (!py::isinstance<py::sequence>(q_range) || py::isinstance<py::str>(q_range) || py::len(q_range) != 2)
      throw py::value_error(expected + "; got " + type_name(q_range));
    const py::sequence seq = q_range.cast<py::sequence>();
    for (int j = 0; j < 2; ++j) {
      const py::object r = seq[j];
      if (r.is_none()) continue;
      const V2 lh = pair_arg(r, std::string("q_range[") + std::to_string(j) + "]");
      L.q_lo(j) = lh(0);
      L.q_hi(j) = lh(1);
    }
  }
  check_limits(L);
  return L;
}

py::object pair_or_none(const V2& v, double none_value) {
  if (v(0) == none_value && v(1) == none_value) return py::none();
  return py::make_tuple(v(0), v(1));
}

py::object q_range_of(const LimitsD& L) {
  if (!L.has_range(0) && !L.has_range(1)) return py::none();
  py::list out;
  for (int j = 0; j < 2; ++j)
    out.append(L.has_range(j) ? py::object(py::make_tuple(L.q_lo(j), L.q_hi(j))) : py::object(py::none()));
  return py::tuple(out);
}

std::string limits_repr(const LimitsD& L) {
  auto pair = [](const V2& v) { return "(" + fmt(v(0)) + ", " + fmt(v(1)) + ")"; };
  std::string s = "Limits(tau_max=" + pair(L.tau_max) + ", q_dot_max=" + pair(L.q_dot_max);
  if (L.has_q_ddot_bound(0) || L.has_q_ddot_bound(1)) s += ", q_ddot_max=" + pair(L.q_ddot_max);
  if (L.has_range(0) || L.has_range(1)) s += ", q_range=" + std::string(py::str(q_range_of(L)));
  return s + ")";
}

bool same_limits(const LimitsD& a, const LimitsD& b) {
  return a.tau_max == b.tau_max && a.q_dot_max == b.q_dot_max && a.q_ddot_max == b.q_ddot_max && a.q_lo == b.q_lo &&
         a.q_hi == b.q_hi;
}

// ---------------------------------------------------------------------------------------------
// Reports
// ---------------------------------------------------------------------------------------------
double bound_of(const LimitsD& L, ffplan::ActiveBound a) {
  switch (a.kind) {
    case ffplan::BoundKind::Torque: return L.tau_max(a.joint);
    case ffplan::BoundKind::Rate: return L.q_dot_max(a.joint);
    case ffplan::BoundKind::Acceleration: return L.q_ddot_max(a.joint);
    default: return kInf;
  }
}

}  // namespace

ActiveBoundPy ffplan_py::active_py(const LimitsD& L, ffplan::ActiveBound a, double t0, double t1, double usage) {
  return ActiveBoundPy{ffplan::to_string(a.kind), a.joint, bound_of(L, a), t0, t1, usage};
}

namespace {

std::string active_repr(const ActiveBoundPy& a) {
  static const char* sym[3][2] = {{"tau_1", "tau_2"}, {"q1_dot", "q2_dot"}, {"q1_ddot", "q2_ddot"}};
  const int k = a.kind == "torque" ? 0 : (a.kind == "rate" ? 1 : 2);
  std::string s = "ActiveBound(|" + std::string(sym[k][a.joint]) + "| <= " + fmt(a.bound) + ", ";
  s += a.t_start == a.t_end ? "t=" + fmt(a.t_start) : "t=[" + fmt(a.t_start) + ", " + fmt(a.t_end) + "]";
  return s + ", usage=" + fmt(a.usage, "%.9g") + ")";
}

struct MinimumDurationPy {
  double T = 0;
  ActiveBoundPy active;
  PlanD plan;
  py::dict usage;
};

/// A RetimedPlan with what is needed to rebuild it (pickling): the input plan, the limits and options.
struct RetimedPy {
  std::shared_ptr<const RetimedD> r;
  PlanD input;
  LimitsD limits;
  std::string method;
  int n_knots = ffplan::kMaxToppKnots;
  double window = 0;  // as requested (0: default)
};

const PlanD& plan_arg(py::handle obj) {
  if (!py::isinstance<PlanD>(obj))
    throw py::type_error("plan must be a Plan (made by ffplan.plan() for r0 = 0) or a Maneuver (ffplan.plan_maneuver()); got " +
                         type_name(obj));
  return obj.cast<const PlanD&>();
}

MinimumDurationPy minimum_duration_any(ffplan_py::PlanArg plan_obj, const LimitsD& L) {
  const PlanD& pl = plan_arg(plan_obj);
  ffplan::RangeViolation<double> where;
  ffplan::Result<ffplan::MinimumDuration<PlanD>> r;
  {
    py::gil_scoped_release release;
    r = ffplan::minimum_duration(pl, L, &where);
  }
  if (!r) raise_limits(r.status, &where);
  const auto& md = r.value;
  MinimumDurationPy out;
  out.T = md.T;
  out.active = active_py(L, md.active, md.t_active, md.t_active, 1.0);
  out.plan = md.plan;
  out.usage["tau"] = py::make_tuple(md.usage_tau(0), md.usage_tau(1));
  out.usage["q_dot"] = py::make_tuple(md.usage_rate(0), md.usage_rate(1));
  out.usage["q_ddot"] = py::make_tuple(md.usage_acc(0), md.usage_acc(1));
  return out;
}

RetimedPy retime_plan(const PlanD& pl, const LimitsD& L, const std::string& method, int n_knots, double window) {
  if (method != "time_optimal" && method != "smooth" && method != "quintic")
    throw py::value_error("method must be 'time_optimal', 'smooth' or 'quintic'; got '" + method + "'");
  auto out = std::make_shared<RetimedD>();
  ffplan::RangeViolation<double> where;
  ffplan::Status st;
  {
    py::gil_scoped_release release;
    if (method == "quintic") {
      st = ffplan::retime_quintic(pl, L, *out, &where);
    } else {
      const auto ws = std::make_unique<ffplan::ToppWorkspace<double>>();
      st = method == "smooth" ? ffplan::retime_smooth(pl, L, *ws, *out, window, n_knots, &where)
                              : ffplan::retime_time_optimal(pl, L, *ws, *out, n_knots, &where);
    }
  }
  if (!st) raise_limits(st, &where);
  return RetimedPy{out, pl, L, method, n_knots, window};
}

ffplan_py::RetimeResult retime_any(ffplan_py::PlanOrManeuver plan_obj, const LimitsD& L, const std::string& method,
                                   int n_knots, ffplan_py::OptFloat window_obj) {
  const bool maneuver = py::isinstance<ffplan_py::ManeuverPy>(plan_obj);
  if (!maneuver) plan_arg(plan_obj);
  if (method != "time_optimal" && method != "smooth" && method != "quintic")
    throw py::value_error("method must be 'time_optimal', 'smooth' or 'quintic'; got '" + method + "'");
  double window = 0;
  if (!window_obj.is_none()) {
    if (method != "smooth") throw py::value_error("window applies to method='smooth' only");
    window = window_obj.cast<double>();
    if (!std::isfinite(window) || !(window > 0))
      throw py::value_error("window (the smoothing window, s) must be finite and > 0, or None; got " + fmt(window));
  }
  if (n_knots < 2 || n_knots > ffplan::kMaxToppKnots)
    throw py::value_error("n_knots must be in [2, " + std::to_string(ffplan::kMaxToppKnots) + "]; got " +
                          std::to_string(n_knots));
  if (maneuver) return ffplan_py::retime_maneuver_py(plan_obj.cast<const ffplan_py::ManeuverPy&>(), L, method, n_knots, window);
  return py::cast(retime_plan(plan_arg(plan_obj), L, method, n_knots, window));
}

// Consecutive intervals with the same nearest bound, as spans (TimeOptimal); the limiting bound otherwise.
py::list active_spans(const RetimedPy& R) {
  const auto& law = R.r->law;
  py::list out;
  if (law.method != ffplan::TimingMethod::TimeOptimal) {
    out.append(active_py(R.limits, law.limiting, law.t_limiting, law.t_limiting, 1.0));
    return out;
  }
  const double k = law.stretch;
  int i0 = 0;
  double peak = law.usage[0];
  for (int i = 1; i <= law.n - 1; ++i) {
    const bool end = i == law.n - 1;
    const bool same = !end && law.active[i].kind == law.active[i0].kind && law.active[i].joint == law.active[i0].joint;
    if (same) {
      peak = std::max(peak, law.usage[i]);
      continue;
    }
    out.append(active_py(R.limits, law.active[i0], k * law.t[i0], k * law.t[i], peak));
    if (!end) {
      i0 = i;
      peak = law.usage[i];
    }
  }
  return out;
}

// Scalars or 1-D arrays of finite values.
py::array_t<double> values_arg(py::handle obj, const char* name) {
  py::array a = py::array::ensure(obj);
  if (!a || (a.dtype().kind() != 'f' && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')) {
    PyErr_Clear();
    throw py::value_error(std::string(name) + " must be a real number or a 1-D array of them; got " + type_name(obj));
  }
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (d.ndim() > 1) throw py::value_error(std::string(name) + " must be a scalar or have shape (N,)");
  for (py::ssize_t i = 0; i < d.size(); ++i)
    if (!std::isfinite(d.data()[i])) ffplan_py::raise_core(ffplan_py::g_ffplan_error, ErrorCode::TimeNotFinite, std::string(name) + " must be finite");
  return d;
}

py::array_t<double> out_array(bool scalar, py::ssize_t n, std::vector<py::ssize_t> tail) {
  std::vector<py::ssize_t> shape;
  if (!scalar) shape.push_back(n);
  shape.insert(shape.end(), tail.begin(), tail.end());
  return py::array_t<double>(shape);
}

/// Temporary: the fields of Trajectory (see the note at the top).
ffplan_py::Trajectory sample_retimed(const RetimedPy& R, ffplan_py::ArrayLike t_obj) { return ffplan_py::sample_plan(*R.r, t_obj); }

template <class F>
py::array_t<double> map_values(py::object x_obj, const char* name, F f) {
  const auto x = values_arg(x_obj, name);
  auto out = out_array(x.ndim() == 0, x.size(), {});
  for (py::ssize_t i = 0; i < x.size(); ++i) out.mutable_data()[i] = f(x.data()[i]);
  return out;
}

py::array_t<double> law_array(const RetimedPy& /*R*/, const double* x, int n, double scale) {
  py::array_t<double> out(n);
  for (int i = 0; i < n; ++i) out.mutable_data()[i] = x[i] * scale;
  return out;
}

py::tuple plan_recipe(const PlanD& p) {
  std::vector<double> shape(p.shape, p.shape + p.n_shape);
  return py::make_tuple(p.params, py::make_tuple(p.theta_in(0), p.theta_in(1), p.theta_in(2)),
                        py::make_tuple(p.theta_fin(0), p.theta_fin(1), p.theta_fin(2)), p.T, shape);
}

PlanD plan_from_recipe(const py::tuple& t) {
  const Params params = t[0].cast<Params>();
  const auto a = t[1].cast<std::vector<double>>(), b = t[2].cast<std::vector<double>>();
  const auto shape = t[4].cast<std::vector<double>>();
  if (a.size() != 3 || b.size() != 3 || shape.empty()) throw py::value_error("RetimedPlan pickle state is malformed");
  const auto r = ffplan::plan_with_shape(params, V3(a[0], a[1], a[2]), V3(b[0], b[1], b[2]), t[3].cast<double>(),
                                         shape.data(), static_cast<int>(shape.size()));
  if (!r) raise_limits(r.status);
  return r.value;
}

std::string retimed_repr(const RetimedPy& R) {
  const auto& law = R.r->law;
  std::string s = "RetimedPlan(method='" + R.method + "', T=" + fmt(R.r->T, "%.9g");
  if (law.method != ffplan::TimingMethod::Quintic) s += ", knots=" + std::to_string(law.n);
  if (law.method == ffplan::TimingMethod::Smooth) s += ", window=" + fmt(law.window);
  const ActiveBoundPy a = active_py(R.limits, law.limiting, law.t_limiting, law.t_limiting, 1.0);
  return s + ", limiting=" + active_repr(a) + ")";
}

}  // namespace

void bind_limits(py::module_& m) {

  py::class_<LimitsD>(m, "Limits",
                      "Actuator and joint limits of the arm (SI units; relative joint angles q1 = theta1 - theta0,\n"
                      "q2 = theta2 - theta1): |tau_j| <= tau_max[j], |q_dot_j| <= q_dot_max[j] (both required, finite\n"
                      "and > 0), |q_ddot_j| <= q_ddot_max[j] (optional; inf: no bound for that joint) and\n"
                      "lo_j <= q_j <= hi_j for q_range = ((lo1, hi1), (lo2, hi2)) (optional; a None entry or +-inf: no\n"
                      "bound). Checked on construction: FfplanError (code LimitsInvalid) naming the field and value.")
      .def(py::init([](ffplan_py::ArrayLike tau_max, ffplan_py::ArrayLike q_dot_max, ffplan_py::OptArrayLike q_ddot_max,
                       ffplan_py::OptRanges q_range) { return make_limits(tau_max, q_dot_max, q_ddot_max, q_range); }),
           "tau_max"_a, "q_dot_max"_a, "q_ddot_max"_a = py::none(), "q_range"_a = py::none(),
           "Bounds on the two joints, checked on construction.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "tau_max : array_like, shape (2,)\n"
           "    Torque bounds |tau_j| <= tau_max[j], N m; finite and > 0.\n"
           "q_dot_max : array_like, shape (2,)\n"
           "    Joint-rate bounds |q_dot_j| <= q_dot_max[j], rad/s; finite and > 0.\n"
           "q_ddot_max : array_like, shape (2,), optional\n"
           "    Joint-acceleration bounds, rad/s^2 (inf: no bound for that joint; None: none).\n"
           "q_range : tuple of (float, float), optional\n"
           "    ((lo1, hi1), (lo2, hi2)): lo_j <= q_j <= hi_j, rad (a None entry or +-inf: no bound; None: none).\n"
           "\n"
           "Raises\n"
           "------\n"
           "FfplanError\n"
           "    LimitsInvalid, naming the field and value.")
      .def_property_readonly("tau_max", [](const LimitsD& L) { return py::make_tuple(L.tau_max(0), L.tau_max(1)); },
                             "torque bounds of joints 1 and 2, N m")
      .def_property_readonly("q_dot_max", [](const LimitsD& L) { return py::make_tuple(L.q_dot_max(0), L.q_dot_max(1)); },
                             "joint-rate bounds, rad/s")
      .def_property_readonly("q_ddot_max", [](const LimitsD& L) { return pair_or_none(L.q_ddot_max, kInf); },
                             "joint-acceleration bounds, rad/s^2 (None: none)")
      .def_property_readonly("q_range", &q_range_of, "((lo1, hi1), (lo2, hi2)) joint-angle ranges, rad (None: none)")
      .def("__eq__", [](const LimitsD& a, py::object b) {
        return py::isinstance<LimitsD>(b) && same_limits(a, b.cast<const LimitsD&>()); })
      .def("__repr__", &limits_repr)
      .def(py::pickle(
          [](const LimitsD& L) {
            return py::make_tuple(py::make_tuple(L.tau_max(0), L.tau_max(1)), py::make_tuple(L.q_dot_max(0), L.q_dot_max(1)),
                                  py::make_tuple(L.q_ddot_max(0), L.q_ddot_max(1)), q_range_of(L));
          },
          [](const py::tuple& t) {
            if (t.size() != 4) throw py::value_error("Limits pickle state must have 4 entries");
            return make_limits(t[0], t[1], t[2], t[3]);
          }));

  py::class_<ActiveBoundPy>(m, "ActiveBound",
                            "A bound that a time law reaches: kind 'torque', 'rate' or 'acceleration' of joint (0 or 1,\n"
                            "the index into tau, q_dot, q_ddot), its limit `bound`, the span [t_start, t_end] (equal for\n"
                            "one instant) and usage = peak value / bound there (1: active).")
      .def_readonly("kind", &ActiveBoundPy::kind, "'torque', 'rate' or 'acceleration'")
      .def_readonly("joint", &ActiveBoundPy::joint, "0 (tau_1, q1) or 1 (tau_2, q2)")
      .def_readonly("bound", &ActiveBoundPy::bound, "the limit, N m, rad/s or rad/s^2")
      .def_readonly("t_start", &ActiveBoundPy::t_start, "start of the span, s")
      .def_readonly("t_end", &ActiveBoundPy::t_end, "end of the span, s")
      .def_readonly("usage", &ActiveBoundPy::usage, "peak |value| / bound over the span")
      .def("__repr__", &active_repr);

  py::class_<MinimumDurationPy>(m, "MinimumDuration",
                                "The shortest quintic timing of a plan's path under Limits (minimum_duration()).")
      .def_readonly("T", &MinimumDurationPy::T, "the shortest duration, s")
      .def_readonly("active", &MinimumDurationPy::active, "the bound that sets T (reached once, at active.t_start)")
      .def_readonly("plan", &MinimumDurationPy::plan, "the same path with duration T (a Plan)")
      .def_readonly("usage", &MinimumDurationPy::usage,
                    "peak |value| / bound at T per kind: {'tau': (j1, j2), 'q_dot': ..., 'q_ddot': ... (0: no bound)}")
      .def("__repr__", [](const MinimumDurationPy& d) {
        return "MinimumDuration(T=" + fmt(d.T, "%.9g") + ", active=" + active_repr(d.active) + ")"; });

  m.def("minimum_duration", &minimum_duration_any, "plan"_a, "limits"_a,
        "The shortest duration T of the quintic law (Eq. 17a) on the plan's path within every bound of limits.\n"
        "\n"
        "In closed form from the scaling laws (rates ~ 1/T, accelerations and Eq. 1 torques ~ 1/T^2) and the\n"
        "plan's peaks (2001 samples, each peak refined by golden section). Joint ranges are a property of the\n"
        "path and are checked first.\n"
        "\n"
        "Parameters\n"
        "----------\n"
        "plan : Plan\n"
        "    The planned path (CM mount).\n"
        "limits : Limits\n"
        "    The actuator limits.\n"
        "\n"
        "Returns\n"
        "-------\n"
        "MinimumDuration\n"
        "    T, the active bound, the re-timed Plan and the usage of every bound.\n"
        "\n"
        "Raises\n"
        "------\n"
        "PlanningError\n"
        "    JointRangeViolated (with the joint, time and value) when the path leaves a joint range.\n"
        "TypeError\n"
        "    When plan is not a Plan.");


  py::class_<RetimedPy>(m, "RetimedPlan",
                        "A plan's geometric path with another time law (made by retime()): the same end points and\n"
                        "final attitude (the momentum constraint does not involve time), rates, accelerations and\n"
                        "torques (Eq. 1) within the limits. method 'time_optimal': TOPP-RA (bang-bang torques);\n"
                        "'smooth': its moving average over `window` s, rescaled (continuous torques); 'quintic': the\n"
                        "minimum-duration quintic (Eq. 17a). Plan-like: T, theta_in, theta_fin, params, sample(t).")
      .def_property_readonly("T", [](const RetimedPy& R) { return R.r->T; }, "duration, s")
      .def_property_readonly("method", [](const RetimedPy& R) { return R.method; }, "'time_optimal', 'smooth' or 'quintic'")
      .def_property_readonly("theta_in", [](const RetimedPy& R) { return py::make_tuple(R.r->theta_in(0), R.r->theta_in(1), R.r->theta_in(2)); },
                             "start angles, rad")
      .def_property_readonly("theta_fin", [](const RetimedPy& R) { return py::make_tuple(R.r->theta_fin(0), R.r->theta_fin(1), R.r->theta_fin(2)); },
                             "goal angles, rad")
      .def_property_readonly("params", [](const RetimedPy& R) { return R.r->params; }, "the SystemParams planned for")
      .def_property_readonly("limits", [](const RetimedPy& R) { return R.limits; }, "the Limits it respects")
      .def_property_readonly("base", [](const RetimedPy& R) { return R.r->base; },
                             "the path as a Plan (for 'quintic': the plan of duration T)")
      .def_property_readonly("active", &active_spans,
                             "time_optimal: per span of consecutive grid intervals, the bound nearest its limit (an\n"
                             "ActiveBound with its usage); otherwise the one bound that sets the duration")
      .def_property_readonly("limiting", [](const RetimedPy& R) {
             const auto& l = R.r->law;
             return active_py(R.limits, l.limiting, l.t_limiting, l.t_limiting, 1.0); },
           "the bound whose peak sets the duration (usage exactly 1 there)")
      .def_property_readonly("stretch", [](const RetimedPy& R) { return R.r->law.stretch; },
                             "time scale applied to the raw law so that its largest usage is 1 (1 for 'quintic')")
      .def_property_readonly("window", [](const RetimedPy& R) { return R.r->law.window; },
                             "smoothing window of 'smooth', raw seconds (0 otherwise)")
      .def_property_readonly("knots", [](const RetimedPy& R) { return law_array(R, R.r->law.s, R.r->law.n, 1.0); },
                             "path parameter s of the grid knots (empty for 'quintic')")
      .def_property_readonly("knot_times", [](const RetimedPy& R) {
             return law_array(R, R.r->law.t, R.r->law.n, R.r->law.stretch); },
           "time of the knots of the time-optimal law, s (for 'smooth': of the law before averaging, stretched)")
      .def_property_readonly("s_dot", [](const RetimedPy& R) {
             return law_array(R, R.r->law.s_d, R.r->law.n, 1.0 / R.r->law.stretch); },
           "ds/dt at the knots of the time-optimal law, 1/s")
      .def_property_readonly("s_ddot", [](const RetimedPy& R) {
             const double k = R.r->law.stretch;
             return law_array(R, R.r->law.s_dd, R.r->law.n > 0 ? R.r->law.n - 1 : 0, 1.0 / (k * k)); },
           "the constant d2s/dt2 on each grid interval of the time-optimal law, 1/s^2")
      .def("_verify_with", [](const RetimedPy& R, double rtol, double atol, int n_check, long max_steps) {
             ffplan::Result<ffplan::AttitudeCheck> r;
             const ffplan::VerifyOptions o = ffplan_py::verify_options(rtol, atol, n_check, max_steps);
             {
               py::gil_scoped_release release;
               r = ffplan::verify_attitude(*R.r, o);
             }
             return ffplan_py::value_or_interrupt(r);
           }, "rtol"_a, "atol"_a, "n_check"_a, "max_steps"_a, "verify_attitude() for a RetimedPlan (the core's template)")
      .def("_simulate_with", [](const RetimedPy& R, const Params& true_params, double rtol, double atol, int n_out,
                                bool full_model, long max_steps, py::object theta_start) {
             ffplan::Result<ffplan::Simulation> r;
             const ffplan::SimOptions o = ffplan_py::sim_options(rtol, atol, n_out, full_model, max_steps, theta_start);
             {
               py::gil_scoped_release release;
               r = ffplan::simulate(*R.r, true_params, o);
             }
             return ffplan_py::simulation_py(ffplan_py::value_or_interrupt(r));
           }, "true_params"_a, "rtol"_a, "atol"_a, "n_out"_a, "full_model"_a, "max_steps"_a, "theta_start"_a,
           "simulate() for a RetimedPlan (the core's template)")
      .def("time_at", [](const RetimedPy& R, ffplan_py::ArrayLike s) {
             return map_values(s, "s", [&](double x) { return ffplan::time_at(R.r->law, x); }); }, "s"_a,
           "The time at which the law reaches the path parameter s.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "s : float or array_like, shape (N,)\n"
           "    Path parameter in [0, 1].\n"
           "\n"
           "Returns\n"
           "-------\n"
           "float or numpy.ndarray, shape (N,)\n"
           "    Times, s.")
      .def("law", [](const RetimedPy& R, ffplan_py::ArrayLike t) {
             auto f = [&](int k) { return map_values(t, "t", [&](double x) {
               const auto p = ffplan::law_at(R.r->law, x);
               return k == 0 ? p.s : (k == 1 ? p.s_t : p.s_tt); }); };
             return py::make_tuple(f(0), f(1), f(2)); }, "t"_a,
           "The time law (s, ds/dt, d2s/dt2) at times t.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "t : float or array_like, shape (N,)\n"
           "    Times, s.\n"
           "\n"
           "Returns\n"
           "-------\n"
           "tuple\n"
           "    (s, ds/dt, d2s/dt2): floats, or (N,) arrays.")
      .def("sample", &sample_retimed, "t"_a,
           "The state at times t: the path at s(t) with the chain rule, torques by Eq. 1.\n"
           "\n"
           "Parameters\n"
           "----------\n"
           "t : float or array_like, shape (N,)\n"
           "    Times, s; clamped to [0, T].\n"
           "\n"
           "Returns\n"
           "-------\n"
           "Trajectory\n"
           "    The fields of Plan.sample (t, theta, theta_dot, theta_ddot, q, q_dot, q_ddot, tau, u, v, w, h).")
      .def("__repr__", &retimed_repr)
      .def(py::pickle(
          [](const RetimedPy& R) {
            return py::make_tuple(plan_recipe(R.input), R.limits, R.method, R.n_knots, R.window);
          },
          [](const py::tuple& t) {
            if (t.size() != 5) throw py::value_error("RetimedPlan pickle state must have 5 entries");
            return retime_plan(plan_from_recipe(t[0].cast<py::tuple>()), t[1].cast<LimitsD>(), t[2].cast<std::string>(),
                               t[3].cast<int>(), t[4].cast<double>());
          }));

  m.def("retime", &retime_any, "plan"_a, "limits"_a, "method"_a = "time_optimal", "n_knots"_a = ffplan::kMaxToppKnots,
        "window"_a = py::none(),
        "The same geometric path with a new time law under `limits`.\n\n"
        "The final attitude does not change: the momentum constraint of Eq. 4 does not involve time.\n"
        "method='time_optimal': the fastest rest-to-rest law by the reachability analysis of TOPP-RA on n_knots knots\n"
        "placed by the rate-limited traversal time; torques of Eq. 1 and accelerations are bang-bang.\n"
        "method='smooth': that law averaged over `window` s and rescaled: continuous torques, bounded jerk, a little\n"
        "slower. method='quintic': the minimum-duration quintic of Eq. 17a (as minimum_duration()). A Maneuver gets\n"
        "every segment re-timed with the method (rest at every junction).\n\n"
        "Parameters\n----------\n"
        "plan : Plan or Maneuver\n    The path to re-time (a Plan of the CM planner, or a Maneuver of either mount).\n"
        "limits : Limits\n    Torque, rate (and acceleration) bounds; joint ranges are checked on the path.\n"
        "method : str, default 'time_optimal'\n    'time_optimal', 'smooth' or 'quintic'.\n"
        "n_knots : int, default 1001\n    Knots of the time-optimal grid (per segment for a Maneuver), 2..1001.\n"
        "window : float, optional\n    Smoothing window of 'smooth', s (None: 5 % of the time-optimal duration).\n\n"
        "Returns\n-------\nRetimedPlan or RetimedManeuver\n    Plan-like (T, sample(t)); verify_attitude and simulate accept it.\n\n"
        "Raises\n------\nPlanningError\n    JointRangeViolated (the path leaves a joint range: joint, time and value; for a\n"
        "    Maneuver also the segment), RetimingStalled.\n"
        "FfplanError\n    LimitsInvalid.\n"
        "ValueError\n    Bad method, n_knots or window.\n"
        "TypeError\n    plan is neither a Plan nor a Maneuver.");

}
