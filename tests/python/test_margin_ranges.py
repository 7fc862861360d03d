"""Joint ranges in the shape choice by maximum margin: ffplan.plan(..., b4=None, limits=L). Expected numbers come
from brute force: grids of b4, each plan (made with its b4 given) sampled every 1 ms, with q1, q2 and the margin
1 - max |cos q2| (h = cos(theta1 - theta2), Eq. 31) taken from those samples."""
import math

import numpy as np
import pytest

import ffplan
from conftest import DEG, THETA_FIN, THETA_IN

LIMITS = dict(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5))
WIDE = dict(tau_max=(1e6, 1e6), q_dot_max=(1e6, 1e6))  # joint ranges only, for plans of T = 1 s
# q1 overshoots its end values (40 and 105 deg) inside the path; the free choice reaches about 124.8 deg.
IN_Q1 = np.array([0.0, 40.0, 175.0]) * DEG
FIN_Q1 = np.array([-30.0, 75.0, 120.0]) * DEG


def sampled(pl):
    """(q_min, q_max, margin) of a plan sampled every 1 ms."""
    t = np.linspace(0.0, pl.T, int(round(pl.T / 1e-3)) + 1)
    q = pl.sample(t).q
    return q.min(0), q.max(0), 1.0 - np.abs(np.cos(q[:, 1])).max()


def in_range(q_min, q_max, lo, hi):
    return bool(np.all(q_min >= lo) and np.all(q_max <= hi))


def grid_best(params, theta_in, theta_fin, lo, hi, b_lo, b_hi, n):
    """Largest sampled margin among grid b4 whose sampled q stay in [lo, hi], and the grid's resolution there."""
    margins, ok = np.full(n + 1, np.nan), np.zeros(n + 1, bool)
    for i, b in enumerate(np.linspace(b_lo, b_hi, n + 1)):
        try:
            pl = ffplan.plan(params, theta_in, theta_fin, 1.0, b)
        except ffplan.PlanningError:
            continue
        q_min, q_max, m = sampled(pl)
        margins[i], ok[i] = m, in_range(q_min, q_max, lo, hi)
    if not ok.any():
        return None, 0.0
    i = int(np.nanargmax(np.where(ok, margins, -np.inf)))
    nb = [margins[k] for k in (i - 1, i + 1) if 0 <= k <= n and not np.isnan(margins[k])]
    return margins[i], max(abs(v - margins[i]) for v in nb)


@pytest.mark.parametrize("q1_hi_deg", [115.0, 110.0])
def test_choice_keeps_q1_range_with_the_brute_force_margin(params, q1_hi_deg):
    L = ffplan.Limits(**WIDE, q_range=((-math.inf, q1_hi_deg * DEG), None))
    lo, hi = np.array([-np.inf, -np.inf]), np.array([q1_hi_deg * DEG, np.inf])
    free = ffplan.plan(params, IN_Q1, FIN_Q1, 1.0, None)
    assert not in_range(*sampled(free)[:2], lo, hi)  # the unconstrained choice leaves the range
    pl = ffplan.plan(params, IN_Q1, FIN_Q1, 1.0, None, limits=L)
    q_min, q_max, m = sampled(pl)
    assert in_range(q_min, q_max, lo, hi)
    best, res = grid_best(params, IN_Q1, FIN_Q1, lo, hi, -62.0, 18.0, 2000)  # b4 step 0.04
    assert best is not None
    assert abs(m - best) <= res + 1e-6
    assert pl.margin <= free.margin + 1e-12


def test_shortest_duration_of_the_ranged_choice(params):
    L = ffplan.Limits(**LIMITS, q_range=((-math.inf, 110 * DEG), None))
    pl = ffplan.plan(params, IN_Q1, FIN_Q1, None, None, limits=L)
    q_min, q_max, _ = sampled(pl)
    assert q_max[0] <= 110 * DEG
    md = ffplan.minimum_duration(pl, L)
    assert md.T == pytest.approx(pl.T, rel=1e-9)


def test_no_quartic_keeps_q1_range_refused_on_joint_1(params):
    # The paper's example: q1 >= 170.6 deg somewhere on the path for every feasible b4 (brute force).
    lo, hi = np.array([-150 * DEG, -np.inf]), np.array([150 * DEG, np.inf])
    best, _ = grid_best(params, THETA_IN, THETA_FIN, lo, hi, -109.0, 110.4, 200)
    assert best is None
    L = ffplan.Limits(**LIMITS, q_range=((-150 * DEG, 150 * DEG), None))
    with pytest.raises(ffplan.PlanningError) as e:
        ffplan.plan(params, THETA_IN, THETA_FIN, 10.0, None, limits=L)
    assert e.value.code == ffplan.ErrorCode.JointRangeViolated
    msg = str(e.value)
    assert "joint 1" in msg and "above its upper bound" in msg
    value = float(msg.split("; q1 = ")[1].split(" rad")[0])
    t = float(msg.split("at t = ")[1].split(" s")[0])
    assert value > 150 * DEG
    assert 0.0 < t < 10.0


def test_q2_range_excluding_the_fixed_midpoint_refused_on_joint_2(params):
    # q2 at s = 1/2 does not depend on b4 (its term of h vanishes there): 155.34 deg on the paper's path.
    mid = ffplan.plan(params, THETA_IN, THETA_FIN, 10.0, 1.0)
    L = ffplan.Limits(**LIMITS, q_range=(None, (-math.pi, 150 * DEG)))
    with pytest.raises(ffplan.PlanningError) as e:
        ffplan.plan(params, THETA_IN, THETA_FIN, 10.0, None, limits=L)
    assert e.value.code == ffplan.ErrorCode.JointRangeViolated
    assert "joint 2" in str(e.value)
    assert sampled(mid)[1][1] > 150 * DEG
