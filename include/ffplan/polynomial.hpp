// ffplan: small fixed-capacity polynomials (no heap), exact range on an interval, and the
// quintic rest-to-rest timing law used for w = f(t) (Eq. 17a).
#pragma once

#include <cmath>
#include <limits>

#include "ffplan/work.hpp"

namespace ffplan {

/// p(x) = c[0] + c[1] x + ... + c[n-1] x^(n-1), at most Cap coefficients, stored inline.
template <class Scalar, int Cap>
struct Polynomial {
  static_assert(Cap >= 1, "capacity");
  Scalar c[Cap] = {};  ///< coefficients, c[i] of x^i; the first n are used
  int n = 1;  ///< number of coefficients in use (degree + 1)

  /// The degree n - 1.
  int degree() const { return n - 1; }

  /// p(x), by Horner's scheme.
  Scalar operator()(Scalar x) const {  // Horner
    Scalar y = c[n - 1];
    for (int i = n - 2; i >= 0; --i) y = y * x + c[i];
    return y;
  }

  /// p'(x) (the zero polynomial for a constant).
  Polynomial derivative() const {
    Polynomial d;
    d.n = n > 1 ? n - 1 : 1;
    if (n == 1) d.c[0] = Scalar(0);
    for (int i = 1; i < n; ++i) d.c[i - 1] = Scalar(i) * c[i];
    return d;
  }

  /// Value and the first K-1 derivatives at x: the same operations as derivative() then operator(), on the n
  /// coefficients in use only.
  template <int K>
  void eval_derivatives(Scalar x, Scalar (&out)[K]) const {
    Scalar d[Cap];
    int m = n;
    for (int i = 0; i < m; ++i) d[i] = c[i];
    for (int k = 0; k < K; ++k) {
      Scalar y = d[m - 1];  // Horner
      for (int i = m - 2; i >= 0; --i) y = y * x + d[i];
      out[k] = y;
      if (m == 1) {
        d[0] = Scalar(0);
      } else {
        for (int i = 1; i < m; ++i) d[i - 1] = Scalar(i) * d[i];
        --m;
      }
    }
  }

  /// q(y) = p(a + b y): the same polynomial in a shifted and scaled variable.
  Polynomial compose_affine(Scalar a, Scalar b) const {
    Polynomial q;
    q.n = n;
    // Horner on polynomials: q = (...(c[n-1]) * (a + b y) + c[n-2]) ...
    for (int i = 0; i < Cap; ++i) q.c[i] = Scalar(0);
    q.c[0] = c[n - 1];
    int deg = 0;
    for (int i = n - 2; i >= 0; --i) {
      // q <- q * (a + b y) + c[i]
      for (int j = deg + 1; j >= 1; --j) q.c[j] = q.c[j] * a + q.c[j - 1] * b;
      q.c[0] = q.c[0] * a + c[i];
      ++deg;
    }
    return q;
  }
};

namespace detail {

/// a * b, truncated to the capacity (callers stay within it: degree <= 11).
template <class Scalar, int Cap>
Polynomial<Scalar, Cap> poly_mul(const Polynomial<Scalar, Cap>& a, const Polynomial<Scalar, Cap>& b) {
  Polynomial<Scalar, Cap> c;
  c.n = a.n + b.n - 1;
  if (c.n > Cap) c.n = Cap;
  for (int i = 0; i < c.n; ++i) c.c[i] = Scalar(0);
  for (int i = 0; i < a.n; ++i)
    for (int j = 0; j < b.n && i + j < Cap; ++j) c.c[i + j] += a.c[i] * b.c[j];
  return c;
}

/// alpha x + y.
template <class Scalar, int Cap>
Polynomial<Scalar, Cap> poly_axpy(Scalar alpha, const Polynomial<Scalar, Cap>& x, const Polynomial<Scalar, Cap>& y) {
  Polynomial<Scalar, Cap> r;
  r.n = x.n > y.n ? x.n : y.n;
  for (int i = 0; i < r.n; ++i) r.c[i] = (i < x.n ? alpha * x.c[i] : Scalar(0)) + (i < y.n ? y.c[i] : Scalar(0));
  return r;
}


// Iteration cap of newton_bisect for any bracket of finite Scalars. Proof that the loop ends on its own before it:
// the bracket [a, b] never grows; whenever 8 iterations in a row fail to shrink it to 0.7 of its width at the last
// such shrink, the next point is the midpoint, so every 9 iterations shrink it by 0.7 or more (the midpoint's
// rounding adds at most width / 8 while width > 4 eps |x|), and every 18 halve it. A width of at most
// 2^(max_exponent + 1) (two finite Scalars) reaches the stopping width 4 eps (|x| + floor) >= 4 eps min() =
// 2^(min_exponent - digits + 2) within max_exponent - min_exponent + digits - 1 halvings. For double:
// 18 x 2099 = 37 782 iterations (in practice < 10); for float 5004.
template <class Scalar>
constexpr int newton_bisect_cap() {
  using L = std::numeric_limits<Scalar>;
  return 18 * (L::max_exponent - L::min_exponent + L::digits + 1);
}

// The midpoint of [a, b], also when b - a overflows.
template <class Scalar>
Scalar midpoint(Scalar a, Scalar b) {
  const Scalar w = b - a;
  return w < std::numeric_limits<Scalar>::infinity() ? a + w / Scalar(2) : a / Scalar(2) + b / Scalar(2);
}

// Root of f on [a, b] where f changes sign (neg_at_a: f(a) < 0), from x0 in [a, b]: Newton's method safeguarded by
// bisection, so it never leaves the bracket. fdf(x, f, df) sets f(x) and f'(x). Stops when f(x) = 0, when the
// Newton correction is below 4 eps (|x| + floor), or when the bracket is that narrow (floor >= min(): an absolute
// resolution near 0); the cap (newton_bisect_cap) is a proven bound, never reached (see above), so reaching it is
// not an error case.
template <class Scalar, class F>
Scalar newton_bisect(const F& fdf, Scalar a, Scalar b, bool neg_at_a, Scalar x0, Scalar floor) {
  if (!(floor >= std::numeric_limits<Scalar>::min())) floor = std::numeric_limits<Scalar>::min();
  using std::fabs;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  Scalar x = x0, w_ref = b - a;
  int stalled = 0;
  for (int it = 0; it < newton_bisect_cap<Scalar>(); ++it) {
    FFPLAN_WORK_HOOK();
    Scalar fx, d;
    fdf(x, fx, d);
    if (fx == Scalar(0)) return x;
    if ((fx < Scalar(0)) == neg_at_a) a = x; else b = x;
    if (b - a <= Scalar(0.7) * w_ref) {
      w_ref = b - a;
      stalled = 0;
    } else {
      ++stalled;
    }
    Scalar xn = (d != Scalar(0)) ? x - fx / d : a;
    const Scalar tol = Scalar(4) * eps * (fabs(x) + floor);
    if (fabs(xn - x) <= tol && xn >= a && xn <= b) return xn;  // converged (also when the correction is below an ulp)
    if (!(xn > a && xn < b) || stalled >= 8) xn = midpoint(a, b);  // Newton left the bracket or stalls: bisect
    if (xn == x || !(b - a > tol)) return xn;
    x = xn;
  }
  return x;  // not reached (newton_bisect_cap)
}

// Root of a polynomial that changes sign on [a, b] (pa = p(a), p(b) of the opposite sign): newton_bisect from the
// midpoint, so it never leaves the bracket and always converges.
template <class Scalar, int Cap>
Scalar bracketed_root(const Polynomial<Scalar, Cap>& p, Scalar a, Scalar b, Scalar pa) {
  const Polynomial<Scalar, Cap> dp = p.derivative();
  return newton_bisect(
      [&](Scalar x, Scalar& f, Scalar& d) {
        f = p(x);
        d = dp(x);
      },
      a, b, pa < Scalar(0), midpoint(a, b), Scalar(1e-30));
}

}  // namespace detail

/// Real roots of p in the open interval (a, b), ascending, found exactly up to rounding by
/// recursive isolation: the roots of p' split [a, b] into monotone pieces, each bracketing at
/// most one root of p. Returns the count; roots of even multiplicity are found only where p is
/// exactly zero at a critical point (they do not matter for ranges). No heap.
template <class Scalar, int Cap>
int real_roots_in(const Polynomial<Scalar, Cap>& p, Scalar a, Scalar b, Scalar (&roots)[Cap]) {
  FFPLAN_WORK_HOOK();
  int deg = p.degree();
  while (deg > 0 && p.c[deg] == Scalar(0)) --deg;
  if (deg <= 0) return 0;
  Polynomial<Scalar, Cap> q = p;
  q.n = deg + 1;
  {  // scale to max |c_i| = 1: same roots, and no overflow in b^2 - 4ac or Horner for huge coefficients
    using std::fabs;
    Scalar big = 0;
    for (int i = 0; i <= deg; ++i) big = fabs(q.c[i]) > big ? fabs(q.c[i]) : big;
    if (!(big < std::numeric_limits<Scalar>::infinity())) return 0;  // non-finite coefficients: no roots
    for (int i = 0; i <= deg; ++i) q.c[i] /= big;
  }
  if (deg == 1) {
    const Scalar x = -q.c[0] / q.c[1];
    if (x > a && x < b) roots[0] = x;
    return (x > a && x < b) ? 1 : 0;
  }
  if (deg == 2) {  // closed form, the numerically stable way round
    using std::sqrt;
    const Scalar A = q.c[2], B = q.c[1], C = q.c[0];
    const Scalar disc = B * B - Scalar(4) * A * C;
    if (disc < Scalar(0)) return 0;
    const Scalar qq = -(B + (B < Scalar(0) ? -sqrt(disc) : sqrt(disc))) / Scalar(2);
    Scalar r1 = qq / A, r2 = (qq != Scalar(0)) ? C / qq : r1;
    if (r1 > r2) { const Scalar t = r1; r1 = r2; r2 = t; }
    int count = 0;
    if (r1 > a && r1 < b) roots[count++] = r1;
    if (r2 > a && r2 < b && r2 != r1) roots[count++] = r2;
    return count;
  }
  Scalar pts[Cap + 1];
  int np = 0;
  pts[np++] = a;
  if (deg >= 2) {
    Scalar crit[Cap];
    const int nc = real_roots_in(q.derivative(), a, b, crit);
    for (int i = 0; i < nc; ++i) pts[np++] = crit[i];
  }
  pts[np++] = b;
  int count = 0;
  for (int i = 0; i + 1 < np; ++i) {
    const Scalar x0 = pts[i], x1 = pts[i + 1];
    const Scalar f0 = q(x0), f1 = q(x1);
    if (i > 0 && f0 == Scalar(0)) {  // exact root at a critical point
      if (count == 0 || roots[count - 1] != x0) roots[count++] = x0;
      continue;
    }
    if ((f0 < Scalar(0) && f1 > Scalar(0)) || (f0 > Scalar(0) && f1 < Scalar(0))) {
      roots[count++] = detail::bracketed_root(q, x0, x1, f0);
    }
  }
  return count;
}

/// Minimum and maximum of a polynomial on the closed interval [a, b], and where they occur.
template <class Scalar>
struct Range {
  Scalar min /**< the minimum */, max;  ///< the maximum
  Scalar arg_min /**< where the minimum occurs */, arg_max;  ///< where the maximum occurs
};

/// Exact range on [a, b]: end points and the real roots of p' (the paper's extremes of h, Eq. 32).
template <class Scalar, int Cap>
Range<Scalar> range_on(const Polynomial<Scalar, Cap>& p, Scalar a, Scalar b) {
  using std::isfinite;
  Range<Scalar> r{p(a), p(a), a, a};
  bool finite = isfinite(r.min);
  auto take = [&](Scalar x) {
    const Scalar y = p(x);
    finite = finite && isfinite(y);
    if (y < r.min) { r.min = y; r.arg_min = x; }
    if (y > r.max) { r.max = y; r.arg_max = x; }
  };
  take(b);
  for (int i = 0; i < p.n; ++i) finite = finite && isfinite(p.c[i]);
  Scalar crit[Cap];
  const int nc = finite ? real_roots_in(p.derivative(), a, b, crit) : 0;
  for (int i = 0; i < nc; ++i) take(crit[i]);
  if (!finite) {  // overflowing coefficients: no range to report, and no comparison may pass
    r.min = r.max = std::numeric_limits<Scalar>::quiet_NaN();
  }
  return r;
}

}  // namespace ffplan
