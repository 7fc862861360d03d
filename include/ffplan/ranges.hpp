// ffplan: the one range policy for inputs and outputs of every entry point. Beyond these ranges
// trigonometry loses all precision, turn counts overflow, or products of the supported parameters and
// rates overflow double; a value outside them is refused (never turned into inf or NaN).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "ffplan/status.hpp"

namespace ffplan {

/// Largest angle magnitude accepted anywhere, rad (about 1600 turns).
constexpr double kMaxAngle = 1e4;
/// Largest joint or body rate accepted, rad/s.
constexpr double kMaxRate = 1e6;
/// Largest joint or body acceleration accepted, rad/s^2.
constexpr double kMaxAcceleration = 1e12;

/// True for scalar types with at least double precision. Entry points whose tolerances are set for
/// double (the degree-n LP, the general-mount planners and their reachability) refuse other types at
/// compile time.
template <class Scalar>
constexpr bool kHasDoublePrecision = sizeof(Scalar) >= sizeof(double);

namespace detail {
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& x) {
  using std::isfinite;
  for (int i = 0; i < x.size(); ++i)
    if (!isfinite(x(i))) return false;
  return true;
}
template <class Derived>
bool all_within(const Eigen::MatrixBase<Derived>& x, double limit) {
  using std::fabs;
  using Scalar = typename Derived::Scalar;
  for (int i = 0; i < x.size(); ++i)
    if (!(fabs(x(i)) <= Scalar(limit))) return false;
  return true;
}
template <class Derived>
bool angles_in_range(const Eigen::MatrixBase<Derived>& x) {
  return all_within(x, kMaxAngle);
}
template <class Derived>
int first_outside(const Eigen::MatrixBase<Derived>& x, double limit) {
  using std::fabs;
  using std::isfinite;
  using Scalar = typename Derived::Scalar;
  for (int i = 0; i < x.size(); ++i)
    if (!isfinite(x(i)) || !(fabs(x(i)) <= Scalar(limit))) return i;
  return -1;
}
}  // namespace detail

/// Angles (absolute or relative): finite and within +-kMaxAngle. The index is the offending component.
template <class Derived>
Status check_angles(const Eigen::MatrixBase<Derived>& x) {
  const int i = detail::first_outside(x, kMaxAngle);
  if (i < 0) return Status::success();
  using std::isfinite;
  if (!isfinite(x(i))) return Status::error(ErrorCode::AngleNotFinite, "an angle is not finite", i);
  return Status::error(ErrorCode::AngleOutOfRange, "an angle is beyond +-1e4 rad", i);
}

/// Rates: finite and within +-kMaxRate rad/s.
template <class Derived>
Status check_rates(const Eigen::MatrixBase<Derived>& x) {
  const int i = detail::first_outside(x, kMaxRate);
  if (i < 0) return Status::success();
  return Status::error(ErrorCode::RateOutOfRange, "a rate is not finite or beyond +-1e6 rad/s", i);
}

/// Accelerations: finite and within +-kMaxAcceleration rad/s^2.
template <class Derived>
Status check_accelerations(const Eigen::MatrixBase<Derived>& x) {
  const int i = detail::first_outside(x, kMaxAcceleration);
  if (i < 0) return Status::success();
  return Status::error(ErrorCode::RateOutOfRange, "an acceleration is not finite or beyond +-1e12 rad/s^2", i);
}

}  // namespace ffplan
