// ffplan._core: the pybind11 module. The physics lives in the C++ headers only; the bind_*.cpp files
// convert numpy arrays to fixed-size Eigen vectors and back (convert.hpp), loop over rows (vectorised
// calls) and turn core Status codes into Python exceptions. Radians and seconds throughout.
#include "convert.hpp"
#include "bind_limits.hpp"

namespace ffplan_py {
void bind_params(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_transform(py::module_& m);
void bind_planner(py::module_& m);
void bind_general_plan(py::module_& m);
void bind_verify(py::module_& m);
void bind_reachability(py::module_& m);
void bind_simulate(py::module_& m);
void bind_maneuver(py::module_& m);
}  // namespace ffplan_py

using namespace ffplan_py;

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "ffplan._core: bindings of the ffplan C++ core (Papadopoulos & Nanos, 'On Configuration Planning for\n"
      "Free-floating Space Robots'). Radians and seconds; numpy arrays in and out.";
  m.attr("__version__") = FFPLAN_VERSION_STRING;

  // 1. errors
  {
    py::list members;
    for (int c = 0; c < ffplan::kErrorCodeCount; ++c) {
      const char* name = ffplan::to_string(static_cast<ErrorCode>(c));
      members.append(py::make_tuple(name, name));
    }
    py::object ec = py::module_::import("enum").attr("StrEnum")("ErrorCode", members, "module"_a = "ffplan");
    ec.attr("__doc__") =
        "Every way an ffplan core call can fail (ffplan::ErrorCode, in the core's order). A str enum: the value is\n"
        "the name, so e.code == 'HOutOfRange' and e.code is ErrorCode.HOutOfRange both hold.";
    g_error_code_enum = ec.release().ptr();
    m.attr("ErrorCode") = py::reinterpret_borrow<py::object>(g_error_code_enum);
    py::list cats;
    for (auto c : {ffplan::ErrorCategory::Input, ffplan::ErrorCategory::Infeasible, ffplan::ErrorCategory::Numerical,
                   ffplan::ErrorCategory::Interrupted})
      cats.append(py::make_tuple(ffplan::to_string(c), ffplan::to_string(c)));
    py::object cat = py::module_::import("enum").attr("StrEnum")("ErrorCategory", cats, "module"_a = "ffplan");
    cat.attr("__doc__") =
        "What kind of failure an ErrorCode is (ffplan::ErrorCategory): Input (fix the call), Infeasible (no plan of\n"
        "the requested kind exists), Numerical (a method failed or ran out of its work budget), Interrupted.";
    g_error_category_enum = cat.release().ptr();
    m.attr("ErrorCategory") = py::reinterpret_borrow<py::object>(g_error_category_enum);
    py::dict cat_of;
    for (int c = 0; c < ffplan::kErrorCodeCount; ++c)
      cat_of[py::str(ffplan::to_string(static_cast<ErrorCode>(c)))] =
          error_category_member(ffplan::category(static_cast<ErrorCode>(c)));
    m.attr("ERROR_CATEGORIES") = cat_of;

    py::dict d1;
    d1["__doc__"] = "An ffplan core call failed; .code is the ErrorCode. A ValueError.";
    d1["code"] = py::none();
    d1["category"] = py::none();
    d1["field"] = py::none();
    d1["index"] = py::none();
    g_ffplan_error = PyErr_NewException("ffplan.FfplanError", PyExc_ValueError, d1.ptr());
    py::dict d2;
    d2["__doc__"] = "ffplan.plan() cannot plan this goal; .code is the ErrorCode (e.g. HOutOfRange). A ValueError.";
    g_planning_error = PyErr_NewException("ffplan.PlanningError", g_ffplan_error, d2.ptr());
    m.attr("FfplanError") = py::reinterpret_borrow<py::object>(g_ffplan_error);
    m.attr("PlanningError") = py::reinterpret_borrow<py::object>(g_planning_error);
  }
  bind_params(m);
  bind_dynamics(m);
  bind_transform(m);
  bind_planner(m);
  bind_verify(m);
  bind_reachability(m);
  bind_simulate(m);
  bind_limits(m);
  bind_maneuver(m);
}

