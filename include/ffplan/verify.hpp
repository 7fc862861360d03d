// ffplan::verify: independent check of a plan's spacecraft attitude with SUNDIALS CVODE.
// Integrates the momentum constraint in relative coordinates (Eq. 3) along the plan's joint motion and
// compares with the plan's theta_0(t) (Eq. 26a) and with the requested goal.
// Separate from the core: this header links SUNDIALS (CMake target ffplan::verify) and may allocate.
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include <cvode/cvode.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_version.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "ffplan/planner.hpp"
#include "ffplan/dynamics.hpp"
#include "ffplan/sundials_fixed.hpp"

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

/// What an OdeIntegrator may assume of its right-hand side f(t, y).
enum class OdeRhs {
  General,  ///< f depends on t and y: CVODE's fixed-point iteration solves each step's corrector
  TimeOnly  ///< f ignores y (a quadrature, as Eq. 3 along a given joint motion): one evaluation solves it exactly
};

/// A reusable CVODE integrator for N-state non-stiff systems: the SUNContext, the CVODE memory (Adams,
/// fixed-point iteration: no matrix, no linear solver), its vectors (a fixed-size N_Vector whose
/// operations are unrolled loops) and nonlinear solver are made on the first call and kept; every later
/// call only re-initialises them (CVodeReInit), so a call allocates nothing. Kind says what f depends on
/// (OdeRhs::TimeOnly: each step takes one evaluation of f). One object serves one call at a time (it is
/// not thread-safe; use one per thread).
template <int N, OdeRhs Kind = OdeRhs::General>
class OdeIntegrator {
 public:
  OdeIntegrator() = default;
  ~OdeIntegrator() {
    if (nls_) SUNNonlinSolFree(nls_);
    if (mem_) CVodeFree(&mem_);
    if (dky_) N_VDestroy(dky_);
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }
  OdeIntegrator(const OdeIntegrator&) = delete;
  OdeIntegrator& operator=(const OdeIntegrator&) = delete;
  OdeIntegrator(OdeIntegrator&&) = delete;             ///< not movable: it owns CVODE's memory
  OdeIntegrator& operator=(OdeIntegrator&&) = delete;  ///< not movable

  /// Integrates y_dot = f(t, y) from y0 at t = 0 to T with error control (opt.rtol, opt.atol) and calls
  /// observe(i, t_i, y(t_i)) at opt.n_check uniform times on [0, T] (CVODE's own interpolant between its
  /// steps, CVodeGetDky). fn(t, y, dy) returns false to signal a failure. opt.max_steps bounds the steps of
  /// the whole call (WorkLimit beyond it); opt.cancel is polled (Interrupted). CVODE failures come back as
  /// errors.
  template <class Fn, class Observe>
  Result<OdeStats> integrate(Fn& fn, const Eigen::Matrix<double, N, 1>& y0, double T, const VerifyOptions& opt,
                             Observe&& observe) {
    using V = Eigen::Matrix<double, N, 1>;
    const Status so = detail::check_verify_options(opt);
    if (!so) return forward_error<OdeStats>(so);
    if (!(T > 0) || !std::isfinite(T))
      return make_error<OdeStats>(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
    if (!y0.allFinite()) return make_error<OdeStats>(ErrorCode::AngleNotFinite, "the initial state must be finite");
    call_ = Call{};
    call_.obj = &fn;
    call_.eval = [](void* o, double t, const double* y, double* dy) {
      V x, dx;
      for (int i = 0; i < N; ++i) x(i) = y[i];
      if (!(*static_cast<Fn*>(o))(t, x, dx) || !dx.allFinite()) return false;
      for (int i = 0; i < N; ++i) dy[i] = dx(i);
      return true;
    };
    call_.cancel = opt.cancel;
    const Status ss = ready(y0, opt, T);
    if (!ss) return forward_error<OdeStats>(ss);
    const int n = opt.n_check;
    observe(0, 0.0, y0);
    V yi;
    long used = 0;
    int i = 1;
    double ti = n == 2 ? T : T / double(n - 1);
    while (i < n) {
      if (used >= opt.max_steps)
        return make_error<OdeStats>(ErrorCode::WorkLimit, "CVODE used its whole step budget (max_steps) before t = T");
      if ((used & 63) == 0 && opt.cancel.requested())
        return make_error<OdeStats>(ErrorCode::Interrupted, "the integration was interrupted by the caller");
      sunrealtype tret = 0;
      const int flag = CVode(mem_, static_cast<sunrealtype>(T), y_, &tret, CV_ONE_STEP);
      ++used;
      if (flag < 0) {
        if (call_.cancelled) return make_error<OdeStats>(ErrorCode::Interrupted, "the integration was interrupted by the caller");
        if (call_.failed)
          return make_error<OdeStats>(ErrorCode::SolverFailure, "the right-hand side could not be evaluated (non-finite state)");
        if (flag == CV_TOO_MUCH_WORK)
          return make_error<OdeStats>(ErrorCode::WorkLimit, "CVODE used its whole step budget (max_steps) before t = T");
        return make_error<OdeStats>(ErrorCode::SolverFailure,
                                    "CVODE failed to reach the requested time (tolerance or convergence failure)");
      }
      // Every comparison time this step passed, from CVODE's interpolant (the step ends exactly at T).
      const double tr = static_cast<double>(tret);
      while (i < n && ti <= tr) {
        N_Vector src = y_;
        if (ti < tr) {
          if (CVodeGetDky(mem_, static_cast<sunrealtype>(ti), 0, dky_) != CV_SUCCESS)
            return make_error<OdeStats>(ErrorCode::SolverFailure, "CVODE could not interpolate its solution");
          src = dky_;
        }
        const sunrealtype* ys = detail::FixedNVector<N>::D(src);
        for (int j = 0; j < N; ++j) yi(j) = static_cast<double>(ys[j]);
        observe(i, ti, yi);
        ++i;
        ti = (i >= n - 1) ? T : T * double(i) / double(n - 1);
      }
    }
    long ns = 0, nf = 0;
    CVodeGetNumSteps(mem_, &ns);
    CVodeGetNumRhsEvals(mem_, &nf);
    return make_result(OdeStats{ns, nf});
  }

 private:
  struct Call {
    void* obj = nullptr;
    bool (*eval)(void*, double, const double*, double*) = nullptr;
    CancelHook cancel{};
    bool failed = false;
    bool cancelled = false;
    long calls = 0;
  };

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    Call& c = *static_cast<Call*>(user);
    if (c.cancelled || ((++c.calls & 255) == 0 && c.cancel.requested())) {
      c.cancelled = true;  // sticky: every later call fails too, whatever CVODE retries
      return -1;
    }
    double x[N], dx[N];
    const sunrealtype* Y = detail::FixedNVector<N>::D(y);  // CVODE's vectors are clones of y_: FixedNVector<N>
    for (int i = 0; i < N; ++i) x[i] = static_cast<double>(Y[i]);
    if (!c.eval(c.obj, static_cast<double>(t), x, dx)) {
      c.failed = true;
      return -1;
    }
    sunrealtype* Ydot = detail::FixedNVector<N>::D(ydot);
    for (int i = 0; i < N; ++i) Ydot[i] = static_cast<sunrealtype>(dx[i]);
    return 0;
  }

  // The first call makes the context, vectors, CVODE memory and nonlinear solver; later calls re-initialise.
  Status ready(const Eigen::Matrix<double, N, 1>& y0, const VerifyOptions& opt, double T) {
    if (!ctx_) {
#if SUNDIALS_VERSION_MAJOR >= 7
      SUNContext_Create(SUN_COMM_NULL, &ctx_);
#else
      SUNContext_Create(nullptr, &ctx_);
#endif
      if (!ctx_) return Status::error(ErrorCode::SolverFailure, "SUNContext_Create failed");
    }
    if (!y_) y_ = detail::FixedNVector<N>::make(ctx_);
    if (y_ && !dky_) dky_ = N_VClone(y_);
    if (!y_ || !dky_) return Status::error(ErrorCode::SolverFailure, "CVODE could not be set up (out of memory)");
    for (int i = 0; i < N; ++i) detail::FixedNVector<N>::D(y_)[i] = static_cast<sunrealtype>(y0(i));
    if (!mem_) {
      void* mem = CVodeCreate(CV_ADAMS, ctx_);
      if (!mem) return Status::error(ErrorCode::SolverFailure, "CVODE could not be set up (out of memory)");
      detail::silence_sundials(ctx_, mem);
      if (!nls_)
        nls_ = Kind == OdeRhs::TimeOnly ? detail::OneEvaluationCorrector::make(y_, ctx_) : SUNNonlinSol_FixedPoint(y_, 0, ctx_);
      if (!nls_ || CVodeInit(mem, &OdeIntegrator::rhs, 0, y_) != CV_SUCCESS ||
          CVodeSetNonlinearSolver(mem, nls_) != CV_SUCCESS) {
        CVodeFree(&mem);
        return Status::error(ErrorCode::SolverFailure, "CVODE could not be set up (out of memory)");
      }
      mem_ = mem;
    } else {
      if (CVodeReInit(mem_, 0, y_) != CV_SUCCESS) return Status::error(ErrorCode::SolverFailure, "CVODE rejected its settings");
    }
    // The step budget is counted by integrate() (one CVode call per step); CVODE's own limit stays out of the way.
    if (CVodeSStolerances(mem_, static_cast<sunrealtype>(opt.rtol), static_cast<sunrealtype>(opt.atol)) != CV_SUCCESS ||
        CVodeSetUserData(mem_, &call_) != CV_SUCCESS || CVodeSetStopTime(mem_, static_cast<sunrealtype>(T)) != CV_SUCCESS ||
        CVodeSetMaxNumSteps(mem_, -1) != CV_SUCCESS)
      return Status::error(ErrorCode::SolverFailure, "CVODE rejected its settings");
    return Status::success();
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector dky_ = nullptr;
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  Call call_{};
};

namespace detail {
/// The calling thread's integrator of N states (made on its first use, freed at thread exit), or nullptr
/// while it is busy (a right-hand side that integrates again gets a fresh one).
template <int N>
struct ThreadIntegrator {
  OdeIntegrator<N>* ode = nullptr;
  bool* busy = nullptr;
  ThreadIntegrator() {
    thread_local OdeIntegrator<N> tl;
    thread_local bool tl_busy = false;
    if (!tl_busy) {
      tl_busy = true;
      ode = &tl;
      busy = &tl_busy;
    }
  }
  ~ThreadIntegrator() {
    if (busy) *busy = false;
  }
  ThreadIntegrator(const ThreadIntegrator&) = delete;
  ThreadIntegrator& operator=(const ThreadIntegrator&) = delete;
  ThreadIntegrator(ThreadIntegrator&&) = delete;             ///< not movable: it owns CVODE's memory
  ThreadIntegrator& operator=(ThreadIntegrator&&) = delete;  ///< not movable
};
}  // namespace detail

/// Integrates y_dot = f(t, y) (N states) from y0 at t = 0 with CVODE (Adams, fixed-point iteration:
/// the problems here are non-stiff) and calls observe(i, t_i, y(t_i)) at opt.n_check uniform times on
/// [0, T]. fn(t, y, dy) returns false to signal a failure. opt.max_steps bounds the steps of the whole
/// call (WorkLimit beyond it); opt.cancel is polled (Interrupted). CVODE failures come back as errors.
/// Uses the calling thread's OdeIntegrator<N> (kept between calls: no allocation after the first).
template <int N, class Fn, class Observe>
Result<OdeStats> integrate_system(Fn fn, const Eigen::Matrix<double, N, 1>& y0, double T, const VerifyOptions& opt,
                                  Observe observe) {
  detail::ThreadIntegrator<N> tl;
  if (tl.ode) return tl.ode->integrate(fn, y0, T, opt, observe);
  OdeIntegrator<N> local;
  return local.integrate(fn, y0, T, opt, observe);
}

namespace detail {

/// What the attitude check needs of a plan at time t: theta, theta_dot (absolute angles). Any plan type:
/// its evaluate(pl, t).
template <class PlanT>
bool verify_motion(const PlanT& pl, double t, Vector3<double>& theta, Vector3<double>& theta_dot) {
  using Scalar = typename std::decay<decltype(pl.T)>::type;
  const auto st = evaluate(pl, static_cast<Scalar>(t));
  if (!st) return false;
  theta = st.value.theta.template cast<double>();
  theta_dot = st.value.theta_dot.template cast<double>();
  return true;
}

/// The same for a CM-mount Plan: its path through its timing law, without the accelerations and torques
/// evaluate() adds (the same numbers: evaluate() is state_from() of these).
template <class Scalar>
bool verify_motion(const Plan<Scalar>& pl, double t, Vector3<double>& theta, Vector3<double>& theta_dot) {
  if (!pl.valid || !std::isfinite(t)) return false;
  const TimingPoint<Scalar> tp = pl.timing().at(static_cast<Scalar>(t));  // Eq. 17a
  const PathPoint<Scalar> p = evaluate_path(pl, tp.s);
  theta = p.theta.template cast<double>();
  theta_dot = (p.theta_s * tp.s_t).template cast<double>();
  return true;
}

/// The plan's theta_0 at time t (what the check compares with), NaN where the plan cannot be evaluated.
template <class PlanT>
double verify_theta0(const PlanT& pl, double t) {
  Vector3<double> th, thd;
  return verify_motion(pl, t, th, thd) ? th(0) : std::numeric_limits<double>::quiet_NaN();
}

/// The same for a CM-mount Plan: theta_0 alone (path_theta0: the same number as evaluate(), fewer operations).
template <class Scalar>
double verify_theta0(const Plan<Scalar>& pl, double t) {
  if (!pl.valid || !std::isfinite(t)) return std::numeric_limits<double>::quiet_NaN();
  return double(path_theta0(pl, pl.timing().at(static_cast<Scalar>(t)).s));  // Eqs. 17a, 26a
}

}  // namespace detail

/// A reusable attitude verifier: the CVODE memory, context and vectors of verify_attitude(), kept between
/// calls (no allocation after the first). verify(pl) gives the same check as verify_attitude(pl, opt).
/// One object serves one call at a time: give each thread its own.
class Verifier {
 public:
  /// A verifier with the given tolerances, check times and step budget (checked by each verify()).
  explicit Verifier(const VerifyOptions& opt = VerifyOptions{}) : opt_(opt) {}
  /// The options every verify(pl) uses.
  const VerifyOptions& options() const { return opt_; }
  /// Replaces the options.
  void set_options(const VerifyOptions& opt) { opt_ = opt; }
  /// verify_attitude(pl, options()).
  template <class PlanT>
  Result<AttitudeCheck> verify(const PlanT& pl) {
    return verify(pl, opt_);
  }

  /// Eq. 3 integrated by CVODE along the plan's joint motion q(t), q_dot(t):
  ///   theta0_dot = -((D_1 + D_2) q1_dot + D_2 q2_dot) / D,
  /// whose denominator D = D_0 + D_1 + D_2 (the system's inertia about its CM with the joints locked) is a
  /// principal minor of a positive definite inertia: the ODE is regular for every configuration and
  /// mount point. Compared with the plan's theta_0(t) at opt.n_check uniform times and with the goal.
  template <class PlanT>
  Result<AttitudeCheck> verify(const PlanT& pl, const VerifyOptions& opt) {
    const auto probe = evaluate(pl, pl.T);
    if (!probe) return forward_error<AttitudeCheck>(probe.status);
    const InertiaConstants<double> k = inertia_constants(pl.params.template cast<double>());
    using V1 = Eigen::Matrix<double, 1, 1>;
    // cppcheck-suppress constParameter ; dy is written through Eigen's operator(), which cppcheck cannot see
    auto rhs = [&](double t, const V1&, V1& dy) {
      Vector3<double> th, thd;
      if (!detail::verify_motion(pl, t, th, thd)) return false;
      const Vector2<double> q = relative_angles(th), qd = relative_angles(thd);
      const DTerms<double> d = d_terms(k, q);
      dy(0) = -((d.Dj(1) + d.Dj(2)) * qd(0) + d.Dj(2) * qd(1)) / d.D;  // Eq. 3
      return true;
    };
    double max_err = 0, last_err = 0, last = 0;
    auto observe = [&](int, double t, const V1& y) {
      double e = std::fabs(y(0) - detail::verify_theta0(pl, t));
      if (std::isnan(e)) e = std::numeric_limits<double>::infinity();
      if (!(e <= max_err)) max_err = e;
      last_err = e;
      last = y(0);
    };
    const auto r = ode_.integrate(rhs, V1(double(pl.theta_in(0))), double(pl.T), opt, observe);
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

 private:
  VerifyOptions opt_;
  OdeIntegrator<1, OdeRhs::TimeOnly> ode_;  // Eq. 3 along the plan: theta_0 does not enter its right-hand side
};

/// Independent check of a plan's attitude (Verifier::verify): Eq. 3 integrated by CVODE along the plan's
/// joint motion and compared with the plan's theta_0(t) (Eq. 26a) and with the requested goal.
/// PlanT: any plan with evaluate(pl, t), T, theta_in, theta_fin and params (Plan, GeneralPlan, AnyPlan).
/// Uses the calling thread's verifier (kept between calls: no CVODE set-up after the first).
namespace detail {
/// The calling thread's Verifier (made on first use, freed at thread exit), or nullptr while it is busy.
struct ThreadVerifier {
  Verifier* v = nullptr;
  ThreadVerifier() {
    thread_local Verifier tl;
    thread_local bool tl_busy = false;
    if (!tl_busy) {
      tl_busy = true;
      v = &tl;
      busy_ = &tl_busy;
    }
  }
  ~ThreadVerifier() {
    if (busy_) *busy_ = false;
  }
  ThreadVerifier(const ThreadVerifier&) = delete;
  ThreadVerifier& operator=(const ThreadVerifier&) = delete;
  ThreadVerifier(ThreadVerifier&&) = delete;             ///< not movable: it owns CVODE's memory
  ThreadVerifier& operator=(ThreadVerifier&&) = delete;  ///< not movable

 private:
  bool* busy_ = nullptr;
};
}  // namespace detail

template <class PlanT>
Result<AttitudeCheck> verify_attitude(const PlanT& pl, const VerifyOptions& opt = VerifyOptions{}) {
  detail::ThreadVerifier tl;
  if (tl.v) return tl.v->verify(pl, opt);
  Verifier local;  // re-entered from inside a check: a fresh verifier
  return local.verify(pl, opt);
}

}  // namespace ffplan
