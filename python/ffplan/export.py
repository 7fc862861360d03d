"""Exports of a plan for flight and robotics software (formatting only; the numbers come from ``Plan.sample``).

- ``sample_at_rate(plan, hz)``: the trajectory at a fixed control rate, the last sample exactly at T.
- ``csv_text(traj)``: one row per sample, headers with units (``theta0_rad``, ``tau1_Nm``; see ``CSV_COLUMNS``).
- ``ros_joint_trajectory_yaml(traj)``: a ROS 2 ``trajectory_msgs/JointTrajectory`` message as YAML (the arm
  joints q1 = theta1 - theta0, q2 = theta2 - theta1: positions, velocities, accelerations, effort,
  time_from_start {sec, nanosec}).
- ``aem_text(traj)``: the spacecraft attitude as a CCSDS Attitude Ephemeris Message (AEM 1.0, KVN): the
  rotation theta0 about the plane normal z as a quaternion (scalar last).

Units: seconds, radians, N m, SI.
"""
from __future__ import annotations

import datetime as _dt
import math
from typing import NamedTuple, Sequence

import numpy as np

from ._core import GeneralPlan, Maneuver, Plan, RetimedPlan, Trajectory

__all__ = ["CSV_COLUMNS", "MAX_SAMPLES", "Column", "sample_at_rate", "rate_times", "csv_text",
           "ros_joint_trajectory_yaml", "aem_text", "JOINT_NAMES", "DEFAULT_EPOCH"]

#: the largest number of samples an export makes (about 80 MB of CSV)
MAX_SAMPLES = 1_000_000


def rate_times(T: float, hz: float) -> np.ndarray:
    """Sample times of a control rate: 0, 1/hz, 2/hz, ... and T itself as the last sample.

    The step is 1/hz everywhere except the last one, which is shorter when T is not a multiple of 1/hz;
    a grid time within 1e-9 of a step from T is replaced by T (never two samples closer than that).

    Parameters
    ----------
    T : float
        Duration of the maneuver, s (finite, > 0).
    hz : float
        Control rate, Hz (finite, > 0; at most MAX_SAMPLES samples over T).

    Returns
    -------
    numpy.ndarray
        The times, s, shape (n,), with t[0] = 0 and t[-1] = T exactly.

    Raises
    ------
    ValueError
        hz or T not a finite number > 0, or more than MAX_SAMPLES samples.
    """
    if isinstance(hz, bool) or not isinstance(hz, (int, float, np.integer, np.floating)):
        raise ValueError(f"hz must be a number, got {hz!r}")
    hz = float(hz)
    if not (math.isfinite(hz) and hz > 0):
        raise ValueError(f"hz must be finite and > 0, got {hz:g}")
    T = float(T)
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"T must be finite and > 0, got {T:g}")
    steps = T * hz
    if not steps < MAX_SAMPLES:
        raise ValueError(f"hz = {hz:g} gives {steps:.3g} samples over T = {T:g} s: at most {MAX_SAMPLES}")
    k = np.arange(int(math.floor(steps)) + 1, dtype=float)
    t = k / hz
    if T - t[-1] <= 1e-9 * (1.0 / hz):  # the grid ends on T (up to rounding): make it T exactly
        t[-1] = T
    else:
        t = np.append(t, T)
    return t


def sample_at_rate(plan: Plan | GeneralPlan | Maneuver | RetimedPlan, hz: float) -> Trajectory:
    """The plan sampled at a fixed control rate: times 0, 1/hz, 2/hz, ... and exactly T last.

    Parameters
    ----------
    plan : ffplan.Plan or ffplan.GeneralPlan
        The plan to sample.
    hz : float
        Control rate, Hz (finite, > 0).

    Returns
    -------
    ffplan.Trajectory
        ``plan.sample(rate_times(plan.T, hz))``.

    Raises
    ------
    ValueError
        A bad hz (see ``rate_times``).
    """
    return plan.sample(rate_times(plan.T, hz))


class Column(NamedTuple):
    name: str  #: the CSV header (quantity and unit)
    field: str  #: the Trajectory attribute
    index: int | None  #: the column of a 2-D attribute, None for a 1-D one
    meaning: str


def _columns() -> list[Column]:
    cols = [Column("t_s", "t", None, "time from the start of the maneuver, s")]
    bodies = ("spacecraft", "upper arm (link 1)", "forearm (link 2)")
    for suffix, unit, what in (("", "rad", "absolute angle of the {} (inertial x axis to its body axis), rad"),
                               ("_dot", "rad_s", "rate of theta{j}, rad/s"),
                               ("_ddot", "rad_s2", "acceleration of theta{j}, rad/s^2")):
        for j in range(3):
            cols.append(Column(f"theta{j}{suffix}_{unit}", f"theta{suffix}", j, what.format(bodies[j], j=j)))
    joint = ("q1 = theta1 - theta0 (joint 1, spacecraft to upper arm), rad", "q2 = theta2 - theta1 (joint 2, upper "
             "arm to forearm), rad")
    for suffix, unit, what in (("", "rad", "{}"), ("_dot", "rad_s", "rate of q{j}, rad/s"),
                               ("_ddot", "rad_s2", "acceleration of q{j}, rad/s^2")):
        for j in range(2):
            cols.append(Column(f"q{j + 1}{suffix}_{unit}", f"q{suffix}", j, what.format(joint[j], j=j + 1)))
    cols += [Column("tau1_Nm", "tau", 0, "torque of joint 1 on the upper arm (Eq. 1), N m"),
             Column("tau2_Nm", "tau", 1, "torque of joint 2 on the forearm (Eq. 1), N m"),
             Column("u_kgm2rad", "u", None, "transform variable u (Eq. 25a; sum e_k theta_k for r0 > 0), kg m^2 rad"),
             Column("v_kgm2", "v", None, "transform variable v = -du/dw (Eqs. 17c, 29; |Z|^2 for r0 > 0), kg m^2"),
             Column("w_rad", "w", None, "path parameter w (theta1 for r0 = 0, arg Z for r0 > 0), rad"),
             Column("h", "h", None, "h(w) of Eq. 31 (dimensionless; the path is feasible while |h| < 1)")]
    return cols


#: the CSV columns in order: header, Trajectory attribute, column index, meaning
CSV_COLUMNS: list[Column] = _columns()


def _matrix(traj) -> np.ndarray:
    cols = []
    for c in CSV_COLUMNS:
        a = np.asarray(getattr(traj, c.field), dtype=float)
        cols.append(a if c.index is None else a[:, c.index])
    return np.column_stack(cols)


def csv_text(traj: Trajectory) -> str:
    """The trajectory as CSV text: a header of CSV_COLUMNS names (units in the names), one row per sample.

    Parameters
    ----------
    traj : ffplan.Trajectory
        Samples of a plan (``Plan.sample`` or ``sample_at_rate``).

    Returns
    -------
    str
        The CSV (CRLF line ends); numbers with 17 significant digits, so they read back to the same doubles.
    """
    data = _matrix(traj)
    lines = [",".join(c.name for c in CSV_COLUMNS)]
    lines += [",".join(f"{x:.17g}" for x in row) for row in data]
    return "\r\n".join(lines) + "\r\n"


#: the arm joints in the ROS export (q1, q2 of the CSV)
JOINT_NAMES = ("joint1", "joint2")


def _sec_nanosec(t: float) -> tuple[int, int]:
    sec = math.floor(t)
    ns = int(round((t - sec) * 1e9))
    if ns >= 1_000_000_000:
        sec, ns = sec + 1, ns - 1_000_000_000
    return int(sec), ns


def _flow(xs) -> str:
    return "[" + ", ".join(repr(float(x)) for x in xs) + "]"


def ros_joint_trajectory_yaml(traj: Trajectory, joint_names: Sequence[str] = JOINT_NAMES, frame_id: str = "") -> str:
    """A ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as YAML (the layout of ``ros2 topic echo``).

    Parameters
    ----------
    traj : ffplan.Trajectory
        Samples of a plan.
    joint_names : sequence of 2 str
        Names of the arm joints q1 = theta1 - theta0 and q2 = theta2 - theta1 (default: joint1, joint2).
    frame_id : str
        The header's frame_id (default: empty).

    Returns
    -------
    str
        YAML text: header (stamp zero: a relative trajectory), joint_names, and points with positions (rad),
        velocities (rad/s), accelerations (rad/s^2), effort (joint torques, N m) and time_from_start
        {sec, nanosec}. ``yaml.safe_load`` reads it.
    """
    names = [str(n) for n in joint_names]
    if len(names) != 2:
        raise ValueError(f"joint_names must name the 2 arm joints, got {len(names)} names")
    out = ["header:", "  stamp:", "    sec: 0", "    nanosec: 0", f"  frame_id: {_yaml_str(frame_id)}",
           "joint_names:"]
    out += [f"- {_yaml_str(n)}" for n in names]
    out.append("points:")
    q, qd, qdd, tau = (np.asarray(getattr(traj, k), dtype=float) for k in ("q", "q_dot", "q_ddot", "tau"))
    for i, t in enumerate(np.asarray(traj.t, dtype=float)):
        sec, ns = _sec_nanosec(float(t))
        out += [f"- positions: {_flow(q[i])}", f"  velocities: {_flow(qd[i])}",
                f"  accelerations: {_flow(qdd[i])}", f"  effort: {_flow(tau[i])}",
                "  time_from_start:", f"    sec: {sec}", f"    nanosec: {ns}"]
    return "\n".join(out) + "\n"


def _yaml_str(s: str) -> str:
    return "'" + str(s).replace("'", "''") + "'"


#: the default epoch of t = 0 in the AEM (the J2000 epoch, UTC)
DEFAULT_EPOCH = _dt.datetime(2000, 1, 1, 12, 0, 0)


def _epoch_text(epoch: _dt.datetime, t: float) -> str:
    """epoch + t as CCSDS ASCII time code A (YYYY-MM-DDThh:mm:ss.fffffffff), to the nanosecond."""
    sec, ns = _sec_nanosec(t)
    e = epoch + _dt.timedelta(seconds=sec)
    ns_total = e.microsecond * 1000 + ns
    e = e.replace(microsecond=0) + _dt.timedelta(seconds=ns_total // 1_000_000_000)
    return e.strftime("%Y-%m-%dT%H:%M:%S") + f".{ns_total % 1_000_000_000:09d}"


def aem_text(traj: Trajectory, *, epoch: _dt.datetime = DEFAULT_EPOCH, object_name: str = "SPACECRAFT",
             object_id: str = "FFPLAN-1", ref_frame: str = "EME2000", originator: str = "ffplan",
             creation_date: _dt.datetime | None = None, comment: str | None = None) -> str:
    """The spacecraft attitude theta0(t) as a CCSDS Attitude Ephemeris Message (AEM version 1.0, KVN text).

    One data line per sample: the epoch (``epoch`` + t, UTC) and the quaternion of the rotation by theta0 about
    the plane normal z, q = (0, 0, sin(theta0 / 2), cos(theta0 / 2)) (QUATERNION_TYPE = LAST: scalar last),
    from ``ref_frame`` (the inertial frame whose x-y plane is the plane of motion) to the spacecraft body frame
    SC_BODY_1 (ATTITUDE_DIR = A2B). The half angle is taken directly, so the quaternions are continuous in time.

    Parameters
    ----------
    traj : ffplan.Trajectory
        Samples of a plan.
    epoch : datetime.datetime
        UTC time of t = 0 (naive, UTC; default DEFAULT_EPOCH, J2000).
    object_name, object_id, ref_frame, originator : str
        The message's OBJECT_NAME, OBJECT_ID, REF_FRAME_A and ORIGINATOR (single-line, no '=').
    creation_date : datetime.datetime, optional
        CREATION_DATE (default: now, UTC).
    comment : str, optional
        COMMENT lines of the metadata block.

    Returns
    -------
    str
        The AEM: header, META_START ... META_STOP, DATA_START ... DATA_STOP.

    Raises
    ------
    ValueError
        A name that is empty or would break the KVN syntax.
    """
    theta0 = np.asarray(traj.theta, dtype=float)[:, 0]
    t = np.asarray(traj.t, dtype=float)
    if creation_date is None:
        creation_date = _dt.datetime.now(_dt.timezone.utc).replace(tzinfo=None)
    for name, value in (("object_name", object_name), ("object_id", object_id), ("ref_frame", ref_frame),
                        ("originator", originator)):
        if not value or any(c in str(value) for c in "\r\n="):
            raise ValueError(f"{name} must be a non-empty single-line text without '=', got {value!r}")
    start, stop = _epoch_text(epoch, float(t[0])), _epoch_text(epoch, float(t[-1]))
    lines = ["CCSDS_AEM_VERS = 1.0",
             "COMMENT attitude of the spacecraft (body 0) of an ffplan maneuver: rotation theta0 about the plane",
             "COMMENT normal z of REF_FRAME_A; epochs are the epoch of t = 0 plus the maneuver time t",
             f"CREATION_DATE = {creation_date.strftime('%Y-%m-%dT%H:%M:%S')}",
             f"ORIGINATOR = {originator}",
             "",
             "META_START"]
    if comment:
        lines += [f"COMMENT {ln}" for ln in str(comment).splitlines()]
    lines += [f"OBJECT_NAME = {object_name}",
              f"OBJECT_ID = {object_id}",
              f"REF_FRAME_A = {ref_frame}",
              "REF_FRAME_B = SC_BODY_1",
              "ATTITUDE_DIR = A2B",
              "TIME_SYSTEM = UTC",
              f"START_TIME = {start}",
              f"USEABLE_START_TIME = {start}",
              f"USEABLE_STOP_TIME = {stop}",
              f"STOP_TIME = {stop}",
              "ATTITUDE_TYPE = QUATERNION",
              "QUATERNION_TYPE = LAST",
              "META_STOP",
              "",
              "DATA_START"]
    half = 0.5 * theta0
    s, c = np.sin(half), np.cos(half)
    for ti, si, ci in zip(t, s, c):
        lines.append(f"{_epoch_text(epoch, float(ti))} {0.0:.16e} {0.0:.16e} {si:.16e} {ci:.16e}")
    lines.append("DATA_STOP")
    return "\n".join(lines) + "\n"
