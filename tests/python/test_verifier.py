"""ffplan.Verifier: a reusable attitude check. Its results are verify_attitude's (same fields, same numbers),
theta0(T) agrees with an independent quadrature of Eq. 3, bad options and foreign plans are refused, and
threads sharing one verifier get the results of a serial run."""
import threading

import numpy as np
import pytest

import ffplan

DEG = np.pi / 180
P = ffplan.SystemParams.paper_example()
A = np.array([10.0, 40.0, 45.0]) * DEG
FIELDS = ("max_error", "final_error", "goal_error", "joint_goal_error", "theta0_final", "steps", "rhs_evals")


def same(a, b):
    return all(getattr(a, f) == getattr(b, f) for f in FIELDS)


def theta0_simpson(pl, n=1 << 14):
    """theta0(T) = theta0(0) + integral of Eq. 3 (its right-hand side does not depend on theta0), by Simpson's
    rule on the plan's sampled joint motion, with D terms from ffplan.d_terms' definition recomputed here."""
    t = np.linspace(0, pl.T, n + 1)
    s = pl.sample(t)
    m, I, l, r = P.m, P.I, P.l, P.r
    M = m.sum()
    m0, m1, m2 = m
    d11 = I[1] + m0 * m1 / M * l[1] ** 2 + m1 * m2 / M * r[1] ** 2 + m0 * m2 / M * (l[1] + r[1]) ** 2
    d22 = I[2] + m2 * (m0 + m1) / M * l[2] ** 2
    d00 = I[0] + m0 * (m1 + m2) / M * r[0] ** 2
    k01 = m0 * r[0] / M * (l[1] * (m1 + m2) + r[1] * m2)
    k02 = m0 * m2 / M * r[0] * l[2]
    k12 = m2 * l[2] / M * (m1 * r[1] + m0 * (l[1] + r[1]))
    q1, q2 = s.q[:, 0], s.q[:, 1]
    d01, d02, d12 = k01 * np.cos(q1), k02 * np.cos(q1 + q2), k12 * np.cos(q2)
    D0, D1, D2 = d00 + d01 + d02, d01 + d11 + d12, d02 + d12 + d22
    f = -((D1 + D2) * s.q_dot[:, 0] + D2 * s.q_dot[:, 1]) / (D0 + D1 + D2)  # Eq. 3
    w = np.ones(n + 1)
    w[1:-1:2], w[2:-1:2] = 4, 2
    return A[0] + (pl.T / n) / 3 * (w * f).sum()


def test_verifier_matches_verify_attitude_and_a_quadrature():
    v = ffplan.Verifier(P)
    for goal in ([-45, 60, 70], [-80, 60, 70]):
        pl = ffplan.plan(P, A, np.array(goal, float) * DEG, 10.0, None)
        c = v.verify(pl)
        assert same(c, ffplan.verify_attitude(P, pl))
        assert same(c, v.verify(pl))  # reuse changes nothing
        assert abs(c.theta0_final - theta0_simpson(pl)) < 1e-8
        assert c.max_error < 1e-8 and c.steps > 10


def test_verifier_options_are_used_and_checked():
    pl = ffplan.plan(P, A, np.array([-45, 60, 70]) * DEG, 10.0, 1.0)
    loose = ffplan.Verifier(P, rtol=1e-6, atol=1e-8, n_check=11, max_steps=100000)
    assert (loose.rtol, loose.atol, loose.n_check, loose.max_steps) == (1e-6, 1e-8, 11, 100000)
    assert same(loose.verify(pl), ffplan.verify_attitude(P, pl, rtol=1e-6, atol=1e-8, n_check=11))
    assert loose.verify(pl).steps < ffplan.Verifier(P).verify(pl).steps
    with pytest.raises(ffplan.FfplanError) as e:
        ffplan.Verifier(P, rtol=-1)
    assert e.value.code == ffplan.ErrorCode.ToleranceInvalid
    with pytest.raises(ffplan.FfplanError) as e:
        ffplan.Verifier(P, n_check=1)
    assert e.value.code == ffplan.ErrorCode.OptionInvalid
    with pytest.raises(ffplan.FfplanError) as e:
        ffplan.Verifier(P, max_steps=3).verify(pl)
    assert e.value.code == ffplan.ErrorCode.WorkLimit


def test_verifier_refuses_other_plans():
    other = ffplan.SystemParams(P.m, P.I * 1.01, P.l, P.r)
    pl = ffplan.plan(other, A, np.array([-45, 60, 70]) * DEG, 10.0, None)
    with pytest.raises(ffplan.FfplanError) as e:
        ffplan.Verifier(P).verify(pl)
    assert e.value.code == ffplan.ErrorCode.ParamsMismatch
    with pytest.raises(TypeError):
        ffplan.Verifier(P).verify("plan")


def test_one_verifier_shared_by_threads():
    plans = [ffplan.plan(P, A, np.array([x, 60, 70]) * DEG, 10.0, 1.0) for x in (-45, -50, -60, -70)]
    serial = [ffplan.verify_attitude(P, pl) for pl in plans]
    v = ffplan.Verifier(P)
    out = {}

    def work(k):
        for i, pl in enumerate(plans):
            out[k, i] = v.verify(pl)

    th = [threading.Thread(target=work, args=(k,)) for k in range(3)]
    for t in th:
        t.start()
    for t in th:
        t.join()
    assert all(same(out[k, i], serial[i]) for k in range(3) for i in range(len(plans)))
