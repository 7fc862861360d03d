"""The ``ffplan`` command line (also ``python -m ffplan``).

Subcommands:
  example         the paper's Section IV example: summary, Figs. 2-6, GIF, CSV, JSON
  plan            the same for a maneuver file (TOML; see ``ffplan config-example``); any mount point r0
  reach           exact reachable final attitudes and b4 ranges (Eqs. 27, 31), map of (theta0_fin, b4);
                  for r0 > 0 the general-mount sets (v-domain exact, fold / sheet checks sampled)
  sensitivity     final errors of the feed-forward torques when the real parameters differ (CVODE)
  config-example  print a shipped example maneuver file (paper_example, offset_mount)

Exit codes: 0 success; 1 output could not be written or the check failed to run; 2 bad usage or
bad maneuver file; 3 the goal cannot be planned (e.g. |h| reaches 1 on the path, Eq. 27).
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

from . import _core
from .analysis import sensitivity
from .config import EXAMPLES, ConfigError, Maneuver, example_config_text, load_config, paper_example

EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, EXIT_UNPLANNABLE = 0, 1, 2, 3

_EPILOG = """\
units: degrees in maneuver files and printed summaries (keys say _deg), seconds, SI;
       the CSV and JSON outputs use radians and seconds.
outputs (in --out, default ./ffplan-out/):
  fig2_motion.png .. fig6_tau1_upper_arm.png   figures after the paper's Figs. 2-6
  motion.gif                                   animation of the maneuver
  trajectory.csv, trajectory.json              the sampled trajectory
  reach_map.png, reach_map.csv                 (reach) feasible (theta0_fin, b4) of the quartic u(w)
  sensitivity.png                              (sensitivity) final errors vs parameter error
shipped maneuver files (ffplan config-example NAME > NAME.toml):
  paper_example.toml   the paper's Section IV example (Table 1, arm on the spacecraft CM, r0 = 0)
  offset_mount.toml    the same maneuver with the arm mounted r0 = 0.5 m from the spacecraft CM: the
                       general transform (w = arg Z); the analytic planner refuses this goal and the
                       numeric planner makes the plan ([planner] method = "auto")
exit codes: 0 ok, 1 output/verification failure, 2 bad usage or maneuver file, 3 goal cannot be planned
"""


def _wrap(text: str) -> str:
    return textwrap.fill(text, width=88)


class _Fail(Exception):
    def __init__(self, msg: str, code: int):
        super().__init__(msg)
        self.code = code


def _deg(x):
    return np.rad2deg(x)


def _is_general(pl) -> bool:
    return isinstance(pl, _core.GeneralPlan)


def _plan(m: Maneuver):
    try:
        if m.method == "numeric":
            return _core.plan(m.params, m.theta_in, m.theta_fin, m.T, method="numeric")
        return _core.plan(m.params, m.theta_in, m.theta_fin, m.T, m.b4, method=m.method)
    except _core.PlanningError as e:
        code = str(e.code)
        if code == "DurationInvalid":
            raise _Fail(f"{m.source}: [timing] T_s: {e}", EXIT_USAGE) from None
        raise _Fail(f"{m.source}: cannot plan this goal ({code}): {e}", EXIT_UNPLANNABLE) from None


_PAPER_B4_BOUNDS = (-100.0, 100.0)  # Section IV's scan range of b4


# Limits located on the path, and what w is there: CM mount |h| = 1 at w = theta1; any mount v at an
# annulus edge at w = arg Z. Other limits (b4 bounds, folds, other sheet) have no w.
_W_NAME = {"h=+1": "theta1", "h=-1": "theta1", "v=rho_max^2": "arg Z", "v=rho_min^2": "arg Z"}


def _limit_doc(a) -> dict:
    d = {"kind": a.kind}
    if a.kind in _W_NAME:
        d["w_deg"] = float(_deg(a.w))
    return d


def _limit_text(a) -> str:
    if a.kind in _W_NAME:
        return f"{a.kind} at w = {_W_NAME[a.kind]} = {_deg(a.w):.2f} deg"
    return a.kind


def _pair_text(lower, upper) -> str:
    a, b = _limit_text(lower), _limit_text(upper)
    return a if a == b else f"{a} and {b}"


def _interval_doc(iv) -> dict | None:
    if iv is None:
        return None
    return {"lo": iv.lo, "hi": iv.hi, "at_lo": _limit_doc(iv.at_lo), "at_hi": _limit_doc(iv.at_hi)}


def _bounds_doc(bounds):
    return None if bounds is None else [None if math.isinf(x) else x for x in bounds]


def _reach_doc(R, degree: int) -> dict:
    d = {"degree": degree, "empty": R is None}
    if R is not None:
        d["lo_deg"] = float(_deg(R.lo))
        d["hi_deg"] = float(_deg(R.hi))
        d["width_deg"] = float(_deg(R.hi - R.lo))
        for key, end in (("at_lo", R.at_lo), ("at_hi", R.at_hi)):
            d[key] = {"theta0_deg": float(_deg(end.theta0)), "b4": end.b4, "lower": _limit_doc(end.lower),
                      "upper": _limit_doc(end.upper)}
    return d


def _greach_interval_doc(iv) -> dict:
    return {"lo_deg": float(_deg(iv.lo)), "hi_deg": float(_deg(iv.hi)), "at_lo": _limit_doc(iv.at_lo),
            "at_hi": _limit_doc(iv.at_hi), "b4_mid": iv.b4_mid}


def _greach_doc(R) -> dict:
    if R is None:
        return {"empty": True, "checked": [], "v_domain": []}
    return {"empty": False, "checked": [_greach_interval_doc(i) for i in R.intervals],
            "v_domain": [_greach_interval_doc(i) for i in R.v_intervals], "truncated": R.truncated,
            "scan_deg": [float(_deg(R.scan_lo)), float(_deg(R.scan_hi))], "n_grid": R.n_grid}


def _gb4_doc(iv) -> dict | None:
    if iv is None:
        return None
    return {"lo": iv.lo, "hi": iv.hi, "at_lo": _limit_doc(iv.at_lo), "at_hi": _limit_doc(iv.at_hi),
            "v_lo": iv.v_lo, "v_hi": iv.v_hi, "v_at_lo": _limit_doc(iv.v_at_lo), "v_at_hi": _limit_doc(iv.v_at_hi),
            "samples_ok": iv.samples_ok, "samples": iv.samples}


def _general_reach(m: Maneuver, bounds) -> tuple:
    """reachable_attitudes and b4_interval for r0 > 0 (general planner); FfplanError propagates."""
    R = _core.reachable_attitudes(m.params, m.theta_in, m.theta_fin[1], m.theta_fin[2], bounds)
    try:
        iv = _core.b4_interval(m.params, m.theta_in, m.theta_fin, None)
    except _core.FfplanError as e:  # e.g. BoundsInvalid: the v-domain interval is unbounded
        if str(e.code) != "BoundsInvalid":
            raise
        iv = _core.b4_interval(m.params, m.theta_in, m.theta_fin, bounds)
    return R, iv


def _example_reach(m: Maneuver) -> dict | None:
    """The exact reachable interval (b4 in the paper's range) and the goal's b4 interval (unbounded)."""
    if m.params.r[0] > 0:
        try:
            R, iv = _general_reach(m, _PAPER_B4_BOUNDS)
        except _core.FfplanError:
            return None
        return {"b4_bounds": list(_PAPER_B4_BOUNDS), "general": True, "reachable": _greach_doc(R),
                "b4_interval": _gb4_doc(iv)}
    try:
        R = _core.reachable_attitudes(m.params, m.theta_in, m.theta_fin[1], m.theta_fin[2], _PAPER_B4_BOUNDS)
        iv = _core.b4_interval(m.params, m.theta_in, m.theta_fin, None)
    except _core.FfplanError:
        return None
    doc = {"b4_bounds": list(_PAPER_B4_BOUNDS), "reachable": _reach_doc(R, 4), "b4_interval": _interval_doc(iv)}
    if R is not None:
        doc["physical_bound_deg"] = [float(_deg(R.bound_lo)), float(_deg(R.bound_hi))]
    return doc


def _plan_doc(pl) -> dict:
    if not _is_general(pl):
        return {
            "method": "analytic",
            "transform": "CM mount (r0 = 0), Eq. 25",
            "b": pl.b.tolist(),
            "alpha": pl.alpha.tolist(),
            "h_in": pl.h_in,
            "h_fin": pl.h_fin,
            "h_min": pl.h_min,
            "h_max": pl.h_max,
            "w_at_h_min_deg": float(_deg(pl.w_at_h_min)),
            "w_at_h_max_deg": float(_deg(pl.w_at_h_max)),
            "margin": pl.margin,
            "branch": pl.branch,
            "turns": pl.turns,
        }
    d = {"method": pl.method, "fallback": pl.fallback,
         "transform": "general mount (r0 > 0): u = sum e_k theta_k, v = |Z|^2, w = arg Z (corrected Eq. 19)",
         "g": None if pl.g is None else pl.g.tolist(), "e": None if pl.e is None else pl.e.tolist(),
         "v_annulus": None if pl.v_annulus is None else list(pl.v_annulus)}
    if pl.method == "analytic":
        d.update({"b4": pl.b4, "shape": pl.shape.tolist(), "h_in": pl.h_in, "h_fin": pl.h_fin, "h_min": pl.h_min,
                  "h_max": pl.h_max, "v_min": pl.v_min, "v_max": pl.v_max, "w_in_deg": float(_deg(pl.w_in)),
                  "w_fin_deg": float(_deg(pl.w_fin)), "margin": pl.margin, "sheet": pl.sheet,
                  "min_fold_distance": pl.min_fold_distance, "end_mismatch_rad": pl.end_mismatch})
    else:
        d.update({"coefficients_rad": pl.coefficients.tolist(), "residual_rad": pl.residual,
                  "iterations": pl.iterations})
    return d


def _summary(m: Maneuver, pl, pk, chk, rtol, atol) -> dict:
    return {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "input": {
            "params": {k: getattr(m.params, k).tolist() for k in ("m", "I", "l", "r")},
            "theta_in_deg": _deg(m.theta_in).tolist(),
            "theta_fin_deg": _deg(m.theta_fin).tolist(),
            "T_s": m.T,
            "b4": m.b4,
            "method": m.method,
        },
        "plan": _plan_doc(pl),
        "peaks": {
            "tau_Nm": pk.tau.tolist(),
            "q_dot_deg_s": _deg(pk.q_dot).tolist(),
            "theta0_dot_deg_s": float(_deg(pk.theta0_dot)),
        },
        "verify": {
            "method": "SUNDIALS CVODE on Eq. 4",
            "rtol": rtol,
            "atol": atol,
            "max_error_rad": chk.max_error,
            "final_error_rad": chk.final_error,
            "theta0_final_deg": float(_deg(chk.theta0_final)),
            "steps": chk.steps,
            "rhs_evals": chk.rhs_evals,
        },
        "reach": _example_reach(m),
    }


def _print_general_plan(i: dict, p: dict) -> None:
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
        print(_wrap(f"  planner: numeric ({why})").replace("\n", "\n    "))
        c = np.asarray(p["coefficients_rad"])
        print(f"  joint path q = quintic + Legendre shape terms, |c| = {np.linalg.norm(c):.4f} rad, theta0(T) "
              f"residual {p['residual_rad']:.2e} rad ({p['iterations']} Gauss-Newton iterations)")


def _print_general_reach(r: dict, g0: float, b4: float, method: str) -> None:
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


def _print_summary(s: dict, title: str, files: list[Path], out: Path) -> None:
    i, p, k, v = s["input"], s["plan"], s["peaks"], s["verify"]
    general = "b" not in p
    f3 = lambda a: "(" + ", ".join(f"{x:g}" for x in a) + ")"  # noqa: E731
    print(f"ffplan {s['ffplan_version']} - {title}")
    print(f"  start theta = {f3(i['theta_in_deg'])} deg, goal theta = {f3(i['theta_fin_deg'])} deg, "
          f"T = {i['T_s']:g} s, b4 = {i['b4']:g}")
    if general:
        _print_general_plan(i, p)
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
    print(f"  CVODE attitude check (Eq. 4, rtol {v['rtol']:.0e}, atol {v['atol']:.0e}): max |error| = "
          f"{v['max_error_rad']:.3e} rad, final = {v['final_error_rad']:.3e} rad ({v['steps']} steps)")
    r = s.get("reach")
    if r is not None and r.get("general"):
        _print_general_reach(r, i["theta_fin_deg"][0], i["b4"], i["method"])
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
    print(f"  wrote {len(files)} files to {out}/:")
    for f in files:
        print(f"    {f.name}")


def _write_trajectory(traj, out: Path, summary: dict) -> list[Path]:
    cols = [("t", traj.t)]
    for j in range(3):
        cols += [(f"theta{j}", traj.theta[:, j])]
    for j in range(3):
        cols += [(f"theta{j}_dot", traj.theta_dot[:, j])]
    for j in range(3):
        cols += [(f"theta{j}_ddot", traj.theta_ddot[:, j])]
    for name in ("q", "q_dot", "q_ddot", "tau"):
        arr = getattr(traj, name)
        for j in range(2):
            base = name.replace("q", f"q{j + 1}", 1) if name != "tau" else f"tau{j + 1}"
            cols += [(base, arr[:, j])]
    cols += [("u", traj.u), ("v", traj.v), ("w", traj.w), ("h", traj.h)]
    csv_path = out / "trajectory.csv"
    with open(csv_path, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow([c for c, _ in cols])
        data = np.column_stack([c for _, c in cols])
        for row in data:
            wr.writerow([f"{x:.12g}" for x in row])
    json_path = out / "trajectory.json"
    doc = dict(summary)
    doc["units"] = {"t": "s", "theta": "rad", "theta_dot": "rad/s", "theta_ddot": "rad/s^2", "q": "rad",
                    "q_dot": "rad/s", "q_ddot": "rad/s^2", "tau": "N m"}
    doc["trajectory"] = {k: np.asarray(v).tolist() for k, v in traj.as_dict().items()}
    json_path.write_text(json.dumps(doc, indent=1) + "\n")
    return [csv_path, json_path]


def run(m: Maneuver, out: Path, *, as_json: bool, samples: int, gif: bool, title: str, rtol: float = 1e-10,
        atol: float = 1e-12) -> int:
    pl = _plan(m)
    traj = pl.sample(np.linspace(0.0, pl.T, samples))
    pk = pl.peaks(4001)
    try:
        chk = _core.verify_attitude(m.params, pl, rtol=rtol, atol=atol)
    except _core.FfplanError as e:
        raise _Fail(f"CVODE check failed ({e.code}): {e}", EXIT_RUNTIME) from None
    summary = _summary(m, pl, pk, chk, rtol, atol)
    try:
        out.mkdir(parents=True, exist_ok=True)
        files = _write_trajectory(traj, out, summary)
        from .figures import plot_all  # matplotlib only when drawing

        files = plot_all(m.params, pl, traj, out, gif=gif) + files
    except OSError as e:
        raise _Fail(f"cannot write to {out}: {e.strerror or e}", EXIT_RUNTIME) from None
    if as_json:
        summary["files"] = [str(f) for f in files]
        print(json.dumps(summary, indent=1))
    else:
        _print_summary(summary, title, files, out)
    return EXIT_OK


class Progress:
    """A plain progress bar on stderr, shown only once the work has taken longer than `delay` seconds."""

    def __init__(self, total: int, label: str, *, delay: float = 1.0, stream=None, width: int = 30):
        self.total, self.label, self.delay, self.width = max(1, int(total)), label, delay, width
        self.stream = sys.stderr if stream is None else stream
        self.t0 = time.monotonic()
        self.shown = False
        self._last = -1.0
        self._done = -1

    def update(self, done: int) -> None:
        now = time.monotonic()
        if self.shown and done == self._done:
            return
        if now - self.t0 < self.delay or (self.shown and now - self._last < 0.1 and done < self.total):
            return
        self.shown, self._last, self._done = True, now, done
        frac = min(1.0, done / self.total)
        n = int(round(frac * self.width))
        self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (self.width - n)}] {100 * frac:3.0f}% "
                          f"({done}/{self.total}, {now - self.t0:.1f} s)")
        self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()


def _maneuver(args) -> tuple[Maneuver, str]:
    if getattr(args, "config", None) is None:
        return paper_example(), "paper example (Section IV, Table 1)"
    return load_config(args.config), f"maneuver {args.config}"


def _unplannable(m: Maneuver, e: _core.FfplanError) -> _Fail:
    return _Fail(f"{m.source}: cannot plan this goal ({e.code}): {e}", EXIT_UNPLANNABLE)


def _b4_grid(bounds, curves_lo, curves_hi, step):
    """The b4 axis of the map: the bounds (if any) and the exact boundary curves, padded by 5 %."""
    vals = [x for x in (curves_lo + curves_hi) if math.isfinite(x)]
    if bounds is not None:
        vals += [x for x in bounds if math.isfinite(x)]
    if not vals:
        vals = [-1.0, 1.0]
    lo, hi = min(vals), max(vals)
    if bounds is not None and all(math.isfinite(x) for x in bounds):  # the bounded box, and a little beyond
        lo, hi = min(lo, bounds[0]), max(hi, bounds[1])
    pad = 0.05 * (hi - lo) if hi > lo else 1.0
    lo, hi = lo - pad, hi + pad
    if step is None:
        step = (hi - lo) / 400.0
    n = int(math.floor((hi - lo) / step)) + 1
    if n > 20001:
        raise _Fail(f"--b4-step {step:g} gives {n} rows over [{lo:.4g}, {hi:.4g}]: at most 20001", EXIT_USAGE)
    return lo + step * np.arange(n)


def run_reach_general(m: Maneuver, *, degrees: list[int], bounds, as_json: bool, title: str) -> int:
    """ffplan reach for r0 > 0: the general planner's reachable sets and the goal's b4 interval (no map: the fold and
    sheet checks need a plan per point)."""
    if degrees != [4]:
        raise _Fail("--degree other than 4 is only available for the CM mount (r0 = 0); this maneuver has r0 = "
                    f"{m.params.r[0]:g} m", EXIT_USAGE)
    try:
        R, iv = _general_reach(m, bounds)
        iv_b = _core.b4_interval(m.params, m.theta_in, m.theta_fin, bounds) if bounds is not None else iv
    except _core.FfplanError as e:
        raise _unplannable(m, e) from None
    th_in, th_fin = m.theta_in, m.theta_fin
    doc = {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "general": True,
        "input": {"theta_in_deg": _deg(th_in).tolist(), "theta1_fin_deg": float(_deg(th_fin[1])),
                  "theta2_fin_deg": float(_deg(th_fin[2])), "goal_theta0_fin_deg": float(_deg(th_fin[0])),
                  "r0_m": float(m.params.r[0]), "b4": m.b4, "b4_bounds": _bounds_doc(bounds), "degrees": [4]},
        "reachable": _greach_doc(R),
        "goal_b4_interval": _gb4_doc(iv_b),
        "goal_b4_interval_unbounded": _gb4_doc(iv),
    }
    if as_json:
        doc["files"] = []
        print(json.dumps(doc, indent=1))
        return EXIT_OK
    i = doc["input"]
    f3 = lambda a: "(" + ", ".join(f"{x:g}" for x in a) + ")"  # noqa: E731
    b = i["b4_bounds"]
    btxt = "unbounded" if b is None else "in (" + ", ".join("-inf" if x is None and k == 0 else "inf" if x is None
                                                            else f"{x:g}" for k, x in enumerate(b)) + ")"
    print(f"ffplan {doc['ffplan_version']} - reachable attitudes of the general-mount planner, {title}")
    print(f"  mount point r0 = {i['r0_m']:g} m: transform u = sum e_k theta_k, v = |Z|^2, w = arg Z (corrected Eq. 19)")
    print(f"  start theta = {f3(i['theta_in_deg'])} deg; goal theta1 = {i['theta1_fin_deg']:g} deg, "
          f"theta2 = {i['theta2_fin_deg']:g} deg; b4 {btxt}")
    if R is None:
        print("  no theta0_fin passes the fold / sheet checks (analytic planner); plan uses the numeric planner")
    else:
        print(f"  scanned theta0_fin in ({_deg(R.scan_lo):.2f}, {_deg(R.scan_hi):.2f}) deg on {R.n_grid} points "
              "(every |w_fin - w_in| <= pi)")
        for label, ivs, note in (("fold / sheet-checked", R.intervals, "(inner approximation: b4 sampled)"),
                                 ("v-domain only", R.v_intervals, "(necessary condition, exact per point)")):
            print(f"  {label} {note}:")
            for x in ivs:
                print(f"    theta0_fin in ({_deg(x.lo):.3f}, {_deg(x.hi):.3f}) deg   [low end: {_limit_text(x.at_lo)}; "
                      f"high end: {_limit_text(x.at_hi)}]")
        if R.truncated:
            print("    (more components exist than are reported)")
    g0 = i["goal_theta0_fin_deg"]
    for label, x in (("", doc["goal_b4_interval"]), (" without the b4 bounds", doc["goal_b4_interval_unbounded"])):
        if label and bounds is None:
            break
        if x is None:
            print(f"  goal theta0_fin = {g0:g} deg{label}: no b4 passes the fold / sheet checks")
        else:
            at = lambda a: a["kind"] + (f" at w = {a['w_deg']:.2f} deg" if "w_deg" in a else "")  # noqa: E731
            print(f"  goal theta0_fin = {g0:g} deg{label}: b4 in ({x['lo']:.3f}, {x['hi']:.3f}) fold-checked "
                  f"[{at(x['at_lo'])} / {at(x['at_hi'])}], ({x['v_lo']:.3f}, {x['v_hi']:.3f}) v-domain; "
                  f"{x['samples_ok']} of {x['samples']} samples passed")
    print("  map: not drawn for r0 > 0 (the fold and sheet checks need a plan per point)")
    return EXIT_OK


def run_reach(m: Maneuver, out: Path, *, degrees: list[int], bounds, theta0_step_deg: float, b4_step: float | None,
              as_json: bool, title: str) -> int:
    if m.params.r[0] > 0:
        return run_reach_general(m, degrees=degrees, bounds=bounds, as_json=as_json, title=title)
    th_in, th_fin = m.theta_in, m.theta_fin
    reach = {}
    failures = []
    for deg in degrees:
        try:
            reach[deg] = _core.reachable_attitudes(m.params, th_in, th_fin[1], th_fin[2], bounds, deg)
        except _core.FfplanError as e:
            if str(e.code) == "SolverFailure":  # a numerical failure of one degree: report it, keep the others
                reach[deg] = e
                failures.append(deg)
                continue
            raise _unplannable(m, e) from None
    try:
        iv_goal = _core.b4_interval(m.params, th_in, th_fin, bounds)
        iv_goal_free = _core.b4_interval(m.params, th_in, th_fin, None)
        R4 = reach[4] if 4 in reach and not isinstance(reach.get(4), Exception) else \
            _core.reachable_attitudes(m.params, th_in, th_fin[1], th_fin[2], bounds, 4)
        a = _core.affine_h(m.params, th_in, th_fin[1], th_fin[2])
    except _core.FfplanError as e:
        raise _unplannable(m, e) from None
    # The physical single-segment bound comes with every non-empty result (it depends on neither the degree nor
    # b4); when the quartic reaches nothing it is recomputed here from Eq. 25 for the plot's range (NOTES.md:
    # u_fin - u_in = -int v dw with v = alpha1 + 2 alpha3 h, |h| < 1).
    x_c = (a.u_in - a.alpha[1] * (a.w_fin - a.w_in) - a.u_fin0) / a.alpha[0]
    half = 2 * a.alpha[3] * abs(a.w_fin - a.w_in) / a.alpha[0]
    bound = (x_c - half, x_c + half) if R4 is None else (R4.bound_lo, R4.bound_hi)

    # the map: theta0_fin over the physical bound (padded), b4 over the bounds and the exact boundary
    b_lo_deg, b_hi_deg = _deg(bound[0]), _deg(bound[1])
    pad = 0.06 * (b_hi_deg - b_lo_deg)
    x0, x1 = b_lo_deg - pad, b_hi_deg + pad
    n_x = int(math.floor((x1 - x0) / theta0_step_deg)) + 1
    if n_x > 20001:
        raise _Fail(f"--theta0-step-deg {theta0_step_deg:g} gives {n_x} columns over [{x0:.4g}, {x1:.4g}] deg: "
                    "at most 20001", EXIT_USAGE)
    theta0_deg = x0 + theta0_step_deg * np.arange(n_x)
    fine_deg = np.linspace(x0, x1, max(2001, n_x))
    goal = th_fin.copy()
    prog = Progress(len(fine_deg) + 2 * len(theta0_deg), "reach: b4 intervals")
    curve_lo, curve_hi = np.full(len(fine_deg), np.nan), np.full(len(fine_deg), np.nan)
    done = 0
    for k, x in enumerate(fine_deg):  # the exact boundary of |h| < 1 (no b4 bound)
        goal[0] = np.deg2rad(x)
        iv = _core.b4_interval(m.params, th_in, goal, None)
        if iv is not None:
            curve_lo[k], curve_hi[k] = iv.lo, iv.hi
        done += 1
        prog.update(done)
    b4_axis = _b4_grid(bounds, [x for x in curve_lo if x == x], [x for x in curve_hi if x == x], b4_step)
    feasible = np.zeros((len(b4_axis), len(theta0_deg)), dtype=bool)
    for j, x in enumerate(theta0_deg):  # the grid, from the exact interval of each column (with the bounds)
        goal[0] = np.deg2rad(x)
        iv = _core.b4_interval(m.params, th_in, goal, bounds)
        if iv is not None:
            feasible[:, j] = (b4_axis > iv.lo) & (b4_axis < iv.hi)
        done += 1
        prog.update(done)

    doc = {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "input": {
            "theta_in_deg": _deg(th_in).tolist(),
            "theta1_fin_deg": float(_deg(th_fin[1])),
            "theta2_fin_deg": float(_deg(th_fin[2])),
            "goal_theta0_fin_deg": float(_deg(th_fin[0])),
            "b4": m.b4,
            "b4_bounds": _bounds_doc(bounds),
            "degrees": list(degrees),
        },
        "physical_bound_deg": [float(b_lo_deg), float(b_hi_deg)],
        "reachable": [
            {"degree": d, "error": f"{r.code}: {r}"} if isinstance(r, Exception) else _reach_doc(r, d)
            for d, r in reach.items()
        ],
        "goal_b4_interval": _interval_doc(iv_goal),
        "goal_b4_interval_unbounded": _interval_doc(iv_goal_free),
        "map": {"theta0_deg": [float(theta0_deg[0]), float(theta0_deg[-1]), len(theta0_deg)],
                "b4": [float(b4_axis[0]), float(b4_axis[-1]), len(b4_axis)],
                "feasible_fraction": float(feasible.mean())},
    }
    try:
        out.mkdir(parents=True, exist_ok=True)
        csv_path = out / "reach_map.csv"
        b_str = [f"{b:.10g}" for b in b4_axis]
        with open(csv_path, "w", newline="") as f:
            f.write("theta0_deg,b4,feasible\r\n")
            for j, x in enumerate(theta0_deg):
                xs = f"{x:.10g}"
                f.write("".join(f"{xs},{b},{int(ok)}\r\n" for b, ok in zip(b_str, feasible[:, j])))
                done += 1
                prog.update(done)
        prog.close()
        from .figures import reach_map_figure  # matplotlib only when drawing

        png_path = out / "reach_map.png"
        fig = reach_map_figure(theta0_deg, b4_axis, feasible, fine_deg, curve_lo, curve_hi, bounds=bounds,
                               bound_deg=(b_lo_deg, b_hi_deg), reach={d: r for d, r in reach.items()
                                                                      if not isinstance(r, Exception)},
                               goal_deg=float(_deg(th_fin[0])), goal_b4=m.b4, goal_iv=iv_goal,
                               joints_deg=(float(_deg(th_fin[1])), float(_deg(th_fin[2]))),
                               start_deg=_deg(th_in).tolist())
        fig.savefig(png_path, dpi=130)
        import matplotlib.pyplot as plt

        plt.close(fig)
    except OSError as e:
        raise _Fail(f"cannot write to {out}: {e.strerror or e}", EXIT_RUNTIME) from None
    files = [png_path, csv_path]
    if as_json:
        doc["files"] = [str(f) for f in files]
        print(json.dumps(doc, indent=1))
    else:
        _print_reach(doc, reach, title, files, out)
    if failures:
        print(f"error: reachability failed for degree {', '.join(map(str, failures))} "
              f"({reach[failures[0]].code}: {reach[failures[0]]})", file=sys.stderr)
        return EXIT_RUNTIME
    return EXIT_OK


def _print_reach(doc, reach, title, files, out) -> None:
    i = doc["input"]
    f3 = lambda a: "(" + ", ".join(f"{x:g}" for x in a) + ")"  # noqa: E731
    b = i["b4_bounds"]
    btxt = "unbounded" if b is None else "in (" + ", ".join("-inf" if x is None and k == 0 else "inf" if x is None
                                                            else f"{x:g}" for k, x in enumerate(b)) + ")"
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
            print(f"  degree {d:2d}: theta0_fin in ({_deg(r.lo):.3f}, {_deg(r.hi):.3f}) deg, width "
                  f"{_deg(r.hi - r.lo):.3f} deg ({100 * (r.hi - r.lo) / (r.bound_hi - r.bound_lo):.1f} % of the bound)")
            print(f"             low end:  {_pair_text(r.at_lo.lower, r.at_lo.upper)} (b4 = {r.at_lo.b4:.4g})")
            print(f"             high end: {_pair_text(r.at_hi.lower, r.at_hi.upper)} (b4 = {r.at_hi.b4:.4g})")
    g0 = i["goal_theta0_fin_deg"]
    iv, ivf = doc["goal_b4_interval"], doc["goal_b4_interval_unbounded"]
    if iv is None:
        print(f"  goal theta0_fin = {g0:g} deg (degree 4): no feasible b4 (b4 {btxt})")
    else:
        at = lambda a: a["kind"] + (f" at w = {a['w_deg']:.2f} deg" if "w_deg" in a else "")  # noqa: E731
        print(f"  goal theta0_fin = {g0:g} deg (degree 4): b4 in ({iv['lo']:.3f}, {iv['hi']:.3f}) "
              f"[{at(iv['at_lo'])} / {at(iv['at_hi'])}]")
        if ivf is not None and (ivf["lo"] != iv["lo"] or ivf["hi"] != iv["hi"]):
            print(f"      without the b4 bounds: ({ivf['lo']:.3f}, {ivf['hi']:.3f}) "
                  f"[{at(ivf['at_lo'])} / {at(ivf['at_hi'])}]")
    mp = doc["map"]
    print(f"  map: {mp['theta0_deg'][2]} x {mp['b4'][2]} grid, {100 * mp['feasible_fraction']:.1f} % feasible")
    print(f"  wrote {len(files)} files to {out}/:")
    for f in files:
        print(f"    {f.name}")


def run_sensitivity(m: Maneuver, out: Path, *, as_json: bool, title: str) -> int:
    pl = _plan(m)
    try:
        recs = sensitivity(m.params, pl)
    except _core.FfplanError as e:
        raise _Fail(f"simulation failed ({e.code}): {e}", EXIT_RUNTIME) from None
    doc = {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "method": "feed-forward torques of the plan (Eq. 1, planning parameters) applied to a system with one "
                  "parameter scaled by (1 + fraction); SUNDIALS CVODE on Eq. 1 + Eq. 3, rtol 1e-10",
        "input": {"theta_in_deg": _deg(m.theta_in).tolist(), "theta_fin_deg": _deg(m.theta_fin).tolist(),
                  "T_s": m.T, "b4": m.b4},
        "records": [{"name": r.name, "fraction": r.fraction,
                     "final_attitude_error_deg": float(_deg(r.final_attitude_error)),
                     "final_joint_error_deg": float(_deg(r.final_joint_error))} for r in recs],
    }
    try:
        out.mkdir(parents=True, exist_ok=True)
        from .figures import sensitivity_figure

        png = out / "sensitivity.png"
        fig = sensitivity_figure(recs, title_extra=f"T = {m.T:g} s, b4 = {m.b4:g}")
        fig.savefig(png, dpi=130)
        import matplotlib.pyplot as plt

        plt.close(fig)
    except OSError as e:
        raise _Fail(f"cannot write to {out}: {e.strerror or e}", EXIT_RUNTIME) from None
    if as_json:
        doc["files"] = [str(png)]
        print(json.dumps(doc, indent=1))
        return EXIT_OK
    f3 = lambda a: "(" + ", ".join(f"{x:g}" for x in a) + ")"  # noqa: E731
    print(f"ffplan {_core.__version__} - sensitivity of the feed-forward torques, {title}")
    print(f"  plan: theta {f3(_deg(m.theta_in))} -> {f3(_deg(m.theta_fin))} deg, T = {m.T:g} s, b4 = {m.b4:g}")
    print("  true parameter = planning value x (1 + error); CVODE forward simulation (Eq. 1 + Eq. 3)")
    names = list(dict.fromkeys(r.name for r in recs))
    fracs = list(dict.fromkeys(r.fraction for r in recs))
    table = {(r.name, r.fraction): r for r in recs}
    head = "  param  " + "".join(f"{100 * f:>+10.0f}%" for f in fracs)
    for label, key in (("final attitude error |theta0(T) - theta0_fin|, deg", "final_attitude_error"),
                       ("final joint error max_j |q_j(T) - q_j_fin|, deg", "final_joint_error")):
        print(f"  {label}:")
        print(head)
        for n in names:
            print(f"  {n:<7}" + "".join(f"{_deg(getattr(table[(n, f)], key)):>11.4g}" for f in fracs))
    print(f"  wrote 1 file to {out}/:")
    print(f"    {png.name}")
    return EXIT_OK


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's convention)
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"error: {message}\n")


def _int_in(lo: int, hi: int, what: str = ""):
    """argparse type: an integer in lo..hi."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if n < lo or n > hi:
            raise argparse.ArgumentTypeError(f"{what}must be in {lo}..{hi}, got {n}")
        return n

    return parse


_samples = _int_in(2, 1_000_000)
_degree = _int_in(4, 11, "the degree of u(w) ")


def _number(opt: str, positive: bool = False):
    """argparse type: a real number (not nan); with positive, finite and > 0."""
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if math.isnan(x):
            raise argparse.ArgumentTypeError("must be a number, got nan")
        if positive and not (math.isfinite(x) and x > 0):
            raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text}")
        return x

    parse.__name__ = opt
    return parse


def _positive(opt: str):
    return _number(opt, positive=True)


def _reach_bounds(args):
    if args.b4_unbounded:
        if args.b4_min is not None or args.b4_max is not None:
            raise _Fail("--b4-unbounded cannot be combined with --b4-min or --b4-max", EXIT_USAGE)
        return None
    lo = _PAPER_B4_BOUNDS[0] if args.b4_min is None else args.b4_min
    hi = _PAPER_B4_BOUNDS[1] if args.b4_max is None else args.b4_max
    if not lo < hi:
        raise _Fail(f"the b4 bounds must satisfy --b4-min < --b4-max, got {lo:g} and {hi:g}", EXIT_USAGE)
    return (lo, hi)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="ffplan",
        description=_wrap("Configuration planning for planar free-floating space robots (Papadopoulos & Nanos): "
        "plan a rest-to-rest maneuver of a spacecraft with a 2-link arm so that spacecraft attitude and arm "
        "reach a goal together, check it with CVODE, and draw the paper's Figs. 2-6."),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--version", action="version", version=f"ffplan {_core.__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def outputs(p):
        p.add_argument("--out", metavar="DIR", type=Path, default=Path("ffplan-out"),
                       help="output folder for figures, GIF, CSV and JSON (default: ./ffplan-out)")
        p.add_argument("--json", action="store_true", help="print a machine-readable JSON summary instead of text")
        p.add_argument("--samples", metavar="N", type=_samples, default=501,
                       help="number of uniform time samples in the outputs (default: 501)")
        p.add_argument("--no-gif", action="store_true", help="skip the animated GIF (faster)")

    ex = sub.add_parser("example", help="the paper's Section IV example (Table 1; 10,40,45 deg -> -45,60,70 deg)",
                        description=_wrap("Plan, check and draw the example of Section IV of the paper: Table 1 "
                        "parameters, theta from (10, 40, 45) deg to (-45, 60, 70) deg in T = 10 s with b4 = 1."),
                        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    outputs(ex)
    pp = sub.add_parser("plan", help="plan the maneuver of a TOML file (see config-example)",
                        description=_wrap("Plan, check and draw the maneuver described by a TOML file with sections "
                        "[params] m, I, l, r; [start] theta_deg; [goal] theta_deg; [timing] T_s; [shape] b4 "
                        "(optional, default 1); [planner] method (optional: auto, analytic or numeric). r[0] is the "
                        "mount point r0: 0 is the paper's CM mount, r0 > 0 plans with the general transform, and with "
                        "method auto the numeric planner takes over where the analytic one refuses; the summary says "
                        "which made the plan. Start from `ffplan config-example > my.toml` or `ffplan config-example "
                        "offset_mount > my.toml`."),
                        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    pp.add_argument("--config", metavar="FILE.toml", type=Path, required=True, help="the maneuver file")
    outputs(pp)
    rp = sub.add_parser("reach", help="exact reachable final attitudes and b4 ranges, and a map of them",
                        description=_wrap("For the start and the goal joint angles of a maneuver (default: the "
                        "paper's example), print the exact interval of reachable final spacecraft attitudes "
                        "theta0_fin (Eq. 27 with h of Eq. 31 on the whole path) for each degree of u(w), with the "
                        "constraint active at each end and the physical bound of one segment, and the exact b4 "
                        "interval of the goal's theta0_fin; draw the feasible (theta0_fin, b4) of the quartic "
                        "(reach_map.png, reach_map.csv)."),
                        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    rp.add_argument("--config", metavar="FILE.toml", type=Path, help="maneuver file (default: the paper's example)")
    rp.add_argument("--degree", metavar="N", type=_degree, nargs="+", default=[4],
                    help="degrees of u(w), 4 (the paper's Eq. 28) to 11 (default: 4), e.g. --degree 4 5 7")
    rp.add_argument("--b4-min", metavar="X", type=_number("--b4-min"), default=None,
                    help="lower bound on b4 (default: -100, the paper's scan range)")
    rp.add_argument("--b4-max", metavar="Y", type=_number("--b4-max"), default=None,
                    help="upper bound on b4 (default: 100)")
    rp.add_argument("--b4-unbounded", action="store_true", help="no bound on b4")
    rp.add_argument("--theta0-step-deg", metavar="S", type=_positive("--theta0-step-deg"), default=0.25,
                    help="theta0_fin step of the map grid, deg (default: 0.25)")
    rp.add_argument("--b4-step", metavar="S", type=_positive("--b4-step"), default=None,
                    help="b4 step of the map grid (default: 1/400 of the b4 range shown)")
    rp.add_argument("--out", metavar="DIR", type=Path, default=Path("ffplan-out"),
                    help="output folder (default: ./ffplan-out)")
    rp.add_argument("--json", action="store_true", help="print machine-readable JSON instead of text")

    sp = sub.add_parser("sensitivity", help="final errors of the feed-forward plan under parameter errors",
                        description=_wrap("Plan the maneuver (default: the paper's example), apply its feed-forward "
                        "torques (Eq. 1) to systems whose m0, I0, m2 or I2 differ by +-1 %, +-5 %, +-10 % from the "
                        "planning values, integrate with CVODE (Eq. 1 + Eq. 3), and print the final attitude and "
                        "joint errors (deg); sensitivity.png plots them."),
                        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sp.add_argument("--config", metavar="FILE.toml", type=Path, help="maneuver file (default: the paper's example)")
    sp.add_argument("--out", metavar="DIR", type=Path, default=Path("ffplan-out"),
                    help="output folder (default: ./ffplan-out)")
    sp.add_argument("--json", action="store_true", help="print machine-readable JSON instead of text")
    ce = sub.add_parser("config-example", help="print a shipped maneuver file (redirect it to a .toml to start from)",
                        description=_wrap("Print a shipped maneuver file: " + "; ".join(
                            f"{k}: {v}" for k, v in EXAMPLES.items()) + "."))
    ce.add_argument("name", nargs="?", default="paper_example", choices=list(EXAMPLES),
                    help="which file (default: paper_example; offset_mount: the arm 0.5 m from the spacecraft CM)")
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.command is None:
        ap.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        if args.command == "config-example":
            sys.stdout.write(example_config_text(args.name))
            return EXIT_OK
        if args.command == "reach":
            bounds = _reach_bounds(args)
            m, title = _maneuver(args)
            degrees = list(dict.fromkeys(args.degree))
            return run_reach(m, args.out, degrees=degrees, bounds=bounds, theta0_step_deg=args.theta0_step_deg,
                             b4_step=args.b4_step, as_json=args.json, title=title)
        if args.command == "sensitivity":
            m, title = _maneuver(args)
            return run_sensitivity(m, args.out, as_json=args.json, title=title)
        if args.command == "example":
            m = paper_example()
            title = "paper example (Section IV, Table 1)"
        else:
            m = load_config(args.config)
            title = f"maneuver {args.config}"
        return run(m, args.out, as_json=args.json, samples=args.samples, gif=not args.no_gif, title=title)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except _Fail as e:
        print(f"error: {e}", file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
