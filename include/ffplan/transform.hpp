// ffplan: the (u, v, w) transform of Section III.B for an arm mounted on the spacecraft CM
// (r_0 = 0), which maps the momentum constraint (Eq. 5) to du + v dw = 0 (Eq. 7).
#pragma once

#include <cmath>
#include <limits>

#include "ffplan/dynamics.hpp"
#include "ffplan/ranges.hpp"
#include "ffplan/status.hpp"

namespace ffplan {

/// pi in Scalar.
template <class Scalar>
constexpr Scalar pi() {
  return Scalar(3.141592653589793238462643383279502884L);
}

/// alpha_0..alpha_3 of Eq. 22 (the CM-mount Pfaffian, Eq. 21: P = a0, Q = a1 + a3 c, R = a2 + a3 c).
template <class Scalar>
struct CmCoefficients {
  Scalar alpha0 /**< Eq. 22a, kg m^2 */, alpha1 /**< Eq. 22b, kg m^2 */, alpha2 /**< Eq. 22c, kg m^2 */,
      alpha3;  ///< Eq. 22d, kg m^2
};

/// The CM-mount coefficients of p, Eq. 22a-d. Fails for invalid parameters, r_0 != 0, or alpha_3 == 0.
template <class Scalar>
Result<CmCoefficients<Scalar>> cm_coefficients(const SystemParams<Scalar>& p) {
  using R = Result<CmCoefficients<Scalar>>;
  const Status st = p.validate();
  if (!st) return R{{}, st};
  if (p.r(0) != Scalar(0))
    return make_error<CmCoefficients<Scalar>>(
        ErrorCode::MountNotAtCM, "the CM-mount transform (Eqs. 21-27) needs r0 = 0 (arm mounted on the spacecraft CM)");
  const InertiaConstants<Scalar> k = inertia_constants(p);
  CmCoefficients<Scalar> a{k.d00, k.d11, k.d22, k.k12};  // Eq. 22a, 22b, 22c, 22d
  if (!(a.alpha3 > Scalar(0)))
    return make_error<CmCoefficients<Scalar>>(
        ErrorCode::DegenerateCoupling,
        "alpha3 (Eq. 22d) is zero: with l2 = 0 or m1 r1 + m0 (l1 + r1) = 0 the CM transform cannot be inverted",
        p.l(2) == Scalar(0) ? 8 : 7);
  return make_result(a);
}



/// Which of the two inverse solutions theta_2 - theta_1 = sign * arccos(h) + 2 pi turns a pose is on.
/// sign = +1 is the branch printed in Eq. 26c (theta_2 - theta_1 in (0, pi)); sign = -1 the mirror pose.
struct Branch {
  int sign = 1;   ///< +1 or -1
  int turns = 0;  ///< the whole turns added to sign * arccos(h)
  /// Same sign and turns.
  bool operator==(const Branch& o) const { return sign == o.sign && turns == o.turns; }
  /// Not the same sign and turns.
  bool operator!=(const Branch& o) const { return !(*this == o); }
};

/// Branch of a configuration, from q_2 = theta_2 - theta_1. On the boundary (sin q_2 == 0, |h| = 1)
/// both branches meet; sign = +1 is returned there.
template <class Scalar>
Branch branch_of(const Vector3<Scalar>& theta) {
  using std::floor;
  using std::sin;
  const Scalar d = theta(2) - theta(1);
  Branch b;
  b.sign = sin(d) < Scalar(0) ? -1 : 1;
  b.turns = static_cast<int>(floor(d / (Scalar(2) * pi<Scalar>()) + Scalar(0.5)));
  return b;
}

/// Eq. 25a-c: (u, v, w) from the absolute angles (defined for every configuration).
template <class Scalar>
Vector3<Scalar> cm_forward(const CmCoefficients<Scalar>& a, const Vector3<Scalar>& theta) {
  using std::cos;
  using std::sin;
  const Scalar d = theta(1) - theta(2);
  return Vector3<Scalar>(a.alpha0 * theta(0) + a.alpha2 * theta(2) - a.alpha3 * sin(d),  // Eq. 25a
                         a.alpha1 + Scalar(2) * a.alpha3 * cos(d),                        // Eq. 25b
                         theta(1));                                                       // Eq. 25c
}

/// Eq. 31 at a point: h = (v - alpha_1) / (2 alpha_3) = cos(theta_1 - theta_2).
template <class Scalar>
Scalar cm_h(const CmCoefficients<Scalar>& a, Scalar v) {
  return (v - a.alpha1) / (Scalar(2) * a.alpha3);
}

/// Eq. 26a-c on the given branch; outside Eq. 27 (|h| > 1) it fails instead of returning NaN.
template <class Scalar>
Result<Vector3<Scalar>> cm_inverse(const CmCoefficients<Scalar>& a, Scalar u, Scalar v, Scalar w,
                                   Branch branch = Branch{}) {
  using std::acos;
  using std::fabs;
  using std::isfinite;
  using std::sqrt;
  if (!isfinite(u) || !isfinite(v) || !isfinite(w))
    return make_error<Vector3<Scalar>>(ErrorCode::AngleNotFinite, "u, v and w must be finite");
  if (branch.sign != 1 && branch.sign != -1)
    return make_error<Vector3<Scalar>>(ErrorCode::BranchInvalid, "branch must be +1 or -1");
  if (fabs(w) > Scalar(kMaxAngle) || branch.turns > 1000 || branch.turns < -1000)
    return make_error<Vector3<Scalar>>(ErrorCode::AngleOutOfRange, "w must be within +-1e4 rad and turns within +-1000");
  Scalar h = cm_h(a, v);
  // cm_forward of a stretched or folded arm (|cos| = 1) can land a few ulps outside [-1, 1]: snap.
  const Scalar snap = Scalar(8) * std::numeric_limits<Scalar>::epsilon();
  if (h > Scalar(1) && h <= Scalar(1) + snap) h = Scalar(1);
  if (h < Scalar(-1) && h >= Scalar(-1) - snap) h = Scalar(-1);
  if (!(h >= Scalar(-1) && h <= Scalar(1)))
    return make_error<Vector3<Scalar>>(ErrorCode::InverseOutOfDomain,
                                       "(v - alpha1) / (2 alpha3) is outside [-1, 1] (Eq. 27): no configuration has this v");
  const Scalar sg = Scalar(branch.sign);
  const Scalar phi = sg * acos(h);                                  // theta_2 - theta_1 - 2 pi turns
  const Scalar s = sg * sqrt((Scalar(1) - h) * (Scalar(1) + h));  // sin(phi)
  const Scalar theta2 = w + phi + Scalar(2) * pi<Scalar>() * Scalar(branch.turns);  // Eq. 26c
  const Scalar theta0 = (u - a.alpha2 * theta2 - a.alpha3 * s) / a.alpha0;          // Eq. 26a
  const Vector3<Scalar> theta(theta0, w, theta2);                                   // Eq. 26b
  if (!detail::all_finite(theta) || !detail::angles_in_range(theta))
    return make_error<Vector3<Scalar>>(ErrorCode::AngleOutOfRange,
                                       "the configuration with this (u, v, w) has an angle beyond +-1e4 rad");
  return make_result(theta);
}



/// Checked forward transform from parameters (Eq. 25).
template <class Scalar>
Result<Vector3<Scalar>> transform_forward(const SystemParams<Scalar>& p, const Vector3<Scalar>& theta) {
  const auto a = cm_coefficients(p);
  if (!a) return {{}, a.status};
  if (!detail::all_finite(theta))
    return make_error<Vector3<Scalar>>(ErrorCode::AngleNotFinite, "theta must be finite");
  if (!detail::angles_in_range(theta))
    return make_error<Vector3<Scalar>>(ErrorCode::AngleOutOfRange, "theta must be within +-1e4 rad");
  return make_result(cm_forward(a.value, theta));
}

/// Checked inverse transform from parameters (Eq. 26).
template <class Scalar>
Result<Vector3<Scalar>> transform_inverse(const SystemParams<Scalar>& p, Scalar u, Scalar v, Scalar w,
                                          Branch branch = Branch{}) {
  const auto a = cm_coefficients(p);
  if (!a) return {{}, a.status};
  return cm_inverse(a.value, u, v, w, branch);
}

}  // namespace ffplan
