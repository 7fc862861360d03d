// Translation unit for `make lint`: includes the whole core and instantiates every entry point for float and
// double, so that clang-tidy and cppcheck analyse the template code (which is otherwise never compiled), and the
// CVODE verifier / simulator (verify.hpp, simulate.hpp) for both plan types. Never run; compiled by make lint only.
#include <ffplan/ffplan.hpp>
#include <ffplan/simulate.hpp>
#include <ffplan/verify.hpp>

namespace ffplan_lint {
using namespace ffplan;

template <class S>
int use_all() {
  const SystemParams<S> p = SystemParams<S>::paper_example();
  SystemParams<S> q = p;
  q.r(0) = S(0.5);
  const Vector3<S> a(S(0.17), S(0.70), S(0.79)), b(S(-0.79), S(1.05), S(1.22));
  int ok = 0;
  ok += p.validate().ok();
  const InertiaConstants<S> k = inertia_constants(p);
  const Vector2<S> qq(S(0.3), S(0.2)), qd(S(0.1), S(-0.2)), qdd(S(1), S(2));
  ok += std::isfinite(d_terms(k, qq).D) + std::isfinite(d_terms_absolute(p, a).D);
  ok += reduced_inertia(p, qq).allFinite() + coriolis(p, qq, qd).allFinite() + joint_torques(p, qq, qd, qdd).allFinite();
  ok += pfaffian(p, a).allFinite() + std::isfinite(angular_momentum(p, a, b)) + std::isfinite(spacecraft_rate(p, qq, qd));
  const auto f = transform_forward(p, a);
  ok += transform_inverse(p, f.value(0), f.value(1), f.value(2), branch_of(a)).ok();
  const auto r = plan(p, a, b, S(10), S(1));
  ok += evaluate(r.value, S(5)).ok() + (peaks(r.value).value.tau(0) > S(0));
  ok += plan_max_margin(p, a, b, S(10)).ok() + plan_max_margin(p, a, b, S(10), 7).ok();
  ok += max_margin_b4(p, a, b).ok();
  ok += b4_interval(p, a, b).ok() + reachable_attitudes(p, a, b(1), b(2)).ok();
  const S b4 = S(1);
  ok += cm_path_unchecked(p, a, b, &b4, 1).ok() + make_model(p).ok();
  const TimingPoint<S> tp = r.value.timing().at(S(3));
  ok += state_from(r.value.k, evaluate_path(r.value, tp.s), tp, S(3)).tau.allFinite();
  ok += (describe(ErrorCode::HOutOfRange)[0] != 0) + (category(ErrorCode::HOutOfRange) == ErrorCategory::Infeasible);
  const auto c = general_coefficients(q);
  ok += general_forward(c.value, a).allFinite() + transform_forward_general(q, a, S(0)).ok();
  ok += general_jacobian(c.value, a).ok() + general_rates(c.value, a, b).ok() + (general_fold_distance(c.value, a) > S(0));
  ok += general_inverse(c.value, S(1), S(1), S(0), a).ok();
  Vector3<S> uvw[4] = {general_forward(c.value, a), general_forward(c.value, a), general_forward(c.value, a),
                       general_forward(c.value, a)};
  Vector3<S> out[4];
  ok += general_track_path(c.value, uvw, 4, a, out).ok();
  static Limits<S> lim;  // limits and re-timing (static: the workspace and laws are large)
  static ToppWorkspace<S> ws;
  static RetimedPlan<Plan<S>> rp;
  lim.tau_max << S(1), S(1);
  lim.q_dot_max << S(0.5), S(0.5);
  ok += lim.validate().ok() + check_joint_ranges(r.value, lim).ok() + minimum_duration(r.value, lim).ok();
  ok += retime_quintic(r.value, lim, rp).ok() + retime_time_optimal(r.value, lim, ws, rp).ok();
  ok += retime_smooth(r.value, lim, ws, rp, S(0)).ok() + evaluate(rp, S(1)).ok() + (time_at(rp.law, S(0.5)) > S(0));
  if constexpr (sizeof(S) >= sizeof(double)) {  // double only: the general planners, the degree-n LP, the front door
    ok += max_margin_shape(p, a, b, 9).ok() + reachable_attitudes_degree(p, a, b(1), b(2), 7).ok();
    const auto g = plan_general(q, a, b, S(10), S(0));
    ok += evaluate(g.value, S(5)).ok() + peaks_general(g.value, 11).ok() + evaluate_path(g.value, S(0.5)).ok();
    GeneralDiagnostics<S> diag;
    ok += plan_general_with_shape(q, a, b, S(10), &b4, 1, 0, &diag).ok();
    const auto n = plan_numeric(q, a, b, S(10));
    ok += evaluate_general(n.value, S(5)).ok();
    ok += plan_general_max_margin(q, a, b, S(10)).ok() + b4_interval_general(q, a, b).ok();
    ok += reachable_attitudes_general(q, a, b(1), b(2)).ok();
    PlanReport<S> rep;
    const auto fd = plan(make_model(q).value, PlanRequest<S>::max_margin(a, b, S(10)), &rep);
    ok += evaluate(fd.value, S(5)).ok();
    ok += verify_attitude(r.value).ok() + verify_attitude(g.value).ok();
    ok += simulate(r.value, p).ok() + simulate(n.value, q).ok();
  } else {
    ok += verify_attitude(r.value).ok() + simulate(r.value, p.template cast<double>()).ok();
  }
  return ok;
}

template int use_all<float>();
template int use_all<double>();
}  // namespace ffplan_lint

int main() { return ffplan_lint::use_all<double>() + ffplan_lint::use_all<float>() > 0 ? 0 : 1; }
