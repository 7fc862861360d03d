"""The campaign engine: chunks of runs on Dask (or in this process), resumable from an output folder.

A campaign is n independent runs 0..n-1; run i depends only on (the job, i), never on the chunk it is in or the
worker that ran it, so the table is bit-identical whatever the number of workers or the chunking. Chunks:

- ``client=None``: a ``distributed.LocalCluster`` with one single-threaded worker process per core (closed at the
  end) when the time it saves (the estimated compute x (1 - 1 / cores)) exceeds its start-up,
  CLUSTER_START_SECONDS; else (a short campaign, one core, or no distributed package) this process;
- ``"serial"`` / ``"local"``: force either; a ``distributed.Client``: its cluster, unchanged (not closed);
- a scheduler address (``"tcp://host:8786"``): a client connected to it within ``connect_timeout`` seconds,
  else one ValueError before any work.

Chunk size (``chunk_size=None``): enough runs for TARGET_CHUNK_SECONDS of compute (the measured time of one run),
so the scheduler's per-task cost (a few ms, see BENCHMARKS.md) stays far below 10 %, and on a big cluster long
enough that the workers together start at most MAX_TASKS_PER_SECOND tasks a second; at most n / (4 x workers), so
every worker gets several chunks and a lost worker costs little. A worker that dies loses nothing: Dask recomputes
its chunks on the others (each a pure function of its run range).

Output folder (``out=``): ``campaign.json`` (what the campaign is: its fingerprint) and ``chunks/runs-A-B.npz``
written (atomically) by this process as chunks finish; a later call with the same fingerprint loads the finished
chunks and computes only the missing runs (whatever n or chunk size the first call used). A folder holding another
campaign is refused.
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

__all__ = ["Engine", "Store", "plan_chunks", "concat"]

CLUSTER_START_SECONDS = 2.0  # a LocalCluster's start-up here (BENCHMARKS.md)
TARGET_CHUNK_SECONDS = 0.5
MAX_TASKS_PER_SECOND = 200.0
CHUNKS_PER_WORKER = 4
Columns = dict  # column name -> 1-D numpy array, one entry per run

_CHUNK_FILE = re.compile(r"^runs-(\d{9})-(\d{9})\.npz$")


def require_pandas():
    """pandas, or an ImportError that says how to get it (before any work)."""
    try:
        import pandas
    except ImportError:
        raise ImportError("ffplan.campaign needs pandas for its tables: pip install 'ffplan[campaign]'") from None
    return pandas


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


class Engine:
    """Where the chunks run. Use as a context manager; ``open`` decides and connects (ValueError if it cannot)."""

    def __init__(self, client=None, n_workers: int | None = None, connect_timeout: float = 5.0):
        if n_workers is not None and (isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1):
            raise ValueError(f"n_workers must be an integer >= 1, got {n_workers!r}")
        if isinstance(connect_timeout, bool) or not isinstance(connect_timeout, (int, float)) or \
                not math.isfinite(connect_timeout) or connect_timeout <= 0:
            raise ValueError(f"connect_timeout must be a number of seconds > 0, got {connect_timeout!r}")
        self.client = None
        self._owned = []  # what we started or connected, closed by close()
        self.n_workers = n_workers
        self.mode = None
        if isinstance(client, str):
            if client in ("serial", "local"):
                self.mode = client
            elif not re.match(r"^[a-z+]+://", client) and ":" not in client:
                raise ValueError(f"client must be None, 'serial', 'local', a scheduler address such as "
                                 f"'tcp://host:8786' or a distributed.Client; got {client!r}")
            else:
                self.mode = "address"
        elif client is None:
            self.mode = "auto"
        else:
            try:
                from distributed import Client
            except ImportError:
                Client = None
            if Client is None or not isinstance(client, Client):
                raise ValueError(f"client must be None, 'serial', 'local', a scheduler address or a "
                                 f"distributed.Client; got {type(client).__name__}")
            self.mode = "client"
            self.client = client
        if self.mode == "address":  # connect now: an unreachable address is bad input, refused before any work
            self.client = self._connect(client, connect_timeout)

    @staticmethod
    def _distributed():
        try:
            import distributed
        except ImportError:
            raise ValueError("running on a cluster needs the 'distributed' package (pip install 'ffplan[campaign]' "
                             "or dask distributed); client='serial' runs in this process") from None
        return distributed

    def _connect(self, address: str, timeout: float):
        distributed = self._distributed()
        try:
            c = distributed.Client(address, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as e:
            raise ValueError(f"scheduler {address!r}: cannot connect within {timeout:g} s ({e})") from None
        self._owned.append(c)
        return c

    def workers(self) -> int:
        """Parallel slots the chunks can use (threads over all workers; 1 in this process)."""
        if self.client is None:
            return (self.n_workers or _cores()) if self.mode == "local" else 1
        return max(1, sum(self.client.nthreads().values()))

    def open(self, estimated_seconds: float) -> None:
        """Decides 'auto' (this process for tiny campaigns) and starts the local cluster if needed."""
        if self.mode == "auto":  # a cluster when the time it saves beats its start-up (and distributed is there)
            cores = self.n_workers or _cores()
            saves = estimated_seconds * (1.0 - 1.0 / cores)
            big = saves > CLUSTER_START_SECONDS and importlib.util.find_spec("distributed") is not None
            self.mode = "local" if big else "serial"
        if self.mode == "local" and self.client is None:
            distributed = self._distributed()
            import logging
            cluster = distributed.LocalCluster(n_workers=self.n_workers or _cores(), threads_per_worker=1,
                                               processes=True, dashboard_address=":0", silence_logs=logging.ERROR)
            self._owned.append(cluster)
            self.client = distributed.Client(cluster)
            self._owned.insert(0, self.client)

    @property
    def serial(self) -> bool:
        return self.client is None

    def run(self, fn: Callable, job, ranges: list[tuple[int, int]]) -> Iterator[tuple[int, int, Columns, float]]:
        """fn(job, a, b) for every range, yielding (a, b, columns, compute seconds) as chunks finish."""
        if self.serial:
            for a, b in ranges:
                yield (a, b, *timed(fn, job, a, b))
            return
        from distributed import as_completed
        futures = {self.client.submit(timed, fn, job, a, b, pure=False): (a, b) for a, b in ranges}
        try:
            for fut in as_completed(futures):
                a, b = futures[fut]
                yield (a, b, *fut.result())
        finally:
            self.client.cancel(list(futures))

    def close(self) -> None:
        for obj in self._owned:
            try:
                obj.close()
            except Exception:  # pragma: no cover - closing a broken cluster is best effort
                pass
        self._owned.clear()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def timed(fn: Callable, job, a: int, b: int) -> tuple[Columns, float]:
    """fn(job, a, b) and the seconds it took where it ran (for the overhead figure; never in the table)."""
    t = time.perf_counter()
    cols = fn(job, a, b)
    return cols, time.perf_counter() - t


def plan_chunks(missing: list[tuple[int, int]], chunk_size: int) -> list[tuple[int, int]]:
    """Splits the missing run ranges into chunks of at most chunk_size runs."""
    out = []
    for a, b in missing:
        for s in range(a, b, chunk_size):
            out.append((s, min(b, s + chunk_size)))
    return out


def auto_chunk_size(n: int, seconds_per_run: float, workers: int) -> int:
    # long enough that the per-task cost is small, and that all workers together ask the scheduler for at most
    # MAX_TASKS_PER_SECOND tasks (it handles a few thousand a second)
    target = max(TARGET_CHUNK_SECONDS, workers / MAX_TASKS_PER_SECOND)
    by_time = math.ceil(target / max(seconds_per_run, 1e-9))
    by_balance = math.ceil(n / (CHUNKS_PER_WORKER * max(1, workers)))
    return max(1, min(by_time, by_balance))


def concat(chunks: list[tuple[int, int, Columns]], n: int) -> Columns:
    """The chunks' columns in run order, runs 0..n-1 (each exactly once)."""
    chunks = sorted(chunks, key=lambda c: c[0])
    cols = {}
    for k in chunks[0][2]:  # strings as objects: a fixed-width '<U' column would be as wide as its longest reason
        parts = [c[2][k].astype(object) if c[2][k].dtype.kind == "U" else c[2][k] for c in chunks]
        cols[k] = np.concatenate(parts)
    runs = cols["run"]
    if len(runs) != n or not np.array_equal(runs, np.arange(n)):
        raise RuntimeError(f"internal error: the chunks cover {len(runs)} runs, not 0..{n - 1} once each")
    return cols


class Store:
    """The output folder of a resumable campaign (see the module docstring)."""

    def __init__(self, folder: str | os.PathLike, kind: str, fingerprint: dict):
        self.folder = Path(folder)
        self.chunk_dir = self.folder / "chunks"
        self.fingerprint = json.loads(json.dumps({"kind": kind, **fingerprint}, sort_keys=True))
        meta = self.folder / "campaign.json"
        if self.folder.exists() and not self.folder.is_dir():
            raise ValueError(f"out: {self.folder} exists and is not a folder")
        if meta.exists():
            try:
                old = json.loads(meta.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise ValueError(f"out: {meta} is not a campaign file ({e}); choose another folder") from None
            if old != self.fingerprint:
                diff = sorted(k for k in set(old) | set(self.fingerprint) if old.get(k) != self.fingerprint.get(k))
                raise ValueError(f"out: {self.folder} holds another campaign (differs in {', '.join(diff)}); "
                                 "choose another folder or delete it")
        else:
            try:
                self.chunk_dir.mkdir(parents=True, exist_ok=True)
                _atomic_write(meta, json.dumps(self.fingerprint, indent=1, sort_keys=True).encode())
            except OSError as e:
                raise ValueError(f"out: cannot write to {self.folder}: {e.strerror or e}") from None
        self.chunk_dir.mkdir(parents=True, exist_ok=True)

    def load(self, n: int) -> list[tuple[int, int, Columns]]:
        """Finished chunks, cut to runs < n, without overlaps (a chunk inside one already taken is skipped)."""
        found = []
        for f in self.chunk_dir.iterdir():
            m = _CHUNK_FILE.match(f.name)
            if m:
                found.append((int(m.group(1)), int(m.group(2)), f))
        out, covered = [], np.zeros(n, dtype=bool)
        for a, b, f in sorted(found):
            b_n = min(b, n)
            if a >= b_n or covered[a:b_n].any():
                continue
            with np.load(f, allow_pickle=False) as z:
                cols = {k: z[k][: b_n - a] for k in z.files}
            out.append((a, b_n, cols))
            covered[a:b_n] = True
        return out

    def save(self, a: int, b: int, cols: Columns) -> None:
        path = self.chunk_dir / f"runs-{a:09d}-{b:09d}.npz"
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, **cols)
        os.replace(tmp, path)


def missing_ranges(done: list[tuple[int, int, Columns]], n: int) -> list[tuple[int, int]]:
    covered = np.zeros(n, dtype=bool)
    for a, b, _ in done:
        covered[a:b] = True
    out, i = [], 0
    while i < n:
        if covered[i]:
            i += 1
            continue
        j = i
        while j < n and not covered[j]:
            j += 1
        out.append((i, j))
        i = j
    return out


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def progress_bar(total: int, initial: int, enabled: bool | None, desc: str):
    """A tqdm bar on stderr when it is a terminal (enabled=None), or a no-op object."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if enabled:
        try:
            from tqdm import tqdm
            return tqdm(total=total, initial=initial, unit="run", desc=desc, file=sys.stderr, dynamic_ncols=True)
        except ImportError:
            pass

    class _Null:
        def update(self, k):
            pass

        def close(self):
            pass

    return _Null()


def execute(fn: Callable, job, n: int, *, engine: Engine, seconds_per_run: float, chunk_size: int | None,
            store: Store | None, progress: bool | None, desc: str) -> tuple[Columns, dict]:
    """Runs the missing chunks of a campaign; returns (columns in run order, engine statistics)."""
    done = store.load(n) if store is not None else []
    missing = missing_ranges(done, n)
    todo = sum(b - a for a, b in missing)
    engine.open(todo * seconds_per_run)
    if chunk_size is None:
        chunk_size = auto_chunk_size(todo or 1, seconds_per_run, engine.workers())
    ranges = plan_chunks(missing, chunk_size)
    bar = progress_bar(n, n - todo, progress, desc)
    compute = 0.0
    t0 = time.perf_counter()
    try:
        for a, b, cols, seconds in engine.run(fn, job, ranges):
            if store is not None:
                store.save(a, b, cols)
            done.append((a, b, cols))
            compute += seconds
            bar.update(b - a)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    slots = engine.workers()
    stats = {"mode": "serial" if engine.serial else "dask", "workers": slots, "chunk_size": chunk_size,
             "chunks_run": len(ranges), "runs_resumed": n - todo, "compute_seconds": compute, "wall_seconds": wall,
             # worker time not spent in the chunks (scheduling, transfer, idle tail), per second of compute
             "overhead": (wall * slots - compute) / compute if compute > 0 else math.nan}
    return concat(done, n), stats
