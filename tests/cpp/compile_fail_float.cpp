// Must not compile: the general-mount planners and the degree-n LP refuse float at compile time
// (test_float_refused checks the compiler's message). FFPLAN_CASE selects the entry point.
#include <ffplan/ffplan.hpp>

int main() {
  const auto p = ffplan::SystemParams<float>::paper_example();
  const ffplan::Vector3<float> a(0.1f, 0.7f, 0.8f), b(-0.7f, 1.0f, 1.2f);
#if FFPLAN_CASE == 0
  return ffplan::plan_numeric(p, a, b, 10.0f).ok() ? 0 : 1;
#elif FFPLAN_CASE == 1
  return ffplan::plan_general(p, a, b, 10.0f).ok() ? 0 : 1;
#else
  return ffplan::reachable_attitudes_degree(p, a, 1.0f, 1.2f, 5).ok() ? 0 : 1;
#endif
}
