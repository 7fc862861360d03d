"""Segments needed for every final attitude on a 1 deg grid over the full turn: the paper's start
(10, 40, 45) deg, the arm back in its start pose (q1, q2) = (30, 5) deg, |q1|, |q2| <= R for R = 170, 150,
120 deg, at most 8 segments. Prints the distribution of segment counts and the planning time per maneuver.

    python examples/maneuver_sweep.py [max_segments]
"""
import sys
import time

import numpy as np

import ffplan

D = np.radians


def sweep(p, rng, max_segments):
    counts, refused, times = {}, {}, []
    for deg in range(-180, 180):
        th0 = D(deg)
        goal = np.array([th0, th0 + D(30), th0 + D(35)])
        t0 = time.perf_counter()
        try:
            man = ffplan.plan_maneuver(p, D([10, 40, 45]), goal, q_range=D([[-rng, rng], [-rng, rng]]),
                                       max_segments=max_segments)
            counts[len(man)] = counts.get(len(man), 0) + 1
        except ffplan.PlanningError as e:
            refused[str(e.code)] = refused.get(str(e.code), 0) + 1
        times.append(time.perf_counter() - t0)
    return counts, refused, np.array(times)


def main():
    max_segments = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    p = ffplan.SystemParams.paper_example()
    for rng in (170, 150, 120):
        counts, refused, t = sweep(p, rng, max_segments)
        dist = ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))
        ref = ", ".join(f"{k}: {v}" for k, v in sorted(refused.items())) or "none"
        print(f"|q| <= {rng} deg: segments {{{dist}}}; refused {{{ref}}}; "
              f"time per maneuver median {np.median(t) * 1e3:.2f} ms, max {t.max() * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
