"""What every command shares: exit codes by error category, the planner call, safe output files, progress bars and
the check for the optional plotting packages."""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

from .. import _core
from ..config import Maneuver, load_config, paper_example

EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, EXIT_UNPLANNABLE = 0, 1, 2, 3
EXIT_INTERRUPTED = 130

#: exit code of each error category of the core (ffplan.ErrorCategory); a Numerical failure while planning is 3
EXIT_BY_CATEGORY = {"Input": EXIT_USAGE, "Infeasible": EXIT_UNPLANNABLE, "Numerical": EXIT_RUNTIME,
                    "Interrupted": EXIT_INTERRUPTED}

PLOT_INSTALL = "pip install 'ffplan[plot]'"


class Fail(Exception):
    """A failure the command line reports as one ``error:`` line and an exit code.

    ``error_code`` is the core's ErrorCode name (or None) and ``category`` "Input", "Infeasible", "Numerical",
    "Usage" or "Output"; both go into the JSON error object of --json.
    """

    def __init__(self, msg: str, exit_code: int, *, error_code: str | None = None, category: str | None = None):
        super().__init__(msg)
        self.exit_code = exit_code
        self.error_code = error_code
        self.category = category or {EXIT_USAGE: "Usage", EXIT_RUNTIME: "Output"}.get(exit_code, "Usage")


def category(e: _core.FfplanError) -> str:
    """The error category of a core error: "Input", "Infeasible", "Numerical" or "Interrupted" (``e.category``; for
    an error raised without one, the category of its code in ``ffplan.ERROR_CATEGORIES``)."""
    cat = e.category if e.category is not None else _core.ERROR_CATEGORIES.get(str(e.code))
    return "Numerical" if cat is None else str(cat)


def core_failure(m: Maneuver | None, e: _core.FfplanError, doing: str = "planning") -> Fail:
    """A core error as a Fail with the exit code of its category: Input 2; Infeasible 3; Numerical 3 while planning
    (no plan was found) and 1 elsewhere (a check or simulation failed). The message names the file's field and
    value when the core names one (``e.field``), e.g. ``my.toml: [params] l[2] = 0: ...``."""
    cat = category(e)
    code = str(e.code)
    src = f"{m.source}: " if m is not None else ""
    where = m.describe_field(getattr(e, "field", None)) if m is not None else None
    planning = doing == "planning"
    if where is not None:
        msg = f"{src}{where}: {e}"
    elif cat == "Input":
        msg = f"{src}bad value ({code}): {e}"
    elif cat == "Infeasible" or planning:
        msg = f"{src}cannot plan this goal ({code}): {e}"
    else:
        msg = f"{src}{doing} failed ({code}): {e}"
    exit_code = EXIT_UNPLANNABLE if planning and cat == "Numerical" else EXIT_BY_CATEGORY.get(cat, EXIT_RUNTIME)
    return Fail(msg, exit_code, error_code=code, category=cat)


def plan_maneuver(m: Maneuver):
    """The plan of a maneuver (the core's front door: method auto / analytic / numeric; with [limits] and no T the
    shortest quintic within them, with T a check of T against them); Fail on refusal."""
    try:
        return _front_door(m, m.T, m.limits)
    except _core.FfplanError as e:
        f = core_failure(m, e)
        if f.error_code == "JointRangeViolated":
            raise Fail(f"{f}; {_range_violation(m)}", f.exit_code, error_code=f.error_code,
                       category=f.category) from None
        if f.error_code == "DurationInvalid" and m.limits is not None and m.T is not None:
            try:
                shortest = _front_door(m, None, m.limits).T
            except _core.FfplanError:
                raise f from None
            raise Fail(f"{m.source}: [timing] T_s = {m.T:g} is shorter than the shortest quintic within [limits], "
                       f"{shortest:.6g} s (omit T_s for it)", f.exit_code, error_code=f.error_code,
                       category=f.category) from None
        raise f from None


def _front_door(m: Maneuver, T, limits):
    kw = {"min_margin": m.min_margin, "limits": limits}
    if m.method == "numeric":
        return _core.plan(m.params, m.theta_in, m.theta_fin, T, method="numeric", **kw)
    return _core.plan(m.params, m.theta_in, m.theta_fin, T, m.b4, method=m.method, **kw)


def _range_violation(m: Maneuver) -> str:
    """Where the path leaves a joint range (the front door says which joint only): the core's minimum_duration on
    the path without limits gives the joint, time and value for a CM plan; for a general-mount plan the worst of
    1 kHz samples. Times are those of the path at T_s (at 10 s without T_s: ranges do not depend on the timing)."""
    T = 10.0 if m.T is None else m.T
    note = "" if m.T is not None else " (times of the path at T = 10 s; joint ranges do not depend on the timing)"
    try:
        pl = _front_door(m, T, None)
        if isinstance(pl, _core.Plan):
            _core.minimum_duration(pl, m.limits)
            return "where: not found again" + note
    except _core.FfplanError as e:
        msg = str(e)
        return (msg[msg.index("; q") + 2:] if "; q" in msg else msg) + note
    import numpy as np

    tr = pl.sample(np.linspace(0.0, T, int(1000 * T) + 1))
    worst = None
    for j, r in enumerate(m.limits.q_range or ()):
        if r is None:
            continue
        over = np.maximum(tr.q[:, j] - r[1], r[0] - tr.q[:, j])
        k = int(np.argmax(over))
        if over[k] > 0 and (worst is None or over[k] > worst[0]):
            worst = (over[k], j, k, r[1] if tr.q[k, j] > r[1] else r[0])
    if worst is None:
        return "where: not found on 1 kHz samples" + note
    _, j, k, b = worst
    return (f"q{j + 1} = {np.degrees(tr.q[k, j]):.4g} deg at t = {tr.t[k]:.4g} s (1 kHz samples) is beyond its bound "
            f"{np.degrees(b):.4g} deg" + note)


def maneuver(args) -> tuple[Maneuver, str]:
    """The maneuver of --config, or the paper's example without it; and a title for the report."""
    if getattr(args, "config", None) is None:
        return paper_example(), "paper example (Section IV, Table 1)"
    return load_config(args.config), f"maneuver {args.config}"


def prepare_outputs(args) -> "OutputDir":
    """Before any work: the --out folder checked (not a file) and, unless --no-figures, the plotting packages."""
    out = OutputDir(args.out)
    out.check()
    if not args.no_figures:
        require_plotting()
    return out


def require_plotting() -> None:
    """Fail (exit 2, one line saying what to install) when matplotlib or pillow is missing."""
    missing = []
    for module, package in (("matplotlib", "matplotlib"), ("PIL", "pillow")):
        try:
            __import__(module)
        except ImportError:
            missing.append(package)
    if missing:
        raise Fail(f"figures need {' and '.join(missing)}, which {'is' if len(missing) == 1 else 'are'} not installed: "
                   f"{PLOT_INSTALL} (or pass --no-figures)", EXIT_USAGE, category="Usage")


def progress(total: int, desc: str):
    """A tqdm progress bar on stderr, shown only when stderr is a terminal (a no-op object otherwise)."""
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm missing: no bar
        return _NoBar()
    return tqdm(total=total, desc=desc, file=sys.stderr, disable=not sys.stderr.isatty(), leave=False,
                dynamic_ncols=True)


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class OutputDir:
    """The --out folder: every file is written to a temporary file in the folder and renamed over its name
    (os.replace), so a reader never sees half a file and a symbolic link at the name is refused, never followed.
    Files that existed before are listed by ``report_replaced`` on stderr."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.written: list[Path] = []
        self.replaced: list[Path] = []

    def check(self) -> None:
        """Fail early (exit 2) when --out names something that is not a folder."""
        p = self.path
        if p.is_symlink() and not p.exists():
            raise Fail(f"--out {p}: is a dangling symbolic link, not a folder", EXIT_USAGE)
        if p.exists() and not p.is_dir():
            raise Fail(f"--out {p}: is a file, not a folder", EXIT_USAGE)

    def _mkdir(self) -> None:
        self.check()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise Fail(f"cannot write to {self.path}: {e.strerror or e}", EXIT_RUNTIME) from None

    def write(self, name: str, produce: Callable[[Path], None]) -> Path:
        """Writes file ``name`` with produce(temporary path) (the temporary name ends like ``name``)."""
        self._mkdir()
        dest = self.path / name
        if dest.is_symlink():
            raise Fail(f"{dest}: is a symbolic link; ffplan does not write through links (remove it or choose "
                       "another --out)", EXIT_USAGE)
        if dest.exists() and not dest.is_file():
            raise Fail(f"{dest}: exists and is not a regular file", EXIT_USAGE)
        existed = dest.exists()
        try:
            fd, tmp = tempfile.mkstemp(dir=self.path, prefix=f".{name}.", suffix=Path(name).suffix)
        except OSError as e:
            raise Fail(f"cannot write to {self.path}: {e.strerror or e}", EXIT_RUNTIME) from None
        os.close(fd)
        tmp_path = Path(tmp)
        try:
            produce(tmp_path)
            os.chmod(tmp_path, 0o666 & ~_umask())
            os.replace(tmp_path, dest)
        except OSError as e:
            raise Fail(f"cannot write {dest}: {e.strerror or e}", EXIT_RUNTIME) from None
        finally:
            if tmp_path.exists():
                tmp_path.unlink()
        if existed:
            self.replaced.append(dest)
        self.written.append(dest)
        return dest

    def write_text(self, name: str, text: str) -> Path:
        return self.write(name, lambda p: p.write_text(text, encoding="utf-8", newline=""))

    def save_figure(self, name: str, fig, dpi: int) -> Path:
        import matplotlib.pyplot as plt

        try:
            return self.write(name, lambda p: fig.savefig(p, dpi=dpi))
        finally:
            plt.close(fig)

    def report_replaced(self) -> None:
        if self.replaced:
            names = ", ".join(p.name for p in self.replaced)
            print(f"note: replaced {len(self.replaced)} existing file{'s' if len(self.replaced) > 1 else ''} in "
                  f"{self.path}/: {names}", file=sys.stderr)
