"""Figures of a plan, after the paper's Figs. 2-6, and an animated GIF of the motion.

Only drawing happens here: the angles, rates and torques come from the C++ core through
``Plan.sample``. Body positions for drawing are placed from the angles with the geometry of the
paper's Fig. 1, with the spacecraft CM put where the system CM stays at the origin (zero momentum).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from . import _core  # noqa: E402

__all__ = ["body_positions", "spacecraft_half_side", "plot_all", "figure_makers", "write_gif", "FIGURES", "reach_map_figure",
           "sensitivity_figure", "segment_marks", "joint_angles_figure", "maneuver_map_figure"]

#: file name -> what it reproduces
FIGURES = {
    "fig2_motion.png": "Fig. 2: motion snapshots of the space manipulator",
    "fig3_angles.png": "Fig. 3: absolute angles",
    "fig4_rates.png": "Fig. 4: joint rates and spacecraft rate",
    "fig5_tau2_forearm.png": "Fig. 5: torque on the forearm",
    "fig6_tau1_upper_arm.png": "Fig. 6: torque on the upper arm",
}

_C_SC, _C_L1, _C_L2 = "#4d4d4d", "#1f77b4", "#d62728"
_C_START, _C_GOAL = "#2ca02c", "#9467bd"
_C_WAY = "#ff7f0e"  # waypoints of a maneuver


def segment_marks(plan):
    """The junctions of a plan-like object made of segments (an ``ffplan.Maneuver``): their times and poses.

    Parameters
    ----------
    plan : ffplan.Plan, ffplan.GeneralPlan, ffplan.Maneuver or any object with ``T``
        The plan; only objects with ``segment_times`` and ``waypoints`` have junctions.

    Returns
    -------
    tuple of numpy.ndarray or None
        (times (k + 1,), s, from 0 to T; waypoints (k + 1, 3), rad, from the start to the end), or None for a
        plan of one segment.
    """
    times, way = getattr(plan, "segment_times", None), getattr(plan, "waypoints", None)
    if times is None or way is None:
        return None
    return np.asarray(times, dtype=float), np.asarray(way, dtype=float)


def _mark_segments(ax, plan, label=True):
    """Segment boundaries of a maneuver as thin vertical lines on a time plot (one legend entry)."""
    marks = segment_marks(plan)
    if marks is None:
        return
    for k, t in enumerate(marks[0][1:-1]):
        ax.axvline(t, color=_C_WAY, lw=0.9, ls=(0, (2, 2)), alpha=0.9, zorder=1,
                   label="segment boundary (waypoint)" if label and k == 0 else None)


def body_positions(params, theta) -> dict[str, np.ndarray]:
    """Drawing positions (m) for absolute angles theta ((3,) or (N, 3), rad): ``ffplan.body_positions``.

    Returns c0, c1, c2 (body CMs), j1, j2 (joints) and ee (end effector), each (2,) or (N, 2), laid out as in
    the paper's Fig. 1 with the system CM at the origin.
    """
    return _core.body_positions(params, np.asarray(theta, dtype=float))


def spacecraft_half_side(params) -> float:
    """Half the side of the square drawn for the spacecraft: l0 when given, else 0.5 m."""
    return float(params.l[0]) if params.l[0] > 0 else 0.5


def _box(c0, theta0, half):
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * half
    c, s = np.cos(theta0), np.sin(theta0)
    rot = np.array([[c, -s], [s, c]])
    return corners @ rot.T + c0


def _draw_pose(ax, params, theta, *, color_sc=_C_SC, color1=_C_L1, color2=_C_L2, alpha=1.0, ls="-", lw=4.0,
               label=None, zorder=2):
    pos = body_positions(params, theta)
    half = spacecraft_half_side(params)
    box = Polygon(_box(pos["c0"], theta[0], half), closed=True, facecolor=color_sc if ls == "-" else "none",
                  edgecolor=color_sc, alpha=0.18 * alpha if ls == "-" else alpha, lw=1.5, ls=ls, zorder=zorder)
    ax.add_patch(box)
    if ls == "-":
        ax.add_patch(Polygon(_box(pos["c0"], theta[0], half), closed=True, facecolor="none", edgecolor=color_sc,
                             alpha=alpha, lw=1.5, zorder=zorder))
        # body axis of the spacecraft: shows theta0
        tip = pos["c0"] + half * np.array([np.cos(theta[0]), np.sin(theta[0])])
        ax.plot(*np.stack([pos["c0"], tip]).T, color=color_sc, lw=1.0, alpha=alpha, zorder=zorder)
        if params.r[0] > 0:  # joint 1 sits r0 along the body x-axis: mark the spacecraft CM it is offset from
            ax.plot(*pos["c0"], "x", color=color_sc, ms=5, mew=1.2, alpha=alpha, zorder=zorder + 2)
    ax.plot(*np.stack([pos["j1"], pos["j2"]]).T, color=color1, lw=lw, alpha=alpha, ls=ls, solid_capstyle="round",
            zorder=zorder + 1, label=label)
    ax.plot(*np.stack([pos["j2"], pos["ee"]]).T, color=color2, lw=lw, alpha=alpha, ls=ls, solid_capstyle="round",
            zorder=zorder + 1)
    ax.plot(*np.stack([pos["j1"], pos["j2"]]).T, "o", color="k", ms=3.5, alpha=alpha, zorder=zorder + 2)
    ax.plot(*pos["ee"], "s", color=color2, ms=4, alpha=alpha, zorder=zorder + 2)
    return pos


def _workspace_limits(params, thetas):
    pts = []
    half = spacecraft_half_side(params)
    for th in thetas:
        pos = body_positions(params, th)
        pts.append(_box(pos["c0"], th[0], half))
        pts.extend([pos[k][None, :] for k in ("j1", "j2", "ee")])
    pts = np.vstack(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.15 * max(hi - lo)
    return lo - pad, hi + pad


def _deg(x):
    return np.rad2deg(x)


def _plan_label(params, plan) -> str:
    """How the plan was made, for titles: b4 (analytic) or 'numeric planner'; the mount point when r0 > 0."""
    marks = segment_marks(plan)
    if marks is not None:
        n = len(marks[0]) - 1
        return f"maneuver of {n} segment{'s' if n != 1 else ''}, {n - 1} waypoint{'s' if n != 2 else ''}"
    law = getattr(plan, "method", None) if hasattr(plan, "base") else None  # a RetimedPlan: its path's label
    b4 = getattr(getattr(plan, "base", plan), "b4", None)
    what = "numeric planner" if b4 is None else r"$b_4$" + f" = {b4:g}"
    if law is not None:
        what += f", {law.replace('_', '-')} timing"
    if params.r[0] > 0:
        what += f", mount r0 = {params.r[0]:g} m"
    return what


def _time_legend(ax, plan):
    """The legend of a time plot: inside (best place) for a plan, right of the axes for a maneuver, whose curves
    fill the whole plot."""
    if segment_marks(plan) is None:
        ax.legend(loc="best", fontsize=9)
        return
    ax.figure.set_size_inches(9.6, 4.2)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8.5, frameon=False, borderaxespad=0.0)


def _mark_waypoints(ax, params, plan, numbers=True):
    """The end effector at each waypoint of a maneuver: orange diamonds numbered 1 .. k - 1."""
    marks = segment_marks(plan)
    if marks is None or len(marks[1]) < 3:
        return
    ee = body_positions(params, marks[1][1:-1])["ee"]
    ax.plot(ee[:, 0], ee[:, 1], "D", color=_C_WAY, ms=5, mec="k", mew=0.5, zorder=6, ls="none",
            label="waypoint (end effector)")
    if numbers:
        for k, (x, y) in enumerate(ee):
            ax.annotate(f"{k + 1}", (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7, color="k",
                        zorder=7)


def fig2_motion(params, traj, plan, n_snap=6):
    """Fig. 2: snapshots at n_snap equally spaced instants (a maneuver: at its start, waypoints and end), start and
    goal ghosted in every panel."""
    t = traj.t
    th_all = traj.theta
    marks = segment_marks(plan)
    if marks is not None:  # the junctions: the poses the maneuver rests in
        snaps = [(float(tk), wk, f"start, t = {tk:.2f} s" if k == 0 else
                  (f"end, t = {tk:.2f} s" if k == len(marks[0]) - 1 else f"waypoint {k}, t = {tk:.2f} s"))
                 for k, (tk, wk) in enumerate(zip(*marks))]
    else:
        idx = np.linspace(0, len(t) - 1, n_snap).round().astype(int)
        snaps = [(float(t[i]), th_all[i], f"t = {t[i]:.2f} s") for i in idx]
    n_snap = len(snaps)
    lo, hi = _workspace_limits(params, np.vstack([th_all[:: max(1, len(t) // 40)]] + [s[1][None] for s in snaps]))
    ee_path = body_positions(params, th_all)["ee"]
    ncol = 3
    nrow = int(np.ceil(n_snap / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(11, 3.7 * nrow + 0.6), squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= n_snap:
            ax.axis("off")
            continue
        t_k, th_k, what = snaps[k]
        _draw_pose(ax, params, th_all[0], color_sc=_C_START, color1=_C_START, color2=_C_START, alpha=0.55, ls="--",
                   lw=1.5, label="start", zorder=1)
        _draw_pose(ax, params, plan.theta_fin, color_sc=_C_GOAL, color1=_C_GOAL, color2=_C_GOAL, alpha=0.55,
                   ls=":", lw=1.8, label="goal", zorder=1)
        ax.plot(ee_path[:, 0], ee_path[:, 1], color="0.6", lw=0.8, ls="-", zorder=1, label="end-effector path")
        _mark_waypoints(ax, params, plan)
        _draw_pose(ax, params, th_k, label=None, zorder=3)
        ax.plot(0, 0, marker="+", color="k", ms=10, mew=1.5, zorder=5, label="system CM (fixed)")
        th = _deg(th_k)
        ax.set_title(f"{what}\n" + r"$\theta$ = " + f"({th[0]:.1f}, {th[1]:.1f}, {th[2]:.1f})°", fontsize=9.5)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.tick_params(labelsize=8)
        if k % ncol == 0:
            ax.set_ylabel("y (m)")
        if k >= n_snap - ncol:
            ax.set_xlabel("x (m)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles += [Line2D([], [], color=_C_L1, lw=4), Line2D([], [], color=_C_L2, lw=4)]
    labels += ["upper arm (link 1)", "forearm (link 2)"]
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 7), fontsize=8.5, frameon=False)
    fig.suptitle("Fig. 2 (reproduced): motion of the free-floating space manipulator, "
                 + r"$\theta_0$: " + f"{_deg(plan.theta_in[0]):.0f}° → {_deg(plan.theta_fin[0]):.0f}°, "
                 + f"T = {plan.T:g} s, " + _plan_label(params, plan), fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    return fig


def _time_axes(title, ylabel, T):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.set_title(title, fontsize=11)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_xlim(0, T)
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.axhline(0, color="0.3", lw=0.6)
    return fig, ax


def fig3_angles(traj, plan):
    fig, ax = _time_axes("Fig. 3 (reproduced): trajectories of the absolute angles", "angle (deg)", plan.T)
    th = _deg(traj.theta)
    names = [r"$\theta_0$ (spacecraft)", r"$\theta_1$ (upper arm)", r"$\theta_2$ (forearm)"]
    for j, (name, c) in enumerate(zip(names, [_C_SC, _C_L1, _C_L2])):
        ax.plot(traj.t, th[:, j], color=c, lw=2, label=name)
        ax.plot([0], [_deg(plan.theta_in[j])], "o", color=c, ms=5)
        ax.plot([plan.T], [_deg(plan.theta_fin[j])], "D", color=c, ms=5, mfc="none")
    ax.plot([], [], "o", color="0.4", ms=5, label="start")
    ax.plot([], [], "D", color="0.4", ms=5, mfc="none", label="goal")
    marks = segment_marks(plan)
    if marks is not None and len(marks[0]) > 2:
        tw, wp = marks[0][1:-1], _deg(marks[1][1:-1])
        for j in range(3):
            ax.plot(tw, wp[:, j], "D", color=_C_WAY, ms=5, mec="k", mew=0.5, zorder=5,
                    label="waypoint" if j == 0 else None)
    _mark_segments(ax, plan)
    _time_legend(ax, plan)
    fig.tight_layout()
    return fig


_C_BOUND_LINE = "#6a51a3"  # a bound shared by both joints (the spacecraft rate is dashed grey)


def _bound_lines(ax, bound, color, label):
    """A bound +-bound as dashed horizontal lines (one legend entry)."""
    ax.axhline(bound, color=color, lw=1.1, ls=(0, (5, 3)), alpha=0.85, label=label)
    ax.axhline(-bound, color=color, lw=1.1, ls=(0, (5, 3)), alpha=0.85)


def fig4_rates(traj, plan, limits=None):
    fig, ax = _time_axes("Fig. 4 (reproduced): joint rates and spacecraft rate", "rate (deg/s)", plan.T)
    ax.plot(traj.t, _deg(traj.q_dot[:, 0]), color=_C_L1, lw=2, label=r"$\dot q_1$ (joint 1)")
    ax.plot(traj.t, _deg(traj.q_dot[:, 1]), color=_C_L2, lw=2, label=r"$\dot q_2$ (joint 2)")
    if limits is not None:
        b = [_deg(x) for x in limits.q_dot_max]
        if b[0] == b[1]:
            _bound_lines(ax, b[0], _C_BOUND_LINE, r"$|\dot q_j| \leq$" + f" {b[0]:.4g} deg/s ([limits])")
        else:
            for j, c in ((0, _C_L1), (1, _C_L2)):
                _bound_lines(ax, b[j], c, r"$|\dot q_" + f"{j + 1}" + r"| \leq$" + f" {b[j]:.4g} deg/s ([limits])")
        top = max(max(b), np.max(np.abs(_deg(traj.q_dot))), np.max(np.abs(_deg(traj.theta_dot[:, 0]))))
        ax.set_ylim(-1.35 * top, 1.35 * top)
    ax.plot(traj.t, _deg(traj.theta_dot[:, 0]), color=_C_SC, lw=2, ls="--", label=r"$\dot\theta_0$ (spacecraft)")
    _mark_segments(ax, plan)
    _time_legend(ax, plan)
    fig.tight_layout()
    return fig


def _fig_torque(traj, plan, j, title, color, label, limits=None):
    fig, ax = _time_axes(title, "torque (N m)", plan.T)
    ax.plot(traj.t, traj.tau[:, j], color=color, lw=2, label=label)
    if limits is not None:
        b = limits.tau_max[j]
        _bound_lines(ax, b, "k", r"$|\tau_" + f"{j + 1}" + r"| \leq$" + f" {b:.4g} N m ([limits])")
        top = max(b, np.max(np.abs(traj.tau[:, j])))
        ax.set_ylim(-1.35 * top, 1.35 * top)
    _mark_segments(ax, plan)
    k = int(np.argmax(np.abs(traj.tau[:, j])))
    ax.plot(traj.t[k], traj.tau[k, j], "o", color=color, ms=5)
    right = traj.t[k] > 0.75 * plan.T  # near the end: the label to the left of the peak, inside the axes
    ax.annotate(f"peak {abs(traj.tau[k, j]):.3f} N m", (traj.t[k], traj.tau[k, j]), textcoords="offset points",
                xytext=(-8 if right else 8, -12 if traj.tau[k, j] > 0 else 8), ha="right" if right else "left",
                fontsize=8.5)
    _time_legend(ax, plan)
    fig.tight_layout()
    return fig


def fig5_tau2(traj, plan, limits=None):
    return _fig_torque(traj, plan, 1, "Fig. 5 (reproduced): torque applied on the manipulator forearm", _C_L2,
                       r"$\tau_2$ (joint 2, forearm), Eq. 1", limits)


def fig6_tau1(traj, plan, limits=None):
    return _fig_torque(traj, plan, 0, "Fig. 6 (reproduced): torque applied on the manipulator upper arm", _C_L1,
                       r"$\tau_1$ (joint 1, upper arm), Eq. 1", limits)


def write_gif(params, traj, plan, path, frames=48, fps=12, dpi=80, on_frame=None):
    """Animated GIF of the motion (Pillow writer): the pose, the end-effector trail and the clock; for a maneuver
    also its waypoints (ghosted poses, numbered end effectors) and the segment flown.

    on_frame, if given, is called once per frame drawn (for a progress bar)."""
    n = len(traj.t)
    idx = np.linspace(0, n - 1, frames).round().astype(int)
    marks = segment_marks(plan)
    way = [] if marks is None else list(marks[1][1:-1])
    lo, hi = _workspace_limits(params, np.vstack([traj.theta[:: max(1, n // 40)]] + [w[None] for w in way]))
    ee = body_positions(params, traj.theta)["ee"]
    fig, ax = plt.subplots(figsize=(5, 5) if marks is None else (5, 5.8))
    if marks is not None:
        fig.subplots_adjust(bottom=0.22, top=0.9)

    def draw(k):
        ax.clear()
        i = idx[k]
        _draw_pose(ax, params, traj.theta[0], color_sc=_C_START, color1=_C_START, color2=_C_START, alpha=0.5,
                   ls="--", lw=1.5, label="start", zorder=1)
        _draw_pose(ax, params, plan.theta_fin, color_sc=_C_GOAL, color1=_C_GOAL, color2=_C_GOAL, alpha=0.5, ls=":",
                   lw=1.8, label="goal", zorder=1)
        _mark_waypoints(ax, params, plan)
        ax.plot(ee[: i + 1, 0], ee[: i + 1, 1], color="0.5", lw=1)
        _draw_pose(ax, params, traj.theta[i], zorder=3)
        ax.plot(0, 0, marker="+", color="k", ms=10, mew=1.5, zorder=5, label="system CM")
        th = _deg(traj.theta[i])
        seg = "" if marks is None else \
            f"segment {min(int(np.searchsorted(marks[0], traj.t[i], side='right')), len(marks[0]) - 1)}/" \
            f"{len(marks[0]) - 1}\n"
        ax.set_title(seg + f"ffplan: t = {traj.t[i]:5.2f} s   " + r"$\theta$ = "
                     + f"({th[0]:.1f}, {th[1]:.1f}, {th[2]:.1f})°", fontsize=9.5)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, lw=0.3, alpha=0.5)
        if marks is None:
            ax.legend(loc="upper left", fontsize=7.5)
        else:  # below the axes: the waypoints may lie anywhere in the workspace
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=7.5, frameon=False)
        return []

    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    callback = None if on_frame is None else (lambda i, n: on_frame())
    anim.save(str(path), writer=animation.PillowWriter(fps=fps), dpi=dpi, progress_callback=callback)
    plt.close(fig)


def joint_angles_figure(traj, plan, q_range=None):
    """The joint angles q1 = theta1 - theta0, q2 = theta2 - theta1 over time, with their ranges (dashed) and, for a
    maneuver, the segment boundaries and waypoints.

    Parameters
    ----------
    traj : ffplan.Trajectory
        Samples of the plan.
    plan : plan-like (ffplan.Plan, ffplan.Maneuver, ...)
        The plan (T; segment_times and waypoints for a maneuver).
    q_range : tuple or None
        ((q1_lo, q1_hi) or None, (q2_lo, q2_hi) or None), rad, or None.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (the caller saves and closes it).
    """
    has_range = q_range is not None and any(r is not None for r in q_range)
    fig, ax = _time_axes("Joint angles q1, q2 (relative)" + (" and their ranges" if has_range else ""),
                         "angle (deg)", plan.T)
    q = _deg(traj.q)
    rng = [None, None] if q_range is None else [None if r is None else tuple(float(x) for x in r) for r in q_range]
    shared = rng[0] is not None and rng[0] == rng[1]
    for j, c in ((0, _C_L1), (1, _C_L2)):
        ax.plot(traj.t, q[:, j], color=c, lw=2, label=[r"$q_1 = \theta_1 - \theta_0$ (joint 1)",
                                                      r"$q_2 = \theta_2 - \theta_1$ (joint 2)"][j])
        r = rng[j]
        if r is not None and not (shared and j == 1):
            name = "range of q1, q2" if shared else f"range of q{j + 1}"
            for k, b in enumerate(r):
                if np.isfinite(b):
                    ax.axhline(_deg(b), color=_C_BOUND_LINE if shared else c, lw=1.1, ls=(0, (5, 3)), alpha=0.85,
                               label=f"{name}: [{_deg(r[0]):g}, {_deg(r[1]):g}]°" if k == 0 else None)
    marks = segment_marks(plan)
    if marks is not None and len(marks[0]) > 2:
        from ._core import relative_angles

        qw = _deg(np.array([relative_angles(w) for w in marks[1][1:-1]]))
        for j in range(2):
            ax.plot(marks[0][1:-1], qw[:, j], "D", color=_C_WAY, ms=5, mec="k", mew=0.5, zorder=5,
                    label="waypoint" if j == 0 else None)
    _mark_segments(ax, plan)
    _time_legend(ax, plan)
    fig.tight_layout()
    return fig


def figure_makers(params, plan, traj, limits=None, q_range=None) -> dict:
    """File name -> a function drawing that figure (Figs. 2-6), for writing them one at a time; with limits (an
    ffplan.Limits) the rate and torque bounds are drawn as dashed lines on Figs. 4-6. For a maneuver (a plan with
    ``segment_times`` and ``waypoints``) the figures mark its waypoints and segment boundaries, and
    joint_angles.png shows q1, q2 against ``q_range`` (rad, as in ``ffplan.plan_maneuver``; default: the ranges of
    limits)."""
    makers = {
        "fig2_motion.png": lambda: fig2_motion(params, traj, plan),
        "fig3_angles.png": lambda: fig3_angles(traj, plan),
        "fig4_rates.png": lambda: fig4_rates(traj, plan, limits),
        "fig5_tau2_forearm.png": lambda: fig5_tau2(traj, plan, limits),
        "fig6_tau1_upper_arm.png": lambda: fig6_tau1(traj, plan, limits),
    }
    if segment_marks(plan) is not None:
        rng = q_range if q_range is not None else (None if limits is None else limits.q_range)
        makers["joint_angles.png"] = lambda: joint_angles_figure(traj, plan, rng)
    return makers


def plot_all(params, plan, traj, out_dir, gif=True, dpi=120) -> list[Path]:
    """Writes Figs. 2-6 (PNG) and, if gif, motion.gif into out_dir; returns the paths written."""
    out = Path(out_dir)
    written = []
    for name, make in figure_makers(params, plan, traj).items():
        fig = make()
        fig.savefig(out / name, dpi=dpi)
        plt.close(fig)
        written.append(out / name)
    if gif:
        write_gif(params, traj, plan, out / "motion.gif")
        written.append(out / "motion.gif")
    return written


# ---- reachability map (ffplan reach) -----------------------------------------------------------

_C_FEAS, _C_LO, _C_HI, _C_BOUND = "#c6dbef", "#08519c", "#a50f15", "0.35"
_DEGREE_COLORS = ["#08519c", "#238b45", "#d94801", "#6a51a3", "#b15928", "#1b9e77", "#e7298a", "#666666"]


def reach_map_figure(theta0_deg, b4_axis, feasible, fine_deg, curve_lo, curve_hi, *, bounds, bound_deg, reach,
                     goal_deg, goal_b4, goal_iv, joints_deg, start_deg=None):
    """Feasible (theta0_fin, b4) pairs of the quartic u(w) (Eq. 27 with h of Eq. 31), on a grid, with the exact
    b4-interval boundary over a fine theta0_fin grid, the b4 bounds, the single-segment physical bound and,
    above, the reachable theta0_fin interval of each degree. Angles in degrees (plot only)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, (ax_i, ax) = plt.subplots(2, 1, figsize=(11.5, 7.2), sharex=True, gridspec_kw={"height_ratios": [1, 4.2]})
    # --- top: the reachable intervals
    rows = [("one-segment bound", bound_deg, _C_BOUND)]
    for k, (d, r) in enumerate(sorted(reach.items())):
        if r is not None:
            rows.append((f"degree {d}", (_deg(r.lo), _deg(r.hi)), _DEGREE_COLORS[k % len(_DEGREE_COLORS)]))
        else:
            rows.append((f"degree {d}: none", None, _DEGREE_COLORS[k % len(_DEGREE_COLORS)]))
    for y, (label, iv, color) in enumerate(rows):
        if iv is not None:
            ax_i.plot(iv, [y, y], color=color, lw=5, solid_capstyle="butt")
            ax_i.plot(iv, [y, y], "|", color="k", ms=10, mew=1.2)
    ax_i.set_yticks(range(len(rows)))
    ax_i.set_yticklabels([r[0] for r in rows], fontsize=8.5)
    ax_i.set_ylim(len(rows) - 0.4, -0.6)
    ax_i.axvline(goal_deg, color=_C_GOAL, lw=1.0, ls="--")
    ax_i.grid(True, axis="x", lw=0.3, alpha=0.6)
    ax_i.set_title("reachable " + r"$\theta_0^{fin}$" + " (exact; $b_4$ within its bounds)", fontsize=9.5, loc="left")

    # --- bottom: the map
    x0, x1 = theta0_deg[0], theta0_deg[-1]
    dx = (x1 - x0) / max(1, len(theta0_deg) - 1)
    db = (b4_axis[-1] - b4_axis[0]) / max(1, len(b4_axis) - 1)
    ax.imshow(feasible.astype(float), origin="lower", aspect="auto", interpolation="nearest",
              extent=(x0 - dx / 2, x1 + dx / 2, b4_axis[0] - db / 2, b4_axis[-1] + db / 2),
              cmap=ListedColormap(["white", _C_FEAS]), vmin=0, vmax=1, zorder=0)
    ax.plot(fine_deg, curve_lo, color=_C_LO, lw=1.6, zorder=3)
    ax.plot(fine_deg, curve_hi, color=_C_HI, lw=1.6, zorder=3)
    if bounds is not None:
        for bb in bounds:
            if np.isfinite(bb):
                ax.axhline(bb, color="k", lw=1.0, ls="--", zorder=2)
    for xb in bound_deg:
        ax.axvline(xb, color=_C_BOUND, lw=1.0, ls=":", zorder=2)
    r4 = reach.get(4)
    if r4 is not None:
        ax.plot([_deg(r4.at_lo.theta0), _deg(r4.at_hi.theta0)], [r4.at_lo.b4, r4.at_hi.b4], "D", color="k", ms=6,
                mfc="#ffd92f", zorder=5)
        for end in (r4.at_lo, r4.at_hi):
            ax.annotate(f"{_deg(end.theta0):.2f}°", (_deg(end.theta0), end.b4), textcoords="offset points",
                        xytext=(7, -14), ha="left", fontsize=8.5,
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8), zorder=7)
    ax.axvline(goal_deg, color=_C_GOAL, lw=1.0, ls="--", zorder=2)
    if goal_iv is not None:
        ax.plot([goal_deg, goal_deg], [goal_iv.lo, goal_iv.hi], color=_C_GOAL, lw=3.5, zorder=4,
                solid_capstyle="butt")
    ax.plot([goal_deg], [goal_b4], "*", color=_C_GOAL, ms=14, mec="k", mew=0.6, zorder=6)
    ax.set_xlim(x0 - dx / 2, x1 + dx / 2)
    ax.set_ylim(b4_axis[0] - db / 2, b4_axis[-1] + db / 2)
    ax.set_xlabel(r"final spacecraft attitude $\theta_0^{fin}$ (deg)")
    ax.set_ylabel(r"free coefficient $b_4$ of $u(w)$ (Eq. 28)")
    ax.grid(True, lw=0.3, alpha=0.5)
    handles = [Patch(facecolor=_C_FEAS, edgecolor="0.6", label=r"feasible: $|h(w)| < 1$ on the path (grid)"),
               Line2D([], [], color=_C_LO, lw=1.6, label=r"exact lower limit of $b_4$"),
               Line2D([], [], color=_C_HI, lw=1.6, label=r"exact upper limit of $b_4$"),
               Line2D([], [], color="k", lw=1.0, ls="--", label=r"$b_4$ bounds"),
               Line2D([], [], color=_C_BOUND, lw=1.0, ls=":", label="one-segment physical bound"),
               Line2D([], [], color="k", marker="D", mfc="#ffd92f", ls="none", label="ends of the reachable interval"),
               Line2D([], [], color=_C_GOAL, lw=3.5, label=r"goal $\theta_0^{fin}$: feasible $b_4$"),
               Line2D([], [], color=_C_GOAL, marker="*", mec="k", ms=12, ls="none", label=r"goal and its $b_4$")]
    if bounds is None:
        handles.pop(3)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8.5, frameon=False,
              borderaxespad=0.0)
    start = "" if start_deg is None else (r"start $\theta$ = (" + ", ".join(f"{x:g}" for x in start_deg) + ")°, ")
    fig.suptitle("Reachable final attitudes of the quartic planner (Eqs. 27-31): " + start + "goal "
                 + r"$\theta_1$" + f" = {joints_deg[0]:g}°, " + r"$\theta_2$" + f" = {joints_deg[1]:g}°",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


# ---- sensitivity (ffplan sensitivity) ------------------------------------------------------------

_PARAM_LABELS = {"m0": r"$m_0$ (spacecraft mass)", "I0": r"$I_0$ (spacecraft inertia)",
                 "m1": r"$m_1$ (upper-arm mass)", "I1": r"$I_1$ (upper-arm inertia)",
                 "m2": r"$m_2$ (forearm mass)", "I2": r"$I_2$ (forearm inertia)"}


def sensitivity_figure(records, title_extra=""):
    """Final attitude and joint errors (deg) of a feed-forward plan vs the relative error of one parameter,
    one line per parameter (records from ffplan.sensitivity). Log y when the errors span decades."""
    names = list(dict.fromkeys(r.name for r in records))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    panels = (("final_attitude_error", r"final attitude error $|\theta_0(T) - \theta_0^{fin}|$ (deg)"),
              ("final_joint_error", r"final joint error $\max_j |q_j(T) - q_j^{fin}|$ (deg)"))
    markers = ["o", "s", "^", "v", "D", "P", "X", "h"]
    for ax, (key, ylabel) in zip(axes, panels):
        vals = np.array([_deg(getattr(r, key)) for r in records])
        pos = vals[vals > 0]
        log = pos.size > 0 and pos.max() / max(pos.min(), 1e-300) > 100
        for k, n in enumerate(names):
            rs = sorted((r for r in records if r.name == n), key=lambda r: r.fraction)
            x = [100 * r.fraction for r in rs]
            y = [_deg(getattr(r, key)) for r in rs]
            if log:
                y = [max(v, 1e-12) for v in y]
            ax.plot(x, y, marker=markers[k % len(markers)], lw=1.6, ms=5, label=_PARAM_LABELS.get(n, n))
        if log:
            ax.set_yscale("log")
        ax.axvline(0, color="0.3", lw=0.6)
        ax.set_xlabel("parameter error (true / planning value - 1), %")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both" if log else "major", lw=0.3, alpha=0.6)
        if key == "final_attitude_error" and log:
            ax.text(0.5, 0.5, "with the arm on the spacecraft CM, $I_0\\,\\ddot\\theta_0 = -\\tau_1$:\n"
                    "only $I_0$ changes $\\theta_0(T)$; the other errors are at the\nintegration tolerance "
                    "(CVODE, rtol $10^{-10}$)", transform=ax.transAxes, ha="center", va="center", fontsize=8.5,
                    color="0.25", bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.7"))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(names), fontsize=9, frameon=False)
    fig.suptitle("Sensitivity of the feed-forward plan to model errors (CVODE forward simulation, Eq. 1 + Eq. 3)"
                 + (f", {title_extra}" if title_extra else ""), fontsize=11)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return fig


# ---- maneuver map (ffplan maneuver-map) ----------------------------------------------------------

_C_REFUSED, _C_ONE = "#d62728", "#fdd0a2"


def maneuver_map_figure(rows, *, max_segments, start_deg, goal_q_deg, q_range_deg, wrap=True):
    """Segments needed for every final attitude (left) and their distribution (right), from the rows of
    ``ffplan maneuver-map``.

    Parameters
    ----------
    rows : list of dict
        One per final attitude: theta0_fin_deg, segments (None if refused), lower_bound_segments,
        one_segment_quartic, refused (the error code or None).
    max_segments : int
        The segment budget (refused goals are drawn above it).
    start_deg : sequence of 3 float
        Start angles, deg (for the title).
    goal_q_deg : sequence of 2 float
        Goal arm pose q1, q2, deg (for the title).
    q_range_deg : list or None
        Joint ranges, deg ([lo, hi] or None per joint), for the title.
    wrap : bool
        Whether the attitude counts modulo 360 deg (for the title).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (the caller saves and closes it).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    x = np.array([r["theta0_fin_deg"] for r in rows])
    n = np.array([np.nan if r["segments"] is None else r["segments"] for r in rows], dtype=float)
    lb = np.array([np.nan if r["lower_bound_segments"] is None else r["lower_bound_segments"] for r in rows],
                  dtype=float)
    one = np.array([bool(r["one_segment_quartic"]) for r in rows])
    refused = np.isnan(n)
    step = float(np.median(np.diff(x))) if len(x) > 1 else 1.0
    fig, (ax, ah) = plt.subplots(1, 2, figsize=(12.5, 5.0), gridspec_kw={"width_ratios": [4.2, 1]})
    top = max_segments + 1.0
    for xs in x[one]:  # goals one quartic segment reaches (no joint ranges)
        ax.axvspan(xs - step / 2, xs + step / 2, color=_C_ONE, lw=0, zorder=0)
    ok = ~refused
    ax.bar(x[ok], n[ok], width=step, color=_C_L1, alpha=0.85, lw=0, zorder=2)
    ax.step(x, lb, where="mid", color="k", lw=1.3, zorder=3)
    codes = sorted({r["refused"] for r in rows if r["refused"] is not None})
    markers = dict(zip(codes, ["x", "^", "s", "v", "D", "P"] * 4))
    for k, c in enumerate(codes):  # refused goals above the budget, one marker and row per reason
        sel = np.array([r["refused"] == c for r in rows])
        ax.plot(x[sel], np.full(sel.sum(), top - 0.2 - 0.3 * (k % 3)), markers[c], color=_C_REFUSED, ms=4, mew=1.0, mfc="none",
                zorder=4)
    ax.set_xlim(x[0] - step / 2, x[-1] + step / 2)
    ax.set_ylim(0, top)
    ax.set_yticks(range(0, max_segments + 1))
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.set_xlabel(r"final spacecraft attitude $\theta_0^{fin}$ (deg)" + (" (modulo 360°)" if wrap else ""))
    ax.set_ylabel("rest-to-rest segments needed")
    ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    ax.axhline(max_segments, color="0.4", lw=0.8, ls=":")
    x_start = (float(start_deg[0]) + 180.0) % 360.0 - 180.0 if wrap else float(start_deg[0])
    ax.axvline(x_start, color=_C_START, lw=1.2, ls="--", zorder=3)
    handles = [Patch(facecolor=_C_L1, alpha=0.85, label="segments of the maneuver found"),
               Line2D([], [], color="k", lw=1.3, label="lower bound (joint ranges, Eq. 25a)"),
               Line2D([], [], color="0.4", lw=0.8, ls=":", label=f"max_segments = {max_segments}"),
               *[Line2D([], [], color=_C_REFUSED, marker=markers[c], mfc="none", ls="none",
                        label=f"refused: {c} ({sum(r['refused'] == c for r in rows)})") for c in codes],
               Patch(facecolor=_C_ONE, label="one quartic segment reaches it (no ranges)"),
               Line2D([], [], color=_C_START, lw=1.2, ls="--", label="start attitude")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=8.5,
              frameon=False)
    # the distribution
    ks = np.arange(1, max_segments + 1)
    counts = [int(np.sum(n[ok] == k)) for k in ks]
    ah.barh(ks, counts, color=_C_L1, alpha=0.85, height=0.7)
    if refused.any():
        ah.barh([top - 0.35], [int(refused.sum())], color=_C_REFUSED, alpha=0.85, height=0.5)
    for k, c in zip(ks, counts):
        if c:
            ah.annotate(str(c), (c, k), textcoords="offset points", xytext=(3, -3), fontsize=8)
    if refused.any():
        ah.annotate(f"{int(refused.sum())} refused", (int(refused.sum()), top - 0.35), textcoords="offset points",
                    xytext=(3, -3), fontsize=8, color=_C_REFUSED)
    ah.set_ylim(0, top)
    ah.set_yticks(range(0, max_segments + 1))
    ah.set_xlabel("final attitudes")
    ah.set_xlim(0, 1.35 * max(counts + [int(refused.sum()), 1]))
    ah.grid(True, axis="x", lw=0.3, alpha=0.6)
    ah.set_title("distribution", fontsize=9.5)
    rng = ", ".join(f"q{j + 1} " + ("unbounded" if q_range_deg is None or q_range_deg[j] is None else
                                    f"in [{q_range_deg[j][0]:g}, {q_range_deg[j][1]:g}]°") for j in range(2))
    fig.suptitle("Segments needed for every final attitude: start " + r"$\theta$" + " = ("
                 + ", ".join(f"{v:g}" for v in start_deg) + ")°, arm ending at q = ("
                 + ", ".join(f"{v:g}" for v in goal_q_deg) + ")°, " + rng, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
