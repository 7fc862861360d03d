// ffplan::verify: independent check of a plan's spacecraft attitude with SUNDIALS CVODE.
// Integrates the momentum constraint (Eq. 4), theta0_dot = -(D_1 theta1_dot + D_2 theta2_dot) / D_0,
// along the plan's joint motion and compares with the plan's analytic theta_0(t) (Eq. 26a).
// Separate from the core: this header links SUNDIALS (CMake target ffplan::verify) and may allocate.
#pragma once

#include <cmath>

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

/// A right-hand side theta0_dot = f(t, theta0) with its own user data, and a CVODE run over [0, T].
template <class Fn>
struct ScalarOde {
  Fn fn;
  bool failed = false;
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<ScalarOde*>(user);
    double out = 0;
    if (!self->fn(static_cast<double>(t), static_cast<double>(NV_Ith_S(y, 0)), out) || !std::isfinite(out)) {
      self->failed = true;
      return -1;
    }
    NV_Ith_S(ydot, 0) = static_cast<sunrealtype>(out);
    return 0;
  }
};

}  // namespace detail

/// Integrates theta0_dot = f(t, theta0) from y0 at t = 0 with CVODE (Adams, fixed-point iteration:
/// the problem is non-stiff) and calls observe(i, t_i, theta0(t_i)) at n uniform times on [0, T].
/// fn(t, y, out) returns false to signal a failure.
template <class Fn, class Observe>
Result<AttitudeCheck> integrate_scalar(Fn fn, double y0, double T, const VerifyOptions& opt, Observe observe) {
  using R = Result<AttitudeCheck>;
  if (!(opt.rtol > 0) || !(opt.atol > 0) || !std::isfinite(opt.rtol) || !std::isfinite(opt.atol))
    return make_error<AttitudeCheck>(ErrorCode::ToleranceInvalid, "rtol and atol must be finite and > 0");
  if (!(T > 0) || !std::isfinite(T))
    return make_error<AttitudeCheck>(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  const int n = opt.n_check < 2 ? 2 : opt.n_check;
  detail::SunContext sc;
  if (!sc.ctx) return make_error<AttitudeCheck>(ErrorCode::SolverFailure, "SUNContext_Create failed");
  detail::ScalarOde<Fn> ode{fn};
  N_Vector y = N_VNew_Serial(1, sc.ctx);
  void* mem = CVodeCreate(CV_ADAMS, sc.ctx);
  SUNNonlinearSolver nls = y ? SUNNonlinSol_FixedPoint(y, 0, sc.ctx) : nullptr;
  R out{};
  auto fail = [&](const char* msg) { out = make_error<AttitudeCheck>(ErrorCode::SolverFailure, msg); };
  if (!y || !mem || !nls) {
    fail("CVODE could not be set up (out of memory)");
  } else {
    NV_Ith_S(y, 0) = static_cast<sunrealtype>(y0);
    if (CVodeInit(mem, &detail::ScalarOde<Fn>::rhs, 0, y) != CV_SUCCESS ||
        CVodeSStolerances(mem, static_cast<sunrealtype>(opt.rtol), static_cast<sunrealtype>(opt.atol)) != CV_SUCCESS ||
        CVodeSetUserData(mem, &ode) != CV_SUCCESS || CVodeSetNonlinearSolver(mem, nls) != CV_SUCCESS ||
        CVodeSetMaxNumSteps(mem, opt.max_steps) != CV_SUCCESS ||
        CVodeSetStopTime(mem, static_cast<sunrealtype>(T)) != CV_SUCCESS) {
      fail("CVODE rejected its settings");
    } else {
      observe(0, 0.0, y0);
      bool ok = true;
      for (int i = 1; i < n && ok; ++i) {
        const double ti = (i == n - 1) ? T : T * double(i) / double(n - 1);
        sunrealtype tret = 0;
        const int flag = CVode(mem, static_cast<sunrealtype>(ti), y, &tret, CV_NORMAL);
        if (flag < 0) {
          fail(ode.failed ? "the right-hand side could not be evaluated (non-finite state)"
                          : "CVODE failed to reach the requested time (step limit, tolerance or convergence failure)");
          ok = false;
        } else {
          observe(i, ti, static_cast<double>(NV_Ith_S(y, 0)));
        }
      }
      if (ok) {
        long ns = 0, nf = 0;
        CVodeGetNumSteps(mem, &ns);
        CVodeGetNumRhsEvals(mem, &nf);
        out = make_result(AttitudeCheck{0, 0, static_cast<double>(NV_Ith_S(y, 0)), ns, nf});
      }
    }
  }
  if (nls) SUNNonlinSolFree(nls);
  if (mem) CVodeFree(&mem);
  if (y) N_VDestroy(y);
  return out;
}

/// Eq. 4 integrated by CVODE along the plan's theta_1(t), theta_2(t); compared with its theta_0(t).
template <class Scalar>
Result<AttitudeCheck> verify_attitude(const Plan<Scalar>& pl, const VerifyOptions& opt = VerifyOptions{}) {
  const InertiaConstants<double> k = inertia_constants(pl.params.template cast<double>());
  auto rhs = [&](double t, double th0, double& out) {
    const auto st = evaluate(pl, static_cast<Scalar>(t));
    if (!st) return false;
    const Vector3<double> th(th0, double(st.value.theta(1)), double(st.value.theta(2)));
    out = spacecraft_rate_absolute(k, th, double(st.value.theta_dot(1)), double(st.value.theta_dot(2)));  // Eq. 4
    return true;
  };
  double max_err = 0, last_err = 0;
  auto observe = [&](int, double t, double th0) {
    const double e = std::fabs(th0 - double(evaluate(pl, static_cast<Scalar>(t)).value.theta(0)));
    if (e > max_err) max_err = e;
    last_err = e;
  };
  auto r = integrate_scalar(rhs, double(pl.theta_in(0)), double(pl.T), opt, observe);
  if (!r) return r;
  r.value.max_error = max_err;
  r.value.final_error = last_err;
  return r;
}

}  // namespace ffplan
