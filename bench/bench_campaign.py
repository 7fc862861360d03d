"""Campaign throughput (make bench; never a test): simulations per second per core in this process and on
distributed.LocalCluster with 1 and 2 workers, the campaign machinery's cost against plain ffplan.simulate calls,
the scheduler's cost per task, and what 10^7 runs take on a cluster, from the measured per-core rate.

Every number comes from this run; ratios against a baseline measured in the same run. The paper's example
maneuver, the dispersion of python/ffplan/data/montecarlo_example.toml, n_out = 101, reduced model (CVODE rtol
1e-10).
"""
import os
import statistics
import sys
import time

import ffplan
from ffplan.campaign import monte_carlo
from ffplan.campaign.config import example_text, parse_campaign
from ffplan.campaign.dispersion import draw, parse_dispersion, true_params
from ffplan.campaign.montecarlo import _Job, portable_plan, run_chunk

RUNS_SERIAL = 400
BATCH, BATCHES = 60, 7
RUNS_CLUSTER = 1600
CLUSTER_CORES = (64, 256, 1024)  # clusters "on paper": e.g. 2, 8, 32 nodes of 32 cores


def main():
    import tomllib

    import distributed

    cfg = parse_campaign(tomllib.loads(example_text()), "montecarlo_example.toml")
    m = cfg.maneuver
    p = m.params
    pl = ffplan.plan(p, m.theta_in, m.theta_fin, m.T, b4=m.b4)
    dists = parse_dispersion(cfg.dispersion, p)
    opts = (("rtol", 1e-10), ("atol", 1e-12), ("n_out", 101), ("full_model", False), ("max_steps", 500000))
    job = _Job(portable_plan(pl), p, dists, 0, opts)

    # 1. baseline: plain simulate calls on pre-built systems (what a hand-written loop does), and 2. the campaign's
    # chunk function on the same runs (sampling, building, simulating, tabulating): alternating batches, medians
    systems = [ffplan.SystemParams(**true_params(p, dists, draw(dists, 0, i))) for i in range(BATCH)]
    plain, chunk = [], []
    for _ in range(BATCHES):
        t = time.perf_counter()
        for s in systems:
            ffplan.simulate(p, pl, true_params=s, n_out=101, full_model=False)
        plain.append((time.perf_counter() - t) / BATCH)
        t = time.perf_counter()
        run_chunk(job, 0, BATCH)
        chunk.append((time.perf_counter() - t) / BATCH)
    t_plain, t_chunk = statistics.median(plain), statistics.median(chunk)
    # 3. monte_carlo serial end to end (probe, chunking, DataFrame; pandas already imported by a first call)
    monte_carlo(p, pl, 4, cfg.dispersion, client="serial", progress=False)
    t = time.perf_counter()
    monte_carlo(p, pl, RUNS_SERIAL, cfg.dispersion, client="serial", progress=False)
    t_mc_serial = (time.perf_counter() - t) / RUNS_SERIAL

    rows = []
    rows.append((f"one simulation, plain `ffplan.simulate` loop (baseline; median of {BATCHES} x {BATCH})", f"{t_plain * 1e3:.2f} ms",
                 f"{1 / t_plain:.0f} sim/s", "1.00x"))
    rows.append(("one run of the campaign's chunk function (sample + SystemParams + simulate + row)",
                 f"{t_chunk * 1e3:.2f} ms", f"{1 / t_chunk:.0f} sim/s", f"{t_plain / t_chunk:.2f}x"))
    rows.append((f"`monte_carlo(..., client='serial')`, {RUNS_SERIAL} runs end to end", f"{t_mc_serial * 1e3:.2f} ms",
                 f"{1 / t_mc_serial:.0f} sim/s", f"{t_plain / t_mc_serial:.2f}x"))

    # 4. LocalCluster with 1 and 2 single-threaded worker processes; automatic chunking
    rates = {}
    t = time.perf_counter()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        client.run(lambda: None)
        t_start = time.perf_counter() - t
    for workers in (1, 2):
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                      dashboard_address=":0", silence_logs=50) as cluster, \
                distributed.Client(cluster) as client:
            monte_carlo(p, pl, 8 * workers, cfg.dispersion, client=client, chunk_size=1, progress=False)  # warm up
            t = time.perf_counter()
            r = monte_carlo(p, pl, RUNS_CLUSTER, cfg.dispersion, client=client, progress=False)
            wall = time.perf_counter() - t
            rates[workers] = (RUNS_CLUSTER / wall, r.stats["chunk_size"], r.stats["chunks_run"], r.stats["overhead"])
            if workers == 2:
                # per-task cost of the scheduler: empty chunks (run range of length 0) of the same job
                n_tasks = 200
                t = time.perf_counter()
                futs = [client.submit(run_chunk, job, i, i, pure=False) for i in range(n_tasks)]
                client.gather(futs)
                per_task = (time.perf_counter() - t) / n_tasks * workers  # worker-seconds per task
                chunk_seconds = r.stats["chunk_size"] * t_chunk
    for workers, (rate, cs, nc, ov) in rates.items():
        rows.append((f"LocalCluster, {workers} worker process{'es' if workers > 1 else ''}, {RUNS_CLUSTER} runs "
                     f"({nc} chunks of {cs}; slot time outside chunks {100 * ov:.0f} %)", f"{1e3 / rate:.2f} ms wall per run", f"{rate:.0f} sim/s "
                     f"({rate / workers:.0f} per core)", f"{rate * t_plain:.2f}x"))
    speedup = rates[2][0] / rates[1][0]
    overhead = per_task / chunk_seconds

    print("campaign throughput (bench/bench_campaign.py)")
    print(f"  machine: {os.cpu_count()} cpus, Python {sys.version.split()[0]}, ffplan {ffplan.__version__}, "
          f"dask {distributed.__version__}; load average at the end {os.getloadavg()[0]:.1f} (other work shares "
          "the cores: read ratios)")
    print(f"  {'what':<95} {'time':>20} {'rate':>26} {'vs baseline':>11}")
    for what, tm, rate, ratio in rows:
        print(f"  {what:<95} {tm:>20} {rate:>26} {ratio:>11}")
    print(f"  speed-up 1 -> 2 workers: {speedup:.2f}x; a 2-worker LocalCluster starts in {t_start:.1f} s")
    print(f"  scheduler cost per task: {per_task * 1e3:.2f} ms of worker time; an automatic chunk "
          f"({rates[2][1]} runs) computes {chunk_seconds * 1e3:.0f} ms: overhead {100 * overhead:.1f} % (goal < 10 %)")
    per_core = max(rates[1][0], rates[2][0] / 2)  # the better per-core rate measured (the other suffers more load)
    for cores in CLUSTER_CORES:
        hours = 1e7 / (per_core * cores) / 3600
        print(f"  on paper: 10^7 runs at {per_core:.0f} sim/s per core (measured above) on {cores} cores, "
              f"{100 * overhead:.0f} % overhead: {hours * (1 + overhead):.2f} h ({60 * hours * (1 + overhead):.0f} min)")
    print(f"  ({1e7 / per_core / 3600:.0f} core-hours in all)")

if __name__ == "__main__":
    main()
