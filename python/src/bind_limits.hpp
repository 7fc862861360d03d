// ffplan._core: bindings of the actuator and joint limits (ffplan/limits.hpp) and the time laws
// (ffplan/time_optimal.hpp), and what bind_maneuver.cpp shares with them (limits of maneuvers).
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include <ffplan/maneuver.hpp>

/// Registers Limits, ActiveBound, MinimumDuration, RetimedPlan, minimum_duration and retime on m.
/// Call after the error types (FfplanError, PlanningError, ErrorCode) and Plan are registered.
void bind_limits(pybind11::module_& m);

namespace ffplan_py {

/// A bound that is active (reached) over [t_start, t_end] (t_start == t_end: at one instant).
struct ActiveBoundPy {
  std::string kind;  // "torque", "rate", "acceleration"
  int joint = 0;     // 0 or 1 (index into tau, q_dot, q_ddot)
  double bound = 0;  // the limit, N m, rad/s or rad/s^2
  double t_start = 0, t_end = 0;
  double usage = 0;  // peak value / bound over the span (1 where active)
};

/// The Python ActiveBound of a core ActiveBound under L.
ActiveBoundPy active_py(const ffplan::Limits<double>& L, ffplan::ActiveBound a, double t0, double t1, double usage);

/// The core's message of a limits refusal, plus where a path leaves a joint range (joint, value, time).
std::string limits_message(const ffplan::Status& st, const ffplan::RangeViolation<double>* where);

/// The Python Maneuver: a CM-mount (cm) or offset-mount (gen) maneuver, and the arguments of the
/// plan_maneuver() call that made it (pickling plans it again: the planner is deterministic).
struct ManeuverPy {
  std::shared_ptr<const ffplan::Maneuver<double>> cm;
  std::shared_ptr<const ffplan::GeneralManeuver<double>> gen;
  pybind11::tuple recipe;
};

/// retime() of a Maneuver (bind_maneuver.cpp): every segment re-timed under L; a RetimedManeuver.
pybind11::object retime_maneuver_py(const ManeuverPy& m, const ffplan::Limits<double>& L, const std::string& method,
                                    int n_knots, double window);

}  // namespace ffplan_py
