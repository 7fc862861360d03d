"""The arm mounted anywhere on the spacecraft (r0 > 0) through the same Python names.

Independent references: the Pfaffian of Eq. 6 from Appendix A written out in numpy (test_physics), central
differences of the transform, the closed forms of the derived transform (docs/general_mount.md, Sections 1-2)
re-implemented here, a first-principles angular momentum of the three bodies, brute-force grids over b4 and s,
and CVODE (verify_attitude, simulate).
"""
import json
from importlib import resources

import numpy as np
import pytest

import ffplan
from conftest import DEG, T, THETA_FIN, THETA_IN, run_cli
from test_physics import D_absolute, momentum_first_principles

R0 = 0.5
GOAL_OK = np.array([-24.34, 60.0, 70.0]) * DEG  # inside the fold-checked reachable set (docs/general_mount.md 8.4)


def offset_params(r0=R0):
    p = ffplan.SystemParams.paper_example()
    return ffplan.SystemParams(p.m, p.I, p.l, [r0, p.r[1], p.r[2]])


@pytest.fixture(scope="module")
def offset():
    return offset_params()


@pytest.fixture(scope="module")
def general_plan(offset):
    return ffplan.plan(offset, THETA_IN, GOAL_OK, T)


@pytest.fixture(scope="module")
def fallback_plan(offset):
    return ffplan.plan(offset, THETA_IN, THETA_FIN, T)  # the paper's goal, -45 deg


# ---- the derived transform written out (docs/general_mount.md, Sections 1-2) ----------------------


def virtual_manipulator(p):
    """(g, e, rho_min, rho_max) from the closed forms; independent of the C++ code."""
    m0, m1, m2 = p.m
    I0, I1, I2 = p.I
    l1, l2 = p.l[1], p.l[2]
    r0, r1 = p.r[0], p.r[1]
    M = m0 + m1 + m2
    A = l1 * (m1 + m2) + r1 * m2
    C = m1 * r1 + m0 * (l1 + r1)
    g = np.array([m0 * r0 * np.sqrt(A / (M * C)), np.sqrt(A * C / M), m2 * l2 * np.sqrt(C / (M * A))])
    e = np.array([I0 + m0 * m1 * r1 * r0**2 / C, I1 - m1 * l1 * r1, I2 + m1 * m2 * l1 * l2**2 / A])
    rho_max = g.sum()
    return g, e, max(0.0, 2 * g.max() - rho_max), rho_max


def uvw_numpy(p, theta):
    g, e, _, _ = virtual_manipulator(p)
    th = np.atleast_2d(theta)
    Z = (g * np.exp(1j * th)).sum(axis=1)
    return th @ e, np.abs(Z) ** 2, np.angle(Z)


def random_configurations(n, seed):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, size=(n, 3))


# ---- transform ------------------------------------------------------------------------------------


def test_forward_matches_the_closed_forms(offset):
    th = random_configurations(50, 1)
    u, v, w = ffplan.transform_forward(offset, th)
    u0, v0, w0 = uvw_numpy(offset, th)
    np.testing.assert_allclose(u, u0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, v0, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(w, w0, rtol=0, atol=1e-12)
    _, _, rho_min, rho_max = virtual_manipulator(offset)
    assert np.all((v > rho_min**2) & (v < rho_max**2))
    # a single configuration gives floats; w_ref picks the branch of arg Z (per row)
    uu, vv, ww = ffplan.transform_forward(offset, th[0], w_ref=w0[0] + 6 * np.pi + 1.0)
    assert isinstance(uu, float) and ww == pytest.approx(w0[0] + 6 * np.pi, abs=1e-12)
    _, _, wr = ffplan.transform_forward(offset, th[:3], w_ref=[0.0, -2 * np.pi, 4 * np.pi])
    np.testing.assert_allclose(wr, w0[:3] + [0.0, -2 * np.pi, 4 * np.pi], atol=1e-12)


def test_eq8_by_central_differences(offset):
    # du + v dw = P dtheta0 + Q dtheta1 + R dtheta2 (Eq. 8), gradients by central differences of transform_forward
    th = random_configurations(40, 2)
    h = 1e-5
    rows, refs = [], []
    for x in th:
        _, _, w_c = ffplan.transform_forward(offset, x)
        for k in range(3):
            for sgn in (1, -1):
                y = x.copy()
                y[k] += sgn * h
                rows.append(y)
                refs.append(w_c)  # keeps w on the branch of the centre across w = +-pi
    u, v, w = ffplan.transform_forward(offset, np.array(rows), w_ref=np.array(refs))
    u, w = u.reshape(-1, 3, 2), w.reshape(-1, 3, 2)
    du = (u[..., 0] - u[..., 1]) / (2 * h)
    dw = (w[..., 0] - w[..., 1]) / (2 * h)
    _, v_c, _ = ffplan.transform_forward(offset, th)
    lhs = du + v_c[:, None] * dw
    np.testing.assert_allclose(lhs, D_absolute(offset, th), rtol=0, atol=1e-8)  # Appendix A in numpy
    np.testing.assert_allclose(lhs, ffplan.pfaffian(offset, th), rtol=0, atol=1e-8)
    assert np.abs(D_absolute(offset, th)).max() > 1.0  # not a comparison of zeros


def test_forward_then_inverse_with_a_guess(offset):
    th = random_configurations(20, 3)
    u, v, w = ffplan.transform_forward(offset, th)
    for i in range(len(th)):
        back = ffplan.transform_inverse(offset, u[i], v[i], w[i], theta_guess=th[i] + 0.05)
        np.testing.assert_allclose(back, th[i], atol=1e-10)


def test_inverse_tracks_a_path_by_continuation(offset):
    s = np.linspace(0, 1, 60)[:, None]
    path = THETA_IN + (GOAL_OK - THETA_IN) * s
    u, v, w = uvw_numpy(offset, path)
    w = np.unwrap(w)
    back = ffplan.transform_inverse(offset, u, v, w, theta_guess=path[0])
    assert back.shape == (60, 3)
    np.testing.assert_allclose(back, path, atol=1e-10)
    # a (u, v, w) path that leaves the annulus fails at that sample, with the core's message
    _, _, _, rho_max = virtual_manipulator(offset)
    v_bad = v.copy()
    v_bad[40:] = 1.1 * rho_max**2
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(offset, u, v_bad, w, theta_guess=path[0])
    assert ei.value.code == "InverseOutOfDomain" and "at sample 40 of 60" in str(ei.value)


# ---- the analytic general plan -------------------------------------------------------------------


def test_general_plan_meets_its_boundary_values(offset, general_plan):
    pl = general_plan
    assert isinstance(pl, ffplan.GeneralPlan) and pl.method == "analytic" and pl.fallback is None
    assert pl.fallback_code is None and pl.T == T and pl.params == offset
    tr = pl.sample(np.array([0.0, T]))
    np.testing.assert_allclose(tr.theta[0], THETA_IN, atol=1e-12)
    np.testing.assert_allclose(tr.theta[1], GOAL_OK, atol=1e-12)
    np.testing.assert_allclose(tr.theta_dot, 0.0, atol=1e-12)  # rest to rest
    np.testing.assert_allclose(tr.q_dot, 0.0, atol=1e-12)
    g, e, rho_min, rho_max = virtual_manipulator(offset)
    np.testing.assert_allclose(pl.g, g, rtol=1e-14)
    np.testing.assert_allclose(pl.e, e, rtol=1e-14)
    assert pl.v_annulus == pytest.approx((rho_min**2, rho_max**2), rel=1e-13)
    u0, v0, w0 = uvw_numpy(offset, np.array([THETA_IN, GOAL_OK]))
    assert pl.uvw_in == pytest.approx((u0[0], v0[0], w0[0]), abs=1e-12)
    assert pl.uvw_fin[:2] == pytest.approx((u0[1], v0[1]), abs=1e-12)
    assert abs(pl.w_fin - pl.w_in) <= np.pi and np.cos(pl.w_fin - w0[1]) == pytest.approx(1.0, abs=1e-14)
    # the plan's v range is the exact range of v on the path: compare with a dense sample
    trd = pl.sample(np.linspace(0, T, 4001))
    assert trd.v.min() >= pl.v_min - 1e-12 and trd.v.min() == pytest.approx(pl.v_min, abs=1e-6)
    assert trd.v.max() <= pl.v_max + 1e-12 and trd.v.max() == pytest.approx(pl.v_max, abs=1e-6)
    vm, vh = (rho_max**2 + rho_min**2) / 2, (rho_max**2 - rho_min**2) / 2
    assert pl.margin == pytest.approx(1 - max(abs(pl.v_min - vm), abs(pl.v_max - vm)) / vh, abs=1e-13)
    assert 0 < pl.margin < 1 and 0 < pl.min_fold_distance < 1 and pl.end_mismatch < 1e-8
    assert pl.knots.shape == (256, 3) and pl.sheet in (1, -1)
    assert pl.b4 == 1.0 and pl.degree == 4 and pl.coefficients is None and pl.residual is None
    assert "GeneralPlan(method='analytic'" in repr(pl)


def test_general_plan_trajectory_is_the_transform_of_its_angles(offset, general_plan):
    tr = general_plan.sample(np.linspace(0, T, 301))
    u, v, w = uvw_numpy(offset, tr.theta)
    np.testing.assert_allclose(tr.u, u, atol=1e-10)
    np.testing.assert_allclose(tr.v, v, atol=1e-10)
    np.testing.assert_allclose(np.cos(tr.w - w), 1.0, atol=1e-12)
    np.testing.assert_allclose(tr.q, np.diff(tr.theta, axis=1), atol=1e-14)


def test_general_plan_rates_match_central_differences(general_plan):
    t = np.linspace(0.3, T - 0.3, 41)
    h = 1e-4
    a, b, c = general_plan.sample(t), general_plan.sample(t + h), general_plan.sample(t - h)
    np.testing.assert_allclose(a.theta_dot, (b.theta - c.theta) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(a.theta_ddot, (b.theta_dot - c.theta_dot) / (2 * h), atol=1e-7)
    assert np.abs(a.theta_dot).max() > 1e-2


def test_general_plan_keeps_zero_momentum(offset, general_plan):
    tr = general_plan.sample(np.linspace(0, T, 401))
    L = momentum_first_principles(offset, tr.theta, tr.theta_dot)
    scale = np.abs(tr.theta_dot).max() * offset.I.sum()
    assert scale > 1e-2 and np.abs(L).max() < 1e-10


def test_general_plan_agrees_with_cvode(offset, general_plan):
    chk = ffplan.verify_attitude(offset, general_plan)
    assert chk.max_error < 1e-8 and chk.final_error < 1e-8
    assert chk.theta0_final == pytest.approx(GOAL_OK[0], abs=1e-8)
    pk = general_plan.peaks(401)
    assert pk.tau.shape == (2,) and np.all(pk.tau > 0) and pk.theta0_dot > 0


def test_simulate_tracks_a_general_plan(offset, general_plan):
    sim = ffplan.simulate(offset, general_plan, n_out=101)
    assert sim.max_tracking_error < 1e-7 and sim.final_attitude_error < 1e-7
    assert sim.max_tracking_error_full < 1e-7 and sim.max_model_difference < 1e-7 and sim.max_cm_drift < 1e-9
    np.testing.assert_allclose(sim.theta[-1], GOAL_OK, atol=1e-7)
    with pytest.raises(ValueError, match="params must be the SystemParams the plan was made for"):
        ffplan.simulate(ffplan.SystemParams.paper_example(), general_plan)


def test_degree_5_with_a_zero_extra_coefficient_is_the_quartic(offset, general_plan):
    pl5 = ffplan.plan(offset, THETA_IN, GOAL_OK, T, degree=5, shape=[1.0, 0.0])
    assert pl5.degree == 5 and list(pl5.shape) == [1.0, 0.0]
    np.testing.assert_allclose(pl5.knots, general_plan.knots, atol=1e-13)


# ---- method="auto": the numeric fallback -----------------------------------------------------------


def test_auto_falls_back_to_numeric_for_the_papers_goal(offset, fallback_plan):
    pl = fallback_plan
    assert pl.method == "numeric" and pl.fallback_code == ffplan.ErrorCode.HOutOfRange
    assert pl.fallback.startswith("HOutOfRange: ") and "v ranges over" in pl.fallback
    assert pl.b4 is None and pl.margin is None and pl.coefficients.shape == (2, 3)
    assert abs(pl.residual) < 1e-10 and pl.iterations > 0
    tr = pl.sample(np.array([0.0, T]))
    np.testing.assert_allclose(tr.theta[0], THETA_IN, atol=1e-12)
    np.testing.assert_allclose(tr.theta[1], THETA_FIN, atol=1e-10)
    chk = ffplan.verify_attitude(offset, pl)
    assert chk.max_error < 1e-8 and chk.theta0_final == pytest.approx(THETA_FIN[0], abs=1e-8)
    trd = pl.sample(np.linspace(0, T, 401))
    L = momentum_first_principles(offset, trd.theta, trd.theta_dot)
    assert np.abs(L).max() < 1e-10 and np.abs(trd.theta_dot).max() > 0.1
    # the analytic planner alone refuses, with the core's message
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(offset, THETA_IN, THETA_FIN, T, method="analytic")
    assert ei.value.code == "HOutOfRange" and str(ei.value) == pl.fallback[len("HOutOfRange: "):]
    # and method="numeric" forces the numeric planner where the analytic one works
    pn = ffplan.plan(offset, THETA_IN, GOAL_OK, T, method="numeric")
    assert pn.method == "numeric" and pn.fallback is None
    np.testing.assert_allclose(pn.sample(T).theta, GOAL_OK, atol=1e-10)


def test_both_planners_refusing_raises_planning_error(offset):
    p = offset_params(0.3)
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, THETA_IN, np.array([-100.0, 60.0, 70.0]) * DEG, T)
    msg = str(ei.value)
    assert ei.value.code == "NoConvergence" and "the analytic planner refused (SingularJacobian" in msg
    assert "numeric fallback failed" in msg


# ---- r0 -> 0 -------------------------------------------------------------------------------------


def test_general_plan_is_continuous_as_r0_goes_to_zero():
    # The CM planner (r0 = 0) uses w = theta1 and the general one w = arg Z: different paths. So compare the general
    # planner at r0 = 1e-5 and 1e-6 with r0 = 1e-9: the difference must shrink linearly with r0.
    t = np.linspace(0, T, 51)
    theta = {}
    for r0 in (1e-5, 1e-6, 1e-9):
        pl = ffplan.plan(offset_params(r0), THETA_IN, THETA_FIN, T, method="analytic")
        assert pl.method == "analytic"
        assert ffplan.verify_attitude(offset_params(r0), pl, n_check=201).max_error < 1e-8
        theta[r0] = pl.sample(t).theta
    d5 = np.abs(theta[1e-5] - theta[1e-9]).max()
    d6 = np.abs(theta[1e-6] - theta[1e-9]).max()
    assert d6 < 1e-5 and 8 < d5 / d6 < 12
    # the CM planner at r0 = 0 reaches the same goal (and verifies)
    cm = ffplan.plan(offset_params(0.0), THETA_IN, THETA_FIN, T)
    assert isinstance(cm, ffplan.Plan)
    np.testing.assert_allclose(cm.sample(T).theta, theta[1e-9][-1], atol=1e-12)


# ---- b4 = None, b4 intervals and reachability -----------------------------------------------------


def v_domain_b4_interval(p, theta_in, theta_fin, n=20001):
    """The b4 keeping v(s) in the open annulus on a dense s grid: u(s) = Hermite cubic + b4 dw^4 s^2 (1 - s)^2,
    v = -(du/ds) / dw, written out here (docs/general_mount.md 8.1), with the transform from uvw_numpy."""
    _, _, rho_min, rho_max = virtual_manipulator(p)
    (u_in, u_fin), (v_in, v_fin), (w_in, w_fin) = uvw_numpy(p, np.array([theta_in, theta_fin]))
    w_fin = w_fin + 2 * np.pi * np.round((w_in - w_fin) / (2 * np.pi))
    dw = w_fin - w_in
    s = np.linspace(0, 1, n)[1:-1]
    gi, gf = -v_in * dw, -v_fin * dw  # du/ds at the ends
    c2, c3 = -3 * u_in - 2 * gi + 3 * u_fin - gf, 2 * u_in + gi - 2 * u_fin + gf
    a = -(gi + 2 * c2 * s + 3 * c3 * s**2) / dw  # v with b4 = 0
    c = -dw**3 * (2 * s - 6 * s**2 + 4 * s**3)  # dv/db4
    free = np.abs(c) < 1e-300  # s = 1/2: v does not depend on b4 there
    inside = (a > rho_min**2) & (a < rho_max**2)
    cs = np.where(free, 1.0, c)
    lo_b = np.where(free, np.where(inside, -np.inf, np.inf), np.where(c > 0, rho_min**2 - a, rho_max**2 - a) / cs)
    hi_b = np.where(free, np.where(inside, np.inf, -np.inf), np.where(c > 0, rho_max**2 - a, rho_min**2 - a) / cs)
    return lo_b.max(), hi_b.min()


def test_b4_interval_general(offset):
    iv = ffplan.b4_interval(offset, THETA_IN, GOAL_OK)
    assert isinstance(iv, ffplan.GeneralB4Interval)
    v_lo, v_hi = v_domain_b4_interval(offset, THETA_IN, GOAL_OK)
    assert iv.v_lo == pytest.approx(v_lo, rel=1e-5) and iv.v_hi == pytest.approx(v_hi, rel=1e-5)
    assert iv.v_lo < iv.lo < 1.0 < iv.hi < iv.v_hi and iv.contains(1.0)
    assert iv.at_lo.kind == "fold" and iv.at_hi.kind == "fold" and np.isnan(iv.at_lo.w)
    assert iv.v_at_hi.kind in ("v=rho_max^2", "v=rho_min^2") and np.isfinite(iv.v_at_hi.w)
    assert 0 < iv.samples_ok < iv.samples
    # planning agrees: inside passes, beyond the fold limit refuses, beyond the v-domain limit gives HOutOfRange
    ffplan.plan(offset, THETA_IN, GOAL_OK, T, b4=(iv.lo + iv.hi) / 2, method="analytic")
    for b4, codes in ((iv.hi + 0.05 * (iv.v_hi - iv.hi), ("SingularJacobian", "GoalOnOtherSheet")),
                      (iv.v_hi * 1.01, ("HOutOfRange",))):
        with pytest.raises(ffplan.PlanningError) as ei:
            ffplan.plan(offset, THETA_IN, GOAL_OK, T, b4=b4, method="analytic")
        assert ei.value.code in codes
    assert ffplan.b4_interval(offset, THETA_IN, THETA_FIN) is None  # the paper's goal: no b4 at all


def test_b4_none_takes_the_best_margin_in_the_checked_interval(offset):
    goal = np.array([-20.0, 60.0, 70.0]) * DEG  # a goal whose margin depends on b4
    iv = ffplan.b4_interval(offset, THETA_IN, goal)
    best = ffplan.plan(offset, THETA_IN, goal, T, b4=None)
    assert best.method == "analytic" and iv.lo < best.b4 < iv.hi
    margins = []
    for b in np.linspace(iv.lo, iv.hi, 42)[1:-1]:  # brute force over the checked interval
        try:
            margins.append(ffplan.plan(offset, THETA_IN, goal, T, b4=b, method="analytic").margin)
        except ffplan.PlanningError:
            pass
    assert len(margins) > 20 and min(margins) < best.margin - 1e-3
    assert best.margin >= max(margins) - 1e-12
    assert ffplan.verify_attitude(offset, best).max_error < 1e-8


def test_reachable_attitudes_general(offset):
    R = ffplan.reachable_attitudes(offset, THETA_IN, THETA_FIN[1], THETA_FIN[2])
    assert isinstance(R, ffplan.GeneralReachability) and len(R.intervals) >= 1
    assert R.lo < GOAL_OK[0] < R.hi and not any(i.lo < THETA_FIN[0] < i.hi for i in R.v_intervals)
    assert R.at_lo.kind == "fold" and R.at_hi.kind == "fold"
    for i in R.intervals:  # the checked set lies inside the v-domain set
        assert any(v.lo <= i.lo and i.hi <= v.hi for v in R.v_intervals)
    widest = max(R.intervals, key=lambda i: i.hi - i.lo)
    goal = np.array([(widest.lo + widest.hi) / 2, THETA_FIN[1], THETA_FIN[2]])
    assert ffplan.plan(offset, THETA_IN, goal, T, b4=widest.b4_mid, method="analytic").method == "analytic"
    # the v-domain set is exact: at points inside it some b4 keeps v in the annulus (brute-force check)
    for v in R.v_intervals:
        x = (v.lo + v.hi) / 2
        lo, hi = v_domain_b4_interval(offset, THETA_IN, np.array([x, THETA_FIN[1], THETA_FIN[2]]))
        assert lo < hi and lo < 100 and hi > -100
    # ... and just outside an end limited by the b4 bounds or the annulus, none does
    ends = [(v.lo - 0.02, v.at_lo) for v in R.v_intervals] + [(v.hi + 0.02, v.at_hi) for v in R.v_intervals]
    ends = [x for x, lim in ends if lim.kind in ("b4_min", "b4_max", "v=rho_max^2", "v=rho_min^2")]
    assert len(ends) >= 2
    for x in ends:
        lo, hi = v_domain_b4_interval(offset, THETA_IN, np.array([x, THETA_FIN[1], THETA_FIN[2]]))
        assert not (lo < hi and lo < 100 and hi > -100)


# ---- errors --------------------------------------------------------------------------------------


def test_general_errors(offset, general_plan):
    u, v, w = ffplan.transform_forward(offset, THETA_IN)
    with pytest.raises(ValueError, match=r"^theta_guess is required for r0 > 0"):
        ffplan.transform_inverse(offset, u, v, w)
    with pytest.raises(ValueError, match=r"^branch and turns select the solution of the CM inverse"):
        ffplan.transform_inverse(offset, u, v, w, branch=-1, theta_guess=THETA_IN)
    with pytest.raises(ValueError, match=r"^theta_guess must have shape \(3,\)"):
        ffplan.transform_inverse(offset, u, v, w, theta_guess=[0.0, 1.0])
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(offset, u, 1e3, w, theta_guess=THETA_IN)
    assert ei.value.code == "InverseOutOfDomain"
    with pytest.raises(ValueError, match=r"maximum margin with degree > 4 is available for the CM mount \(r0 = 0\) only"):
        ffplan.plan(offset, THETA_IN, GOAL_OK, T, b4=None, degree=5)
    with pytest.raises(ValueError, match=r"^degree > 4 .* only available for the CM mount"):
        ffplan.reachable_attitudes(offset, THETA_IN, THETA_FIN[1], THETA_FIN[2], degree=5)
    for bad in ("Auto", "newton", 3, None):
        with pytest.raises(ValueError, match=r"^method must be 'auto', 'analytic' or 'numeric'; got "):
            ffplan.plan(offset, THETA_IN, GOAL_OK, T, method=bad)
    with pytest.raises(ValueError, match=r"^b4, degree and shape describe u\(w\) of the analytic planner"):
        ffplan.plan(offset, THETA_IN, GOAL_OK, T, b4=2.0, method="numeric")
    with pytest.raises(ValueError, match=r"^shape must have shape \(degree - 3,\) = \(2,\)"):
        ffplan.plan(offset, THETA_IN, GOAL_OK, T, degree=5, shape=[1.0])
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(offset, THETA_IN, GOAL_OK, -1.0)  # an input error: no fallback
    assert ei.value.code == "DurationInvalid"
    with pytest.raises(TypeError, match=r"^plan must be a Plan, a GeneralPlan, a RetimedPlan"):
        ffplan.verify_attitude(offset, "plan")
    with pytest.raises(TypeError, match=r"^plan must be a Plan, a GeneralPlan, a RetimedPlan"):
        ffplan.simulate(offset, 3)
    with pytest.raises(ffplan.FfplanError) as ei:
        general_plan.sample([0.0, np.nan])
    assert ei.value.code == "TimeNotFinite"
    for bad in (1, 1_000_001):  # bounded work: 2 <= n_samples <= 10^6, the value named
        with pytest.raises(ValueError, match=rf"^n_samples must be >= 2 and <= 1000000; got {bad}$"):
            general_plan.peaks(bad)


# ---- the command line with the shipped offset_mount.toml ------------------------------------------


def test_cli_offset_mount_end_to_end(tmp_path):
    res = run_cli(["config-example", "offset_mount"], cwd=tmp_path)
    assert res.returncode == 0
    shipped = resources.files("ffplan").joinpath("data/offset_mount.toml").read_text(encoding="utf-8")
    assert res.stdout == shipped and "r = [0.5, 0.5, 0.5]" in shipped
    (tmp_path / "off.toml").write_text(res.stdout)
    res = run_cli(["plan", "--config", "off.toml", "--json", "--no-gif", "--samples", "51", "--out", "o"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["plan"]["method"] == "numeric" and s["plan"]["fallback"].startswith("HOutOfRange")
    assert s["input"]["params"]["r"][0] == 0.5 and s["verify"]["max_error_rad"] < 1e-8
    traj = np.array(json.loads((tmp_path / "o" / "trajectory.json").read_text())["trajectory"]["theta"])
    np.testing.assert_allclose(traj[0], THETA_IN, atol=1e-12)
    np.testing.assert_allclose(traj[-1], THETA_FIN, atol=1e-10)
    assert s["reach"]["general"] and s["reach"]["reachable"]["checked"]
    from PIL import Image

    for name in ("fig2_motion.png", "fig3_angles.png", "fig6_tau1_upper_arm.png"):
        with Image.open(tmp_path / "o" / name) as im:
            px = np.asarray(im.convert("RGB").resize((120, 80))).reshape(-1, 3)
            assert len(np.unique(px, axis=0)) > 20, name
    # text: which method made the plan; an analytic goal says so too
    (tmp_path / "ok.toml").write_text(shipped.replace("[-45.0, 60.0, 70.0]", "[-24.34, 60.0, 70.0]"))
    res = run_cli(["plan", "--config", "ok.toml", "--no-gif", "--samples", "21"], cwd=tmp_path)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert "planner: analytic" in res.stdout and "mount point r0 = 0.5 m" in res.stdout
    err = float(res.stdout.split("max |error| = ")[1].split()[0])
    assert err < 1e-8


def test_cli_reach_and_help_with_an_offset_mount(tmp_path):
    path = resources.files("ffplan").joinpath("data/offset_mount.toml")
    res = run_cli(["reach", "--config", str(path), "--json"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    checked = doc["reachable"]["checked"]
    assert any(c["lo_deg"] < -24.34 < c["hi_deg"] for c in checked)
    assert not any(c["lo_deg"] < -45 < c["hi_deg"] for c in doc["reachable"]["v_domain"])
    res = run_cli(["reach", "--config", str(path)], cwd=tmp_path)
    assert res.returncode == 0 and "fold / sheet-checked" in res.stdout and "v-domain only" in res.stdout
    res = run_cli(["reach", "--config", str(path), "--degree", "5"], cwd=tmp_path)
    assert res.returncode == 2 and "only available for the CM mount" in res.stderr
    res = run_cli(["--help"], cwd=tmp_path)
    assert "offset_mount.toml" in res.stdout
    bad = path.read_text().replace('method = "auto"', 'method = "fast"')
    (tmp_path / "bad.toml").write_text(bad)
    res = run_cli(["plan", "--config", "bad.toml"], cwd=tmp_path)
    assert res.returncode == 2 and "[planner] method must be one of 'auto', 'analytic', 'numeric', got 'fast'" in res.stderr
