// ffplan: result codes and small result types shared by every fallible call.
// No heap, no exceptions: a Status carries an enum code and a pointer to a static message.
#pragma once

namespace ffplan {

/// Every way an ffplan call can fail. Ok is zero; the order is stable (it is exposed to Python).
enum class ErrorCode : int {
  Ok = 0,
  // SystemParams::validate()
  ParamNotFinite,      ///< a mass, inertia or length is NaN or infinite
  MassNotPositive,     ///< m_i <= 0
  InertiaNotPositive,  ///< I_i <= 0
  LengthNegative,      ///< l_i < 0 or r_i < 0
  // model / transform
  MountNotAtCM,        ///< the CM-mount transform or planner was asked for with r_0 != 0
  DegenerateCoupling,  ///< alpha_3 == 0 (forearm CM on joint 2 axis): v carries no shape information
  AngleNotFinite,      ///< an angle, u, v or w is NaN or infinite
  InverseOutOfDomain,  ///< |(v - alpha_1) / (2 alpha_3)| > 1 (Eq. 27 violated)
  BranchInvalid,       ///< branch is neither +1 nor -1
  // planner
  DurationInvalid,     ///< T <= 0 or not finite
  ShapeNotFinite,      ///< b_4 (or another free shape coefficient) is NaN or infinite
  JointDoesNotMove,    ///< theta_1_in == theta_1_fin: w cannot be used as the path parameter
  SingularEndpoint,    ///< |h| == 1 at the start or goal (arm stretched or folded): branch undefined
  DifferentBranches,   ///< theta_2 - theta_1 of start and goal lie in different branch cells
  HOutOfRange,         ///< |h(w)| >= 1 somewhere inside [w_in, w_fin] (Eq. 27 violated)
  TimeNotFinite,       ///< plan evaluated at a NaN or infinite time
  // reachability
  Unreachable,         ///< no final attitude / no b_4 satisfies Eq. 27 with the given bounds
  BoundsInvalid,       ///< b_4 bounds not ordered or not finite
  // verification (ffplan::verify)
  ToleranceInvalid,    ///< rtol or atol not positive and finite
  SolverFailure,       ///< SUNDIALS CVODE reported an error
  // general-mount transform (ffplan/general_transform.hpp); appended to keep the numbering stable
  ChartBoundary,       ///< |Z| ~ 0 (virtual-manipulator tip at the origin): w = arg Z is undefined there
  SingularJacobian,    ///< d(u, v, w)/dtheta is singular (a fold of the transform): rates / Newton undefined
  NoConvergence,       ///< the Newton inverse did not converge from the given start
  // input ranges (appended)
  ParamOutOfRange,     ///< a mass or inertia outside [1e-12, 1e12] or a length above 1e6 m
  AngleOutOfRange,     ///< an angle beyond +-1e4 rad (about 1600 turns)
  // general-mount planner (ffplan/general_planner.hpp; appended)
  GoalOnOtherSheet,    ///< continuation from theta_in ends on another solution of (u, v, w)_fin than theta_fin
  // actuator and joint limits (ffplan/limits.hpp, ffplan/time_optimal.hpp; appended)
  LimitsInvalid,       ///< a Limits bound is NaN, not > 0, or a joint range has lo >= hi (input)
  JointRangeViolated,  ///< the path leaves a joint-angle range: no timing can fix it (infeasible)
  TimingOptionInvalid, ///< a re-timing option is out of range (number of knots, smoothing window) (input)
  RetimingStalled,     ///< the time-optimal profile needs s_dot = 0 inside the path: no finite duration (infeasible)
};

/// Outcome of a fallible call: a code and a static, human-readable message (never null).
struct Status {
  ErrorCode code = ErrorCode::Ok;
  const char* message = "ok";

  constexpr bool ok() const { return code == ErrorCode::Ok; }
  constexpr explicit operator bool() const { return ok(); }

  static constexpr Status success() { return Status{}; }
  static constexpr Status error(ErrorCode c, const char* msg) { return Status{c, msg}; }
};

/// A value together with the Status of the call that produced it. The value is
/// default-initialised (and must not be used) when !ok().
template <class T>
struct Result {
  T value{};
  Status status{};

  constexpr bool ok() const { return status.ok(); }
  constexpr explicit operator bool() const { return ok(); }
  constexpr const char* message() const { return status.message; }
  constexpr ErrorCode code() const { return status.code; }
};

template <class T>
constexpr Result<T> make_result(const T& v) {
  return Result<T>{v, Status::success()};
}
template <class T>
constexpr Result<T> make_error(ErrorCode c, const char* msg) {
  return Result<T>{T{}, Status::error(c, msg)};
}

/// Stable short name of a code (for logs and the Python enum).
constexpr const char* to_string(ErrorCode c) {
  switch (c) {
    case ErrorCode::Ok: return "Ok";
    case ErrorCode::ParamNotFinite: return "ParamNotFinite";
    case ErrorCode::MassNotPositive: return "MassNotPositive";
    case ErrorCode::InertiaNotPositive: return "InertiaNotPositive";
    case ErrorCode::LengthNegative: return "LengthNegative";
    case ErrorCode::MountNotAtCM: return "MountNotAtCM";
    case ErrorCode::DegenerateCoupling: return "DegenerateCoupling";
    case ErrorCode::AngleNotFinite: return "AngleNotFinite";
    case ErrorCode::InverseOutOfDomain: return "InverseOutOfDomain";
    case ErrorCode::BranchInvalid: return "BranchInvalid";
    case ErrorCode::DurationInvalid: return "DurationInvalid";
    case ErrorCode::ShapeNotFinite: return "ShapeNotFinite";
    case ErrorCode::JointDoesNotMove: return "JointDoesNotMove";
    case ErrorCode::SingularEndpoint: return "SingularEndpoint";
    case ErrorCode::DifferentBranches: return "DifferentBranches";
    case ErrorCode::HOutOfRange: return "HOutOfRange";
    case ErrorCode::TimeNotFinite: return "TimeNotFinite";
    case ErrorCode::Unreachable: return "Unreachable";
    case ErrorCode::BoundsInvalid: return "BoundsInvalid";
    case ErrorCode::ToleranceInvalid: return "ToleranceInvalid";
    case ErrorCode::SolverFailure: return "SolverFailure";
    case ErrorCode::ChartBoundary: return "ChartBoundary";
    case ErrorCode::SingularJacobian: return "SingularJacobian";
    case ErrorCode::NoConvergence: return "NoConvergence";
    case ErrorCode::ParamOutOfRange: return "ParamOutOfRange";
    case ErrorCode::AngleOutOfRange: return "AngleOutOfRange";
    case ErrorCode::GoalOnOtherSheet: return "GoalOnOtherSheet";
    case ErrorCode::LimitsInvalid: return "LimitsInvalid";
    case ErrorCode::JointRangeViolated: return "JointRangeViolated";
    case ErrorCode::TimingOptionInvalid: return "TimingOptionInvalid";
    case ErrorCode::RetimingStalled: return "RetimingStalled";
  }
  return "Unknown";
}

}  // namespace ffplan
