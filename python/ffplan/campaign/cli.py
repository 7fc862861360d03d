"""Command-line commands of the campaigns: ``ffplan montecarlo`` and ``ffplan atlas``.

``register(subparsers)`` adds both to an argparse parser (the ffplan CLI calls it); each sets ``run`` to a
function ``run_montecarlo(args)`` / ``run_atlas(args)`` returning the exit code: 0 success, 1 a numerical failure
or an output that cannot be written, 2 bad usage or value (one line ``error: ...`` on stderr), 3 the nominal goal
cannot be planned, 130 interrupted (finished chunks stay in --out: run again to resume).
``python -m ffplan.campaign`` runs them on their own (``main``).
"""
from __future__ import annotations

import argparse
import math
import sys
import textwrap
from pathlib import Path

import numpy as np

from .. import _core
from ..config import ConfigError, load_config, paper_example

__all__ = ["register", "run_montecarlo", "run_atlas", "main"]

EXIT_OK, EXIT_NUMERIC, EXIT_USAGE, EXIT_INFEASIBLE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _wrap(s: str) -> str:
    return textwrap.fill(s, 100)


def _scheduler_help() -> str:
    return ("where the runs go: a Dask scheduler address (tcp://host:8786; connected within --connect-timeout-s), "
            "'local' (a LocalCluster on this machine), 'serial' (this process); default: this process for a short "
            "campaign, else a LocalCluster with one worker per core")


def _engine_options(p) -> None:
    p.add_argument("--scheduler", metavar="ADDRESS", default=None, help=_scheduler_help())
    p.add_argument("--workers", metavar="N", type=int, default=None, help="workers of the local cluster (default: cores)")
    p.add_argument("--chunk-size", metavar="N", type=int, default=None,
                   help="runs per task (default: about 0.5 s of work, at least 4 tasks per worker)")
    p.add_argument("--connect-timeout-s", metavar="S", type=float, default=5.0,
                   help="how long to try a scheduler address, s (default: 5)")
    p.add_argument("--no-figures", action="store_true", help="tables only (no PNG)")


def register(subparsers) -> None:
    """Adds the ``montecarlo`` and ``atlas`` commands to an argparse subparsers object."""
    fmt = argparse.RawDescriptionHelpFormatter
    mc = subparsers.add_parser(
        "montecarlo", help="Monte Carlo campaign: the plan's torques on dispersed systems (Dask)", formatter_class=fmt,
        description=_wrap("Plan the maneuver of a campaign file once on its nominal parameters, then simulate the "
                          "feed-forward torques (CVODE) on --runs systems drawn from its [dispersion] (masses, "
                          "inertias, lengths, the mount point; normal or uniform, relative or absolute). Writes the "
                          "table (one row per run: sampled parameters, final attitude and joint errors, peak "
                          "tracking error; Parquet if pyarrow is installed, else CSV), summary.csv (mean, sigma, "
                          "99.7th percentile), histograms.png and scatter.png to --out; a finished chunk there is "
                          "never recomputed, so an interrupted campaign resumes. Start from `ffplan montecarlo "
                          "--example-config > mc.toml`."))
    mc.add_argument("--config", metavar="FILE.toml", type=Path, default=None, help="the campaign file (required)")
    mc.add_argument("--example-config", action="store_true",
                    help="print the example campaign file (the paper's maneuver, mass-property dispersions) and exit")
    mc.add_argument("--runs", metavar="N", type=int, default=None, help="override [campaign] runs")
    mc.add_argument("--seed", metavar="S", type=int, default=None, help="override [campaign] seed")
    mc.add_argument("--n-out", metavar="N", type=int, default=None, help="override [campaign] n_out")
    mc.add_argument("--out", metavar="DIR", type=Path, default=Path("ffplan-montecarlo"),
                    help="output folder (default: ./ffplan-montecarlo)")
    _engine_options(mc)
    mc.set_defaults(run=run_montecarlo)

    at = subparsers.add_parser(
        "atlas", help="reachable final attitudes over a grid of two design parameters (Dask)", formatter_class=fmt,
        description=_wrap("For the start and the goal joint angles of a maneuver file (default: the paper's "
                          "example), compute the exact interval of reachable final spacecraft attitudes "
                          "(Eqs. 27, 31; the general-mount sets for r0 > 0) on every system of a grid of two design parameters, each a field (m0, I0, "
                          "r0, ...) or a ratio set through its numerator (m0/(m1+m2), l1/l2, ...), and write "
                          "atlas.parquet (or .csv) and the heat maps atlas.png (deg) to --out."))
    at.add_argument("--config", metavar="FILE.toml", type=Path, default=None,
                    help="maneuver file for the system, start and goal (default: the paper's example)")
    at.add_argument("--x", nargs=4, metavar=("NAME", "FROM", "TO", "N"), default=["m0/(m1+m2)", "2", "20", "10"],
                    help="first design parameter and its N grid values from FROM to TO (default: m0/(m1+m2) 2 20 10)")
    at.add_argument("--y", nargs=4, metavar=("NAME", "FROM", "TO", "N"), default=["l1/l2", "0.5", "2", "7"],
                    help="second design parameter (default: l1/l2 0.5 2 7)")
    at.add_argument("--degree", metavar="N", type=int, default=4, help="degree of u(w), 4 to 11 (default: 4)")
    at.add_argument("--b4-bound", metavar="B", type=float, default=100.0,
                    help="|b4| <= B (default: 100, the paper's scan range)")
    at.add_argument("--b4-unbounded", action="store_true", help="no bound on b4")
    at.add_argument("--out", metavar="DIR", type=Path, default=Path("ffplan-atlas"),
                    help="output folder (default: ./ffplan-atlas)")
    _engine_options(at)
    at.set_defaults(run=run_atlas)


class _Usage(ValueError):
    pass


def _guard(fn):
    """Maps the errors of a run to one stderr line and the exit code."""
    def wrapped(args) -> int:
        try:
            return fn(args)
        except _core.PlanningError as e:
            print(f"error: the nominal maneuver cannot be planned: {e}", file=sys.stderr)
            return EXIT_INFEASIBLE
        except (ConfigError, ValueError) as e:
            print(f"error: {e}", file=sys.stderr)
            return EXIT_USAGE
        except OSError as e:
            print(f"error: cannot write the outputs: {e}", file=sys.stderr)
            return EXIT_NUMERIC
        except KeyboardInterrupt:
            out = getattr(args, "out", None)
            print(f"error: interrupted (finished chunks are kept in {out}; run again to resume)", file=sys.stderr)
            return EXIT_INTERRUPTED
    wrapped.__name__ = fn.__name__
    wrapped.__doc__ = fn.__doc__
    return wrapped


def _engine_kwargs(args) -> dict:
    for name in ("workers", "chunk_size"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise _Usage(f"--{name.replace('_', '-')} must be >= 1, got {v}")
    if not (math.isfinite(args.connect_timeout_s) and args.connect_timeout_s > 0):
        raise _Usage(f"--connect-timeout-s must be > 0, got {args.connect_timeout_s:g}")
    return dict(client=args.scheduler, n_workers=args.workers, chunk_size=args.chunk_size,
                connect_timeout=args.connect_timeout_s)


def _ran_on(stats: dict) -> str:
    where = "this process" if stats["mode"] == "serial" else f"Dask, {stats['workers']} worker threads"
    resumed = f", {stats['runs_resumed']} resumed from --out" if stats["runs_resumed"] else ""
    over = "" if math.isnan(stats["overhead"]) else f" (overhead {100 * stats['overhead']:.0f} % of compute)"
    return (f"ran on {where}: {stats['chunks_run']} chunks of up to {stats['chunk_size']} runs{resumed}, "
            f"{stats['seconds']:.1f} s{over}")


def _write_outputs(result, out: Path, figures: bool) -> list[Path]:
    paths = result.save(out, figures=False)
    if figures:
        try:
            paths += result.write_figures(out)
        except ImportError as e:
            print(f"note: figures skipped: {e}", file=sys.stderr)
    return paths


def _width(key: str, w: float, mode: str) -> str:
    if mode == "relative":
        return f"{100 * w:g} %"
    if key.endswith("_in"):
        return f"{np.rad2deg(w):g} deg"
    return f"{w:g} {dict(m='kg', I='kg m^2', l='m', r='m')[key[0]]}"


@_guard
def run_montecarlo(args) -> int:
    """``ffplan montecarlo``: the campaign of a file; prints the summary (deg), writes table, summary, PNGs."""
    from .config import example_text, load_campaign
    from .montecarlo import OFFSET_COLUMNS, monte_carlo

    if args.example_config:
        sys.stdout.write(example_text())
        return EXIT_OK
    if args.config is None:
        raise _Usage("montecarlo needs --config FILE.toml (start from: ffplan montecarlo --example-config > mc.toml)")
    cfg = load_campaign(args.config)
    runs = cfg.runs if args.runs is None else args.runs
    seed = cfg.seed if args.seed is None else args.seed
    n_out = cfg.n_out if args.n_out is None else args.n_out
    for opt, v, low in (("--runs", runs, 1), ("--seed", seed, 0), ("--n-out", n_out, 2)):
        if v < low:
            raise _Usage(f"{opt} must be >= {low}, got {v}")
    m = cfg.maneuver
    plan = _core.plan(m.params, m.theta_in, m.theta_fin, m.T, b4=m.b4, method=m.method,
                      limits=getattr(m, "limits", None))
    r = monte_carlo(m.params, plan, runs, cfg.dispersion, seed=seed, out=args.out, n_out=n_out,
                    full_model=cfg.full_model, **_engine_kwargs(args))
    s = r.summary
    disp = ", ".join(f"{k} {kind} {_width(k, w, mode)}" for k, (kind, w, mode) in r.dispersion.items())
    print(f"Monte Carlo of {args.config}: {s.attrs['n']} runs ({s.attrs['n_failed']} failed), seed {seed}")
    print(f"  dispersed: {disp}")
    print(f"  {_ran_on(r.stats)}")
    print(f"  {'error (deg)':<26}{'nominal':>10}{'mean':>10}{'sigma':>10}{'p99.7':>10}{'max':>10}")
    for name, row in s.iterrows():
        vals = [r.nominal.get(name, math.nan), row["mean"], row["sigma"], row["p99.7"], row["max"]]
        print(f"  {name:<26}" + "".join(f"{np.rad2deg(v):>10.4f}" for v in vals))
    for o in OFFSET_COLUMNS:
        k = r.most_influential(o)
        if k is not None:
            print(f"  {o}: most influential {k} (R^2 = {r.influence.loc[o, k]:.2f})")
    if s.attrs["n_failed"]:
        reasons = r.table.loc[r.table["status"] == "failed", "reason"].value_counts()
        for reason, count in reasons.items():
            print(f"  failed: {count} x {reason}")
    paths = _write_outputs(r, args.out, not args.no_figures)
    print(f"  wrote {', '.join(str(p) for p in paths)}")
    return EXIT_OK


def _grid(spec: list[str], opt: str) -> tuple[str, np.ndarray]:
    name, lo, hi, n = spec
    try:
        lo_v, hi_v = float(lo), float(hi)
    except ValueError:
        raise _Usage(f"{opt}: FROM and TO must be numbers, got {lo!r} {hi!r}") from None
    try:
        n_v = int(n)
    except ValueError:
        raise _Usage(f"{opt}: N must be an integer >= 1, got {n!r}") from None
    if n_v < 1 or not (math.isfinite(lo_v) and math.isfinite(hi_v)):
        raise _Usage(f"{opt}: N must be >= 1 and FROM, TO finite; got {lo} {hi} {n}")
    return name, np.linspace(lo_v, hi_v, n_v)


@_guard
def run_atlas(args) -> int:
    """``ffplan atlas``: the reachable-attitude atlas; prints the range found, writes the table and heat maps."""
    from .atlas import atlas

    x, y = _grid(args.x, "--x"), _grid(args.y, "--y")
    m = paper_example() if args.config is None else load_config(args.config)
    if not (math.isfinite(args.b4_bound) and args.b4_bound > 0):
        raise _Usage(f"--b4-bound must be > 0, got {args.b4_bound:g}")
    bounds = None if args.b4_unbounded else (-args.b4_bound, args.b4_bound)
    a = atlas(m.params, m.theta_in, float(m.theta_fin[1]), float(m.theta_fin[2]), x, y, b4_bounds=bounds,
              degree=args.degree, out=args.out, **_engine_kwargs(args))
    t = a.table
    st = t["status"]
    src = "the paper's example" if args.config is None else str(args.config)
    print(f"Atlas of {src}: {a.x_name} x {a.y_name}, {len(t)} cells ({int((st == 'ok').sum())} ok, "
          f"{int((st == 'empty').sum())} with nothing reachable, {int((st == 'failed').sum())} failed); "
          f"start {np.round(m.theta_in_deg, 3).tolist()} deg, goal joints "
          f"{np.round(m.theta_fin_deg[1:], 3).tolist()} deg")
    print(f"  {_ran_on(a.stats)}")
    ok = t[st == "ok"]
    if len(ok):
        w = np.rad2deg(ok["width"].to_numpy())
        best = ok.iloc[int(np.argmax(w))]
        print(f"  widest reachable interval: {w.max():.3f} deg at {a.x_name} = {best['x']:g}, {a.y_name} = "
              f"{best['y']:g}: ({np.rad2deg(best['lo']):.3f}, {np.rad2deg(best['hi']):.3f}) deg; narrowest "
              f"{w.min():.3f} deg")
    paths = _write_outputs(a, args.out, not args.no_figures)
    print(f"  wrote {', '.join(str(p) for p in paths)}")
    return EXIT_OK


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2
        self.exit(EXIT_USAGE, f"error: {self.prog}: {message}\n")


def main(argv: list[str] | None = None) -> int:
    """``python -m ffplan.campaign montecarlo|atlas ...`` (the same commands as ``ffplan montecarlo|atlas``)."""
    ap = _Parser(prog="python -m ffplan.campaign", description="ffplan campaigns: montecarlo and atlas")
    register(ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser))
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    if args.command is None:
        ap.print_help(sys.stderr)
        return EXIT_USAGE
    return args.run(args)
