// The example of Section IV of Papadopoulos & Nanos: Table 1 parameters, T = 10 s,
// (theta_0, theta_1, theta_2) from (10, 40, 45) deg to (-45, 60, 70) deg with b_4 = 1.
// Prints the plan's numbers, checks its attitude with CVODE (zero momentum, Eq. 3) and writes the sampled
// trajectory as CSV (first argument, default paper_example.csv).
#include <cmath>
#include <cstdio>

#include <ffplan/ffplan.hpp>
#include <ffplan/verify.hpp>

int main(int argc, char** argv) {
  using namespace ffplan;
  const char* csv_path = argc > 1 ? argv[1] : "paper_example.csv";
  const double deg = pi<double>() / 180.0;
  const SystemParams<double> params = SystemParams<double>::paper_example();
  const Vector3<double> theta_in(10 * deg, 40 * deg, 45 * deg);
  const Vector3<double> theta_fin(-45 * deg, 60 * deg, 70 * deg);
  const double T = 10.0, b4 = 1.0;

  const auto result = plan(params, theta_in, theta_fin, T, b4);
  if (!result) {
    std::fprintf(stderr, "planning failed (%s): %s\n", to_string(result.code()), result.message());
    return 1;
  }
  const Plan<double>& pl = result.value;
  std::printf("ffplan %s - paper example (Section IV, Table 1)\n", FFPLAN_VERSION_STRING);
  std::printf("  start  theta = (%g, %g, %g) deg,  goal theta = (%g, %g, %g) deg,  T = %g s,  b4 = %g\n",
              theta_in(0) / deg, theta_in(1) / deg, theta_in(2) / deg, theta_fin(0) / deg, theta_fin(1) / deg,
              theta_fin(2) / deg, T, b4);
  std::printf("  alpha0..3 (Eq. 22)   = %.6f %.6f %.6f %.6f kg m^2\n", pl.alpha.alpha0, pl.alpha.alpha1,
              pl.alpha.alpha2, pl.alpha.alpha3);
  std::printf("  h_in, h_fin (Eq. 31) = %.4f, %.4f   (paper: 0.996, 0.984)\n", pl.h_s(0.0), pl.h_s(1.0));
  std::printf("  h range on the path  = [%.4f, %.4f], margin min(1 - |h|) = %.4f\n", pl.h_range.min,
              pl.h_range.max, pl.margin());
  std::printf("  u(w) = sum b_i w^i (Eqs. 28, 30):");
  for (int i = 0; i < pl.b.n; ++i) std::printf(" b%d = %.6g", i, pl.b.c[i]);
  std::printf("\n");
  const PlanPeaks<double> pk = peaks(pl, 4001).value;
  std::printf("  peak |tau_1|, |tau_2|           = %.4f, %.4f N m\n", pk.tau(0), pk.tau(1));
  std::printf("  peak |q1_dot|, |q2_dot|         = %.4f, %.4f rad/s\n", pk.q_dot(0), pk.q_dot(1));
  std::printf("  peak |theta0_dot|               = %.4f rad/s\n", pk.theta0_dot);

  VerifyOptions vo;
  vo.rtol = 1e-10;
  vo.atol = 1e-12;
  const auto check = verify_attitude(pl, vo);
  if (!check) {
    std::fprintf(stderr, "CVODE verification failed: %s\n", check.message());
    return 1;
  }
  std::printf("  CVODE attitude check (Eq. 3, rtol %.0e, atol %.0e): max |error| = %.3e rad, final = %.3e rad "
              "(%ld steps)\n",
              vo.rtol, vo.atol, check.value.max_error, check.value.final_error, check.value.steps);

  std::FILE* f = std::fopen(csv_path, "w");
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", csv_path);
    return 1;
  }
  std::fprintf(f, "t,theta0,theta1,theta2,theta0_dot,theta1_dot,theta2_dot,q1,q2,q1_dot,q2_dot,q1_ddot,q2_ddot,"
                  "tau1,tau2,h\n");
  const int n = 501;
  for (int i = 0; i < n; ++i) {
    const double t = T * i / (n - 1);
    const PlanState<double> s = evaluate(pl, t).value;
    std::fprintf(f, "%.6f,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g\n",
                 t, s.theta(0), s.theta(1), s.theta(2), s.theta_dot(0), s.theta_dot(1), s.theta_dot(2), s.q(0),
                 s.q(1), s.q_dot(0), s.q_dot(1), s.q_ddot(0), s.q_ddot(1), s.tau(0), s.tau(1), s.h);
  }
  std::fclose(f);
  std::printf("  trajectory (%d samples, radians and seconds) written to %s\n", n, csv_path);
  return 0;
}
