"""Benchmark of the time-optimal re-timing: ffplan.retime (TOPP-RA in the C++ core, 1001 knots) against
toppra on the same path (a cubic spline through ffplan's q(s), 4 samples per interval), the same limits
(|tau| <= 1 N m, |q_dot| <= 0.5 rad/s) and the same knots, in the same run. Also prints the durations and
how far each law exceeds the bounds at 1 kHz (first-principles torques). Not a test: nothing asserts a time.
Run with `make bench` (or .venv/bin/python bench/bench_limits.py)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import ffplan

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
from bench_python import A, G, P, fmt, median_time, row  # noqa: E402
from limits_reference import ToppraOnPath, torques_fp  # noqa: E402

LIM = ffplan.Limits(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5))


def excess_1khz(T, sample):
    """max over 1 kHz samples of |tau| / tau_max and |q_dot| / q_dot_max, minus 1 (negative: within)."""
    t = np.append(np.arange(0.0, T, 1e-3), T)
    q, qd, qdd = sample(t)
    tau = torques_fp(P, q, qd, qdd)
    return max(np.abs(tau).max(), np.abs(qd).max() / 0.5) - 1.0


def main():
    plan = ffplan.plan(P, A, G, 10.0, 1.0)
    r = ffplan.retime(plan, LIM)
    print(f"time-optimal re-timing, paper's path, |tau| <= 1 N m, |q_dot| <= 0.5 rad/s, {len(r.knots)} knots\n")
    t_ff = median_time(lambda: ffplan.retime(plan, LIM), reps=7)

    def ff_sample(t):
        tr = r.sample(t)
        return tr.q, tr.q_dot, tr.q_ddot

    try:
        tp = ToppraOnPath(r, LIM, lambda q, qd, qdd: ffplan.joint_torques(P, q, qd, qdd))
    except ImportError:
        row("ffplan.retime (TOPP-RA in C++)", t_ff, "toppra: not installed", float("nan"))
        print(f"ffplan: T = {r.T:.4f} s, 1 kHz excess {excess_1khz(r.T, ff_sample):+.1e}")
        return
    s, interp, colloc, path, toppra_run = tp.knots, tp.interpolation, tp.collocation, tp.path, tp.profile
    t_tp = median_time(lambda: toppra_run(s, interp), reps=5)
    row("ffplan.retime (TOPP-RA in C++), 1001 knots", t_ff, "toppra, same path, knots, scheme", t_tp)

    def law_sample(g, sd):
        """The piecewise-constant s_ddot law of a toppra profile, sampled at times t."""
        dt = 2 * np.diff(g) / (sd[:-1] + sd[1:])
        tk = np.concatenate([[0.0], np.cumsum(dt)])

        def sample(t):
            i = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, len(dt) - 1)
            tau = t - tk[i]
            u = (sd[i + 1] ** 2 - sd[i] ** 2) / (2 * np.diff(g)[i])
            x = g[i] + sd[i] * tau + 0.5 * u * tau**2
            v = sd[i] + u * tau
            qs, qss = path(x, 1), path(x, 2)
            return path(x), qs * v[:, None], qs * u[:, None] + qss * (v**2)[:, None]

        return tk[-1], sample

    print()
    print(f"  ffplan                                   T = {r.T:.4f} s (raw {r.T / r.stretch:.4f} s, stretch - 1 = "
          f"{r.stretch - 1:.1e}), 1 kHz excess {excess_1khz(r.T, ff_sample):+.1e}")
    for name, grid, scheme in (("same knots, interpolation", s, interp), ("same knots, collocation", s, colloc),
                               ("own grid, interpolation", None, interp), ("own grid, collocation", None, colloc)):
        g, sd = toppra_run(grid, scheme)
        T, sample = law_sample(g, sd)
        print(f"  toppra {name:33s} T = {T:.4f} s ({len(g)} grid points), 1 kHz excess {excess_1khz(T, sample):+.1e}")


if __name__ == "__main__":
    main()
