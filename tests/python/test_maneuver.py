"""Maneuvers of several segments through Python (ffplan.plan_maneuver): each maneuver ends at its goal by
CVODE and by an independent integration (scipy's DOP853) of zero angular momentum written from the bodies'
positions, rests at every junction, holds its joint ranges on a dense grid, never has fewer segments than
its lower bound, pickles, and is accepted by verify_attitude and simulate. Under limits every bound holds at
1 kHz with first-principles torques (limits_reference.torques_fp); re-timing leaves the final attitude where
it was. Offset-mount maneuvers (r0 > 0) reach attitudes no single segment reaches. Refusals carry their code."""
from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ffplan
from limits_reference import torques_fp

D = np.radians
START = D([10, 40, 45])  # Section IV; q = (30, 5) deg
Q_POSE = D([30, 5])
R170 = D([[-170, 170], [-170, 170]])


@pytest.fixture(scope="module")
def p():
    return ffplan.SystemParams.paper_example()


def goal(theta0_deg):
    th0 = D(theta0_deg)
    return np.array([th0, th0 + Q_POSE[0], th0 + Q_POSE[0] + Q_POSE[1]])


def angular_momentum(p, th, thd):
    """Sum of m_i (p_i x v_i) + I_i w_i about the system CM, from the body CM positions (first principles)."""
    m, I, l, r = (np.asarray(x) for x in (p.m, p.I, p.l, p.r))
    e = np.array([np.cos(th), np.sin(th)])  # (2, 3)
    de = np.array([-np.sin(th), np.cos(th)]) * thd
    j1, dj1 = r[0] * e[:, 0], r[0] * de[:, 0]
    c1, dc1 = j1 + l[1] * e[:, 1], dj1 + l[1] * de[:, 1]
    j2, dj2 = j1 + (l[1] + r[1]) * e[:, 1], dj1 + (l[1] + r[1]) * de[:, 1]
    c2, dc2 = j2 + l[2] * e[:, 2], dj2 + l[2] * de[:, 2]
    M = m.sum()
    p0, dp0 = -(m[1] * c1 + m[2] * c2) / M, -(m[1] * dc1 + m[2] * dc2) / M
    pos = [p0, p0 + c1, p0 + c2]
    vel = [dp0, dp0 + dc1, dp0 + dc2]
    return sum(m[i] * (pos[i][0] * vel[i][1] - pos[i][1] * vel[i][0]) + I[i] * thd[i] for i in range(3))


def theta0_independent(p, man):
    """theta0(T) from zero momentum along the maneuver's sampled joint motion, segment by segment (DOP853)."""
    th0 = man.theta_in[0]
    times = man.segment_times
    for a, b in zip(times[:-1], times[1:]):
        def rate(t, y):
            s = man.sample(t)
            q, qd = s.q, s.q_dot
            th = np.array([y[0], y[0] + q[0], y[0] + q[0] + q[1]])
            rel = np.array([0.0, qd[0], qd[0] + qd[1]])
            return [-angular_momentum(p, th, rel) / angular_momentum(p, th, np.ones(3))]

        sol = solve_ivp(rate, (a, b), [th0], method="DOP853", rtol=1e-12, atol=1e-13)
        th0 = sol.y[0, -1]
    return th0


def wrapped(x):
    return (x + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("theta0_deg,rng", [(100.0, 170.0), (-120.0, 170.0), (160.0, 150.0), (45.0, 120.0)])
def test_maneuver_reaches_any_attitude_verified(p, theta0_deg, rng):
    q_range = D([[-rng, rng], [-rng, rng]])
    man = ffplan.plan_maneuver(p, START, goal(theta0_deg), q_range=q_range, max_segments=8)
    k = len(man.segments)
    assert len(man) == k and man.waypoints.shape == (k + 1, 3) and man.segment_times.shape == (k + 1,)
    assert man.lower_bound_segments <= k <= 8
    assert man.T == pytest.approx(sum(s.T for s in man.segments), rel=1e-12)
    # The end: the goal's joints, its attitude modulo 2 pi.
    end = man.sample(man.T)
    np.testing.assert_allclose(end.q, Q_POSE, atol=1e-9)
    assert abs(wrapped(end.theta[0] - D(theta0_deg))) < 1e-9
    np.testing.assert_allclose(man.waypoints[0], START, atol=1e-12)
    np.testing.assert_allclose(man.waypoints[-1], man.theta_fin, atol=0)
    # Rest at every junction; each segment starts at its waypoint.
    junction = man.sample(man.segment_times)
    assert np.abs(junction.theta_dot).max() < 1e-12
    for i, seg in enumerate(man.segments):
        np.testing.assert_allclose(seg.theta_in, man.waypoints[i], atol=1e-12)
    # Joint ranges on a dense grid.
    traj = man.sample(np.linspace(0, man.T, 40001))
    assert traj.q.min() >= -D(rng) - 1e-9 and traj.q.max() <= D(rng) + 1e-9
    # CVODE (tight tolerances: minutes of motion, radians of turn) and an independent integration.
    chk = ffplan.verify_attitude(man, rtol=1e-12, atol=1e-14, max_steps=2_000_000)
    assert chk.goal_error < 1e-8
    assert abs(theta0_independent(p, man) - man.theta_fin[0]) < 1e-7


def test_maneuver_full_turn_coarse_grid_all_planned(p):
    counts = {}
    for deg in range(-180, 180, 10):
        man = ffplan.plan_maneuver(p, START, goal(deg), q_range=R170, max_segments=8)
        assert len(man.segments) >= man.lower_bound_segments
        assert abs(wrapped(man.theta_fin[0] - D(deg))) < 1e-9
        counts[len(man.segments)] = counts.get(len(man.segments), 0) + 1
    assert sum(counts.values()) == 36
    assert min(counts) >= 2  # the arm returns to its pose: one segment never suffices here


def test_maneuver_pickles_and_simulates(p):
    man = ffplan.plan_maneuver(p, START, goal(60.0), q_range=R170, max_segments=6, T=60.0)
    assert man.T == pytest.approx(60.0)
    for other in (pickle.loads(pickle.dumps(man)), copy.copy(man), copy.deepcopy(man)):
        np.testing.assert_array_equal(other.waypoints, man.waypoints)
        assert other.lower_bound_segments == man.lower_bound_segments and other.turns == man.turns
    sim = ffplan.simulate(p, man, full_model=False)
    assert sim.final_attitude_error < 1e-5 and sim.final_joint_error < 1e-5
    other = ffplan.SystemParams(p.m, p.I, p.l, [0, 0.5, 0.4])
    with pytest.raises(ffplan.FfplanError) as e:
        ffplan.verify_attitude(other, man)
    assert e.value.code == ffplan.ErrorCode.ParamsMismatch


def test_maneuver_wrap_false_is_exact(p):
    g = goal(-200.0)
    man = ffplan.plan_maneuver(p, START, g, q_range=R170, max_segments=8, wrap=False)
    assert man.turns == 0
    assert abs(man.sample(man.T).theta[0] - g[0]) < 1e-9
    wrapped_man = ffplan.plan_maneuver(p, START, g, q_range=R170, max_segments=8)
    assert wrapped_man.turns == 1 and len(wrapped_man) < len(man)  # +160 deg needs fewer segments
    assert abs(wrapped_man.theta_fin[0] - (g[0] + 2 * np.pi)) < 1e-9


def test_maneuver_refusals(p):
    with pytest.raises(ffplan.PlanningError) as e:
        ffplan.plan_maneuver(p, START, goal(170.0), q_range=D([[-120, 120], [-120, 120]]), max_segments=1)
    assert e.value.code == ffplan.ErrorCode.SegmentBudget and "lower bound" in str(e.value)
    assert e.value.category == ffplan.ErrorCategory.Infeasible
    with pytest.raises(ffplan.PlanningError) as e:
        ffplan.plan_maneuver(p, START, goal(10.0), q_range=D([[-20, 20], [-170, 170]]))
    assert e.value.code == ffplan.ErrorCode.GoalOutsideJointRange and "q1" in str(e.value)
    off = ffplan.SystemParams(p.m, p.I, p.l, [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="offset mount"):
        ffplan.plan_maneuver(off, START, goal(10.0), max_segments=5)
    mirror = np.array([0.0, D(30), D(25)])  # q2 = -5 deg: the other branch
    with pytest.raises(ffplan.PlanningError) as e:
        ffplan.plan_maneuver(p, START, mirror)
    assert e.value.code == ffplan.ErrorCode.DifferentBranches
    for bad in (dict(max_segments=0), dict(max_segments=9), dict(max_segments=2.5), dict(T=-1.0),
                dict(q_range=[1.0, 2.0])):
        with pytest.raises(ValueError):
            ffplan.plan_maneuver(p, START, goal(10.0), **bad)
    with pytest.raises(TypeError):
        ffplan.verify_attitude("not a plan")


LIMITS = ffplan.Limits(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5), q_range=D([[-170, 170], [-170, 170]]))


def usage_1khz(p, man, limits):
    """Largest |tau_j| / tau_max_j and |q_dot_j| / q_dot_max_j on a 1 kHz grid, torques from first principles."""
    s = man.sample(np.linspace(0.0, man.T, int(man.T * 1000) + 1))
    tau = torques_fp(p, s.q, s.q_dot, s.q_ddot)
    return (np.abs(tau) / np.array(limits.tau_max)).max(), (np.abs(s.q_dot) / np.array(limits.q_dot_max)).max()


def check_rest_and_end(man, theta_fin):
    junction = man.sample(man.segment_times)
    assert np.abs(junction.theta_dot).max() < 1e-9
    np.testing.assert_allclose(man.sample(man.T).theta, theta_fin, atol=1e-9)


def test_maneuver_under_limits_minimum_durations(p):
    man = ffplan.plan_maneuver(p, START, goal(100.0), max_segments=8, limits=LIMITS)  # q_range from the limits
    assert man.limits == LIMITS and len(man.active) == len(man)
    check_rest_and_end(man, man.theta_fin)
    traj = man.sample(np.linspace(0, man.T, 40001))
    assert traj.q.min() >= -D(170) - 1e-9 and traj.q.max() <= D(170) + 1e-9
    ut, ur = usage_1khz(p, man, LIMITS)
    assert ut <= 1 + 1e-4 and ur <= 1 + 1e-9
    # Each segment reaches a bound (a shorter duration would break it); the reported one.
    for i, a in enumerate(man.active):
        t0, t1 = man.segment_times[i], man.segment_times[i + 1]
        s = man.sample(np.linspace(t0, t1, 4001))
        tau = torques_fp(p, s.q, s.q_dot, s.q_ddot)
        used = {"torque": np.abs(tau[:, a.joint]).max() / LIMITS.tau_max[a.joint],
                "rate": np.abs(s.q_dot[:, a.joint]).max() / LIMITS.q_dot_max[a.joint]}[a.kind]
        assert used == pytest.approx(1.0, abs=1e-4) and a.usage == 1.0 and t0 <= a.t_start <= t1
    assert ffplan.verify_attitude(man, rtol=1e-12, atol=1e-14, max_steps=2_000_000).goal_error < 1e-8
    assert abs(theta0_independent(p, man) - man.theta_fin[0]) < 1e-7
    # A total T scales the minimum durations; below their sum it is refused.
    slower = ffplan.plan_maneuver(p, START, goal(100.0), max_segments=8, limits=LIMITS, T=1.5 * man.T)
    assert slower.T == pytest.approx(1.5 * man.T, rel=1e-12)
    assert all(a.usage < 1 for a in slower.active)
    with pytest.raises(ffplan.PlanningError) as e:
        ffplan.plan_maneuver(p, START, goal(100.0), max_segments=8, limits=LIMITS, T=0.5 * man.T)
    assert e.value.code == ffplan.ErrorCode.DurationInvalid
    with pytest.raises(TypeError):
        ffplan.plan_maneuver(p, START, goal(100.0), limits=(1.0, 0.5))


@pytest.mark.parametrize("method", ["quintic", "time_optimal", "smooth"])
def test_retime_maneuver_keeps_the_attitude(p, method):
    man = ffplan.plan_maneuver(p, START, goal(100.0), max_segments=8, limits=LIMITS)
    r = ffplan.retime(man, LIMITS, method=method)
    assert isinstance(r, ffplan.RetimedManeuver) and len(r) == len(man) and r.method == method
    np.testing.assert_array_equal(r.waypoints, man.waypoints)
    assert abs(r.sample(r.T).theta[0] - man.theta_fin[0]) < 1e-10  # re-timing does not move the end
    check_rest_and_end(r, man.theta_fin)
    assert r.T == pytest.approx(r.segment_durations.sum(), rel=1e-12)
    ut, ur = usage_1khz(p, r, LIMITS)
    assert ut <= 1 + 1e-3 and ur <= 1 + 1e-6
    assert max(ut, ur) > 0.999  # the law uses its bounds
    if method == "quintic":
        assert r.T == pytest.approx(man.T, rel=1e-12)
    else:
        assert r.T < man.T  # faster than the minimum-duration quintic
    assert [a.kind for a in r.active] and all(a.usage == 1.0 for a in r.active)
    chk = ffplan.verify_attitude(r, rtol=1e-12, atol=1e-14, max_steps=4_000_000)
    assert chk.goal_error < 1e-8
    assert abs(theta0_independent(p, r) - man.theta_fin[0]) < 1e-7
    back = pickle.loads(pickle.dumps(r))
    assert back.T == r.T and back.method == method
    # open-loop bang-bang torques over ~50 s: the forward simulation needs a tight tolerance (at rtol 1e-10 it
    # drifts by 1.5e-5 rad, at 1e-12 by 1e-7 rad)
    sim = ffplan.simulate(p, r, full_model=False, rtol=1e-12, atol=1e-14)
    assert sim.final_attitude_error < 1e-6
    with pytest.raises(ValueError):
        ffplan.retime(man, LIMITS, method="fastest")


POSE = D([30, 90])


def offset_goal(theta0_deg):
    th0 = D(theta0_deg)
    return np.array([th0, th0 + POSE[0], th0 + POSE[0] + POSE[1]])


def test_offset_mount_maneuver_beyond_one_segment(p):
    off = ffplan.SystemParams(p.m, p.I, p.l, [0.5, p.r[1], p.r[2]])  # Table 1, arm 0.5 m from the spacecraft CM
    start = offset_goal(10.0)
    planned = 0
    for deg in (0.0, 15.0):
        g = offset_goal(deg)
        try:
            man = ffplan.plan_maneuver(off, start, g, q_range=R170, max_segments=4)
        except ffplan.PlanningError as e:
            assert e.code in (ffplan.ErrorCode.SegmentBudget, ffplan.ErrorCode.JointRangeViolated)
            continue
        planned += 1
        assert man.mount == "offset" and all(isinstance(s, ffplan.GeneralPlan) for s in man.segments)
        assert man.lower_bound_segments <= len(man) <= 4
        # No single segment of the general-mount planner ends there (the arm back in its pose).
        one = ffplan.reachable_attitudes(off, start, g[1], g[2], b4_bounds=None)
        if one is not None:
            for iv in list(one.intervals) + list(one.v_intervals):
                assert not iv.lo < g[0] < iv.hi
        check_rest_and_end(man, g)
        traj = man.sample(np.linspace(0, man.T, 4001))
        assert traj.q.min() >= -D(170) - 1e-9 and traj.q.max() <= D(170) + 1e-9
        assert ffplan.verify_attitude(man, rtol=1e-12, atol=1e-14, max_steps=2_000_000).goal_error < 1e-8
        assert abs(theta0_independent(off, man) - g[0]) < 1e-7
        back = pickle.loads(pickle.dumps(man))
        np.testing.assert_array_equal(back.waypoints, man.waypoints)
        # Under limits, re-timed: the end does not move, the bounds hold.
        lim = ffplan.Limits(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5))
        r = ffplan.retime(man, lim, method="time_optimal")
        assert abs(r.sample(r.T).theta[0] - g[0]) < 1e-10
        ut, ur = usage_1khz(off, r, lim)
        assert ut <= 1 + 1e-3 and ur <= 1 + 1e-6
    assert planned >= 1
