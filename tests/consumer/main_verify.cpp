// Plans the paper's example with an installed ffplan and checks its attitude with CVODE.
#include <cmath>
#include <cstdio>

#include <ffplan/ffplan.hpp>
#include <ffplan/verify.hpp>

int main() {
  using namespace ffplan;
  const double deg = 3.141592653589793 / 180.0;
  const auto params = SystemParams<double>::paper_example();
  const Vector3<double> th_in(10 * deg, 40 * deg, 45 * deg), th_fin(-45 * deg, 60 * deg, 70 * deg);
  const auto r = plan(params, th_in, th_fin, 10.0, 1.0);
  if (!r) {
    std::fprintf(stderr, "plan failed: %s\n", r.message());
    return 1;
  }
  const auto end = evaluate(r.value, 10.0);
  if (!end || (end.value.theta - th_fin).cwiseAbs().maxCoeff() > 1e-12) {
    std::fprintf(stderr, "plan does not reach the goal\n");
    return 1;
  }
  const auto c = verify_attitude(r.value);
  if (!c) {
    std::fprintf(stderr, "verify_attitude failed: %s\n", c.message());
    return 1;
  }
  std::printf("consumer: ffplan %s, CVODE attitude error %.3g rad\n", FFPLAN_VERSION_STRING, c.value.max_error);
  return c.value.max_error < 1e-8 ? 0 : 1;
}
