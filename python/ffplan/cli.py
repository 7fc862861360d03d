"""The ``ffplan`` command line (also ``python -m ffplan``).

Subcommands:
  example         the paper's Section IV example: summary, Figs. 2-6, GIF, CSV, JSON
  plan            the same for a maneuver file (TOML; see ``ffplan config-example``)
  config-example  print the shipped example maneuver file

Exit codes: 0 success; 1 output could not be written or the check failed to run; 2 bad usage or
bad maneuver file; 3 the goal cannot be planned (e.g. |h| reaches 1 on the path, Eq. 27).
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
import textwrap
from pathlib import Path

import numpy as np

from . import _core
from .config import ConfigError, Maneuver, example_config_text, load_config, paper_example

EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, EXIT_UNPLANNABLE = 0, 1, 2, 3

_EPILOG = """\
units: degrees in maneuver files and printed summaries (keys say _deg), seconds, SI;
       the CSV and JSON outputs use radians and seconds.
outputs (in --out, default ./ffplan-out/):
  fig2_motion.png .. fig6_tau1_upper_arm.png   figures after the paper's Figs. 2-6
  motion.gif                                   animation of the maneuver
  trajectory.csv, trajectory.json              the sampled trajectory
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


def _plan(m: Maneuver):
    try:
        return _core.plan(m.params, m.theta_in, m.theta_fin, m.T, m.b4)
    except _core.PlanningError as e:
        code = str(e.code)
        if code == "DurationInvalid":
            raise _Fail(f"{m.source}: [timing] T_s: {e}", EXIT_USAGE) from None
        raise _Fail(f"{m.source}: cannot plan this goal ({code}): {e}", EXIT_UNPLANNABLE) from None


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
        },
        "plan": {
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
        },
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
    }


def _print_summary(s: dict, title: str, files: list[Path], out: Path) -> None:
    i, p, k, v = s["input"], s["plan"], s["peaks"], s["verify"]
    f3 = lambda a: "(" + ", ".join(f"{x:g}" for x in a) + ")"  # noqa: E731
    print(f"ffplan {s['ffplan_version']} - {title}")
    print(f"  start theta = {f3(i['theta_in_deg'])} deg, goal theta = {f3(i['theta_fin_deg'])} deg, "
          f"T = {i['T_s']:g} s, b4 = {i['b4']:g}")
    print(f"  h_in  = {p['h_in']:.6f}   (cos(theta1 - theta2) at the start, Eq. 31)")
    print(f"  h_fin = {p['h_fin']:.6f}   (at the goal)")
    print(f"  h on the path in [{p['h_min']:.6f}, {p['h_max']:.6f}] (Eqs. 31-33), margin 1 - max|h| = {p['margin']:.6f}")
    print("  u(w) = sum b_i w^i (Eq. 28):  " + "  ".join(f"b{j} = {b:.6g}" for j, b in enumerate(p["b"])))
    print(f"  peak |tau_1| (upper arm) = {k['tau_Nm'][0]:.4f} N m,  peak |tau_2| (forearm) = {k['tau_Nm'][1]:.4f} N m")
    print(f"  peak |q1_dot| = {k['q_dot_deg_s'][0]:.3f} deg/s,  |q2_dot| = {k['q_dot_deg_s'][1]:.3f} deg/s,  "
          f"|theta0_dot| = {k['theta0_dot_deg_s']:.3f} deg/s")
    print(f"  CVODE attitude check (Eq. 4, rtol {v['rtol']:.0e}, atol {v['atol']:.0e}): max |error| = "
          f"{v['max_error_rad']:.3e} rad, final = {v['final_error_rad']:.3e} rad ({v['steps']} steps)")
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


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's convention)
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"error: {message}\n")


def _samples(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if n < 2 or n > 1_000_000:
        raise argparse.ArgumentTypeError(f"must be in 2..1000000, got {n}")
    return n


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
                        "(optional, default 1). Start from `ffplan config-example > my.toml`."),
                        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    pp.add_argument("--config", metavar="FILE.toml", type=Path, required=True, help="the maneuver file")
    outputs(pp)
    sub.add_parser("config-example", help="print the example maneuver file (redirect it to a .toml to start from)",
                   description="Print the shipped maneuver file of the paper's example.")
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.command is None:
        ap.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        if args.command == "config-example":
            sys.stdout.write(example_config_text())
            return EXIT_OK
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
