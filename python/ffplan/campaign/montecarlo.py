"""Monte Carlo campaigns: one nominal plan, its feed-forward torques simulated on N dispersed systems.

Orchestration only: every run is one ``ffplan.simulate`` (CVODE, Eq. 1 + Eq. 3; the full three-body model too
with full_model=True) of the plan's torques on the sampled system. See ``monte_carlo``.
"""
from __future__ import annotations

import math
import pickle
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .. import _core
from .._core import FfplanError, SystemParams, relative_angles, simulate
from ..analysis import PARAM_FIELDS
from . import engine as _engine
from .dispersion import ANGLE_KEYS, Distribution, check_seed, draw, parse_dispersion, true_params

__all__ = ["monte_carlo", "MonteCarloResult", "ERROR_COLUMNS", "OFFSET_COLUMNS"]

#: absolute errors summarised by MonteCarloResult.summary (rad)
ERROR_COLUMNS = ("final_attitude_error", "final_joint_error", "peak_tracking_error")
#: signed final errors (rad): theta0(T) - theta0_fin, q_j(T) - q_j_fin
OFFSET_COLUMNS = ("final_theta0_offset", "final_q1_offset", "final_q2_offset")
_FULL_COLUMNS = ("final_attitude_error_full", "peak_tracking_error_full")


# --- what travels to the workers: small and explicit ------------------------------------------------------
def _same_plan(a, b) -> bool:
    t = np.linspace(0.0, float(a.T), 17)
    sa, sb = a.sample(t), b.sample(t)
    return all(np.array_equal(sa[k], sb[k]) for k in ("theta", "tau"))


def portable_plan(pl):
    """The plan, checked to survive pickling bit for bit (it travels to the workers); ValueError otherwise."""
    try:
        ok = _same_plan(pl, pickle.loads(pickle.dumps(pl)))
    except (TypeError, pickle.PicklingError, AttributeError) as e:
        raise ValueError(f"plan: a {type(pl).__name__} cannot be sent to worker processes ({e}); use "
                         "client='serial'") from None
    if not ok:
        raise ValueError(f"plan: a pickled {type(pl).__name__} differs from the original; use client='serial'")
    return pl


@dataclass(frozen=True)
class _Job:
    plan: object  # Plan, GeneralPlan or anything simulate takes
    params: SystemParams
    dists: tuple[Distribution, ...]
    seed: int
    sim_options: tuple  # (name, value) pairs for simulate


def run_chunk(job: _Job, start: int, stop: int) -> dict[str, np.ndarray]:
    """Runs start..stop-1 of a campaign (on a worker or here): the table's columns for those runs."""
    pl = job.plan
    opts = dict(job.sim_options)
    full = bool(opts.get("full_model"))
    th_in = np.asarray(pl.theta_in, dtype=float)
    th_fin = np.asarray(pl.theta_fin, dtype=float)
    q_in, q_fin = relative_angles(th_in), relative_angles(th_fin)
    n = stop - start
    sampled = np.full((n, len(job.dists)), np.nan)
    res_names = ("final_attitude_error",) + OFFSET_COLUMNS + ("final_joint_error", "peak_tracking_error") + \
        (_FULL_COLUMNS if full else ())
    res = np.full((n, len(res_names)), np.nan)
    steps = np.zeros(n, dtype=np.int64)
    status, code, reason = [], [], []
    has_angles = any(d.key in ANGLE_KEYS for d in job.dists)
    for r in range(n):
        x = draw(job.dists, job.seed, start + r)
        fields = true_params(job.params, job.dists, x)
        kw = dict(opts)
        if has_angles:  # the run starts at rest away from the plan's start: errors of theta0, q1, q2
            err = np.zeros(3)
            for d, xi in zip(job.dists, x):
                if d.key in ANGLE_KEYS:
                    err[ANGLE_KEYS.index(d.key)] = xi
            th0, q = th_in[0] + err[0], q_in + err[1:]
            kw["theta_start"] = np.array([th0, th0 + q[0], th0 + q[0] + q[1]])
            start_values = dict(zip(ANGLE_KEYS, (th0, q[0], q[1])))
        for i, d in enumerate(job.dists):
            if d.key in PARAM_FIELDS:
                g, k = PARAM_FIELDS[d.key]
                sampled[r, i] = fields[g][k]
            else:
                sampled[r, i] = start_values[d.key]
        try:
            sim = simulate(job.params, pl, true_params=SystemParams(**fields), **kw)
        except FfplanError as e:  # a non-physical sample (the core's validation) or a solver failure
            status.append("failed")
            code.append(str(e.code) if e.code is not None else "")
            reason.append(str(e))
            continue
        th_T = np.asarray(sim.theta[-1])
        dq = relative_angles(th_T) - q_fin
        vals = [sim.final_attitude_error, th_T[0] - th_fin[0], dq[0], dq[1], sim.final_joint_error,
                sim.max_tracking_error]
        if full:
            vals += [sim.final_attitude_error_full, sim.max_tracking_error_full]
        res[r] = vals
        steps[r] = sim.steps
        status.append("ok")
        code.append("")
        reason.append("")
    cols = {"run": np.arange(start, stop, dtype=np.int64), "status": np.array(status, dtype=str),
            "code": np.array(code, dtype=str), "reason": np.array(reason, dtype=str)}
    for i, d in enumerate(job.dists):
        cols[d.key] = sampled[:, i]
    for j, name in enumerate(res_names):
        cols[name] = res[:, j]
    cols["steps"] = steps
    return cols


# --- the result ------------------------------------------------------------------------------------------
class MonteCarloResult:
    """A finished campaign. ``table``: one row per run (pandas DataFrame); ``summary``: statistics of the errors.

    Table columns: run, status ('ok' or 'failed'), code and reason (the core's ErrorCode and message of a failed
    run, else ''), the sampled true value of every dispersed name (SI units; rad for the initial angles), then
    (rad, NaN for a failed run) final_attitude_error = |theta0(T) - theta0_fin|, the signed final_theta0_offset,
    final_q1_offset, final_q2_offset (q_j(T) - q_j_fin), final_joint_error = max_j |q_j(T) - q_j_fin|,
    peak_tracking_error = max over the n_out output times of max_j |q_j - q_j,plan| (Simulation.max_tracking_error),
    with full_model the full three-body model's final_attitude_error_full and peak_tracking_error_full, and the
    CVODE steps.
    """

    def __init__(self, table, nominal: dict, dists: tuple[Distribution, ...], seed: int, stats: dict):
        self.table = table
        self.nominal = nominal  #: the errors of the undispersed system (the plan's own integration error), rad
        self.dispersion = {d.key: tuple(d.spec()) for d in dists}
        self.seed = seed
        #: how it ran: mode ('serial' or 'dask'), workers (parallel slots), chunk_size, chunks_run, runs_resumed,
        #: compute_seconds (inside the chunks), wall_seconds (of the chunk phase), overhead (slot time outside the
        #: chunks per compute second: scheduling, transfers, the idle tail), seconds (the whole call)
        self.stats = stats

    @property
    def ok(self):
        return self.table[self.table["status"] == "ok"]

    @property
    def summary(self):
        """mean, sigma (ddof = 1), p99.7 (99.7th percentile) and max of each error (rad) over the runs that ran;
        ``.attrs``: n, n_ok, n_failed."""
        import pandas as pd

        ok = self.ok
        cols = [c for c in ERROR_COLUMNS + _FULL_COLUMNS if c in ok]
        rows = {}
        for c in cols:
            v = ok[c].to_numpy()
            rows[c] = {"mean": float(np.mean(v)) if len(v) else math.nan,
                       "sigma": float(np.std(v, ddof=1)) if len(v) > 1 else math.nan,
                       "p99.7": float(np.percentile(v, 99.7)) if len(v) else math.nan,
                       "max": float(np.max(v)) if len(v) else math.nan}
        s = pd.DataFrame.from_dict(rows, orient="index", columns=["mean", "sigma", "p99.7", "max"])
        s.attrs.update(n=len(self.table), n_ok=len(ok), n_failed=len(self.table) - len(ok))
        return s

    @property
    def influence(self):
        """Squared correlation R^2 of each signed final error (rows) with each dispersed name (columns), over the
        runs that ran: the share of the error's variance a linear fit in that name explains."""
        import pandas as pd

        ok, names = self.ok, list(self.dispersion)
        out = pd.DataFrame(0.0, index=list(OFFSET_COLUMNS), columns=names)
        for o in OFFSET_COLUMNS:
            y = ok[o].to_numpy()
            for nm in names:
                x = ok[nm].to_numpy()
                if len(x) > 2 and np.std(x) > 0 and np.std(y) > 0:
                    out.loc[o, nm] = float(np.corrcoef(x, y)[0, 1] ** 2)
        return out

    def most_influential(self, output: str = "final_theta0_offset") -> str | None:
        """The dispersed name with the largest R^2 for ``output`` (one of OFFSET_COLUMNS); None if none varies."""
        if output not in OFFSET_COLUMNS:
            raise ValueError(f"output must be one of {', '.join(OFFSET_COLUMNS)}, got {output!r}")
        row = self.influence.loc[output]
        return None if row.empty or row.max() <= 0 else str(row.idxmax())

    def write_table(self, path: str | Path, format: str | None = None) -> Path:
        """Writes the table: Parquet if pyarrow is available, else CSV (format: 'parquet', 'csv' or None: from the
        suffix of path, or for a folder the best available, as montecarlo.parquet / montecarlo.csv)."""
        from .figures import write_frame
        return write_frame(self.table, path, "montecarlo", format)

    def write_summary(self, path: str | Path) -> Path:
        """Writes summary.csv (or the given .csv path): the summary and the nominal errors."""
        path = Path(path)
        if path.suffix != ".csv":
            path = path / "summary.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        s = self.summary.copy()
        s.insert(0, "nominal", [self.nominal.get(c, math.nan) for c in s.index])
        s.to_csv(path, index_label="error_rad")
        return path

    def write_figures(self, folder: str | Path) -> list[Path]:
        """histograms.png (each error, deg, with its 99.7th percentile) and scatter.png (each signed final error
        against its most influential dispersed name). Needs matplotlib (ImportError otherwise)."""
        from .figures import montecarlo_figures
        return montecarlo_figures(self, Path(folder))

    def save(self, folder: str | Path, figures: bool = True) -> list[Path]:
        """The table, summary.csv and (figures=True) the PNGs in folder."""
        out = [self.write_table(folder), self.write_summary(folder)]
        if figures:
            out += self.write_figures(folder)
        return out

    def __repr__(self) -> str:
        s = self.summary
        return (f"MonteCarloResult({s.attrs['n']} runs, {s.attrs['n_failed']} failed, final_attitude_error mean "
                f"{s.loc['final_attitude_error', 'mean']:.3e} rad, p99.7 {s.loc['final_attitude_error', 'p99.7']:.3e})")


# --- the entry point -------------------------------------------------------------------------------------
def _positive_int(x, name: str, low: int = 1) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {x!r}")
    return int(x)


def _same_params(a: SystemParams, b: SystemParams) -> bool:
    return all(np.array_equal(getattr(a, g), getattr(b, g)) for g in ("m", "I", "l", "r"))


def monte_carlo(params: SystemParams, plan, n: int, dispersion: Mapping, seed: int = 0, client=None, *,
                out: str | Path | None = None, chunk_size: int | None = None, n_workers: int | None = None,
                progress: bool | None = None, n_out: int = 101, full_model: bool = False, rtol: float = 1e-10,
                atol: float = 1e-12, max_steps: int = 500000, torque_noise=None, torque_quantum=None,
                connect_timeout: float = 5.0) -> MonteCarloResult:
    """Simulates the feed-forward torques of ``plan`` (made for ``params``) on n dispersed systems.

    dispersion: name -> distribution (``ffplan.campaign.dispersion``): "m0".."r2" relative by default
    (("normal", sigma), ("uniform", half_width), a third entry "absolute" for SI units), "theta0_in", "q1_in",
    "q2_in" absolute (rad). Run i's sample comes from SeedSequence(seed, spawn_key=(i,)), so the table is
    bit-identical whatever the workers and chunking. Each run is ffplan.simulate(params, plan,
    true_params=<sampled>, n_out, full_model, rtol, atol, max_steps); a sampled system the core refuses
    (e.g. a negative mass in a normal tail) or a solver failure is a row with status 'failed', its code and reason.

    client: None (this process for tiny campaigns, else a LocalCluster sized to the machine), 'serial',
    'local', a scheduler address or a distributed.Client (used unchanged). out: a folder for resumable
    chunk files and the final table (finished chunks of the same campaign are not recomputed).
    progress: a tqdm bar (None: only on a terminal). torque_noise, torque_quantum: not in this build (ValueError).

    Bad input raises one ValueError before any work. Returns a MonteCarloResult (.table, .summary, ...).
    """
    t0 = time.perf_counter()
    _engine.require_pandas()
    if not isinstance(params, SystemParams):
        raise ValueError(f"params must be a SystemParams, got {type(params).__name__}")
    if not all(hasattr(plan, a) for a in ("params", "theta_in", "theta_fin", "T", "sample")):
        raise ValueError(f"plan must be what ffplan.plan returns (a Plan or GeneralPlan), got {type(plan).__name__}")
    if not _same_params(params, plan.params):
        raise ValueError("params must be the SystemParams the plan was made for (plan.params): the feed-forward "
                         "torques are the plan's; the dispersion describes the simulated systems")
    n = _positive_int(n, "n")
    seed = check_seed(seed)
    n_out = _positive_int(n_out, "n_out", 2)
    max_steps = _positive_int(max_steps, "max_steps")
    if chunk_size is not None:
        chunk_size = _positive_int(chunk_size, "chunk_size")
    for name, v in (("torque_noise", torque_noise), ("torque_quantum", torque_quantum)):
        if v is not None:
            raise ValueError(f"{name}: torque noise and quantisation need ffplan.simulate to perturb the commanded "
                             "torques, which this build cannot do yet (pending a torque-perturbation argument)")
    dists = parse_dispersion(dispersion, params)
    sim_options = (("rtol", float(rtol)), ("atol", float(atol)), ("n_out", n_out), ("full_model", bool(full_model)),
                   ("max_steps", max_steps))
    with _engine.Engine(client, n_workers, connect_timeout) as eng:  # connects to an address now (ValueError)
        return _run(params, plan, n, dists, seed, sim_options, eng, out, chunk_size, progress, t0)


def _run(params, plan, n, dists, seed, sim_options, eng, out, chunk_size, progress, t0) -> MonteCarloResult:
    # The nominal run: checks the options with the core (one ValueError) and times a simulation (best of 3).
    times = []
    for _ in range(3):
        tp = time.perf_counter()
        try:
            nom = simulate(params, plan, **dict(sim_options))
        except FfplanError as e:
            raise ValueError(f"the nominal simulation fails ({e}); check rtol, atol, max_steps") from None
        except TypeError as e:  # a plan type simulate does not take
            raise ValueError(f"plan: {e}") from None
        times.append(time.perf_counter() - tp)
    seconds_per_run = min(times)
    nominal = {"final_attitude_error": nom.final_attitude_error, "peak_tracking_error": nom.max_tracking_error,
               "final_joint_error": nom.final_joint_error}
    store = None
    if out is not None:
        store = _engine.Store(out, "montecarlo", _fingerprint(plan, params, dists, seed, sim_options))
    eng.open(n * seconds_per_run)  # where the runs go (from an upper bound of the work when resuming)
    job = _Job(plan if eng.serial else portable_plan(plan), params, dists, seed, sim_options)
    cols, stats = _engine.execute(run_chunk, job, n, engine=eng, seconds_per_run=seconds_per_run,
                                  chunk_size=chunk_size, store=store, progress=progress, desc="montecarlo")
    stats["seconds"] = time.perf_counter() - t0
    stats["seconds_per_run_nominal"] = seconds_per_run
    result = MonteCarloResult(_engine.require_pandas().DataFrame(cols), nominal, dists, seed, stats)
    if out is not None:
        result.write_table(out)
    return result


def _fingerprint(plan, params, dists, seed, sim_options) -> dict:
    """What makes two campaigns the same (n and chunking excluded: runs are keyed by their index)."""
    t = np.linspace(0.0, float(plan.T), 9)
    s = plan.sample(t)
    return {
        "ffplan": _core.__version__,
        "params": {g: [float(v) for v in getattr(params, g)] for g in ("m", "I", "l", "r")},
        "plan": {"type": type(plan).__name__, "T": float(plan.T), "theta_in": [float(v) for v in plan.theta_in],
                 "theta_fin": [float(v) for v in plan.theta_fin],
                 "tau_samples": [float(v).hex() for v in np.asarray(s["tau"]).ravel()]},
        "dispersion": {d.key: d.spec() for d in dists},
        "seed": seed,
        "simulate": dict(sim_options),
    }
