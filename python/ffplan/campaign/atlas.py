"""Reachability atlases: the exact reachable final attitudes over a grid of two design parameters.

Each cell is one ``ffplan.reachable_attitudes`` (exact, Eqs. 27, 31; the general-mount sets for r0 > 0) for the
same start configuration and goal joint angles, on a system whose two design parameters take the cell's values.
A design parameter is a SystemParams field ("m0", "I0", "r0", ...: its value) or a ratio "A/B" or "A/(B+C+...)"
of fields, set by changing A (e.g. "m0/(m1+m2)" = 5 sets m0 = 5 (m1 + m2); "l1/l2" = 2 sets l1 = 2 l2); x is set
before y.
"""
from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._core import FfplanError, SystemParams, reachable_attitudes
from ..analysis import PARAM_FIELDS
from . import engine as _engine
from .dispersion import fields_of

__all__ = ["atlas", "AtlasResult", "DesignAxis", "design_axis"]

_FIELD = r"[mIlr][012]"
_AXIS = re.compile(rf"^({_FIELD})(?:/(?:({_FIELD})|\(({_FIELD}(?:\+{_FIELD})+)\)))?$")


@dataclass(frozen=True)
class DesignAxis:
    """A design parameter and its grid values: sets ``field`` = value x (sum of ``per`` fields, or 1)."""

    name: str
    field: str
    per: tuple[str, ...]
    values: tuple[float, ...]

    def apply(self, fields: dict[str, np.ndarray], v: float) -> None:
        g, i = PARAM_FIELDS[self.field]
        scale = sum(fields[PARAM_FIELDS[p][0]][PARAM_FIELDS[p][1]] for p in self.per) if self.per else 1.0
        fields[g][i] = v * scale


def design_axis(name: str, values, which: str = "x") -> DesignAxis:
    """Parses a design parameter name and checks its values (finite numbers, at least one)."""
    if not isinstance(name, str):
        raise ValueError(f"{which}: the design parameter must be a name such as 'm0' or 'm0/(m1+m2)', got {name!r}")
    m = _AXIS.match(name.replace(" ", ""))
    if not m:
        raise ValueError(f"{which}: unknown design parameter {name!r} (a field m0..m2, I0..I2, l0..l2, r0..r2, or "
                         "a ratio such as 'l1/l2' or 'm0/(m1+m2)')")
    per = (m.group(2),) if m.group(2) else tuple(m.group(3).split("+")) if m.group(3) else ()
    if m.group(1) in per:
        raise ValueError(f"{which}: {name!r} sets {m.group(1)} from a sum that contains it")
    try:
        vals = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{which}: the values of {name!r} must be numbers, got {values!r}") from None
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        raise ValueError(f"{which}: the values of {name!r} must be one or more finite numbers, got {values!r}")
    return DesignAxis(name.replace(" ", ""), m.group(1), per, tuple(map(float, vals)))


@dataclass(frozen=True)
class _AtlasJob:
    params: SystemParams
    theta_in: tuple
    theta1_fin: float
    theta2_fin: float
    x: DesignAxis
    y: DesignAxis
    b4_bounds: tuple | None
    degree: int


def cell_params(job: _AtlasJob, ix: int, iy: int) -> dict[str, np.ndarray]:
    fields = fields_of(job.params)
    job.x.apply(fields, job.x.values[ix])
    job.y.apply(fields, job.y.values[iy])
    return fields


def run_cells(job: _AtlasJob, start: int, stop: int) -> dict[str, np.ndarray]:
    """Cells start..stop-1 (cell k: ix = k mod nx, iy = k div nx): the table's columns."""
    nx = len(job.x.values)
    n = stop - start
    num = {k: np.full(n, np.nan) for k in ("lo", "hi", "width", "bound_lo", "bound_hi")}
    status, code, reason = [], [], []
    ncomp = np.zeros(n, dtype=np.int64)
    th_in = np.array(job.theta_in)
    for r in range(n):
        iy, ix = divmod(start + r, nx)
        try:
            p = SystemParams(**cell_params(job, ix, iy))
            R = reachable_attitudes(p, th_in, job.theta1_fin, job.theta2_fin, b4_bounds=job.b4_bounds,
                                    degree=job.degree)
        except FfplanError as e:
            status.append("failed")
            code.append(str(e.code) if e.code is not None else "")
            reason.append(str(e))
            continue
        code.append("")
        if R is None:
            status.append("empty")
            reason.append("no final attitude is reachable")
            continue
        status.append("ok")
        reason.append("")
        num["lo"][r], num["hi"][r] = R.lo, R.hi
        num["width"][r] = R.hi - R.lo
        if hasattr(R, "bound_lo"):  # CM mount: the one-segment physical bound
            num["bound_lo"][r], num["bound_hi"][r] = R.bound_lo, R.bound_hi
            ncomp[r] = 1
        else:
            ncomp[r] = len(R.intervals)
    k = np.arange(start, stop, dtype=np.int64)
    cols = {"run": k, "ix": k % nx, "iy": k // nx,
            "x": np.array([job.x.values[i] for i in k % nx]), "y": np.array([job.y.values[i] for i in k // nx]),
            "status": np.array(status, dtype=str), "code": np.array(code, dtype=str),
            "reason": np.array(reason, dtype=str)}
    cols.update(num)
    cols["components"] = ncomp
    return cols


class AtlasResult:
    """An atlas. ``table``: one row per cell: ix, iy, x, y (the design values), status ('ok', 'empty': nothing
    reachable, 'failed': the core refused the cell's system, with code and reason), lo, hi, width = hi - lo of the
    reachable theta0_fin (rad; for r0 > 0 the widest checked component, of ``components``),
    bound_lo, bound_hi (CM mount: the one-segment physical bound, rad)."""

    def __init__(self, table, x: DesignAxis, y: DesignAxis, degree: int, stats: dict):
        self.table = table
        self.x_name, self.y_name = x.name, y.name
        self.x_values, self.y_values = np.array(x.values), np.array(y.values)
        self.degree = degree
        self.stats = stats

    def grid(self, column: str = "width") -> np.ndarray:
        """A column as an array of shape (len(y_values), len(x_values))."""
        z = np.full((len(self.y_values), len(self.x_values)), np.nan)
        z[self.table["iy"].to_numpy(), self.table["ix"].to_numpy()] = self.table[column].to_numpy()
        return z

    def write_table(self, path: str | Path, format: str | None = None) -> Path:
        """Parquet if pyarrow is available, else CSV (as for MonteCarloResult.write_table; atlas.parquet/.csv)."""
        from .figures import write_frame
        return write_frame(self.table.rename(columns={"x": self.x_name, "y": self.y_name}), path, "atlas", format)

    def write_figures(self, folder: str | Path) -> list[Path]:
        """atlas.png: heat maps of lo, hi and width (deg) over the grid. Needs matplotlib (ImportError otherwise)."""
        from .figures import atlas_figure
        return [atlas_figure(self, Path(folder))]

    def save(self, folder: str | Path, figures: bool = True) -> list[Path]:
        """The table and (figures=True) atlas.png in folder."""
        return [self.write_table(folder)] + (self.write_figures(folder) if figures else [])

    def __repr__(self) -> str:
        st = self.table["status"]
        return (f"AtlasResult({self.x_name} x {self.y_name}: {len(self.x_values)} x {len(self.y_values)} cells, "
                f"{int((st == 'ok').sum())} ok, {int((st == 'empty').sum())} empty, {int((st == 'failed').sum())} failed)")


def _angle(x, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) or not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number (rad), got {x!r}")
    return float(x)


def atlas(params: SystemParams, theta_in, theta1_fin: float, theta2_fin: float, x: tuple, y: tuple, *,
          b4_bounds=(-100.0, 100.0), degree: int = 4, client=None, out: str | Path | None = None,
          chunk_size: int | None = None, n_workers: int | None = None, progress: bool | None = None,
          connect_timeout: float = 5.0) -> AtlasResult:
    """Exact reachable final attitudes over a grid of two design parameters.

    x, y: (name, values), e.g. ("m0/(m1+m2)", np.linspace(2, 20, 10)) and ("l1/l2", [0.5, 1, 2]) (see the module
    docstring). For every cell, ``reachable_attitudes(params', theta_in, theta1_fin, theta2_fin, b4_bounds,
    degree)`` on the system params' with the cell's values (angles in rad). client, out, chunk_size, n_workers,
    progress: as for monte_carlo. A design value that alone makes a parameter non-physical is one ValueError before
    any work; a cell whose combination the core refuses is a 'failed' row. Returns an AtlasResult.
    """
    t0 = time.perf_counter()
    pd = _engine.require_pandas()
    if not isinstance(params, SystemParams):
        raise ValueError(f"params must be a SystemParams, got {type(params).__name__}")
    try:
        th_in = np.asarray(theta_in, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"theta_in must be 3 angles (rad), got {theta_in!r}") from None
    if th_in.shape != (3,) or not np.all(np.isfinite(th_in)):
        raise ValueError(f"theta_in must be 3 finite angles (rad), got {theta_in!r}")
    t1, t2 = _angle(theta1_fin, "theta1_fin"), _angle(theta2_fin, "theta2_fin")
    axes = []
    for which, spec in (("x", x), ("y", y)):
        if isinstance(spec, str) or not isinstance(spec, (tuple, list)) or len(spec) != 2:
            raise ValueError(f"{which} must be (name, values), e.g. ('l1/l2', [0.5, 1, 2]); got {spec!r}")
        axes.append(design_axis(spec[0], spec[1], which))
    ax, ay = axes
    if ax.field == ay.field:
        raise ValueError(f"x ({ax.name}) and y ({ay.name}) both set {ax.field}")
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)):
        raise ValueError(f"degree must be an integer 4..11, got {degree!r}")
    bounds = None if b4_bounds is None else tuple(map(float, b4_bounds))
    job = _AtlasJob(params, tuple(map(float, th_in)), t1, t2, ax, ay, bounds, int(degree))
    for which, axis in (("x", ax), ("y", ay)):  # each value alone on the nominal system: the core's validation
        for v in axis.values:
            fields = fields_of(params)
            axis.apply(fields, v)
            try:
                SystemParams(**fields)
            except FfplanError as e:
                raise ValueError(f"{which}: {axis.name} = {v:g} makes {axis.field} non-physical: {e}") from None
    n = len(ax.values) * len(ay.values)
    with _engine.Engine(client, n_workers, connect_timeout) as eng:
        tp = time.perf_counter()
        try:  # on the nominal system: the core checks theta_in, the goal, degree and b4_bounds, and times a cell
            reachable_attitudes(params, th_in, t1, t2, b4_bounds=bounds, degree=int(degree))
        except FfplanError as e:
            raise ValueError(f"atlas: {e}") from None
        seconds = time.perf_counter() - tp
        store = None
        if out is not None:
            store = _engine.Store(out, "atlas", {
                "params": {g: [float(v) for v in getattr(params, g)] for g in ("m", "I", "l", "r")},
                "theta_in": list(job.theta_in), "theta1_fin": t1, "theta2_fin": t2,
                "x": [ax.name, list(ax.values)], "y": [ay.name, list(ay.values)],
                "b4_bounds": list(bounds) if bounds else None, "degree": int(degree)})
        cols, stats = _engine.execute(run_cells, job, n, engine=eng, seconds_per_run=seconds, chunk_size=chunk_size,
                                      store=store, progress=progress, desc="atlas")
    stats["seconds"] = time.perf_counter() - t0
    result = AtlasResult(pd.DataFrame(cols), ax, ay, int(degree), stats)
    if out is not None:
        result.write_table(out)
    return result
