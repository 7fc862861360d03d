// ffplan: small fixed-capacity polynomials (no heap), exact range on an interval, and the
// quintic rest-to-rest timing law used for w = f(t) (Eq. 17a).
#pragma once

#include <cmath>
#include <limits>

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

  /// Value and the first K-1 derivatives at x.
  template <int K>
  void eval_derivatives(Scalar x, Scalar (&out)[K]) const {
    Polynomial p = *this;
    for (int k = 0; k < K; ++k) {
      out[k] = p(x);
      p = p.derivative();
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


// Root of a polynomial that changes sign on [a, b] (pa = p(a), p(b) of the opposite sign):
// Newton's method safeguarded by bisection, so it never leaves the bracket and always converges.
template <class Scalar, int Cap>
Scalar bracketed_root(const Polynomial<Scalar, Cap>& p, Scalar a, Scalar b, Scalar pa) {
  using std::fabs;
  const Polynomial<Scalar, Cap> dp = p.derivative();
  const bool neg_at_a = pa < Scalar(0);
  Scalar x = a + (b - a) / Scalar(2);
  for (int it = 0; it < 200; ++it) {
    const Scalar fx = p(x);
    if (fx == Scalar(0)) return x;
    if ((fx < Scalar(0)) == neg_at_a) a = x; else b = x;
    const Scalar d = dp(x);
    Scalar xn = (d != Scalar(0)) ? x - fx / d : a;
    if (!(xn > a && xn < b)) xn = a + (b - a) / Scalar(2);  // Newton left the bracket: bisect
    if (xn == x || !(b - a > Scalar(0))) return xn;
    if (fabs(xn - x) <= Scalar(4) * std::numeric_limits<Scalar>::epsilon() * (fabs(x) + Scalar(1e-30))) return xn;
    x = xn;
  }
  return x;
}

}  // namespace detail

/// Real roots of p in the open interval (a, b), ascending, found exactly up to rounding by
/// recursive isolation: the roots of p' split [a, b] into monotone pieces, each bracketing at
/// most one root of p. Returns the count; roots of even multiplicity are found only where p is
/// exactly zero at a critical point (they do not matter for ranges). No heap.
template <class Scalar, int Cap>
int real_roots_in(const Polynomial<Scalar, Cap>& p, Scalar a, Scalar b, Scalar (&roots)[Cap]) {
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
