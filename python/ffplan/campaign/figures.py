"""Tables and PNGs of campaigns (pandas; pyarrow and matplotlib optional). Angles drawn in degrees."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["write_frame", "has_parquet", "montecarlo_figures", "atlas_figure"]


def has_parquet() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def write_frame(df, path, stem: str, format: str | None = None) -> Path:
    """df as Parquet (needs pyarrow) or CSV (floats written to round-trip exactly). path: a file or a folder."""
    path = Path(path)
    if format not in (None, "parquet", "csv"):
        raise ValueError(f"format must be 'parquet', 'csv' or None, got {format!r}")
    if format is None and path.suffix in (".parquet", ".csv"):
        format = path.suffix[1:]
    if format is None:
        format = "parquet" if has_parquet() else "csv"
    if path.suffix not in (".parquet", ".csv"):
        path = path / f"{stem}.{format}"
    if format == "parquet" and not has_parquet():
        raise ImportError("writing Parquet needs pyarrow (pip install pyarrow); write .csv instead")
    path.parent.mkdir(parents=True, exist_ok=True)
    if format == "parquet":
        df.to_parquet(path, index=False)
    else:
        df.to_csv(path, index=False, float_format="%.17g")
    return path


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise ImportError("the campaign figures need matplotlib (pip install matplotlib); the tables do not") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


_LABELS = {
    "final_attitude_error": "final attitude error |theta0(T) - theta0_fin|",
    "final_joint_error": "final joint error max_j |q_j(T) - q_j_fin|",
    "peak_tracking_error": "peak joint tracking error",
    "final_attitude_error_full": "final attitude error, full model",
    "peak_tracking_error_full": "peak tracking error, full model",
    "final_theta0_offset": "theta0(T) - theta0_fin",
    "final_q1_offset": "q1(T) - q1_fin",
    "final_q2_offset": "q2(T) - q2_fin",
}
_ANGLE_NAMES = ("theta0_in", "q1_in", "q2_in")


_UNITS = {"m": "kg", "I": "kg m^2", "l": "m", "r": "m"}


def _design_label(name: str) -> str:
    """A field with its unit (m0 (kg)); a ratio as it is."""
    return name if "/" in name else f"{name} ({_UNITS[name[0]]})"


def _param_axis(name: str, values: np.ndarray) -> tuple[np.ndarray, str]:
    if name in _ANGLE_NAMES:
        return np.rad2deg(values), f"{name} (deg)"
    return values, _design_label(name)


def montecarlo_figures(result, folder: Path) -> list[Path]:
    plt = _pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    ok, summary = result.ok, result.summary
    n_failed = summary.attrs["n_failed"]
    cols = list(summary.index)
    fig, axes = plt.subplots(1, len(cols), figsize=(4.2 * len(cols), 3.6), squeeze=False)
    for ax, c in zip(axes[0], cols):
        v = np.rad2deg(ok[c].to_numpy())
        ax.hist(v, bins=max(10, min(60, int(np.sqrt(len(v))) + 1)), color="tab:blue", alpha=0.8)
        p = np.rad2deg(summary.loc[c, "p99.7"])
        ax.axvline(p, color="tab:red", lw=1.2, label=f"99.7 %: {p:.3g} deg")
        ax.set_xlabel(f"{_LABELS.get(c, c)} (deg)", fontsize=8)
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
    fig.suptitle(f"Monte Carlo: {summary.attrs['n']} runs ({n_failed} failed), seed {result.seed}; dispersed: "
                 f"{', '.join(result.dispersion) or 'nothing'}", fontsize=9)
    fig.tight_layout()
    hist = folder / "histograms.png"
    fig.savefig(hist, dpi=110)
    plt.close(fig)

    infl = result.influence
    fig, axes = plt.subplots(1, len(infl.index), figsize=(4.2 * len(infl.index), 3.6), squeeze=False)
    for ax, o in zip(axes[0], infl.index):
        name = result.most_influential(o)
        y = np.rad2deg(ok[o].to_numpy())
        if name is None:
            ax.text(0.5, 0.5, "nothing dispersed varies", ha="center", va="center", transform=ax.transAxes)
        else:
            x, xl = _param_axis(name, ok[name].to_numpy())
            ax.scatter(x, y, s=6, alpha=0.6)
            ax.set_xlabel(xl)
            ax.set_title(f"most influential: {name} (R^2 = {infl.loc[o, name]:.2f})", fontsize=9)
        ax.set_ylabel(f"{_LABELS[o]} (deg)", fontsize=8)
    fig.tight_layout()
    sc = folder / "scatter.png"
    fig.savefig(sc, dpi=110)
    plt.close(fig)
    return [hist, sc]


def atlas_figure(result, folder: Path) -> Path:
    plt = _pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    t = result.table
    xs, ys = result.x_values, result.y_values
    shape = (len(ys), len(xs))  # rows: y, columns: x
    panels = [("lo", "lowest reachable theta0_fin"), ("hi", "highest reachable theta0_fin"),
              ("width", "width of the reachable interval")]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), squeeze=False)
    for ax, (c, title) in zip(axes[0], panels):
        z = np.full(shape, np.nan)
        z[t["iy"].to_numpy(), t["ix"].to_numpy()] = np.rad2deg(t[c].to_numpy())
        cmap = plt.get_cmap("viridis").with_extremes(bad="lightgrey")
        im = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(z), cmap=cmap, shading="flat")
        fig.colorbar(im, ax=ax, label="deg")
        ax.set_xlabel(_design_label(result.x_name))
        ax.set_ylabel(_design_label(result.y_name))
        ax.set_title(title, fontsize=9)
    n_empty = int((t["status"] == "empty").sum())
    n_failed = int((t["status"] == "failed").sum())
    fig.suptitle(f"Reachable final attitudes (ffplan.reachable_attitudes), degree {result.degree}: {len(t)} cells, "
                 f"{n_empty} with none reachable, {n_failed} failed (grey)", fontsize=10)
    fig.tight_layout()
    path = folder / "atlas.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _edges(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else np.array([v[0] * 0.95, v[0] * 1.05])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
