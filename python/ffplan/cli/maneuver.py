"""``ffplan plan`` for a maneuver of several rest-to-rest segments ([maneuver] max_segments > 1, or
``--max-segments``): the core's ``plan_maneuver`` (CM mount), refusals that name the bound that blocks, the CVODE
check, the per-segment summary and the same output files as a single plan."""
from __future__ import annotations

import math
import re
import sys

import numpy as np

from .. import _core
from ..config import MAX_SEGMENTS, Maneuver
from . import format as fmt
from .common import EXIT_OK, EXIT_RUNTIME, EXIT_UNPLANNABLE, EXIT_USAGE, Fail, OutputDir, core_failure

__all__ = ["q_range_array", "plan_segments", "refusal", "run_segments"]

_LOWER_BOUND = re.compile(r"lower bound: (\d+) segment")


def q_range_array(q_range) -> np.ndarray | None:
    """The ``q_range`` argument of ``plan_maneuver`` from a maneuver file's ranges.

    Parameters
    ----------
    q_range : tuple or None
        ((q1_lo, q1_hi) or None, (q2_lo, q2_hi) or None), rad, or None (no range).

    Returns
    -------
    numpy.ndarray or None
        Shape (2, 2), rad, +-inf for a joint without a range; None without any range.
    """
    if q_range is None:
        return None
    return np.array([[-math.inf, math.inf] if r is None else [r[0], r[1]] for r in q_range], dtype=float)


def lower_bound_of(e: _core.FfplanError) -> int | None:
    """The lower bound on the number of segments that a refusal of ``plan_maneuver`` states.

    Parameters
    ----------
    e : ffplan.FfplanError
        The refusal (SegmentBudget and JointRangeViolated messages end with "(lower bound: N segments; ...)").

    Returns
    -------
    int or None
        N, or None when the message states none.
    """
    hit = _LOWER_BOUND.search(str(e))
    return None if hit is None else int(hit.group(1))


#: how a joint range is named in messages: the maneuver file's key (the command line's option for maneuver-map)
RANGE_KEY = "[limits] q{j}_range_deg = "


def _range_text(m: Maneuver, j: int, key: str = RANGE_KEY) -> str:
    r = None if m.q_range is None else m.q_range[j]
    return f"q{j + 1} unbounded" if r is None else \
        f"{key.format(j=j + 1)}[{math.degrees(r[0]):g}, {math.degrees(r[1]):g}]"


def refusal(m: Maneuver, e: _core.FfplanError, *, option: str = "[maneuver] max_segments",
            range_key: str = RANGE_KEY) -> Fail:
    """A refusal of ``plan_maneuver`` as one line that names the bound that blocks, with its exit code.

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The maneuver file (its source, ranges and max_segments).
    e : ffplan.FfplanError
        The core's refusal.
    option : str
        How the user set the segment budget (the file's key or the command-line option), for the message.
    range_key : str
        How the joint ranges are named ("{j}" is the joint number).

    Returns
    -------
    Fail
        Exit 3 for the infeasible refusals (segment budget, joint range, branch), 2 for bad input.
    """
    code = str(e.code)
    src = f"{m.source}: "
    ranges = f"{_range_text(m, 0, range_key)}, {_range_text(m, 1, range_key)}"
    lb = lower_bound_of(e)
    n = m.max_segments
    if code == "SegmentBudget":
        if lb is not None and lb > n:
            why = (f"the segment budget blocks: the joint ranges ({ranges}) limit "
                   f"each segment's attitude change, so at least {lb} segments are needed, and {option} = {n}")
        elif n < MAX_SEGMENTS:
            why = (f"the segment budget blocks: no chain of up to {n} segments found ({option} = {n}; lower bound "
                   f"{lb if lb is not None else '?'}); allow more, up to {MAX_SEGMENTS}")
        else:
            why = (f"no chain of up to {MAX_SEGMENTS} segments found (lower bound {lb if lb is not None else '?'}): "
                   f"the joint ranges block ({ranges}); widen them")
    elif code == "JointRangeViolated":
        why = (f"the q1 range blocks: every chain found leaves {_range_text(m, 0, range_key)} on the dense check "
               "of q1 = "
               f"theta1 - theta0 (lower bound {lb if lb is not None else '?'} segments)")
    elif code == "DifferentBranches":
        q_in, q_fin = np.degrees(_core.relative_angles(m.theta_in)), np.degrees(_core.relative_angles(m.theta_fin))
        why = (f"the branch of the inverse blocks: start q2 = {q_in[1]:.6g} deg and goal q2 = {q_fin[1]:.6g} deg lie "
               "on different branches (sign of sin q2 or whole turns differ), and no segment crosses a stretched or "
               "folded arm (|h| = 1)")
    elif code == "GoalOutsideJointRange":
        j = int(getattr(e, "index", -1) or 0)
        q_in, q_fin = np.degrees(_core.relative_angles(m.theta_in)), np.degrees(_core.relative_angles(m.theta_fin))
        r = _range_text(m, j, range_key)
        lo, hi = (math.degrees(x) for x in m.q_range[j]) if m.q_range and m.q_range[j] else (-math.inf, math.inf)
        which = "start" if not lo <= q_in[j] <= hi else "goal"
        q = q_in[j] if which == "start" else q_fin[j]
        return Fail(f"{src}{r}: the {which}'s q{j + 1} = {q:.6g} deg is outside it (q1 = theta1 - theta0, "
                    "q2 = theta2 - theta1 as written)", EXIT_USAGE, error_code=code, category="Input")
    else:
        return core_failure(m, e)
    return Fail(f"{src}cannot plan this maneuver ({code}): {why}", EXIT_UNPLANNABLE, error_code=code,
                category="Infeasible")


def plan_segments(m: Maneuver, *, option: str = "[maneuver] max_segments"):
    """The maneuver of a file: ``ffplan.plan_maneuver`` with its ranges, budget, wrap and T; with [limits] bounds,
    the core's ``limits=`` when it has one, else the shortest total T (segments in proportion) within them.

    Parameters
    ----------
    m : ffplan.config.Maneuver
        A maneuver file with max_segments > 1 (CM mount).
    option : str
        How the budget was set, for refusals.

    Returns
    -------
    ffplan.Maneuver
        The planned maneuver.

    Raises
    ------
    Fail
        A refusal (exit 3 infeasible, 2 bad input) naming the bound that blocks.
    """
    kw = {"q_range": q_range_array(m.q_range), "max_segments": m.max_segments, "T": m.T, "wrap": m.wrap}
    if m.limits is not None:
        kw["limits"] = m.limits  # T = None: each segment's shortest quintic within the bounds
    try:
        return _core.plan_maneuver(m.params, m.theta_in, m.theta_fin, **kw)
    except _core.FfplanError as e:
        if m.limits is None or m.T is None or e.code != _core.ErrorCode.DurationInvalid:
            raise refusal(m, e, option=option) from None
    try:  # the given T is too short for the bounds: say how short the shortest is
        shortest = _core.plan_maneuver(m.params, m.theta_in, m.theta_fin, **{**kw, "T": None}).T
    except _core.FfplanError as e:
        raise refusal(m, e, option=option) from None
    raise Fail(f"{m.source}: [timing] T_s = {m.T:g} is shorter than the shortest maneuver within [limits] "
               f"(each segment's shortest quintic), {shortest:.6g} s (omit T_s for it)",
               EXIT_UNPLANNABLE, error_code="DurationInvalid", category="Infeasible")


def slowdown(m: Maneuver, man) -> float:
    """How much slower the maneuver must fly to keep within the [limits] bounds.

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The maneuver file (its ``limits``, an ffplan.Limits).
    man : ffplan.Maneuver
        The planned maneuver.

    Returns
    -------
    float
        max over the segments of (the shortest quintic T of its path within the limits, ``ffplan.minimum_duration``)
        / (its T): above 1 a bound is broken, below 1 the maneuver could be faster.

    Raises
    ------
    Fail
        The core's limits check failed.
    """
    try:
        return max(_core.minimum_duration(s, m.limits).T / s.T for s in man.segments)
    except _core.FfplanError as e:
        raise core_failure(m, e, "the limits check") from None


def _flown(m: Maneuver, man):
    """The maneuver itself (quintic law), or re-timed under [limits] when the core can re-time a Maneuver."""
    if m.limits is None or m.law == "quintic":
        return man
    try:
        return _core.retime(man, m.limits, method=m.law)
    except TypeError:
        pass
    except _core.FfplanError as e:
        if str(e.code) not in ("MethodInvalid", "OptionInvalid"):
            raise core_failure(m, e) from None
    raise Fail(f"{m.source}: [timing] law = {m.law!r} needs ffplan.retime of a maneuver, which this ffplan core does "
               "not have; use law = \"quintic\"", EXIT_USAGE)


def segment_docs(man) -> list[dict]:
    """The segments of a maneuver as report entries.

    Parameters
    ----------
    man : ffplan.Maneuver
        The maneuver.

    Returns
    -------
    list of dict
        Per segment: index (from 1), t_start_s, T_s, margin, b4, theta_start_deg, theta_end_deg (the waypoint it
        ends at) and q_end_deg.
    """
    t0 = np.asarray(man.segment_times)
    wp = np.degrees(np.asarray(man.waypoints))
    docs = []
    for i, s in enumerate(man.segments):
        q = np.degrees(_core.relative_angles(np.asarray(man.waypoints)[i + 1]))
        docs.append({"index": i + 1, "t_start_s": float(t0[i]), "T_s": float(s.T), "margin": float(s.margin),
                     "b4": float(s.b4),
                     "theta_start_deg": wp[i].tolist(), "theta_end_deg": wp[i + 1].tolist(), "q_end_deg": q.tolist()})
    return docs


def maneuver_doc(m: Maneuver, man, flown, pk, chk, rtol, atol) -> dict:
    """The JSON summary of a maneuver: the fields of a plan's summary where they apply, and the segments.

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The maneuver file.
    man : ffplan.Maneuver
        The planned maneuver.
    flown : plan-like
        What is flown (``man``, or its re-timing).
    pk : object
        Peaks (tau, q_dot, theta0_dot) of the flown motion.
    chk : ffplan.AttitudeCheck
        The CVODE check.
    rtol, atol : float
        Its tolerances.

    Returns
    -------
    dict
        input, maneuver (segments, lower_bound_segments, turns, theta_end_deg, margin, segment_list), peaks,
        verify.
    """
    turns = int(man.turns)
    return {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "input": {
            "params": {k: getattr(m.params, k).tolist() for k in ("m", "I", "l", "r")},
            "theta_in_deg": fmt.deg(m.theta_in).tolist(),
            "theta_fin_deg": fmt.deg(m.theta_fin).tolist(),
            "T_s": flown.T,
            "T_given_s": m.T,
            "max_segments": m.max_segments,
            "wrap": m.wrap,
            "q_range_deg": None if m.q_range is None else
            [None if r is None else [math.degrees(r[0]), math.degrees(r[1])] for r in m.q_range],
            "min_margin": m.min_margin,
            "law": m.law,
        },
        "maneuver": {
            "planner": "plan_maneuver (CM mount; quartic segments, fewest segments, Eqs. 7, 25a)",
            "segments": len(man.segments),
            "lower_bound_segments": int(man.lower_bound_segments),
            "turns": turns,
            "theta_end_deg": fmt.deg(np.asarray(man.theta_fin)).tolist(),
            "margin": float(man.margin),
            "limits_in_core": m.limits is not None,  # the core times maneuvers under [limits]
            "segment_list": segment_docs(man),
        },
        "peaks": {"tau_Nm": pk.tau.tolist(), "q_dot_deg_s": fmt.deg(pk.q_dot).tolist(),
                  "theta0_dot_deg_s": float(fmt.deg(pk.theta0_dot))},
        "verify": {
            "method": "SUNDIALS CVODE on Eq. 3 (zero momentum, relative coordinates)",
            "rtol": rtol, "atol": atol, "max_error_rad": chk.max_error, "final_error_rad": chk.final_error,
            "theta0_final_deg": float(fmt.deg(chk.theta0_final)), "steps": chk.steps, "rhs_evals": chk.rhs_evals,
        },
    }


def limits_doc(m: Maneuver, man, flown, dense) -> dict | None:
    """The [limits] part of a maneuver's summary.

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The maneuver file (ranges, limits).
    man : ffplan.Maneuver
        The planned maneuver.
    flown : plan-like
        What is flown.
    dense : ffplan.Trajectory
        Dense samples of ``flown`` (1 kHz, at least 4001).

    Returns
    -------
    dict or None
        None without ranges and bounds; else the joint extremes (deg) and ranges and, with torque and rate bounds,
        the peak usage of each (sampled), the shortest total T within them and the bound that sets it.
    """
    from .plan import USAGE_RATE_HZ, _KINDS, _usage  # noqa: PLC0415 (plan imports this module)

    if m.q_range is None and m.limits is None:
        return None
    rng = None if m.q_range is None else [None if r is None else fmt.deg(np.asarray(r)).tolist() for r in m.q_range]
    doc = {"q_range_deg": rng, "q_extremes_deg": [[float(fmt.deg(np.min(dense.q[:, j]))),
                                                   float(fmt.deg(np.max(dense.q[:, j])))] for j in range(2)]}
    L = m.limits
    if L is None:
        return doc
    usage = _usage(dense, L)
    doc.update({"law": m.law, "duration": "minimum" if m.T is None else "given", "T_s": flown.T,
                "bounds": {"tau_max_Nm": list(L.tau_max), "q_dot_max_deg_s": fmt.deg(L.q_dot_max).tolist(),
                           "q_ddot_max_deg_s2": None if L.q_ddot_max is None else fmt.deg(L.q_ddot_max).tolist(),
                           "q_range_deg": rng},
                "usage": usage, "usage_source": "samples", "usage_sampling_hz": USAGE_RATE_HZ,
                "shortest_quintic_T_s": man.T * slowdown(m, man), "active": []})
    if m.T is None or flown is not man:
        kind, key, j = max(((kind, key, j) for kind, key in _KINDS for j in range(2)
                            if (usage[key] or [None] * 2)[j] is not None), key=lambda c: usage[c[1]][c[2]])
        k = int(np.argmax(np.abs(getattr(dense, key)[:, j])))
        bound = {"tau": L.tau_max, "q_dot": L.q_dot_max, "q_ddot": L.q_ddot_max}[key][j]
        doc["active"] = [{"kind": kind, "joint": j + 1, "bound": bound, "t_start_s": float(dense.t[k]),
                          "t_end_s": float(dense.t[k]), "usage": usage[key][j], "source": "sampled"}]
    return doc


def print_maneuver(s: dict, title: str, files, out) -> None:
    """Prints the text summary of a maneuver (degrees).

    Parameters
    ----------
    s : dict
        The summary (``maneuver_doc`` with ``limits``).
    title : str
        The first line's title.
    files : list of pathlib.Path
        The files written.
    out : pathlib.Path
        The output folder.
    """
    i, mv, k, v = s["input"], s["maneuver"], s["peaks"], s["verify"]
    print(f"ffplan {s['ffplan_version']} - {title}")
    mod = " (attitude modulo 360 deg)" if i["wrap"] else " (attitude exactly)"
    pace = "" if i["T_given_s"] is not None else (
        ", the shortest within [limits]"
        if s.get("limits") and "bounds" in s["limits"] else
        ", each segment at the paper example's pace (10 s per 80 deg of joint travel)")
    print(f"  start theta = {fmt.f3(i['theta_in_deg'])} deg, goal theta = {fmt.f3(i['theta_fin_deg'])} deg{mod}, "
          f"T = {i['T_s']:.6g} s{pace}")
    n, lb = mv["segments"], mv["lower_bound_segments"]
    print(f"  maneuver: {n} rest-to-rest segment{'s' if n != 1 else ''} (max_segments = {i['max_segments']}); "
          f"lower bound {lb}: no maneuver within the joint ranges has fewer")
    rng = i["q_range_deg"]
    print("  joint ranges: " + ", ".join(
        f"q{j + 1} " + ("unbounded" if rng is None or rng[j] is None else f"in [{rng[j][0]:g}, {rng[j][1]:g}] deg")
        for j in range(2)) + " (q2 held exactly, q1 checked densely)")
    if mv["turns"]:
        print(f"  ends at theta = {fmt.f3(np.round(mv['theta_end_deg'], 6))} deg: the goal + {mv['turns']} x 360 deg "
              "(the same attitude)")
    print("  segment  t_start (s)    T (s)    margin        b4   waypoint at its end: theta (deg)      q (deg)")
    for d in mv["segment_list"]:
        th, q = d["theta_end_deg"], d["q_end_deg"]
        print(f"  {d['index']:>7}  {d['t_start_s']:>11.3f} {d['T_s']:>8.3f}  {d['margin']:>8.5f} {d['b4']:>9.4g}   "
              f"({th[0]:8.3f}, {th[1]:8.3f}, {th[2]:8.3f})   ({q[0]:7.2f}, {q[1]:7.2f})")
    print(f"  peak |tau_1| (upper arm) = {k['tau_Nm'][0]:.4f} N m,  peak |tau_2| (forearm) = {k['tau_Nm'][1]:.4f} N m")
    print(f"  peak |q1_dot| = {k['q_dot_deg_s'][0]:.3f} deg/s,  |q2_dot| = {k['q_dot_deg_s'][1]:.3f} deg/s,  "
          f"|theta0_dot| = {k['theta0_dot_deg_s']:.3f} deg/s")
    lim = s.get("limits")
    if lim is not None and "bounds" in lim:
        fmt.print_limits(lim)
    elif lim is not None:
        fmt.print_joint_extremes(lim["q_extremes_deg"], lim["q_range_deg"])
    print(f"  CVODE attitude check (Eq. 3, rtol {v['rtol']:.0e}, atol {v['atol']:.0e}): max |error| = "
          f"{v['max_error_rad']:.3e} rad, final = {v['final_error_rad']:.3e} rad ({v['steps']} steps)")
    fmt.print_files(files, out)


def run_segments(m: Maneuver, out: OutputDir, args, *, title: str, option: str = "[maneuver] max_segments",
                 rtol: float = 1e-12, atol: float = 1e-14) -> int:
    """``ffplan plan`` for a maneuver: plan, check with CVODE, write the outputs, print the summary (or JSON).

    Parameters
    ----------
    m : ffplan.config.Maneuver
        The maneuver file (max_segments > 1).
    out : OutputDir
        The output folder.
    args : argparse.Namespace
        The command's options (--samples, --rate, --epoch, --no-figures, --no-gif, --json).
    title : str
        The report's title.
    option : str
        How the segment budget was set (for refusals).
    rtol, atol : float
        CVODE tolerances of the check.

    Returns
    -------
    int
        EXIT_OK.

    Raises
    ------
    Fail
        A refusal (exit 3 / 2), a failed check or an output that cannot be written (exit 1).
    """
    from .plan import _Peaks, _dense_samples, _rate_times_of, plan_check, write_outputs  # noqa: PLC0415 (a cycle)

    if m.T is not None and args.rate is not None:
        _rate_times_of(m.T, args)  # --rate checked against T before planning
    man = plan_segments(m, option=option)
    flown = _flown(m, man)
    rate_t = None if args.rate is None else _rate_times_of(flown.T, args)
    uniform = flown.sample(np.linspace(0.0, flown.T, args.samples))
    traj = uniform if rate_t is None else flown.sample(rate_t)
    dense = _dense_samples(flown)
    if man.margin < m.min_margin:
        raise Fail(f"{m.source}: the maneuver's margin min(1 - |h|) = {man.margin:.3g} is below [planner] min_margin "
                   f"= {m.min_margin:g}", EXIT_UNPLANNABLE, error_code="MarginTooSmall", category="Infeasible")
    try:
        # maneuvers fly for minutes: CVODE at rtol 1e-12 keeps the check near 1e-10 rad (1e-10 gives ~3e-8)
        chk = _core.verify_attitude(m.params, flown, rtol=rtol, atol=atol, max_steps=2_000_000)
    except _core.FfplanError as e:
        raise core_failure(m, e, "the CVODE check") from None
    summary = maneuver_doc(m, man, flown, _Peaks(dense), chk, rtol, atol)
    summary["limits"] = limits_doc(m, man, flown, dense)
    files = write_outputs(m, flown, uniform, traj, summary, out, args)
    failed = plan_check(m, chk, uniform, goal=np.asarray(man.theta_fin))
    if failed is not None:
        out.report_replaced()
        raise Fail(f"{m.source}: {failed}; the outputs in {out.path}/ are written for inspection", EXIT_RUNTIME,
                   category="Numerical")
    fmt.report(summary, files, args.json, lambda: print_maneuver(summary, title, files, out.path))
    if man.margin < 1e-3:
        print(f"warning: {m.source}: the maneuver's margin min(1 - |h|) = {man.margin:.3g} is below 1e-3: rates and "
              "torques grow like 1/sqrt(margin); [planner] min_margin refuses such maneuvers", file=sys.stderr)
    out.report_replaced()
    return EXIT_OK
