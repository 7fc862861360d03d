"""``ffplan reach``: exact reachable final attitudes and b4 ranges (Eqs. 27, 31), and the map of feasible
(theta0_fin, b4) of the quartic u(w); for r0 > 0 the general-mount sets."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from .. import _core
from ..config import Maneuver
from . import format as fmt
from .args import EPILOG, add_out, finite_range, int_in, number
from .common import EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, Fail, OutputDir, category, core_failure, maneuver, \
    prepare_outputs, progress

PAPER_B4_BOUNDS = (-100.0, 100.0)  # Section IV's scan range of b4
MAX_GRID = 20001  # rows or columns of the map


def register(sub) -> None:
    rp = sub.add_parser("reach", help="exact reachable final attitudes and b4 ranges, and a map of them",
                        description=fmt.wrap("For the start and the goal joint angles of a maneuver (default: the "
                        "paper's example), print the exact interval of reachable final spacecraft attitudes "
                        "theta0_fin (Eq. 27 with h of Eq. 31 on the whole path) for each degree of u(w), with the "
                        "constraint active at each end and the physical bound of one segment, and the exact b4 "
                        "interval of the goal's theta0_fin; draw the feasible (theta0_fin, b4) of the quartic "
                        "(reach_map.png, reach_map.csv)."),
                        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    rp.add_argument("--config", metavar="FILE.toml", type=Path, help="maneuver file (default: the paper's example)")
    rp.add_argument("--degree", metavar="N", type=int_in(4, 11, "the degree of u(w) "), nargs="+", default=[4],
                    help="degrees of u(w), 4 (the paper's Eq. 28) to 11 (default: 4), e.g. --degree 4 5 7")
    rp.add_argument("--b4-min", metavar="X", type=number("--b4-min"), default=None,
                    help="lower bound on b4 (default: -100, the paper's scan range); any finite number, e.g. -1e3")
    rp.add_argument("--b4-max", metavar="Y", type=number("--b4-max"), default=None,
                    help="upper bound on b4 (default: 100)")
    rp.add_argument("--b4-unbounded", action="store_true", help="no bound on b4")
    rp.add_argument("--theta0-step-deg", metavar="S", type=number("--theta0-step-deg", positive=True), default=0.25,
                    help="theta0_fin step of the map grid, deg (default: 0.25)")
    rp.add_argument("--b4-step", metavar="S", type=number("--b4-step", positive=True), default=None,
                    help="b4 step of the map grid (default: 1/400 of the b4 range shown)")
    add_out(rp)
    rp.set_defaults(run=run)


def reach_bounds(args):
    """The b4 bounds of the options: None (unbounded) or a finite (lo, hi) whose width is a finite double."""
    if args.b4_unbounded:
        if args.b4_min is not None or args.b4_max is not None:
            raise Fail("--b4-unbounded cannot be combined with --b4-min or --b4-max", EXIT_USAGE)
        return None
    lo = PAPER_B4_BOUNDS[0] if args.b4_min is None else args.b4_min
    hi = PAPER_B4_BOUNDS[1] if args.b4_max is None else args.b4_max
    if not lo < hi:
        raise Fail(f"the b4 bounds must satisfy --b4-min < --b4-max, got {lo:g} and {hi:g}", EXIT_USAGE)
    return finite_range(lo, hi, "--b4-min .. --b4-max")


def run(args) -> int:
    out = prepare_outputs(args)
    bounds = reach_bounds(args)
    m, title = maneuver(args)
    degrees = list(dict.fromkeys(args.degree))
    if m.params.r[0] > 0:
        return run_general(m, degrees=degrees, bounds=bounds, as_json=args.json, title=title)
    return run_cm(m, out, degrees=degrees, bounds=bounds, theta0_step_deg=args.theta0_step_deg, b4_step=args.b4_step,
                  as_json=args.json, figures=not args.no_figures, title=title)


def general_reach(m: Maneuver, bounds) -> tuple:
    """reachable_attitudes and b4_interval for r0 > 0 (general planner); FfplanError propagates."""
    R = _core.reachable_attitudes(m.params, m.theta_in, m.theta_fin[1], m.theta_fin[2], bounds)
    try:
        iv = _core.b4_interval(m.params, m.theta_in, m.theta_fin, None)
    except _core.FfplanError as e:  # e.g. BoundsInvalid: the v-domain interval is unbounded
        if str(e.code) != "BoundsInvalid":
            raise
        iv = _core.b4_interval(m.params, m.theta_in, m.theta_fin, bounds)
    return R, iv


def b4_grid(bounds, curves_lo, curves_hi, step):
    """The b4 axis of the map: the bounds (if any) and the exact boundary curves, padded by 5 %."""
    vals = [x for x in (curves_lo + curves_hi) if math.isfinite(x)]
    if bounds is not None:
        vals += [x for x in bounds if math.isfinite(x)]
    if not vals:
        vals = [-1.0, 1.0]
    lo, hi = float(min(vals)), float(max(vals))
    if bounds is not None and all(math.isfinite(x) for x in bounds):  # the bounded box, and a little beyond
        lo, hi = min(lo, bounds[0]), max(hi, bounds[1])
    if hi > lo:
        finite_range(lo, hi, "the b4 axis of the map")
    pad = 0.05 * (hi - lo) if hi > lo else 1.0
    lo, hi = lo - pad, hi + pad
    if step is None:
        step = (hi - lo) / 400.0
    n = float(hi - lo) / step
    if not n < MAX_GRID:
        raise Fail(f"--b4-step {step:g} gives {n:.4g} rows over [{lo:.4g}, {hi:.4g}]: at most {MAX_GRID}", EXIT_USAGE)
    return lo + step * np.arange(int(math.floor(n)) + 1)


def run_general(m: Maneuver, *, degrees: list[int], bounds, as_json: bool, title: str) -> int:
    """ffplan reach for r0 > 0: the general planner's reachable sets and the goal's b4 interval (no map: the fold and
    sheet checks need a plan per point)."""
    if degrees != [4]:
        raise Fail("--degree other than 4 is only available for the CM mount (r0 = 0); this maneuver has r0 = "
                    f"{m.params.r[0]:g} m", EXIT_USAGE)
    try:
        R, iv = general_reach(m, bounds)
        iv_b = _core.b4_interval(m.params, m.theta_in, m.theta_fin, bounds) if bounds is not None else iv
    except _core.FfplanError as e:
        raise core_failure(m, e, "reachability") from None
    th_in, th_fin = m.theta_in, m.theta_fin
    doc = {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "general": True,
        "input": {"theta_in_deg": fmt.deg(th_in).tolist(), "theta1_fin_deg": float(fmt.deg(th_fin[1])),
                  "theta2_fin_deg": float(fmt.deg(th_fin[2])), "goal_theta0_fin_deg": float(fmt.deg(th_fin[0])),
                  "r0_m": float(m.params.r[0]), "b4": m.b4, "b4_bounds": fmt.bounds_doc(bounds), "degrees": [4]},
        "reachable": fmt.greach_doc(R),
        "goal_b4_interval": fmt.gb4_doc(iv_b),
        "goal_b4_interval_unbounded": fmt.gb4_doc(iv),
    }
    fmt.report(doc, [], as_json, lambda: fmt.print_reach_general(doc, R, bounds, title))
    return EXIT_OK


def run_cm(m: Maneuver, out: OutputDir, *, degrees: list[int], bounds, theta0_step_deg: float,
           b4_step: float | None, as_json: bool, figures: bool, title: str) -> int:
    th_in, th_fin = m.theta_in, m.theta_fin
    reach = {}
    failures = []
    for d in degrees:
        try:
            reach[d] = _core.reachable_attitudes(m.params, th_in, th_fin[1], th_fin[2], bounds, d)
        except _core.FfplanError as e:
            if category(e) == "Numerical":  # a numerical failure of one degree: report it, keep the others
                reach[d] = e
                failures.append(d)
                continue
            raise core_failure(m, e, "reachability") from None
    try:
        iv_goal = _core.b4_interval(m.params, th_in, th_fin, bounds)
        iv_goal_free = _core.b4_interval(m.params, th_in, th_fin, None)
        bound = _core.single_segment_bound(m.params, th_in, th_fin[1], th_fin[2])
    except _core.FfplanError as e:
        raise core_failure(m, e, "reachability") from None

    # the map: theta0_fin over the physical bound (padded), b4 over the bounds and the exact boundary
    b_lo_deg, b_hi_deg = fmt.deg(bound[0]), fmt.deg(bound[1])
    pad = 0.06 * (b_hi_deg - b_lo_deg)
    x0, x1 = b_lo_deg - pad, b_hi_deg + pad
    n_x = float(x1 - x0) / theta0_step_deg + 1
    if not n_x <= MAX_GRID:
        raise Fail(f"--theta0-step-deg {theta0_step_deg:g} gives {n_x:.4g} columns over [{x0:.4g}, {x1:.4g}] deg: "
                   f"at most {MAX_GRID}", EXIT_USAGE)
    n_x = int(math.floor(n_x))
    theta0_deg = x0 + theta0_step_deg * np.arange(n_x)
    fine_deg = np.linspace(x0, x1, max(2001, n_x))
    goal = th_fin.copy()
    curve_lo, curve_hi = np.full(len(fine_deg), np.nan), np.full(len(fine_deg), np.nan)
    with progress(len(fine_deg) + len(theta0_deg), "reach: b4 intervals") as bar:
        for k, x in enumerate(fine_deg):  # the exact boundary of |h| < 1 (no b4 bound)
            goal[0] = np.deg2rad(x)
            iv = _core.b4_interval(m.params, th_in, goal, None)
            if iv is not None:
                curve_lo[k], curve_hi[k] = iv.lo, iv.hi
            bar.update(1)
        b4_axis = b4_grid(bounds, [x for x in curve_lo if x == x], [x for x in curve_hi if x == x], b4_step)
        feasible = np.zeros((len(b4_axis), len(theta0_deg)), dtype=bool)
        for j, x in enumerate(theta0_deg):  # the grid, from the exact interval of each column (with the bounds)
            goal[0] = np.deg2rad(x)
            iv = _core.b4_interval(m.params, th_in, goal, bounds)
            if iv is not None:
                feasible[:, j] = (b4_axis > iv.lo) & (b4_axis < iv.hi)
            bar.update(1)

    doc = {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "input": {
            "theta_in_deg": fmt.deg(th_in).tolist(),
            "theta1_fin_deg": float(fmt.deg(th_fin[1])),
            "theta2_fin_deg": float(fmt.deg(th_fin[2])),
            "goal_theta0_fin_deg": float(fmt.deg(th_fin[0])),
            "b4": m.b4,
            "b4_bounds": fmt.bounds_doc(bounds),
            "degrees": list(degrees),
        },
        "physical_bound_deg": [float(b_lo_deg), float(b_hi_deg)],
        "reachable": [
            {"degree": d, "error": f"{r.code}: {r}"} if isinstance(r, Exception) else fmt.reach_doc(r, d)
            for d, r in reach.items()
        ],
        "goal_b4_interval": fmt.interval_doc(iv_goal),
        "goal_b4_interval_unbounded": fmt.interval_doc(iv_goal_free),
        "map": {"theta0_deg": [float(theta0_deg[0]), float(theta0_deg[-1]), len(theta0_deg)],
                "b4": [float(b4_axis[0]), float(b4_axis[-1]), len(b4_axis)],
                "feasible_fraction": float(feasible.mean())},
    }
    b_str = [f"{b:.10g}" for b in b4_axis]
    rows = ["theta0_deg,b4,feasible\r\n"]
    for j, x in enumerate(theta0_deg):
        xs = f"{x:.10g}"
        rows.append("".join(f"{xs},{b},{int(ok)}\r\n" for b, ok in zip(b_str, feasible[:, j])))
    csv_path = out.write_text("reach_map.csv", "".join(rows))
    files = [csv_path]
    if figures:
        from ..figures import reach_map_figure  # matplotlib only when drawing

        fig = reach_map_figure(theta0_deg, b4_axis, feasible, fine_deg, curve_lo, curve_hi, bounds=bounds,
                               bound_deg=(b_lo_deg, b_hi_deg), reach={d: r for d, r in reach.items()
                                                                      if not isinstance(r, Exception)},
                               goal_deg=float(fmt.deg(th_fin[0])), goal_b4=m.b4, goal_iv=iv_goal,
                               joints_deg=(float(fmt.deg(th_fin[1])), float(fmt.deg(th_fin[2]))),
                               start_deg=fmt.deg(th_in).tolist())
        files.insert(0, out.save_figure("reach_map.png", fig, dpi=130))
    fmt.report(doc, files, as_json, lambda: fmt.print_reach(doc, reach, title, files, out.path))
    out.report_replaced()
    if failures:
        print(f"error: reachability failed for degree {', '.join(map(str, failures))} "
              f"({reach[failures[0]].code}: {reach[failures[0]]})", file=sys.stderr)
        return EXIT_RUNTIME
    return EXIT_OK


