// Plans the paper's example with an installed ffplan core (ffplan::ffplan: Eigen only, no SUNDIALS).
#include <cstdio>

#include <ffplan/ffplan.hpp>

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
  std::printf("consumer (core only): ffplan %s, goal reached\n", FFPLAN_VERSION_STRING);
  return 0;
}
