"""The paper's example through Python, checked against independent computations.

Independent references written out here: the Appendix A formulas (numpy), a first-principles
angular momentum of the three bodies about the system CM, an RK4 integration of Eq. 4, and
the Euler-Lagrange equations of the reduced kinetic energy (finite differences).
"""
import numpy as np
import pytest

import ffplan
from conftest import DEG, T, THETA_FIN, THETA_IN, alpha_eq22, appendix_a

# ---- Appendix A written out (independent of the C++ code) ----------------------------------


def D_absolute(p, theta):
    """(D_0, D_1, D_2) of Eq. 4: Appendix A with relative angles replaced by absolute ones."""
    a = appendix_a(p)
    th = np.atleast_2d(theta)
    q1 = th[:, 1] - th[:, 0]
    q2 = th[:, 2] - th[:, 1]
    d01, d02, d12 = a["k01"] * np.cos(q1), a["k02"] * np.cos(q1 + q2), a["k12"] * np.cos(q2)
    D0 = a["d00"] + d01 + d02
    D1 = d01 + a["d11"] + d12
    D2 = d02 + d12 + a["d22"]
    return np.stack([D0, D1, D2], axis=1)


def H_appendix(p, q):
    """Eq. A2 written out."""
    a = appendix_a(p)
    q = np.asarray(q, float)
    d01, d02, d12 = a["k01"] * np.cos(q[0]), a["k02"] * np.cos(q[0] + q[1]), a["k12"] * np.cos(q[1])
    D1 = d01 + a["d11"] + d12
    D2 = d02 + d12 + a["d22"]
    D = a["d00"] + d01 + d02 + D1 + D2
    h11 = a["d11"] + 2 * d12 + a["d22"] - (D1 + D2) ** 2 / D
    h12 = d12 + a["d22"] - D2 * (D1 + D2) / D
    h22 = a["d22"] - D2**2 / D
    return np.array([[h11, h12], [h12, h22]])


def momentum_first_principles(p, theta, theta_dot):
    """Sum of m_i (c_i x c_i_dot) + I_i theta_i_dot, CM positions about the system CM (Fig. 1 geometry)."""
    m, I, l, r = p.m, p.I, p.l, p.r
    th, thd = np.atleast_2d(theta), np.atleast_2d(theta_dot)
    e = [np.stack([np.cos(th[:, j]), np.sin(th[:, j])], 1) for j in range(3)]
    ed = [thd[:, j : j + 1] * np.stack([-np.sin(th[:, j]), np.cos(th[:, j])], 1) for j in range(3)]
    a1, a1d = r[0] * e[0] + l[1] * e[1], r[0] * ed[0] + l[1] * ed[1]
    a2 = a1 + r[1] * e[1] + l[2] * e[2]
    a2d = a1d + r[1] * ed[1] + l[2] * ed[2]
    M = m.sum()
    c0 = -(m[1] * a1 + m[2] * a2) / M
    c0d = -(m[1] * a1d + m[2] * a2d) / M
    pos = [c0, c0 + a1, c0 + a2]
    vel = [c0d, c0d + a1d, c0d + a2d]
    cm = sum(m[i] * pos[i] for i in range(3)) / M
    assert np.allclose(cm, 0.0, atol=1e-14)
    cross = lambda x, y: x[:, 0] * y[:, 1] - x[:, 1] * y[:, 0]  # noqa: E731
    return sum(m[i] * cross(pos[i], vel[i]) + I[i] * thd[:, i] for i in range(3))


# ---- the example's numbers -------------------------------------------------------------------


def test_h_at_the_end_points_is_cos_of_the_relative_angles(paper_plan):
    # h = cos(theta1 - theta2): 40 - 45 = -5 deg at the start, 60 - 70 = -10 deg at the goal (paper: 0.996, 0.984).
    assert paper_plan.h_in == pytest.approx(np.cos(5 * DEG), abs=1e-12)
    assert paper_plan.h_fin == pytest.approx(np.cos(10 * DEG), abs=1e-12)
    assert abs(paper_plan.h_in - 0.996) < 1e-3 and abs(paper_plan.h_fin - 0.984) < 1e-3  # the printed values


def test_plan_properties(paper_plan):
    assert paper_plan.T == T and paper_plan.b4 == 1.0 and paper_plan.degree == 4
    assert paper_plan.b.shape == (5,) and paper_plan.b[4] == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_array_equal(paper_plan.theta_in, THETA_IN)
    np.testing.assert_array_equal(paper_plan.theta_fin, THETA_FIN)
    assert paper_plan.branch == 1 and paper_plan.turns == 0
    assert -1 < paper_plan.h_min <= paper_plan.h_max < 1
    assert paper_plan.margin == pytest.approx(1 - max(abs(paper_plan.h_min), abs(paper_plan.h_max)))
    assert "Plan(" in repr(paper_plan)


def test_b_coefficients_meet_the_end_conditions_of_eq_30(params, paper_plan):
    # u(w) = sum b_i w^i must give u and v = -du/dw of Eq. 25 at both ends; Eq. 25 written out here.
    a0, a1, a2, a3 = alpha_eq22(params)

    def uvw(th):
        return (a0 * th[0] + a2 * th[2] - a3 * np.sin(th[1] - th[2]), a1 + 2 * a3 * np.cos(th[1] - th[2]), th[1])

    b = paper_plan.b
    u = np.polynomial.Polynomial(b)
    for th in (THETA_IN, THETA_FIN):
        u_ref, v_ref, w = uvw(th)
        assert u(w) == pytest.approx(u_ref, rel=1e-11)
        assert -u.deriv()(w) == pytest.approx(v_ref, rel=1e-11)
    # and the h range is that of h(w) = (v - alpha1) / (2 alpha3) on a dense grid of [w_in, w_fin]
    w = np.linspace(THETA_IN[1], THETA_FIN[1], 20001)
    h = (-u.deriv()(w) - a1) / (2 * a3)
    assert paper_plan.h_min == pytest.approx(h.min(), abs=1e-7)
    assert paper_plan.h_max == pytest.approx(h.max(), abs=1e-7)
    np.testing.assert_allclose(ffplan.cm_coefficients(params), [a0, a1, a2, a3], rtol=1e-14)


def test_boundary_values_rest_to_rest(paper_plan):
    s = paper_plan.sample(np.array([0.0, T]))
    np.testing.assert_allclose(s.theta[0], THETA_IN, atol=1e-12)
    np.testing.assert_allclose(s.theta[1], THETA_FIN, atol=1e-10)
    for key in ("theta_dot", "theta_ddot", "q_dot", "q_ddot", "tau"):
        np.testing.assert_allclose(s[key], 0.0, atol=1e-10, err_msg=key)
    np.testing.assert_allclose(s.q[0], [30 * DEG, 5 * DEG], atol=1e-12)
    np.testing.assert_allclose(s.q[1], [105 * DEG, 10 * DEG], atol=1e-10)
    # before and after the maneuver the system rests at the end configurations
    out = paper_plan.sample(np.array([-1.0, T + 5.0]))
    np.testing.assert_allclose(out.theta, s.theta, atol=1e-12)


def test_sample_shapes_scalar_and_vector(paper_plan):
    tr = paper_plan.sample(np.linspace(0, T, 7))
    shapes = {"t": (7,), "theta": (7, 3), "theta_dot": (7, 3), "theta_ddot": (7, 3), "q": (7, 2), "q_dot": (7, 2),
              "q_ddot": (7, 2), "tau": (7, 2), "u": (7,), "v": (7,), "w": (7,), "h": (7,)}
    assert list(tr) == list(shapes) and len(tr) == len(shapes) and "tau" in tr and "nope" not in tr
    for k, sh in shapes.items():
        assert getattr(tr, k).shape == sh and tr[k].shape == sh and tr.as_dict()[k].shape == sh
    one = paper_plan.sample(3.7)
    assert one.theta.shape == (3,) and one.t.shape == () and float(one.t) == 3.7
    np.testing.assert_allclose(one.theta, paper_plan.sample([3.7]).theta[0], rtol=0, atol=0)
    with pytest.raises(KeyError):
        tr["nope"]


def test_relative_angles_and_h_are_consistent(paper_plan):
    tr = paper_plan.sample(np.linspace(0, T, 301))
    np.testing.assert_allclose(tr.q[:, 0], tr.theta[:, 1] - tr.theta[:, 0], atol=1e-13)
    np.testing.assert_allclose(tr.q[:, 1], tr.theta[:, 2] - tr.theta[:, 1], atol=1e-13)
    np.testing.assert_allclose(tr.h, np.cos(tr.theta[:, 1] - tr.theta[:, 2]), atol=1e-12)
    np.testing.assert_allclose(tr.w, tr.theta[:, 1], atol=0)
    # rates are the time derivatives of the angles (central differences on a fine grid)
    t = np.linspace(1.0, 9.0, 81)
    dt = 1e-5
    fd = (paper_plan.sample(t + dt).theta - paper_plan.sample(t - dt).theta) / (2 * dt)
    np.testing.assert_allclose(paper_plan.sample(t).theta_dot, fd, atol=1e-7)
    fdd = (paper_plan.sample(t + dt).theta_dot - paper_plan.sample(t - dt).theta_dot) / (2 * dt)
    np.testing.assert_allclose(paper_plan.sample(t).theta_ddot, fdd, atol=1e-6)


def test_zero_angular_momentum_along_the_plan(params, paper_plan):
    tr = paper_plan.sample(np.linspace(0, T, 401))
    scale = np.abs(D_absolute(params, tr.theta) * tr.theta_dot).sum(axis=1).max()
    assert scale > 1.0  # the bodies do move: the check below can fail
    L_core = ffplan.angular_momentum(params, tr.theta, tr.theta_dot)
    L_appendix = (D_absolute(params, tr.theta) * tr.theta_dot).sum(axis=1)
    L_first = momentum_first_principles(params, tr.theta, tr.theta_dot)
    assert np.abs(L_core).max() < 1e-12 * scale
    assert np.abs(L_appendix).max() < 1e-12 * scale
    assert np.abs(L_first).max() < 1e-12 * scale
    # a perturbed rate gives the momentum the two independent formulas agree on
    thd = tr.theta_dot + np.array([0.1, -0.2, 0.3])
    L1 = ffplan.angular_momentum(params, tr.theta, thd)
    np.testing.assert_allclose(L1, momentum_first_principles(params, tr.theta, thd), rtol=1e-12, atol=1e-13)
    assert np.abs(L1).min() > 1e-3


def test_pfaffian_and_d_terms_match_appendix_a(params):
    rng = np.random.default_rng(7)
    th = rng.uniform(-np.pi, np.pi, (50, 3))
    np.testing.assert_allclose(ffplan.pfaffian(params, th), D_absolute(params, th), rtol=1e-13)
    np.testing.assert_allclose(ffplan.pfaffian(params, th[0]), D_absolute(params, th[0])[0], rtol=1e-13)
    # with r0 != 0 every coupling of Eq. 6 is present
    p2 = ffplan.SystemParams(m=(40, 4, 3), I=(1.667, 0.333, 0.25), l=(0.5, 0.5, 0.5), r=(0.5, 0.5, 0.5))
    np.testing.assert_allclose(ffplan.pfaffian(p2, th), D_absolute(p2, th), rtol=1e-13)
    q = th[:, 1:] - th[:, :2]
    d, Dj, D = ffplan.d_terms(p2, q)
    assert d.shape == (50, 3, 3) and Dj.shape == (50, 3) and D.shape == (50,)
    np.testing.assert_allclose(Dj, D_absolute(p2, th), rtol=1e-13)
    np.testing.assert_allclose(D, D_absolute(p2, th).sum(1), rtol=1e-13)
    np.testing.assert_allclose(d, np.transpose(d, (0, 2, 1)), rtol=0)


def test_reduced_inertia_matches_eq_a2(params):
    rng = np.random.default_rng(3)
    for q in rng.uniform(-3, 3, (20, 2)):
        np.testing.assert_allclose(ffplan.reduced_inertia(params, q), H_appendix(params, q), rtol=1e-13)
    qs = rng.uniform(-3, 3, (5, 2))
    assert ffplan.reduced_inertia(params, qs).shape == (5, 2, 2)


def test_torques_satisfy_euler_lagrange_of_the_reduced_energy(params, paper_plan):
    # tau = d/dt(H q_dot) - 1/2 q_dot^T dH/dq q_dot with H of Eq. A2 (numpy), by finite differences.
    t = np.linspace(0.5, 9.5, 37)
    dt, dq = 1e-5, 1e-6
    tr = paper_plan.sample(t)
    trp, trm = paper_plan.sample(t + dt), paper_plan.sample(t - dt)
    for i in range(len(t)):
        Hq = lambda s, k: H_appendix(params, s.q[k]) @ s.q_dot[k]  # noqa: E731
        ddt = (Hq(trp, i) - Hq(trm, i)) / (2 * dt)
        grad = np.empty(2)
        for j in range(2):
            e = np.zeros(2)
            e[j] = dq
            dH = (H_appendix(params, tr.q[i] + e) - H_appendix(params, tr.q[i] - e)) / (2 * dq)
            grad[j] = 0.5 * tr.q_dot[i] @ dH @ tr.q_dot[i]
        np.testing.assert_allclose(tr.tau[i], ddt - grad, atol=2e-6 * max(1.0, np.abs(tr.tau).max()))
    # and the torque call matches the trajectory's torques
    np.testing.assert_allclose(ffplan.joint_torques(params, tr.q, tr.q_dot, tr.q_ddot), tr.tau, rtol=1e-13, atol=1e-14)
    C = ffplan.coriolis(params, tr.q, tr.q_dot)
    H = ffplan.reduced_inertia(params, tr.q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", H, tr.q_ddot) + np.einsum("nij,nj->ni", C, tr.q_dot), tr.tau,
                               rtol=1e-12, atol=1e-13)


def test_attitude_by_independent_rk4_of_eq_4(params, paper_plan):
    # theta0_dot = -(D1 theta1_dot + D2 theta2_dot) / D0, D_j from Appendix A, along the plan's theta1, theta2.
    n = 2000
    h = T / n
    tt = np.linspace(0, T, 2 * n + 1)  # steps and half steps
    s = paper_plan.sample(tt)

    def f(k, th0):
        th = np.array([th0, s.theta[k, 1], s.theta[k, 2]])
        D = D_absolute(params, th)[0]
        return -(D[1] * s.theta_dot[k, 1] + D[2] * s.theta_dot[k, 2]) / D[0]

    y = THETA_IN[0]
    err = 0.0
    for i in range(n):
        k = 2 * i
        k1 = f(k, y)
        k2 = f(k + 1, y + h / 2 * k1)
        k3 = f(k + 1, y + h / 2 * k2)
        k4 = f(k + 2, y + h * k3)
        y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        err = max(err, abs(y - s.theta[k + 2, 0]))
    assert err < 1e-8
    assert y == pytest.approx(THETA_FIN[0], abs=1e-8)


def test_cvode_agrees_and_detects_a_wrong_model(params, paper_plan):
    chk = ffplan.verify_attitude(params, paper_plan)
    assert chk.max_error < 1e-7 and chk.final_error < 1e-7
    assert chk.final_error <= chk.max_error
    assert chk.theta0_final == pytest.approx(THETA_FIN[0], abs=1e-7)
    assert chk.steps > 10 and chk.rhs_evals >= chk.steps
    tight = ffplan.verify_attitude(params, paper_plan, rtol=1e-12, atol=1e-14)
    assert tight.max_error < 1e-9
    loose = ffplan.verify_attitude(params, paper_plan, rtol=1e-4, atol=1e-6)
    assert loose.steps < tight.steps
    # the plan alone is enough, and the goal is checked too
    alone = ffplan.verify_attitude(paper_plan)
    assert alone.max_error == chk.max_error and alone.goal_error < 1e-7 and alone.joint_goal_error < 1e-12
    # params other than the plan's are refused (a model mismatch is simulate(true_params=...)'s question)
    other = ffplan.SystemParams(m=(40, 4, 6), I=(1.667, 0.333, 0.25), l=(0.5, 0.5, 0.5), r=(0, 0.5, 0.5))
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.verify_attitude(other, paper_plan)
    assert ei.value.code == ffplan.ErrorCode.ParamsMismatch and ei.value.category == ffplan.ErrorCategory.Input
    assert "AttitudeCheck(" in repr(chk)


def test_peaks_are_the_maxima_of_the_samples(paper_plan):
    pk = paper_plan.peaks(2001)
    tr = paper_plan.sample(np.linspace(0, T, 2001))
    np.testing.assert_allclose(pk.tau, np.abs(tr.tau).max(0), rtol=1e-12)
    np.testing.assert_allclose(pk.q_dot, np.abs(tr.q_dot).max(0), rtol=1e-12)
    assert pk.theta0_dot == pytest.approx(np.abs(tr.theta_dot[:, 0]).max(), rel=1e-12)


def test_transform_forward_inverse(params):
    a = appendix_a(params)
    rng = np.random.default_rng(11)
    th = rng.uniform(-2, 2, (30, 3))
    u, v, w = ffplan.transform_forward(params, th)
    d = th[:, 1] - th[:, 2]
    np.testing.assert_allclose(u, a["d00"] * th[:, 0] + a["d22"] * th[:, 2] - a["k12"] * np.sin(d), rtol=1e-13)  # Eq. 25a
    np.testing.assert_allclose(v, a["d11"] + 2 * a["k12"] * np.cos(d), rtol=1e-13)  # Eq. 25b
    np.testing.assert_array_equal(w, th[:, 1])
    for i in range(len(th)):
        dd = th[i, 2] - th[i, 1]
        sign = 1 if np.sin(dd) >= 0 else -1
        turns = int(np.floor(dd / (2 * np.pi) + 0.5))
        back = ffplan.transform_inverse(params, u[i], v[i], w[i], branch=sign, turns=turns)
        np.testing.assert_allclose(back, th[i], atol=1e-9)
    u1, v1, w1 = ffplan.transform_forward(params, th[0])
    assert isinstance(u1, float) and u1 == pytest.approx(u[0], rel=1e-15)
    assert ffplan.transform_inverse(params, u, v, w).shape == (30, 3)


def test_du_plus_v_dw_vanishes_along_the_plan(params, paper_plan):
    tr = paper_plan.sample(np.linspace(0, T, 4001))
    du, dw = np.gradient(tr.u, tr.t), np.gradient(tr.w, tr.t)
    assert np.abs(du + tr.v * dw).max() < 1e-4 * np.abs(du).max()
    assert np.abs(du).max() > 0.1


def test_spacecraft_rate_eq_3(params, paper_plan):
    tr = paper_plan.sample(np.linspace(0.2, 9.8, 25))
    np.testing.assert_allclose(ffplan.spacecraft_rate(params, tr.q, tr.q_dot), tr.theta_dot[:, 0], rtol=1e-10, atol=1e-13)


def test_vectorised_equals_pointwise(params):
    rng = np.random.default_rng(5)
    q, qd, qdd = rng.normal(size=(3, 8, 2))
    batch = ffplan.joint_torques(params, q, qd, qdd)
    for i in range(8):
        np.testing.assert_array_equal(batch[i], ffplan.joint_torques(params, q[i], qd[i], qdd[i]))
    # a single row broadcasts against a batch
    np.testing.assert_array_equal(ffplan.joint_torques(params, q[0], qd, qdd)[3], ffplan.joint_torques(params, q[0], qd[3], qdd[3]))
    # lists and integer arrays are accepted
    assert ffplan.pfaffian(params, [0, 1, 2]).dtype == np.float64
    assert ffplan.pfaffian(params, np.zeros((0, 3))).shape == (0, 3)


def test_system_params_api():
    p = ffplan.SystemParams(m=[40, 4, 3], I=(1.667, 0.333, 0.25), l=np.array([0.5, 0.5, 0.5]), r=(0, 0.5, 0.5))
    assert p == ffplan.SystemParams.paper_example()
    assert p != ffplan.SystemParams(m=[40, 4, 3.5], I=(1.667, 0.333, 0.25), l=(0.5, 0.5, 0.5), r=(0, 0.5, 0.5))
    np.testing.assert_array_equal(p.m, [40, 4, 3])
    np.testing.assert_array_equal(p.I, [1.667, 0.333, 0.25])
    np.testing.assert_array_equal(p.l, [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(p.r, [0, 0.5, 0.5])
    assert p.total_mass == 47
    assert repr(p) == "SystemParams(m=(40, 4, 3), I=(1.667, 0.333, 0.25), l=(0.5, 0.5, 0.5), r=(0, 0.5, 0.5))"
    q = eval(repr(p), {"SystemParams": ffplan.SystemParams})
    assert q == p and hash(q) == hash(p)
    import pickle

    assert pickle.loads(pickle.dumps(p)) == p
    with pytest.raises(AttributeError):
        p.m = (1, 2, 3)


def test_figure_positions_keep_the_system_cm_at_the_origin(params, paper_plan):
    from ffplan.figures import body_positions

    tr = paper_plan.sample(np.linspace(0, T, 51))
    pos = body_positions(params, tr.theta)
    m = params.m
    cm = (m[0] * pos["c0"] + m[1] * pos["c1"] + m[2] * pos["c2"]) / m.sum()
    np.testing.assert_allclose(cm, 0.0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(pos["j2"] - pos["j1"], axis=1), 1.0, rtol=1e-12)  # l1 + r1
    np.testing.assert_allclose(np.linalg.norm(pos["ee"] - pos["j2"], axis=1), 1.0, rtol=1e-12)  # l2 + r2
    assert np.ptp(pos["c0"][:, 0]) > 0.01  # the spacecraft CM moves
