// ffplan: physical parameters of the planar spacecraft + 2-link arm (paper Fig. 1, Table 1).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "ffplan/status.hpp"

namespace ffplan {

/// Masses, inertias and lengths of body 0 (spacecraft), 1 (upper arm), 2 (forearm).
/// l_i: joint i to CM of body i; r_i: CM of body i to joint i+1 (r_0: spacecraft CM to joint 1;
/// r_0 = 0 is the "mounted on the spacecraft CM" case of Section III.B). SI units.
template <class Scalar>
struct SystemParams {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;  ///< one value per body 0, 1, 2
  Vec3 m = Vec3::Ones();  ///< kg
  Vec3 I = Vec3::Ones();  ///< kg m^2, about each body's CM
  Vec3 l = Vec3::Zero();  ///< m
  Vec3 r = Vec3::Zero();  ///< m

  /// m_0 + m_1 + m_2, kg.
  Scalar total_mass() const { return m.sum(); }

  /// Table 1 of the paper (r_0 = 0: arm mounted on the spacecraft CM).
  static SystemParams paper_example() {
    SystemParams p;
    p.m << Scalar(40), Scalar(4), Scalar(3);
    p.I << Scalar(1.667), Scalar(0.333), Scalar(0.250);
    p.l << Scalar(0.5), Scalar(0.5), Scalar(0.5);
    p.r << Scalar(0), Scalar(0.5), Scalar(0.5);
    return p;
  }

  /// The same parameters in scalar type Other.
  template <class Other>
  SystemParams<Other> cast() const {
    SystemParams<Other> o;
    o.m = m.template cast<Other>();
    o.I = I.template cast<Other>();
    o.l = l.template cast<Other>();
    o.r = r.template cast<Other>();
    return o;
  }

  /// Checks every field; the first failure is reported with a message naming the field.
  /// Supported ranges (so that no derived quantity overflows): masses and inertias in
  /// [1e-12, 1e12], lengths in [0, 1e6] m.
  Status validate() const;
};

namespace detail {
// Messages per field: [field][0] not finite, [1] not positive / negative, [2] outside the supported range.
inline const char* const kParamMessages[12][3] = {
    {"m0 (spacecraft mass) is not finite", "m0 (spacecraft mass) must be > 0", "m0 (spacecraft mass) must be in [1e-12, 1e12] kg"},
    {"m1 (upper-arm mass) is not finite", "m1 (upper-arm mass) must be > 0", "m1 (upper-arm mass) must be in [1e-12, 1e12] kg"},
    {"m2 (forearm mass) is not finite", "m2 (forearm mass) must be > 0", "m2 (forearm mass) must be in [1e-12, 1e12] kg"},
    {"I0 (spacecraft inertia) is not finite", "I0 (spacecraft inertia) must be > 0", "I0 (spacecraft inertia) must be in [1e-12, 1e12] kg m^2"},
    {"I1 (upper-arm inertia) is not finite", "I1 (upper-arm inertia) must be > 0", "I1 (upper-arm inertia) must be in [1e-12, 1e12] kg m^2"},
    {"I2 (forearm inertia) is not finite", "I2 (forearm inertia) must be > 0", "I2 (forearm inertia) must be in [1e-12, 1e12] kg m^2"},
    {"l0 (spacecraft length l0) is not finite", "l0 (spacecraft length l0) must be >= 0", "l0 (spacecraft length l0) must be <= 1e6 m"},
    {"l1 (joint 1 to upper-arm CM) is not finite", "l1 (joint 1 to upper-arm CM) must be >= 0", "l1 (joint 1 to upper-arm CM) must be <= 1e6 m"},
    {"l2 (joint 2 to forearm CM) is not finite", "l2 (joint 2 to forearm CM) must be >= 0", "l2 (joint 2 to forearm CM) must be <= 1e6 m"},
    {"r0 (spacecraft CM to joint 1) is not finite", "r0 (spacecraft CM to joint 1) must be >= 0", "r0 (spacecraft CM to joint 1) must be <= 1e6 m"},
    {"r1 (upper-arm CM to joint 2) is not finite", "r1 (upper-arm CM to joint 2) must be >= 0", "r1 (upper-arm CM to joint 2) must be <= 1e6 m"},
    {"r2 (forearm CM to end effector) is not finite", "r2 (forearm CM to end effector) must be >= 0", "r2 (forearm CM to end effector) must be <= 1e6 m"},
};
}  // namespace detail

template <class Scalar>
Status SystemParams<Scalar>::validate() const {
  using std::isfinite;
  const Vec3* groups[4] = {&m, &I, &l, &r};
  for (int g = 0; g < 4; ++g) {
    for (int i = 0; i < 3; ++i) {
      const Scalar x = (*groups[g])(i);
      const int field = 3 * g + i;
      if (!isfinite(x)) return Status::error(ErrorCode::ParamNotFinite, detail::kParamMessages[field][0], field);
      if (g == 0 && !(x > Scalar(0)))
        return Status::error(ErrorCode::MassNotPositive, detail::kParamMessages[field][1], field);
      if (g == 1 && !(x > Scalar(0)))
        return Status::error(ErrorCode::InertiaNotPositive, detail::kParamMessages[field][1], field);
      if (g >= 2 && x < Scalar(0))
        return Status::error(ErrorCode::LengthNegative, detail::kParamMessages[field][1], field);
      const bool in_range = g < 2 ? (x >= Scalar(1e-12) && x <= Scalar(1e12)) : (x <= Scalar(1e6));
      if (!in_range) return Status::error(ErrorCode::ParamOutOfRange, detail::kParamMessages[field][2], field);
    }
  }
  return Status::success();
}

}  // namespace ffplan
