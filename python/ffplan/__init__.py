"""ffplan: configuration planning for planar free-floating space robots.

Python interface to the ffplan C++ core, after Papadopoulos & Nanos, "On Configuration Planning
for Free-floating Space Robots": a spacecraft (body 0) carrying a 2-link arm (bodies 1, 2),
zero angular momentum (Eq. 4), the CM-mount transform (Eqs. 25-27), the polynomial planner
(Eqs. 28-31) with its exact reachable attitudes and b4 ranges, and independent SUNDIALS CVODE checks:
of the attitude (Eq. 3) and a forward simulation of the feed-forward torques (Eq. 1).
The same names serve an arm mounted anywhere on the spacecraft (r0 > 0): the corrected Eq. 19
transform (u = sum e_k theta_k, v = |Z|^2, w = arg Z; docs/general_mount.md), plan() returning a
GeneralPlan (analytic, or the numeric planner when the analytic one refuses), and the general
reachability and b4 intervals; the functions dispatch on r0.

All physics is computed in C++ (``ffplan._core``); this package converts, formats and plots.
Units: radians, seconds, SI. Degrees appear only in the command line (``ffplan --help``) and
config files, where the option names say ``_deg``.

Example::

    import numpy as np, ffplan
    p = ffplan.SystemParams.paper_example()                    # Table 1
    d = np.deg2rad
    pl = ffplan.plan(p, d([10, 40, 45]), d([-45, 60, 70]), T=10.0, b4=1.0)
    traj = pl.sample(np.linspace(0, pl.T, 201))                 # traj.theta: (201, 3), rad
    chk = ffplan.verify_attitude(p, pl)                         # chk.max_error, rad
    R = ffplan.reachable_attitudes(p, d([10, 40, 45]), d(60), d(70))  # R.lo, R.hi: theta0_fin, rad
    best = ffplan.plan(p, d([10, 40, 45]), d([-45, 60, 70]), T=10.0, b4=None)  # maximum margin
    sim = ffplan.simulate(p, pl)                                # sim.max_tracking_error, rad
    po = ffplan.SystemParams(p.m, p.I, p.l, [0.5, 0.5, 0.5])    # arm mounted 0.5 m from the CM
    gp = ffplan.plan(po, d([10, 40, 45]), d([-45, 60, 70]), T=10.0)  # gp.method: 'numeric' (fallback)
"""
from ._core import (
    ActiveBound,
    ActiveConstraint,
    AffineH,
    AttitudeCheck,
    ERROR_CATEGORIES,
    ErrorCategory,
    ErrorCode,
    FfplanError,
    GeneralB4Interval,
    GeneralLimit,
    GeneralPlan,
    GeneralReachInterval,
    GeneralReachability,
    Interval,
    Limits,
    Maneuver,
    MinimumDuration,
    Peaks,
    Plan,
    PlanningError,
    ReachEnd,
    Reachability,
    RetimedManeuver,
    RetimedPlan,
    Simulation,
    SystemParams,
    Trajectory,
    __version__,
    affine_h,
    angular_momentum,
    b4_interval,
    body_positions,
    cm_coefficients,
    coriolis,
    d_terms,
    joint_torques,
    max_margin_b4,
    max_margin_shape,
    minimum_duration,
    pfaffian,
    plan,
    plan_maneuver,
    reachable_attitudes,
    reduced_inertia,
    relative_angles,
    retime,
    simulate,
    single_segment_bound,
    spacecraft_rate,
    transform_forward,
    transform_inverse,
    Verifier,
    verify_attitude,
)
from .analysis import SensitivityRecord, sensitivity

__all__ = [
    "ActiveBound",
    "ActiveConstraint",
    "AffineH",
    "AttitudeCheck",
    "ERROR_CATEGORIES",
    "ErrorCategory",
    "ErrorCode",
    "FfplanError",
    "GeneralB4Interval",
    "GeneralLimit",
    "GeneralPlan",
    "GeneralReachInterval",
    "GeneralReachability",
    "Interval",
    "Limits",
    "Maneuver",
    "MinimumDuration",
    "Peaks",
    "Plan",
    "PlanningError",
    "ReachEnd",
    "Reachability",
    "RetimedManeuver",
    "RetimedPlan",
    "SensitivityRecord",
    "Simulation",
    "SystemParams",
    "Trajectory",
    "affine_h",
    "angular_momentum",
    "b4_interval",
    "body_positions",
    "cm_coefficients",
    "coriolis",
    "d_terms",
    "joint_torques",
    "max_margin_b4",
    "max_margin_shape",
    "minimum_duration",
    "pfaffian",
    "plan",
    "plan_maneuver",
    "reachable_attitudes",
    "reduced_inertia",
    "relative_angles",
    "retime",
    "sensitivity",
    "simulate",
    "single_segment_bound",
    "spacecraft_rate",
    "transform_forward",
    "transform_inverse",
    "Verifier",
    "verify_attitude",
    "__version__",
]
