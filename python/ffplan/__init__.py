"""ffplan: configuration planning for planar free-floating space robots.

Python interface to the ffplan C++ core, after Papadopoulos & Nanos, "On Configuration Planning
for Free-floating Space Robots": a spacecraft (body 0) carrying a 2-link arm (bodies 1, 2),
zero angular momentum (Eq. 4), the CM-mount transform (Eqs. 25-27) and the polynomial planner
(Eqs. 28-31), with an independent SUNDIALS CVODE check of the attitude.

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
"""
from ._core import (
    AttitudeCheck,
    ErrorCode,
    FfplanError,
    Peaks,
    Plan,
    PlanningError,
    SystemParams,
    Trajectory,
    __version__,
    angular_momentum,
    cm_coefficients,
    coriolis,
    d_terms,
    joint_torques,
    pfaffian,
    plan,
    reduced_inertia,
    spacecraft_rate,
    transform_forward,
    transform_inverse,
    verify_attitude,
)

__all__ = [
    "AttitudeCheck",
    "ErrorCode",
    "FfplanError",
    "Peaks",
    "Plan",
    "PlanningError",
    "SystemParams",
    "Trajectory",
    "__version__",
    "angular_momentum",
    "cm_coefficients",
    "coriolis",
    "d_terms",
    "joint_torques",
    "pfaffian",
    "plan",
    "reduced_inertia",
    "spacecraft_rate",
    "transform_forward",
    "transform_inverse",
    "verify_attitude",
]
