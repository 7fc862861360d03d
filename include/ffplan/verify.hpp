// ffplan::verify: independent check of a plan's spacecraft attitude with SUNDIALS CVODE.
// Integrates the momentum constraint in relative coordinates (Eq. 3) along the plan's joint motion and
// compares with the plan's theta_0(t) (Eq. 26a) and with the requested goal.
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
#include "ffplan/dynamics.hpp"

namespace ffplan {

/// A caller's hook to stop a long integration: polled every few hundred right-hand sides; returning
/// true ends the call with ErrorCode::Interrupted. (Python uses it to honour Ctrl-C.)
struct CancelHook {
  bool (*fn)(void*) = nullptr;  ///< called with data; returns true to stop (nullptr: never stop)
  void* data = nullptr;         ///< passed to fn
  /// fn is set and fn(data) returns true.
  bool requested() const { return fn != nullptr && fn(data); }
};

/// Largest number of comparison / output times of one call.
constexpr int kMaxOutputTimes = 1000000;

/// Tolerances, output grid and work budget of the attitude check.
struct VerifyOptions {
  double rtol = 1e-10;       ///< CVODE relative tolerance
  double atol = 1e-12;       ///< CVODE absolute tolerance, rad
  int n_check = 1001;        ///< comparison times, uniform on [0, T], in [2, kMaxOutputTimes]
  long max_steps = 200000;   ///< CVODE steps for the whole call (not per output interval)
  CancelHook cancel{};       ///< optional: polled during the integration
};

/// What CVODE found: the largest and the final |theta_0(cvode) - theta_0(plan)|, the distance of its
/// end from the requested goal, and its work.
struct AttitudeCheck {
  double max_error = 0;    ///< rad, over the n_check comparison times: CVODE against the plan's theta_0(t)
  double final_error = 0;  ///< rad, at t = T, CVODE against the plan
  double goal_error = 0;   ///< rad, |theta_0(CVODE, T) - theta_0_fin|: CVODE against the requested goal
  double joint_goal_error = 0;  ///< rad, max_j |q_j(plan, T) - q_j,fin|: the plan's joints against the goal
  double theta0_final = 0; ///< rad, CVODE's theta_0(T)
  long steps = 0;          ///< CVODE steps taken
  long rhs_evals = 0;      ///< right-hand side evaluations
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

// SUNDIALS reports errors through the library's return codes and messages here, never on stderr.
#if SUNDIALS_VERSION_MAJOR >= 7
inline void silent_sundials_handler(int, const char*, const char*, const char*, SUNErrCode, void*, SUNContext) {}
inline void silence_sundials(SUNContext ctx, void*) {
  SUNContext_ClearErrHandlers(ctx);
  SUNContext_PushErrHandler(ctx, silent_sundials_handler, nullptr);
}
#else
inline void silent_sundials_handler(int, const char*, const char*, char*, void*) {}
inline void silence_sundials(SUNContext, void* cvode_mem) { CVodeSetErrHandlerFn(cvode_mem, silent_sundials_handler, nullptr); }
#endif

/// A right-hand side y_dot = f(t, y) for an N-state system, with its own user data.
template <int N, class Fn>
struct SystemOde {
  Fn fn;
  CancelHook cancel{};
  bool failed = false;
  bool cancelled = false;
  long calls = 0;
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<SystemOde*>(user);
    if (self->cancelled || ((++self->calls & 255) == 0 && self->cancel.requested())) {
      self->cancelled = true;  // sticky: every later call fails too, whatever CVODE retries
      return -1;
    }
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

inline Status check_verify_options(const VerifyOptions& opt) {
  if (!(opt.rtol > 0) || !(opt.atol > 0) || !std::isfinite(opt.rtol) || !std::isfinite(opt.atol))
    return Status::error(ErrorCode::ToleranceInvalid, "rtol and atol must be finite and > 0");
  if (opt.n_check < 2 || opt.n_check > kMaxOutputTimes)
    return Status::error(ErrorCode::OptionInvalid, "the number of check / output times must be in [2, 1e6]");
  if (opt.max_steps < 1) return Status::error(ErrorCode::OptionInvalid, "max_steps must be >= 1");
  return Status::success();
}

}  // namespace detail

/// Work counters of one CVODE run.
struct OdeStats {
  long steps = 0;      ///< CVODE steps taken
  long rhs_evals = 0;  ///< right-hand side evaluations
};

/// Integrates y_dot = f(t, y) (N states) from y0 at t = 0 with CVODE (Adams, fixed-point iteration:
/// the problems here are non-stiff) and calls observe(i, t_i, y(t_i)) at opt.n_check uniform times on
/// [0, T]. fn(t, y, dy) returns false to signal a failure. opt.max_steps bounds the steps of the whole
/// call (WorkLimit beyond it); opt.cancel is polled (Interrupted). CVODE failures come back as errors.
template <int N, class Fn, class Observe>
Result<OdeStats> integrate_system(Fn fn, const Eigen::Matrix<double, N, 1>& y0, double T, const VerifyOptions& opt,
                                  Observe observe) {
  using R = Result<OdeStats>;
  const Status so = detail::check_verify_options(opt);
  if (!so) return forward_error<OdeStats>(so);
  if (!(T > 0) || !std::isfinite(T))
    return make_error<OdeStats>(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  if (!y0.allFinite()) return make_error<OdeStats>(ErrorCode::AngleNotFinite, "the initial state must be finite");
  const int n = opt.n_check;
  detail::SunContext sc;
  if (!sc.ctx) return make_error<OdeStats>(ErrorCode::SolverFailure, "SUNContext_Create failed");
  detail::SystemOde<N, Fn> ode{fn, opt.cancel};
  N_Vector y = N_VNew_Serial(N, sc.ctx);
  void* mem = CVodeCreate(CV_ADAMS, sc.ctx);
  SUNNonlinearSolver nls = y ? SUNNonlinSol_FixedPoint(y, 0, sc.ctx) : nullptr;
  R out{};
  auto fail = [&](ErrorCode c, const char* msg) { out = make_error<OdeStats>(c, msg); };
  if (!y || !mem || !nls) {
    fail(ErrorCode::SolverFailure, "CVODE could not be set up (out of memory)");
  } else {
    detail::silence_sundials(sc.ctx, mem);
    for (int i = 0; i < N; ++i) NV_Ith_S(y, i) = static_cast<sunrealtype>(y0(i));
    if (CVodeInit(mem, &detail::SystemOde<N, Fn>::rhs, 0, y) != CV_SUCCESS ||
        CVodeSStolerances(mem, static_cast<sunrealtype>(opt.rtol), static_cast<sunrealtype>(opt.atol)) != CV_SUCCESS ||
        CVodeSetUserData(mem, &ode) != CV_SUCCESS || CVodeSetNonlinearSolver(mem, nls) != CV_SUCCESS ||
        CVodeSetStopTime(mem, static_cast<sunrealtype>(T)) != CV_SUCCESS) {
      fail(ErrorCode::SolverFailure, "CVODE rejected its settings");
    } else {
      observe(0, 0.0, y0);
      bool ok = true;
      Eigen::Matrix<double, N, 1> yi;
      long used = 0;
      for (int i = 1; i < n && ok; ++i) {
        if (opt.cancel.requested()) {
          fail(ErrorCode::Interrupted, "the integration was interrupted by the caller");
          break;
        }
        // The step budget is for the whole call: each output interval gets what is left of it.
        const long left = opt.max_steps - used;
        if (left <= 0 || CVodeSetMaxNumSteps(mem, left) != CV_SUCCESS) {
          fail(ErrorCode::WorkLimit, "CVODE used its whole step budget (max_steps) before t = T");
          break;
        }
        const double ti = (i == n - 1) ? T : T * double(i) / double(n - 1);
        sunrealtype tret = 0;
        const int flag = CVode(mem, static_cast<sunrealtype>(ti), y, &tret, CV_NORMAL);
        long ns = 0;
        CVodeGetNumSteps(mem, &ns);
        used = ns;
        if (flag < 0) {
          if (ode.cancelled) fail(ErrorCode::Interrupted, "the integration was interrupted by the caller");
          else if (ode.failed) fail(ErrorCode::SolverFailure, "the right-hand side could not be evaluated (non-finite state)");
          else if (flag == CV_TOO_MUCH_WORK) fail(ErrorCode::WorkLimit, "CVODE used its whole step budget (max_steps) before t = T");
          else fail(ErrorCode::SolverFailure, "CVODE failed to reach the requested time (tolerance or convergence failure)");
          ok = false;
        } else {
          for (int j = 0; j < N; ++j) yi(j) = static_cast<double>(NV_Ith_S(y, j));
          observe(i, ti, yi);
        }
      }
      if (ok && out.ok()) {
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

/// Eq. 3 integrated by CVODE along the plan's joint motion q(t), q_dot(t):
///   theta0_dot = -((D_1 + D_2) q1_dot + D_2 q2_dot) / D,
/// whose denominator D = D_0 + D_1 + D_2 (the system's inertia about its CM with the joints locked) is a
/// principal minor of a positive definite inertia: the ODE is regular for every configuration and
/// mount point. Compared with the plan's theta_0(t) and with the requested goal.
/// PlanT: any plan with evaluate(pl, t), T, theta_in, theta_fin and params (Plan, GeneralPlan, AnyPlan).
template <class PlanT>
Result<AttitudeCheck> verify_attitude(const PlanT& pl, const VerifyOptions& opt = VerifyOptions{}) {
  using Scalar = typename std::decay<decltype(pl.T)>::type;
  const auto probe = evaluate(pl, pl.T);
  if (!probe) return forward_error<AttitudeCheck>(probe.status);
  const InertiaConstants<double> k = inertia_constants(pl.params.template cast<double>());
  using V1 = Eigen::Matrix<double, 1, 1>;
  auto rhs = [&](double t, const V1&, V1& dy) {
    const auto st = evaluate(pl, static_cast<Scalar>(t));
    if (!st) return false;
    const Vector2<double> q = st.value.q.template cast<double>(), qd = st.value.q_dot.template cast<double>();
    const DTerms<double> d = d_terms(k, q);
    dy(0) = -((d.Dj(1) + d.Dj(2)) * qd(0) + d.Dj(2) * qd(1)) / d.D;  // Eq. 3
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
  if (!r) return forward_error<AttitudeCheck>(r.status);
  AttitudeCheck c;
  c.max_error = max_err;
  c.final_error = last_err;
  c.theta0_final = last;
  c.goal_error = std::fabs(last - double(pl.theta_fin(0)));
  const Vector2<double> dq = (relative_angles(probe.value.theta) - relative_angles(pl.theta_fin)).template cast<double>();
  c.joint_goal_error = dq.cwiseAbs().maxCoeff();
  c.steps = r.value.steps;
  c.rhs_evals = r.value.rhs_evals;
  return make_result(c);
}

}  // namespace ffplan
