"""Every documented error of the Python API: one clear ValueError naming what is wrong."""
import math

import numpy as np
import pytest

import ffplan
from conftest import DEG, T, THETA_FIN, THETA_IN

GOOD = dict(m=(40, 4, 3), I=(1.667, 0.333, 0.25), l=(0.5, 0.5, 0.5), r=(0, 0.5, 0.5))


def with_field(group, i, value):
    d = {k: list(v) for k, v in GOOD.items()}
    d[group][i] = value
    return d


@pytest.mark.parametrize(
    "group,i,value,code,text",
    [
        ("m", 0, 0.0, "MassNotPositive", "m0 (spacecraft mass) must be > 0"),
        ("m", 1, -4.0, "MassNotPositive", "m1 (upper-arm mass) must be > 0"),
        ("m", 2, math.nan, "ParamNotFinite", "m2 (forearm mass) is not finite"),
        ("I", 0, 0.0, "InertiaNotPositive", "I0 (spacecraft inertia) must be > 0"),
        ("I", 2, math.inf, "ParamNotFinite", "I2 (forearm inertia) is not finite"),
        ("l", 1, -0.1, "LengthNegative", "l1 (joint 1 to upper-arm CM) must be >= 0"),
        ("r", 0, -0.5, "LengthNegative", "r0 (spacecraft CM to joint 1) must be >= 0"),
        ("r", 2, -1.0, "LengthNegative", "r2 (forearm CM to end effector) must be >= 0"),
    ],
)
def test_bad_params_name_the_field(group, i, value, code, text):
    with pytest.raises(ValueError) as ei:
        ffplan.SystemParams(**with_field(group, i, value))
    # the core's message, then the offending value; the field travels as .field
    assert str(ei.value) == f"{text} (got {group}{i} = {value:.17g})"
    assert ei.value.field == f"{group}{i}"
    assert ei.value.category == ffplan.ErrorCategory.Input
    assert isinstance(ei.value, ffplan.FfplanError)
    assert ei.value.code == code and ei.value.code is ffplan.ErrorCode[code]


@pytest.mark.parametrize(
    "kw,text",
    [
        (dict(m=(40, 4)), "m must have shape (3,); got shape (2,)"),
        (dict(I=[[1, 2, 3]]), "I must have shape (3,); got shape (1, 3)"),
        (dict(l="abc"), "l must be a real number array of shape (3,); got dtype <U3"),
        (dict(r=None), "r must be a real number array of shape (3,); got dtype object"),
        (dict(m=(1j, 2, 3)), "m must be a real number array of shape (3,); got dtype complex128"),
    ],
)
def test_bad_param_shapes_and_types(kw, text):
    with pytest.raises(ValueError) as ei:
        ffplan.SystemParams(**{**GOOD, **kw})
    assert str(ei.value) == text


@pytest.mark.parametrize(
    "call,name,shape",
    [
        (lambda p, x: ffplan.pfaffian(p, x), "theta", "(3,) or (N, 3)"),
        (lambda p, x: ffplan.angular_momentum(p, x, [0, 0, 0]), "theta", "(3,) or (N, 3)"),
        (lambda p, x: ffplan.angular_momentum(p, [0, 0, 0], x), "theta_dot", "(3,) or (N, 3)"),
        (lambda p, x: ffplan.transform_forward(p, x), "theta", "(3,) or (N, 3)"),
        (lambda p, x: ffplan.d_terms(p, x[:2] if np.ndim(x) == 1 and len(x) == 3 else x), "q", "(2,) or (N, 2)"),
        (lambda p, x: ffplan.reduced_inertia(p, x), "q", "(2,) or (N, 2)"),
        (lambda p, x: ffplan.coriolis(p, [0, 0], x), "q_dot", "(2,) or (N, 2)"),
        (lambda p, x: ffplan.joint_torques(p, [0, 0], [0, 0], x), "q_ddot", "(2,) or (N, 2)"),
        (lambda p, x: ffplan.spacecraft_rate(p, x, [0, 0]), "q", "(2,) or (N, 2)"),
    ],
)
@pytest.mark.parametrize("bad", [np.zeros(4), np.zeros((2, 4)), np.zeros((2, 2, 3))])
def test_bad_shapes_name_the_argument_and_the_expected_shape(params, call, name, shape, bad):
    with pytest.raises(ValueError) as ei:
        call(params, bad)
    msg = str(ei.value)
    assert msg.startswith(name + " ") and shape in msg and "got shape" in msg


@pytest.mark.parametrize("bad", ["abc", None, [1, "a", 2], {"a": 1}, np.array([1j, 0, 0])])
def test_non_numeric_arrays_are_rejected(params, bad):
    with pytest.raises(ValueError, match=r"^theta must be a real number array of shape \(3,\) or \(N, 3\)"):
        ffplan.pfaffian(params, bad)


def test_batch_sizes_must_agree(params):
    with pytest.raises(ValueError, match="q_dot has 3 rows but q has 4"):
        ffplan.coriolis(params, np.zeros((4, 2)), np.zeros((3, 2)))


def test_params_argument_must_be_system_params():
    with pytest.raises(TypeError):
        ffplan.pfaffian("not params", [0, 0, 0])


def test_transform_errors(params):
    u, v, w = ffplan.transform_forward(params, THETA_IN)
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(params, u, v + 100.0, w)
    assert ei.value.code == "InverseOutOfDomain" and "Eq. 27" in str(ei.value)
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(params, u, v, w, branch=0)
    assert ei.value.code == "BranchInvalid"
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_inverse(params, math.nan, v, w)
    assert ei.value.code == "AngleNotFinite"
    with pytest.raises(ValueError, match="u must be a scalar or have shape"):
        ffplan.transform_inverse(params, np.zeros((2, 2)), v, w)
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.transform_forward(params, [math.inf, 0, 0])
    assert ei.value.code == "AngleNotFinite"
    off_cm = ffplan.SystemParams(**with_field("r", 0, 0.5))  # r0 > 0: the general transform (test_general.py)
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.cm_coefficients(off_cm)
    assert ei.value.code == "MountNotAtCM" and "r0 = 0" in str(ei.value)
    with pytest.raises(ValueError, match=r"^w_ref applies to the general transform \(r0 > 0\)"):
        ffplan.transform_forward(params, THETA_IN, w_ref=0.0)
    with pytest.raises(ValueError, match=r"^theta_guess applies to the general inverse \(r0 > 0\)"):
        ffplan.transform_inverse(params, u, v, w, theta_guess=THETA_IN)


def test_unplannable_goal_reports_the_h_range(params):
    goal = THETA_FIN.copy()
    goal[0] = -100 * DEG  # beyond the reachable attitudes for b4 = 1
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, THETA_IN, goal, T, 1.0)
    e = ei.value
    assert isinstance(e, ValueError) and isinstance(e, ffplan.FfplanError)
    assert e.code == "HOutOfRange" and e.code is ffplan.ErrorCode.HOutOfRange
    assert "|h(w)| reaches 1" in str(e) and "h ranges over [" in str(e)
    lo, hi = (float(x) for x in str(e).split("h ranges over [")[1].split("]")[0].split(","))
    assert hi >= 1.0 or lo <= -1.0


@pytest.mark.parametrize(
    "theta_in,theta_fin,T_,b4,code",
    [
        (THETA_IN, THETA_FIN, 0.0, 1.0, "DurationInvalid"),
        (THETA_IN, THETA_FIN, -1.0, 1.0, "DurationInvalid"),
        (THETA_IN, THETA_FIN, math.inf, 1.0, "DurationInvalid"),
        (THETA_IN, THETA_FIN, T, math.nan, "ShapeNotFinite"),
        ([math.nan, 0, 0], THETA_FIN, T, 1.0, "AngleNotFinite"),
        (THETA_IN, [0.0, THETA_IN[1], 1.0], T, 1.0, "JointDoesNotMove"),
        ([0.0, 0.5, 0.5], THETA_FIN, T, 1.0, "SingularEndpoint"),
        (THETA_IN, [-0.8, 1.0, 0.5], T, 1.0, "DifferentBranches"),
    ],
)
def test_planning_errors_carry_the_core_code(params, theta_in, theta_fin, T_, b4, code):
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, theta_in, theta_fin, T_, b4)
    assert ei.value.code == code
    assert len(str(ei.value)) > 15


def test_plan_argument_shapes(params):
    with pytest.raises(ValueError, match=r"^theta_fin must have shape \(3,\); got shape \(2,\)"):
        ffplan.plan(params, THETA_IN, [1, 2], T)
    with pytest.raises(ValueError, match=r"^T must be a real number"):
        ffplan.plan(params, THETA_IN, THETA_FIN, "ten")
    with pytest.raises(ValueError, match=r"^b4 must be a real number \(a scalar\)"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, [1.0, 2.0])
    off_cm = ffplan.SystemParams(**with_field("r", 0, 0.5))  # r0 > 0 plans with the general planner
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(off_cm, THETA_IN, THETA_FIN, T, method="analytic")
    assert ei.value.code == "HOutOfRange" and "v ranges over" in str(ei.value)


def test_sample_and_verify_errors(params, paper_plan):
    with pytest.raises(ffplan.FfplanError) as ei:
        paper_plan.sample([0.0, math.nan])
    assert ei.value.code == "TimeNotFinite" and "t must be finite" in str(ei.value)
    with pytest.raises(ValueError, match=r"^t must be a scalar or have shape \(N,\)"):
        paper_plan.sample(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="^t must be a real number"):
        paper_plan.sample("now")
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.verify_attitude(params, paper_plan, rtol=0.0)
    assert ei.value.code == "ToleranceInvalid"
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.verify_attitude(params, paper_plan, atol=-1.0)
    assert ei.value.code == "ToleranceInvalid"
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.verify_attitude(params, paper_plan, rtol=1e-12, atol=1e-14, max_steps=3)
    assert ei.value.code == "WorkLimit" and ei.value.category == "Numerical"
    with pytest.raises(ValueError, match="n_samples must be >= 2"):
        paper_plan.peaks(1)
    # bounded work: at most 10^6 samples, and the message names the value
    with pytest.raises(ValueError, match=r"^n_samples must be >= 2 and <= 1000000; got 1000001$"):
        paper_plan.peaks(1_000_001)
    assert paper_plan.peaks(2).tau.shape == (2,)


def test_error_code_enum():
    names = [c.name for c in ffplan.ErrorCode]
    assert names[0] == "Ok" and "HOutOfRange" in names and "SolverFailure" in names
    assert all(c.value == c.name for c in ffplan.ErrorCode)
    assert issubclass(ffplan.PlanningError, ffplan.FfplanError) and issubclass(ffplan.FfplanError, ValueError)


# ---- reachability, max-margin planning, simulation -------------------------------------------

J1, J2 = THETA_FIN[1], THETA_FIN[2]


@pytest.mark.parametrize(
    "bounds,exc,text",
    [
        ((5.0, 1.0), ffplan.FfplanError, "b4 bounds must satisfy lo < hi"),
        ((1.0, 1.0), ffplan.FfplanError, "b4 bounds must satisfy lo < hi"),
        ((math.nan, 1.0), ffplan.FfplanError, "b4 bounds must satisfy lo < hi"),
        ((1.0, 2.0, 3.0), ValueError, "b4_bounds must be None or a pair (lo, hi) of real numbers; got shape (3,)"),
        (5.0, ValueError, "b4_bounds must be None or a pair (lo, hi) of real numbers; got shape ()"),
        ("ab", ValueError, "b4_bounds must be a real number array"),
    ],
)
def test_bad_b4_bounds(params, bounds, exc, text):
    calls = [
        lambda: ffplan.reachable_attitudes(params, THETA_IN, J1, J2, b4_bounds=bounds),
        lambda: ffplan.reachable_attitudes(params, THETA_IN, J1, J2, b4_bounds=bounds, degree=6),
        lambda: ffplan.b4_interval(params, THETA_IN, THETA_FIN, b4_bounds=bounds),
        lambda: ffplan.max_margin_b4(params, THETA_IN, THETA_FIN, b4_bounds=bounds),
        lambda: ffplan.max_margin_shape(params, THETA_IN, THETA_FIN, 5, b4_bounds=bounds),
    ]
    for call in calls:
        with pytest.raises(exc) as ei:
            call()
        assert text in str(ei.value)
        if exc is ffplan.FfplanError:
            assert ei.value.code == "BoundsInvalid"


@pytest.mark.parametrize("degree,text", [(3, "got 3"), (12, "got 12"), (4.5, "got float"), (True, "got bool"),
                                         ("5", "got str"), (10**30, "huge")])
def test_degree_out_of_range(params, degree, text):
    calls = [
        lambda: ffplan.reachable_attitudes(params, THETA_IN, J1, J2, degree=degree),
        lambda: ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=degree),
        lambda: ffplan.plan(params, THETA_IN, THETA_FIN, T, b4=None, degree=degree),
        lambda: ffplan.max_margin_shape(params, THETA_IN, THETA_FIN, degree),
    ]
    for call in calls:
        with pytest.raises(ValueError, match="^degree") as ei:
            call()
        assert text in str(ei.value) and not isinstance(ei.value, ffplan.FfplanError)
    assert ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=np.int64(5)).degree == 5  # numpy integers are fine


def test_reachability_input_errors(params):
    with pytest.raises(ValueError, match=r"^theta_in must have shape \(3,\)"):
        ffplan.reachable_attitudes(params, THETA_IN[:2], J1, J2)
    with pytest.raises(ValueError, match=r"^theta1_fin must be a real number \(a scalar\)"):
        ffplan.reachable_attitudes(params, THETA_IN, [J1, J1], J2)
    with pytest.raises(ValueError, match=r"^theta_fin must have shape \(3,\)"):
        ffplan.b4_interval(params, THETA_IN, [J1, J2])
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.reachable_attitudes(params, THETA_IN, THETA_IN[1], J2)
    assert ei.value.code == "JointDoesNotMove"
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.b4_interval(params, THETA_IN, [math.nan, J1, J2])
    assert ei.value.code == "AngleNotFinite"
    off_cm = ffplan.SystemParams(**with_field("r", 0, 0.5))
    with pytest.raises(ffplan.FfplanError) as ei:  # CM only; reachable_attitudes and b4_interval dispatch on r0
        ffplan.affine_h(off_cm, THETA_IN, J1, J2)
    assert ei.value.code == "MountNotAtCM"
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.max_margin_b4(off_cm, THETA_IN, THETA_FIN)
    assert ei.value.code == "MountNotAtCM"


def test_unreachable_goal(params):
    far = np.array([-100 * DEG, J1, J2])
    assert ffplan.b4_interval(params, THETA_IN, far) is None
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.max_margin_b4(params, THETA_IN, far)
    assert ei.value.code == "Unreachable" and "Eq. 27" in str(ei.value)
    for degree in (4, 5, 9):
        with pytest.raises(ffplan.PlanningError) as ei:
            ffplan.plan(params, THETA_IN, far, T, b4=None, degree=degree)
        assert ei.value.code == "Unreachable"
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.max_margin_shape(params, THETA_IN, far, 6)
    assert ei.value.code == "Unreachable"
    # the planner's own input errors come first, as for plan(b4=...)
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, THETA_IN, THETA_FIN, 0.0, b4=None, degree=6)
    assert ei.value.code == "DurationInvalid"
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, THETA_IN, far, T, b4=1.0, degree=5)
    assert ei.value.code == "HOutOfRange" and "h ranges over [" in str(ei.value)


def test_plan_shape_errors(params):
    with pytest.raises(ValueError, match=r"^shape must have shape \(degree - 3,\) = \(2,\) for degree 5"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=5, shape=[1.0])
    with pytest.raises(ValueError, match=r"^shape must have shape \(degree - 3,\) = \(1,\) for degree 4"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, shape=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"^shape must have shape"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=5, shape=[[1.0, 2.0]])
    with pytest.raises(ValueError, match=r"^shape must be a real number array"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=5, shape=["a", "b"])
    with pytest.raises(ValueError, match=r"^b4=None .* and shape cannot both be given"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, b4=None, degree=5, shape=[1.0, 0.0])
    with pytest.raises(ValueError, match=r"^b4 = 2 disagrees with shape\[0\] = 1"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, b4=2.0, degree=5, shape=[1.0, 0.0])
    with pytest.raises(ffplan.PlanningError) as ei:
        ffplan.plan(params, THETA_IN, THETA_FIN, T, degree=5, shape=[1.0, math.inf])
    assert ei.value.code == "ShapeNotFinite"
    with pytest.raises(ValueError, match=r"^b4 must be a real number"):
        ffplan.plan(params, THETA_IN, THETA_FIN, T, b4="x", degree=5)


def test_simulate_errors(params, paper_plan):
    other = ffplan.SystemParams(**with_field("m", 0, 41.0))
    with pytest.raises(ValueError, match=r"^params must be the SystemParams the plan was made for"):
        ffplan.simulate(other, paper_plan)
    with pytest.raises(ValueError, match=r"number of check / output times must be in \[2, 1e6\]"):
        ffplan.simulate(params, paper_plan, n_out=1)
    with pytest.raises(ValueError, match=r"^max_steps must be >= 1"):
        ffplan.simulate(params, paper_plan, max_steps=0)
    with pytest.raises(TypeError, match=r"^true_params must be a SystemParams or None; got str"):
        ffplan.simulate(params, paper_plan, true_params="params")
    for kw in (dict(rtol=0.0), dict(atol=-1.0), dict(rtol=math.nan)):
        with pytest.raises(ffplan.FfplanError) as ei:
            ffplan.simulate(params, paper_plan, **kw)
        assert ei.value.code == "ToleranceInvalid"
    with pytest.raises(ffplan.FfplanError) as ei:
        ffplan.simulate(params, paper_plan, rtol=1e-12, atol=1e-14, max_steps=3)
    assert ei.value.code == "WorkLimit" and ei.value.category == "Numerical"


def test_sensitivity_errors(params, paper_plan):
    with pytest.raises(ValueError, match=r"^names: unknown parameter 'x0'"):
        ffplan.sensitivity(params, paper_plan, names=["x0"])
    with pytest.raises(ValueError, match=r"^names must be a sequence of parameter names"):
        ffplan.sensitivity(params, paper_plan, names="m0")
    with pytest.raises(ValueError, match=r"^fractions must be finite and > -1"):
        ffplan.sensitivity(params, paper_plan, fractions=[-1.5])
    with pytest.raises(ValueError, match=r"^fractions must be finite and > -1"):
        ffplan.sensitivity(params, paper_plan, fractions=[math.nan])
    with pytest.raises(ValueError, match=r"^fractions must be real numbers"):
        ffplan.sensitivity(params, paper_plan, fractions=["5%"])
