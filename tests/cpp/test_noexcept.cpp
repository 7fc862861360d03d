// Compiled with -fno-exceptions -fno-rtti -Wall -Wextra -Werror: the core must build and work in
// such a translation unit. Plans and evaluates the paper's example; exit code 0 on success.
#include <cmath>
#include <cstdio>

#include <ffplan/ffplan.hpp>

#include "support.hpp"

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#error "this translation unit must be compiled with -fno-exceptions"
#endif
#if defined(__cpp_rtti) || defined(__GXX_RTTI)
#error "this translation unit must be compiled with -fno-rtti"
#endif

namespace {
int failures = 0;
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "FAILED: %s\n", what);
    ++failures;
  }
}
}  // namespace

int main() {
  using namespace fftest;
  const Params p = Params::paper_example();
  const Vec3 th_in = Vec3(10, 40, 45) * kDeg, th_fin = Vec3(-45, 60, 70) * kDeg;
  const auto r = ffplan::plan(p, th_in, th_fin, 10.0, 1.0);
  check(r.ok(), "plan() of the paper example succeeds");
  if (!r.ok()) return 1;
  const auto s0 = ffplan::evaluate(r.value, 0.0), s1 = ffplan::evaluate(r.value, 10.0);
  check(s0.ok() && s1.ok(), "evaluate() at 0 and T succeeds");
  check((s0.value.theta - th_in).cwiseAbs().maxCoeff() < 1e-12, "theta(0) = theta_in");
  check((s1.value.theta - th_fin).cwiseAbs().maxCoeff() < 1e-12, "theta(T) = theta_fin");
  check(s0.value.theta_dot.cwiseAbs().maxCoeff() < 1e-14 && s1.value.theta_dot.cwiseAbs().maxCoeff() < 1e-14,
        "at rest at both ends");
  double worst = 0;
  for (int i = 0; i <= 1000; ++i) {
    const auto s = ffplan::evaluate(r.value, 0.01 * i);
    check(s.ok(), "evaluate() inside [0, T] succeeds");
    worst = std::fmax(worst, std::fabs(angular_momentum_fp(p, s.value.theta, s.value.theta_dot)));
  }
  check(worst < 1e-10, "first-principles angular momentum stays zero");
  // Errors are values, not exceptions.
  check(ffplan::plan(p, th_in, th_fin, 0.0, 1.0).code() == ffplan::ErrorCode::DurationInvalid, "T = 0 is refused");
  check(ffplan::evaluate(r.value, std::nan("")).code() == ffplan::ErrorCode::TimeNotFinite, "NaN t is refused");
  if (failures == 0) std::printf("test_noexcept: ok (max |L| = %.3g kg m^2/s)\n", worst);
  return failures == 0 ? 0 : 1;
}
