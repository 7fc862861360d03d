#!/usr/bin/env python3
"""Symbolic and numerical check of the general-mount (r0 != 0) transform of docs/general_mount.md.

Runs standalone (needs only SymPy; numerics use the standard library and mpmath, which ships with SymPy).
Prints one PASS/FAIL line per check and exits non-zero if any check fails.

The Pfaffian constants are written here from the paper (Eq. 6 / Eq. 18b / Appendix A), independently
of the C++ code:
  K01 = m0 r0 [l1 (m1+m2) + r1 m2] / M,  K02 = m0 m2 r0 l2 / M,  K12 = m2 l2 [m1 r1 + m0 (l1+r1)] / M,
  d00 = I0 + m0 (m1+m2) r0^2 / M,  d11 = I1 + (m0 m1 l1^2 + m1 m2 r1^2 + m0 m2 (l1+r1)^2) / M,
  d22 = I2 + m2 (m0+m1) l2^2 / M.
"""
import math
import random
import sys

import sympy as sp

failures = []


def check(name, ok, detail=""):
    print(("PASS " if ok else "FAIL ") + name + ((": " + detail) if detail else ""))
    if not ok:
        failures.append(name)


def is_zero(expr):
    """Exact zero test for trigonometric-rational expressions in theta0..2: expand sin/cos of sums, replace
    cos(theta_k), sin(theta_k) by symbols ck, sk, take the numerator and reduce it modulo ck^2 + sk^2 - 1."""
    cs = sp.symbols("cc0 cc1 cc2")
    ss = sp.symbols("ss0 ss1 ss2")
    e = sp.expand_trig(sp.expand(expr))
    e = e.subs({sp.cos(t): cv for t, cv in zip(th, cs)}).subs({sp.sin(t): sv for t, sv in zip(th, ss)})
    num = sp.numer(sp.together(e))
    num = sp.expand(num)
    if num == 0:
        return True
    gens = list(ss) + list(cs)
    _, rem = sp.reduced(num, [cv**2 + sv**2 - 1 for cv, sv in zip(cs, ss)], *gens)
    return sp.expand(rem) == 0


m0, m1, m2, I0, I1, I2, l1, l2, r0, r1 = sp.symbols("m0 m1 m2 I0 I1 I2 l1 l2 r0 r1", positive=True)
t0, t1, t2 = sp.symbols("theta0 theta1 theta2", real=True)
th = (t0, t1, t2)
M = m0 + m1 + m2
A = l1 * (m1 + m2) + r1 * m2          # K01 = m0 r0 A / M
C = m1 * r1 + m0 * (l1 + r1)          # K12 = m2 l2 C / M
K01 = m0 * r0 * A / M
K02 = m0 * m2 * r0 * l2 / M
K12 = m2 * l2 * C / M
d00 = I0 + m0 * (m1 + m2) * r0**2 / M
d11 = I1 + (m0 * m1 * l1**2 + m1 * m2 * r1**2 + m0 * m2 * (l1 + r1)**2) / M
d22 = I2 + m2 * (m0 + m1) * l2**2 / M
c = lambda a, b: sp.cos(a - b)
P = d00 + K01 * c(t0, t1) + K02 * c(t0, t2)   # Eq. 6a
Q = d11 + K01 * c(t0, t1) + K12 * c(t1, t2)   # Eq. 6b
R = d22 + K02 * c(t0, t2) + K12 * c(t1, t2)   # Eq. 6c
F = (P, Q, R)

# --- 1. factorisation of the couplings -----------------------------------------------------------
g0 = m0 * r0 * sp.sqrt(A / (M * C))
g1 = sp.sqrt(A * C / M)
g2 = m2 * l2 * sp.sqrt(C / (M * A))
g = (g0, g1, g2)
check("K01 = g0 g1", sp.simplify(g0 * g1 - K01) == 0)
check("K02 = g0 g2", sp.simplify(g0 * g2 - K02) == 0)
check("K12 = g1 g2", sp.simplify(g1 * g2 - K12) == 0)
check("g0 = sqrt(K01 K02 / K12)", sp.simplify(g0**2 - K01 * K02 / K12) == 0)

# --- 2. e_k = d_kk - g_k^2 in closed form ----------------------------------------------------------
e0 = I0 + m0 * m1 * r1 * r0**2 / C
e1 = I1 - m1 * l1 * r1
e2 = I2 + m1 * m2 * l1 * l2**2 / A
e = (e0, e1, e2)
check("e0 = d00 - g0^2 = I0 + m0 m1 r1 r0^2 / C", sp.simplify(d00 - g0**2 - e0) == 0)
check("e1 = d11 - g1^2 = I1 - m1 l1 r1", sp.simplify(d11 - g1**2 - e1) == 0)
check("e2 = d22 - g2^2 = I2 + m1 m2 l1 l2^2 / A", sp.simplify(d22 - g2**2 - e2) == 0)

# --- 3. the transform u = sum e_k theta_k, v = |Z|^2, w = arg Z satisfies Eq. 8 --------------------
# By checks 1-2, Eq. 6 reads P = E0 + G0^2 + G0 G1 c01 + G0 G2 c02 etc. with free symbols G_k, E_k; checking
# with free symbols proves the identity for every parameter set.
G = sp.symbols("G0 G1 G2", positive=True)
E = sp.symbols("E0 E1 E2", real=True)
Fa = (E[0] + G[0]**2 + G[0] * G[1] * c(t0, t1) + G[0] * G[2] * c(t0, t2),
      E[1] + G[1]**2 + G[0] * G[1] * c(t0, t1) + G[1] * G[2] * c(t1, t2),
      E[2] + G[2]**2 + G[0] * G[2] * c(t0, t2) + G[1] * G[2] * c(t1, t2))
Xa = sum(gk * sp.cos(tk) for gk, tk in zip(G, th))
Ya = sum(gk * sp.sin(tk) for gk, tk in zip(G, th))
ua = sum(ek * tk for ek, tk in zip(E, th))
va = Xa**2 + Ya**2
wa = sp.atan2(Ya, Xa)
dwa = []
for k in range(3):
    # d(atan2(Y, X)) = (X dY - Y dX) / (X^2 + Y^2)
    dwk = (Xa * sp.diff(Ya, th[k]) - Ya * sp.diff(Xa, th[k])) / va
    dwa.append(dwk)
    check("atan2 derivative identity, k=%d" % k, sp.simplify(sp.diff(wa, th[k]) - dwk) == 0)
    check("Eq. 8 (derived transform), component %d: du + v dw = (P, Q, R)" % k,
          is_zero(sp.diff(ua, th[k]) + va * dwk - Fa[k]))

# --- 4. Jacobian determinant: det d(u,v,w)/dtheta = -(P P' + Q Q' + R R') (Eq. 9, Eq. 12) ---------------
Pa, Qa, Ra = Fa
Pp = sp.diff(Qa, t2) - sp.diff(Ra, t1)
Qp = sp.diff(Ra, t0) - sp.diff(Pa, t2)
Rp = sp.diff(Pa, t1) - sp.diff(Qa, t0)
detJ = sp.Matrix([[sp.diff(ua, tk) for tk in th], [sp.diff(va, tk) for tk in th], dwa]).det()
check("det J = -(P P' + Q Q' + R R')", is_zero(detJ + (Pa * Pp + Qa * Qp + Ra * Rp)))
Jc = sp.Matrix([[sp.diff(ua, tk) for tk in th], [sp.diff(Xa, tk) for tk in th], [sp.diff(Ya, tk) for tk in th]])
detJc = (E[0] * G[1] * G[2] * sp.sin(t2 - t1) + E[1] * G[0] * G[2] * sp.sin(t0 - t2)
         + E[2] * G[0] * G[1] * sp.sin(t1 - t0))
check("det d(u,X,Y)/dtheta = e0 K12 sin(t2-t1) + e1 K02 sin(t0-t2) + e2 K01 sin(t1-t0)", is_zero(Jc.det() - detJc))
check("det d(u,v,w)/dtheta = 2 det d(u,X,Y)/dtheta", is_zero(detJ - 2 * Jc.det()))

# physical-parameter versions used below
X = sum(gk * sp.cos(tk) for gk, tk in zip(g, th))
Y = sum(gk * sp.sin(tk) for gk, tk in zip(g, th))
u = sum(ek * tk for ek, tk in zip(e, th))
v = X**2 + Y**2
w = sp.atan2(Y, X)

# --- 5. the paper's first integrals -------------------------------------------------------------------
w19a = (M * m0 * r0 / (m0 * l1 + r1 * (m0 + m1)) * sp.cos(t0) + M * sp.cos(t1)
        + M * m2 * l2 / (m2 * r1 + l1 * (m1 + m2)) * sp.cos(t2))
check("Eq. 19a w = (M / g1) Re Z", is_zero(w19a - M / g1 * X))
beta18b = K12 * c(t1, t2) + K02 * c(t0, t2) + K01 * c(t0, t1)
check("Eq. 18b beta = (|Z|^2 - sum g_k^2) / 2", is_zero(beta18b - (v - (g0**2 + g1**2 + g2**2)) / 2))

# A correct (u, v) for the paper's own w = (M/g1) X:  X dY - Y dX = d(XY) - 2 Y dX.
cw = M / g1
u_pw = u + X * Y
v_pw = -2 * Y / cw
for k in range(3):
    check("Eq. 8 with the paper's w (19a): u = sum e theta + XY, v = -2 g1 Y / M, component %d" % k,
          is_zero(sp.diff(u_pw, th[k]) + v_pw * sp.diff(cw * X, th[k]) - F[k]))

# --- 6. Appendix B coefficients against the correct ones ------------------------------------------------
a = {}
a[1] = (m0 * m1 * r0**2 * r1 + I0 * (l1 * m0 + (m0 + m1) * r1)) / (l1 * m0 + (m0 + m1) * r1)
a[2] = (l1 * l2**2 * m1 * m2 + I2 * (r1 * m2 + (m1 + m2) * l1)) / (r1 * m2 + (m1 + m2) * l1)
a[3] = -I1 + l1 * m1 * r1
a[4] = -I1 + l1 * m1 * r1
a[5] = -m0 * r0 * (r1 * m2 + (m1 + m2) * l1) / M
a[6] = -(l1 * m0 + (m0 + m1) * r1) * (r1 * m2 + (m1 + m2) * l1) / M
a[7] = -l2 * m2 * (l1 * m0 + (m0 + m1) * r1) / M
a[8] = m0**2 * r0**2 * (r1 * m2 + (m1 + m2) * l1) / (M * (l1 * m0 + (m0 + m1) * r1))
a[9] = (l1 * m0 + (m0 + m1) * r1) * (r1 * m2 + (m1 + m2) * l1) / M
a[10] = l2**2 * m2**2 * (l1 * m0 + (m0 + m1) * r1) / (M * (r1 * m2 + (m1 + m2) * l1))
a[11] = m0 * r0 * (r1 * m2 + (m1 + m2) * l1) / M
a[12] = l2 * m0 * m2 * r0 / M
a[13] = l2 * m2 * (l1 * m0 + (m0 + m1) * r1) / M
b = {}
b[0] = (-I1 + l1 * m1 * r1) / M
_n = l1 * m0 * (l2 * m2 + (m1 + m2) * r0) + m2 * r1 * (m0 * r0 + (m0 + m1) * l2)
b[1] = m0 * r0 * _n / (M**2 * (l1 * m0 + (m0 + m1) * r1))
b[2] = -m0**2 * r0**2 * (r1 * m2 + (m1 + m2) * l1) / (M**2 * (l1 * m0 + (m0 + m1) * r1))
b[3] = _n / M**2
b[4] = -2 * m0 * r0 * (r1 * m2 + (m1 + m2) * l1) / M**2
b[5] = -(l1 * m0 + (m0 + m1) * r1) * (r1 * m2 + (m1 + m2) * l1) / M**2
b[6] = l2 * m2 * _n / (M**2 * (l1 * m0 + (m0 + m1) * r1))
b[7] = 2 * l2 * m0 * m2 * r0 / M**2
b[8] = -2 * l2 * m2 * (l1 * m0 + (m0 + m1) * r1) / M**2
b[9] = -l2**2 * m2**2 * (l1 * m0 + (m0 + m1) * r1) / (M**2 * (r1 * m2 + (m1 + m2) * l1))
b[10] = (l1 * m0 + (m0 + m1) * r1) * (r1 * m2 + (m1 + m2) * l1) / M**2
b[11] = -2 * m0 * r0 * (r1 * m2 + (m1 + m2) * l1) / M**2
b[12] = -2 * (l1 * m0 + (m0 + m1) * r1) * (r1 * m2 + (m1 + m2) * l1) / M**2
b[13] = -2 * l2 * m2 * (l1 * m0 + (m0 + m1) * r1) / M**2
c0 = m0 * r0 / (l1 * m0 + (m0 + m1) * r1) + l2 * m2 / (r1 * m2 + (m1 + m2) * l1)
c1 = -m0 * r0 / (l1 * m0 + (m0 + m1) * r1)
c2 = -l2 * m2 / (r1 * m2 + (m1 + m2) * l1)

sz = lambda x: sp.simplify(x) == 0
check("App. B: alpha1 = e0 (coefficient of theta0 correct)", sz(a[1] - e0))
check("App. B: alpha2 = e2 (coefficient of theta2 correct)", sz(a[2] - e2))
check("App. B: alpha3 = -e1 (alpha3 arcsin(cos theta1) = e1 theta1 + const only for theta1 in [0, pi])", sz(a[3] + e1))
check("App. B: alpha11, alpha12, alpha13 = K01, K02, K12 (the XY cross terms, correct)",
      sz(a[11] - K01) and sz(a[12] - K02) and sz(a[13] - K12))
check("App. B: alpha8, alpha9, alpha10 = g0^2, g1^2, g2^2 = TWICE the XY value g_k^2/2 for sin(2 theta_k)",
      sz(a[8] - g0**2) and sz(a[9] - g1**2) and sz(a[10] - g2**2))
check("App. B: (alpha5, alpha6, alpha7) = -g1 (g0, g1, g2): their sum is -g1 Re Z, a function of w only",
      sz(a[5] + g1 * g0) and sz(a[6] + g1 * g1) and sz(a[7] + g1 * g2))
check("App. B: c1 = -g0/g1, c2 = -g2/g1, c0 = (g0+g2)/g1: the arcsin/sqrt argument is (g0+g2-Re Z)/g1, w only",
      sz(c1 + g0 / g1) and sz(c2 + g2 / g1) and sz(c0 - (g0 + g2) / g1))
check("App. B: b11, b12, b13 = -2 g1 (g0, g1, g2)/M: the sine terms of 19c are exactly v = -2 g1 Im Z / M",
      sz(b[11] + 2 * g1 * g0 / M) and sz(b[12] + 2 * g1 * g1 / M) and sz(b[13] + 2 * g1 * g2 / M))
# The alpha4..alpha7 terms of 19b are a function G of w alone (the argument s = (g0 + g2 - X)/g1 and the factor
# -g1 X both depend on X = g1 w / M only). Adding G(w) to u and -G'(w) to v is a legitimate freedom of the
# transform (d(u + G) + (v - G') dw = du + v dw). The fraction terms and b10 of 19c should then be
# -G'(w) = (g1/M) [alpha4/g1 + g1 (1 - s^2) + X s] / sqrt(1 - s^2), i.e. numerator (alpha4 + X (g0 + g2 - X)) / M
# over sqrt(1 - s^2), plus (g1^2 / M) sqrt(1 - s^2). Compare coefficient by coefficient:
gs = g0 + g2
check("App. B: b0 = alpha4 / M (consistent with the G(w) pair)", sz(b[0] - a[4] / M))
check("App. B: b10 = g1^2 / M (consistent)", sz(b[10] - g1**2 / M))
check("App. B: b1, b3 = g0 (g0+g2)/M, g1 (g0+g2)/M (consistent)", sz(b[1] - g0 * gs / M) and sz(b[3] - g1 * gs / M))
check("App. B: b2, b5, b9 = -g0^2/M, -g1^2/M, -g2^2/M (consistent)",
      sz(b[2] + g0**2 / M) and sz(b[5] + g1**2 / M) and sz(b[9] + g2**2 / M))
check("App. B: b4, b8 = -2 g0 g1/M, -2 g1 g2/M (consistent)", sz(b[4] + 2 * g0 * g1 / M) and sz(b[8] + 2 * g1 * g2 / M))
check("App. B FAULT: b7 has the wrong sign (printed +2 g0 g2/M, needed -2 g0 g2/M)",
      sz(b[7] - 2 * g0 * g2 / M) and not sz(b[7] + 2 * g0 * g2 / M))
b6_needed = g2 * gs / M
check("App. B FAULT: b6 has the wrong denominator (printed .../(l1 m0 + (m0+m1) r1), needed .../(r1 m2 + (m1+m2) l1))",
      not sz(b[6] - b6_needed) and sz(b[6] * C / A - b6_needed))

# --- 7. numerics: printed Eqs. 19b/19c with Table 1 and r0 = 0.5 m ------------------------------------
s_arg = c0 + c1 * sp.cos(t0) - sp.cos(t1) + c2 * sp.cos(t2)
root = sp.sqrt(1 - s_arg**2)
u19b = (a[1] * t0 + a[2] * t2 + a[3] * sp.asin(sp.cos(t1)) + a[4] * sp.asin(s_arg)
        + (a[5] * sp.cos(t0) + a[6] * sp.cos(t1) + a[7] * sp.cos(t2)) * root
        + a[8] * sp.sin(2 * t0) + a[9] * sp.sin(2 * t1) + a[10] * sp.sin(2 * t2)
        + a[11] * sp.sin(t0 + t1) + a[12] * sp.sin(t0 + t2) + a[13] * sp.sin(t1 + t2))
v19c = ((b[0] + b[1] * sp.cos(t0) + b[2] * sp.cos(t0)**2 + b[3] * sp.cos(t1) + b[4] * sp.cos(t0) * sp.cos(t1)
         + b[5] * sp.cos(t1)**2 + b[6] * sp.cos(t2) + b[7] * sp.cos(t0) * sp.cos(t2)
         + b[8] * sp.cos(t1) * sp.cos(t2) + b[9] * sp.cos(t2)**2) / root
        + b[10] * root + b[11] * sp.sin(t0) + b[12] * sp.sin(t1) + b[13] * sp.sin(t2))
table1 = {m0: 40, m1: 4, m2: 3, I0: sp.Rational(1667, 1000), I1: sp.Rational(333, 1000), I2: sp.Rational(1, 4),
          l1: sp.Rational(1, 2), l2: sp.Rational(1, 2), r1: sp.Rational(1, 2), r0: sp.Rational(1, 2)}


def residual_fn(uu, vv, ww):
    exprs = [sp.diff(uu, tk) + vv * sp.diff(ww, tk) - Fk for tk, Fk in zip(th, F)]
    fs = [sp.lambdify(th, ex.subs(table1), "math") for ex in exprs]
    return lambda x: math.sqrt(sum(float(abs(f(*x)))**2 for f in fs))


rng = random.Random(12345)
pts = [tuple(rng.uniform(-math.pi, math.pi) for _ in range(3)) for _ in range(200)]
sfun = sp.lambdify(th, s_arg.subs(table1), "math")
inside = [x for x in pts if abs(sfun(*x)) < 1]
Fnorm = [sp.lambdify(th, Fk.subs(table1), "math") for Fk in F]
Fmax = max(max(abs(f(*x)) for f in Fnorm) for x in pts)

res_ours = residual_fn(u, v, w)
worst_ours = max(res_ours(x) for x in pts)
check("numeric Eq. 8, derived transform, Table 1 r0 = 0.5 (200 random points)", worst_ours < 1e-12,
      "max |grad u + v grad w - (P,Q,R)| = %.3g kg m^2" % worst_ours)
res_pw = residual_fn(u_pw, v_pw, cw * X)
worst_pw = max(res_pw(x) for x in pts)
check("numeric Eq. 8, paper's w with corrected u, v (200 random points)", worst_pw < 1e-12, "max = %.3g" % worst_pw)

res_19 = residual_fn(u19b, v19c, w19a)
vals = sorted(res_19(x) for x in inside)
worst19, med19 = vals[-1], vals[len(vals) // 2]
print("INFO %d of 200 random points satisfy Eq. 20 (|arcsin argument| < 1); |P|,|Q|,|R| <= %.3g kg m^2"
      % (len(inside), Fmax))
print("INFO printed 19a/19b/19c: |grad u + v grad w - (P,Q,R)| median %.3g, max %.3g kg m^2, min %.3g"
      % (med19, worst19, vals[0]))
check("printed Eqs. 19b/19c FAIL Eq. 8 (residual of order 1 kg m^2 at random points)", med19 > 0.1,
      "median %.3g, max %.3g kg m^2" % (med19, worst19))
# Repair test: halve alpha8..10 and replace alpha3 arcsin(cos theta1) by e1 theta1; the rest (alpha4 .. alpha7 terms)
# is then a function of w only, so the repaired u with the SINE part of 19c (b11..b13) and a v-correction from the
# w-only terms must satisfy Eq. 8. We check the two attributions separately.
u_rep = (a[1] * t0 + e1 * t1 + a[2] * t2 + (a[8] * sp.sin(2 * t0) + a[9] * sp.sin(2 * t1) + a[10] * sp.sin(2 * t2)) / 2
         + a[11] * sp.sin(t0 + t1) + a[12] * sp.sin(t0 + t2) + a[13] * sp.sin(t1 + t2))
v_rep = b[11] * sp.sin(t0) + b[12] * sp.sin(t1) + b[13] * sp.sin(t2)
check("repaired 19b (alpha8..10 halved, e1 theta1 for the arcsin(cos theta1) term, w-only terms dropped) "
      "+ sine part of 19c satisfies Eq. 8", max(residual_fn(u_rep, v_rep, w19a)(x) for x in pts) < 1e-12)
# Minimal correction of the printed text: alpha8..10 halved, e1 theta1 for alpha3 arcsin(cos theta1), b7 sign flipped,
# b6 with the denominator A. With every other printed term kept (the G(w) pair included), Eq. 8 must hold where
# Eq. 20 holds.
u19b_fix = u19b - a[3] * sp.asin(sp.cos(t1)) + e1 * t1 - (a[8] * sp.sin(2 * t0) + a[9] * sp.sin(2 * t1)
                                                          + a[10] * sp.sin(2 * t2)) / 2
v19c_fix = v19c + (-2 * b[7] * sp.cos(t0) * sp.cos(t2) + (b6_needed - b[6]) * sp.cos(t2)) / root
rf = residual_fn(u19b_fix, v19c_fix, w19a)
worst_fix = max(rf(x) for x in inside)
check("printed 19b/19c with the four corrections (alpha3 term, alpha8..10, b6, b7) satisfy Eq. 8 where Eq. 20 holds",
      worst_fix < 1e-11, "max residual %.3g kg m^2 at %d points" % (worst_fix, len(inside)))
# Each single fault alone: residual with only that one left uncorrected.
for label, uu, vv in [
        ("alpha3 arcsin(cos theta1) only", u19b_fix + a[3] * sp.asin(sp.cos(t1)) - e1 * t1, v19c_fix),
        ("alpha8..10 only", u19b_fix + (a[8] * sp.sin(2 * t0) + a[9] * sp.sin(2 * t1) + a[10] * sp.sin(2 * t2)) / 2,
         v19c_fix),
        ("b6 only", u19b_fix, v19c_fix - (b6_needed - b[6]) * sp.cos(t2) / root),
        ("b7 only", u19b_fix, v19c_fix + 2 * b[7] * sp.cos(t0) * sp.cos(t2) / root)]:
    rr = sorted(residual_fn(uu, vv, w19a)(x) for x in inside)
    print("INFO residual with only the %s fault left in: median %.3g, max %.3g kg m^2" % (label, rr[len(rr) // 2], rr[-1]))
# Is the printed u minus the correct one a function of w alone (the gauge freedom u + G(w), v - G'(w))?
# Then grad(u19b - u_pw) would be parallel to grad w: test the cross product.
diffu = u19b - u_pw
cross = sp.Matrix([sp.diff(diffu, tk) for tk in th]).cross(sp.Matrix([sp.diff(w19a, tk) for tk in th]))
cf = [sp.lambdify(th, ck.subs(table1), "mpmath") for ck in cross]
cr = max(math.sqrt(sum(float(abs(f(*x)))**2 for f in cf)) for x in inside)
check("printed 19b is NOT the correct u plus a function of w (grad(u19b - u) x grad w != 0)", cr > 1e-3,
      "max |cross| = %.3g" % cr)

# --- 8. r0 -> 0: coefficients continuous, relation with the CM transform (Eq. 25) ---------------------------
check("r0 -> 0: g0 -> 0, g1, g2, e1, e2 independent of r0, e0 -> I0",
      sp.limit(g0, r0, 0) == 0 and all(sp.diff(x, r0) == 0 for x in (g1, g2, e1, e2))
      and sp.simplify(sp.limit(e0, r0, 0) - I0) == 0)
sub0 = {r0: 0}
u_cm = d00.subs(sub0) * t0 + d22 * t2 - K12 * sp.sin(t1 - t2)     # Eq. 25a with alpha0 = I0, alpha2, alpha3
v_cm = d11 + 2 * K12 * sp.cos(t1 - t2)                              # Eq. 25b
kap = d11 - g1**2 - g2**2
check("r0 = 0: v_CM (Eq. 25b) = v + (d11 - g1^2 - g2^2)", is_zero(v_cm - (v.subs(sub0) + kap)))
check("r0 = 0: u_CM (Eq. 25a) = u - (d11 - g1^2 - g2^2) theta1 + g2^2 (theta2 - theta1) + K12 sin(theta2 - theta1)",
      is_zero(u_cm - (u.subs(sub0) - kap * t1 + g2**2 * (t2 - t1) + K12 * sp.sin(t2 - t1))))
# arg Z = theta1 + atan2(g2 sin q2, g1 + g2 cos q2) at r0 = 0  <=>  Z exp(-i theta1) = g1 + g2 exp(i q2)
Zr = (X + sp.I * Y).subs(sub0) * sp.exp(-sp.I * t1)
check("r0 = 0: Z e^{-i theta1} = g1 + g2 e^{i (theta2 - theta1)}, so w = theta1 + atan2(g2 sin q2, g1 + g2 cos q2)",
      is_zero(sp.re(sp.expand_complex(Zr)) - (g1 + g2 * sp.cos(t2 - t1)))
      and is_zero(sp.im(sp.expand_complex(Zr)) - g2 * sp.sin(t2 - t1)))

print("SUMMARY: %d failure(s)" % len(failures))
sys.exit(1 if failures else 0)
