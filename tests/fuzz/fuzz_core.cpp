// libFuzzer entry point for the ffplan core: the input bytes become parameters, angles, durations,
// shape coefficients and times (any double, including NaN, inf, huge and tiny values). Every call
// must return: an error with a non-empty message, or a result whose every number is finite.
// Anything else (a crash, a sanitizer report, a NaN in an ok result) aborts the run.
//
// Bounded work: FFPLAN_WORK_HOOK() (ffplan/work.hpp, a no-op in the core's own build) counts one unit per iteration
// of every capped loop of the core (Newton steps and line-search trials, root-isolation calls and root-finding steps,
// bisection and golden-section steps, quadrature panels, samples). Every call below runs under budgeted(), which
// aborts the run when one call takes more than kWorkBudget units: a runaway loop is a failure, like a crash.
#include <cstdint>

namespace fuzz_work {
inline std::uint64_t count = 0;  // units of the call in progress
inline std::uint64_t max_seen = 0;  // the largest call so far
inline const char* max_name = "";
}  // namespace fuzz_work
#define FFPLAN_WORK_HOOK() static_cast<void>(++fuzz_work::count)

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdint>
#include <cstring>

#include <ffplan/ffplan.hpp>

namespace {

// Each value: a selector byte, then either a special value, a raw double, or an ordinary number
// (int16 / 1000: within +-33, the range of real maneuvers), so that the fuzzer reaches deep paths.
struct Reader {
  const uint8_t* d;
  size_t n;
  size_t pos = 0;
  uint8_t byte() { return pos < n ? d[pos++] : 0; }
  int integer() { return int(int16_t(uint16_t(byte()) | (uint16_t(byte()) << 8))); }  // any int16
  double next() {
    const uint8_t sel = byte();
    switch (sel % 16) {
      case 0: return std::nan("");
      case 1: return HUGE_VAL;
      case 2: return -HUGE_VAL;
      case 3: return 1e300;
      case 4: return 1e-300;
      case 5: return 0.0;
      case 6: {
        double x = 0;
        if (pos + sizeof(double) <= n) {
          std::memcpy(&x, d + pos, sizeof(double));
          pos += sizeof(double);
        }
        return x;
      }
      default: {
        const int16_t v = int16_t(uint16_t(byte()) | (uint16_t(byte()) << 8));
        return double(v) / 1000.0;
      }
    }
  }
};

void require(bool ok) {
  if (!ok) __builtin_trap();
}

// The fixed per-call budget, in work units (see the top of this file). The largest call the corpus and the
// standalone stream reach is printed by the standalone replay (fuzz_core_replay); docs/flight.md has the numbers.
constexpr std::uint64_t kWorkBudget = 2000000;

// Runs f() with the unit counter reset, requires that it stayed within kWorkBudget, returns f()'s result.
template <class F>
auto budgeted(const char* name, const F& f) {
  fuzz_work::count = 0;
  auto r = f();
  if (fuzz_work::count > fuzz_work::max_seen) {
    fuzz_work::max_seen = fuzz_work::count;
    fuzz_work::max_name = name;
  }
  require(fuzz_work::count <= kWorkBudget);
  return r;
}
#define BUDGETED(expr) budgeted(#expr, [&] { return (expr); })

#ifndef FFPLAN_FUZZ_STANDALONE
// Under libFuzzer: the largest call of the run, printed at exit (make test-fuzz shows it).
struct ReportMaxWork {
  ReportMaxWork() = default;
  ReportMaxWork(const ReportMaxWork&) = delete;
  ReportMaxWork& operator=(const ReportMaxWork&) = delete;
  ~ReportMaxWork() {
    std::fprintf(stderr, "fuzz_core: largest call %llu work units (budget %llu): %s\n",
                 static_cast<unsigned long long>(fuzz_work::max_seen), static_cast<unsigned long long>(kWorkBudget),
                 fuzz_work::max_name);
  }
} g_report_max_work;
#endif

template <class T>
void require_error_has_message(const ffplan::Result<T>& r) {
  if (!r) require(r.message() != nullptr && r.message()[0] != '\0' && r.code() != ffplan::ErrorCode::Ok);
}

bool all_finite_(double x) { return std::isfinite(x); }
template <class M>
bool all_finite_(const M& m) {
  return m.allFinite();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ffplan;
  Reader in{data, size};
  // Mostly near the paper's example, sometimes anything: the first byte picks the mode.
  const bool raw = size > 0 && (data[0] & 1);
  SystemParams<double> p = SystemParams<double>::paper_example();
  if (raw) {
    for (int i = 0; i < 3; ++i) p.m(i) = in.next();
    for (int i = 0; i < 3; ++i) p.I(i) = in.next();
    for (int i = 0; i < 3; ++i) p.l(i) = in.next();
    for (int i = 0; i < 3; ++i) p.r(i) = in.next();
    p.r(0) = (data[0] & 2) ? p.r(0) : 0.0;  // the CM mount most of the time, so planning is reached
  }
  Vector3<double> a, b;
  for (int i = 0; i < 3; ++i) a(i) = in.next();
  for (int i = 0; i < 3; ++i) b(i) = in.next();
  const double T = in.next(), b4 = in.next(), t = in.next();

  const Status ps = p.validate();
  if (!ps) require(ps.message && ps.message[0]);

  const auto r = BUDGETED(plan(p, a, b, T, b4));
  require_error_has_message(r);
  if (r) {
    require(all_finite_(r.value.h_range.min) && all_finite_(r.value.h_range.max));
    require(r.value.h_range.min > -1 && r.value.h_range.max < 1);
    for (double tt : {t, 0.0, r.value.T / 3, r.value.T}) {
      const auto s = BUDGETED(evaluate(r.value, tt));
      require_error_has_message(s);
      if (s) {
        require(all_finite_(s.value.theta) && all_finite_(s.value.theta_dot) && all_finite_(s.value.theta_ddot));
        require(all_finite_(s.value.q_dot) && all_finite_(s.value.tau) && all_finite_(s.value.h));
      }
    }
  }
  const auto fw = transform_forward(p, a);
  require_error_has_message(fw);
  if (fw) {
    require(all_finite_(fw.value));
    const auto inv = transform_inverse(p, fw.value(0), fw.value(1), fw.value(2), branch_of(a));
    require_error_has_message(inv);
    if (inv) require(all_finite_(inv.value));
  }
  const auto inv2 = transform_inverse(p, T, b4, t, Branch{});
  require_error_has_message(inv2);
  if (inv2) require(all_finite_(inv2.value));

  const auto bi = BUDGETED(b4_interval(p, a, b, B4Bounds<double>{-std::fabs(t) - 1, std::fabs(t) + 1}));
  require_error_has_message(bi);
  if (bi && !bi.value.empty) require(all_finite_(bi.value.lo) && all_finite_(bi.value.hi) && bi.value.lo < bi.value.hi);
  if (size % 4 == 0) {  // the slower exact interval on a quarter of the inputs
    const auto ra = BUDGETED(reachable_attitudes(p, a, b(1), b(2)));
    require_error_has_message(ra);
    if (ra && !ra.value.empty) require(all_finite_(ra.value.lo) && all_finite_(ra.value.hi) && ra.value.lo < ra.value.hi);
  }
  // The front door: every plan it returns ends at its goal (kGoalTolerance), whatever the inputs.
  {
    const auto model = make_model(p);
    require_error_has_message(model);
    if (model) {
      auto rq = PlanRequest<double>::with_b4(a, b, T, b4);
      if (data[0] & 4) rq = PlanRequest<double>::max_margin(a, b, T);
      if ((data[0] & 8) && size % 8 == 0) rq.method = MethodChoice::Numeric;
      rq.min_margin = (data[0] & 16) ? std::fabs(t) : 0.0;
      PlanReport<double> rep;
      const auto fr = BUDGETED(plan(model.value, rq, &rep));
      require_error_has_message(fr);
      if (fr) {
        const auto end = BUDGETED(evaluate(fr.value, fr.value.T));
        require(end.ok());
        require((end.value.theta - b).cwiseAbs().maxCoeff() <= kGoalTolerance);
        require(rep.end_error <= kGoalTolerance && (!rep.has_margin || rep.margin >= rq.min_margin));
      } else {
        require(category(fr.code()) != ErrorCategory::None);
      }
    }
  }
  // Caps given by the caller: out of range is an error, never a long loop.
  if (r) {
    const int ns = (data[0] & 32) ? in.integer() : (in.byte() & 1 ? kMaxPeakSamples + 1 : 2 + in.byte());
    const auto pk = BUDGETED(peaks(r.value, ns));
    require_error_has_message(pk);
    require(pk.ok() == (ns >= 2 && ns <= kMaxPeakSamples));
    if (pk) require(all_finite_(pk.value.tau) && all_finite_(pk.value.q_dot) && all_finite_(pk.value.theta0_dot));
  }
  if (const auto gc = general_coefficients(p)) {
    GeneralInverseOptions<double> o;
    o.max_iterations = in.integer();
    if (data[0] & 64) {
      o.tolerance = in.next();
      o.max_step = in.next();
      o.domain_slack = in.next();
    }
    const auto gi = BUDGETED(general_inverse(gc.value, a(0), T, b4, b, o));
    require_error_has_message(gi);
    if (gi) require(all_finite_(gi.value) && o.max_iterations >= 1 && o.max_iterations <= kMaxInverseIterations);
    Vector3<double> uvw[4], out[4];
    for (int i = 0; i < 4; ++i) uvw[i] = general_forward(gc.value, Vector3<double>(b + a * (double(i) / 3)));
    const int substeps = in.integer();
    const double jump = (data[0] & 128) ? in.next() : 0.5;
    const auto tp = BUDGETED(general_track_path(gc.value, uvw, 4, b, out, GeneralInverseOptions<double>{}, substeps, jump));
    require_error_has_message(tp);
    if (tp) require(substeps >= 1 && substeps <= kMaxTrackSubsteps && all_finite_(out[3]));
  }
  // The range policy: a check passes exactly when every component is finite and within its limit.
  {
    const Vector3<double> x(a(0) * 1e3, T, t);
    const bool in = std::isfinite(x(0)) && std::isfinite(x(1)) && std::isfinite(x(2)) && std::fabs(x(0)) <= kMaxRate &&
                    std::fabs(x(1)) <= kMaxRate && std::fabs(x(2)) <= kMaxRate;
    const Status sr = check_rates(x);
    require(sr.ok() == in);
    if (!sr) require(sr.index >= 0 && sr.index < 3 && category(sr.code) == ErrorCategory::Input);
    const Status sa = check_angles(b);
    if (sa) require(detail::all_finite(b) && detail::angles_in_range(b));
  }
  const InertiaConstants<double> k = inertia_constants(p);
  if (ps) {
    const Vector2<double> q(a(0), a(1)), qd(a(2), b(0)), qdd(b(1), b(2));
    if (all_finite_(q) && all_finite_(qd) && all_finite_(qdd) && q.cwiseAbs().maxCoeff() < 1e6 && qd.cwiseAbs().maxCoeff() < 1e6 &&
        qdd.cwiseAbs().maxCoeff() < 1e6 && p.m.maxCoeff() < 1e6 && p.I.maxCoeff() < 1e6 && p.l.maxCoeff() < 1e6 &&
        p.r.maxCoeff() < 1e6 && p.m.minCoeff() > 1e-6 && p.I.minCoeff() > 1e-6) {
      require(all_finite_(joint_torques(k, q, qd, qdd)));
    }
  }
  return 0;
}

#ifdef FFPLAN_FUZZ_STANDALONE
// Without libFuzzer (g++): replay the files given on the command line, or a deterministic stream.
#include <cstdio>
#include <random>
#include <vector>
int main(int argc, char** argv) {
  if (argc > 1) {
    for (int i = 1; i < argc; ++i) {
      std::FILE* f = std::fopen(argv[i], "rb");
      if (!f) continue;
      std::vector<uint8_t> buf(1 << 16);
      const size_t n = std::fread(buf.data(), 1, buf.size(), f);
      std::fclose(f);
      LLVMFuzzerTestOneInput(buf.data(), n);
    }
    std::printf("fuzz_core replay: %d files; largest call %llu work units (budget %llu): %s\n", argc - 1,
                static_cast<unsigned long long>(fuzz_work::max_seen), static_cast<unsigned long long>(kWorkBudget),
                fuzz_work::max_name);
    return 0;
  }
  std::mt19937_64 rng(12345);
  std::vector<uint8_t> buf(200);
  for (int it = 0; it < 20000; ++it) {
    const size_t n = rng() % buf.size();
    for (size_t j = 0; j < n; ++j) buf[j] = uint8_t(rng());
    LLVMFuzzerTestOneInput(buf.data(), n);
  }
  std::printf("fuzz_core standalone: 20000 random inputs, no failure; largest call %llu work units (budget %llu): %s\n",
              static_cast<unsigned long long>(fuzz_work::max_seen), static_cast<unsigned long long>(kWorkBudget),
              fuzz_work::max_name);
  return 0;
}
#endif
