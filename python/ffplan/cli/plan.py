"""``ffplan plan --config FILE``: plan, check and draw a maneuver file; write the trajectory and its exports."""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from .. import _core, export
from ..config import MAX_SEGMENTS, Maneuver, load_config
from . import format as fmt
from .args import EPILOG, add_outputs, int_in
from .common import EXIT_OK, EXIT_RUNTIME, EXIT_UNPLANNABLE, EXIT_USAGE, Fail, OutputDir, core_failure, plan_maneuver, \
    prepare_outputs, progress
from .reach import PAPER_B4_BOUNDS, general_reach

#: a plan whose CVODE check or whose end differs from the goal by more than this (rad) fails the command (exit 1)
CHECK_TOLERANCE_RAD = 1e-6

#: the trajectory and its exports (in --out)
TRAJECTORY_FILES = ("trajectory.csv", "trajectory.json", "joint_trajectory.yaml", "attitude.aem")


def register(sub) -> None:
    pp = sub.add_parser("plan", help="plan the maneuver of a TOML file (see config-example)",
                        description=fmt.wrap("Plan, check and draw the maneuver described by a TOML file with sections "
                        "[params] m, I, l, r; [start] theta_deg; [goal] theta_deg; [timing] T_s (optional with [limits]: the shortest "
                        "duration within them), law (optional: quintic, time_optimal or smooth; the last two re-time "
                        "the path under [limits]); [limits] (optional: tau_max_Nm, q_dot_max_deg_s, q_ddot_max_deg_s2, "
                        "q1_range_deg, q2_range_deg; the summary gives the active bounds and the peak usage of each, "
                        "Figs. 4-6 draw the bounds); [shape] b4 "
                        "(optional, default 1; analytic planner only); [planner] method (optional: auto, analytic or "
                        "numeric) and min_margin (optional: refuse plans whose margin min(1 - |h|) is below it; plans "
                        "under 1e-3 get a warning). r[0] is the mount point r0: 0 is the paper's CM mount, r0 > 0 plans with the general "
                        "transform, and with method auto the numeric planner takes over where the analytic one "
                        "refuses; the summary says which made the plan. Start from `ffplan config-example > my.toml` "
                        "or `ffplan config-example offset_mount > my.toml`. [maneuver] max_segments > 1 (or --max-segments) plans a "
                        "maneuver of up to that many rest-to-rest segments through waypoints (CM mount): any final "
                        "attitude within the [limits] joint ranges; the summary lists each segment's waypoint, duration "
                        "and margin and the lower bound on the number of segments (`ffplan config-example "
                        "maneuver_example`)."),
                        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    pp.add_argument("--config", metavar="FILE.toml", type=Path, required=True, help="the maneuver file")
    pp.add_argument("--max-segments", metavar="N", type=int_in(1, MAX_SEGMENTS, "the number of segments "),
                    default=None, help="plan a maneuver of up to N rest-to-rest segments (1 to "
                    f"{MAX_SEGMENTS}; overrides [maneuver] max_segments; 1: the single plan of the paper)")
    pp.add_argument("--wrap", action=argparse.BooleanOptionalAction, default=None,
                    help="with a maneuver: the goal's attitude counts modulo 360 deg (--wrap, the default) or exactly "
                         "(--no-wrap); overrides [maneuver] wrap")
    add_outputs(pp, trajectory=True)
    pp.set_defaults(run=run)


def run(args) -> int:
    out = prepare_outputs(args)
    m, option = with_options(load_config(args.config), args)
    if m.is_maneuver:
        from .maneuver import run_segments

        return run_segments(m, out, args, title=f"maneuver {args.config}, up to {m.max_segments} segments",
                            option=option)
    try:
        return run_maneuver(m, out, args, title=f"maneuver {args.config}")
    except Fail as f:
        if f.exit_code == EXIT_UNPLANNABLE and m.params.r[0] == 0 and f.error_code in _BEYOND_ONE_SEGMENT:
            raise Fail(f"{f}; a maneuver of several segments may reach it: --max-segments {MAX_SEGMENTS // 2} (or "
                       f"[maneuver] max_segments)", f.exit_code, error_code=f.error_code, category=f.category) from None
        raise


#: refusals of a single CM plan that a maneuver of several segments may overcome (the goal beyond one segment)
_BEYOND_ONE_SEGMENT = ("HOutOfRange", "Unreachable", "JointDoesNotMove")


def with_options(m: Maneuver, args) -> tuple[Maneuver, str]:
    """The maneuver file with --max-segments and --wrap applied, and how the budget was set (for messages).

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The file's maneuver.
    args : argparse.Namespace
        The options (max_segments, wrap: None when not given).

    Returns
    -------
    tuple of (ffplan.config.Maneuver, str)
        The maneuver and "--max-segments" or "[maneuver] max_segments".

    Raises
    ------
    Fail
        --max-segments > 1 for a file a maneuver cannot serve (r0 > 0, the numeric planner), exit 2.
    """
    option = "[maneuver] max_segments"
    if args.wrap is not None:
        m = dataclasses.replace(m, wrap=bool(args.wrap))
    if args.max_segments is None or args.max_segments == m.max_segments:
        return m, option
    option = "--max-segments"
    n = args.max_segments
    if n > 1:
        if m.params.r[0] != 0:
            raise Fail(f"--max-segments {n} needs the arm on the spacecraft CM ([params] r[0] = 0; maneuvers of several "
                       f"segments are planned for the CM mount only); {m.source} has r[0] = {m.params.r[0]:g}",
                       EXIT_USAGE)
        if m.method == "numeric":
            raise Fail(f"--max-segments {n} does not apply to [planner] method = \"numeric\" in {m.source} (each "
                       "segment is the paper's quartic)", EXIT_USAGE)
    elif m.limits is None and m.q_range is not None:
        raise Fail(f"--max-segments 1 plans the single plan of the paper, which needs torque and rate bounds in "
                   f"[limits] of {m.source} (it has joint ranges only)", EXIT_USAGE)
    elif m.T is None and m.limits is None:
        raise Fail(f"--max-segments 1 plans the single plan of the paper, which needs [timing] T_s in {m.source}",
                   EXIT_USAGE)
    return dataclasses.replace(m, max_segments=n), option


def example_reach(m: Maneuver) -> dict | None:
    """The exact reachable interval (b4 in the paper's range) and the goal's b4 interval (unbounded); None where
    the core cannot say (the plan itself reports its own failures)."""
    try:
        if m.params.r[0] > 0:
            R, iv = general_reach(m, PAPER_B4_BOUNDS)
            return {"b4_bounds": list(PAPER_B4_BOUNDS), "general": True, "reachable": fmt.greach_doc(R),
                    "b4_interval": fmt.gb4_doc(iv)}
        R = _core.reachable_attitudes(m.params, m.theta_in, m.theta_fin[1], m.theta_fin[2], PAPER_B4_BOUNDS)
        iv = _core.b4_interval(m.params, m.theta_in, m.theta_fin, None)
    except _core.FfplanError:
        return None
    doc = {"b4_bounds": list(PAPER_B4_BOUNDS), "reachable": fmt.reach_doc(R, 4), "b4_interval": fmt.interval_doc(iv)}
    if R is not None:
        doc["physical_bound_deg"] = [float(fmt.deg(R.bound_lo)), float(fmt.deg(R.bound_hi))]
    return doc


def _rate_times(m: Maneuver, args):
    """The sample times of --rate HZ for this maneuver (checked before any planning), or None without --rate."""
    return None if args.rate is None else _rate_times_of(m.T, args)


def _rate_times_of(T: float, args):
    try:
        return export.rate_times(T, args.rate)
    except ValueError as e:
        raise Fail(f"--rate: {e}", EXIT_USAGE) from None


def _trajectory_json(summary: dict, traj, rate) -> str:
    doc = dict(summary)
    doc["units"] = {"t": "s", "theta": "rad", "theta_dot": "rad/s", "theta_ddot": "rad/s^2", "q": "rad",
                    "q_dot": "rad/s", "q_ddot": "rad/s^2", "tau": "N m", "u": "kg m^2 rad", "v": "kg m^2", "w": "rad",
                    "h": "1"}
    doc["sampling"] = {"rate_hz": rate, "n": len(traj.t)}
    doc["trajectory"] = {k: np.asarray(v).tolist() for k, v in traj.as_dict().items()}
    return json.dumps(doc, indent=1) + "\n"


def write_outputs(m: Maneuver, pl, uniform, traj, summary: dict, out: OutputDir, args) -> list[Path]:
    """The trajectory files (of traj), then (unless --no-figures) Figs. 2-6 and the GIF (of the uniform samples),
    each written atomically."""
    epoch = args.epoch or export.DEFAULT_EPOCH
    out.write_text("trajectory.csv", export.csv_text(traj))
    out.write_text("trajectory.json", _trajectory_json(summary, traj, args.rate))
    out.write_text("joint_trajectory.yaml", export.ros_joint_trajectory_yaml(traj))
    out.write_text("attitude.aem", export.aem_text(traj, epoch=epoch, comment=f"maneuver {m.source}, T = {pl.T:g} s"))
    if args.no_figures:
        return list(out.written)
    from .. import figures  # matplotlib only when drawing

    makers = figures.figure_makers(m.params, pl, uniform, limits=m.limits, q_range=m.q_range)
    marks = figures.segment_marks(pl)
    frames = 48 if marks is None else min(192, max(48, 16 * (len(marks[0]) - 1)))  # a maneuver: >= 16 per segment
    bar = progress(len(makers) + (frames if not args.no_gif else 0), "figures")
    try:
        for name, make in makers.items():
            out.save_figure(name, make(), dpi=120)
            bar.update(1)
        if not args.no_gif:
            out.write("motion.gif", lambda p: figures.write_gif(m.params, uniform, pl, p, frames=frames,
                                                                on_frame=lambda: bar.update(1)))
    finally:
        bar.close()
    return [p for p in out.written if p.suffix in (".png", ".gif")] + \
        [p for p in out.written if p.suffix not in (".png", ".gif")]


def plan_check(m: Maneuver, chk, traj, goal=None) -> str | None:
    """Why the plan cannot be trusted, or None: the CVODE check of Eq. 3 along the plan (chk.max_error), the
    attitude CVODE reaches at T and the plan's own last sample, each against the requested goal (or ``goal``, rad:
    a maneuver's end, the goal plus whole turns)."""
    goal = np.asarray(m.theta_fin if goal is None else goal, dtype=float)
    miss_sample = float(np.max(np.abs(np.asarray(traj.theta)[-1] - goal)))
    miss_cvode = abs(float(chk.theta0_final) - float(goal[0]))
    for what, err in (("the CVODE check of Eq. 3 along the plan differs by", float(chk.max_error)),
                      ("the CVODE attitude at T misses the goal theta0 by", miss_cvode),
                      ("the plan's state at T misses the goal by", miss_sample)):
        if not err <= CHECK_TOLERANCE_RAD:
            return f"plan check failed: {what} {err:.3g} rad (tolerance {CHECK_TOLERANCE_RAD:g} rad)"
    return None


#: sampling rate of the limits report's peak usage (and of the peaks of a re-timed law), Hz; at least 4001 samples
USAGE_RATE_HZ = 1000.0


def _dense_samples(flown):
    n = int(min(200_001, max(4001, USAGE_RATE_HZ * flown.T + 1)))
    return flown.sample(np.linspace(0.0, flown.T, n))


def time_law(m: Maneuver, pl):
    """The plan-like object that is flown: pl itself (quintic law) or its path re-timed by the core under the
    limits ([timing] law time_optimal / smooth, ffplan.retime)."""
    if m.limits is None or m.law == "quintic":
        return pl
    try:
        return _core.retime(pl, m.limits, method=m.law)
    except _core.FfplanError as e:
        raise core_failure(m, e) from None


def _usage(dense, L) -> dict:
    """Peak |value| / bound of each bound over the dense samples (None: no bound)."""
    def ratio(x, bound):
        return [float(np.max(np.abs(x[:, j])) / bound[j]) if bound is not None and np.isfinite(bound[j]) else None
                for j in range(2)]

    u = {"tau": ratio(dense.tau, L.tau_max), "q_dot": ratio(dense.q_dot, L.q_dot_max),
         "q_ddot": ratio(dense.q_ddot, L.q_ddot_max)}
    if u["q_ddot"] == [None, None]:
        u["q_ddot"] = None
    return u


def _active_doc(a, source: str) -> dict:
    return {"kind": a.kind, "joint": a.joint + 1, "bound": a.bound, "t_start_s": a.t_start, "t_end_s": a.t_end,
            "usage": a.usage, "source": source}


#: ActiveBound.kind and the usage key (and Trajectory field) of each kind of bound
_KINDS = (("torque", "tau"), ("rate", "q_dot"), ("acceleration", "q_ddot"))


def limits_report(m: Maneuver, pl, flown, dense) -> dict | None:
    """The [limits] part of the summary: the law and its duration, the bound(s) that set it (the core's
    minimum_duration for the quintic of a CM plan, the re-timed law's active spans for time_optimal / smooth; for
    a general-mount quintic the largest sampled usage), the peak usage of each bound and the joint extremes."""
    L = m.limits
    if L is None:
        return None
    usage = _usage(dense, L)
    doc = {"law": m.law, "duration": "minimum" if m.T is None else "given", "T_s": flown.T,
           "bounds": {"tau_max_Nm": list(L.tau_max), "q_dot_max_deg_s": fmt.deg(L.q_dot_max).tolist(),
                      "q_ddot_max_deg_s2": None if L.q_ddot_max is None else fmt.deg(L.q_ddot_max).tolist(),
                      "q_range_deg": None if L.q_range is None else
                      [None if r is None else fmt.deg(r).tolist() for r in L.q_range]},
           "usage": usage, "usage_source": "samples", "usage_sampling_hz": USAGE_RATE_HZ,
           "q_extremes_deg": [[float(fmt.deg(np.min(dense.q[:, j]))), float(fmt.deg(np.max(dense.q[:, j])))]
                              for j in range(2)]}
    if flown is not pl:
        doc["active"] = [_active_doc(a, "retime") for a in flown.active]
        doc["shortest_quintic_T_s"] = pl.T
    elif isinstance(pl, _core.Plan):
        try:
            md = _core.minimum_duration(pl, L)
        except _core.FfplanError as e:
            raise core_failure(m, e) from None
        doc["shortest_quintic_T_s"] = md.T
        if m.T is None:
            doc["active"] = [_active_doc(md.active, "minimum_duration")]
            doc["usage_source"] = "minimum_duration"
            doc["usage"] = {k: (None if usage[k] is None else [x if x is None else float(md.usage[k][j])
                                                                for j, x in enumerate(usage[k])]) for k in usage}
        else:
            doc["active"] = []  # T is given and longer than the shortest: no bound is reached
    else:  # a GeneralPlan (minimum_duration takes CM plans): the bound of the largest sampled usage, at its time
        kind, key, j = max(((kind, key, j) for kind, key in _KINDS for j in range(2) if (usage[key] or [None] * 2)[j]
                            is not None), key=lambda c: usage[c[1]][c[2]])
        k = int(np.argmax(np.abs(getattr(dense, key)[:, j])))
        bound = {"tau": L.tau_max, "q_dot": L.q_dot_max, "q_ddot": L.q_ddot_max}[key][j]
        doc["active"] = [{"kind": kind, "joint": j + 1, "bound": bound, "t_start_s": float(dense.t[k]),
                          "t_end_s": float(dense.t[k]), "usage": usage[key][j], "source": "sampled"}] \
            if m.T is None else []
    return doc


class _Peaks:
    """Peaks of a re-timed law from its dense samples (the fields of Plan.peaks the summary uses)."""

    def __init__(self, dense):
        self.tau = np.max(np.abs(dense.tau), axis=0)
        self.q_dot = np.max(np.abs(dense.q_dot), axis=0)
        self.theta0_dot = float(np.max(np.abs(dense.theta_dot[:, 0])))


def run_maneuver(m: Maneuver, out: OutputDir, args, *, title: str, rtol: float = 1e-10, atol: float = 1e-12) -> int:
    """Plan m, check it with CVODE, write the outputs into out and print the summary (or JSON)."""
    if m.T is not None:
        _rate_times(m, args)  # --rate checked against T before planning
    pl = plan_maneuver(m)
    flown = time_law(m, pl)
    rate_t = None if args.rate is None else _rate_times_of(flown.T, args)
    uniform = flown.sample(np.linspace(0.0, flown.T, args.samples))
    traj = uniform if rate_t is None else flown.sample(rate_t)  # export.sample_at_rate(pl, args.rate)
    dense = _dense_samples(flown) if m.limits is not None else None
    pk = pl.peaks(4001) if flown is pl else _Peaks(dense)
    try:
        chk = _core.verify_attitude(m.params, flown, rtol=rtol, atol=atol)
    except _core.FfplanError as e:
        raise core_failure(m, e, "the CVODE check") from None
    summary = fmt.summary_doc(m, pl, pk, chk, rtol, atol, example_reach(m))
    summary["input"]["T_s"] = flown.T
    summary["limits"] = limits_report(m, pl, flown, dense)
    files = write_outputs(m, flown, uniform, traj, summary, out, args)
    failed = plan_check(m, chk, uniform)
    if failed is not None:
        out.report_replaced()
        raise Fail(f"{m.source}: {failed}; the outputs in {out.path}/ are written for inspection", EXIT_RUNTIME,
                   category="Numerical")
    fmt.report(summary, files, args.json, lambda: fmt.print_summary(summary, title, files, out.path))
    if pl.low_margin:  # issue 17 item 13: a plan near |h| = 1 is valid but its rates and torques are large
        print(f"warning: {m.source}: the plan's margin min(1 - |h|) = {pl.margin or 0:.3g} is below 1e-3: rates and torques "
              "grow like 1/sqrt(margin); [planner] min_margin refuses such plans", file=sys.stderr)
    out.report_replaced()
    return EXIT_OK
