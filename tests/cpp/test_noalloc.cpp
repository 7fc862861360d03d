// No heap, measured: every core entry point runs with zero dynamic allocations.
//
// Two independent checks, both active around every call:
//  1. global operator new / delete (every form) and malloc / calloc / realloc / free / aligned_alloc /
//     posix_memalign / memalign are replaced by counting versions (glibc: forwarded to __libc_malloc and
//     friends); the count must not move while a call runs;
//  2. the translation unit is compiled with -DEIGEN_RUNTIME_NO_MALLOC and Eigen::internal::set_is_malloc_allowed
//     (false) is in force around the calls, so any Eigen heap allocation asserts (NDEBUG is undefined below so that
//     eigen_assert is live even in a Release build).
// Each call must also succeed (or fail with the expected code), so that its deep paths really ran.
// To cover a new entry point: add one line to the list in cases<Scalar>() (any Scalar) or double_cases() (double
// only): a name and a lambda returning true when the call behaved as expected. Own main, no Catch2 (Catch2
// allocates). Not built under the sanitizers (they replace malloc themselves).
#undef NDEBUG
#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "compile with -DEIGEN_RUNTIME_NO_MALLOC"
#endif

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <ffplan/ffplan.hpp>

// ---------------------------------------------------------------------------------------------------------------
// Counting allocator.
namespace {
volatile bool g_armed = false;   // count only while a call under test runs
volatile long g_allocs = 0;      // allocations (new, malloc, calloc, realloc, aligned) while armed
volatile long g_frees = 0;       // frees while armed

inline void note_alloc() {
  if (g_armed) g_allocs = g_allocs + 1;
}
inline void note_free(void* p) {
  if (g_armed && p) g_frees = g_frees + 1;
}
}  // namespace

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
void* __libc_memalign(size_t, size_t);

void* malloc(size_t n) {
  note_alloc();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  note_alloc();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  note_alloc();
  return __libc_realloc(p, n);
}
void free(void* p) {
  note_free(p);
  __libc_free(p);
}
void* memalign(size_t a, size_t n) {
  note_alloc();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  note_alloc();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  note_alloc();
  void* p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}

namespace {
void* counted_new(std::size_t n) {
  note_alloc();
  void* p = __libc_malloc(n ? n : 1);
  if (!p) std::abort();  // no exceptions in this test
  return p;
}
void* counted_new_aligned(std::size_t n, std::align_val_t a) {
  note_alloc();
  void* p = __libc_memalign(static_cast<std::size_t>(a), n ? n : 1);
  if (!p) std::abort();
  return p;
}
void counted_delete(void* p) {
  note_free(p);
  __libc_free(p);
}
}  // namespace

void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return counted_new(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return counted_new(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted_new_aligned(n, a);
}
void operator delete(void* p) noexcept { counted_delete(p); }
void operator delete[](void* p) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_delete(p); }

namespace {

struct Count {
  long allocs, frees;
};

// Runs f with counting armed and Eigen's malloc forbidden; returns what was counted.
template <class F>
Count measure(F&& f, bool& ok) {
  const long a0 = g_allocs, f0 = g_frees;
  Eigen::internal::set_is_malloc_allowed(false);
  g_armed = true;
  ok = f();
  g_armed = false;
  Eigen::internal::set_is_malloc_allowed(true);
  return Count{g_allocs - a0, g_frees - f0};
}

// ---------------------------------------------------------------------------------------------------------------
// Fixtures, made before counting starts (their own allocations, if any, are not measured).
using namespace ffplan;

template <class S>
struct Fixture {
  SystemParams<S> cm, offset;   // Table 1 (r0 = 0) and Table 1 with r0 = 0.5 m
  Model<S> cm_model{}, offset_model{};
  Vector3<S> th_in, th_fin;     // the paper's example
  Vector3<S> off_fin;           // a goal of the offset mount inside its reachable set
  S off_b4 = 0;
  Plan<S> plan{};
  GeneralPlan<S> gplan{}, nplan{};  // double only (the general-mount planners refuse float at compile time)
  GeneralCoefficients<S> gc{};
  Vector3<S> uvw[kGeneralKnots];
  Vector3<S> track_out[kGeneralKnots];
  Limits<S> lim{}, lim_range{};  // joint bounds (|tau| <= 1 N m, |q_dot| <= 0.5 rad/s), and with joint ranges
  ToppWorkspace<S> ws{};         // the time-optimal passes' storage (about 110 kB: static, as the header asks)
  RetimedPlan<Plan<S>> rp{};
  RetimedPlan<GeneralPlan<S>> rg{};
  ManeuverRequest<S> mrq{};      // the paper's start to theta0 = 97 deg with the arm back in its start pose, |q| <= 170 deg
  Maneuver<S> maneuver{};
  RetimedManeuver<Plan<S>> rman{};  // the maneuver re-timed (static, like the workspace: tens of kB per segment)
};

template <class S>
Fixture<S>& fx() {
  static Fixture<S> f;
  return f;
}

template <class S>
bool make_fixture() {
  Fixture<S>& f = fx<S>();
  const S deg = pi<S>() / S(180);
  f.cm = SystemParams<S>::paper_example();
  f.offset = f.cm;
  f.offset.r(0) = S(0.5);
  f.cm_model = make_model(f.cm).value;
  f.offset_model = make_model(f.offset).value;
  f.th_in = Vector3<S>(S(10) * deg, S(40) * deg, S(45) * deg);
  f.th_fin = Vector3<S>(S(-45) * deg, S(60) * deg, S(70) * deg);
  const auto p = plan(f.cm, f.th_in, f.th_fin, S(10), S(1));
  if (!p) return false;
  f.plan = p.value;
  f.lim.tau_max << S(1), S(1);
  f.lim.q_dot_max << S(0.5), S(0.5);
  f.lim_range = f.lim;
  f.lim_range.q_lo << S(-10), S(-10);
  f.lim_range.q_hi << S(10), S(10);
  if (!retime_time_optimal(f.plan, f.lim, f.ws, f.rp)) return false;
  f.mrq.theta_in = f.th_in;
  f.mrq.theta_fin = Vector3<S>(S(97) * deg, S(127) * deg, S(132) * deg);
  f.mrq.q_lo = Vector2<S>::Constant(S(-170) * deg);
  f.mrq.q_hi = Vector2<S>::Constant(S(170) * deg);
  f.mrq.max_segments = 8;
  f.gc = general_coefficients(f.offset).value;
  if constexpr (sizeof(S) >= sizeof(double)) {
    // Offset mount: the middle of the widest reachable interval and its b4 (inputs only; nothing is compared).
    const auto R = reachable_attitudes_general(f.offset, f.th_in, f.th_fin(1), f.th_fin(2));
    if (!R || R.value.n < 1) return false;
    const int best = R.value.widest();
    f.off_fin = Vector3<S>((R.value.ok[best].lo + R.value.ok[best].hi) / 2, f.th_fin(1), f.th_fin(2));
    f.off_b4 = R.value.ok[best].b4_mid;
    const auto g = plan_general(f.offset, f.th_in, f.off_fin, S(10), f.off_b4);
    const auto n = plan_numeric(f.offset, f.th_in, f.off_fin, S(10));
    if (!g || !n) return false;
    f.gplan = g.value;
    f.nplan = n.value;
  } else {  // the double fixture's goal and path, rounded
    const Fixture<double>& d = fx<double>();
    f.off_fin = d.off_fin.template cast<S>();
    f.off_b4 = S(d.off_b4);
  }
  // The analytic plan's joint path in (u, v, w), for the continuation (general_track_path).
  const Fixture<double>& d = fx<double>();
  const GeneralCoefficients<double> gd = general_coefficients(d.offset).value;
  double w_prev = general_forward(gd, d.gplan.knots[0])(2);
  for (int i = 0; i < kGeneralKnots; ++i) {
    const Vector3<double> x = general_forward(gd, d.gplan.knots[i], w_prev);
    f.uvw[i] = x.template cast<S>();
    w_prev = x(2);
  }
  return true;
}

struct Case {
  std::string name;
  bool (*fn)();
  // When set, the call's result is not required, only zero allocations.
  bool result_optional = false;
};

// Every core entry point that serves any Scalar, with inputs that reach its deep paths. One line per call: add new
// ones here (double-only ones in double_cases()).
template <class S>
std::vector<Case> cases() {
  using F = Fixture<S>;
  static const F& f = fx<S>();
  return {
      // --- parameters, model, dynamics (Eqs. 1-6, A1-A2) ---
      {"validate", [] { return f.cm.validate().ok(); }},
      {"make_model (CM, offset)", [] { return make_model(f.cm).ok() && make_model(f.offset).value.has_general; }},
      {"inertia_constants + d_terms", [] { return std::isfinite(d_terms(inertia_constants(f.cm), Vector2<S>(S(0.3), S(0.2))).D); }},
      {"d_terms_absolute", [] { return std::isfinite(d_terms_absolute(f.cm, f.th_in).D); }},
      {"reduced_inertia", [] { return reduced_inertia(f.cm, Vector2<S>(S(0.3), S(0.2))).allFinite(); }},
      {"coriolis", [] { return coriolis(f.cm, Vector2<S>(S(0.3), S(0.2)), Vector2<S>(S(0.1), S(-0.2))).allFinite(); }},
      {"joint_torques", [] {
         return joint_torques(f.cm, Vector2<S>(S(0.3), S(0.2)), Vector2<S>(S(0.1), S(-0.2)), Vector2<S>(S(1), S(2)))
             .allFinite();
       }},
      {"pfaffian + angular_momentum + spacecraft_rate", [] {
         return pfaffian(f.cm, f.th_in).allFinite() &&
                std::isfinite(angular_momentum(f.cm, f.th_in, Vector3<S>(S(0.1), S(0.2), S(0.3)))) &&
                std::isfinite(spacecraft_rate(f.cm, Vector2<S>(S(0.3), S(0.2)), Vector2<S>(S(0.1), S(-0.2))));
       }},
      {"reduced_inertia_with_derivatives + spacecraft_rate_absolute", [] {
         const InertiaConstants<S> k = inertia_constants(f.cm);
         return reduced_inertia_with_derivatives(k, Vector2<S>(S(0.3), S(0.2))).H.allFinite() &&
                std::isfinite(spacecraft_rate_absolute(k, f.th_in, S(0.1), S(0.2)));
       }},
      {"body_points + body_positions", [] {
         return body_positions(f.cm, f.th_in).c2.allFinite() &&
                body_points(f.cm, f.th_in, Vector2<S>(S(0), S(0))).c1.allFinite();
       }},
      {"check_angles + check_rates + check_accelerations", [] {
         return check_angles(f.th_in).ok() && check_rates(f.th_in).ok() && check_accelerations(f.th_in).ok();
       }},
      {"error table: to_string, describe, category", [] {
         return to_string(ErrorCode::HOutOfRange)[0] != '\0' && describe(ErrorCode::HOutOfRange)[0] != '\0' &&
                category(ErrorCode::HOutOfRange) == ErrorCategory::Infeasible;
       }},
      // --- CM-mount transform (Eqs. 21-27) ---
      {"transform_forward + transform_inverse", [] {
         const auto a = transform_forward(f.cm, f.th_in);
         return a.ok() && transform_inverse(f.cm, a.value(0), a.value(1), a.value(2), branch_of(f.th_in)).ok();
       }},
      {"cm_coefficients + cm_forward + cm_h + cm_inverse", [] {
         const auto a = cm_coefficients(f.cm);
         const Vector3<S> x = cm_forward(a.value, f.th_in);
         return a.ok() && std::isfinite(cm_h(a.value, x(1))) && cm_inverse(a.value, x(0), x(1), x(2), branch_of(f.th_in)).ok();
       }},
      // --- CM-mount planning and evaluation (Eqs. 17, 28-31) ---
      {"plan (quartic, b4 = 1)", [] { return plan(f.cm, f.th_in, f.th_fin, S(10), S(1)).ok(); }},
      {"plan (refused: HOutOfRange)", [] { return plan(f.cm, f.th_in, f.th_fin, S(10), S(500)).code() == ErrorCode::HOutOfRange; }},
      {"plan_with_shape (degree 8)", [] {
         const S e[5] = {S(1), S(0.5), S(-0.25), S(0.1), S(0)};
         return plan_with_shape(f.cm, f.th_in, f.th_fin, S(10), e, 5).ok();
       }},
      {"cm_path_unchecked (diagnostics of a refused path)", [] {
         const S b4 = S(500);
         const auto r = cm_path_unchecked(f.cm, f.th_in, f.th_fin, &b4, 1);
         return r.ok() && !r.value.valid && r.value.h_range.max > S(1);
       }},
      {"make_cm_path + evaluate_path (CM) + TimingLaw + state_from", [] {
         const S b4 = S(1);
         const auto c = make_cm_path(cm_coefficients(f.cm).value, f.cm, f.th_in, f.th_fin, &b4, 1);
         if (!c) return false;
         const TimingLaw<S> law{TimingKind::Quintic, S(10)};
         const TimingPoint<S> tp = law.at(S(4));
         return state_from(c.value.k, evaluate_path(c.value, tp.s), tp, S(4)).tau.allFinite();
       }},
      {"evaluate (0, T/3, T)", [] {
         return evaluate(f.plan, S(0)).ok() && evaluate(f.plan, S(10) / S(3)).ok() && evaluate(f.plan, S(10)).ok();
       }},
      {"peaks", [] { return peaks(f.plan).value.tau(0) > S(0); }},
      {"plan_max_margin (degree 4)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10)).ok(); }},
      {"max_margin_b4", [] { return max_margin_b4(f.cm, f.th_in, f.th_fin).ok(); }},
      // --- CM-mount reachability (Eqs. 32-33) ---
      {"b4_interval", [] { return !b4_interval(f.cm, f.th_in, f.th_fin).value.empty; }},
      {"b4_interval (paper bounds)", [] { return !b4_interval(f.cm, f.th_in, f.th_fin, B4Bounds<S>::paper()).value.empty; }},
      {"affine_h + single_segment_bound", [] {
         return affine_h(f.cm, f.th_in, f.th_fin(1), f.th_fin(2)).ok() &&
                !single_segment_bound(f.cm, f.th_in, f.th_fin(1), f.th_fin(2)).value.empty;
       }},
      {"affine_h_n (degree 11)", [] { return affine_h_n(f.cm, f.th_in, f.th_fin(1), f.th_fin(2), 8).ok(); }},
      {"reachable_attitudes", [] { return !reachable_attitudes(f.cm, f.th_in, f.th_fin(1), f.th_fin(2)).value.empty; }},
      {"reachable_attitudes (b4 unbounded)", [] {
         return !reachable_attitudes(f.cm, f.th_in, f.th_fin(1), f.th_fin(2), B4Bounds<S>::unbounded()).value.empty;
       }},
      // --- limits and re-timing (limits.hpp, time_optimal.hpp) ---
      {"Limits::validate + check_joint_ranges", [] {
         return f.lim_range.validate().ok() && check_joint_ranges(f.plan, f.lim_range).ok();
       }},
      {"minimum_duration", [] { return minimum_duration(f.plan, f.lim).ok(); }},
      {"retime_quintic", [] { return retime_quintic(f.plan, f.lim, fx<S>().rp).ok(); }},
      {"retime_time_optimal (1001 knots)", [] { return retime_time_optimal(f.plan, f.lim, fx<S>().ws, fx<S>().rp).ok(); }},
      {"retime_smooth", [] { return retime_smooth(f.plan, f.lim, fx<S>().ws, fx<S>().rp, S(0)).ok(); }},
      {"evaluate(RetimedPlan) + law_at + time_at", [] {
         const auto& r = fx<S>().rp;
         return evaluate(r, r.T / S(3)).ok() && law_at(r.law, r.T / S(2)).s_t > S(0) &&
                time_at(r.law, S(0.5)) > S(0);
       }},
      // --- maneuvers of several segments (maneuver.hpp) ---
      {"plan_maneuver (several segments, joint ranges) + ManeuverReport", [] {
         ManeuverReport<S> rep;
         const auto m = plan_maneuver(f.cm_model, f.mrq, &rep);
         fx<S>().maneuver = m.value;
         return m.ok() && m.value.n >= 2 && rep.candidates > 0;
       }},
      {"plan_maneuver (refused: SegmentBudget)", [] {
         ManeuverRequest<S> rq = f.mrq;
         rq.max_segments = 1;
         return plan_maneuver(f.cm_model, rq).code() == ErrorCode::SegmentBudget;
       }},
      {"evaluate(Maneuver) + assemble_maneuver + margin", [] {
         const Maneuver<S>& m = f.maneuver;
         return evaluate(m, m.T / S(3)).ok() && evaluate(m, m.T).ok() && assemble_maneuver(m.seg, m.n).ok() &&
                m.margin() > S(0);
       }},
      {"time_maneuver (minimum quintic per segment) + retime_maneuver (time-optimal, smooth)", [] {
         Maneuver<S>& m = fx<S>().maneuver;
         return time_maneuver(m, f.lim).ok() &&
                retime_maneuver(m, f.lim, TimingMethod::TimeOptimal, fx<S>().ws, fx<S>().rman).ok() &&
                evaluate(fx<S>().rman, fx<S>().rman.T / S(2)).ok() &&
                retime_maneuver(m, f.lim, TimingMethod::Smooth, fx<S>().ws, fx<S>().rman).ok();
       }},
      {"plan_maneuver under limits (use_limits)", [] {
         ManeuverRequest<S> rq = f.mrq;
         rq.use_limits = true;
         rq.limits = f.lim;
         return plan_maneuver(f.cm_model, rq).ok();
       }},
      // --- general mount point: transform, inverse, continuation ---
      {"general_coefficients", [] { return general_coefficients(f.offset).ok(); }},
      {"general_forward + transform_forward_general", [] {
         return general_forward(f.gc, f.th_in).allFinite() && transform_forward_general(f.offset, f.th_in, S(0)).ok();
       }},
      {"general_jacobian + general_rates + general_fold_distance", [] {
         return general_jacobian(f.gc, f.th_in).ok() &&
                general_rates(f.gc, f.th_in, Vector3<S>(S(0.1), S(0.01), S(0.2))).ok() &&
                general_fold_distance(f.gc, f.th_in) > S(0);
       }},
      {"general_inverse", [] {
         return general_inverse(f.gc, f.uvw[100](0), f.uvw[100](1), f.uvw[100](2),
                                Vector3<S>(fx<double>().gplan.knots[99].template cast<S>())).ok();
       }},
      {"general_track_path (continuation)", [] {
         return general_track_path(f.gc, f.uvw, kGeneralKnots, f.th_in, fx<S>().track_out).ok();
       }},
  };
}

// Entry points that need Scalar = double (general-mount planners, the degree-n LP, the front door).
std::vector<Case> double_cases() {
  using S = double;
  static const Fixture<S>& f = fx<S>();
  return {
      {"plan_maneuver_general (offset mount, 2 segments) + evaluate", [] {
         static GeneralManeuver<S> gm{};  // about 56 kB per segment: static
         ManeuverRequest<S> rq = f.mrq;
         const S deg = pi<S>() / S(180);
         rq.theta_fin = Vector3<S>(S(20) * deg, S(50) * deg, S(55) * deg);  // 10 deg beyond the start, arm back
         rq.max_segments = kMaxGeneralSegments;
         return plan_maneuver_general(f.offset_model, rq, gm).ok() && gm.n >= 1 && evaluate(gm, gm.T / S(2)).ok();
       }},
      // --- CM mount: shapes of degree 5..11 and the degree-n LP ---
      {"plan_max_margin (degree 5)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 5).ok(); }},
      {"plan_max_margin (degree 6)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 6).ok(); }},
      {"plan_max_margin (degree 7)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 7).ok(); }},
      {"plan_max_margin (degree 8)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 8).ok(); }},
      {"plan_max_margin (degree 9)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 9).ok(); }},
      {"plan_max_margin (degree 10)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 10).ok(); }},
      {"plan_max_margin (degree 11)", [] { return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 11).ok(); }},
      {"max_margin_shape (degree 11)", [] { return max_margin_shape(f.cm, f.th_in, f.th_fin, 11).ok(); }},
      {"reachable_attitudes_degree 5", [] { return !reachable_attitudes_degree(f.cm, f.th_in, f.th_fin(1), f.th_fin(2), 5).value.empty; }},
      {"reachable_attitudes_degree 7", [] { return !reachable_attitudes_degree(f.cm, f.th_in, f.th_fin(1), f.th_fin(2), 7).value.empty; }},
      {"reachable_attitudes_degree 9", [] { return !reachable_attitudes_degree(f.cm, f.th_in, f.th_fin(1), f.th_fin(2), 9).value.empty; }},
      {"reachable_attitudes_degree 11", [] { return !reachable_attitudes_degree(f.cm, f.th_in, f.th_fin(1), f.th_fin(2), 11).value.empty; }},
      // --- general mount point: planners, evaluation, reachability ---
      {"plan_general", [] { return plan_general(f.offset, f.th_in, f.off_fin, S(10), f.off_b4).ok(); }},
      {"plan_general (r0 = 0)", [] { return plan_general(f.cm, f.th_in, f.th_fin, S(10), S(1)).ok(); }},
      {"plan_general_with_shape + GeneralDiagnostics", [] {
         GeneralDiagnostics<S> d;
         const S e[2] = {f.off_b4, S(0)};
         return plan_general_with_shape(f.offset, f.th_in, f.off_fin, S(10), e, 2, 0, &d).ok() && d.has_v_range;
       }},
      {"plan_general (refused, diagnostics)", [] {
         GeneralDiagnostics<S> d;
         const S e = S(1e4);
         return !plan_general_with_shape(f.offset, f.th_in, f.off_fin, S(10), &e, 1, 0, &d).ok() && d.has_v_range;
       }},
      {"plan_numeric", [] { return plan_numeric(f.offset, f.th_in, f.off_fin, S(10)).ok(); }},
      {"plan_general_max_margin", [] { return plan_general_max_margin(f.offset, f.th_in, f.off_fin, S(10)).ok(); }},
      {"evaluate_path (general: analytic, numeric)", [] {
         return evaluate_path(f.gplan, S(0.3)).ok() && evaluate_path(f.nplan, S(0.3)).ok();
       }},
      {"evaluate_general (analytic)", [] { return evaluate(f.gplan, S(3)).ok() && evaluate_general(f.gplan, S(7)).ok(); }},
      {"evaluate_general (numeric)", [] { return evaluate(f.nplan, S(3)).ok(); }},
      {"peaks_general", [] { return peaks_general(f.gplan, 201).ok() && peaks_general(f.nplan, 201).ok(); }},
      {"b4_interval_general", [] { return !b4_interval_general(f.offset, f.th_in, f.off_fin).value.empty; }},
      {"reachable_attitudes_general", [] {
         return reachable_attitudes_general(f.offset, f.th_in, f.th_fin(1), f.th_fin(2)).value.n >= 1;
       }},
      {"minimum_duration (general plan)", [] { return minimum_duration(f.gplan, f.lim).ok(); }},
      {"retime_time_optimal (general plan, 501 knots)", [] {
         return retime_time_optimal(f.gplan, f.lim, fx<S>().ws, fx<S>().rg, 501).ok();
       }},
      // --- the front door: plan(Model, PlanRequest, PlanReport*) and AnyPlan ---
      {"front door: CM, given b4 + evaluate(AnyPlan)", [] {
         PlanReport<S> rep;
         const auto r = plan(f.cm_model, PlanRequest<S>::with_b4(f.th_in, f.th_fin, S(10), S(1)), &rep);
         return r.ok() && evaluate(r.value, S(5)).ok() && rep.has_margin;
       }},
      {"front door: CM, max margin, degree 7", [] {
         return plan(f.cm_model, PlanRequest<S>::max_margin(f.th_in, f.th_fin, S(10), 7)).ok();
       }},
      {"front door with Limits: CM, max margin within joint ranges (quartic, degree 7)", [] {
         auto rq = PlanRequest<S>::max_margin(f.th_in, f.th_fin, S(10));
         rq.limits = f.lim_range;
         auto rq7 = PlanRequest<S>::max_margin(f.th_in, f.th_fin, S(10), 7);
         rq7.limits = f.lim_range;
         PlanReport<S> rep;
         return plan(f.cm_model, rq, &rep).ok() && plan(f.cm_model, rq7).ok();
       }},
      {"front door with Limits: given b4, ranges checked; refused when the path leaves them", [] {
         auto rq = PlanRequest<S>::with_b4(f.th_in, f.th_fin, S(10), S(1));
         rq.limits = f.lim_range;
         auto out = rq;
         out.limits.q_lo << S(-0.1), S(-10);
         out.limits.q_hi << S(0.1), S(10);
         PlanReport<S> rep;
         return plan(f.cm_model, rq).ok() && plan(f.cm_model, out, &rep).code() == ErrorCode::JointRangeViolated &&
                rep.range_violation.joint == 0;
       }},
      {"front door: CM, refused (h_range in the report)", [] {
         PlanReport<S> rep;
         return !plan(f.cm_model, PlanRequest<S>::with_b4(f.th_in, f.th_fin, S(10), S(500)), &rep).ok() && rep.has_h_range;
       }},
      {"front door: offset, max margin (analytic)", [] {
         PlanReport<S> rep;
         const auto r = plan(f.offset_model, PlanRequest<S>::max_margin(f.th_in, f.off_fin, S(10)), &rep);
         return r.ok() && !rep.fell_back && evaluate(r.value, S(5)).ok();
       }},
      {"front door: offset, numeric fallback", [] {
         PlanReport<S> rep;
         const auto r = plan(f.offset_model, PlanRequest<S>::with_b4(f.th_in, f.off_fin, S(10), S(1e4)), &rep);
         return r.ok() && rep.fell_back && r.value.method == PlanMethod::Numeric;
       }},
      {"front door: numeric on request", [] {
         PlanRequest<S> rq = PlanRequest<S>::max_margin(f.th_in, f.off_fin, S(10));
         rq.method = MethodChoice::Numeric;
         return plan(f.offset_model, rq).ok();
       }},
  };
}

std::vector<Case> float_only_cases() {
  using S = float;
  static const Fixture<S>& f = fx<S>();
  return {
      {"plan_max_margin (degree 7) refused in float: DegreeInvalid", [] {
         return plan_max_margin(f.cm, f.th_in, f.th_fin, S(10), 7).code() == ErrorCode::DegreeInvalid;
       }},
  };
}

// The counter itself must see heap use, or a pass would prove nothing.
bool counter_works() {
  bool ok = false;
  const Count c1 = measure(
      [] {
        std::vector<double>* p = new std::vector<double>(100, 1.0);
        const bool r = p->size() == 100;
        delete p;
        return r;
      },
      ok);
  void* volatile raw = nullptr;
  const Count c2 = measure(
      [&] {
        raw = std::malloc(64);
        std::free(raw);
        return true;
      },
      ok);
  bool eigen_guard = false;  // Eigen's own malloc guard is on while a call runs
  measure([] { return !Eigen::internal::is_malloc_allowed(); }, eigen_guard);
  std::printf("self-check: new std::vector counted %ld allocations / %ld frees, malloc %ld / %ld; Eigen malloc guard %s\n",
              c1.allocs, c1.frees, c2.allocs, c2.frees, eigen_guard ? "on" : "OFF");
  return c1.allocs >= 2 && c1.frees >= 2 && c2.allocs == 1 && c2.frees == 1 && eigen_guard;
}

}  // namespace

int main() {
  if (!counter_works()) {
    std::fprintf(stderr, "FAILED: the counting allocator does not see allocations\n");
    return 1;
  }
  if (!make_fixture<double>() || !make_fixture<float>()) {
    std::fprintf(stderr, "FAILED: fixtures (the example plans) could not be made\n");
    return 1;
  }
  std::vector<Case> all;
  auto add = [&](const char* prefix, std::vector<Case> v) {
    for (Case& c : v) {
      c.name = prefix + c.name;
      all.push_back(c);
    }
  };
  add("double: ", cases<double>());
  add("double: ", double_cases());
  add("float:  ", cases<float>());
  add("float:  ", float_only_cases());
  int failures = 0;
  for (const Case& c : all) {
    bool ok = false;
    const Count n = measure(c.fn, ok);
    const bool pass = (ok || c.result_optional) && n.allocs == 0 && n.frees == 0;
    std::printf("%-4s %-64s allocs %ld frees %ld%s\n", pass ? "ok" : "FAIL", c.name.c_str(), n.allocs, n.frees,
                ok ? "" : (c.result_optional ? "  (returned an error; only the allocations are checked)"
                                             : "  (call did not behave as expected)"));
    if (!pass) ++failures;
  }
  std::printf("test_noalloc: %zu entry points, %d failing\n", all.size(), failures);
  return failures == 0 ? 0 : 1;
}
