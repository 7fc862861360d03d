"""Type stubs of ffplan._core, the pybind11 bindings of the ffplan C++ core.

Radians and seconds. Array arguments accept anything numpy converts to real numbers; a single
configuration has shape (k,), a batch (N, k); results follow the same form.
Paper: Papadopoulos & Nanos, "On Configuration Planning for Free-floating Space Robots".
"""
import enum
from typing import Iterator, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str

class ErrorCode(enum.StrEnum):
    """Every way an ffplan core call can fail (ffplan::ErrorCode, in the core's order)."""
    Ok = "Ok"
    ParamNotFinite = "ParamNotFinite"
    MassNotPositive = "MassNotPositive"
    InertiaNotPositive = "InertiaNotPositive"
    LengthNegative = "LengthNegative"
    MountNotAtCM = "MountNotAtCM"
    DegenerateCoupling = "DegenerateCoupling"
    AngleNotFinite = "AngleNotFinite"
    InverseOutOfDomain = "InverseOutOfDomain"
    BranchInvalid = "BranchInvalid"
    DurationInvalid = "DurationInvalid"
    ShapeNotFinite = "ShapeNotFinite"
    JointDoesNotMove = "JointDoesNotMove"
    SingularEndpoint = "SingularEndpoint"
    DifferentBranches = "DifferentBranches"
    HOutOfRange = "HOutOfRange"
    TimeNotFinite = "TimeNotFinite"
    Unreachable = "Unreachable"
    BoundsInvalid = "BoundsInvalid"
    ToleranceInvalid = "ToleranceInvalid"
    SolverFailure = "SolverFailure"
    ChartBoundary = "ChartBoundary"
    SingularJacobian = "SingularJacobian"
    NoConvergence = "NoConvergence"
    ParamOutOfRange = "ParamOutOfRange"
    AngleOutOfRange = "AngleOutOfRange"
    GoalOnOtherSheet = "GoalOnOtherSheet"
    DegreeInvalid = "DegreeInvalid"
    OptionInvalid = "OptionInvalid"
    RateOutOfRange = "RateOutOfRange"
    GoalMissed = "GoalMissed"
    WorkLimit = "WorkLimit"
    PlanInvalid = "PlanInvalid"
    ParamsMismatch = "ParamsMismatch"
    Interrupted = "Interrupted"
    MethodInvalid = "MethodInvalid"
    MarginTooSmall = "MarginTooSmall"
    LimitsInvalid = "LimitsInvalid"
    JointRangeViolated = "JointRangeViolated"
    RetimingStalled = "RetimingStalled"
    SegmentBudget = "SegmentBudget"
    GoalOutsideJointRange = "GoalOutsideJointRange"


class ErrorCategory(enum.StrEnum):
    """What kind of failure an ErrorCode is: Input, Infeasible, Numerical or Interrupted."""
    Input = "Input"
    Infeasible = "Infeasible"
    Numerical = "Numerical"
    Interrupted = "Interrupted"


ERROR_CATEGORIES: dict[str, ErrorCategory | None]

class FfplanError(ValueError):
    """An ffplan core call failed; .code is the ErrorCode, .category its ErrorCategory."""
    code: ErrorCode | None
    category: ErrorCategory | None
    field: str | None
    index: int | None

class PlanningError(FfplanError):
    """plan() cannot plan this goal; .code is the ErrorCode (e.g. HOutOfRange)."""

class SystemParams:
    """Masses (kg), inertias (kg m^2) and lengths (m) of spacecraft + 2-link arm (Fig. 1, Table 1)."""
    def __init__(self, m: ArrayLike, I: ArrayLike, l: ArrayLike, r: ArrayLike) -> None: ...
    @staticmethod
    def paper_example() -> SystemParams:
        """Table 1 of the paper (r0 = 0)."""
    @property
    def m(self) -> NDArray[np.float64]: ...
    @property
    def I(self) -> NDArray[np.float64]: ...
    @property
    def l(self) -> NDArray[np.float64]: ...
    @property
    def r(self) -> NDArray[np.float64]: ...
    @property
    def total_mass(self) -> float: ...

class Peaks:
    """Peak magnitudes over a maneuver."""
    @property
    def q_dot(self) -> NDArray[np.float64]: ...
    @property
    def theta0_dot(self) -> float: ...
    @property
    def tau(self) -> NDArray[np.float64]: ...

class Trajectory:
    """A plan sampled at times t (Plan.sample); attribute and mapping access."""
    @property
    def t(self) -> NDArray[np.float64]: ...
    @property
    def theta(self) -> NDArray[np.float64]: ...
    @property
    def theta_dot(self) -> NDArray[np.float64]: ...
    @property
    def theta_ddot(self) -> NDArray[np.float64]: ...
    @property
    def q(self) -> NDArray[np.float64]: ...
    @property
    def q_dot(self) -> NDArray[np.float64]: ...
    @property
    def q_ddot(self) -> NDArray[np.float64]: ...
    @property
    def tau(self) -> NDArray[np.float64]: ...
    @property
    def u(self) -> NDArray[np.float64]: ...
    @property
    def v(self) -> NDArray[np.float64]: ...
    @property
    def w(self) -> NDArray[np.float64]: ...
    @property
    def h(self) -> NDArray[np.float64]: ...
    @staticmethod
    def keys() -> list[str]: ...
    def as_dict(self) -> dict[str, NDArray[np.float64]]: ...
    def __getitem__(self, key: str) -> NDArray[np.float64]: ...
    def __contains__(self, key: str) -> bool: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int: ...

class Plan:
    """A planned rest-to-rest maneuver (Section III.B, Eqs. 17, 25-31). Made by plan()."""
    @property
    def b(self) -> NDArray[np.float64]:
        """b_0..b_n of u(w) = sum b_i w^i (Eq. 28), n = degree (degree + 1 entries)."""
    @property
    def shape(self) -> NDArray[np.float64]:
        """The degree - 3 free coefficients; shape[0] is b4."""
    @property
    def b4(self) -> float: ...
    @property
    def degree(self) -> int: ...
    @property
    def T(self) -> float: ...
    @property
    def theta_in(self) -> NDArray[np.float64]: ...
    @property
    def theta_fin(self) -> NDArray[np.float64]: ...
    @property
    def branch(self) -> int: ...
    @property
    def turns(self) -> int: ...
    @property
    def h_min(self) -> float: ...
    @property
    def h_max(self) -> float: ...
    @property
    def w_at_h_min(self) -> float: ...
    @property
    def w_at_h_max(self) -> float: ...
    @property
    def h_in(self) -> float: ...
    @property
    def h_fin(self) -> float: ...
    @property
    def margin(self) -> float: ...
    @property
    def low_margin(self) -> bool: ...
    @property
    def alpha(self) -> NDArray[np.float64]: ...
    @property
    def uvw_in(self) -> tuple[float, float, float]: ...
    @property
    def uvw_fin(self) -> tuple[float, float, float]: ...
    @property
    def params(self) -> SystemParams: ...
    def peaks(self, n_samples: int = 2001) -> Peaks: ...
    def sample(self, t: ArrayLike) -> Trajectory:
        """State at times t (Eqs. 17a, 26, 28; torques by Eq. 1)."""

class GeneralPlan:
    """A maneuver for any mount point (r0 >= 0): method 'analytic' (corrected Eq. 19, Eqs. 17, 28-30) or 'numeric'.
    Attributes of the other method are None."""
    @property
    def method(self) -> str: ...
    @property
    def fallback(self) -> str | None: ...
    @property
    def fallback_code(self) -> ErrorCode | None: ...
    @property
    def T(self) -> float: ...
    @property
    def theta_in(self) -> NDArray[np.float64]: ...
    @property
    def theta_fin(self) -> NDArray[np.float64]: ...
    @property
    def params(self) -> SystemParams: ...
    @property
    def b4(self) -> float | None: ...
    @property
    def shape(self) -> NDArray[np.float64] | None: ...
    @property
    def degree(self) -> int | None: ...
    @property
    def margin(self) -> float | None: ...
    @property
    def low_margin(self) -> bool: ...
    @property
    def h_min(self) -> float | None: ...
    @property
    def h_max(self) -> float | None: ...
    @property
    def h_in(self) -> float | None: ...
    @property
    def h_fin(self) -> float | None: ...
    @property
    def v_min(self) -> float | None: ...
    @property
    def v_max(self) -> float | None: ...
    @property
    def w_at_v_min(self) -> float | None: ...
    @property
    def w_at_v_max(self) -> float | None: ...
    @property
    def w_at_h_min(self) -> float | None: ...
    @property
    def w_at_h_max(self) -> float | None: ...
    @property
    def v_annulus(self) -> tuple[float, float] | None: ...
    @property
    def g(self) -> NDArray[np.float64] | None: ...
    @property
    def e(self) -> NDArray[np.float64] | None: ...
    @property
    def w_in(self) -> float | None: ...
    @property
    def w_fin(self) -> float | None: ...
    @property
    def uvw_in(self) -> tuple[float, float, float] | None: ...
    @property
    def uvw_fin(self) -> tuple[float, float, float] | None: ...
    @property
    def sheet(self) -> int | None: ...
    @property
    def knots(self) -> NDArray[np.float64]:
        """theta at the 256 knots, shape (256, 3)."""
    @property
    def min_fold_distance(self) -> float | None: ...
    @property
    def max_knot_jump(self) -> float | None: ...
    @property
    def end_mismatch(self) -> float | None: ...
    @property
    def coefficients(self) -> NDArray[np.float64] | None: ...
    @property
    def residual(self) -> float | None: ...
    @property
    def iterations(self) -> int | None: ...
    def peaks(self, n_samples: int = 2001) -> Peaks: ...
    def sample(self, t: ArrayLike) -> Trajectory:
        """State at times t (torques by Eq. 1)."""

class AttitudeCheck:
    """What CVODE found integrating Eq. 4 along a plan."""
    @property
    def max_error(self) -> float: ...
    @property
    def final_error(self) -> float: ...
    @property
    def goal_error(self) -> float: ...
    @property
    def joint_goal_error(self) -> float: ...
    @property
    def theta0_final(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def rhs_evals(self) -> int: ...

def pfaffian(params: SystemParams, theta: ArrayLike) -> NDArray[np.float64]:
    """[P, Q, R] of Eqs. 5-6."""
def angular_momentum(params: SystemParams, theta: ArrayLike, theta_dot: ArrayLike) -> float | NDArray[np.float64]:
    """Eq. 4."""
def d_terms(params: SystemParams, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(d, D_j, D) of Appendix A, Eq. A1."""
def reduced_inertia(params: SystemParams, q: ArrayLike) -> NDArray[np.float64]:
    """H(q) of Eq. 1 (Eq. A2)."""
def coriolis(params: SystemParams, q: ArrayLike, q_dot: ArrayLike) -> NDArray[np.float64]:
    """C(q, q_dot) of Eq. 1 (Christoffel symbols of H)."""
def joint_torques(params: SystemParams, q: ArrayLike, q_dot: ArrayLike, q_ddot: ArrayLike) -> NDArray[np.float64]:
    """Eq. 1."""
def spacecraft_rate(params: SystemParams, q: ArrayLike, q_dot: ArrayLike) -> float | NDArray[np.float64]:
    """Eqs. 2-3."""
def cm_coefficients(params: SystemParams) -> NDArray[np.float64]:
    """alpha0..alpha3 of Eq. 22."""
def transform_forward(
    params: SystemParams, theta: ArrayLike, w_ref: ArrayLike | None = None
) -> tuple[float, float, float] | tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(u, v, w) of Eq. 25 (r0 = 0) or of the corrected Eq. 19 (r0 > 0: u = sum e_k theta_k, v = |Z|^2, w = arg Z)."""
def transform_inverse(
    params: SystemParams,
    u: ArrayLike,
    v: ArrayLike,
    w: ArrayLike,
    branch: int = 1,
    turns: int = 0,
    theta_guess: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Eq. 26 (r0 = 0); r0 > 0: Newton from theta_guess, (N,) inputs tracked by continuation."""
def plan(
    params: SystemParams,
    theta_in: ArrayLike,
    theta_fin: ArrayLike,
    T: float | None,
    b4: float | None = 1.0,
    degree: int = 4,
    shape: ArrayLike | None = None,
    method: Literal["auto", "analytic", "numeric"] = "auto",
    *,
    min_margin: float = 0.0,
    limits: Limits | None = None,
) -> Plan | GeneralPlan:
    """Eqs. 28-31 (r0 = 0: a Plan); r0 > 0 or method='numeric': a GeneralPlan; raises PlanningError.

    With limits having q_range and b4=None (r0 = 0), the shape of largest margin whose path keeps q1, q2 in range
    (JointRangeViolated with the joint, time and value when none does); other plans are checked against q_range.
    """
def verify_attitude(
    params: SystemParams | Plan | GeneralPlan | Maneuver | RetimedPlan | RetimedManeuver,
    plan: Plan | GeneralPlan | Maneuver | RetimedPlan | RetimedManeuver | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_check: int = 1001,
    max_steps: int = 200000,
) -> AttitudeCheck:
    """CVODE on zero momentum (Eq. 3) along the plan: verify_attitude(plan) or verify_attitude(params, plan)."""

class Verifier:
    """A reusable attitude check (verify_attitude) whose CVODE memory is kept between calls."""
    def __init__(
        self,
        params: SystemParams,
        rtol: float = 1e-10,
        atol: float = 1e-12,
        n_check: int = 1001,
        max_steps: int = 200000,
    ) -> None: ...
    @property
    def params(self) -> SystemParams: ...
    @property
    def rtol(self) -> float: ...
    @property
    def atol(self) -> float: ...
    @property
    def n_check(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    def verify(self, plan: Plan | GeneralPlan | RetimedPlan | Maneuver) -> AttitudeCheck: ...

class ActiveConstraint:
    """The constraint active at an interval end: 'h=+1', 'h=-1' (Eq. 27 at w), 'b4_min', 'b4_max' or 'none'."""
    @property
    def kind(self) -> str: ...
    @property
    def w(self) -> float:
        """w = theta1 (rad) where |h| = 1; nan for the b4 bounds."""

class Interval:
    """An open interval (lo, hi) of feasible b4 (Eqs. 27, 31)."""
    @property
    def lo(self) -> float: ...
    @property
    def hi(self) -> float: ...
    @property
    def at_lo(self) -> ActiveConstraint: ...
    @property
    def at_hi(self) -> ActiveConstraint: ...
    def contains(self, x: float) -> bool:
        """lo < x < hi."""

class ReachEnd:
    """One end of the reachable attitude interval."""
    @property
    def theta0(self) -> float: ...
    @property
    def b4(self) -> float: ...
    @property
    def lower(self) -> ActiveConstraint: ...
    @property
    def upper(self) -> ActiveConstraint: ...

class Reachability:
    """Reachable theta0_fin in (lo, hi), rad; single-segment physical bound (bound_lo, bound_hi)."""
    @property
    def lo(self) -> float: ...
    @property
    def hi(self) -> float: ...
    @property
    def at_lo(self) -> ReachEnd: ...
    @property
    def at_hi(self) -> ReachEnd: ...
    @property
    def bound_lo(self) -> float: ...
    @property
    def bound_hi(self) -> float: ...

class GeneralLimit:
    """What limits an end of a general-mount feasible set: 'v=rho_max^2', 'v=rho_min^2', 'fold', 'other_sheet', ..."""
    @property
    def kind(self) -> str: ...
    @property
    def w(self) -> float:
        """w = arg Z (rad) where v reaches the annulus edge; nan otherwise."""

class GeneralB4Interval:
    """Feasible b4 for r0 > 0: fold-checked (lo, hi) and the exact v-domain (v_lo, v_hi)."""
    @property
    def lo(self) -> float: ...
    @property
    def hi(self) -> float: ...
    @property
    def at_lo(self) -> GeneralLimit: ...
    @property
    def at_hi(self) -> GeneralLimit: ...
    @property
    def v_lo(self) -> float: ...
    @property
    def v_hi(self) -> float: ...
    @property
    def v_at_lo(self) -> GeneralLimit: ...
    @property
    def v_at_hi(self) -> GeneralLimit: ...
    @property
    def samples_ok(self) -> int: ...
    @property
    def samples(self) -> int: ...
    def contains(self, x: float) -> bool:
        """lo < x < hi."""

class GeneralReachInterval:
    """An interval (lo, hi) of theta0_fin, rad, with the GeneralLimit at each end."""
    @property
    def lo(self) -> float: ...
    @property
    def hi(self) -> float: ...
    @property
    def at_lo(self) -> GeneralLimit: ...
    @property
    def at_hi(self) -> GeneralLimit: ...
    @property
    def b4_mid(self) -> float: ...

class GeneralReachability:
    """Reachable theta0_fin for r0 > 0: checked components (intervals), v-domain components (v_intervals)."""
    @property
    def lo(self) -> float: ...
    @property
    def hi(self) -> float: ...
    @property
    def at_lo(self) -> GeneralLimit: ...
    @property
    def at_hi(self) -> GeneralLimit: ...
    @property
    def intervals(self) -> list[GeneralReachInterval]: ...
    @property
    def v_intervals(self) -> list[GeneralReachInterval]: ...
    @property
    def truncated(self) -> bool: ...
    @property
    def scan_lo(self) -> float: ...
    @property
    def scan_hi(self) -> float: ...
    @property
    def n_grid(self) -> int: ...

class AffineH:
    """h(s) = h0(s) + hx(s) (theta0_fin - x_ref) + hb(s) b4 (Eq. 31), polynomials in s = (w - w_in) / (w_fin - w_in)."""
    @property
    def x_ref(self) -> float: ...
    @property
    def h0(self) -> NDArray[np.float64]: ...
    @property
    def hx(self) -> NDArray[np.float64]: ...
    @property
    def hb(self) -> NDArray[np.float64]: ...
    @property
    def w_in(self) -> float: ...
    @property
    def w_fin(self) -> float: ...
    @property
    def u_in(self) -> float: ...
    @property
    def u_fin0(self) -> float: ...
    @property
    def alpha(self) -> NDArray[np.float64]: ...
    def __call__(self, s: ArrayLike, theta0_fin: float, b4: float) -> float | NDArray[np.float64]: ...

class Simulation:
    """Forward simulation of a plan's feed-forward torques (Eq. 1) by CVODE: reduced and full models."""
    @property
    def t(self) -> NDArray[np.float64]: ...
    @property
    def theta(self) -> NDArray[np.float64]: ...
    @property
    def theta_full(self) -> NDArray[np.float64]: ...
    @property
    def theta_plan(self) -> NDArray[np.float64]: ...
    @property
    def tau(self) -> NDArray[np.float64]: ...
    @property
    def cm_full(self) -> NDArray[np.float64]: ...
    @property
    def max_tracking_error(self) -> float: ...
    @property
    def final_attitude_error(self) -> float: ...
    @property
    def final_joint_error(self) -> float: ...
    @property
    def max_tracking_error_full(self) -> float | None: ...
    @property
    def final_attitude_error_full(self) -> float | None: ...
    @property
    def max_model_difference(self) -> float | None: ...
    @property
    def max_cm_drift(self) -> float | None: ...
    @property
    def steps(self) -> int: ...
    @property
    def steps_full(self) -> int: ...

def affine_h(params: SystemParams, theta_in: ArrayLike, theta1_fin: float, theta2_fin: float) -> AffineH:
    """h of Eq. 31, affine in (theta0_fin, b4) (Eq. 30 solved)."""
def b4_interval(
    params: SystemParams,
    theta_in: ArrayLike,
    theta_fin: ArrayLike,
    b4_bounds: tuple[float, float] | ArrayLike | None = None,
) -> Interval | GeneralB4Interval | None:
    """Feasible b4 for one goal (Eqs. 27, 31; r0 > 0: GeneralB4Interval); None when empty."""
def reachable_attitudes(
    params: SystemParams,
    theta_in: ArrayLike,
    theta1_fin: float,
    theta2_fin: float,
    b4_bounds: tuple[float, float] | ArrayLike | None = (-100.0, 100.0),
    degree: int = 4,
) -> Reachability | GeneralReachability | None:
    """Reachable theta0_fin (Eqs. 27, 31; r0 > 0: GeneralReachability); None when empty."""
def max_margin_b4(
    params: SystemParams,
    theta_in: ArrayLike,
    theta_fin: ArrayLike,
    b4_bounds: tuple[float, float] | ArrayLike | None = None,
) -> tuple[float, float]:
    """(b4, margin) maximising min_w (1 - |h(w)|) (Eqs. 27, 31); raises PlanningError."""
def max_margin_shape(
    params: SystemParams,
    theta_in: ArrayLike,
    theta_fin: ArrayLike,
    degree: int = 5,
    b4_bounds: tuple[float, float] | ArrayLike | None = None,
) -> tuple[NDArray[np.float64], float]:
    """(shape, margin) for u(w) of the given degree (Eqs. 27, 31); raises PlanningError."""
def simulate(
    params: SystemParams,
    plan: Plan | GeneralPlan | Maneuver | RetimedPlan | RetimedManeuver,
    true_params: SystemParams | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_out: int = 501,
    full_model: bool = True,
    max_steps: int = 500000,
    *,
    theta_start: ArrayLike | None = None,
) -> Simulation:
    """CVODE forward simulation of the feed-forward torques (Eq. 1 + Eq. 3; full three-body model)."""


def relative_angles(theta: ArrayLike) -> NDArray[np.float64]:
    """q1 = theta1 - theta0, q2 = theta2 - theta1 (rad)."""


def body_positions(params: SystemParams, theta: ArrayLike) -> dict[str, NDArray[np.float64]]:
    """c0, j1, c1, j2, c2, ee (m) with the system CM at the origin."""


def single_segment_bound(params: SystemParams, theta_in: ArrayLike, theta1_fin: float, theta2_fin: float) -> tuple[float, float]:
    """The physical limit of theta0_fin for any single monotone segment (CM mount), rad."""


# --- actuator and joint limits, time laws (bind_limits.cpp) ---
class Limits:
    """|tau_j| <= tau_max[j], |q_dot_j| <= q_dot_max[j], optional |q_ddot_j| <= q_ddot_max[j] and q_range."""
    def __init__(
        self,
        tau_max: ArrayLike,
        q_dot_max: ArrayLike,
        q_ddot_max: ArrayLike | None = None,
        q_range: tuple[tuple[float, float] | None, tuple[float, float] | None] | None = None,
    ) -> None: ...
    @property
    def tau_max(self) -> tuple[float, float]: ...
    @property
    def q_dot_max(self) -> tuple[float, float]: ...
    @property
    def q_ddot_max(self) -> tuple[float, float] | None: ...
    @property
    def q_range(self) -> tuple[tuple[float, float] | None, tuple[float, float] | None] | None: ...

class ActiveBound:
    """A bound reached by a time law: kind, joint (0 or 1), bound, span [t_start, t_end], usage."""
    @property
    def kind(self) -> str: ...
    @property
    def joint(self) -> int: ...
    @property
    def bound(self) -> float: ...
    @property
    def t_start(self) -> float: ...
    @property
    def t_end(self) -> float: ...
    @property
    def usage(self) -> float: ...

class MinimumDuration:
    """The shortest quintic timing of a plan's path under Limits."""
    @property
    def T(self) -> float: ...
    @property
    def active(self) -> ActiveBound: ...
    @property
    def plan(self) -> Plan: ...
    @property
    def usage(self) -> dict[str, tuple[float, float]]: ...

class RetimedPlan:
    """A plan's path with a time law under Limits (retime()); plan-like: T, sample(t), theta_in, theta_fin, params."""
    @property
    def T(self) -> float: ...
    @property
    def method(self) -> str: ...
    @property
    def theta_in(self) -> tuple[float, float, float]: ...
    @property
    def theta_fin(self) -> tuple[float, float, float]: ...
    @property
    def params(self) -> SystemParams: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def base(self) -> Plan: ...
    @property
    def active(self) -> list[ActiveBound]: ...
    @property
    def limiting(self) -> ActiveBound: ...
    @property
    def stretch(self) -> float: ...
    @property
    def window(self) -> float: ...
    @property
    def knots(self) -> NDArray[np.float64]: ...
    @property
    def knot_times(self) -> NDArray[np.float64]: ...
    @property
    def s_dot(self) -> NDArray[np.float64]: ...
    @property
    def s_ddot(self) -> NDArray[np.float64]: ...
    def time_at(self, s: ArrayLike) -> float | NDArray[np.float64]: ...
    def law(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def sample(self, t: ArrayLike) -> Trajectory: ...

def minimum_duration(plan: Plan, limits: Limits) -> MinimumDuration:
    """Shortest T of the quintic law (Eq. 17a) on the plan's path under limits (scaling laws, Eq. 1)."""

def retime(
    plan: Plan | Maneuver, limits: Limits, method: str = "time_optimal", n_knots: int = 1001, window: float | None = None
) -> RetimedPlan | RetimedManeuver:
    """The plan's path with a time-optimal (TOPP-RA), smoothed or minimum-duration quintic law under limits; a
    Maneuver gets every segment re-timed (a RetimedManeuver)."""


class Maneuver:
    """Several rest-to-rest segments (Plans of Eqs. 17, 28-31 for r0 = 0, GeneralPlans for r0 > 0), at rest at every
    junction. Made by plan_maneuver()."""
    @property
    def segments(self) -> list[Plan] | list[GeneralPlan]: ...
    @property
    def waypoints(self) -> NDArray[np.float64]: ...
    @property
    def segment_times(self) -> NDArray[np.float64]: ...
    @property
    def T(self) -> float: ...
    @property
    def theta_in(self) -> NDArray[np.float64]: ...
    @property
    def theta_fin(self) -> NDArray[np.float64]: ...
    @property
    def turns(self) -> int: ...
    @property
    def lower_bound_segments(self) -> int: ...
    @property
    def margin(self) -> float: ...
    @property
    def params(self) -> SystemParams: ...
    @property
    def mount(self) -> str: ...
    @property
    def limits(self) -> Limits | None: ...
    @property
    def active(self) -> list[ActiveBound] | None: ...
    def sample(self, t: ArrayLike) -> Trajectory:
        """State at times t, fields as Plan.sample (Eq. 26; torques by Eq. 1)."""
    def __len__(self) -> int: ...

class RetimedManeuver:
    """A Maneuver with every segment re-timed under limits (made by retime()); same paths and final attitude."""
    @property
    def method(self) -> str: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def maneuver(self) -> Maneuver: ...
    @property
    def segment_durations(self) -> NDArray[np.float64]: ...
    @property
    def waypoints(self) -> NDArray[np.float64]: ...
    @property
    def segment_times(self) -> NDArray[np.float64]: ...
    @property
    def T(self) -> float: ...
    @property
    def theta_in(self) -> NDArray[np.float64]: ...
    @property
    def theta_fin(self) -> NDArray[np.float64]: ...
    @property
    def turns(self) -> int: ...
    @property
    def lower_bound_segments(self) -> int: ...
    @property
    def params(self) -> SystemParams: ...
    @property
    def mount(self) -> str: ...
    @property
    def active(self) -> list[ActiveBound] | None: ...
    def sample(self, t: ArrayLike) -> Trajectory:
        """State at times t, fields as Plan.sample (the path at s(t), torques by Eq. 1)."""
    def __len__(self) -> int: ...

def plan_maneuver(
    params: SystemParams,
    theta_in: ArrayLike,
    theta_fin: ArrayLike,
    *,
    q_range: ArrayLike | None = None,
    max_segments: int = 4,
    T: float | None = None,
    wrap: bool = True,
    limits: Limits | None = None,
) -> Maneuver:
    """A maneuver of the fewest rest-to-rest segments (Eqs. 7, 25a; either mount) to any attitude within joint ranges,
    optionally timed under limits."""
