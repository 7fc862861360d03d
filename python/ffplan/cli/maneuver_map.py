"""``ffplan maneuver-map``: for a start pose and a goal arm pose, the number of rest-to-rest segments
``ffplan.plan_maneuver`` needs for every final spacecraft attitude on a grid over the full turn (figure, CSV, JSON)."""
from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from .. import _core
from ..config import MAX_SEGMENTS, Maneuver, load_config
from . import format as fmt
from .args import EPILOG, add_out, int_in, number
from .common import EXIT_OK, EXIT_UNPLANNABLE, EXIT_USAGE, Fail, category, prepare_outputs, progress
from .maneuver import lower_bound_of, q_range_array, refusal

#: the defaults: the paper's example start, the arm back in its start pose, |q1|, |q2| <= 170 deg
DEFAULT_START_DEG = (10.0, 40.0, 45.0)
DEFAULT_GOAL_Q_DEG = (30.0, 5.0)
DEFAULT_RANGE_DEG = (-170.0, 170.0)

CSV_HEADER = "theta0_fin_deg,segments,lower_bound_segments,turns,T_s,margin,one_segment_quartic,refused\r\n"


def register(sub) -> None:
    """Adds the ``maneuver-map`` command to the subcommand parsers ``sub``."""
    mp = sub.add_parser("maneuver-map", help="segments needed for every final attitude (maneuvers, CM mount)",
                        description=fmt.wrap("For a start pose and a goal arm pose (q1 = theta1 - theta0, q2 = theta2 "
                        "- theta1), plan with ffplan.plan_maneuver a maneuver of the fewest rest-to-rest segments to "
                        "every final spacecraft attitude theta0_fin on a grid over the full turn (-180 to 180 deg), "
                        "within the joint ranges, and report the number of segments of each, the lower bound on it and "
                        "the goals refused (maneuver_map.png, maneuver_map.csv; --json for the table). Defaults: the "
                        "paper's example start (10, 40, 45) deg, the arm back in its start pose (30, 5) deg, |q1|, "
                        "|q2| <= 170 deg, up to 8 segments; --config takes the system, start, goal arm pose, "
                        "[limits] ranges and [maneuver] settings of a maneuver file, and the options override them."),
                        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    mp.add_argument("--config", metavar="FILE.toml", type=Path,
                    help="maneuver file (default: the paper's Table 1 system and the defaults above)")
    deg = number("--deg")
    mp.add_argument("--start-deg", metavar=("T0", "T1", "T2"), type=deg, nargs=3, default=None,
                    help="start absolute angles theta0, theta1, theta2, deg (default: 10 40 45)")
    mp.add_argument("--goal-q-deg", metavar=("Q1", "Q2"), type=deg, nargs=2, default=None,
                    help="goal arm pose q1, q2 (relative joint angles), deg (default: the start's, 30 5)")
    mp.add_argument("--q1-range-deg", metavar=("LO", "HI"), type=deg, nargs=2, default=None,
                    help="range of q1, deg (default: -170 170)")
    mp.add_argument("--q2-range-deg", metavar=("LO", "HI"), type=deg, nargs=2, default=None,
                    help="range of q2, deg (default: -170 170)")
    mp.add_argument("--step-deg", metavar="S", type=number("--step-deg", positive=True), default=1.0,
                    help="step of the final-attitude grid, deg (default: 1; at most 3600 goals)")
    mp.add_argument("--max-segments", metavar="N", type=int_in(1, MAX_SEGMENTS, "the number of segments "),
                    default=None, help=f"the most segments per maneuver, 1 to {MAX_SEGMENTS} (default: {MAX_SEGMENTS})")
    mp.add_argument("--wrap", action=argparse.BooleanOptionalAction, default=None,
                    help="final attitude modulo 360 deg (--wrap, the default) or exactly (--no-wrap)")
    add_out(mp)
    mp.set_defaults(run=run)


#: the most goals of a map (a 0.1 deg grid)
MAX_GOALS = 3600


def map_setup(args) -> tuple[Maneuver, np.ndarray, dict]:
    """The map's maneuver template (system, start, ranges, budget, wrap), goal arm pose (rad) and the options used.

    Parameters
    ----------
    args : argparse.Namespace
        The options of ``ffplan maneuver-map``.

    Returns
    -------
    tuple
        (config.Maneuver with theta_fin the goal at theta0_fin = 0, the goal arm pose q (2,) rad, a dict of the
        inputs in degrees for the report).

    Raises
    ------
    Fail
        Bad options (exit 2): a range whose low end is not below its high end, a file with r0 > 0.
    """
    base = None if args.config is None else load_config(args.config)
    if base is not None and base.params.r[0] != 0:
        raise Fail(f"{base.source}: [params] r[0] = {base.params.r[0]:g}: maneuvers of several segments are planned "
                   "for the CM mount only (r[0] = 0)", EXIT_USAGE)
    params = _core.SystemParams.paper_example() if base is None else base.params
    start = np.radians(args.start_deg) if args.start_deg is not None else \
        (np.radians(DEFAULT_START_DEG) if base is None else np.asarray(base.theta_in))
    q_goal = np.radians(args.goal_q_deg) if args.goal_q_deg is not None else \
        (_core.relative_angles(start) if base is None else _core.relative_angles(np.asarray(base.theta_fin)))
    ranges = []
    for j, opt in enumerate((args.q1_range_deg, args.q2_range_deg)):
        if opt is not None:
            lo, hi = opt
            if not lo < hi:
                raise Fail(f"--q{j + 1}-range-deg {lo:g} {hi:g}: the low end must be below the high end", EXIT_USAGE)
            ranges.append((math.radians(lo), math.radians(hi)))
        elif base is not None:
            ranges.append(None if base.q_range is None else base.q_range[j])
        else:
            ranges.append(tuple(math.radians(x) for x in DEFAULT_RANGE_DEG))
    q_range = None if ranges == [None, None] else tuple(ranges)
    n = args.max_segments if args.max_segments is not None else \
        (base.max_segments if base is not None and base.max_segments > 1 else MAX_SEGMENTS)
    wrap = args.wrap if args.wrap is not None else (True if base is None else base.wrap)
    m = Maneuver(params=params, theta_in=np.asarray(start, dtype=float), theta_fin=_goal(0.0, q_goal), T=None, b4=1.0,
                 source="maneuver-map" if base is None else base.source, max_segments=int(n), wrap=bool(wrap),
                 q_range=q_range)
    inputs = {"theta_in_deg": fmt.deg(m.theta_in).tolist(), "goal_q_deg": fmt.deg(q_goal).tolist(),
              "q_range_deg": None if q_range is None else
              [None if r is None else [math.degrees(r[0]), math.degrees(r[1])] for r in q_range],
              "max_segments": m.max_segments, "wrap": m.wrap, "step_deg": args.step_deg,
              "params": {k: getattr(params, k).tolist() for k in ("m", "I", "l", "r")}}
    return m, q_goal, inputs


def _goal(theta0: float, q) -> np.ndarray:
    """Absolute goal angles of a final attitude and an arm pose: (theta0, theta0 + q1, theta0 + q1 + q2)."""
    return np.array([theta0, theta0 + q[0], theta0 + q[0] + q[1]], dtype=float)


def goal_grid(step_deg: float) -> np.ndarray:
    """The final attitudes of the map: the full turn once.

    Parameters
    ----------
    step_deg : float
        The step, deg (> 0).

    Returns
    -------
    numpy.ndarray
        -180, -180 + step, ... below 180, deg.

    Raises
    ------
    Fail
        More than MAX_GOALS goals (exit 2).
    """
    n = 360.0 / step_deg
    if not n <= MAX_GOALS:
        raise Fail(f"--step-deg {step_deg:g} gives {n:.4g} goals over the full turn: at most {MAX_GOALS} (a step of "
                   f"{360 / MAX_GOALS:g} deg)", EXIT_USAGE)
    k = int(math.ceil(n - 1e-9))
    return -180.0 + step_deg * np.arange(k)


def one_segment(params, theta_in, goal, wrap: bool) -> bool:
    """Whether one quartic segment (the paper's planner, any b4, no joint ranges) reaches the goal.

    Parameters
    ----------
    params : ffplan.SystemParams
        The system (CM mount).
    theta_in, goal : numpy.ndarray
        Start and goal absolute angles, rad (3,).
    wrap : bool
        Whether the goal's attitude counts modulo 2 pi (one turn either way is tried too).

    Returns
    -------
    bool
        True when the exact b4 interval of the goal (``ffplan.b4_interval``, unbounded) is not empty.
    """
    for k in ((-1, 0, 1) if wrap else (0,)):
        try:
            if _core.b4_interval(params, theta_in, goal + 2 * math.pi * k, None) is not None:
                return True
        except _core.FfplanError:
            pass
    return False


def sweep(m: Maneuver, q_goal, theta0_deg) -> list[dict]:
    """Plans a maneuver to each final attitude, with a progress bar on a terminal.

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The template: system, start, ranges, max_segments, wrap.
    q_goal : numpy.ndarray
        The goal arm pose (q1, q2), rad.
    theta0_deg : numpy.ndarray
        The final attitudes, deg.

    Returns
    -------
    list of dict
        A row per goal: theta0_fin_deg, segments (None if refused), lower_bound_segments, turns, T_s, margin,
        one_segment_quartic, refused (the error code or None), plan_ms.

    Raises
    ------
    Fail
        An input error (exit 2), or a refusal that holds for every goal (the branch of the inverse, exit 3).
    """
    kw = {"q_range": q_range_array(m.q_range), "max_segments": m.max_segments, "wrap": m.wrap}
    rows = []
    with progress(len(theta0_deg), "maneuver-map") as bar:
        for x in theta0_deg:
            goal = _goal(math.radians(x), q_goal)
            row = {"theta0_fin_deg": float(x), "segments": None, "lower_bound_segments": None, "turns": None,
                   "T_s": None, "margin": None, "one_segment_quartic": one_segment(m.params, m.theta_in, goal, m.wrap),
                   "refused": None}
            t0 = time.perf_counter()
            try:
                man = _core.plan_maneuver(m.params, m.theta_in, goal, **kw)
                row.update(segments=len(man.segments), lower_bound_segments=int(man.lower_bound_segments),
                           turns=int(man.turns), T_s=float(man.T), margin=float(man.margin))
            except _core.FfplanError as e:
                if category(e) == "Input" or str(e.code) == "DifferentBranches":
                    f = refusal(_with_goal(m, goal), e, option="--max-segments", range_key="--q{j}-range-deg ")
                    raise Fail(f"{f} (final attitude {x:g} deg; it holds for every final attitude)"
                               if f.exit_code == EXIT_UNPLANNABLE else str(f), f.exit_code, error_code=f.error_code,
                               category=f.category) from None
                row.update(refused=str(e.code), lower_bound_segments=lower_bound_of(e))
            row["plan_ms"] = 1e3 * (time.perf_counter() - t0)
            rows.append(row)
            bar.update(1)
    return rows


def _with_goal(m: Maneuver, goal) -> Maneuver:
    return dataclasses.replace(m, theta_fin=np.asarray(goal, dtype=float), source=m.source)


def distribution(rows: list[dict]) -> dict:
    """The counts of a map.

    Parameters
    ----------
    rows : list of dict
        The rows of ``sweep``.

    Returns
    -------
    dict
        goals, segments (count per number of segments), refused (count per error code), one_segment_quartic,
        lower_bound_range, plan_ms_median, plan_ms_max.
    """
    counts: dict[str, int] = {}
    refused: dict[str, int] = {}
    for r in rows:
        if r["segments"] is None:
            refused[r["refused"]] = refused.get(r["refused"], 0) + 1
        else:
            counts[str(r["segments"])] = counts.get(str(r["segments"]), 0) + 1
    lbs = [r["lower_bound_segments"] for r in rows if r["lower_bound_segments"] is not None]
    times = [r["plan_ms"] for r in rows]
    return {"goals": len(rows), "segments": dict(sorted(counts.items(), key=lambda kv: int(kv[0]))),
            "refused": refused, "one_segment_quartic": sum(bool(r["one_segment_quartic"]) for r in rows),
            "lower_bound_range": [min(lbs), max(lbs)] if lbs else None,
            "plan_ms_median": float(np.median(times)) if times else None,
            "plan_ms_max": float(np.max(times)) if times else None}


def csv_text(rows: list[dict]) -> str:
    """The map as CSV text.

    Parameters
    ----------
    rows : list of dict
        The rows of ``sweep``.

    Returns
    -------
    str
        A header (CSV_HEADER) and one row per final attitude (CRLF; empty fields where a goal was refused).
    """
    def f(x):
        return "" if x is None else (str(int(x)) if isinstance(x, bool) else (f"{x:.10g}" if isinstance(x, float)
                                                                              else str(x)))

    keys = CSV_HEADER.strip().split(",")
    return CSV_HEADER + "".join(",".join(f(r[k]) for k in keys) + "\r\n" for r in rows)


def print_map(doc: dict, files, out) -> None:
    """Prints the text summary of ``ffplan maneuver-map``.

    Parameters
    ----------
    doc : dict
        The report (input, distribution, table).
    files : list of pathlib.Path
        The files written.
    out : pathlib.Path
        The output folder.
    """
    i, d = doc["input"], doc["distribution"]
    rng = i["q_range_deg"]
    print(f"ffplan {doc['ffplan_version']} - maneuver map: segments needed for every final attitude ({doc['source']})")
    print(f"  start theta = {fmt.f3(i['theta_in_deg'])} deg; goal arm pose q = ({i['goal_q_deg'][0]:g}, "
          f"{i['goal_q_deg'][1]:g}) deg; " + ", ".join(
              f"q{j + 1} " + ("unbounded" if rng is None or rng[j] is None else
                              f"in [{rng[j][0]:g}, {rng[j][1]:g}] deg") for j in range(2)))
    th = [r["theta0_fin_deg"] for r in doc["table"]]
    print(f"  {d['goals']} final attitudes theta0_fin = {th[0]:g} .. {th[-1]:g} deg (step {i['step_deg']:g} deg), "
          f"attitude {'modulo 360 deg' if i['wrap'] else 'exactly'}, up to {i['max_segments']} segments")
    print("  segments needed:  " + "   ".join(f"{k}: {v}" for k, v in d["segments"].items()))
    print("  refused: " + (", ".join(f"{v} {k}" for k, v in d["refused"].items()) or "none"))
    lb = d["lower_bound_range"]
    if lb is not None:
        print(f"  lower bound on the segments (joint ranges): {lb[0]} .. {lb[1]}; one quartic segment (no ranges) "
              f"reaches {d['one_segment_quartic']} of the goals")
    print(f"  planning time per goal: median {d['plan_ms_median']:.3g} ms, max {d['plan_ms_max']:.3g} ms")
    fmt.print_files(files, out)


def run(args) -> int:
    """``ffplan maneuver-map``: sweep, write maneuver_map.csv and maneuver_map.png, print the summary (or JSON).

    Parameters
    ----------
    args : argparse.Namespace
        The command's options.

    Returns
    -------
    int
        EXIT_OK.

    Raises
    ------
    Fail
        Bad input (exit 2), a refusal that holds for every goal or a map with no goal planned (exit 3).
    """
    out = prepare_outputs(args)
    theta0_deg = goal_grid(args.step_deg)
    m, q_goal, inputs = map_setup(args)
    rows = sweep(m, q_goal, theta0_deg)
    doc = {"ffplan_version": _core.__version__, "source": m.source, "input": inputs,
           "distribution": distribution(rows), "table": rows}
    files = [out.write_text("maneuver_map.csv", csv_text(rows))]
    if not args.no_figures:
        from ..figures import maneuver_map_figure  # matplotlib only when drawing

        fig = maneuver_map_figure(rows, max_segments=m.max_segments, start_deg=inputs["theta_in_deg"],
                                  goal_q_deg=inputs["goal_q_deg"], q_range_deg=inputs["q_range_deg"], wrap=m.wrap)
        files.insert(0, out.save_figure("maneuver_map.png", fig, dpi=130))
    fmt.report(doc, files, args.json, lambda: print_map(doc, files, out.path))
    out.report_replaced()
    if all(r["segments"] is None for r in rows):
        plural = "s" if m.max_segments != 1 else ""
        raise Fail(f"{m.source}: no final attitude of the map can be planned within {m.max_segments} segment{plural} "
                   f"({', '.join(doc['distribution']['refused'])}); the map is written", EXIT_UNPLANNABLE,
                   category="Infeasible")
    return EXIT_OK
