"""The seams of the redesign and the fixes of the adversarial review, through Python: results survive
pickling and copying (they travel to worker processes), verification takes the plan alone and refuses
foreign parameters, errors carry category / field / index, the range policy refuses instead of returning
inf or NaN, long calls are bounded and interruptible, and low-margin plans are flagged. Expected values
come from the inputs, first-principles formulas (tests/python/conftest.py) or re-computation."""
from __future__ import annotations

import copy
import math
import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest

import ffplan
from conftest import alpha_eq22

D = np.radians
S, G = D([10, 40, 45]), D([-45, 60, 70])
T = 10.0


@pytest.fixture(scope="module")
def p():
    return ffplan.SystemParams.paper_example()


@pytest.fixture(scope="module")
def offset(p):
    return ffplan.SystemParams(p.m, p.I, p.l, [0.5, 0.5, 0.5])


def roundtrips(obj):
    return [pickle.loads(pickle.dumps(obj)), copy.copy(obj), copy.deepcopy(obj)]


def test_plans_pickle_and_copy_to_identical_plans(p, offset):
    pl = ffplan.plan(p, S, G, T, b4=None, degree=5)
    gp = ffplan.plan(offset, S, G, T)  # falls back to the numeric planner
    ga = ffplan.plan(offset, S, np.array([np.radians(-24.34), G[1], G[2]]), T, b4=None)
    assert gp.method == "numeric" and ga.method == "analytic"
    t = np.linspace(0, T, 57)
    for obj in (pl, gp, ga):
        ref = obj.sample(t)
        for back in roundtrips(obj):
            assert type(back) is type(obj)
            got = back.sample(t)
            for k in ref.keys():
                np.testing.assert_array_equal(got[k], ref[k], err_msg=k)
    assert pickle.loads(pickle.dumps(gp)).fallback == gp.fallback


def test_results_pickle(p):
    pl = ffplan.plan(p, S, G, T, 1.0)
    objs = [
        p,
        pl.sample(np.linspace(0, T, 11)),
        pl.peaks(101),
        ffplan.verify_attitude(pl, n_check=11),
        ffplan.simulate(p, pl, n_out=11, full_model=False),
        ffplan.reachable_attitudes(p, S, G[1], G[2]),
        ffplan.b4_interval(p, S, G),
    ]
    for obj in objs:
        for back in roundtrips(obj):
            assert repr(back) == repr(obj)
    tr = pickle.loads(pickle.dumps(objs[1]))
    np.testing.assert_array_equal(tr.theta, objs[1].theta)
    R = pickle.loads(pickle.dumps(objs[5]))
    assert (R.lo, R.hi, R.at_lo.lower.kind, R.bound_hi) == (objs[5].lo, objs[5].hi, objs[5].at_lo.lower.kind, objs[5].bound_hi)
    sim = pickle.loads(pickle.dumps(objs[4]))
    assert sim.max_model_difference is None and sim.final_joint_error == objs[4].final_joint_error


def test_verify_takes_the_plan_alone_and_refuses_foreign_params(p):
    pl = ffplan.plan(p, S, G, T, 1.0)
    alone = ffplan.verify_attitude(pl)
    both = ffplan.verify_attitude(p, pl)
    assert alone.max_error == both.max_error < 1e-8
    assert alone.goal_error < 1e-8 and abs(alone.theta0_final - G[0]) == pytest.approx(alone.goal_error)
    other = ffplan.SystemParams(p.m * 1.01, p.I, p.l, p.r)
    for call in (lambda: ffplan.verify_attitude(other, pl), lambda: ffplan.simulate(other, pl)):
        with pytest.raises(ffplan.FfplanError) as ei:
            call()
        assert ei.value.code == ffplan.ErrorCode.ParamsMismatch
    with pytest.raises(TypeError, match="params must be a SystemParams"):
        ffplan.verify_attitude("p", pl)


def test_errors_carry_category_field_and_value(p):
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.SystemParams(p.m, p.I, [0.5, 0.5, -2.0], p.r)
    e = ei.value
    assert (e.code, e.category, e.field, e.index) == ("LengthNegative", "Input", "l2", 8)
    assert "got l2 = -2" in str(e)
    # a degenerate transform is the caller's input, not an infeasible goal
    flat = ffplan.SystemParams(p.m, p.I, [0.5, 0.5, 0.0], p.r)
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(flat, S, G, T)
    assert ei.value.code == "DegenerateCoupling" and ei.value.category == "Input" and ei.value.field == "l2"
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, S, np.array([D(-120), G[1], G[2]]), T, 1.0)
    assert ei.value.category == ffplan.ErrorCategory.Infeasible and "h ranges over" in str(ei.value)
    # the table: every code has a category (Ok none), by meaning
    cats = ffplan.ERROR_CATEGORIES
    assert set(cats) == {c.name for c in ffplan.ErrorCode} and cats["Ok"] is None
    assert cats["HOutOfRange"] == "Infeasible" and cats["SolverFailure"] == "Numerical" and cats["AngleNotFinite"] == "Input"


@pytest.mark.parametrize("bad", [1e200, -1e7, math.inf, math.nan])
def test_rates_and_accelerations_follow_the_range_policy(p, bad):
    q = np.array([0.5, 1.0])
    calls = [
        lambda: ffplan.joint_torques(p, q, [bad, 0.0], [0.0, 0.0]),
        lambda: ffplan.joint_torques(p, q, [0.0, 0.0], [0.0, bad * 1e6]),
        lambda: ffplan.spacecraft_rate(p, q, [0.0, bad]),
        lambda: ffplan.angular_momentum(p, [0.0, 0.0, 1.0], [bad, 0.0, 0.0]),
        lambda: ffplan.coriolis(p, q, [bad, bad]),
    ]
    for call in calls:
        with pytest.raises(ffplan.FfplanError) as ei:
            call()
        assert ei.value.code == "RateOutOfRange" and ei.value.index is not None
    # in range: finite answers, checked against the first-principles Lagrangian in test_physics
    assert np.all(np.isfinite(ffplan.joint_torques(p, q, [1e6, -1e6], [1e12, 0.0])))


@pytest.mark.parametrize("bad", [1e300, -2e4, math.nan])
def test_angles_follow_the_range_policy_everywhere(p, bad):
    for call in (lambda: ffplan.pfaffian(p, [0.0, bad, 0.0]), lambda: ffplan.reduced_inertia(p, [bad, 0.0]),
                 lambda: ffplan.d_terms(p, [0.0, bad]), lambda: ffplan.joint_torques(p, [bad, 0.0], [0, 0], [0, 0])):
        with pytest.raises(ffplan.FfplanError) as ei:
            call()
        assert ei.value.code in ("AngleOutOfRange", "AngleNotFinite")
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(p, 1e300, 6.4, 1.0)  # theta0 = 6e299 rad would have escaped
    assert ei.value.code == "AngleOutOfRange"
    A = ffplan.affine_h(p, S, G[1], G[2])
    with pytest.raises(ffplan.FfplanError):
        A(0.5, bad, 1.0)
    with pytest.raises(ffplan.FfplanError):
        A(0.5, -0.7, math.nan)


def test_long_calls_are_bounded(p):
    pl = ffplan.plan(p, S, G, T, 1.0)
    t0 = time.perf_counter()
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.verify_attitude(pl, n_check=10**9)
    assert ei.value.code == "OptionInvalid"
    # the system of the issue: a million times lighter. The step budget is for the whole call.
    tiny = ffplan.SystemParams(p.m * 1e-6, p.I * 1e-6, p.l, p.r)
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.simulate(p, pl, true_params=tiny, max_steps=20000)
    assert ei.value.code == "WorkLimit" and ei.value.category == "Numerical"
    assert time.perf_counter() - t0 < 120  # a hang guard, not a timing assertion: the old code ran 217 s


def test_ctrl_c_interrupts_a_long_simulation(p):
    pl = ffplan.plan(p, S, G, T, 1.0)
    tiny = ffplan.SystemParams(p.m * 1e-6, p.I * 1e-6, p.l, p.r)
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            ffplan.simulate(p, pl, true_params=tiny, max_steps=10**9, n_out=1000)
    finally:
        timer.cancel()


def test_low_margin_is_flagged_and_min_margin_refuses(p):
    R = ffplan.reachable_attitudes(p, S, G[1], G[2], None)
    goal = np.array([R.hi - 1e-7 * (R.hi - R.lo), G[1], G[2]])
    pl = ffplan.plan(p, S, goal, T, b4=None)
    assert pl.margin < 1e-3 and pl.low_margin
    # independently: 1 - max |cos(theta1 - theta2)| over a dense sample
    th = pl.sample(np.linspace(0, T, 4001)).theta
    assert 1 - np.abs(np.cos(th[:, 1] - th[:, 2])).max() >= pl.margin - 1e-9
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, S, goal, T, b4=None, min_margin=1e-3)
    assert ei.value.code == "MarginTooSmall"
    assert not ffplan.plan(p, S, G, T, 1.0).low_margin
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, S, G, T, min_margin=1.5)
    assert ei.value.code == "OptionInvalid"


def test_single_segment_bound_from_eq22(p):
    lo, hi = ffplan.single_segment_bound(p, S, G[1], G[2])
    a = alpha_eq22(p)
    # u_fin - u_in = -int v dw, v = alpha1 + 2 alpha3 h, |h| < 1 (Eq. 25a written out)
    def u(th):
        return a[0] * th[0] + a[2] * th[2] - a[3] * math.sin(th[1] - th[2])
    dw = G[1] - S[1]
    c = (u(S) - a[1] * dw - u([0.0, G[1], G[2]])) / a[0]
    half = 2 * a[3] * abs(dw) / a[0]
    assert (lo, hi) == pytest.approx((c - half, c + half), abs=1e-12)
    assert math.degrees(lo) == pytest.approx(-86.03, abs=0.01) and math.degrees(hi) == pytest.approx(-21.70, abs=0.01)


def test_body_positions_and_relative_angles(p, offset):
    th = np.array([[0.3, 1.1, -0.4], [2.0, -1.0, 0.5]])
    for prm in (p, offset):
        pos = ffplan.body_positions(prm, th)
        m, l, r = prm.m, prm.l, prm.r
        e = lambda a: np.stack([np.cos(a), np.sin(a)], axis=-1)  # noqa: E731
        c1 = pos["c0"] + r[0] * e(th[:, 0]) + l[1] * e(th[:, 1])
        c2 = c1 + r[1] * e(th[:, 1]) + l[2] * e(th[:, 2])
        np.testing.assert_allclose(pos["c1"], c1, atol=1e-14)
        np.testing.assert_allclose(pos["c2"], c2, atol=1e-14)
        np.testing.assert_allclose(m[0] * pos["c0"] + m[1] * c1 + m[2] * c2, 0.0, atol=1e-13)  # system CM at 0
        np.testing.assert_allclose(pos["ee"], c2 + r[2] * e(th[:, 2]), atol=1e-14)
    np.testing.assert_array_equal(ffplan.relative_angles(th), np.stack([th[:, 1] - th[:, 0], th[:, 2] - th[:, 1]], 1))


def test_simulate_from_a_perturbed_start(p):
    pl = ffplan.plan(p, S, G, T, 1.0)
    start = S + np.array([0.01, 0.0, 0.0])
    sim = ffplan.simulate(p, pl, theta_start=start, n_out=11, full_model=True)
    np.testing.assert_allclose(sim.theta[0], start, atol=0)
    # with r0 = 0 the spacecraft only feels -tau_1: an attitude offset is carried through unchanged
    assert sim.final_attitude_error == pytest.approx(0.01, abs=1e-6)
    with pytest.raises(ffplan.FfplanError):
        ffplan.simulate(p, pl, theta_start=[0.0, math.nan, 0.0])


def test_plan_with_limits_and_no_duration_is_the_shortest_quintic(p):
    L = ffplan.Limits(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5))
    pl = ffplan.plan(p, S, G, None, 1.0, limits=L)
    md = ffplan.minimum_duration(ffplan.plan(p, S, G, T, 1.0), L)
    assert pl.T == pytest.approx(md.T, rel=1e-12)
    # the same path: angles at equal fractions of the duration agree; the end is the goal
    a, b = ffplan.plan(p, S, G, T, 1.0).sample(0.37 * T), pl.sample(0.37 * pl.T)
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-13)
    np.testing.assert_allclose(pl.sample(pl.T).theta, G, atol=1e-9)
    # every bound holds on a dense sample, and one is reached (torques by Eq. 1 here; test_limits checks them
    # against the first-principles Lagrangian)
    tr = pl.sample(np.linspace(0, pl.T, 4001))
    use = max(np.abs(tr.tau).max(0).max() / 1.0, np.abs(tr.q_dot).max(0).max() / 0.5)
    assert use <= 1 + 1e-9 and use > 1 - 1e-6
    with pytest.raises(ffplan.PlanningError, match="shorter than the shortest duration"):
        ffplan.plan(p, S, G, 0.5 * pl.T, 1.0, limits=L)
    assert ffplan.plan(p, S, G, 2 * pl.T, 1.0, limits=L).T == 2 * pl.T
    with pytest.raises(ValueError, match="T=None .* needs limits"):
        ffplan.plan(p, S, G, None, 1.0)
    # the re-timed plans verify and simulate through the same functions as plans
    rt = ffplan.retime(pl, L)
    assert ffplan.verify_attitude(rt, rtol=1e-12, atol=1e-14, max_steps=10**6).goal_error < 1e-6
    sim = ffplan.simulate(p, rt, n_out=21, full_model=False, rtol=1e-10, atol=1e-12, max_steps=10**6)
    assert sim.final_attitude_error < 1e-5
