"""Report builders (JSON documents) and text printers shared by all commands. Formatting only: every number
comes from the core."""
from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np

from .. import _core
from ..config import Maneuver

def wrap(text: str) -> str:
    return textwrap.fill(text, width=88)


def deg(x):
    return np.rad2deg(x)


def is_general(pl) -> bool:
    return isinstance(pl, _core.GeneralPlan)


def f3(a) -> str:
    """(x, y, z) with %g."""
    return "(" + ", ".join(f"{x:g}" for x in a) + ")"


def b4_text(b4) -> str:
    """b4 of a maneuver for the reports ("none" for the numeric planner, which has no b4)."""
    return "none" if b4 is None else f"{b4:g}"


def bounds_text(b) -> str:
    """b4 bounds of a report document (None: unbounded; an infinite end is None too)."""
    if b is None:
        return "unbounded"
    return "in (" + ", ".join(("-inf" if k == 0 else "inf") if x is None else f"{x:g}" for k, x in enumerate(b)) + ")"


def at_text(a: dict) -> str:
    """A limit of a report document, with w where it has one."""
    return a["kind"] + (f" at w = {a['w_deg']:.2f} deg" if "w_deg" in a else "")


def print_files(files: list[Path], out: Path) -> None:
    if not files:
        return
    print(f"  wrote {len(files)} file{'s' if len(files) != 1 else ''} to {out}/:")
    for f in files:
        print(f"    {f.name}")


# Limits located on the path, and what w is there: CM mount |h| = 1 at w = theta1; any mount v at an
# annulus edge at w = arg Z. Other limits (b4 bounds, folds, other sheet) have no w.
_W_NAME = {"h=+1": "theta1", "h=-1": "theta1", "v=rho_max^2": "arg Z", "v=rho_min^2": "arg Z"}


def limit_doc(a) -> dict:
    d = {"kind": a.kind}
    if a.kind in _W_NAME:
        d["w_deg"] = float(deg(a.w))
    return d


def limit_text(a) -> str:
    if a.kind in _W_NAME:
        return f"{a.kind} at w = {_W_NAME[a.kind]} = {deg(a.w):.2f} deg"
    return a.kind


def pair_text(lower, upper) -> str:
    a, b = limit_text(lower), limit_text(upper)
    return a if a == b else f"{a} and {b}"


def interval_doc(iv) -> dict | None:
    if iv is None:
        return None
    return {"lo": iv.lo, "hi": iv.hi, "at_lo": limit_doc(iv.at_lo), "at_hi": limit_doc(iv.at_hi)}


def bounds_doc(bounds):
    return None if bounds is None else [None if math.isinf(x) else x for x in bounds]


def reach_doc(R, degree: int) -> dict:
    d = {"degree": degree, "empty": R is None}
    if R is not None:
        d["lo_deg"] = float(deg(R.lo))
        d["hi_deg"] = float(deg(R.hi))
        d["width_deg"] = float(deg(R.hi - R.lo))
        for key, end in (("at_lo", R.at_lo), ("at_hi", R.at_hi)):
            d[key] = {"theta0_deg": float(deg(end.theta0)), "b4": end.b4, "lower": limit_doc(end.lower),
                      "upper": limit_doc(end.upper)}
    return d


def greach_interval_doc(iv) -> dict:
    return {"lo_deg": float(deg(iv.lo)), "hi_deg": float(deg(iv.hi)), "at_lo": limit_doc(iv.at_lo),
            "at_hi": limit_doc(iv.at_hi), "b4_mid": iv.b4_mid}


def greach_doc(R) -> dict:
    if R is None:
        return {"empty": True, "checked": [], "v_domain": []}
    return {"empty": False, "checked": [greach_interval_doc(i) for i in R.intervals],
            "v_domain": [greach_interval_doc(i) for i in R.v_intervals], "truncated": R.truncated,
            "scan_deg": [float(deg(R.scan_lo)), float(deg(R.scan_hi))], "n_grid": R.n_grid}


def gb4_doc(iv) -> dict | None:
    if iv is None:
        return None
    return {"lo": iv.lo, "hi": iv.hi, "at_lo": limit_doc(iv.at_lo), "at_hi": limit_doc(iv.at_hi),
            "v_lo": iv.v_lo, "v_hi": iv.v_hi, "v_at_lo": limit_doc(iv.v_at_lo), "v_at_hi": limit_doc(iv.v_at_hi),
            "samples_ok": iv.samples_ok, "samples": iv.samples}


def plan_doc(pl) -> dict:
    if not is_general(pl):
        return {
            "method": "analytic",
            "transform": "CM mount (r0 = 0), Eq. 25",
            "b": pl.b.tolist(),
            "alpha": pl.alpha.tolist(),
            "h_in": pl.h_in,
            "h_fin": pl.h_fin,
            "h_min": pl.h_min,
            "h_max": pl.h_max,
            "w_at_h_min_deg": float(deg(pl.w_at_h_min)),
            "w_at_h_max_deg": float(deg(pl.w_at_h_max)),
            "margin": pl.margin,
            "low_margin": pl.low_margin,
            "branch": pl.branch,
            "turns": pl.turns,
        }
    d = {"method": pl.method, "fallback": pl.fallback,
         "transform": "general mount (r0 > 0): u = sum e_k theta_k, v = |Z|^2, w = arg Z (corrected Eq. 19)",
         "g": None if pl.g is None else pl.g.tolist(), "e": None if pl.e is None else pl.e.tolist(),
         "v_annulus": None if pl.v_annulus is None else list(pl.v_annulus), "low_margin": pl.low_margin}
    if pl.method == "analytic":
        d.update({"b4": pl.b4, "shape": pl.shape.tolist(), "h_in": pl.h_in, "h_fin": pl.h_fin, "h_min": pl.h_min,
                  "h_max": pl.h_max, "v_min": pl.v_min, "v_max": pl.v_max, "w_in_deg": float(deg(pl.w_in)),
                  "w_fin_deg": float(deg(pl.w_fin)), "margin": pl.margin, "sheet": pl.sheet,
                  "min_fold_distance": pl.min_fold_distance, "end_mismatch_rad": pl.end_mismatch})
    else:
        d.update({"coefficients_rad": pl.coefficients.tolist(), "residual_rad": pl.residual,
                  "iterations": pl.iterations})
    return d


def summary_doc(m: Maneuver, pl, pk, chk, rtol, atol, reach: dict | None) -> dict:
    return {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "input": {
            "params": {k: getattr(m.params, k).tolist() for k in ("m", "I", "l", "r")},
            "theta_in_deg": deg(m.theta_in).tolist(),
            "theta_fin_deg": deg(m.theta_fin).tolist(),
            "T_s": m.T,
            "b4": m.b4,
            "method": m.method,
            "min_margin": m.min_margin,
            "law": m.law,
        },
        "plan": plan_doc(pl),
        "peaks": {
            "tau_Nm": pk.tau.tolist(),
            "q_dot_deg_s": deg(pk.q_dot).tolist(),
            "theta0_dot_deg_s": float(deg(pk.theta0_dot)),
        },
        "verify": {
            "method": "SUNDIALS CVODE on Eq. 3 (zero momentum, relative coordinates)",
            "rtol": rtol,
            "atol": atol,
            "max_error_rad": chk.max_error,
            "final_error_rad": chk.final_error,
            "theta0_final_deg": float(deg(chk.theta0_final)),
            "steps": chk.steps,
            "rhs_evals": chk.rhs_evals,
        },
        "reach": reach,
    }


def print_general_plan(i: dict, p: dict) -> None:
    r0 = i["params"]["r"][0]
    if r0 > 0:
        print(f"  mount point r0 = {r0:g} m: general transform u = sum e_k theta_k, v = |Z|^2, w = arg Z "
              "(corrected Eq. 19, docs/general_mount.md)")
    else:
        print("  mount point r0 = 0 (arm on the spacecraft CM)")
    if p["method"] == "analytic":
        print(f"  planner: analytic (Eqs. 17, 28-30 with the general transform; [planner] method = {i['method']})")
        lo, hi = p["v_annulus"]
        print(f"  v on the path in [{p['v_min']:.6f}, {p['v_max']:.6f}] kg m^2, annulus ({lo:.6f}, {hi:.6f}), "
              f"margin 1 - max|h| = {p['margin']:.6f}")
        print(f"  w = arg Z: {p['w_in_deg']:.3f} -> {p['w_fin_deg']:.3f} deg; smallest fold distance on the path "
              f"{p['min_fold_distance']:.4f}; b4 = {p['b4']:g}")
    else:
        why = f"fallback: the analytic planner refused ({p['fallback']})" if p["fallback"] else \
            f"[planner] method = {i['method']}"
        print(wrap(f"  planner: numeric ({why})").replace("\n", "\n    "))
        c = np.asarray(p["coefficients_rad"])
        print(f"  joint path q = quintic + Legendre shape terms, |c| = {np.linalg.norm(c):.4f} rad, theta0(T) "
              f"residual {p['residual_rad']:.2e} rad ({p['iterations']} Gauss-Newton iterations)")


def print_general_reach(r: dict, g0: float, b4: float, method: str) -> None:
    bl, bh = r["b4_bounds"]
    R = r["reachable"]
    sets = lambda xs: ", ".join(f"({x['lo_deg']:.3f}, {x['hi_deg']:.3f})" for x in xs) or "none"  # noqa: E731
    print(f"  analytic reachable theta0_fin (b4 in ({bl:g}, {bh:g})): fold / sheet-checked {sets(R['checked'])} deg; "
          f"v-domain only {sets(R['v_domain'])} deg")
    iv = r["b4_interval"]
    if iv is None:
        print(f"  analytic feasible b4 for theta0_fin = {g0:g} deg: none")
    else:
        inside = "inside" if iv["lo"] < b4 < iv["hi"] else "outside"
        print(f"  analytic feasible b4 for theta0_fin = {g0:g} deg: ({iv['lo']:.3f}, {iv['hi']:.3f}) fold-checked, "
              f"({iv['v_lo']:.3f}, {iv['v_hi']:.3f}) v-domain (b4 = {b4:g} is {inside})")


_BOUND_NAME = {"torque": ("|tau_{j}|", "N m", 1.0), "rate": ("|q{j}_dot|", "deg/s", 180 / math.pi),
               "acceleration": ("|q{j}_ddot|", "deg/s^2", 180 / math.pi)}


def bound_text(kind: str, joint: int, bound: float) -> str:
    """ "|tau_1| <= 1 N m" of a bound (joint 1 or 2; bound in SI units, printed in the file's units)."""
    name, unit, f = _BOUND_NAME[kind]
    return f"{name.format(j=joint)} <= {f * bound:.4g} {unit}"


def print_limits(lim: dict) -> None:
    """The [limits] part of ffplan plan's summary: duration, the bound(s) that set it, peak usage of each bound."""
    law = {"quintic": "quintic (Eq. 17a)", "time_optimal": "time-optimal (TOPP-RA re-timing of the path)",
           "smooth": "smoothed time-optimal"}[lim["law"]]
    how = "the shortest within [limits]" if lim["duration"] == "minimum" else "given, checked against [limits]"
    print(f"  limits: law {law}, T = {lim['T_s']:.6g} s ({how})")
    if lim["law"] != "quintic" or lim["duration"] != "minimum":
        print(f"    shortest quintic within the limits: T = {lim['shortest_quintic_T_s']:.6g} s")
    if not lim["active"]:
        print("    active bounds: none (T is longer than the shortest)")
    for a in lim["active"]:
        when = f"t = {a['t_start_s']:.3f} s" if a["t_start_s"] == a["t_end_s"] else \
            f"t in [{a['t_start_s']:.3f}, {a['t_end_s']:.3f}] s"
        note = " (largest sampled usage)" if a["source"] == "sampled" else ""
        print(f"    active: {a['kind']} bound of joint {a['joint']}, {bound_text(a['kind'], a['joint'], a['bound'])}, "
              f"{when}, usage {a['usage']:.4f}{note}")
    b, u = lim["bounds"], lim["usage"]
    rows = [("torque", b["tau_max_Nm"], u["tau"], 1.0), ("rate", b["q_dot_max_deg_s"], u["q_dot"], math.pi / 180),
            ("acceleration", b["q_ddot_max_deg_s2"], u["q_ddot"], math.pi / 180)]
    parts = [f"{bound_text(kind, j + 1, bb[j] * f)}: {uu[j]:.4f}" for kind, bb, uu, f in rows if bb is not None
             for j in range(2)]
    src = "minimum_duration" if lim["usage_source"] == "minimum_duration" else \
        f"{lim['usage_sampling_hz']:g} Hz samples"
    print(f"    peak usage (peak / bound, {src}): " + ", ".join(parts[:2]))
    for k in range(2, len(parts), 2):
        print("      " + ", ".join(parts[k:k + 2]))
    print_joint_extremes(lim["q_extremes_deg"], b["q_range_deg"], "    ")


def print_joint_extremes(ext, rng, indent: str = "  ") -> None:
    """Prints the line "joint angles: q1 in [lo, hi] deg (range [a, b]), q2 ...".

    Parameters
    ----------
    ext : sequence of 2 pairs
        The extremes of q1 and q2 reached, deg.
    rng : sequence of 2 pairs or None
        The ranges, deg (None, or None for a joint without one).
    indent : str
        The line's indent.
    """
    print(f"{indent}joint angles: " + ", ".join(
        f"q{j + 1} in [{ext[j][0]:.2f}, {ext[j][1]:.2f}] deg" +
        ("" if rng is None or rng[j] is None else f" (range [{rng[j][0]:g}, {rng[j][1]:g}])") for j in range(2)))


def print_summary(s: dict, title: str, files: list[Path], out: Path) -> None:
    i, p, k, v = s["input"], s["plan"], s["peaks"], s["verify"]
    general = "b" not in p
    print(f"ffplan {s['ffplan_version']} - {title}")
    print(f"  start theta = {f3(i['theta_in_deg'])} deg, goal theta = {f3(i['theta_fin_deg'])} deg, "
          f"T = {i['T_s']:g} s, b4 = {b4_text(i['b4'])}")
    if general:
        print_general_plan(i, p)
    else:
        print("  planner: analytic (CM mount r0 = 0, Eqs. 25-31)")
        print(f"  h_in  = {p['h_in']:.6f}   (cos(theta1 - theta2) at the start, Eq. 31)")
        print(f"  h_fin = {p['h_fin']:.6f}   (at the goal)")
        print(f"  h on the path in [{p['h_min']:.6f}, {p['h_max']:.6f}] (Eqs. 31-33), margin 1 - max|h| = "
              f"{p['margin']:.6f}")
        print("  u(w) = sum b_i w^i (Eq. 28):  " + "  ".join(f"b{j} = {b:.6g}" for j, b in enumerate(p["b"])))
    print(f"  peak |tau_1| (upper arm) = {k['tau_Nm'][0]:.4f} N m,  peak |tau_2| (forearm) = {k['tau_Nm'][1]:.4f} N m")
    print(f"  peak |q1_dot| = {k['q_dot_deg_s'][0]:.3f} deg/s,  |q2_dot| = {k['q_dot_deg_s'][1]:.3f} deg/s,  "
          f"|theta0_dot| = {k['theta0_dot_deg_s']:.3f} deg/s")
    if s.get("limits") is not None:
        print_limits(s["limits"])
    print(f"  CVODE attitude check (Eq. 3, rtol {v['rtol']:.0e}, atol {v['atol']:.0e}): max |error| = "
          f"{v['max_error_rad']:.3e} rad, final = {v['final_error_rad']:.3e} rad ({v['steps']} steps)")
    r = s.get("reach")
    if r is not None and r.get("general"):
        print_general_reach(r, i["theta_fin_deg"][0], i["b4"], i["method"])
    elif r is not None:
        R = r["reachable"]
        bl, bh = r["b4_bounds"]
        if R["empty"]:
            print(f"  exact reachable theta0_fin (b4 in ({bl:g}, {bh:g}), Eqs. 27, 31): none")
        else:
            pb = r["physical_bound_deg"]
            print(f"  exact reachable theta0_fin (b4 in ({bl:g}, {bh:g}), Eqs. 27, 31): ({R['lo_deg']:.3f}, "
                  f"{R['hi_deg']:.3f}) deg; one-segment physical bound ({pb[0]:.3f}, {pb[1]:.3f}) deg")
        iv = r["b4_interval"]
        g0 = i["theta_fin_deg"][0]
        if iv is None:
            print(f"  exact feasible b4 for theta0_fin = {g0:g} deg: none")
        else:
            inside = "inside" if iv["lo"] < i["b4"] < iv["hi"] else "outside"
            print(f"  exact feasible b4 for theta0_fin = {g0:g} deg: ({iv['lo']:.3f}, {iv['hi']:.3f}) "
                  f"(unbounded; b4 = {i['b4']:g} is {inside})")
    print_files(files, out)


def report(doc: dict, files: list[Path], as_json: bool, print_text) -> None:
    """The command's result on stdout: the JSON document with its files, or print_text()."""
    if as_json:
        doc["files"] = [str(f) for f in files]
        print(json.dumps(doc, indent=1))
    else:
        print_text()


def print_reach_general(doc: dict, R, bounds, title: str) -> None:
    """The text of ``ffplan reach`` for r0 > 0 (R: the general reachability, or None)."""
    i = doc["input"]
    btxt = bounds_text(i["b4_bounds"])
    print(f"ffplan {doc['ffplan_version']} - reachable attitudes of the general-mount planner, {title}")
    print(f"  mount point r0 = {i['r0_m']:g} m: transform u = sum e_k theta_k, v = |Z|^2, w = arg Z (corrected Eq. 19)")
    print(f"  start theta = {f3(i['theta_in_deg'])} deg; goal theta1 = {i['theta1_fin_deg']:g} deg, "
          f"theta2 = {i['theta2_fin_deg']:g} deg; b4 {btxt}")
    if R is None:
        print("  no theta0_fin passes the fold / sheet checks (analytic planner); plan uses the numeric planner")
    else:
        print(f"  scanned theta0_fin in ({deg(R.scan_lo):.2f}, {deg(R.scan_hi):.2f}) deg on {R.n_grid} points "
              "(every |w_fin - w_in| <= pi)")
        for label, ivs, note in (("fold / sheet-checked", R.intervals, "(inner approximation: b4 sampled)"),
                                 ("v-domain only", R.v_intervals, "(necessary condition, exact per point)")):
            print(f"  {label} {note}:")
            for x in ivs:
                print(f"    theta0_fin in ({deg(x.lo):.3f}, {deg(x.hi):.3f}) deg   [low end: {limit_text(x.at_lo)}; "
                      f"high end: {limit_text(x.at_hi)}]")
        if R.truncated:
            print("    (more components exist than are reported)")
    g0 = i["goal_theta0_fin_deg"]
    for label, x in (("", doc["goal_b4_interval"]), (" without the b4 bounds", doc["goal_b4_interval_unbounded"])):
        if label and bounds is None:
            break
        if x is None:
            print(f"  goal theta0_fin = {g0:g} deg{label}: no b4 passes the fold / sheet checks")
        else:
            print(f"  goal theta0_fin = {g0:g} deg{label}: b4 in ({x['lo']:.3f}, {x['hi']:.3f}) fold-checked "
                  f"[{at_text(x['at_lo'])} / {at_text(x['at_hi'])}], ({x['v_lo']:.3f}, {x['v_hi']:.3f}) v-domain; "
                  f"{x['samples_ok']} of {x['samples']} samples passed")
    print("  map: not drawn for r0 > 0 (the fold and sheet checks need a plan per point)")


def print_reach(doc, reach, title, files, out) -> None:
    i = doc["input"]
    btxt = bounds_text(i["b4_bounds"])
    print(f"ffplan {doc['ffplan_version']} - exact reachable attitudes (Eqs. 27, 31), {title}")
    print(f"  start theta = {f3(i['theta_in_deg'])} deg; goal theta1 = {i['theta1_fin_deg']:g} deg, "
          f"theta2 = {i['theta2_fin_deg']:g} deg; b4 {btxt}")
    pb = doc["physical_bound_deg"]
    print(f"  physical bound of one segment (any degree of u(w)): theta0_fin in ({pb[0]:.3f}, {pb[1]:.3f}) deg")
    for d, r in reach.items():
        if isinstance(r, Exception):
            print(f"  degree {d:2d}: not computed ({r.code}: {r})")
        elif r is None:
            print(f"  degree {d:2d}: no reachable theta0_fin")
        else:
            print(f"  degree {d:2d}: theta0_fin in ({deg(r.lo):.3f}, {deg(r.hi):.3f}) deg, width "
                  f"{deg(r.hi - r.lo):.3f} deg ({100 * (r.hi - r.lo) / (r.bound_hi - r.bound_lo):.1f} % of the bound)")
            print(f"             low end:  {pair_text(r.at_lo.lower, r.at_lo.upper)} (b4 = {r.at_lo.b4:.4g})")
            print(f"             high end: {pair_text(r.at_hi.lower, r.at_hi.upper)} (b4 = {r.at_hi.b4:.4g})")
    g0 = i["goal_theta0_fin_deg"]
    iv, ivf = doc["goal_b4_interval"], doc["goal_b4_interval_unbounded"]
    if iv is None:
        print(f"  goal theta0_fin = {g0:g} deg (degree 4): no feasible b4 (b4 {btxt})")
    else:
        print(f"  goal theta0_fin = {g0:g} deg (degree 4): b4 in ({iv['lo']:.3f}, {iv['hi']:.3f}) "
              f"[{at_text(iv['at_lo'])} / {at_text(iv['at_hi'])}]")
        if ivf is not None and (ivf["lo"] != iv["lo"] or ivf["hi"] != iv["hi"]):
            print(f"      without the b4 bounds: ({ivf['lo']:.3f}, {ivf['hi']:.3f}) "
                  f"[{at_text(ivf['at_lo'])} / {at_text(ivf['at_hi'])}]")
    mp = doc["map"]
    print(f"  map: {mp['theta0_deg'][2]} x {mp['b4'][2]} grid, {100 * mp['feasible_fraction']:.1f} % feasible")
    print_files(files, out)



def print_sensitivity(doc: dict, title: str, files: list[Path], out: Path) -> None:
    i = doc["input"]
    print(f"ffplan {doc['ffplan_version']} - sensitivity of the feed-forward torques, {title}")
    print(f"  plan: theta {f3(i['theta_in_deg'])} -> {f3(i['theta_fin_deg'])} deg, T = {i['T_s']:g} s, "
          f"b4 = {b4_text(i['b4'])}")
    print("  true parameter = planning value x (1 + error); CVODE forward simulation (Eq. 1 + Eq. 3)")
    recs = doc["records"]
    names = list(dict.fromkeys(r["name"] for r in recs))
    fracs = list(dict.fromkeys(r["fraction"] for r in recs))
    table = {(r["name"], r["fraction"]): r for r in recs}
    head = "  param  " + "".join(f"{100 * f:>+10.0f}%" for f in fracs)
    for label, key in (("final attitude error |theta0(T) - theta0_fin|, deg", "final_attitude_error_deg"),
                       ("final joint error max_j |q_j(T) - q_j_fin|, deg", "final_joint_error_deg")):
        print(f"  {label}:")
        print(head)
        for n in names:
            print(f"  {n:<7}" + "".join(f"{table[(n, f)][key]:>11.4g}" for f in fracs))
    print_files(files, out)
