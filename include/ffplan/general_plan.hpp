// ffplan: a planned maneuver for an arm mounted anywhere on the spacecraft (r_0 >= 0): the GeneralPlan made by
// the analytic planner (general_planner.hpp) or the numeric planner (numeric_planner.hpp), the diagnostics of a
// refusal, and the input checks both planners share. Header-only, Eigen only, fixed-size storage, no heap.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "ffplan/dynamics.hpp"
#include "ffplan/general_transform.hpp"
#include "ffplan/path.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/polynomial.hpp"
#include "ffplan/status.hpp"
#include "ffplan/timing.hpp"

namespace ffplan {

/// Which route made a GeneralPlan.
enum class PlanMethod : int {
  Analytic = 0,  ///< the (u, v, w) polynomial planner (plan_general)
  Numeric = 1,   ///< the shape-optimised joint path (plan_numeric)
};

/// Stable short name of a plan method: "analytic" or "numeric".
constexpr const char* to_string(PlanMethod m) { return m == PlanMethod::Analytic ? "analytic" : "numeric"; }

/// Number of stored knots of a GeneralPlan (continuation grid in s for Analytic, time grid for Numeric).
constexpr int kGeneralKnots = 256;
/// Most free shape coefficients per joint of the numeric planner (Legendre degrees 0..3).
constexpr int kNumericMaxShape = 4;
/// |theta_end - theta_fin|_inf above which the continuation is said to have landed on another solution, rad.
constexpr double kSheetTolerance = 1e-8;
/// Knot intervals whose fold distance (general_fold_distance) falls below kFoldRefineBelow are re-checked on
/// kFoldRefine sub-intervals.
constexpr double kFoldRefineBelow = 0.05;
constexpr int kFoldRefine = 32;  ///< sub-intervals of a re-checked knot interval

/// A planned rest-to-rest maneuver for any mount point. Plain data (about 7 kB): copy, store, evaluate anywhere.
template <class Scalar>
struct GeneralPlan {
  bool valid = false;  ///< true once made by a planner (a default-constructed plan is not evaluable)
  PlanMethod method = PlanMethod::Analytic;  ///< the route that made the plan (analytic transform or numeric)
  SystemParams<Scalar> params;               ///< the robot the plan was made for
  GeneralCoefficients<Scalar> c{};  ///< transform constants (valid when has_transform)
  bool has_transform = false;    ///< c holds the transform constants (set by the analytic route)
  InertiaConstants<Scalar> k{};  ///< inertia constants of params (Eq. A1)
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< absolute (theta_0, theta_1, theta_2) at t = 0
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< requested goal at t = T
  Scalar T = Scalar(1);  ///< duration of the maneuver, s

  // --- Analytic route ---
  Scalar w_in = 0 /**< w at t = 0, rad */, w_fin = 0 /**< w at t = T, rad */, u_in = 0 /**< u at t = 0 */,
      u_fin = 0 /**< u at t = T */, v_in = 0 /**< v at t = 0 */, v_fin = 0;  ///< v at t = T
  int w_turns = 0;          ///< extra turns of w added to the representative of arg Z_fin nearest w_in
  Scalar shape[kMaxShape] = {};  ///< shape[0] = b4 (coefficient of (w - w_in)^2 (w - w_fin)^2 in u(w))
  int n_shape = 1;          ///< number of shape coefficients used in shape[]
  PlanPoly<Scalar> g_s;     ///< u as a polynomial in s = (w - w_in) / (w_fin - w_in)
  PlanPoly<Scalar> v_s;     ///< v = -du/dw in s
  PlanPoly<Scalar> h_s;     ///< h = (v - v_mid) / v_half in s (|h| < 1 <=> v in the open annulus)
  Range<Scalar> v_range{};  ///< exact min / max of v on the path; arg_min / arg_max are w values
  Scalar v_mid = 0 /**< centre (v_min + v_max) / 2 of the open annulus of v */, v_half = 0;  ///< its half width
  int det_sign = 1;              ///< sign of det d(u, X, Y)/dtheta on the sheet followed
  Scalar min_fold_distance = 1;  ///< smallest general_fold_distance at the knots
  Scalar max_knot_jump = 0;      ///< largest |theta_k - theta_{k-1}|_inf between knots, rad
  Scalar end_mismatch = 0;       ///< |theta(knot K-1) - theta_fin|_inf, rad

  // --- Numeric route ---
  int n_numeric = 0;                                ///< shape terms per joint
  Scalar coef[2][kNumericMaxShape] = {};            ///< c_ij, rad (basis 64 s^3 (1-s)^3 P_j(2s - 1))
  Scalar residual = 0;                              ///< theta_0(T) - theta_0_fin from the quadrature, rad
  int iterations = 0;                               ///< Newton iterations the numeric solve took

  /// theta at the knots: s_k = k / (K - 1) (Analytic: s = (w - w_in)/dw; Numeric: s = t / T).
  Vector3<Scalar> knots[kGeneralKnots];

  /// The leading shape coefficient b4 = shape[0] (Analytic only).
  Scalar b4() const { return shape[0]; }
  /// The timing law: quintic for the analytic route (Eq. 17a), linear for the numeric one (its joint path in
  /// s = t / T starts and ends at rest by construction).
  TimingLaw<Scalar> timing() const {
    return TimingLaw<Scalar>{method == PlanMethod::Numeric ? TimingKind::Linear : TimingKind::Quintic, T};
  }
  /// min over the path of 1 - |h|: how far v stays from the annulus edges (Analytic only).
  Scalar margin() const {
    using std::fabs;
    const Scalar a = fabs((v_range.min - v_mid) / v_half), b = fabs((v_range.max - v_mid) / v_half);
    return Scalar(1) - (a > b ? a : b);
  }
};

/// What a general-mount planner found on its way, success or not (the explicit diagnostics of a refusal).
template <class Scalar>
struct GeneralDiagnostics {
  bool has_v_range = false;     ///< v_range was computed (the path got as far as the v-domain test)
  Range<Scalar> v_range{};      ///< exact min / max of v on the path; arg_min / arg_max are w values
  Scalar v_min = 0 /**< rho_min^2, lower end of the open annulus v must stay in */,
      v_max = 0;  ///< rho_max^2, upper end of the open annulus v must stay in
  Scalar min_fold_distance = 1; ///< smallest general_fold_distance met by the continuation
  Scalar end_mismatch = 0;      ///< |theta(end of continuation) - theta_fin|_inf, rad
  Scalar residual = 0;          ///< numeric planner: theta_0(T) - theta_0_fin, rad
  int iterations = 0;           ///< numeric planner: Gauss-Newton iterations
};

namespace detail {

template <class Scalar>
Status general_common_checks(const SystemParams<Scalar>& params, const Vector3<Scalar>& theta_in,
                             const Vector3<Scalar>& theta_fin, Scalar T) {
  using std::isfinite;
  const Status sp = params.validate();
  if (!sp) return sp;
  if (!isfinite(T) || !(T > Scalar(0)))
    return Status::error(ErrorCode::DurationInvalid, "duration T must be finite and > 0 s");
  if (!(T >= Scalar(kMinDuration) && T <= Scalar(kMaxDuration)))
    return Status::error(ErrorCode::DurationInvalid, "duration T must be in [1e-6, 1e9] s");
  if (!all_finite(theta_in)) return Status::error(ErrorCode::AngleNotFinite, "theta_in must be finite");
  if (!all_finite(theta_fin)) return Status::error(ErrorCode::AngleNotFinite, "theta_fin must be finite");
  if (!angles_in_range(theta_in)) return Status::error(ErrorCode::AngleOutOfRange, "theta_in must be within +-1e4 rad");
  if (!angles_in_range(theta_fin))
    return Status::error(ErrorCode::AngleOutOfRange, "theta_fin must be within +-1e4 rad");
  return Status::success();
}

}  // namespace detail

}  // namespace ffplan
