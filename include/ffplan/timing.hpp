// ffplan: timing laws. A plan is a geometric path, parametrised by s in [0, 1], and a timing law
// s(t) on [0, T]. The final attitude depends on the path alone (the momentum constraint of Eq. 4
// does not involve time); the timing sets rates, accelerations and torques.
#pragma once

#include <cmath>

namespace ffplan {

/// Quintic rest-to-rest law s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on tau in [0, 1] (the paper's
/// "fifth order polynomial" for w = f(t), Eq. 17a): s(0) = 0, s(1) = 1, zero first and second
/// derivatives at both ends.
template <class Scalar>
struct QuinticTiming {
  /// s, ds/dtau, d2s/dtau2, d3s/dtau3 at tau (clamped to [0, 1]).
  static void eval(Scalar tau, Scalar (&out)[4]) {
    if (tau < Scalar(0)) tau = Scalar(0);
    if (tau > Scalar(1)) tau = Scalar(1);
    const Scalar t2 = tau * tau, t3 = t2 * tau;
    out[0] = t3 * (Scalar(10) + tau * (Scalar(-15) + Scalar(6) * tau));
    out[1] = t2 * (Scalar(30) + tau * (Scalar(-60) + Scalar(30) * tau));
    out[2] = tau * (Scalar(60) + tau * (Scalar(-180) + Scalar(120) * tau));
    out[3] = Scalar(60) + tau * (Scalar(-360) + Scalar(360) * tau);
  }
  /// Peak of ds/dtau (at tau = 1/2).
  static constexpr double peak_rate() { return 1.875; }
  /// Peak of |d2s/dtau2| (at tau = 1/2 -+ sqrt(3)/6): 10 / sqrt(3).
  static constexpr double peak_acceleration() { return 5.773502691896258; }
};

/// The path parameter and its time derivatives at one time.
template <class Scalar>
struct TimingPoint {
  Scalar s = 0;     ///< path parameter in [0, 1]
  Scalar s_t = 0;   ///< ds/dt, 1/s
  Scalar s_tt = 0;  ///< d2s/dt2, 1/s^2
};

/// Which timing law maps t to s.
enum class TimingKind : int {
  Quintic = 0,  ///< s = quintic(t / T): rest to rest for any path (the paper's law)
  Linear = 1,   ///< s = t / T: for paths whose own parametrisation starts and ends at rest
};

/// A closed-form timing law of duration T.
template <class Scalar>
struct TimingLaw {
  TimingKind kind = TimingKind::Quintic;  ///< the law's shape (Quintic: Eq. 17a)
  Scalar T = Scalar(1);  ///< duration, s

  /// s(t) with its derivatives; t is clamped to [0, T] (the system rests before and after).
  TimingPoint<Scalar> at(Scalar t) const {
    const Scalar tc = (t < Scalar(0)) ? Scalar(0) : ((t > T) ? T : t);
    TimingPoint<Scalar> p;
    if (kind == TimingKind::Linear) {
      p.s = tc / T;
      p.s_t = Scalar(1) / T;
      p.s_tt = Scalar(0);
      return p;
    }
    Scalar sd[4];
    QuinticTiming<Scalar>::eval(tc / T, sd);  // Eq. 17a
    p.s = sd[0];
    p.s_t = sd[1] / T;
    p.s_tt = sd[2] / (T * T);
    return p;
  }
};

}  // namespace ffplan
