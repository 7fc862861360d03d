"""Studies built from the core's calls (orchestration only; the physics is ``ffplan._core``).

``sensitivity``: how far a feed-forward plan misses its goal when the real system differs from the
planning model. Each case is one forward simulation (``simulate``: CVODE on Eq. 1 + Eq. 3) of the
plan's torques applied to a system with one parameter scaled by (1 + fraction).
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

from . import _core
from ._core import GeneralPlan, Plan, SystemParams, simulate

__all__ = ["SensitivityRecord", "sensitivity", "PARAM_FIELDS", "perturbed"]

#: parameter names accepted by ``sensitivity`` -> (SystemParams field, index)
PARAM_FIELDS = {f"{g}{i}": (g, i) for g in ("m", "I", "l", "r") for i in range(3)}

_DEFAULT_FRACTIONS = (-0.1, -0.05, -0.01, 0.01, 0.05, 0.1)
_DEFAULT_NAMES = ("m0", "I0", "m2", "I2")


class SensitivityRecord(NamedTuple):
    """One case of ``sensitivity``: the true ``name`` is the planning value times (1 + ``fraction``)."""

    name: str
    fraction: float
    final_attitude_error: float  #: |theta0(T) - theta0_fin|, rad (reduced model, Eq. 1 + Eq. 3)
    final_joint_error: float  #: max_j |q_j(T) - q_j_fin|, rad (q1 = theta1 - theta0, q2 = theta2 - theta1)


def perturbed(params: SystemParams, name: str, fraction: float) -> SystemParams:
    """A copy of params with parameter ``name`` (m0..m2, I0..I2, l0..l2, r0..r2) scaled by (1 + fraction)."""
    if name not in PARAM_FIELDS:
        raise ValueError(f"names: unknown parameter {name!r} (expected one of {', '.join(PARAM_FIELDS)})")
    group, idx = PARAM_FIELDS[name]
    fields = {g: getattr(params, g).copy() for g in ("m", "I", "l", "r")}
    fields[group][idx] *= 1.0 + fraction
    return SystemParams(**fields)


def sensitivity(
    params: SystemParams,
    plan: Plan | GeneralPlan,
    fractions: Sequence[float] = _DEFAULT_FRACTIONS,
    names: Sequence[str] = _DEFAULT_NAMES,
) -> list[SensitivityRecord]:
    """Final errors of the plan's feed-forward torques (Eq. 1) on mis-modelled systems.

    For every parameter in ``names`` and every relative error in ``fractions``, the plan's torques
    (computed with ``params`` = plan.params) drive a system whose parameter is scaled by (1 + fraction),
    from rest at theta_in, integrated by CVODE (``simulate``, reduced model Eq. 1 + Eq. 3). With the arm
    on the spacecraft CM (r0 = 0), I0 theta0_ddot = -tau_1, so an I0 error e gives an attitude error of
    |theta0_fin - theta0_in| * e / (1 + e) whatever the arm does.

    Parameters
    ----------
    params : SystemParams
        The planning model (plan.params).
    plan : Plan or GeneralPlan
        The plan whose torques are applied (any mount point).
    fractions : sequence of float, default (-0.1, -0.05, -0.01, 0.01, 0.05, 0.1)
        Relative parameter errors, each finite and > -1.
    names : sequence of str, default ('m0', 'I0', 'm2', 'I2')
        Parameters to perturb, among m0..m2, I0..I2, l0..l2, r0..r2.

    Returns
    -------
    list of SensitivityRecord
        One record per case, in the order names x fractions; errors in rad.

    Raises
    ------
    ValueError
        For an unknown name, a string instead of a sequence of names, or a fraction that is not a finite
        real number > -1.
    """
    if isinstance(names, str):
        raise ValueError(f"names must be a sequence of parameter names, got the string {names!r}")
    names = list(names)
    fracs = []
    for f in fractions:
        if isinstance(f, bool) or not isinstance(f, (int, float, np.floating, np.integer)):
            raise ValueError(f"fractions must be real numbers, got {f!r}")
        f = float(f)
        if not math.isfinite(f) or not f > -1.0:
            raise ValueError(f"fractions must be finite and > -1 (the parameter must stay positive), got {f:g}")
        fracs.append(f)
    for n in names:
        if n not in PARAM_FIELDS:
            raise ValueError(f"names: unknown parameter {n!r} (expected one of {', '.join(PARAM_FIELDS)})")
    q_fin = _core.relative_angles(np.asarray(plan.theta_fin))
    out = []
    for n in names:
        for f in fracs:
            sim = simulate(params, plan, true_params=perturbed(params, n, f), full_model=False, n_out=2)
            q_T = _core.relative_angles(sim.theta[-1])
            out.append(SensitivityRecord(n, f, float(sim.final_attitude_error), float(np.max(np.abs(q_T - q_fin)))))
    return out
