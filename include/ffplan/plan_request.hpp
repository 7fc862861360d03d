// ffplan: the one front door for planning. A request (goal, duration, shape, method) and a validated
// model in; a plan of either mount and a report out (which planner ran, why a fallback happened, the
// margin and its warning, the measured end error, and the diagnostics of a refusal). The Python
// bindings and the CLI call this; C++ users get the same behaviour, the numeric fallback included.
#pragma once

#include <cmath>
#include <limits>

#include "ffplan/general_planner.hpp"
#include "ffplan/limits.hpp"
#include "ffplan/model.hpp"
#include "ffplan/planner.hpp"
#include "ffplan/margin.hpp"
#include "ffplan/reachability.hpp"

namespace ffplan {

/// Which planner a request asks for.
enum class MethodChoice : int {
  Auto = 0,      ///< analytic; for r0 > 0, the numeric planner when the analytic one refuses a valid goal
  Analytic = 1,  ///< the polynomial planner of Eqs. 28-30 (CM mount or corrected Eq. 19) only
  Numeric = 2,   ///< the numeric planner (joint paths shaped until theta_0(T) = theta_0_fin), any mount
};

/// How the free coefficients of u(w) are chosen.
enum class ShapeMode : int {
  MaxMargin = 0,  ///< by maximum margin min(1 - |h|) within the b4 bounds (Python: b4=None)
  Given = 1,      ///< the request's shape[0..degree-3) (shape[0] = b4)
};

/// Plans whose margin min(1 - |h|) is below this get PlanReport::low_margin (torques grow like
/// 1/sqrt(margin) near a stretched or folded arm).
constexpr double kLowMarginWarning = 1e-3;

/// What to plan.
template <class Scalar>
struct PlanRequest {
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< start (theta_0, theta_1, theta_2), rad
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< goal, rad
  Scalar T = Scalar(10);                                ///< duration, s
  ShapeMode shape_mode = ShapeMode::MaxMargin;  ///< how the shape is chosen (maximum margin, or given in shape)
  int degree = 4;                    ///< degree of u(w): 4 (the paper's quartic) .. 11
  Scalar shape[kMaxShape] = {};      ///< with ShapeMode::Given: e[0] = b4, then the higher coefficients
  B4Bounds<Scalar> bounds{};         ///< bounds on b4 for ShapeMode::MaxMargin (default: none)
  MethodChoice method = MethodChoice::Auto;  ///< which planner may run (analytic, numeric, or analytic then numeric)
  Scalar min_margin = Scalar(0);     ///< refuse (MarginTooSmall) a plan whose margin is below this, in [0, 1)
  /// Joint ranges q_lo, q_hi (rad) the path must keep (the torque, rate and acceleration bounds are not used by
  /// plan(): they concern the timing, see minimum_duration). ShapeMode::MaxMargin on the CM mount chooses the shape
  /// of largest margin that keeps them; every other plan is checked (JointRangeViolated). Default: no ranges.
  Limits<Scalar> limits{};

  /// A request for the paper's quartic with a given b4.
  static PlanRequest with_b4(const Vector3<Scalar>& a, const Vector3<Scalar>& b, Scalar T, Scalar b4) {
    PlanRequest r;
    r.theta_in = a;
    r.theta_fin = b;
    r.T = T;
    r.shape_mode = ShapeMode::Given;
    r.shape[0] = b4;
    return r;
  }
  /// A request with the shape chosen by maximum margin.
  static PlanRequest max_margin(const Vector3<Scalar>& a, const Vector3<Scalar>& b, Scalar T, int degree = 4) {
    PlanRequest r;
    r.theta_in = a;
    r.theta_fin = b;
    r.T = T;
    r.degree = degree;
    return r;
  }
};

/// A plan of either mount: the CM planner's Plan, or a GeneralPlan (offset mount, or the numeric planner).
template <class Scalar>
struct AnyPlan {
  bool valid = false;                          ///< true once made by a planner
  Mount mount = Mount::CenterOfMass;           ///< the mount of the robot planned for
  PlanMethod method = PlanMethod::Analytic;    ///< the planner that made the plan
  bool is_cm = false;          ///< cm holds the plan (CM mount, analytic); otherwise general does
  Plan<Scalar> cm{};              ///< the plan when is_cm
  GeneralPlan<Scalar> general{};  ///< the plan when !is_cm
  // The fields every plan has (for generic code: verify_attitude, simulate).
  SystemParams<Scalar> params;                          ///< the robot the plan was made for
  Vector3<Scalar> theta_in = Vector3<Scalar>::Zero();   ///< absolute (theta_0, theta_1, theta_2) at t = 0, rad
  Vector3<Scalar> theta_fin = Vector3<Scalar>::Zero();  ///< requested goal at t = T, rad
  Scalar T = Scalar(1);                                 ///< duration, s
};

/// What the front door did, on success and on refusal.
template <class Scalar>
struct PlanReport {
  PlanMethod method = PlanMethod::Analytic;  ///< the planner that made the plan (or refused last)
  bool fell_back = false;                    ///< the analytic planner refused and the numeric one planned
  ErrorCode fallback_code = ErrorCode::Ok;   ///< why the analytic planner refused (when fell_back)
  const char* fallback_message = "";        ///< the analytic planner's static message (when fell_back)
  bool has_margin = false;  ///< margin is defined (analytic plans)
  Scalar margin = 0;        ///< min over the path of 1 - |h| (v-annulus form for r0 > 0)
  bool low_margin = false;  ///< margin < kLowMarginWarning: expect large rates and torques
  Scalar end_error = 0;     ///< measured |theta(T) - theta_fin|_inf of the plan, rad
  bool has_h_range = false;  ///< h_range of a refused CM path with a given shape (HOutOfRange)
  Range<Scalar> h_range{};   ///< exact min / max of h on that path (valid when has_h_range)
  GeneralDiagnostics<Scalar> general{};  ///< what the general planners found (v range, folds, residual)
  /// JointRangeViolated: where the path (for the shape by maximum margin: the shape that comes closest) leaves a
  /// joint range; joint = -1 otherwise.
  RangeViolation<Scalar> range_violation{};
  /// With joint ranges, the shape by maximum margin and a CM plan: the margin without the ranges (valid when
  /// has_margin_free); margin - margin_free is what the ranges cost.
  bool has_margin_free = false;
  Scalar margin_free = 0;  ///< see has_margin_free
};

/// State of an AnyPlan at time t.
template <class Scalar>
Result<PlanState<Scalar>> evaluate(const AnyPlan<Scalar>& pl, Scalar t) {
  if (!pl.valid) return make_error<PlanState<Scalar>>(ErrorCode::PlanInvalid, "the plan was not made by a planner");
  return pl.is_cm ? evaluate(pl.cm, t) : evaluate(pl.general, t);
}

namespace detail {

template <class Scalar>
Status check_request(const PlanRequest<Scalar>& rq) {
  using std::isfinite;
  if (rq.degree < 4 || rq.degree > 3 + kMaxShape)
    return Status::error(ErrorCode::DegreeInvalid, "the degree of u(w) must be between 4 and 11");
  if (rq.shape_mode != ShapeMode::Given && rq.shape_mode != ShapeMode::MaxMargin)
    return Status::error(ErrorCode::OptionInvalid, "shape_mode must be Given or MaxMargin");
  if (rq.method != MethodChoice::Auto && rq.method != MethodChoice::Analytic && rq.method != MethodChoice::Numeric)
    return Status::error(ErrorCode::MethodInvalid, "method must be Auto, Analytic or Numeric");
  if (rq.shape_mode == ShapeMode::Given)
    for (int i = 0; i < rq.degree - 3; ++i)
      if (!isfinite(rq.shape[i]))
        return Status::error(ErrorCode::ShapeNotFinite, "b4 (free shape coefficient) must be finite", i);
  if (!isfinite(rq.min_margin) || rq.min_margin < Scalar(0) || !(rq.min_margin < Scalar(1)))
    return Status::error(ErrorCode::OptionInvalid, "min_margin must be in [0, 1)");
  const Status sr = check_ranges(rq.limits);
  if (!sr) return sr;
  if (rq.method == MethodChoice::Numeric && (rq.shape_mode == ShapeMode::Given || rq.degree != 4))
    return Status::error(ErrorCode::MethodInvalid,
                         "b4, degree and shape describe u(w) of the analytic planner; the numeric method plans the "
                         "joint path directly and takes none of them");
  return Status::success();
}

template <class Scalar>
AnyPlan<Scalar> wrap(const Model<Scalar>& model, const Plan<Scalar>* cm, const GeneralPlan<Scalar>* general) {
  AnyPlan<Scalar> a;
  a.valid = true;
  a.mount = model.mount;
  a.is_cm = cm != nullptr;
  if (cm) {
    a.cm = *cm;
    a.method = PlanMethod::Analytic;
    a.theta_in = cm->theta_in;
    a.theta_fin = cm->theta_fin;
    a.T = cm->T;
  } else {
    a.general = *general;
    a.method = general->method;
    a.theta_in = general->theta_in;
    a.theta_fin = general->theta_fin;
    a.T = general->T;
  }
  a.params = model.params;
  return a;
}

// The CM planner (Section III.B): exact, no fallback.
template <class Scalar>
Result<AnyPlan<Scalar>> plan_cm(const Model<Scalar>& model, const PlanRequest<Scalar>& rq, PlanReport<Scalar>& rep) {
  using R = AnyPlan<Scalar>;
  rep.method = PlanMethod::Analytic;
  if (!model.has_alpha) return forward_error<R>(model.transform_status);
  Result<Plan<Scalar>> r;
  if (rq.shape_mode == ShapeMode::Given) {
    r = plan_with_shape(model.params, rq.theta_in, rq.theta_fin, rq.T, rq.shape, rq.degree - 3);
    if (r.code() == ErrorCode::HOutOfRange) {
      const auto d = detail::cm_path_unchecked(model.alpha, model.params, rq.theta_in, rq.theta_fin, rq.shape, rq.degree - 3);
      if (d) {
        rep.has_h_range = true;
        rep.h_range = d.value.h_range;
      }
    }
  } else if (rq.limits.has_range(0) || rq.limits.has_range(1)) {
    r = plan_max_margin(model.params, rq.theta_in, rq.theta_fin, rq.T, rq.degree, rq.bounds, &rq.limits,
                        &rep.range_violation);
    if (r) {
      const auto f = plan_max_margin(model.params, rq.theta_in, rq.theta_fin, rq.T, rq.degree, rq.bounds);
      rep.has_margin_free = static_cast<bool>(f);
      if (f) rep.margin_free = f.value.margin();
    }
  } else {
    r = plan_max_margin(model.params, rq.theta_in, rq.theta_fin, rq.T, rq.degree, rq.bounds);
  }
  if (!r) return forward_error<R>(r.status);
  rep.has_margin = true;
  rep.margin = r.value.margin();
  return make_result(wrap<Scalar>(model, &r.value, nullptr));
}

// The general-mount planners: analytic (corrected Eq. 19), and the numeric planner as fallback or on request.
template <class Scalar>
Result<AnyPlan<Scalar>> plan_offset(const Model<Scalar>& model, const PlanRequest<Scalar>& rq, PlanReport<Scalar>& rep) {
  using R = AnyPlan<Scalar>;
  if (rq.method != MethodChoice::Numeric) {
    rep.method = PlanMethod::Analytic;
    Result<GeneralPlan<Scalar>> r;
    if (rq.shape_mode == ShapeMode::Given) {
      r = plan_general_with_shape(model.params, rq.theta_in, rq.theta_fin, rq.T, rq.shape, rq.degree - 3, 0,
                                  &rep.general);
    } else if (rq.degree != 4) {
      return make_error<R>(ErrorCode::MethodInvalid,
                           "the shape by maximum margin with degree > 4 is available for the CM mount (r0 = 0) only; "
                           "for r0 > 0 use degree 4, or give the shape");
    } else {
      r = plan_general_max_margin(model.params, rq.theta_in, rq.theta_fin, rq.T);
    }
    if (r) {
      rep.has_margin = true;
      rep.margin = r.value.margin();
      return make_result(wrap<Scalar>(model, nullptr, &r.value));
    }
    // Errors in the arguments themselves: no other planner can do better.
    if (rq.method == MethodChoice::Analytic || r.category() == ErrorCategory::Input) return forward_error<R>(r.status);
    rep.fell_back = true;
    rep.fallback_code = r.code();
    rep.fallback_message = r.message();
  }
  rep.method = PlanMethod::Numeric;
  const auto rn = plan_numeric(model.params, rq.theta_in, rq.theta_fin, rq.T, NumericOptions<Scalar>{}, &rep.general);
  if (!rn) return forward_error<R>(rn.status);
  return make_result(wrap<Scalar>(model, nullptr, &rn.value));
}

}  // namespace detail

/// Plans a request on a validated model: the CM planner for r0 = 0 (exact; never falls back), the
/// general-mount planner for r0 > 0 with the numeric planner as fallback (MethodChoice::Auto) when the
/// analytic one refuses a valid goal, or the numeric planner on request. Every plan ends at its goal
/// (kGoalTolerance; GoalMissed otherwise). With joint ranges in rq.limits: the CM mount's shape by maximum margin
/// is the best one that keeps them (plan_max_margin with limits); every plan is then checked (check_joint_ranges)
/// and refused with JointRangeViolated (report->range_violation: joint, time, value, bound) when it leaves them.
/// *report (optional) is filled on success and on refusal.
template <class Scalar>
Result<AnyPlan<Scalar>> plan(const Model<Scalar>& model, const PlanRequest<Scalar>& rq,
                             PlanReport<Scalar>* report = nullptr) {
  using std::fabs;
  PlanReport<Scalar> local;
  PlanReport<Scalar>& rep = report ? *report : local;
  rep = PlanReport<Scalar>{};
  const Status sq = detail::check_request(rq);
  if (!sq) return forward_error<AnyPlan<Scalar>>(sq);
  const bool cm = model.mount == Mount::CenterOfMass && rq.method != MethodChoice::Numeric;
  Result<AnyPlan<Scalar>> r;
  if constexpr (kHasDoublePrecision<Scalar>) {
    r = cm ? detail::plan_cm(model, rq, rep) : detail::plan_offset(model, rq, rep);
  } else {  // float: the CM planner only (the general-mount planners need double)
    r = cm ? detail::plan_cm(model, rq, rep)
           : make_error<AnyPlan<Scalar>>(ErrorCode::MethodInvalid,
                                         "the offset mount and the numeric planner need Scalar = double");
  }
  if (!r) return r;
  if (rq.limits.has_range(0) || rq.limits.has_range(1)) {  // every plan keeps the ranges (q2 of CM plans exactly)
    const Status sj = r.value.is_cm ? check_joint_ranges(r.value.cm, rq.limits, &rep.range_violation)
                                    : check_joint_ranges(r.value.general, rq.limits, &rep.range_violation);
    if (!sj) return forward_error<AnyPlan<Scalar>>(sj);
  }
  const auto end = evaluate(r.value, r.value.T);
  if (!end) return forward_error<AnyPlan<Scalar>>(end.status);
  rep.end_error = (end.value.theta - rq.theta_fin).cwiseAbs().maxCoeff();
  if (rep.has_margin) {
    rep.low_margin = rep.margin < Scalar(kLowMarginWarning);
    if (rep.margin < rq.min_margin)
      return make_error<AnyPlan<Scalar>>(ErrorCode::MarginTooSmall,
                                         "the plan's margin min(1 - |h|) is below the requested min_margin");
  }
  return r;
}

}  // namespace ffplan
