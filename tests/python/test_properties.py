"""Property-based tests (hypothesis) of the Python API: plans, refusals, finiteness, bad input.

Every expected value is independent of the code under test: boundary conditions are the
requested ones; h must equal cos(theta2 - theta1); the angular momentum is also computed from
first principles (three bodies about the system CM, numpy); rates are checked by finite
differences of the sampled angles; the attitude by CVODE. Feasible goals are CONSTRUCTED in numpy
from Eqs. 22, 25, 28 and 30 (see `feasible_problem`) so that the planner must accept them and
h must stay within a bound known in advance.

Runs derandomized (reproducible in CI) with a bounded number of examples, no deadline.
"""
import math

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, event, given, note, settings, target  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import ffplan  # noqa: E402
from conftest import alpha_eq22  # noqa: E402

settings.register_profile(
    "ffplan-ci",
    deadline=None,
    derandomize=True,
    database=None,
    max_examples=50,
    print_blob=False,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
PROFILE = settings.get_profile("ffplan-ci")


def profile(n):
    return settings(PROFILE, max_examples=n)


TWO_PI = 2.0 * math.pi
BUMP_SLOPE_MAX = 4.0 / math.sqrt(12.0) / 6.0  # max over s in [0, 1] of |d/ds s^2 (s - 1)^2| = 0.19245


def floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def log_floats(lo, hi):
    """Log-uniform-ish positive floats in [lo, hi] (covers all magnitudes)."""
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(max(10.0**e, lo), hi))


# ---- strategies ------------------------------------------------------------------------------


@st.composite
def cm_params(draw):
    """Sensible physical parameters, arm on the spacecraft CM (r0 = 0): the spacecraft is heavier
    than the arm and its inertia I0 is 0.2 to 20 times that of the stretched arm about joint 1
    (a lighter spacecraft spins many turns per arm motion: then CVODE's error, relative to
    |theta0|, exceeds the absolute 1e-7 rad asked for below)."""
    m1, m2 = draw(floats(0.1, 20.0)), draw(floats(0.1, 20.0))
    m0 = (m1 + m2) * draw(floats(1.0, 50.0))
    I1, I2 = draw(floats(0.005, 10.0)), draw(floats(0.005, 10.0))
    length = [draw(floats(0.05, 2.0)) for _ in range(3)]
    r = [0.0, draw(floats(0.05, 2.0)), draw(floats(0.05, 2.0))]
    arm = I1 + I2 + m1 * length[1] ** 2 + m2 * (length[1] + r[1] + length[2]) ** 2
    I0 = arm * draw(floats(0.2, 20.0))
    return ffplan.SystemParams([m0, m1, m2], [I0, I1, I2], length, r)


def u_of(a, theta):
    """Eq. 25a."""
    return a[0] * theta[0] + a[2] * theta[2] - a[3] * math.sin(theta[1] - theta[2])


@st.composite
def feasible_problem(draw, params=None, durations=None):
    """(params, theta_in, theta_fin, T, b4, h_bound) with a goal the quartic planner must reach.

    With b4 = 0, u(w) is the cubic Hermite interpolant of Eq. 30, so h(s) (Eq. 31) is a quadratic
    with h(0) = h_in, h(1) = h_fin and mean h_bar, where u_fin - u_in = -(alpha1 + 2 alpha3 h_bar) dw.
    Choosing h_bar = (h_in + h_fin)/2 + gamma*mu (mu = 1 - max(|h_in|, |h_fin|)) bends h away from the
    chord by at most 1.5 |gamma| mu; b4 adds -b4 dw^3/(2 alpha3) d/ds[s^2 (s-1)^2], at most
    |b4| |dw|^3 0.19245 / (2 alpha3) = |beta| mu. With |gamma| <= 0.3 and |beta| <= 0.45,
    |h| <= 1 - 0.1 mu on the whole path.
    """
    p = draw(params if params is not None else cm_params())
    a = alpha_eq22(p)
    sign = draw(st.sampled_from([1, -1]))
    turns = draw(st.integers(-1, 1))
    q2_in, q2_fin = draw(floats(0.05, math.pi - 0.05)), draw(floats(0.05, math.pi - 0.05))
    th1_in = draw(floats(-TWO_PI, TWO_PI))
    dw = draw(floats(0.05, 3.0)) * draw(st.sampled_from([1, -1]))
    th1_fin = th1_in + dw
    th0_in = draw(floats(-TWO_PI, TWO_PI))
    th_in = [th0_in, th1_in, th1_in + sign * q2_in + TWO_PI * turns]
    th2_fin = th1_fin + sign * q2_fin + TWO_PI * turns
    h_in, h_fin = math.cos(q2_in), math.cos(q2_fin)
    mu = 1.0 - max(abs(h_in), abs(h_fin))
    gamma, beta = draw(floats(-0.3, 0.3)), draw(floats(-0.45, 0.45))
    h_bar = 0.5 * (h_in + h_fin) + gamma * mu
    u_fin = u_of(a, th_in) - (a[1] + 2.0 * a[3] * h_bar) * dw
    th0_fin = (u_fin - a[2] * th2_fin + a[3] * math.sin(th1_fin - th2_fin)) / a[0]  # Eq. 25a solved
    b4 = beta * mu * 2.0 * a[3] / (BUMP_SLOPE_MAX * abs(dw) ** 3)
    T = draw(durations if durations is not None else log_floats(0.05, 500.0))
    return p, np.array(th_in), np.array([th0_fin, th1_fin, th2_fin]), T, b4, 1.0 - 0.1 * mu


@st.composite
def any_problem(draw):
    """Arbitrary start, goal, T and b4: either anything at all (mostly refused: other branch,
    joint 1 at rest, unreachable), or a constructed feasible goal with its attitude and b4
    perturbed (planned or refused as unreachable)."""
    if draw(st.booleans()):
        p = draw(cm_params())
        th_in = np.array([draw(floats(-TWO_PI, TWO_PI)) for _ in range(3)])
        th_fin = np.array([draw(floats(-TWO_PI, TWO_PI)) for _ in range(3)])
        T = draw(log_floats(1e-6, 1e9))
        b4 = draw(st.one_of(floats(-10.0, 10.0), floats(-1e6, 1e6), st.just(0.0)))
        return p, th_in, th_fin, T, b4
    p, th_in, th_fin, _, b4, _ = draw(feasible_problem())
    th_fin = th_fin + np.array([draw(floats(-0.5, 0.5)), 0.0, 0.0])
    b4 = b4 * draw(floats(-3.0, 3.0)) + draw(st.sampled_from([0.0, 0.0, 1.0, -1.0]))
    return p, th_in, th_fin, draw(log_floats(1e-6, 1e9)), b4


# ---- independent references ------------------------------------------------------------------


def momentum_first_principles(p, theta, theta_dot):
    """Sum over bodies of m_i (c_i x c_i_dot) + I_i theta_i_dot, positions about the system CM
    (Fig. 1: joint 1 at r0 along theta0, CM of body i at l_i along theta_i, joint i+1 at l_i + r_i),
    and the scale (sum of the magnitudes of the terms)."""
    m, inertia, length, r = (np.asarray(x, float) for x in (p.m, p.I, p.l, p.r))
    th, thd = np.atleast_2d(theta), np.atleast_2d(theta_dot)
    e = [np.stack([np.cos(th[:, j]), np.sin(th[:, j])], 1) for j in range(3)]
    ed = [thd[:, j : j + 1] * np.stack([-np.sin(th[:, j]), np.cos(th[:, j])], 1) for j in range(3)]
    rel = [np.zeros_like(e[0]), r[0] * e[0] + length[1] * e[1]]  # CM of body i relative to CM of body 0
    rel.append(rel[1] + r[1] * e[1] + length[2] * e[2])
    rel_d = [np.zeros_like(e[0]), r[0] * ed[0] + length[1] * ed[1]]
    rel_d.append(rel_d[1] + r[1] * ed[1] + length[2] * ed[2])
    M = m.sum()
    c0 = -sum(m[i] * rel[i] for i in range(3)) / M  # the system CM is the origin
    c0d = -sum(m[i] * rel_d[i] for i in range(3)) / M
    pos = [c0 + rel[i] for i in range(3)]
    vel = [c0d + rel_d[i] for i in range(3)]
    terms = [m[i] * (pos[i][:, 0] * vel[i][:, 1] - pos[i][:, 1] * vel[i][:, 0]) for i in range(3)]
    terms += [inertia[i] * thd[:, i] for i in range(3)]
    lin = sum(m[i] * vel[i] for i in range(3))
    scale = sum(np.abs(x) for x in terms) + sum(m[i] * np.abs(vel[i]).sum(1) * np.abs(pos[i]).sum(1) for i in range(3))
    return sum(terms), scale, lin


def check_refusal(e):
    assert isinstance(e, ValueError) and isinstance(e, ffplan.FfplanError)
    assert str(e).strip(), "empty error message"
    assert isinstance(e.code, ffplan.ErrorCode) and e.code in ffplan.ErrorCode and e.code != ffplan.ErrorCode.Ok


def assert_all_finite(obj, where):
    arrays = obj.as_dict() if hasattr(obj, "as_dict") else obj
    for k, x in (arrays.items() if isinstance(arrays, dict) else enumerate(arrays)):
        x = np.asarray(x, dtype=float)
        assert np.all(np.isfinite(x)), f"{where}: {k} has non-finite entries {x[~np.isfinite(x)][:5]}"


def check_plan(p, pl, th_in, th_fin, T, b4, h_bound=None, n=801):
    """Every property a returned plan must have, against independent references."""
    assert pl.T == T and pl.b4 == b4 and pl.degree == 4
    assert np.array_equal(pl.theta_in, th_in) and np.array_equal(pl.theta_fin, th_fin)
    t = np.linspace(0.0, T, n)
    tr = pl.sample(t)
    assert_all_finite(tr, "sample")
    ang = 1.0 + np.abs(tr.theta).max()
    # boundary conditions: the requested poses, at rest
    assert np.allclose(tr.theta[0], th_in, rtol=0, atol=1e-10 * ang)
    assert np.allclose(tr.theta[-1], th_fin, rtol=0, atol=1e-9 * ang), (tr.theta[-1], th_fin)
    for key in ("theta_dot", "theta_ddot", "q_dot", "q_ddot", "tau"):
        x = tr[key]
        peak = np.abs(x).max()
        assert np.all(np.abs(x[[0, -1]]) <= 1e-12 * (1.0 + peak)), (key, x[[0, -1]])
    # before and after the maneuver the system rests at the end poses
    before, after = pl.sample([-1.0 - T, -1e-3 * T]), pl.sample([T * (1 + 1e-3), 10.0 * T + 1.0])
    assert np.allclose(before.theta, tr.theta[0], rtol=0, atol=0) and np.all(before.theta_dot == 0)
    assert np.allclose(after.theta, tr.theta[-1], rtol=0, atol=0) and np.all(after.theta_dot == 0)
    # relative angles are differences of absolute ones
    for rel, ab in (("q", "theta"), ("q_dot", "theta_dot"), ("q_ddot", "theta_ddot")):
        x = tr[ab]
        sc = 1e-12 * (1.0 + np.abs(x).max())
        assert np.allclose(tr[rel], np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 1]], 1), rtol=0, atol=sc)
    # |h| < 1 everywhere, h = cos(theta2 - theta1) (Eq. 31), within the reported [h_min, h_max]
    assert np.all(np.abs(tr.h) < 1.0)
    assert np.allclose(tr.h, np.cos(tr.theta[:, 2] - tr.theta[:, 1]), rtol=0, atol=1e-9)
    assert -1.0 < pl.h_min <= pl.h_max < 1.0
    assert np.all(tr.h >= pl.h_min - 1e-12) and np.all(tr.h <= pl.h_max + 1e-12)
    assert pl.margin == pytest.approx(1.0 - max(abs(pl.h_min), abs(pl.h_max)), abs=1e-15)
    if h_bound is not None:  # the bound the goal was constructed with
        assert pl.h_max <= h_bound + 1e-9 and pl.h_min >= -h_bound - 1e-9, (pl.h_min, pl.h_max, h_bound)
    assert np.allclose(tr.w, tr.theta[:, 1], rtol=0, atol=1e-12 * ang)  # Eq. 26b
    # u(w) = sum b_i w^i (Eq. 28) with b_4 the requested b4; v = -du/dw (Eq. 17c)
    b = np.asarray(pl.b)
    assert len(b) == 5 and b[4] == pytest.approx(b4, rel=1e-12, abs=1e-300)
    u_ref = np.polyval(b[::-1], tr.w)
    bscale = np.polyval(np.abs(b[::-1]), np.abs(tr.w)) + 1.0
    assert np.all(np.abs(tr.u - u_ref) <= 1e-9 * bscale)
    v_ref = -np.polyval(np.polyder(b[::-1]), tr.w)
    assert np.all(np.abs(tr.v - v_ref) <= 1e-9 * bscale)
    # a plan of a microsecond can ask more than the range policy's 1e6 rad/s: the dynamics entry points refuse
    # such rates (by code), and the comparisons below are made only within the range
    if np.abs(tr.theta_dot).max() > 1e6 or np.abs(tr.q_dot).max() > 1e6:
        with pytest.raises(ffplan.FfplanError) as ei:
            if np.abs(tr.theta_dot).max() > 1e6:
                ffplan.angular_momentum(p, tr.theta, tr.theta_dot)
            else:
                ffplan.joint_torques(p, tr.q, tr.q_dot, tr.q_ddot)
        assert ei.value.code == ffplan.ErrorCode.RateOutOfRange
        return
    # zero angular momentum: Eq. 4 and first principles; the CM does not move
    L = ffplan.angular_momentum(p, tr.theta, tr.theta_dot)
    L_np, L_scale, lin = momentum_first_principles(p, tr.theta, tr.theta_dot)
    assert np.all(np.abs(L) <= 1e-9 * (L_scale + 1e-300)), (np.abs(L) / (L_scale + 1e-300)).max()
    assert np.all(np.abs(L_np) <= 1e-9 * (L_scale + 1e-300)), (np.abs(L_np) / (L_scale + 1e-300)).max()
    assert np.allclose(lin, 0.0, atol=1e-12 * (L_scale.max() + 1.0))
    # rates and accelerations are derivatives of the sampled angles (central differences)
    dt = 1e-4 * T
    ti = np.linspace(0.05 * T, 0.95 * T, 37)
    plus, minus, mid = pl.sample(ti + dt), pl.sample(ti - dt), pl.sample(ti)
    fd_rate = (plus.theta - minus.theta) / (2 * dt)
    fd_acc = (plus.theta_dot - minus.theta_dot) / (2 * dt)
    rate_peak = np.abs(tr.theta_dot).max() + 1e-300
    acc_peak = np.abs(tr.theta_ddot).max() + 1e-300
    assert np.all(np.abs(fd_rate - mid.theta_dot) <= 1e-4 * rate_peak), np.abs(fd_rate - mid.theta_dot).max() / rate_peak
    assert np.all(np.abs(fd_acc - mid.theta_ddot) <= 1e-4 * acc_peak), np.abs(fd_acc - mid.theta_ddot).max() / acc_peak
    # the torques are Eq. 1 at the sampled state; theta0_dot is Eq. 3
    tau = ffplan.joint_torques(p, tr.q, tr.q_dot, tr.q_ddot)
    assert np.allclose(tau, tr.tau, rtol=1e-12, atol=1e-12 * (np.abs(tau).max() + 1e-300))
    th0d = ffplan.spacecraft_rate(p, tr.q, tr.q_dot)
    assert np.allclose(th0d, tr.theta_dot[:, 0], rtol=1e-9, atol=1e-9 * rate_peak)
    # CVODE on Eq. 4 along the plan's joint motion reproduces the plan's attitude
    chk = ffplan.verify_attitude(p, pl)
    note(f"CVODE max_error={chk.max_error:.3g} rad, margin={pl.margin:.3g}")
    target(chk.max_error, label="CVODE max_error (rad)")  # steer the search towards the hardest plans
    assert chk.max_error < 1e-7 and chk.final_error <= chk.max_error
    assert abs(chk.theta0_final - th_fin[0]) < 1e-7 + 1e-9 * ang
    return tr


# ---- plans -----------------------------------------------------------------------------------


@profile(300)
@given(feasible_problem())
def test_constructed_feasible_goals_are_planned_correctly(prob):
    p, th_in, th_fin, T, b4, h_bound = prob
    try:
        pl = ffplan.plan(p, th_in, th_fin, T, b4)
    except ffplan.PlanningError as e:  # a goal feasible by construction was refused: a library bug
        pytest.fail(f"feasible goal refused: {e.code}: {e}")
    check_plan(p, pl, th_in, th_fin, T, b4, h_bound)


@profile(250)
@given(any_problem())
def test_any_goal_is_planned_correctly_or_refused_cleanly(prob):
    p, th_in, th_fin, T, b4 = prob
    try:
        pl = ffplan.plan(p, th_in, th_fin, T, b4)
    except ffplan.PlanningError as e:
        event(f"refused: {e.code}")
        check_refusal(e)
        q2_in, q2_fin = th_in[2] - th_in[1], th_fin[2] - th_fin[1]
        branch = lambda d: (math.sin(d) < 0, math.floor(d / TWO_PI + 0.5))  # noqa: E731
        if e.code == ffplan.ErrorCode.DifferentBranches:
            assert branch(q2_in) != branch(q2_fin)
        elif e.code == ffplan.ErrorCode.SingularEndpoint:
            assert max(abs(math.cos(q2_in)), abs(math.cos(q2_fin))) > 1.0 - 1e-12
        elif e.code == ffplan.ErrorCode.JointDoesNotMove:
            assert abs(th_fin[1] - th_in[1]) < 1e-9
        elif e.code == ffplan.ErrorCode.HOutOfRange:
            assert branch(q2_in) == branch(q2_fin)
            lo, hi = (float(x) for x in str(e).split("h ranges over [")[1].split("]")[0].split(","))
            assert lo <= -1.0 or hi >= 1.0
        else:
            pytest.fail(f"unexpected refusal of valid input: {e.code}: {e}")
        return
    event("planned")
    note(f"planned: margin {pl.margin}")
    check_plan(p, pl, th_in, th_fin, T, b4, n=401)


# ---- no NaN or inf leaves the library at extreme but valid inputs --------------------------


@st.composite
def extreme_params(draw, cm_mount=False, zero_lengths=True):
    m = [draw(log_floats(1e-12, 1e12)) for _ in range(3)]
    inertia = [draw(log_floats(1e-12, 1e12)) for _ in range(3)]
    length_value = st.one_of(log_floats(1e-9, 1e6), floats(0.0, 1e6), st.just(0.0)) if zero_lengths else log_floats(1e-6, 1e6)
    length = [draw(length_value) for _ in range(3)]
    r = [draw(length_value) for _ in range(3)]
    if cm_mount:
        r[0] = 0.0
    return ffplan.SystemParams(m, inertia, length, r)


angles = floats(-1e4, 1e4)
rates = st.one_of(floats(-1e6, 1e6), floats(-1.0, 1.0))


@profile(250)
@given(
    extreme_params(),
    st.lists(angles, min_size=3, max_size=3),
    st.lists(rates, min_size=3, max_size=3),
    st.lists(rates, min_size=2, max_size=2),
)
def test_dynamics_outputs_are_finite_at_extreme_valid_inputs(p, theta, theta_dot, qdd):
    q, qd = np.array([theta[1] - theta[0], theta[2] - theta[1]]), np.array(theta_dot[1:])
    if np.any(np.abs(q) > 1e4):  # relative angles beyond the range policy are refused, by index and value
        with pytest.raises(ffplan.FfplanError) as ei:
            ffplan.reduced_inertia(p, q)
        assert ei.value.code == ffplan.ErrorCode.AngleOutOfRange and ei.value.index == int(np.argmax(np.abs(q) > 1e4))
        return
    outs = [
        ffplan.pfaffian(p, theta),
        ffplan.angular_momentum(p, theta, theta_dot),
        *ffplan.d_terms(p, q),
        ffplan.reduced_inertia(p, q),
        ffplan.coriolis(p, q, qd),
        ffplan.joint_torques(p, q, qd, qdd),
        ffplan.spacecraft_rate(p, q, qd),
        [p.total_mass],
    ]
    assert_all_finite(outs, "dynamics")
    # batch form gives the same numbers as single calls
    Q = np.stack([q, q - 0.5 * np.sign(q)])  # the second row moves toward 0: it stays inside the range
    assert np.array_equal(ffplan.reduced_inertia(p, Q)[0], outs[5])
    # the D-terms are inertias: the diagonal is positive (Appendix A), and D > 0
    d, _, D = ffplan.d_terms(p, q)
    assert np.all(np.diag(d) > 0) and D > 0


@profile(250)
@given(extreme_params(cm_mount=True), st.lists(angles, min_size=3, max_size=3), floats(-1.0, 1.0),
       st.sampled_from([1, -1]), st.integers(-1000, 1000), st.one_of(floats(-1e12, 1e12), floats(-10, 10)))
def test_transforms_are_finite_or_refused_at_extreme_valid_inputs(p, theta, h, branch, turns, u):
    try:
        alpha = ffplan.cm_coefficients(p)
    except ffplan.FfplanError as e:
        check_refusal(e)
        assert e.code == ffplan.ErrorCode.DegenerateCoupling
        # independent: alpha3 = m2 l2 (m1 r1 + m0 (l1 + r1)) / M vanishes (or underflows)
        assert alpha_eq22(p)[3] == 0.0
        return
    assert_all_finite([alpha], "cm_coefficients")
    assert_all_finite([ffplan.transform_forward(p, theta)], "transform_forward")
    v = alpha[1] + 2.0 * alpha[3] * h
    try:
        th = ffplan.transform_inverse(p, u, v, theta[1], branch=branch, turns=turns)
    except ffplan.FfplanError as e:
        check_refusal(e)
        if e.code == ffplan.ErrorCode.AngleOutOfRange:  # the configuration lies beyond the angle range
            th2 = theta[1] + branch * math.acos(max(-1.0, min(1.0, h))) + 2 * math.pi * turns
            th0 = (u - alpha[2] * th2 - alpha[3] * branch * math.sqrt(max(0.0, 1 - h * h))) / alpha[0]
            assert not (abs(th0) < 1e4 * (1 - 1e-9) and abs(th2) < 1e4 * (1 - 1e-9))
            return
        # v rounded just outside Eq. 27: the h this v stands for (with alpha1 / alpha3 near 1e16, e.g. I1 = 1e12 and
        # l2 = 1e-5, one ulp of v is a change of h near 1) lies outside [-1, 1]
        h_of_v = (v - alpha[1]) / (2.0 * alpha[3])
        assert e.code == ffplan.ErrorCode.InverseOutOfDomain and abs(h_of_v) > 1.0 - 1e-6
        return
    assert_all_finite([th], "transform_inverse")


@st.composite
def extreme_plan_problem(draw):
    """Extreme but valid parameters and durations: arbitrary angles and b4, or the feasible-goal
    construction (with these parameters it may still be refused, e.g. theta0_fin beyond 1e4 rad)."""
    if draw(st.booleans()):
        p = draw(extreme_params(cm_mount=True))
        ang = [draw(floats(-1e4, 1e4)) for _ in range(6)]
        b4 = draw(st.one_of(st.floats(allow_nan=False, allow_infinity=False), floats(-5, 5)))
        return p, ang[:3], ang[3:], draw(log_floats(1e-6, 1e9)), b4
    p, th_in, th_fin, T, b4, _ = draw(
        feasible_problem(params=extreme_params(cm_mount=True, zero_lengths=False), durations=log_floats(1e-6, 1e9)))
    return p, th_in, th_fin, T, b4


@profile(250)
@given(extreme_plan_problem())
def test_plans_at_extreme_valid_inputs_are_finite_or_refused(prob):
    p, th_in, th_fin, T, b4 = prob
    try:
        pl = ffplan.plan(p, th_in, th_fin, T, b4)
    except ffplan.PlanningError as e:
        event(f"refused: {e.code}")
        check_refusal(e)
        return
    event("planned")
    t = np.concatenate([np.linspace(0.0, T, 201), [-T, 2 * T]])
    tr = pl.sample(t)
    assert_all_finite(tr, "sample")
    assert np.all(np.abs(tr.h) < 1.0)
    assert_all_finite([pl.b, pl.shape, [pl.h_min, pl.h_max, pl.margin, pl.h_in, pl.h_fin]], "plan")
    pk = pl.peaks(101)
    assert_all_finite([pk.q_dot, pk.tau, [pk.theta0_dot]], "peaks")


# ---- bad input: one clear ValueError naming what is wrong ---------------------------------

GROUPS = ("m", "I", "l", "r")
FIELD = {("m", 0): "m0", ("m", 1): "m1", ("m", 2): "m2", ("I", 0): "I0", ("I", 1): "I1", ("I", 2): "I2",
         ("l", 0): "l0", ("l", 1): "l1", ("l", 2): "l2", ("r", 0): "r0", ("r", 1): "r1", ("r", 2): "r2"}
BAD_VALUES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "negative": -1.0, "zero": 0.0,
              "huge": 1e13, "very_huge": 1e300, "tiny_negative": -1e-300}


def _valid_dict(p):
    return {g: [float(x) for x in getattr(p, g)] for g in GROUPS}


@pytest.mark.parametrize("kind", list(BAD_VALUES))
@pytest.mark.parametrize("group,i", list(FIELD))
def test_every_bad_parameter_value_is_named(group, i, kind):
    d = _valid_dict(ffplan.SystemParams.paper_example())
    d[group][i] = BAD_VALUES[kind]
    length_like = group in ("l", "r")
    if length_like and kind == "zero":  # a zero length is a valid design (e.g. r0 = 0)
        ffplan.SystemParams(**d)
        return
    with pytest.raises(ValueError) as ei:
        ffplan.SystemParams(**d)
    msg = str(ei.value)
    assert msg.startswith(FIELD[(group, i)] + " ("), msg
    expected = {"nan": "not finite", "inf": "not finite", "-inf": "not finite",
                "huge": "must be", "very_huge": "must be"}.get(kind, ">= 0" if length_like else "> 0")
    assert expected in msg, msg
    check_refusal(ei.value)


@profile(60)
@given(cm_params(), st.sampled_from(list(FIELD)), st.sampled_from(list(BAD_VALUES)))
def test_bad_parameter_among_random_valid_ones_is_named(p, field, kind):
    group, i = field
    d = _valid_dict(p)
    d[group][i] = BAD_VALUES[kind]
    assume(not (group in ("l", "r") and kind == "zero"))
    with pytest.raises(ValueError) as ei:
        ffplan.SystemParams(**d)
    assert str(ei.value).startswith(FIELD[field] + " ("), str(ei.value)


BAD_ANGLES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "huge": 1e5, "very_huge": -1e300}
PAPER_IN = np.deg2rad([10.0, 40.0, 45.0])
PAPER_FIN = np.deg2rad([-45.0, 60.0, 70.0])


@pytest.mark.parametrize("kind", list(BAD_ANGLES))
@pytest.mark.parametrize("which", ["theta_in", "theta_fin"])
@pytest.mark.parametrize("j", [0, 1, 2])
def test_bad_angles_of_plan_are_named(which, j, kind):
    p = ffplan.SystemParams.paper_example()
    th = {"theta_in": PAPER_IN.copy(), "theta_fin": PAPER_FIN.copy()}
    th[which][j] = BAD_ANGLES[kind]
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, th["theta_in"], th["theta_fin"], 10.0, 1.0)
    assert str(ei.value).startswith(which + " must be"), str(ei.value)
    assert ei.value.code in (ffplan.ErrorCode.AngleNotFinite, ffplan.ErrorCode.AngleOutOfRange)
    check_refusal(ei.value)


ALPHA_PAPER = alpha_eq22(ffplan.SystemParams.paper_example())


@pytest.mark.parametrize("kind", list(BAD_ANGLES))
@pytest.mark.parametrize("j", [0, 1, 2])
def test_bad_angles_of_transforms_are_named(j, kind):
    p = ffplan.SystemParams.paper_example()
    th = PAPER_IN.copy()
    th[j] = BAD_ANGLES[kind]
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_forward(p, th)
    # the offending component and value, then the core's message
    assert str(ei.value).startswith(f"theta[{j}] = ") and "theta must be finite" in str(ei.value) or \
        "beyond +-1e4 rad" in str(ei.value), str(ei.value)
    assert ei.value.index == j
    uvw = list(ffplan.transform_forward(p, PAPER_IN))
    uvw[j] = BAD_ANGLES[kind]
    if j == 0 and math.isfinite(uvw[0]):  # u is a momentum-like sum (Eq. 25a): valid when theta0 stays in range
        th0 = (uvw[0] - ALPHA_PAPER[2] * PAPER_IN[2] - ALPHA_PAPER[3] * math.sin(PAPER_IN[2] - PAPER_IN[1])) / ALPHA_PAPER[0]
        if abs(th0) < 1e4 * (1 - 1e-9):
            assert np.all(np.isfinite(ffplan.transform_inverse(p, *uvw)))
        else:
            with pytest.raises(ffplan.FfplanError) as ei:
                ffplan.transform_inverse(p, *uvw)
            assert ei.value.code == ffplan.ErrorCode.AngleOutOfRange
        return
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(p, *uvw)
    msg = str(ei.value)
    if not math.isfinite(uvw[j]):
        expected = "u, v and w must be finite"
    else:
        expected = "(v - alpha1) / (2 alpha3) is outside [-1, 1]" if j == 1 else "w must be within +-1e4 rad"
    assert msg.startswith(expected), msg
    check_refusal(ei.value)


@pytest.mark.parametrize("T", [math.nan, math.inf, -math.inf, -1.0, -1e-300, 0.0, 1e-7, 1e10, 1e300])
def test_bad_durations_are_named(T):
    p = ffplan.SystemParams.paper_example()
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, PAPER_IN, PAPER_FIN, T, 1.0)
    assert ei.value.code == ffplan.ErrorCode.DurationInvalid
    assert str(ei.value).startswith("duration T must be"), str(ei.value)


@pytest.mark.parametrize("b4", [math.nan, math.inf, -math.inf])
def test_non_finite_b4_is_named(b4):
    p = ffplan.SystemParams.paper_example()
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, PAPER_IN, PAPER_FIN, 10.0, b4)
    assert ei.value.code == ffplan.ErrorCode.ShapeNotFinite and str(ei.value).startswith("b4 ")


@pytest.mark.parametrize("b4", [1e6, -1e6, 1e200, -1e300, 1.7e308])
def test_huge_b4_is_refused_as_unreachable(b4):
    p = ffplan.SystemParams.paper_example()
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(p, PAPER_IN, PAPER_FIN, 10.0, b4)
    assert ei.value.code == ffplan.ErrorCode.HOutOfRange
    check_refusal(ei.value)


@pytest.mark.parametrize("t", [math.nan, math.inf, -math.inf])
def test_bad_sample_times_are_named(t):
    p = ffplan.SystemParams.paper_example()
    pl = ffplan.plan(p, PAPER_IN, PAPER_FIN, 10.0, 1.0)
    for arg in (t, [0.0, 1.0, t]):
        with pytest.raises(ffplan.FfplanError) as ei:
            pl.sample(arg)
        assert ei.value.code == ffplan.ErrorCode.TimeNotFinite and "t must be finite" in str(ei.value)


@pytest.mark.parametrize("kw", [dict(rtol=math.nan), dict(rtol=0.0), dict(rtol=-1e-9), dict(rtol=math.inf),
                                dict(atol=math.nan), dict(atol=0.0), dict(atol=-1.0), dict(atol=math.inf)])
def test_bad_tolerances_are_named(kw):
    p = ffplan.SystemParams.paper_example()
    pl = ffplan.plan(p, PAPER_IN, PAPER_FIN, 10.0, 1.0)
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.verify_attitude(p, pl, **kw)
    assert ei.value.code == ffplan.ErrorCode.ToleranceInvalid and "rtol and atol" in str(ei.value)


# ---- regressions: defects these tests found, now fixed ---------------------------------------


def _edge_plan(sign):
    """The paper's goal with b4 bisected (by plan() acceptance) to the edge of its feasible
    interval. Plans must keep |h| <= 1 - 1e-10 (once, the last accepted b4 had margin ~1e-16 and
    sampled 0/0 rates)."""
    p = ffplan.SystemParams.paper_example()

    def accepted(b4):
        try:
            return ffplan.plan(p, PAPER_IN, PAPER_FIN, 10.0, b4)
        except ffplan.PlanningError:
            return None

    lo, hi = 1.0, 200.0 * sign
    assert accepted(lo) is not None and accepted(hi) is None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (mid, hi) if accepted(mid) is not None else (lo, mid)
    return accepted(lo)


def _time_of_w(pl, w):
    """t with w(t) = w under the quintic rest-to-rest law s = 10 tau^3 - 15 tau^4 + 6 tau^5."""
    s = (w - pl.theta_in[1]) / (pl.theta_fin[1] - pl.theta_in[1])
    a, b = 0.0, 1.0
    for _ in range(200):
        m = 0.5 * (a + b)
        a, b = (m, b) if 10 * m**3 - 15 * m**4 + 6 * m**5 < s else (a, m)
    return 0.5 * (a + b) * pl.T


def test_edge_of_feasible_b4_gives_finite_samples():
    pl = _edge_plan(+1)  # b4 = 110.498... in the paper's example
    assert 1e-10 <= pl.margin < 1e-8
    w_star = pl.w_at_h_min if -pl.h_min > pl.h_max else pl.w_at_h_max
    t_star = _time_of_w(pl, w_star)
    tr = pl.sample(t_star + np.linspace(-1e-6, 1e-6, 2001))
    assert_all_finite(tr, "sample at the edge of the feasible b4 interval")


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_dynamics_reject_non_finite_angles(bad):
    p = ffplan.SystemParams.paper_example()
    with pytest.raises(ValueError, match="theta"):
        ffplan.pfaffian(p, [bad, 0.0, 0.0])


def test_h_range_in_message_is_not_truncated():
    p = ffplan.SystemParams.paper_example()

    def reported_hi(b4):
        with pytest.raises(ffplan.PlanningError) as ei:
            ffplan.plan(p, PAPER_IN, PAPER_FIN, 10.0, b4)
        return float(str(ei.value).split("h ranges over [")[1].split("]")[0].split(",")[1])

    # h is affine in b4 (Eq. 31): at these sizes the reported h_max must scale with b4
    assert reported_hi(1e300) / reported_hi(1e200) == pytest.approx(1e100, rel=1e-6)
