"""ffplan's dynamics against Pinocchio, a second rigid-body library (skipped when `pin` is absent).

The planar robot of the paper (Fig. 1) is built in Pinocchio from its description alone: a
floating base PX -> PY -> RZ (zero-mass intermediate bodies) carrying the spacecraft (m0, I0 at
its CM); joint 1 (RZ) at r0 from the spacecraft CM along the body x-axis; link 1 with its CM at
l1 and joint 2 at l1 + r1 along its x-axis; link 2 with its CM at l2. Joint coordinates are the
relative angles q1, q2 (theta1 = theta0 + q1, theta2 = theta1 + q2). No gravity.

Checked, at random states of several parameter sets (r0 = 0 and r0 != 0) and along plans:
(a) the centroidal angular momentum (pin.computeCentroidalMomentum) equals Eq. 4, with the base
    velocity chosen so that the linear momentum is zero; Eq. 3 makes it zero;
(b) inverse dynamics (pin.rnea) with the base motion that keeps the system CM fixed and the
    angular momentum zero: the base forces/torque vanish and the joint torques equal Eq. 1;
(c) the joint-space inertia (pin.crba) condensed onto the joints under the momentum constraint
    (Schur complement) equals H(q) of Eq. A2; its translation-free part equals the d_ij of Eq. A1.
"""
import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

import ffplan  # noqa: E402
from conftest import T, THETA_FIN, THETA_IN  # noqa: E402
from pinocchio_model import (  # noqa: E402
    BASE, JOINTS, MOMENTUM_ROWS, _abs_from_rel, _cm_fixed_position, _solve_base, _theta_to_pin, build_model,
    cm_fixed_motion, free_floating_motion)

RTOL = 1e-9

def _rng_params(seed, r0):
    rng = np.random.default_rng(seed)
    m = rng.uniform([5.0, 0.5, 0.5], [200.0, 20.0, 20.0])
    inertia = rng.uniform([0.5, 0.01, 0.01], [50.0, 5.0, 5.0])
    length = rng.uniform(0.05, 2.0, 3)  # l0 plays no role in the model: any value
    r = rng.uniform(0.05, 2.0, 3)  # r2 (forearm CM to end effector) neither
    r[0] = r0
    return ffplan.SystemParams(m, inertia, length, r)


PARAM_SETS = {
    "paper": ffplan.SystemParams.paper_example(),
    "paper_r0": ffplan.SystemParams((40, 4, 3), (1.667, 0.333, 0.25), (0.5, 0.5, 0.5), (0.5, 0.5, 0.5)),
    "random1_cm": _rng_params(1, 0.0),
    "random2_cm": _rng_params(2, 0.0),
    "random3_r0": _rng_params(3, 0.83),
    "random4_r0": _rng_params(4, 1.7),
}


def force_scale(model, data, q, v, a):
    """Size of the terms RNEA sums (for an absolute tolerance on differences of them)."""
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return np.linalg.norm(M @ a) + np.linalg.norm(pin.nonLinearEffects(model, data, q, v)) + 1e-300


def random_states(seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        rot = rng.uniform(-np.pi, np.pi, 3)
        yield rot, rng.uniform(-2.0, 2.0, 2), rng.uniform(-5.0, 5.0, 2)


@pytest.fixture(params=list(PARAM_SETS), scope="module")
def robot(request):
    p = PARAM_SETS[request.param]
    model, data = build_model(p)
    return p, model, data


def test_model_mass_and_cm_match_the_description(robot):
    """Sanity of the Pinocchio model itself: total mass, and the CM of a stretched arm by hand."""
    p, model, data = robot
    m, length, r = np.asarray(p.m), np.asarray(p.l), np.asarray(p.r)
    assert pin.computeTotalMass(model) == pytest.approx(m.sum(), rel=1e-14)
    c = pin.centerOfMass(model, data, np.zeros(5))
    x_hand = (m[1] * (r[0] + length[1]) + m[2] * (r[0] + length[1] + r[1] + length[2])) / m.sum()
    assert np.allclose(c, [x_hand, 0.0, 0.0], rtol=1e-14, atol=1e-14)


# ---- (a) angular momentum about the system CM (Eq. 4) --------------------------------------


def test_centroidal_angular_momentum_equals_eq4(robot):
    p, model, data = robot
    rng = np.random.default_rng(11)
    for _ in range(40):
        rot = rng.uniform(-np.pi, np.pi, 3)
        rot_dot = rng.uniform(-2.0, 2.0, 3)
        q, v, _ = cm_fixed_motion(model, data, rot, rot_dot, np.zeros(3))
        hg = pin.computeCentroidalMomentum(model, data, q, v)
        assert np.allclose(hg.linear, 0.0, atol=1e-12 * np.abs(p.m).sum())  # system CM at rest
        theta, theta_dot = _abs_from_rel(rot), _abs_from_rel(rot_dot)
        L = ffplan.angular_momentum(p, theta, theta_dot)
        scale = np.abs(ffplan.pfaffian(p, theta)) @ np.abs(theta_dot)
        assert abs(hg.angular[2] - L) <= RTOL * scale, (hg.angular[2], L)
        assert np.allclose(hg.angular[:2], 0.0, atol=1e-12 * scale)  # planar


def test_spacecraft_rate_eq3_zeroes_the_centroidal_momentum(robot):
    p, model, data = robot
    for rot, qj_dot, _ in random_states(12, 40):
        q, v, _ = free_floating_motion(model, data, rot, qj_dot, np.zeros(2))
        # Pinocchio's theta0_dot from zero linear + angular momentum vs Eq. 3
        th0_dot = ffplan.spacecraft_rate(p, rot[1:], qj_dot)
        assert th0_dot == pytest.approx(v[2], rel=RTOL, abs=RTOL * np.abs(qj_dot).sum())
        hg = pin.computeCentroidalMomentum(model, data, q, v)
        assert np.allclose(np.asarray(hg.vector), 0.0, atol=1e-12 * np.abs(p.m).sum() * (1 + np.abs(v).sum()))


# ---- (b) inverse dynamics: free base, joint torques of Eq. 1 --------------------------------


@pytest.mark.parametrize("zero_accel", [False, True], ids=["random_qddot", "coriolis_only"])
def test_rnea_matches_eq1_at_random_states(robot, zero_accel):
    p, model, data = robot
    for rot, qj_dot, qj_ddot in random_states(13 + zero_accel, 40):
        if zero_accel:
            qj_ddot = np.zeros(2)
        q, v, a = free_floating_motion(model, data, rot, qj_dot, qj_ddot)
        tau = pin.rnea(model, data, q, v, a)
        scale = force_scale(model, data, q, v, a)
        assert np.all(np.abs(tau[BASE]) <= RTOL * scale), tau[BASE]  # nothing pushes the base
        ours = ffplan.joint_torques(p, rot[1:], qj_dot, qj_ddot)
        assert np.all(np.abs(tau[JOINTS] - ours) <= RTOL * scale), (tau[JOINTS], ours)
        # Eq. 1 split: H q_ddot + C q_dot with ffplan's pieces, the same number
        H = ffplan.reduced_inertia(p, rot[1:])
        C = ffplan.coriolis(p, rot[1:], qj_dot)
        assert np.all(np.abs(H @ qj_ddot + C @ qj_dot - tau[JOINTS]) <= RTOL * scale)


def _plan_motion_check(p, model, data, pl, n=61):
    tr = pl.sample(np.linspace(0.0, pl.T, n))
    worst_base = worst_joint = 0.0
    for i in range(n):
        rot = _theta_to_pin(tr.theta[i])
        rot_dot = _theta_to_pin(tr.theta_dot[i])
        rot_ddot = _theta_to_pin(tr.theta_ddot[i])
        assert np.allclose(rot[1:], tr.q[i], rtol=0, atol=1e-12 * (1 + np.abs(tr.theta[i]).max()))
        q, v, a = cm_fixed_motion(model, data, rot, rot_dot, rot_ddot)
        hg = pin.computeCentroidalMomentum(model, data, q, v)
        L_scale = np.abs(ffplan.pfaffian(p, tr.theta[i])) @ np.abs(tr.theta_dot[i])
        assert abs(hg.angular[2]) <= RTOL * L_scale + 1e-15  # zero angular momentum (Pinocchio's)
        tau = pin.rnea(model, data, q, v, a)
        scale = force_scale(model, data, q, v, a)
        worst_base = max(worst_base, np.abs(tau[BASE]).max() / scale)
        worst_joint = max(worst_joint, np.abs(tau[JOINTS] - tr.tau[i]).max() / scale)
    return worst_base, worst_joint


def test_rnea_along_the_paper_plan():
    """The example maneuver: the plan's own theta0(t) must leave the base torque-free (that
    tests theta0_ddot of the plan), and its tau must be what Pinocchio needs at the joints."""
    p = ffplan.SystemParams.paper_example()
    model, data = build_model(p)
    pl = ffplan.plan(p, THETA_IN, THETA_FIN, T, 1.0)
    worst_base, worst_joint = _plan_motion_check(p, model, data, pl)
    assert worst_base <= RTOL and worst_joint <= RTOL, (worst_base, worst_joint)


@pytest.mark.parametrize("name", ["random1_cm", "random2_cm"])
def test_rnea_along_plans_of_random_robots(name):
    p = PARAM_SETS[name]
    model, data = build_model(p)
    # A goal the planner can reach: small joint moves, the attitude it would reach with h
    # varying linearly (u_fin = u_in - (alpha1 + alpha3 (h_in + h_fin)) dw, Eq. 25a), b4 = 0.
    th_in = np.array([0.3, 0.4, 1.6])
    th1f, th2f = 1.1, 2.5
    a = ffplan.cm_coefficients(p)
    h_in, h_fin = np.cos(th_in[1] - th_in[2]), np.cos(th1f - th2f)
    u_in = a[0] * th_in[0] + a[2] * th_in[2] - a[3] * np.sin(th_in[1] - th_in[2])
    u_fin = u_in - (a[1] + a[3] * (h_in + h_fin)) * (th1f - th_in[1])
    th0f = (u_fin - a[2] * th2f + a[3] * np.sin(th1f - th2f)) / a[0]
    pl = ffplan.plan(p, th_in, [th0f, th1f, th2f], 3.0, 0.0)
    worst_base, worst_joint = _plan_motion_check(p, model, data, pl)
    assert worst_base <= RTOL and worst_joint <= RTOL, (worst_base, worst_joint)


def test_a_wrong_spacecraft_acceleration_is_detected():
    """The base-torque check has teeth: a 1e-6 relative error in theta0_ddot shows up."""
    p = ffplan.SystemParams.paper_example()
    model, data = build_model(p)
    pl = ffplan.plan(p, THETA_IN, THETA_FIN, T, 1.0)
    s = pl.sample(0.3 * T)
    rot, rot_dot, rot_ddot = (_theta_to_pin(x) for x in (s.theta, s.theta_dot, s.theta_ddot))
    rot_ddot[0] *= 1 + 1e-6
    q, v, a = cm_fixed_motion(model, data, rot, rot_dot, rot_ddot)
    tau = pin.rnea(model, data, q, v, a)
    assert abs(tau[2]) > 10 * RTOL * force_scale(model, data, q, v, a)


# ---- (c) reduced inertia: CRBA condensed by the momentum constraint -------------------------


def test_crba_schur_complement_equals_eq_a2(robot):
    p, model, data = robot
    for rot, _, _ in random_states(14, 40):
        q = _cm_fixed_position(model, data, rot)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        Mbb, Mbj, Mjj = M[np.ix_(BASE, BASE)], M[np.ix_(BASE, JOINTS)], M[np.ix_(JOINTS, JOINTS)]
        H_schur = Mjj - Mbj.T @ np.linalg.solve(Mbb, Mbj)
        # the same by the centroidal momentum map: base rates v_b = S q_dot with A_g v = 0
        Ag = pin.computeCentroidalMap(model, data, q)[MOMENTUM_ROWS]
        S = np.vstack([-np.linalg.solve(Ag[:, BASE], Ag[:, JOINTS]), np.eye(2)])
        H_map = S.T @ M @ S  # v = S q_dot (BASE rows first, then JOINTS): kinetic energy 1/2 q_dot' H q_dot
        H = ffplan.reduced_inertia(p, rot[1:])
        scale = np.abs(Mjj).max()
        assert np.allclose(H, H_schur, rtol=RTOL, atol=RTOL * scale), (H, H_schur)
        assert np.allclose(H, H_map, rtol=RTOL, atol=RTOL * scale), (H, H_map)


def test_translation_free_inertia_equals_appendix_a_d_terms(robot):
    """Eliminating only x, y (CM fixed) leaves the 3x3 inertia in (theta0, q1, q2); written in
    absolute angles it is the d_ij matrix of Eq. A1, whose column sums are Eq. 6's P, Q, R."""
    p, model, data = robot
    E = np.array([[1.0, 0, 0], [-1.0, 1, 0], [0, -1.0, 1]])  # (theta0, q1, q2) = E @ theta
    for rot, _, _ in random_states(15, 40):
        q = _cm_fixed_position(model, data, rot)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        tr, rt = [0, 1], [2, 3, 4]
        Mrot = M[np.ix_(rt, rt)] - M[np.ix_(rt, tr)] @ np.linalg.solve(M[np.ix_(tr, tr)], M[np.ix_(tr, rt)])
        d_pin = E.T @ Mrot @ E
        d, Dj, D = ffplan.d_terms(p, rot[1:])
        scale = np.abs(d_pin).max()
        assert np.allclose(d, d_pin, rtol=RTOL, atol=RTOL * scale)
        assert np.allclose(Dj, d_pin.sum(axis=0), rtol=RTOL, atol=RTOL * scale)
        assert np.allclose(ffplan.pfaffian(p, _abs_from_rel(rot)), d_pin.sum(axis=0), rtol=RTOL, atol=RTOL * scale)
        assert D == pytest.approx(d_pin.sum(), rel=RTOL)
