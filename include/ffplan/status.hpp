// ffplan: result codes and small result types shared by every fallible call.
// No heap, no exceptions: a Status carries an enum code, a pointer to a static message and, where
// one input is at fault, the index of the offending component.
#pragma once

namespace ffplan {

/// What kind of failure a code is: the caller's input, a goal that no plan of the requested kind
/// reaches, a numerical method that gave up, or a call interrupted by its caller.
enum class ErrorCategory : int {
  None = 0,    ///< not a failure (ErrorCode::Ok)
  Input,       ///< an argument is out of its domain or malformed: fix the call
  Infeasible,  ///< the inputs are valid but no plan of the requested kind exists
  Numerical,   ///< a numerical method failed or ran out of its work budget
  Interrupted, ///< the caller's cancel hook asked to stop
};

/// The one table of error codes: X(name, category, description). The order is the numbering, which
/// is stable (it is exposed to Python): new codes are appended.
#define FFPLAN_ERROR_CODES(X)                                                                                  \
  X(Ok, None, "success")                                                                                       \
  X(ParamNotFinite, Input, "a mass, inertia or length is NaN or infinite")                                     \
  X(MassNotPositive, Input, "a mass m_i <= 0")                                                                 \
  X(InertiaNotPositive, Input, "an inertia I_i <= 0")                                                          \
  X(LengthNegative, Input, "a length l_i or r_i < 0")                                                          \
  X(MountNotAtCM, Input, "a CM-mount (r0 = 0) function was called with r0 != 0")                               \
  X(DegenerateCoupling, Input, "alpha3 = 0 (forearm CM on the joint 2 axis): v carries no shape information")  \
  X(AngleNotFinite, Input, "an angle, u, v or w is NaN or infinite")                                           \
  X(InverseOutOfDomain, Input, "|(v - alpha1) / (2 alpha3)| > 1 (Eq. 27): no configuration has this v")        \
  X(BranchInvalid, Input, "branch sign is neither +1 nor -1")                                                  \
  X(DurationInvalid, Input, "T outside [1e-6, 1e9] s or not finite")                                           \
  X(ShapeNotFinite, Input, "a free shape coefficient (b4, ...) is NaN or infinite")                            \
  X(JointDoesNotMove, Input, "theta1 (or arg Z) does not move: w cannot be the path parameter")                \
  X(SingularEndpoint, Input, "|h| = 1 (or a fold) at the start or goal: the branch is undefined there")        \
  X(DifferentBranches, Infeasible, "start and goal lie on different branches or sheets")                       \
  X(HOutOfRange, Infeasible, "|h(w)| reaches 1 on the path (Eq. 27 violated)")                                 \
  X(TimeNotFinite, Input, "a time is NaN or infinite")                                                         \
  X(Unreachable, Infeasible, "no final attitude / no shape satisfies Eq. 27 with the given bounds")            \
  X(BoundsInvalid, Input, "b4 bounds not ordered or NaN")                                                      \
  X(ToleranceInvalid, Input, "a tolerance or solver option is not positive and finite")                        \
  X(SolverFailure, Numerical, "SUNDIALS CVODE or an LP solver failed")                                         \
  X(ChartBoundary, Input, "|Z| ~ 0: w = arg Z is undefined there")                                             \
  X(SingularJacobian, Infeasible, "the path meets a fold of the transform (d(u,v,w)/dtheta singular)")         \
  X(NoConvergence, Numerical, "an iterative method (Newton, Gauss-Newton) did not converge")                   \
  X(ParamOutOfRange, Input, "a mass or inertia outside [1e-12, 1e12] or a length above 1e6 m")                 \
  X(AngleOutOfRange, Input, "an angle beyond +-1e4 rad")                                                       \
  X(GoalOnOtherSheet, Infeasible, "the continuation ends on another solution of (u, v, w)_fin")                \
  X(DegreeInvalid, Input, "the degree of u(w) is outside 4..11")                                               \
  X(OptionInvalid, Input, "a grid size or count option is out of its range")                                   \
  X(RateOutOfRange, Input, "a rate or acceleration is NaN, infinite or beyond 1e6 rad/s (rad/s^2: 1e12)")      \
  X(GoalMissed, Numerical, "the plan does not end at its goal within tolerance (a conditioning failure)")      \
  X(WorkLimit, Numerical, "a call exceeded its work budget (steps, iterations or samples)")                    \
  X(PlanInvalid, Input, "the plan was not made by a planner (default-constructed)")                            \
  X(ParamsMismatch, Input, "parameters given with a plan differ from the plan's own")                          \
  X(Interrupted, Interrupted, "the caller's cancel hook asked to stop")                                        \
  X(MethodInvalid, Input, "the requested method or shape does not apply to this mount point")                  \
  X(MarginTooSmall, Infeasible, "the best plan's margin min(1 - |h|) is below the requested min_margin")       \
  X(LimitsInvalid, Input, "an actuator or joint limit is NaN, not > 0, or a joint range has lo >= hi")          \
  X(JointRangeViolated, Infeasible, "the path leaves a joint-angle range: no timing can meet it")                \
  X(RetimingStalled, Infeasible, "the time-optimal profile needs s_dot = 0 on a whole interval of the path")      \
  X(SegmentBudget, Infeasible, "no maneuver within the allowed number of segments reaches the goal")            \
  X(GoalOutsideJointRange, Input, "the start or goal configuration lies outside the joint-angle ranges")

/// Every way an ffplan call can fail. Ok is zero.
enum class ErrorCode : int {
#define FFPLAN_X_ENUM(name, cat, desc) name,
  FFPLAN_ERROR_CODES(FFPLAN_X_ENUM)
#undef FFPLAN_X_ENUM
};

/// Number of error codes (Ok included).
constexpr int kErrorCodeCount = 0
#define FFPLAN_X_COUNT(name, cat, desc) +1
    FFPLAN_ERROR_CODES(FFPLAN_X_COUNT)
#undef FFPLAN_X_COUNT
    ;

/// Stable short name of a code (for logs and the Python enum).
constexpr const char* to_string(ErrorCode c) {
  switch (c) {
#define FFPLAN_X_NAME(name, cat, desc) \
  case ErrorCode::name: return #name;
    FFPLAN_ERROR_CODES(FFPLAN_X_NAME)
#undef FFPLAN_X_NAME
  }
  return "Unknown";
}

/// One-line description of what a code means (not the message of a particular failure).
constexpr const char* describe(ErrorCode c) {
  switch (c) {
#define FFPLAN_X_DESC(name, cat, desc) \
  case ErrorCode::name: return desc;
    FFPLAN_ERROR_CODES(FFPLAN_X_DESC)
#undef FFPLAN_X_DESC
  }
  return "unknown error code";
}

/// The category of a code.
constexpr ErrorCategory category(ErrorCode c) {
  switch (c) {
#define FFPLAN_X_CAT(name, cat, desc) \
  case ErrorCode::name: return ErrorCategory::cat;
    FFPLAN_ERROR_CODES(FFPLAN_X_CAT)
#undef FFPLAN_X_CAT
  }
  return ErrorCategory::Numerical;
}

/// Stable short name of a category.
constexpr const char* to_string(ErrorCategory c) {
  switch (c) {
    case ErrorCategory::None: return "None";
    case ErrorCategory::Input: return "Input";
    case ErrorCategory::Infeasible: return "Infeasible";
    case ErrorCategory::Numerical: return "Numerical";
    case ErrorCategory::Interrupted: return "Interrupted";
  }
  return "Unknown";
}

/// Outcome of a fallible call: a code, a static human-readable message (never null) and, when one
/// component of an input is at fault, its index (-1 otherwise). For SystemParams fields the index is
/// 3 * group + body with groups m, I, l, r (so 4 is I1, 9 is r0).
struct [[nodiscard]] Status {
  ErrorCode code = ErrorCode::Ok;  ///< what went wrong (Ok on success)
  const char* message = "ok";      ///< static human-readable message, never null
  int index = -1;                  ///< the offending input component, -1 when none

  /// The call succeeded (code == ErrorCode::Ok).
  constexpr bool ok() const { return code == ErrorCode::Ok; }
  /// Same as ok().
  constexpr explicit operator bool() const { return ok(); }
  /// The category of code.
  constexpr ErrorCategory category() const { return ffplan::category(code); }

  /// The Status of a successful call.
  static constexpr Status success() { return Status{}; }
  /// A failure with code c, static message msg and the offending component index (-1: none).
  static constexpr Status error(ErrorCode c, const char* msg, int index = -1) { return Status{c, msg, index}; }
};

/// A value together with the Status of the call that produced it. When !ok() the value is
/// default-initialised: it carries nothing (diagnostics of a failure travel in explicit fields of
/// the call's report, never in a failed value).
template <class T>
struct [[nodiscard]] Result {
  T value{};        ///< the result (default-initialised when !ok())
  Status status{};  ///< the Status of the call

  /// The call succeeded.
  constexpr bool ok() const { return status.ok(); }
  /// Same as ok().
  constexpr explicit operator bool() const { return ok(); }
  /// status.message.
  constexpr const char* message() const { return status.message; }
  /// status.code.
  constexpr ErrorCode code() const { return status.code; }
  /// status.category().
  constexpr ErrorCategory category() const { return status.category(); }
};

/// A successful Result holding v.
template <class T>
constexpr Result<T> make_result(const T& v) {
  return Result<T>{v, Status::success()};
}
/// A failed Result (default value) with code c and static message msg.
template <class T>
constexpr Result<T> make_error(ErrorCode c, const char* msg, int index = -1) {
  return Result<T>{T{}, Status::error(c, msg, index)};
}
/// A failed Result of type T carrying the Status of another call.
template <class T>
constexpr Result<T> forward_error(const Status& st) {
  return Result<T>{T{}, st};
}

}  // namespace ffplan
