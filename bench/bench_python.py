"""ffplan Python benchmarks: each line is ffplan (through the bindings) beside what a user would
otherwise write in Python, measured in the same run, with the ratio baseline / ffplan.
Not a test: nothing asserts a time. Run with `make bench` (or .venv/bin/python bench/bench_python.py)."""
from __future__ import annotations

import statistics
import time

import numpy as np

import ffplan

DEG = np.pi / 180
P = ffplan.SystemParams.paper_example()
A = np.array([10.0, 40.0, 45.0]) * DEG
G = np.array([-45.0, 60.0, 70.0]) * DEG
T = 10.0


def median_time(fn, reps=15, min_batch=2e-3):
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        if time.perf_counter() - t0 > min_batch or n > 1 << 20:
            break
        n *= 2
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n)
    return statistics.median(out)


def fmt(t):
    if t < 1e-6:
        return f"{t * 1e9:8.1f} ns"
    if t < 1e-3:
        return f"{t * 1e6:8.2f} us"
    return f"{t * 1e3:8.2f} ms"


def row(what, t_ff, base, t_base, note=""):
    print(f"{what:44s} {fmt(t_ff)} | {base:40s} {fmt(t_base)} | ratio {t_base / t_ff:8.1f}x {note}")


# --- a straightforward NumPy implementation of the same equations (the baseline) -----------------
def np_alpha(m, I, l, r):
    m0, m1, m2 = m
    M = m.sum()
    a0 = I[0]
    a1 = I[1] + m0 * m1 / M * l[1] ** 2 + m1 * m2 / M * r[1] ** 2 + m0 * m2 / M * (l[1] + r[1]) ** 2  # Eq. 22b
    a2 = I[2] + m2 * (m0 + m1) / M * l[2] ** 2  # Eq. 22c
    a3 = m2 * l[2] / M * (m1 * r[1] + m0 * (l[1] + r[1]))  # Eq. 22d
    return a0, a1, a2, a3


def np_plan(m, I, l, r, th_in, th_fin, b4):
    a0, a1, a2, a3 = np_alpha(m, I, l, r)
    u = lambda th: a0 * th[0] + a2 * th[2] - a3 * np.sin(th[1] - th[2])  # Eq. 25a
    v = lambda th: a1 + 2 * a3 * np.cos(th[1] - th[2])  # Eq. 25b
    wi, wf = th_in[1], th_fin[1]
    Mx = np.array([[1, wi, wi**2, wi**3], [1, wf, wf**2, wf**3], [0, 1, 2 * wi, 3 * wi**2], [0, 1, 2 * wf, 3 * wf**2]])
    rhs = np.array([u(th_in) - b4 * wi**4, u(th_fin) - b4 * wf**4, -v(th_in) - 4 * b4 * wi**3, -v(th_fin) - 4 * b4 * wf**3])
    b = np.linalg.solve(Mx, rhs)  # Eq. 30
    coef = np.array([b[0], b[1], b[2], b[3], b4])
    dcoef = np.polynomial.polynomial.polyder(coef)
    hcoef = -dcoef / (2 * a3)
    hcoef[0] -= a1 / (2 * a3)  # Eq. 31
    crit = np.polynomial.polynomial.polyroots(np.polynomial.polynomial.polyder(hcoef))
    ws = [wi, wf] + [c.real for c in crit if abs(c.imag) < 1e-12 and min(wi, wf) < c.real < max(wi, wf)]
    hv = np.polynomial.polynomial.polyval(np.array(ws), hcoef)
    return coef, (a0, a1, a2, a3), hv.min(), hv.max()


def np_sample(m, I, l, r, th_in, th_fin, b4, t):
    """theta, theta_dot, theta_ddot and tau at times t, vectorised NumPy (chain rule as in the paper)."""
    coef, (a0, a1, a2, a3), _, _ = np_plan(m, I, l, r, th_in, th_fin, b4)
    pp = np.polynomial.polynomial
    tau_ = t / T
    s = 10 * tau_**3 - 15 * tau_**4 + 6 * tau_**5
    sd = (30 * tau_**2 - 60 * tau_**3 + 30 * tau_**4) / T
    sdd = (60 * tau_ - 180 * tau_**2 + 120 * tau_**3) / T**2
    wi, wf = th_in[1], th_fin[1]
    w, wd, wdd = wi + (wf - wi) * s, (wf - wi) * sd, (wf - wi) * sdd
    g, g1, g2, g3 = (pp.polyval(w, pp.polyder(coef, k)) if k else pp.polyval(w, coef) for k in range(4))
    h = np.clip((-g1 - a1) / (2 * a3), -1, 1)
    hw, hww = -g2 / (2 * a3), -g3 / (2 * a3)
    ht, htt = hw * wd, hww * wd**2 + hw * wdd
    sg = 1.0 if np.sin(th_in[2] - th_in[1]) >= 0 else -1.0
    phi = sg * np.arccos(h)
    sphi = sg * np.sqrt(1 - h * h)
    phid = -ht / sphi
    phidd = -(htt + h * phid**2) / sphi
    th2, th2d, th2dd = w + phi, wd + phid, wdd + phidd
    ut, utt = g1 * wd, g2 * wd**2 + g1 * wdd
    th0 = (g - a2 * th2 - a3 * sphi) / a0
    th0d = (ut - a2 * th2d - a3 * h * phid) / a0
    th0dd = (utt - a2 * th2dd - a3 * (h * phidd - sphi * phid**2)) / a0
    q = np.stack([w - th0, th2 - w], axis=1)
    qd = np.stack([wd - th0d, phid], axis=1)
    qdd = np.stack([wdd - th0dd, phidd], axis=1)
    # Eq. 1 with H(q) of Eq. A2 and C by Christoffel symbols of central-difference dH/dq.
    def H(qq):
        m0, m1, m2 = m
        M = m.sum()
        k01 = m0 * r[0] / M * (l[1] * (m1 + m2) + r[1] * m2)
        k02 = m0 * m2 / M * r[0] * l[2]
        k12 = m2 * l[2] / M * (m1 * r[1] + m0 * (l[1] + r[1]))
        d00 = I[0] + m0 * (m1 + m2) / M * r[0] ** 2
        d11, d22 = a1, a2
        d01, d02, d12 = k01 * np.cos(qq[:, 0]), k02 * np.cos(qq[:, 0] + qq[:, 1]), k12 * np.cos(qq[:, 1])
        D0, D1, D2 = d00 + d01 + d02, d01 + d11 + d12, d02 + d12 + d22
        D = D0 + D1 + D2
        S = D1 + D2
        return np.stack([np.stack([d11 + 2 * d12 + d22 - S * S / D, d12 + d22 - D2 * S / D], -1),
                         np.stack([d12 + d22 - D2 * S / D, d22 - D2 * D2 / D], -1)], -2)
    Hq = H(q)
    eps = 1e-6
    dH = [(H(q + eps * e) - H(q - eps * e)) / (2 * eps) for e in (np.array([1.0, 0]), np.array([0, 1.0]))]
    C = np.zeros_like(Hq)
    for i in range(2):
        for j in range(2):
            for k in range(2):
                C[:, i, j] += 0.5 * (dH[k][:, i, j] + dH[j][:, i, k] - dH[i][:, j, k]) * qd[:, k]
    tau = np.einsum("nij,nj->ni", Hq, qdd) + np.einsum("nij,nj->ni", C, qd)
    return np.stack([th0, w, th2], 1), np.stack([th0d, wd, th2d], 1), np.stack([th0dd, wdd, th2dd], 1), tau


def main():
    print(f"ffplan {ffplan.__version__} Python benchmarks (median of 15 batches; ratio = baseline / ffplan)")
    libs = sorted({line.split()[-1] for line in open("/proc/self/maps") if "libsundials" in line})
    print("CVODE:", ", ".join(libs) if libs else "linked into ffplan._core (static)", "\n")
    m, I, l, r = P.m, P.I, P.l, P.r
    t_plan = median_time(lambda: ffplan.plan(P, A, G, T, 1.0))
    t_np_plan = median_time(lambda: np_plan(m, I, l, r, A, G, 1.0))
    row("ffplan.plan() (binding, exact feasibility)", t_plan, "NumPy: Eq. 30 solve + np roots of h'", t_np_plan)

    pl = ffplan.plan(P, A, G, T, 1.0)
    ts = np.linspace(0, T, 1000)
    t_s = median_time(lambda: pl.sample(ts))
    t_np_s = median_time(lambda: np_sample(m, I, l, r, A, G, 1.0, ts))
    ours = pl.sample(ts)
    th, thd, thdd, tau = np_sample(m, I, l, r, A, G, 1.0, ts)
    agree = max(np.abs(ours.theta - th).max(), np.abs(ours.tau - tau).max() / np.abs(tau).max())
    row("Plan.sample(1000 times) (vectorised)", t_s, "NumPy vectorised, same equations", t_np_s,
        f"(agree to {agree:.1e})")
    t_tau = median_time(lambda: ffplan.joint_torques(P, ours.q, ours.q_dot, ours.q_ddot))
    print(f"    of which ffplan.joint_torques on 1000 states: {fmt(t_tau)}")

    chk = ffplan.verify_attitude(P, pl, rtol=1e-10, atol=1e-12)
    t_cv = median_time(lambda: ffplan.verify_attitude(P, pl, rtol=1e-10, atol=1e-12), reps=5)
    try:
        from scipy.integrate import solve_ivp

        def rhs(t, y):
            s = pl.sample(t)
            th_ = np.array([y[0], s.theta[1], s.theta[2]])
            pqr = ffplan.pfaffian(P, th_)
            return [-(pqr[1] * s.theta_dot[1] + pqr[2] * s.theta_dot[2]) / pqr[0]]  # Eq. 4

        # The same job as ffplan's check: integrate Eq. 4 at the same tolerances and compare with the plan's
        # theta_0 at the same 1001 uniform times (t_eval: DOP853's dense output; the plan sampled vectorised).
        ts = np.linspace(0, T, 1001)

        def scipy_check(t_eval):
            sol = solve_ivp(rhs, (0, T), [A[0]], method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t_eval)
            if t_eval is None:  # the end only, against the goal
                return sol, abs(sol.y[0, -1] - G[0])
            th0 = pl.sample(sol.t).theta[:, 0]
            return sol, float(np.abs(sol.y[0] - th0).max())

        sol, err = scipy_check(ts)
        t_sp = median_time(lambda: scipy_check(ts), reps=3)
        ver = ffplan.Verifier(P, rtol=1e-10, atol=1e-12)
        t_ver = median_time(lambda: ver.verify(pl), reps=7)
        row("ffplan.Verifier.verify(), 1001 check times", t_ver, "solve_ivp DOP853 + the same 1001-time check", t_sp,
            f"(goal: >= 50x; CVODE {chk.steps} steps, {chk.rhs_evals} rhs, max err {chk.max_error:.1e}; "
            f"DOP853 {sol.nfev} rhs, max err {err:.1e})")
        row("ffplan.verify_attitude(), 1001 check times", t_cv, "solve_ivp DOP853 + the same 1001-time check", t_sp)
        # End point only: no dense output on either side.
        sol_end, err_end = scipy_check(None)
        t_sp_end = median_time(lambda: scipy_check(None), reps=3)
        ver_end = ffplan.Verifier(P, rtol=1e-10, atol=1e-12, n_check=2)
        t_ver_end = median_time(lambda: ver_end.verify(pl), reps=7)
        row("ffplan.Verifier(n_check=2).verify(), end only", t_ver_end, "solve_ivp DOP853 to T, end only", t_sp_end,
            f"(DOP853 {len(sol_end.t) - 1} steps, {sol_end.nfev} rhs, final err {err_end:.1e})")
    except ImportError:
        print("verify_attitude(): scipy not installed, no baseline")

    if hasattr(ffplan, "reachable_attitudes"):
        t_r = median_time(lambda: ffplan.reachable_attitudes(P, A, G[1], G[2]), reps=7)

        def grid():
            xs = []
            for x in np.arange(-100, -20, 0.5):
                for b4 in np.arange(-100, 100, 0.5):
                    c, (a0, a1, a2, a3), hmin, hmax = np_plan(m, I, l, r, A, np.array([x * DEG, G[1], G[2]]), b4)
                    if hmin > -1 and hmax < 1:
                        xs.append(x)
                        break
            return min(xs), max(xs)

        t0 = time.perf_counter()
        lo, hi = grid()
        t_g = time.perf_counter() - t0
        R = ffplan.reachable_attitudes(P, A, G[1], G[2])
        row("ffplan.reachable_attitudes() exact", t_r, "NumPy grid 0.5 deg x 0.5 over [-100,-20]", t_g,
            f"(exact ({R.lo / DEG:.3f}, {R.hi / DEG:.3f}) deg, grid [{lo:.1f}, {hi:.1f}] deg)")

    try:
        import sys
        from pathlib import Path

        import pinocchio as pin

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
        from pinocchio_model import build_model, free_floating_motion
    except ImportError:
        print("torques vs Pinocchio RNEA: skipped (pin is not installed)")
        return
    model, data = build_model(P)
    n = 200
    q, qd, qdd = ours.q[::5][:n], ours.q_dot[::5][:n], ours.q_ddot[::5][:n]
    rot = np.column_stack([ours.theta[::5][:n, 0], q])

    def pin_torques():
        out = np.empty((len(q), 2))
        for i in range(len(q)):
            qq, v, a = free_floating_motion(model, data, rot[i], qd[i], qdd[i])
            out[i] = pin.rnea(model, data, qq, v, a)[3:]
        return out

    tp = pin_torques()
    tf = ffplan.joint_torques(P, q, qd, qdd)
    t_pin = median_time(pin_torques, reps=5)
    t_ff = median_time(lambda: ffplan.joint_torques(P, q, qd, qdd))
    row(f"ffplan.joint_torques ({n} states, Eq. 1)", t_ff, "Pinocchio RNEA + free-floating base", t_pin,
        f"(agree to {np.abs(tp - tf).max():.1e} N m)")

    bench_maneuver()


def bench_maneuver():
    """plan_maneuver() through the binding against a brute-force waypoint search written in Python: every
    waypoint (pair) on a 24 x 2 grid, each segment's interval from ffplan.reachable_attitudes() (exact),
    fewest segments first, each candidate planned and its joint ranges sampled (2001 points per segment)."""
    goal = np.array([60.0, 90.0, 95.0]) * DEG
    rng = np.array([[-170.0, 170.0], [-170.0, 170.0]]) * DEG
    man = ffplan.plan_maneuver(P, A, goal, q_range=rng, max_segments=8)
    t_ff = median_time(lambda: ffplan.plan_maneuver(P, A, goal, q_range=rng, max_segments=8), reps=7)
    wps = [np.array([0.0, w, w + np.arccos(h)]) for h in (0.9, -0.9)
           for w in A[1] + np.linspace(-np.pi, np.pi, 24)]
    bounds = (-np.inf, np.inf)

    def interval(x, y):
        try:
            r = ffplan.reachable_attitudes(P, x, y[1], y[2], b4_bounds=bounds)
        except ffplan.FfplanError:  # theta1 does not move between these two
            return None
        return None if r is None else (r.lo - x[0], r.hi - x[0])

    def brute():
        target = goal[0] - A[0]
        memo = {}

        def iv(i, j, x, y):
            if (i, j) not in memo:
                memo[i, j] = interval(x, y)
            return memo[i, j]

        def feasible(ids, chain):
            ivs = [iv(ids[k], ids[k + 1], chain[k], chain[k + 1]) for k in range(len(chain) - 1)]
            if any(r is None for r in ivs):
                return False
            lo, hi = sum(r[0] for r in ivs), sum(r[1] for r in ivs)
            if not lo < target < hi:
                return False
            lam, cur = (target - lo) / (hi - lo), A
            for k, r in enumerate(ivs):  # plans at the same place lam of each interval, q ranges sampled
                nxt = chain[k + 1].copy()
                nxt[0] = goal[0] if k == len(ivs) - 1 else cur[0] + r[0] + lam * (r[1] - r[0])
                try:
                    pl = ffplan.plan(P, cur, nxt, 10.0, b4=None)
                except ffplan.PlanningError:
                    return False
                q = pl.sample(np.linspace(0, 10.0, 2001)).q
                if q.min() < rng[0, 0] or q.max() > rng[0, 1]:
                    return False
                cur = pl.theta_fin
            return True

        if feasible([-1, -2], [A, goal]):
            return 1
        for i, w in enumerate(wps):
            if feasible([-1, i, -2], [A, w, goal]):
                return 2
        for i, w in enumerate(wps):
            for j, v in enumerate(wps):
                if i != j and feasible([-1, i, j, -2], [A, w, v, goal]):
                    return 3
        return 0

    t0 = time.perf_counter()
    n_brute = brute()
    t_brute = time.perf_counter() - t0
    row("ffplan.plan_maneuver() to 60 deg, |q|<=170", t_ff, "Python brute force, reachable_attitudes()", t_brute,
        f"({len(man.segments)} segments; brute force: {n_brute})")


if __name__ == "__main__":
    main()
