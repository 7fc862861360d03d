"""Actuator and joint limits, the minimum-duration quintic and time-optimal re-timing (ffplan.Limits,
minimum_duration, retime). Bounds are checked at 1 kHz with torques from first principles
(limits_reference.torques_fp: body positions, kinetic energy, zero-momentum reduction, Euler-Lagrange by
finite differences), the final attitude by CVODE, the time-optimal duration against toppra (optional)."""
import math
import pickle

import numpy as np
import pytest

import ffplan
from conftest import THETA_FIN, THETA_IN
from limits_reference import ToppraOnPath, torques_fp

LIMITS = dict(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5))  # the README example


@pytest.fixture(scope="module")
def limits():
    return ffplan.Limits(**LIMITS)


@pytest.fixture(scope="module")
def retimed(paper_plan, limits):
    return ffplan.retime(paper_plan, limits)


def usage_1khz(pl, limits):
    """Largest |value| / bound per kind and joint over 1 kHz samples (and t = T); first-principles torques."""
    t = np.append(np.arange(0.0, pl.T, 1e-3), pl.T)
    tr = pl.sample(t)
    tau = torques_fp(pl.params, tr.q, tr.q_dot, tr.q_ddot)
    out = {
        "tau": np.abs(tau).max(0) / np.array(limits.tau_max),
        "q_dot": np.abs(tr.q_dot).max(0) / np.array(limits.q_dot_max),
        "model_gap": np.abs(tau - tr.tau).max(),
        "tau_step": np.abs(np.diff(tau, axis=0)).max(),
    }
    if limits.q_ddot_max is not None:
        out["q_ddot"] = np.abs(tr.q_ddot).max(0) / np.array(limits.q_ddot_max)
    return out


def worst(u):
    return max(np.max(u[k]) for k in ("tau", "q_dot", "q_ddot") if k in u)


def test_reference_torques_are_independent_and_right(params):
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.uniform(-3, 3, (40, 2)), rng.uniform(-1, 1, (40, 2)), rng.uniform(-1, 1, (40, 2))
    for p in (params, ffplan.SystemParams(params.m, params.I, params.l, [0.5, 0.5, 0.5])):
        assert np.abs(torques_fp(p, q, qd, qdd) - ffplan.joint_torques(p, q, qd, qdd)).max() < 1e-8


@pytest.mark.parametrize(
    "kwargs, field, value",
    [
        (dict(tau_max=(1, -2), q_dot_max=(1, 1)), "tau_max[1]", "-2"),
        (dict(tau_max=(0, 1), q_dot_max=(1, 1)), "tau_max[0]", "0"),
        (dict(tau_max=(1, 1), q_dot_max=(math.inf, 1)), "q_dot_max[0]", "inf"),
        (dict(tau_max=(1, 1), q_dot_max=(1, math.nan)), "q_dot_max[1]", "nan"),
        (dict(tau_max=(1, 1), q_dot_max=(1, 1), q_ddot_max=(-1, 1)), "q_ddot_max[0]", "-1"),
        (dict(tau_max=(1, 1), q_dot_max=(1, 1), q_range=((0, 1), (2, 1))), "q_range[1]", "1"),
        (dict(tau_max=(1, 1), q_dot_max=(1, 1), q_range=((1, 1), None)), "q_range[0]", "1"),
    ],
)
def test_limits_errors_name_the_field_and_value(kwargs, field, value):
    with pytest.raises(ffplan.FfplanError) as e:
        ffplan.Limits(**kwargs)
    assert e.value.code == ffplan.ErrorCode.LimitsInvalid
    assert str(e.value).startswith(field)
    assert str(e.value).endswith("got " + value)


@pytest.mark.parametrize(
    "kwargs, text",
    [
        (dict(tau_max=1.0, q_dot_max=(1, 1)), "tau_max must be a pair"),
        (dict(tau_max=(1, 1, 1), q_dot_max=(1, 1)), "tau_max must be a pair"),
        (dict(tau_max=(1, 1), q_dot_max="fast"), "q_dot_max must be a pair"),
        (dict(tau_max=(1, 1), q_dot_max=(1, 1), q_range=(0, 1)), "q_range[0] must be a pair"),
        (dict(tau_max=(1, 1), q_dot_max=(1, 1), q_range="wide"), "q_range must be None"),
    ],
)
def test_limits_bad_types(kwargs, text):
    with pytest.raises(ValueError, match=text.replace("[", r"\[").replace("]", r"\]")):
        ffplan.Limits(**kwargs)


def test_limits_fields_and_pickle():
    L = ffplan.Limits(tau_max=(1, 2), q_dot_max=(0.5, 0.25), q_ddot_max=(3, math.inf), q_range=(None, (-1, 2)))
    assert L.tau_max == (1, 2) and L.q_dot_max == (0.5, 0.25)
    assert L.q_ddot_max == (3, math.inf)
    assert L.q_range == (None, (-1, 2))
    assert ffplan.Limits(**LIMITS).q_ddot_max is None and ffplan.Limits(**LIMITS).q_range is None
    assert pickle.loads(pickle.dumps(L)) == L
    assert L != ffplan.Limits(**LIMITS)
    assert "q_range" in repr(L)


def test_minimum_duration_quintic(params, paper_plan, limits):
    md = ffplan.minimum_duration(paper_plan, limits)
    assert md.active.kind == "rate" and md.active.joint == 0 and md.active.bound == 0.5
    assert md.plan.T == md.T and isinstance(md.plan, ffplan.Plan)
    # A fresh plan of duration T meets every bound at 1 kHz and reaches the active one; 1e-5 shorter does not.
    u = usage_1khz(ffplan.plan(params, THETA_IN, THETA_FIN, md.T, 1.0), limits)
    assert worst(u) <= 1 + 1e-8 and u["q_dot"][0] >= 1 - 1e-6
    assert u["model_gap"] < 1e-8
    assert u["tau"] == pytest.approx(md.usage["tau"], rel=1e-6)
    u2 = usage_1khz(ffplan.plan(params, THETA_IN, THETA_FIN, md.T * (1 - 1e-5), 1.0), limits)
    assert u2["q_dot"][0] > 1 + 5e-6
    # The scaling laws: the answer does not depend on the plan's own duration.
    assert ffplan.minimum_duration(ffplan.plan(params, THETA_IN, THETA_FIN, 3.0, 1.0), limits).T == pytest.approx(md.T, rel=1e-12)


def test_joint_range_violation_names_joint_time_and_value(paper_plan):
    tr = paper_plan.sample(np.linspace(0, paper_plan.T, 100001))
    q2_max = tr.q[:, 1].max()  # brute force
    L = ffplan.Limits(**LIMITS, q_range=(None, (-math.pi, q2_max - 0.01)))
    for call in (lambda: ffplan.minimum_duration(paper_plan, L), lambda: ffplan.retime(paper_plan, L)):
        with pytest.raises(ffplan.PlanningError) as e:
            call()
        assert e.value.code == ffplan.ErrorCode.JointRangeViolated
        msg = str(e.value)
        assert "joint 2" in msg and "above its upper bound" in msg
        value = float(msg.split("; q2 = ")[1].split(" rad")[0])
        t = float(msg.split("at t = ")[1].split(" s")[0])
        assert value == pytest.approx(q2_max, abs=1e-5)
        assert paper_plan.sample(t).q[1] == pytest.approx(value, abs=1e-4)
    ok = ffplan.Limits(**LIMITS, q_range=((tr.q[:, 0].min() - 1e-6, 10), (-10, q2_max + 1e-6)))
    assert ffplan.retime(paper_plan, ok).T > 0


def test_time_optimal_meets_every_bound_and_beats_the_quintic(paper_plan, limits, retimed):
    u = usage_1khz(retimed, limits)
    assert worst(u) <= 1 + 1e-8
    assert worst(u) >= 1 - 1e-6  # something is active: the law is not slack
    assert u["model_gap"] < 1e-8
    assert u["tau_step"] > 0.5  # bang-bang
    Tq = ffplan.minimum_duration(paper_plan, limits).T
    assert retimed.T < 0.8 * Tq
    # Lower bound from the rates alone, by quadrature over the quintic plan (any timing has s_dot <= ...).
    t = np.linspace(0, paper_plan.T, 200001)
    f = (np.abs(paper_plan.sample(t).q_dot) / 0.5).max(1)
    lb = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))
    assert lb < retimed.T < 1.2 * lb
    # The report: spans with their bounds; every span's usage <= 1; rates and torques both active.
    kinds = {(a.kind, a.joint) for a in retimed.active}
    assert ("rate", 0) in kinds and ("torque", 0) in kinds
    assert all(a.usage <= 1 + 1e-12 for a in retimed.active)
    assert retimed.active[0].t_start == 0 and retimed.active[-1].t_end == pytest.approx(retimed.T)
    assert retimed.limiting.usage == 1


def test_time_optimal_keeps_the_path_and_the_final_attitude(paper_plan, retimed):
    a, b = retimed.sample(0.0), retimed.sample(retimed.T)
    assert np.abs(a.theta - paper_plan.sample(0.0).theta).max() == 0
    assert np.abs(b.theta - paper_plan.sample(paper_plan.T).theta).max() == 0
    assert np.abs(a.q_dot).max() == 0 and np.abs(b.q_dot).max() == 0
    # The same geometric path: at s, both plans have the same angles.
    s = np.linspace(0.0, 1.0, 57)
    assert np.abs(retimed.sample(retimed.time_at(s)).theta - retimed.base.sample(
        np.array([retimed.base.T * _quintic_inverse(x) for x in s])).theta).max() < 1e-12
    chk = ffplan.verify_attitude(retimed, rtol=1e-14, atol=1e-16, max_steps=2000000)
    theta0_end = paper_plan.sample(paper_plan.T).theta[0]
    assert chk.final_error < 1e-10
    assert abs(chk.theta0_final - theta0_end) < 1e-10


def _quintic_inverse(s):
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if 10 * mid**3 - 15 * mid**4 + 6 * mid**5 < s:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_smooth_and_quintic_methods(paper_plan, limits, retimed):
    sm = ffplan.retime(paper_plan, limits, method="smooth")
    q = ffplan.retime(paper_plan, limits, method="quintic")
    assert retimed.T < sm.T < q.T
    assert q.T == ffplan.minimum_duration(paper_plan, limits).T
    assert sm.window == pytest.approx(0.05 * retimed.T / retimed.stretch)
    us = usage_1khz(sm, limits)
    assert worst(us) <= 1 + 1e-8 and worst(us) >= 1 - 1e-6
    assert us["tau_step"] < 0.01  # continuous torques (the time-optimal law jumps by ~1 N m)
    assert worst(usage_1khz(q, limits)) <= 1 + 1e-8
    wide = ffplan.retime(paper_plan, limits, method="smooth", window=1.0)
    assert wide.T > sm.T and wide.window == 1.0
    chk = ffplan.verify_attitude(sm, rtol=1e-13, atol=1e-15)
    assert abs(chk.theta0_final - paper_plan.sample(paper_plan.T).theta[0]) < 1e-10


def test_retime_arguments(paper_plan, limits):
    with pytest.raises(ValueError, match="method must be"):
        ffplan.retime(paper_plan, limits, method="fast")
    with pytest.raises(ValueError, match="n_knots must be in"):
        ffplan.retime(paper_plan, limits, n_knots=1002)
    with pytest.raises(ValueError, match="window applies"):
        ffplan.retime(paper_plan, limits, window=1.0)
    with pytest.raises(ValueError, match="window"):
        ffplan.retime(paper_plan, limits, method="smooth", window=-1.0)
    with pytest.raises(TypeError, match="plan must be a Plan"):
        ffplan.retime("plan", limits)
    with pytest.raises(TypeError):
        ffplan.retime(paper_plan, "limits")


def test_retimed_plan_pickles_and_samples_like_a_plan(paper_plan, limits, retimed):
    r2 = pickle.loads(pickle.dumps(retimed))
    t = np.linspace(0, retimed.T, 33)
    a, b = retimed.sample(t), r2.sample(t)
    for k in ("t", "theta", "theta_dot", "theta_ddot", "q", "q_dot", "q_ddot", "tau", "u", "v", "w", "h"):
        assert np.array_equal(a[k], b[k]), k
        assert getattr(a, k).shape == getattr(paper_plan.sample(t), k).shape, k
    assert r2.T == retimed.T and r2.method == retimed.method and r2.limits == limits
    assert retimed.sample(1.0).theta.shape == (3,)
    s, sd, sdd = retimed.law(t)
    assert np.all(np.diff(s) > 0) and s[0] == 0 and s[-1] == 1
    assert np.allclose(retimed.time_at(s), t, atol=1e-9)
    assert len(retimed.knots) == 1001 and len(retimed.s_ddot) == 1000
    assert "time_optimal" in repr(retimed)


def test_time_optimal_against_toppra(paper_plan, limits, retimed):
    """toppra (TOPP-RA's reference implementation) on the same path, limits and grid."""
    pytest.importorskip("toppra")
    tp = ToppraOnPath(retimed, limits, lambda q, qd, qdd: torques_fp(paper_plan.params, q, qd, qdd)[0])

    def duration(grid, scheme):
        return tp.duration(*tp.profile(grid, scheme))

    interp, colloc, s = tp.interpolation, tp.collocation, tp.knots
    same = duration(s, interp)  # same knots, same discretisation as ffplan's passes
    raw = retimed.T / retimed.stretch
    assert raw <= same * (1 + 1e-4)
    assert retimed.T <= same * (1 + 1e-3)  # the stretch that certifies the bounds between knots
    # toppra's own (adaptive) grid: ffplan within the spread of toppra's two discretisations there.
    d_col, d_int = duration(None, colloc), duration(None, interp)
    assert retimed.T <= d_col + abs(d_int - d_col)


def test_readme_example_script_writes_its_figure(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "limits_example.py"
    spec = importlib.util.spec_from_file_location("limits_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    laws, lines, png = mod.run(tmp_path)
    assert png.is_file() and png.stat().st_size > 20000
    assert laws["time_optimal"].T < laws["smooth"].T < laws["quintic"].T
    assert any("time_optimal" in line for line in lines)


def test_random_limits_and_shapes_every_law_within_bounds(params):
    """Property: for random limits and b4, every law meets every bound at 1 kHz (first-principles torques),
    and time-optimal <= smoothed <= quintic."""
    hyp = pytest.importorskip("hypothesis")
    from hypothesis import strategies as st

    @hyp.settings(max_examples=10, deadline=None, derandomize=True,
                  suppress_health_check=[hyp.HealthCheck.function_scoped_fixture])
    @hyp.given(
        tau=st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0)),
        rate=st.tuples(st.floats(0.2, 1.5), st.floats(0.2, 1.5)),
        acc=st.one_of(st.none(), st.tuples(st.floats(0.05, 2.0), st.floats(0.05, 2.0))),
        b4=st.sampled_from([-50.0, 0.0, 1.0, 60.0]),
    )
    def check(tau, rate, acc, b4):
        pl = ffplan.plan(params, THETA_IN, THETA_FIN, 10.0, b4)
        L = ffplan.Limits(tau_max=tau, q_dot_max=rate, q_ddot_max=acc)
        laws = {m: ffplan.retime(pl, L, method=m, n_knots=301) for m in ("time_optimal", "smooth", "quintic")}
        assert laws["time_optimal"].T <= laws["smooth"].T * (1 + 1e-9)
        assert laws["time_optimal"].T <= laws["quintic"].T
        for m, r in laws.items():
            u = usage_1khz(r, L)
            hyp.note(f"{m}: T = {r.T}, usage {u}")
            assert worst(u) <= 1 + 1e-8, m
            assert worst(u) >= 1 - 1e-3, m

    check()
