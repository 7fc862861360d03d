// ffplan::verify: independent check of a plan's spacecraft attitude with SUNDIALS CVODE.
// Integrates the momentum constraint (Eq. 4), theta0_dot = -(D_1 theta1_dot + D_2 theta2_dot) / D_0,
// along the plan's joint motion and compares with the plan's analytic theta_0(t) (Eq. 26a).
// Separate from the core: this header links SUNDIALS (CMake target ffplan::verify) and may allocate.
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Core>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_version.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "ffplan/planner.hpp"

namespace ffplan {

/// Tolerances and output grid of the attitude check.
struct VerifyOptions {
  double rtol = 1e-10;
  double atol = 1e-12;
  int n_check = 1001;        ///< comparison times, uniform on [0, T] (>= 2)
  long max_steps = 200000;   ///< CVODE step limit
};

/// What CVODE found: the largest and the final |theta_0(cvode) - theta_0(plan)|, and its work.
struct AttitudeCheck {
  double max_error = 0;    ///< rad, over the n_check comparison times
  double final_error = 0;  ///< rad, at t = T
  double theta0_final = 0; ///< rad, CVODE's theta_0(T)
  long steps = 0;
  long rhs_evals = 0;
};

namespace detail {

struct SunContext {
  SUNContext ctx = nullptr;
  SunContext() {
#if SUNDIALS_VERSION_MAJOR >= 7
    SUNContext_Create(SUN_COMM_NULL, &ctx);
#else
    SUNContext_Create(nullptr, &ctx);
#endif
  }
  ~SunContext() {
    if (ctx) SUNContext_Free(&ctx);
  }
  SunContext(const SunContext&) = delete;
  SunContext& operator=(const SunContext&) = delete;
};

/// A right-hand side y_dot = f(t, y) for an N-state system, with its own user data.
template <int N, class Fn>
struct SystemOde {
  Fn fn;
  bool failed = false;
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<SystemOde*>(user);
    Eigen::Matrix<double, N, 1> x, dx;
    for (int i = 0; i < N; ++i) x(i) = static_cast<double>(NV_Ith_S(y, i));
    if (!self->fn(static_cast<double>(t), x, dx) || !dx.allFinite()) {
      self->failed = true;
      return -1;
    }
    for (int i = 0; i < N; ++i) NV_Ith_S(ydot, i) = static_cast<sunrealtype>(dx(i));
    return 0;
  }
};

}  // namespace detail

/// Work counters of one CVODE run.
struct OdeStats {
  long steps = 0;
  long rhs_evals = 0;
};

/// Integrates y_dot = f(t, y) (N states) from y0 at t = 0 with CVODE (Adams, fixed-point iteration:
/// the problems here are non-stiff) and calls observe(i, t_i, y(t_i)) at opt.n_check uniform times on
/// [0, T]. fn(t, y, dy) returns false to signal a failure. CVODE failures come back as errors.
template <int N, class Fn, class Observe>
Result<OdeStats> integrate_system(Fn fn, const Eigen::Matrix<double, N, 1>& y0, double T, const VerifyOptions& opt,
                                  Observe observe) {
  using R = Result<OdeStats>;
  if (!(opt.rtol > 0) || !(opt.atol > 0) || !std::isfinite(opt.rtol) || !std::isfinite(opt.atol))
    return make_error<OdeStats>(ErrorCode::ToleranceInvalid, "rtol and atol must be finite and > 0");
  if (!(T > 0) || !std::isfinite(T))
    return make_error<OdeStats>(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  if (!y0.allFinite()) return make_error<OdeStats>(ErrorCode::AngleNotFinite, "the initial state must be finite");
  const int n = opt.n_check < 2 ? 2 : opt.n_check;
  detail::SunContext sc;
  if (!sc.ctx) return make_error<OdeStats>(ErrorCode::SolverFailure, "SUNContext_Create failed");
  detail::SystemOde<N, Fn> ode{fn};
  N_Vector y = N_VNew_Serial(N, sc.ctx);
  void* mem = CVodeCreate(CV_ADAMS, sc.ctx);
  SUNNonlinearSolver nls = y ? SUNNonlinSol_FixedPoint(y, 0, sc.ctx) : nullptr;
  R out{};
  auto fail = [&](const char* msg) { out = make_error<OdeStats>(ErrorCode::SolverFailure, msg); };
  if (!y || !mem || !nls) {
    fail("CVODE could not be set up (out of memory)");
  } else {
    for (int i = 0; i < N; ++i) NV_Ith_S(y, i) = static_cast<sunrealtype>(y0(i));
    if (CVodeInit(mem, &detail::SystemOde<N, Fn>::rhs, 0, y) != CV_SUCCESS ||
        CVodeSStolerances(mem, static_cast<sunrealtype>(opt.rtol), static_cast<sunrealtype>(opt.atol)) != CV_SUCCESS ||
        CVodeSetUserData(mem, &ode) != CV_SUCCESS || CVodeSetNonlinearSolver(mem, nls) != CV_SUCCESS ||
        CVodeSetMaxNumSteps(mem, opt.max_steps) != CV_SUCCESS ||
        CVodeSetStopTime(mem, static_cast<sunrealtype>(T)) != CV_SUCCESS) {
      fail("CVODE rejected its settings");
    } else {
      observe(0, 0.0, y0);
      bool ok = true;
      Eigen::Matrix<double, N, 1> yi;
      for (int i = 1; i < n && ok; ++i) {
        const double ti = (i == n - 1) ? T : T * double(i) / double(n - 1);
        sunrealtype tret = 0;
        const int flag = CVode(mem, static_cast<sunrealtype>(ti), y, &tret, CV_NORMAL);
        if (flag < 0) {
          fail(ode.failed ? "the right-hand side could not be evaluated (non-finite state)"
                          : "CVODE failed to reach the requested time (step limit, tolerance or convergence failure)");
          ok = false;
        } else {
          for (int j = 0; j < N; ++j) yi(j) = static_cast<double>(NV_Ith_S(y, j));
          observe(i, ti, yi);
        }
      }
      if (ok) {
        long ns = 0, nf = 0;
        CVodeGetNumSteps(mem, &ns);
        CVodeGetNumRhsEvals(mem, &nf);
        out = make_result(OdeStats{ns, nf});
      }
    }
  }
  if (nls) SUNNonlinSolFree(nls);
  if (mem) CVodeFree(&mem);
  if (y) N_VDestroy(y);
  return out;
}

/// Eq. 4 integrated by CVODE along the plan's theta_1(t), theta_2(t); compared with its theta_0(t).
/// PlanT: Plan<S> (CM mount) or GeneralPlan<S> (any mount point; include general_planner.hpp).
template <class PlanT>
Result<AttitudeCheck> verify_attitude(const PlanT& pl, const VerifyOptions& opt = VerifyOptions{}) {
  using Scalar = typename std::decay<decltype(pl.T)>::type;
  const InertiaConstants<double> k = inertia_constants(pl.params.template cast<double>());
  using V1 = Eigen::Matrix<double, 1, 1>;
  auto rhs = [&](double t, const V1& y, V1& dy) {
    const auto st = evaluate(pl, static_cast<Scalar>(t));
    if (!st) return false;
    const Vector3<double> th(y(0), double(st.value.theta(1)), double(st.value.theta(2)));
    dy(0) = spacecraft_rate_absolute(k, th, double(st.value.theta_dot(1)), double(st.value.theta_dot(2)));  // Eq. 4
    return true;
  };
  double max_err = 0, last_err = 0, last = 0;
  auto observe = [&](int, double t, const V1& y) {
    const double e = std::fabs(y(0) - double(evaluate(pl, static_cast<Scalar>(t)).value.theta(0)));
    if (e > max_err) max_err = e;
    last_err = e;
    last = y(0);
  };
  const auto r = integrate_system<1>(rhs, V1(double(pl.theta_in(0))), double(pl.T), opt, observe);
  if (!r) return {{}, r.status};
  return make_result(AttitudeCheck{max_err, last_err, last, r.value.steps, r.value.rhs_evals});
}

}  // namespace ffplan
