// ffplan._core: bindings of the actuator and joint limits (ffplan/limits.hpp) and the time laws
// (ffplan/time_optimal.hpp): Limits, minimum_duration, retime, RetimedPlan.
#pragma once

#include <pybind11/pybind11.h>

/// Registers Limits, ActiveBound, MinimumDuration, RetimedPlan, minimum_duration and retime on m.
/// Call after the error types (FfplanError, PlanningError, ErrorCode) and Plan are registered.
void bind_limits(pybind11::module_& m);
