// ffplan: planning maneuvers of planar free-floating space robots.
// The core: header-only, Eigen only, templated on Scalar, fixed-size types, no heap, no exceptions.
// The CVODE verifier and simulator live in ffplan/verify.hpp and ffplan/simulate.hpp (CMake target
// ffplan::verify, which links SUNDIALS).
//
// Conventions, once for the whole library:
// - Units: SI, radians and seconds everywhere. Absolute angles theta = (theta_0, theta_1, theta_2)
//   (spacecraft, upper arm, forearm); relative joint angles q = (q_1, q_2) = (theta_1 - theta_0,
//   theta_2 - theta_1).
// - Fallible calls return Result<T> (a value and a Status) or Status; a failed Result carries no value.
//   Every ErrorCode has an ErrorCategory (Input, Infeasible, Numerical, Interrupted).
// - Names: `cm_*` is the CM-mount (r0 = 0) form of Section III.B, `general_*` the form for any mount
//   point (the corrected Eq. 19); `*_path` is geometry in the path parameter s in [0, 1], a plan is a
//   path with a timing law of duration T; suffixes `_s`, `_ss` are derivatives with respect to s,
//   `_t` / `_dot`, `_tt` / `_ddot` with respect to time; `_in` and `_fin` are the start and the goal.
// - The front door is plan(Model, PlanRequest, PlanReport*) in plan_request.hpp; the functions it
//   calls stay public for callers who want one planner.
// - Each function implementing an equation of the paper names it in a comment (`// Eq. 26a`).
#pragma once

#include "ffplan/status.hpp"
#include "ffplan/params.hpp"
#include "ffplan/dynamics.hpp"
#include "ffplan/polynomial.hpp"
#include "ffplan/timing.hpp"
#include "ffplan/path.hpp"
#include "ffplan/transform.hpp"
#include "ffplan/model.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/lp.hpp"
#include "ffplan/reachability.hpp"
#include "ffplan/reachability_degree.hpp"
#include "ffplan/margin.hpp"
#include "ffplan/general_transform.hpp"
#include "ffplan/general_planner.hpp"
#include "ffplan/plan_request.hpp"
#include "ffplan/limits.hpp"
#include "ffplan/time_optimal.hpp"
#include "ffplan/maneuver.hpp"
#include "ffplan/version.hpp"
