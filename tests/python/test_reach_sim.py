"""Reachability, max-margin planning and forward simulation through Python, against independent numbers.

The reference here is written out with numpy from the paper alone: alpha_0..alpha_3 of Eq. 22, (u, v, w)
of Eq. 25, the b_i of Eq. 30 by numpy.linalg.solve, v(w) of Eq. 29 and h(w) of Eq. 31 sampled densely on
[w_in, w_fin]. A point (theta0_fin, b4) is feasible when max |h| < 1 on the samples (Eq. 27).
"""
import numpy as np
import pytest

import ffplan
from conftest import DEG, T, THETA_FIN, THETA_IN, alpha_eq22

# A second maneuver whose margin is limited inside the path (not by the end values of h).
THETA_IN2 = np.array([0.0, 40.0, 100.0]) * DEG
JOINTS2 = (80.0 * DEG, 150.0 * DEG)

# ---- the independent reference ---------------------------------------------------------------


def uvw_eq25(a, th):
    u = a[0] * th[0] + a[2] * th[2] - a[3] * np.sin(th[1] - th[2])
    v = a[1] + 2 * a[3] * np.cos(th[1] - th[2])
    return u, v, th[1]


class Reference:
    """h(w) of Eq. 31 for the quartic u(w) (Eq. 28) as N(w; theta0_fin) + b4 C(w), from Eq. 30 by linalg.solve."""

    def __init__(self, p, theta_in, theta1_fin, theta2_fin, n_w=4001):
        self.a = a = alpha_eq22(p)
        self.theta_in = np.asarray(theta_in, float)
        self.j_fin = (theta1_fin, theta2_fin)
        self.u_in, self.v_in, self.w_in = uvw_eq25(a, self.theta_in)
        _, self.v_fin, self.w_fin = uvw_eq25(a, np.array([0.0, theta1_fin, theta2_fin]))
        wi, wf = self.w_in, self.w_fin
        self.A = np.array([[1, wi, wi**2, wi**3], [1, wf, wf**2, wf**3], [0, 1, 2 * wi, 3 * wi**2],
                           [0, 1, 2 * wf, 3 * wf**2]], float)
        self.w = np.linspace(wi, wf, n_w)  # n_w odd: the midpoint is a sample

    def u_fin(self, theta0_fin):
        return uvw_eq25(self.a, np.array([theta0_fin, *self.j_fin]))[0]

    def coefficients(self, theta0_fin, b4):
        """b_0..b_4 (Eq. 28) meeting Eq. 30a-d."""
        wi, wf = self.w_in, self.w_fin
        rhs = np.array([self.u_in - b4 * wi**4, self.u_fin(theta0_fin) - b4 * wf**4, -self.v_in - 4 * b4 * wi**3,
                        -self.v_fin - 4 * b4 * wf**3])
        return np.append(np.linalg.solve(self.A, rhs), b4)

    def h_of_b(self, b, w=None):
        """h(w) = (v - alpha1) / (2 alpha3) (Eq. 31), v = -du/dw (Eq. 29), for coefficients b_0..b_n."""
        w = self.w if w is None else w
        v = -sum(i * b[i] * w ** (i - 1) for i in range(1, len(b)))
        return (v - self.a[1]) / (2 * self.a[3])

    def h(self, theta0_fin, b4):
        return self.h_of_b(self.coefficients(theta0_fin, b4))

    def parts(self, theta0_fin):
        """(N, C): h = N + b4 C on the samples (h is affine in b4, Eq. 30 being linear)."""
        N = self.h(theta0_fin, 0.0)
        return N, self.h(theta0_fin, 1.0) - N

    def b4_window(self, theta0_fin, lo=-np.inf, hi=np.inf):
        """The b4 with |N + b4 C| < 1 at every sample: each sample bounds b4 on one side or both."""
        N, C = self.parts(theta0_fin)
        flat = np.abs(C) < 1e-13
        if np.any(np.abs(N[flat]) >= 1):
            return None
        c, n = C[~flat], N[~flat]
        a1, a2 = (-1 - n) / c, (1 - n) / c
        L = max(lo, np.max(np.minimum(a1, a2)))
        U = min(hi, np.min(np.maximum(a1, a2)))
        return (L, U) if L < U else None

    def reachable(self, lo=-np.inf, hi=np.inf, step=0.02 * DEG):
        """Ends of the reachable theta0_fin: a grid over the single-segment bound, then bisection at the edges."""
        a = self.a
        dw = self.w_fin - self.w_in
        xc = (self.u_in - a[1] * dw - self.u_fin(0.0)) / a[0]  # docs/theory.md Sec. 3: u_fin - u_in = -int v dw, |h| <= 1
        half = 2 * a[3] * abs(dw) / a[0]
        xs = np.arange(xc - half, xc + half, step)
        ok = np.array([self.b4_window(x, lo, hi) is not None for x in xs])
        idx = np.flatnonzero(ok)
        assert idx.size and ok[idx[0]: idx[-1] + 1].all(), "the reachable set must be one interval"

        def edge(inside, outside):
            for _ in range(60):
                mid = 0.5 * (inside + outside)
                if self.b4_window(mid, lo, hi) is not None:
                    inside = mid
                else:
                    outside = mid
            return inside

        return edge(xs[idx[0]], xs[idx[0]] - step), edge(xs[idx[-1]], xs[idx[-1]] + step), (xc - half, xc + half)


@pytest.fixture(scope="module")
def ref(params):
    return Reference(params, THETA_IN, THETA_FIN[1], THETA_FIN[2])


@pytest.fixture(scope="module")
def ref_brute(ref):
    return ref.reachable(-100.0, 100.0)


# ---- reachable attitudes -----------------------------------------------------------------------


def test_reference_reproduces_the_planner_h(params, ref, paper_plan):
    # the reference is the paper's construction; the quartic's coefficients agree with the plan's b
    np.testing.assert_allclose(ref.coefficients(THETA_FIN[0], 1.0), paper_plan.b, rtol=1e-9, atol=1e-9)
    h = ref.h(THETA_FIN[0], 1.0)
    assert h[0] == pytest.approx(np.cos(5 * DEG), abs=1e-12) and h[-1] == pytest.approx(np.cos(10 * DEG), abs=1e-12)


def test_reachable_interval_matches_brute_force(params, ref_brute):
    lo, hi, (blo, bhi) = ref_brute
    R = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2])  # b4 in (-100, 100)
    assert R.lo == pytest.approx(lo, abs=1e-7) and R.hi == pytest.approx(hi, abs=1e-7)
    assert R.bound_lo == pytest.approx(blo, abs=1e-12) and R.bound_hi == pytest.approx(bhi, abs=1e-12)
    assert blo < R.lo < R.hi < bhi
    # the ends: a b4 that reaches them, just inside; both ends are set by h(w_mid) = +-1 here (b4 has no
    # influence at the middle of the path, where the b4 term of Eq. 30's solution vanishes)
    w_mid = 0.5 * (THETA_IN[1] + THETA_FIN[1])
    for end, kind in ((R.at_lo, "h=+1"), (R.at_hi, "h=-1")):
        assert end.lower.kind == kind and end.upper.kind == kind
        assert end.lower.w == pytest.approx(w_mid, abs=1e-12)
        assert -100 < end.b4 < 100
    ref = Reference(params, THETA_IN, THETA_FIN[1], THETA_FIN[2])
    assert np.max(np.abs(ref.h(R.at_lo.theta0 + 1e-6, R.at_lo.b4))) < 1
    assert np.max(np.abs(ref.h(R.at_hi.theta0 - 1e-6, R.at_hi.b4))) < 1
    # the end points themselves are limits: just outside nothing is feasible
    assert ref.b4_window(R.lo - 1e-6, -100, 100) is None and ref.b4_window(R.hi + 1e-6, -100, 100) is None


def test_reachable_interval_with_b4_bounds_active(params):
    # tight bounds on b4 move the low end inward, and the bound is then reported active there
    ref = Reference(params, THETA_IN, THETA_FIN[1], THETA_FIN[2])
    lo, hi, _ = ref.reachable(5.0, 6.0, step=0.05 * DEG)
    R = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], b4_bounds=(5.0, 6.0))
    assert R.lo == pytest.approx(lo, abs=1e-7) and R.hi == pytest.approx(hi, abs=1e-7)
    assert "b4_min" in (R.at_lo.lower.kind, R.at_lo.upper.kind)
    assert np.isnan(R.at_lo.lower.w if R.at_lo.lower.kind == "b4_min" else R.at_lo.upper.w)
    # and b4 in (500, 600) reaches nothing
    assert ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], b4_bounds=(500, 600)) is None


def test_unbounded_b4(params):
    R = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], b4_bounds=None)
    R2 = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], b4_bounds=(-np.inf, np.inf))
    assert (R.lo, R.hi) == (R2.lo, R2.hi)


@pytest.mark.parametrize("theta0_deg", [-45.0, -80.0, -50.5, -43.2])
def test_b4_interval_matches_brute_force(params, ref, theta0_deg):
    x = theta0_deg * DEG
    goal = np.array([x, THETA_FIN[1], THETA_FIN[2]])
    iv = ffplan.b4_interval(params, THETA_IN, goal)
    L, U = ref.b4_window(x)
    assert iv.lo == pytest.approx(L, rel=1e-5, abs=1e-6) and iv.hi == pytest.approx(U, rel=1e-5, abs=1e-6)
    assert iv.contains(0.5 * (L + U)) and not iv.contains(L - 1e-3 * (U - L)) and not iv.contains(U + 1e-3 * (U - L))
    # the active constraint at each end: where |h| reaches 1 for b4 at that end
    for b, act in ((iv.lo, iv.at_lo), (iv.hi, iv.at_hi)):
        h = ref.h(x, b)
        k = int(np.argmax(np.abs(h)))
        assert abs(h[k]) == pytest.approx(1.0, abs=1e-6)
        assert act.kind == ("h=+1" if h[k] > 0 else "h=-1")
        assert act.w == pytest.approx(ref.w[k], abs=2e-3)
    # with bounds that cut the interval, the bounds are the ends
    bounded = ffplan.b4_interval(params, THETA_IN, goal, b4_bounds=(L + 0.25 * (U - L), np.inf))
    assert bounded.lo == L + 0.25 * (U - L) and bounded.at_lo.kind == "b4_min"
    assert bounded.hi == pytest.approx(U, rel=1e-5, abs=1e-6)


def test_paper_example_goal_b4_interval(params, ref):
    # Section IV states b4 in (-108, 0) U (0, 110) for theta0_fin = -45 deg; the exact set, recomputed here by
    # brute force, is one interval that contains 0 (b4 = 0 is a valid cubic u(w))
    iv = ffplan.b4_interval(params, THETA_IN, THETA_FIN)
    L, U = ref.b4_window(THETA_FIN[0])
    assert iv.contains(0.0) and np.max(np.abs(ref.h(THETA_FIN[0], 0.0))) < 1
    assert (round(L), round(U)) == (round(iv.lo), round(iv.hi)) == (-109, 110)
    assert ffplan.b4_interval(params, THETA_IN, [-100 * DEG, THETA_FIN[1], THETA_FIN[2]]) is None


def test_affine_h_matches_the_reference(params, ref):
    A = ffplan.affine_h(params, THETA_IN, THETA_FIN[1], THETA_FIN[2])
    s = (ref.w - ref.w_in) / (ref.w_fin - ref.w_in)
    for x, b in ((0.0, 0.0), (-0.7, 3.0), (-1.2, -40.0)):
        np.testing.assert_allclose(A(s, x, b), ref.h(x, b), atol=1e-9)
    np.testing.assert_allclose(A.alpha, alpha_eq22(params), rtol=1e-14)


def test_higher_degree_reaches_further(params):
    R4 = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], degree=4)
    R5 = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], degree=5)
    R7 = ffplan.reachable_attitudes(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], degree=7)
    assert R5.hi - R5.lo > R4.hi - R4.lo + 5 * DEG  # degree 5 is wider than degree 4
    assert R5.lo <= R4.lo + 1e-9 and R5.hi >= R4.hi
    assert R7.lo <= R5.lo + 1e-9 and R7.hi >= R5.hi - 1e-9
    assert R4.bound_lo == R5.bound_lo == R7.bound_lo and R7.hi < R7.bound_hi  # never past the physical bound
    # inside the degree-5 interval but beyond the quartic's: a degree-5 plan exists, and its h (from its own
    # coefficients, Eq. 29 and 31 written out) stays inside (-1, 1); the quartic cannot
    x = R4.hi + 0.5 * (R5.hi - R4.hi)
    goal = np.array([x, THETA_FIN[1], THETA_FIN[2]])
    pl = ffplan.plan(params, THETA_IN, goal, T, b4=None, degree=5)
    assert pl.degree == 5 and pl.b.shape == (6,) and pl.shape.shape == (2,)
    ref = Reference(params, THETA_IN, THETA_FIN[1], THETA_FIN[2])
    h = ref.h_of_b(pl.b)
    assert np.max(np.abs(h)) < 1 and 1 - np.max(np.abs(h)) == pytest.approx(pl.margin, abs=1e-6)
    u = lambda w: sum(c * w**i for i, c in enumerate(pl.b))  # noqa: E731
    assert u(ref.w_fin) == pytest.approx(ref.u_fin(x), abs=1e-8)  # Eq. 30b
    assert ref.b4_window(x) is None
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, THETA_IN, goal, T, b4=None, degree=4)
    assert ei.value.code == "Unreachable"
    # past the physical bound no degree helps
    beyond = np.array([R5.bound_hi + 0.5 * DEG, THETA_FIN[1], THETA_FIN[2]])
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, THETA_IN, beyond, T, b4=None, degree=8)
    assert ei.value.code == "Unreachable"


# ---- maximum margin ----------------------------------------------------------------------------


@pytest.mark.parametrize("theta0_deg", [-160.0, -104.0, -174.0])
def test_max_margin_is_not_worse_than_any_b4_on_a_grid(params, theta0_deg):
    ref = Reference(params, THETA_IN2, *JOINTS2, n_w=2001)
    x = theta0_deg * DEG
    goal = np.array([x, *JOINTS2])
    L, U = ref.b4_window(x)
    N, C = ref.parts(x)
    grid = np.linspace(L, U, 2001)[1:-1]
    margins = 1 - np.max(np.abs(N[None, :] + grid[:, None] * C[None, :]), axis=1)
    pl = ffplan.plan(params, THETA_IN2, goal, T, b4=None)
    assert pl.margin >= margins.max() - 1e-6  # sampled peaks of |h| are low by O(1e-7): margins a bit optimistic
    assert pl.margin == pytest.approx(1 - np.max(np.abs(ref.h(x, pl.b4))), abs=1e-7)
    b4, margin = ffplan.max_margin_b4(params, THETA_IN2, goal)
    assert b4 == pl.b4 and margin == pytest.approx(pl.margin, abs=1e-12)
    # degree 6: the core maximises a weighted margin there (|h| <= 1 - (1 - t) 4 s (1 - s), so that the fixed end
    # values never limit it), not the plain one; the plan is feasible and its reported margin is its own
    pl6 = ffplan.plan(params, THETA_IN2, goal, T, b4=None, degree=6)
    shape, m6 = ffplan.max_margin_shape(params, THETA_IN2, goal, degree=6)
    np.testing.assert_array_equal(shape, pl6.shape)
    h6 = ref.h_of_b(pl6.b)
    assert 1 - np.max(np.abs(h6)) == pytest.approx(pl6.margin, abs=1e-6)


def test_max_margin_respects_b4_bounds(params):
    goal = np.array([-160 * DEG, *JOINTS2])
    ref = Reference(params, THETA_IN2, *JOINTS2)
    L, U = ref.b4_window(goal[0])
    lo, hi = L + 0.8 * (U - L), L + 0.9 * (U - L)  # away from the unconstrained optimum
    b_free, m_free = ffplan.max_margin_b4(params, THETA_IN2, goal)
    assert not lo < b_free < hi
    b4, m = ffplan.max_margin_b4(params, THETA_IN2, goal, b4_bounds=(lo, hi))
    assert lo <= b4 <= hi and m == pytest.approx(1 - np.max(np.abs(ref.h(goal[0], b4))), abs=1e-7)
    grid = np.linspace(lo, hi, 41)
    # (sampling h on 4001 points misses its true peak by ~4e-8 here: the sampled margins are a little optimistic)
    assert m >= max(1 - np.max(np.abs(ref.h(goal[0], b))) for b in grid) - 1e-6
    assert m < m_free


def test_plan_with_shape_and_degree(params, paper_plan):
    # degree 5 with b4 only: (b4, 0) gives the same u(w) as the quartic
    p5 = ffplan.plan(params, THETA_IN, THETA_FIN, T, b4=1.0, degree=5)
    np.testing.assert_allclose(p5.shape, [1.0, 0.0])
    np.testing.assert_allclose(p5.b[:5], paper_plan.b, rtol=1e-9, atol=1e-9)
    assert abs(p5.b[5]) < 1e-9 and p5.margin == pytest.approx(paper_plan.margin, abs=1e-12)
    # an explicit shape: Eq. 30 still holds (end values and slopes of u), checked with numpy
    p6 = ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=6, shape=[1.0, 2.0, -3.0])
    np.testing.assert_array_equal(p6.shape, [1.0, 2.0, -3.0])
    assert p6.b4 == 1.0 and p6.b.shape == (7,)
    a = alpha_eq22(params)
    wi, wf = THETA_IN[1], THETA_FIN[1]
    u = np.polynomial.Polynomial(p6.b)
    ui, vi, _ = uvw_eq25(a, THETA_IN)
    uf, vf, _ = uvw_eq25(a, THETA_FIN)
    np.testing.assert_allclose([u(wi), u(wf), -u.deriv()(wi), -u.deriv()(wf)], [ui, uf, vi, vf], atol=1e-8)
    end = p6.sample(T).theta
    np.testing.assert_allclose(end, THETA_FIN, atol=1e-9)
    assert ffplan.plan(params, THETA_IN, THETA_FIN, T, b4=1.0, shape=[1.0]).b4 == 1.0  # consistent b4 is accepted


# ---- forward simulation ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sim_exact(params, paper_plan):
    return ffplan.simulate(params, paper_plan)


def test_simulation_with_the_planning_model_tracks_the_plan(params, paper_plan, sim_exact):
    s = sim_exact
    assert s.t.shape == (501,) and s.theta.shape == (501, 3) and s.theta_full.shape == (501, 3)
    assert s.theta_plan.shape == (501, 3) and s.tau.shape == (501, 2) and s.cm_full.shape == (501, 2)
    assert s.t[0] == 0 and s.t[-1] == pytest.approx(T)
    assert s.max_tracking_error < 1e-7 and s.final_attitude_error < 1e-7
    assert s.max_tracking_error_full < 1e-7 and s.final_attitude_error_full < 1e-7
    assert s.max_model_difference < 1e-7 and s.max_cm_drift < 1e-9 and s.steps > 10 and s.steps_full > 10
    np.testing.assert_allclose(s.theta[-1], THETA_FIN, atol=1e-7)
    # the recorded plan and torques are the plan's
    tr = paper_plan.sample(s.t)
    np.testing.assert_allclose(s.theta_plan, tr.theta, atol=1e-12)
    np.testing.assert_allclose(s.tau, tr.tau, atol=1e-12)
    np.testing.assert_allclose(np.max(np.abs(s.theta - s.theta_plan)), s.max_tracking_error, rtol=0.5, atol=1e-8)


def with_scaled(p, group, i, factor):
    d = {g: getattr(p, g).copy() for g in ("m", "I", "l", "r")}
    d[group][i] *= factor
    return ffplan.SystemParams(**d)


def test_spacecraft_inertia_error_scales_the_attitude_change(params, paper_plan):
    # CM mount: the only moment on the spacecraft is -tau_1, so I0 theta0_ddot = -tau_1 whatever the arm does;
    # with the same torques and I0 * 1.1 the attitude change is the planned one divided by 1.1
    s = ffplan.simulate(params, paper_plan, true_params=with_scaled(params, "I", 0, 1.1))
    expect = abs(THETA_FIN[0] - THETA_IN[0]) * (1 - 1 / 1.1)
    assert s.final_attitude_error == pytest.approx(expect, abs=1e-6)
    assert s.final_attitude_error_full == pytest.approx(expect, abs=1e-6)
    assert s.max_model_difference < 1e-6  # the two models agree on the mis-modelled system too
    s2 = ffplan.simulate(params, paper_plan, true_params=with_scaled(params, "I", 0, 1.1), full_model=False, n_out=11)
    assert s2.t.shape == (11,) and s2.theta_full.shape == (0, 3) and s2.max_model_difference is None and s2.max_cm_drift is None
    assert s2.final_attitude_error == pytest.approx(expect, abs=1e-6)


def test_sensitivity_records(params, paper_plan):
    recs = ffplan.sensitivity(params, paper_plan)
    assert len(recs) == 24 and [r.name for r in recs[::6]] == ["m0", "I0", "m2", "I2"]
    assert [r.fraction for r in recs[:6]] == [-0.1, -0.05, -0.01, 0.01, 0.05, 0.1]
    dtheta0 = abs(THETA_FIN[0] - THETA_IN[0])
    for r in recs:
        if r.name == "I0":
            # I0 theta0_ddot = -tau_1 (CM mount), and the arm's absolute motion does not depend on theta0 or I0,
            # so the joint error q1 = theta1 - theta0 is the attitude error and q2 is exact
            assert r.final_attitude_error == pytest.approx(dtheta0 * abs(r.fraction) / (1 + r.fraction), abs=1e-6)
            assert r.final_joint_error == pytest.approx(r.final_attitude_error, abs=1e-6)
        else:
            assert r.final_attitude_error < 1e-6  # the attitude depends on tau_1 and I0 only
            assert r.final_joint_error > 1e-5  # but the arm misses its goal
    one = ffplan.sensitivity(params, paper_plan, fractions=[0.02], names=["I1"])
    assert len(one) == 1 and one[0].name == "I1" and one[0].final_joint_error > 0
